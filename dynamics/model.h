// The saturation model of a double-disc power trowel, as equations templated on the scalar.
//
// This is the one copy of the physics. The simulator instantiates it with T = double, and
// calibration with Ceres' Jet type so that the fitted parameters (mortar stiffness k, friction μ,
// stick ratio c/a) are differentiated through the very code that plans use. Everything that is
// not fitted (mass, radii, spacing, disc speeds, commands) stays double.
//
// Equations follow docs/dynamics-model.md, which states one consistent version of the seed paper
// (Zhang, Cai, Xiao 2023, doi 10.3233/ATDE230542); paper equation numbers are quoted as (P7) etc.
// Only <cmath>-style functions are called unqualified after `using std::...`, so that argument-
// dependent lookup finds Ceres' overloads for Jets.
#pragma once

#include <array>
#include <cmath>

#include "dynamics/machine.h"

namespace trowel::dynamics {

// Disc commands held by the push rods and motors. Tilt θ_i > 0 presses disc i's left half.
struct DiscCommand {
  double theta1_rad = 0.0;
  double theta2_rad = 0.0;
  double omega1_radps = kPi;
  double omega2_radps = -kPi;
};

// The command that holds both tilts at zero with the profile's disc speeds (the machine idles).
inline DiscCommand IdleCommand(const Machine& m) {
  return {0.0, 0.0, m.disc_speed_radps[0], m.disc_speed_radps[1]};
}

// Rigid-body state in the site frame (x east, y north, heading CCW from +x) with body-frame
// velocities (u forward, w left) and yaw rate Ω (CCW positive).
template <typename T>
struct BodyState {
  T x_m{0.0};
  T y_m{0.0};
  T heading_rad{0.0};
  T u_mps{0.0};
  T w_mps{0.0};
  T omega_radps{0.0};

