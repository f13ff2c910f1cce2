// The machine profile: what a double-disc power trowel is, as the dynamics model needs it.
//
// A profile is plain data read from the JSON of docs/formats.md ("Machine profile"). Defaults
// are the paper-reference values of docs/dynamics-model.md: effective values chosen so the seed
// paper's settings (ω = ±π rad/s, θ = ±3°) sit inside the model's valid range. They are starting
// points for calibration, not material constants.
//
// Frames: body x forward, y left; disc 1 is the LEFT disc at body (0, +L), disc 2 the RIGHT disc
// at (0, −L). Disc speeds are CCW-positive seen from above.
#pragma once

#include <array>
#include <optional>
#include <string>

namespace trowel::dynamics {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kGravity_mps2 = 9.81;

// Mortar and contact parameters. Stiffness and friction are what calibration fits.
struct Mortar {
  double stiffness_n_per_m3 = 1.4e5;              // Winkler k: pressure per metre of sink
  double friction = 0.30;                         // dynamic friction factor μ, steel on mortar
  double steel_surface_energy_j_per_m2 = 0.04;    // γ1
  double mortar_surface_energy_j_per_m2 = 0.073;  // γ2
  double asperity_radius_m = 0.005;               // R_a of the adhesive contact (P5)
  double stick_ratio = 1.0;  // c/a of the tangential contact (P6); 1 = no partial slip
};

struct Machine {
  std::string name = "paper-reference";
  double mass_kg = 350.0;
  // Yaw inertia about the centre; unset means m·(L² + R2²/2).
  std::optional<double> yaw_inertia_kg_m2;
  double ring_inner_radius_m = 0.10;  // R1
  double ring_outer_radius_m = 0.45;  // R2
  double disc_half_spacing_m = 0.45;  // L: half the disc centre-to-centre distance
  // Disc spin speeds ω1 (left), ω2 (right); counter-rotating.
  std::array<double, 2> disc_speed_radps = {kPi, -kPi};
  double tilt_limit_rad = 3.5 * kPi / 180.0;  // push-rod limit θ_lim
  Mortar mortar;

  // The yaw inertia in force: the given one, or m·(L² + R2²/2).
  double YawInertia() const;
};

// Checks a profile: finite numbers; mass, radii, spacing and inertia > 0; R1 < R2; disc speeds
// non-zero and of opposite sign; 0 < tilt limit < θ_max of this mortar (beyond θ_max the back of
// the ring lifts off and the model does not hold); 0 ≤ stick ratio ≤ 1; surface energies ≥ 0.
// On failure writes a message naming the profile key (e.g. "mortar.stiffness_n_per_m3") to
// *error and returns false.
bool ValidateMachine(const Machine& machine, std::string* error);

// Parses and validates a profile from JSON text. Every key of docs/formats.md must be present
// (`yaw_inertia_kg_m2` may be null; `name` may be left out) and no other key may be, so a typo or
// a forgotten value is never silently replaced by a default. Returns nullopt with a message
// naming the key.
std::optional<Machine> ParseMachineJson(const std::string& text, std::string* error);

// Reads and parses a profile file; errors are prefixed with the path.
std::optional<Machine> ReadMachineFile(const std::string& path, std::string* error);

// The profile as JSON text in the layout of docs/formats.md (yaw inertia null when unset).
std::string MachineToJson(const Machine& machine);

}  // namespace trowel::dynamics
