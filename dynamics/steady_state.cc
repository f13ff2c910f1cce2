#include "dynamics/steady_state.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace trowel::dynamics {
namespace {

std::string Number(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// Parts of (P18) for one disc: v_s = θ·ω·K/Δ_t + sgn(θω)·C with K = (R1² + R1R2 + R2²)/3 and
// C = |ω|(R1 + R2)(1 − (c/a)³).
double RingMoment(const Machine& m) {
  const double r1 = m.ring_inner_radius_m, r2 = m.ring_outer_radius_m;
  return (r1 * r1 + r1 * r2 + r2 * r2) / 3.0;
}

double TangentialSpeed(const Machine& m, double disc_speed_radps) {
  const double c = m.mortar.stick_ratio;
  return std::fabs(disc_speed_radps) * (m.ring_inner_radius_m + m.ring_outer_radius_m) *
         (1.0 - c * c * c);
}

}  // namespace

double SaturationSpeed(const Machine& m, double tilt_rad, double disc_speed_radps) {
  const double sink = TiltedSink(m, UntiltedSink(m, m.mortar.stiffness_n_per_m3), tilt_rad);
  return tilt_rad * disc_speed_radps * RingMoment(m) / sink +
         Sign(tilt_rad * disc_speed_radps) * TangentialSpeed(m, disc_speed_radps);
}

const char* PrimitiveName(Primitive p) {
  switch (p) {
    case Primitive::kLine:
      return "line";
    case Primitive::kArc:
      return "arc";
    case Primitive::kRotate:
      return "rotate";
  }
  return "?";
}

SteadyMotion SteadyStateOf(const Machine& m, const DiscCommand& c) {
  const double v1 = SaturationSpeed(m, c.theta1_rad, c.omega1_radps);
  const double v2 = SaturationSpeed(m, c.theta2_rad, c.omega2_radps);
  SteadyMotion s;
  s.u_mps = 0.5 * (v1 + v2);
  s.omega_radps = (v2 - v1) / (2.0 * m.disc_half_spacing_m);
  // Classify with a tolerance relative to the speeds involved, so rounding in a command does not
  // turn a line into a 10-km arc.
  const double scale = std::max({std::fabs(v1), std::fabs(v2), 1e-300});
  if (std::fabs(v2 - v1) <= 1e-12 * scale) {
    s.omega_radps = 0.0;
    s.radius_m = std::numeric_limits<double>::infinity();
    s.primitive = Primitive::kLine;
  } else if (std::fabs(v1 + v2) <= 1e-12 * scale) {
    s.u_mps = 0.0;
    s.radius_m = 0.0;
    s.primitive = Primitive::kRotate;
  } else {
    s.radius_m = s.u_mps / s.omega_radps;
    s.primitive = Primitive::kArc;
  }
  return s;
}

TimeConstants TimeConstantsOf(const Machine& m, const DiscCommand& c) {
  const auto discs = ContactsOf(m, MortarFitOf(m), c);
  const double damping = discs[0].damping_n_s_per_m + discs[1].damping_n_s_per_m;
  const double l = m.disc_half_spacing_m;
  return {m.mass_kg / damping, m.YawInertia() / (damping * l * l)};
}

double MaxSpeed(const Machine& m) {
  return std::min(std::fabs(SaturationSpeed(m, m.tilt_limit_rad, m.disc_speed_radps[0])),
                  std::fabs(SaturationSpeed(m, m.tilt_limit_rad, m.disc_speed_radps[1])));
}

double MaxYawRate(const Machine& m) { return MaxSpeed(m) / m.disc_half_spacing_m; }

double DiscSpeedSumBound(const Machine& m) {
  // State in disc terms: U = u, W = L·Ω, lateral slip w; the disc centres move at (U ∓ W, w),
  // so Ψ = |V1|² + |V2|² = 2(U² + W² + w²) and |V1| + |V2| ≤ √(2Ψ). From the rigid-body
  // equations (the Coriolis terms cancel in U·U' + w·w'):
  //   Ψ'/4 = a·(U·ΣF − D·w²) + b·W·(F2 − F1 + T/L),  a = 1/m, b = L²/I, D = D1 + D2,
  // with F_i = P_i − D_i·(U ∓ W), P_i = D_i·v_s,i the drive, T = T1 + T2 the spin torques.
  // Every command within the tilt limit has |P_i| ≤ P̄ (the drive grows with the tilt), and
  // D ≥ D̲1 + D̲2 (the dampings at the tilt limit, the smallest), so that
  // |a·U·ΣP + b·W·(P2 − P1)| = |P1·(aU − bW) + P2·(aU + bW)| ≤ 2·P̄·max(a|U|, b|W|) ≤
  // D·v·max(a|U|, b|W|) with v = 2·P̄/(D̲1 + D̲2), the saturation speed at the tilt limit for
  // equal discs. With also |D1 − D2| ≤ ρ·D and |T/L| ≤ t·D, on the sphere U² + W² + w² = λ²v²
  // (x = |U|, y = |W|, w² = λ²v² − x² − y²):
  //   Ψ'/(4D) ≤ v·max(ax, by) + b·t·y + (a + b)·ρ·x·y + (a − b)·y² − a·λ²v²,
  // which grows with x, so its largest value lies on the arc x² + y² = λ²v².
  const double l = m.disc_half_spacing_m;
  const double a = 1.0 / m.mass_kg, b = l * l / m.YawInertia();
  const MortarFit<double> fit = MortarFitOf(m);
  const double sink0 = UntiltedSink(m, m.mortar.stiffness_n_per_m3);
  const double sink_lim = TiltedSink(m, sink0, m.tilt_limit_rad);
  // The drive is E + F_τ, both of the sign of θω: E grows with |θ|, F_τ (∝ Δ_t) shrinks, so
  // |P| ≤ |P(θ_lim)| + μ·k·A·(1 − (c/a)³)·(Δ0 − Δ_lim); the margin is 0 without partial slip.
  const double stick = m.mortar.stick_ratio;
  const double slip_margin = m.mortar.friction * m.mortar.stiffness_n_per_m3 * RingArea(m) *
                             (1.0 - stick * stick * stick) * (sink0 - sink_lim);
  double drive_max = 0.0, damping_min = 0.0;
  for (int i = 0; i < 2; ++i) {
    const DiscContact<double> c = ContactOf(m, fit, m.tilt_limit_rad, m.disc_speed_radps[i]);
    drive_max = std::max(drive_max, std::fabs(c.drive_n) + slip_margin);
    damping_min += c.damping_n_s_per_m;
  }
  const double v = 2.0 * drive_max / damping_min;
  const double w1 = std::fabs(m.disc_speed_radps[0]), w2 = std::fabs(m.disc_speed_radps[1]);
  // Sinks lie between the tilt limit's and the untilted one; D_i = c·Δ_i/|ω_i|.
  // Largest D1/D2 or D2/D1, and the imbalance it gives: |D1 − D2|/(D1 + D2) ≤ (r − 1)/(r + 1).
  const double ratio = std::max(sink0 * w2 / (sink_lim * w1), sink0 * w1 / (sink_lim * w2));
  const double rho = (ratio - 1.0) / (ratio + 1.0);
  // T = −sgn(ω1)·2K·c·(Δ1 − Δ2) for counter-rotating discs (T_i = −2K·ω_i·D_i), and
  // D ≥ c·(Δ1 + Δ2)/max|ω_i|, so |T/L|/D ≤ (2K·max|ω_i|/L)·(Δ0 − Δlim)/(Δ0 + Δlim).
  const double k_ring = RingMoment(m);
  const double t = 2.0 * k_ring * std::max(w1, w2) / l * (sink0 - sink_lim) / (sink0 + sink_lim);
  // Certified largest value of the right-hand side (divided by v²) on the arc, at scale λ.
  auto worst = [&](double lam) {
    const int n = 4096;
    const double step = 0.5 * kPi / n;
    double best = -std::numeric_limits<double>::infinity();
    for (int i = 0; i <= n; ++i) {
      const double c = std::cos(i * step), s = std::sin(i * step);
      const double x = a * lam * c, y = b * lam * s;
      const double h = std::max(x, y) + b * (t / v) * lam * s + (a + b) * rho * lam * lam * c * s +
                       (a - b) * lam * lam * s * s - a * lam * lam;
      best = std::max(best, h);
    }
    // |dh/dφ| is at most the sum of the terms' coefficients (each factor's derivative ≤ 1).
    const double slope = (a + b) * lam + b * (t / v) * lam + (a + b) * rho * lam * lam +
                         std::fabs(a - b) * lam * lam;
    return best + 0.5 * step * slope;
  };
  double hi = 1.0;
  while (!(worst(hi) < 0.0)) {
    hi *= 2.0;
    if (hi > 1000.0) return std::numeric_limits<double>::infinity();
  }
  double lo = hi > 1.0 ? 0.5 * hi : 0.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (worst(mid) < 0.0)
      hi = mid;
    else
      lo = mid;
  }
  // A part in a million for what the bisection's last digits and ValidateCommand's tolerance on
  // the tilt limit (a part in 10⁹) could leave.
  return 2.0 * hi * v * (1.0 + 1e-6);
}

