// Steady state of the saturation model: the motion primitives and their inverse.
//
// Neglecting lateral slip, both disc forces vanish at steady state and the trowel is a
// differential drive whose "wheel speeds" are the disc saturation speeds (P18). This gives the
// planner its three primitives (line, arc, rotation in place), their speeds and time constants,
// the reachable set of (u, Ω) (a diamond), and control allocation: the tilts that hold a wanted
// (u, Ω). The simulator keeps lateral slip, so a turning machine settles a little off these values
// (see docs/dynamics-model.md, "Steady state").
#pragma once

#include <optional>
#include <string>

#include "dynamics/machine.h"
#include "dynamics/model.h"

namespace trowel::dynamics {

// Saturation speed of one disc's centre (P18): v_s = (E + F_τ)/D.
double SaturationSpeed(const Machine& m, double tilt_rad, double disc_speed_radps);

enum class Primitive { kLine, kArc, kRotate };
const char* PrimitiveName(Primitive p);  // "line", "arc", "rotate"

struct SteadyMotion {
  double u_mps = 0.0;        // forward speed
  double omega_radps = 0.0;  // yaw rate, CCW positive
  // Turn radius u/Ω (signed: positive turns left); infinite for a line, 0 for a rotation.
  double radius_m = 0.0;
  Primitive primitive = Primitive::kLine;
};

// Steady motion under a held command; the command must pass ValidateCommand.
SteadyMotion SteadyStateOf(const Machine& m, const DiscCommand& command);

struct TimeConstants {
  double surge_s = 0.0;  // τ_u = m/(D1 + D2)
  double yaw_s = 0.0;    // τ_Ω = I/((D1 + D2)·L²)
};
TimeConstants TimeConstantsOf(const Machine& m, const DiscCommand& command);

// Largest straight-line speed: the smaller disc saturation speed at the tilt limit with the
// profile's disc speeds. The reachable steady set is the diamond |u| + L·|Ω| ≤ v_max.
double MaxSpeed(const Machine& m);
double MaxYawRate(const Machine& m);  // v_max / L, rotating in place

// An upper bound on the sum of the two disc centres' speeds, |V1| + |V2|, in any state the model
// reaches from rest under any commands within the tilt limit and the profile's disc speeds,
// lateral slip and transients included (not only at steady state). It bounds the area the discs
// sweep per second (each at most 2·R2·|V_i|), and so the duration of a plan from below. Derived
// in docs/design.md ("Ideal and lower bound"): the ball |V1|² + |V2|² ≤ 2·(λ·v)² is invariant,
// v the larger disc saturation speed at the tilt limit, λ ≥ 1 the smallest factor for which the
// model's worst drive, damping imbalance and spin torque leave the ball's surface inward
// (found by bisection, each trial certified with a Lipschitz margin); the bound is 2·λ·v.
// Infinite if no λ up to 1000 is certified.
double DiscSpeedSumBound(const Machine& m);
bool InsideDiamond(const Machine& m, double u_mps, double omega_radps);

// Control allocation: the command (profile disc speeds) whose steady state is (u, Ω), from the
// closed-form inverse of (P18) for each disc. Returns nullopt with a message when (u, Ω) lies
// outside the diamond, or (with stick ratio < 1) in the dead band of a disc whose tangential
// term alone exceeds the wanted speed.
std::optional<DiscCommand> Allocate(const Machine& m, double u_mps, double omega_radps,
                                    std::string* error);

// The tilt that gives one disc the saturation speed target (nullopt if out of reach).
std::optional<double> TiltForSpeed(const Machine& m, double target_mps, double disc_speed_radps);

// Checks a command against the machine: finite values; |θ_i| ≤ tilt limit (push rods) and
// < θ_max (model validity); disc speeds non-zero and counter-rotating. The message names the
// offending field (theta1_rad, ..., omega2_radps).
bool ValidateCommand(const Machine& m, const DiscCommand& command, std::string* error);

struct DiscCentres {
  double left_x_m = 0.0, left_y_m = 0.0;    // disc 1, body (0, +L)
  double right_x_m = 0.0, right_y_m = 0.0;  // disc 2, body (0, −L)
};
// Disc centres in the site frame for a machine centre pose.
DiscCentres DiscCentresAt(const Machine& m, double x_m, double y_m, double heading_rad);

}  // namespace trowel::dynamics