  BodyState operator+(const BodyState& o) const {
    return {x_m + o.x_m,     y_m + o.y_m,     heading_rad + o.heading_rad,
            u_mps + o.u_mps, w_mps + o.w_mps, omega_radps + o.omega_radps};
  }
  BodyState operator*(double s) const {
    return {x_m * s, y_m * s, heading_rad * s, u_mps * s, w_mps * s, omega_radps * s};
  }
};

// The parameters calibration may fit, as the scalar type T.
template <typename T>
struct MortarFit {
  T stiffness_n_per_m3;
  T friction;
  T stick_ratio;
};

template <typename T = double>
MortarFit<T> MortarFitOf(const Machine& m) {
  return {T(m.mortar.stiffness_n_per_m3), T(m.mortar.friction), T(m.mortar.stick_ratio)};
}

inline double Sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

// Area of one disc's contact ring, π(R2² − R1²).
inline double RingArea(const Machine& m) {
  const double r1 = m.ring_inner_radius_m, r2 = m.ring_outer_radius_m;
  return kPi * (r2 * r2 - r1 * r1);
}

// JKR pull-off force of one disc, |F_A| = (3/2)·γ12·π·R_a with γ12 = 2·√(γ1·γ2) (P5).
inline double AdhesionForce(const Machine& m) {
  const double gamma12 = 2.0 * std::sqrt(m.mortar.steel_surface_energy_j_per_m2 *
                                         m.mortar.mortar_surface_energy_j_per_m2);
  return 1.5 * gamma12 * kPi * m.mortar.asperity_radius_m;
}

// Untilted sink Δ0 = W/(2·k·A), W = m·g + 2·|F_A|: each disc carries half the load.
template <typename T>
T UntiltedSink(const Machine& m, const T& stiffness) {
  const double load_n = m.mass_kg * kGravity_mps2 + 2.0 * AdhesionForce(m);
  return load_n / (2.0 * stiffness * RingArea(m));
}

// The largest tilt for which the whole ring stays in contact: θ_max = 2Δ0/√(R1² + R2²).
template <typename T>
T MaxModelTilt(const Machine& m, const T& stiffness) {
  using std::sqrt;
  const double r1 = m.ring_inner_radius_m, r2 = m.ring_outer_radius_m;
  return 2.0 * UntiltedSink(m, stiffness) / std::sqrt(r1 * r1 + r2 * r2);
}

// Tilted sink (P7): Δ_t = √(Δ0² − ¼(R1² + R2²)θ²). Callers keep |θ| < θ_max (ValidateCommand).
template <typename T>
T TiltedSink(const Machine& m, const T& untilted_sink, double tilt_rad) {
  using std::sqrt;
  const double r1 = m.ring_inner_radius_m, r2 = m.ring_outer_radius_m;
  return sqrt(untilted_sink * untilted_sink - 0.25 * (r1 * r1 + r2 * r2) * tilt_rad * tilt_rad);
}

// What the mortar does to one disc under a held command: a forward drive, a velocity damping
// that acts alike on fore-aft and lateral slip of the disc centre, and the spin reaction torque.
template <typename T>
struct DiscContact {
  T drive_n{0.0};            // E_i + F_τ,i (P12, P6/P16)
  T damping_n_s_per_m{0.0};  // D_i (P12, with Δ_t as in docs/dynamics-model.md)
  T spin_torque_n_m{0.0};    // T_i: friction torque against the disc's spin
};

// Contact of one disc with tilt θ and spin ω (P10–P12, P16). The linearised ring integral of
// docs/dynamics-model.md: E = μkπθ·sgn(ω)(R2³−R1³)/3, D = μkπΔ_t(R2−R1)/|ω|,
// F_τ = μkΔ_tA(1−(c/a)³)·sgn(θω), T = −sgn(ω)μkΔ_t·2π(R2³−R1³)/3.
template <typename T>
DiscContact<T> ContactOf(const Machine& m, const MortarFit<T>& p, double tilt_rad,
                         double disc_speed_radps) {
  const double r1 = m.ring_inner_radius_m, r2 = m.ring_outer_radius_m;
  const double cubes = r2 * r2 * r2 - r1 * r1 * r1;
  const T sink = TiltedSink(m, UntiltedSink(m, p.stiffness_n_per_m3), tilt_rad);
  const T mu_k = p.friction * p.stiffness_n_per_m3;
  const T stick_cubed = p.stick_ratio * p.stick_ratio * p.stick_ratio;
  const double spin_sign = Sign(disc_speed_radps);

  DiscContact<T> c;
  const T drive = mu_k * (kPi * tilt_rad * spin_sign * cubes / 3.0);
  const T tangential =
      mu_k * sink * RingArea(m) * (1.0 - stick_cubed) * Sign(tilt_rad * disc_speed_radps);
  c.drive_n = drive + tangential;
  c.damping_n_s_per_m = mu_k * sink * (kPi * (r2 - r1) / std::fabs(disc_speed_radps));
  c.spin_torque_n_m = mu_k * sink * (-spin_sign * 2.0 * kPi * cubes / 3.0);
  return c;
}

// Both discs' contact under one command; constant while the command is held.
template <typename T>
std::array<DiscContact<T>, 2> ContactsOf(const Machine& m, const MortarFit<T>& p,
                                         const DiscCommand& c) {
  return {ContactOf(m, p, c.theta1_rad, c.omega1_radps),
          ContactOf(m, p, c.theta2_rad, c.omega2_radps)};
}

// Rigid-body equations of docs/dynamics-model.md ("The rigid body"). Disc 1 sits at body
// (0, +L), so its centre moves at (u − ΩL, w), disc 2 at (u + ΩL, w); a forward force on the
// left disc turns the machine clockwise.
template <typename T>
BodyState<T> StateDerivative(const Machine& m, double yaw_inertia_kg_m2,
                             const std::array<DiscContact<T>, 2>& discs, const BodyState<T>& s) {
  using std::cos;
  using std::sin;
  const double half = m.disc_half_spacing_m;
  const T fx1 = discs[0].drive_n - discs[0].damping_n_s_per_m * (s.u_mps - s.omega_radps * half);
  const T fx2 = discs[1].drive_n - discs[1].damping_n_s_per_m * (s.u_mps + s.omega_radps * half);
  const T fy = -(discs[0].damping_n_s_per_m + discs[1].damping_n_s_per_m) * s.w_mps;
  const T torque = half * (fx2 - fx1) + discs[0].spin_torque_n_m + discs[1].spin_torque_n_m;
  const T c = cos(s.heading_rad), sn = sin(s.heading_rad);
  BodyState<T> d;
  d.x_m = s.u_mps * c - s.w_mps * sn;
  d.y_m = s.u_mps * sn + s.w_mps * c;
  d.heading_rad = s.omega_radps;
  d.u_mps = (fx1 + fx2) / m.mass_kg + s.omega_radps * s.w_mps;
  d.w_mps = fy / m.mass_kg - s.omega_radps * s.u_mps;
  d.omega_radps = torque / yaw_inertia_kg_m2;
  return d;
}

// One classical fourth-order Runge–Kutta step of length h under a held command.
template <typename T>
BodyState<T> Rk4Step(const Machine& m, double yaw_inertia_kg_m2,
                     const std::array<DiscContact<T>, 2>& discs, const BodyState<T>& s, double h) {
  const BodyState<T> k1 = StateDerivative(m, yaw_inertia_kg_m2, discs, s);
  const BodyState<T> k2 = StateDerivative(m, yaw_inertia_kg_m2, discs, s + k1 * (0.5 * h));
  const BodyState<T> k3 = StateDerivative(m, yaw_inertia_kg_m2, discs, s + k2 * (0.5 * h));
  const BodyState<T> k4 = StateDerivative(m, yaw_inertia_kg_m2, discs, s + k3 * h);
  return s + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
}

}  // namespace trowel::dynamics