bool InsideDiamond(const Machine& m, double u_mps, double omega_radps) {
  return std::fabs(u_mps) + m.disc_half_spacing_m * std::fabs(omega_radps) <=
         MaxSpeed(m) * (1.0 + 1e-12);
}

std::optional<double> TiltForSpeed(const Machine& m, double target_mps, double disc_speed_radps) {
  if (!std::isfinite(target_mps) || disc_speed_radps == 0.0) return std::nullopt;
  if (target_mps == 0.0) return 0.0;
  // Remove the tangential term, which carries the sign of θω = the sign of the target.
  const double y = target_mps - Sign(target_mps) * TangentialSpeed(m, disc_speed_radps);
  if (Sign(y) != Sign(target_mps)) return std::nullopt;  // inside the dead band
  // Invert θωK/Δ_t(θ) = y with Δ_t² = Δ0² − bθ²:  θ = y·Δ0 / (ωK·√(1 + b·y²/(ωK)²)).
  const double a = disc_speed_radps * RingMoment(m);
  const double r1 = m.ring_inner_radius_m, r2 = m.ring_outer_radius_m;
  const double b = 0.25 * (r1 * r1 + r2 * r2);
  const double sink0 = UntiltedSink(m, m.mortar.stiffness_n_per_m3);
  const double tilt = y * sink0 / (a * std::sqrt(1.0 + b * y * y / (a * a)));
  if (std::fabs(tilt) > m.tilt_limit_rad * (1.0 + 1e-12)) return std::nullopt;
  return tilt;
}

std::optional<DiscCommand> Allocate(const Machine& m, double u_mps, double omega_radps,
                                    std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<DiscCommand> {
    if (error)
      *error = "cannot hold u = " + Number(u_mps) + " m/s, omega = " + Number(omega_radps) +
               " rad/s: " + why;
    return std::nullopt;
  };
  if (!std::isfinite(u_mps) || !std::isfinite(omega_radps)) return fail("not a finite number");
  if (!InsideDiamond(m, u_mps, omega_radps))
    return fail("outside the reachable diamond |u| + L*|omega| <= v_max = " + Number(MaxSpeed(m)) +
                " m/s (L = " + Number(m.disc_half_spacing_m) + " m)");
  const double l = m.disc_half_spacing_m;
  const double targets[2] = {u_mps - omega_radps * l, u_mps + omega_radps * l};
  double tilts[2] = {0.0, 0.0};
  for (int i = 0; i < 2; ++i) {
    // Clamp rounding at the diamond's edge onto the tilt limit.
    const double limit = std::fabs(SaturationSpeed(m, m.tilt_limit_rad, m.disc_speed_radps[i]));
    const double target = std::clamp(targets[i], -limit, limit);
    const auto tilt = TiltForSpeed(m, target, m.disc_speed_radps[i]);
    if (!tilt)
      return fail("disc " + std::to_string(i + 1) + " would need saturation speed " +
                  Number(target) + " m/s, inside its dead band (stick_ratio < 1)");
    tilts[i] = *tilt;
  }
  return DiscCommand{tilts[0], tilts[1], m.disc_speed_radps[0], m.disc_speed_radps[1]};
}

bool ValidateCommand(const Machine& m, const DiscCommand& c, std::string* error) {
  const double max_tilt = MaxModelTilt(m, m.mortar.stiffness_n_per_m3);
  const struct {
    const char* name;
    double tilt;
  } tilts[2] = {{"theta1_rad", c.theta1_rad}, {"theta2_rad", c.theta2_rad}};
  for (const auto& t : tilts) {
    if (!std::isfinite(t.tilt)) {
      if (error) *error = std::string(t.name) + " must be a finite number";
      return false;
    }
    if (std::fabs(t.tilt) > m.tilt_limit_rad * (1.0 + 1e-9)) {
      if (error)
        *error = std::string(t.name) + " = " + Number(t.tilt) + " rad (" +
                 Number(t.tilt * 180.0 / kPi) + " deg) exceeds the push-rod tilt limit of " +
                 Number(m.tilt_limit_rad) + " rad (" + Number(m.tilt_limit_rad * 180.0 / kPi) +
                 " deg)";
      return false;
    }
    if (std::fabs(t.tilt) >= max_tilt) {
      if (error)
        *error = std::string(t.name) + " = " + Number(t.tilt) +
                 " rad is beyond the model's limit theta_max = " + Number(max_tilt) +
                 " rad: the ring would lift off the mortar";
      return false;
    }
  }
  const struct {
    const char* name;
    double speed;
  } speeds[2] = {{"omega1_radps", c.omega1_radps}, {"omega2_radps", c.omega2_radps}};
  for (const auto& s : speeds) {
    if (!std::isfinite(s.speed) || s.speed == 0.0) {
      if (error) *error = std::string(s.name) + " must be a finite, non-zero disc speed";
      return false;
    }
  }
  if (Sign(c.omega1_radps) == Sign(c.omega2_radps)) {
    if (error)
      *error =
          "omega1_radps and omega2_radps must have opposite signs (counter-rotating discs), got " +
          Number(c.omega1_radps) + " and " + Number(c.omega2_radps);
    return false;
  }
  return true;
}

DiscCentres DiscCentresAt(const Machine& m, double x_m, double y_m, double heading_rad) {
  // Body +y (left) in the site frame is (−sin ψ, cos ψ).
  const double lx = -std::sin(heading_rad) * m.disc_half_spacing_m;
  const double ly = std::cos(heading_rad) * m.disc_half_spacing_m;
  return {x_m + lx, y_m + ly, x_m - lx, y_m - ly};
}

}  // namespace trowel::dynamics
