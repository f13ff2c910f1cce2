// Motion primitives realised through the lag model: what the disc commands of a plan are made of.
//
// The steady-state model (dynamics/steady_state.h) gives three primitives: a line at speed v, an
// arc, a rotation in place at rate Ω. Each is a held command found by control allocation. A real
// machine does not jump to those speeds: surge and yaw follow first-order lags with time
// constants τ_u and τ_Ω (docs/dynamics-model.md). Under a line command (θ1 = −θ2, counter-
// rotating discs) the yaw rate stays zero and u obeys exactly u̇ = (v_c − u)/τ_u; under a rotation
// command (θ1 = θ2) the forward speed stays zero and Ω obeys Ω̇ = (Ω_c − Ω)/τ_Ω. So a move from
// rest to rest is time-optimal as bang-bang (full command, then full reverse command until the
// speed is zero: the time-optimal control of a first-order lag behind an integrator), and its
// switch time has a closed form: for command magnitude W, the distance (or angle) covered is
// W·(t1 − t2) with t2 = τ·ln(2 − e^{−t1/τ}). A lane cruising at a lane speed below v_max
// accelerates at full command until it reaches the lane speed, holds it, and brakes at full
// reverse command.
//
// The `Executor` lays these moves one after the other from the machine's *simulated* state, so
// what it plans is what the simulator plays: each segment is propagated with the simulator's own
// stepping, and any residual (RK4 error, a state not quite at rest) is measured and corrected by
// one more Newton step on the switch time before the segment is committed.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "coverage/geometry.h"
#include "dynamics/machine.h"
#include "dynamics/model.h"
#include "dynamics/simulator.h"
#include "dynamics/steady_state.h"

namespace trowel::planner {

// kLift: the machine is lifted off the slab and set down elsewhere on it (Executor::Lift), where
// the slab is in pieces it cannot drive between. kWait: it stands where it is, discs spinning
// without tilt (Executor::Wait), until a job's next zone or pass is open (planner/job.h).
enum class SegmentRole { kLane, kTurn, kTransit, kLift, kWait };
// "lane", "turn", "transit", "lift", "wait"
const char* SegmentRoleName(SegmentRole role);

// One held command of a plan (docs/formats.md, "Plan").
struct PlanSegment {
  dynamics::Primitive primitive = dynamics::Primitive::kLine;
  SegmentRole role = SegmentRole::kLane;
  int pass = 0;
  double start_s = 0.0;
  double duration_s = 0.0;
  dynamics::DiscCommand command;
  // kLift only: where the machine is set down, at rest, at the segment's end (no disc touches
  // the slab in between, and nothing is simulated).
  dynamics::State set_down;
};

// What a move of the Executor came to: made, or refused, with the reason (turns in place are
// forbidden and no three-point turn fits where one is needed, or the move's samples leave where
// the executor is confined: Executor::Confine). A refused move may have laid part of itself; the
// caller, which took a mark before it, rolls back (Executor::Rollback) and tries another way, or
// leaves that part out and says why. Planning goes on either way: a refusal is an outcome of
// planning, not an error.
class [[nodiscard]] Moved {
 public:
  Moved() = default;  // made
  static Moved Refused(std::string why) {
    Moved m;
    m.refused_ = true;
    m.why_ = std::move(why);
    return m;
  }
  bool made() const { return !refused_; }
  explicit operator bool() const { return made(); }
  const std::string& why() const { return why_; }  // empty when made

 private:
  bool refused_ = false;
  std::string why_;
};

// Lays rest-to-rest moves from the current simulated state and records their commands.
class Executor {
 public:
  // @throws std::invalid_argument if the machine is not valid (dynamics::ValidateMachine).
  // start_time_s: the clock at `start` (a job's machine is set down hours into the job).
  Executor(const dynamics::Machine& machine, const dynamics::State& start, double step_s = 0.01,
           double start_time_s = 0.0);

  const dynamics::State& state() const { return state_; }
  double time_s() const { return time_s_; }
  const std::vector<PlanSegment>& segments() const { return segments_; }
  const dynamics::Machine& machine() const { return machine_; }
  double step_s() const { return step_s_; }

  // Rotates in place, rest to rest, to an absolute heading the shorter way round. Angles below
  // 1e-9 rad are not worth a command and add nothing. With turns in place forbidden, a
  // three-point turn instead (ForbidTurnsInPlace).
  Moved RotateTo(double heading_rad, SegmentRole role, int pass);

  // Rotates in place, rest to rest, by angle_rad (either sign, any size: 2π is a full turn,
  // which sweeps the whole disc of radius L + R2 about the centre).
  Moved RotateBy(double angle_rad, SegmentRole role, int pass);

  // Drives straight along the current heading by distance_m (≥ 0), rest to rest, cruising at
  // speed_mps when the distance allows (0 < speed_mps ≤ v_max).
  Moved Advance(double distance_m, double speed_mps, SegmentRole role, int pass);

  // Drives straight backward by distance_m (≥ 0) along the current heading, rest to rest, at
  // full command (a reversing move is short: no cruise).
  Moved Back(double distance_m, SegmentRole role, int pass);

  // RotateTo the bearing of the target, then Advance to it. Ends at rest on the target. With
  // turns in place forbidden, a target behind the machine is reached backing up (the smaller
  // three-point turn).
  Moved MoveTo(coverage::Point2 target, double speed_mps, SegmentRole role, int pass);

  // Forbids turning in place from now on: no command drives the discs' centres opposite ways,
  // so every command's steady turn radius (dynamics::SteadyStateOf) is at least L, and the
  // tightest turn pivots about the inner disc (its tilt zero). RotateTo and RotateBy then lay a
  // three-point turn that ends on the spot it started from: a straight move along the heading
  // (either way), a pivot arc, forward or backward, through the angle, and a straight move
  // back to the spot (turns of more than 120° are two such turns). The straight move's length
  // and the arc's switch time are found on the simulator so that the heading is the target's
  // and the spot is on the last straight move's line. Each of the two arcs (forward, backward)
  // is tried, every simulated state must satisfy `allowed`, and the turn is refused, with
  // nothing of it laid, when neither does. UTurn pivots instead of yawing.
  void ForbidTurnsInPlace(std::function<bool(const dynamics::State&)> allowed);
  bool turns_in_place() const { return !allowed_; }

  // Confines every recorded sample from now on to where `within` holds: what is laid is judged
  // on the trajectory its commands give, not on the geometry it was aimed at. A held command
  // whose samples leave it is refused ("the move leaves ... at (x, y)") with the
  // command's segment laid; the caller, which marked where the move began, rolls back and
  // tries another way, or leaves the part out. Only samples are judged (RecordSamples), every
  // sample period; `trowel check` judges every simulator step.
  void Confine(std::function<bool(const dynamics::State&)> within);

  // Drives straight on by distance_m (≥ 0, measured along along_heading_rad: the lane's, which
  // out of a U-turn the machine is still settling onto) from whatever speed the machine has,
  // holding the line command at speed_mps, and arrives still moving: a lane that ends in a
  // U-turn. A negative speed_mps drives backwards, distance_m then measured against
  // along_heading_rad (a shuttle's lane run in reverse). The hold time comes from the surge lag
  // in closed form and one correction on the simulator.
  Moved Cruise(double distance_m, double along_heading_rad, double speed_mps, SegmentRole role,
               int pass);

  // The same, then full reverse command until the machine stops, at rest distance_m on: a lane
  // entered at speed (out of a U-turn) that ends in a turn in place.
  Moved CruiseToStop(double distance_m, double along_heading_rad, double speed_mps,
                     SegmentRole role, int pass);

  // A U-turn at speed onto the lane through lane_start with heading lane_heading_rad (about a
  // half turn from the current heading, to either side), from a lane cruised at speed_mps: full
  // reverse line command for a fixed 0.75·τ_u (which takes the way off, UTurnBrakeDistance
  // on), full yaw command for t1 while the machine rolls on, then a counter-yaw arc command for
  // t2, then the lane's line command. t1 and t2 are found by Newton's method on the simulator
  // so that, once the lags have died out under the line command, the heading is the lane's and
  // the centre on the lane's line. (Measured on the reference machine at 0.9 m spacing: the
  // turn costs about 3.4 s over an instant reversal, against about 6.4 s for stopping, turning
  // in place twice and starting again, and it stays behind the lane's end.) Commits the three
  // phases; the caller then Cruises the lane. Commits nothing and is refused when no such t1, t2
  // are found or `allowed` refuses a state along the turn or in the first seconds of the lane;
  // refused too, its phases laid, when their samples leave where the executor is confined.
  Moved UTurn(coverage::Point2 lane_start, double lane_heading_rad, double speed_mps,
              const std::function<bool(const dynamics::State&)>& allowed, SegmentRole role,
              int pass);

  // A swerve at speed: from a lane cruised at speed_mps, onto the parallel line through
  // line_point with heading line_heading_rad (at most kMaxSwerve_m aside), without stopping:
  // an arc of radius kSwerveRadius_m towards it, one of the same radius away from it, and one
  // towards it again until the yaw rate is zero (two arcs alone leave the machine yawing, and
  // the yaw lag then carries it on for metres), each at the fastest speed the diamond allows on
  // that radius (u = v_max·R/(R + L)); then the lane's line command. The three durations are
  // found by Newton's method on the simulator so that the yaw rate is zero after the third arc
  // and, once the lags have died out under the line command, the machine runs on the line (a
  // machine still settling onto its lane out of a U-turn swerves from where it is). Every
  // simulator step of the arcs and of the first τ_Ω of the line after them must satisfy
  // `allowed`. Commits the arcs; commits nothing and is refused when no such arcs are found or
  // a state is not allowed. The caller then Cruises on.
  Moved Swerve(coverage::Point2 line_point, double line_heading_rad, double speed_mps,
               const std::function<bool(const dynamics::State&)>& allowed, SegmentRole role,
               int pass);
  // How far along the lane a swerve by offset_m takes a machine in a steady cruise at speed_mps
  // before its line is within 3 cm of the new one; infinite where no swerve is found.
  double SwerveLength_m(double offset_m, double speed_mps) const;

  // Moves sideways from rest by offset_m (left positive) to the same heading, at rest again: a
  // forward pivot arc towards the side, then one back (backing up, the pivots measured wider
  // than the corridors this is for, and the search for them failed at 0.76 m). The first arc's
  // switch time is found on the simulator for the offset (the lateral slip left at the end
  // included: it dies out under the next straight move), the second's for the heading. Every
  // state must satisfy `allowed`. Commits the arcs, or lays nothing and is refused. Needs no turn
  // in place, whether those are forbidden or not.
  Moved Sidestep(double offset_m, const std::function<bool(const dynamics::State&)>& allowed,
                 SegmentRole role, int pass);

  // Lifts the machine off the slab and sets it down at rest at `to` after duration_s (> 0):
  // the way from one piece of a slab to another that no drive joins (a neck narrower than the
  // machine). The segment holds the idle command (no tilt); the samples jump from the state
  // before to one at `to`, duration_s later, with nothing between. Confined (Confine), a
  // set-down pose outside the region is refused, the segment laid.
  Moved Lift(const dynamics::State& to, double duration_s, int pass);

  // Holds another plan's segment (its command, duration, primitive and role; a lift is refused)
  // from where the machine is: a plan taken up again where it stood (PlanRest). Confined, refused
  // like any held command.
  Moved Play(const PlanSegment& segment);

  // Stands where it is for duration_s (> 0) under the idle command (no tilt: no force), in
  // `pass`: a wait of a job's schedule for a zone or pass to open. A machine still moving first
  // settles, under the same command, within the wait.
  Moved Wait(double duration_s, int pass);
  // How far the U-turn's braking phase carries a machine cruising at speed_mps.
  double UTurnBrakeDistance(double speed_mps) const;

  // What has been laid so far, to go back to (Rollback) when a move is tried and not kept.
  struct Mark {
    size_t segments = 0, samples = 0;
    dynamics::State state;
    double time_s = 0.0;
    dynamics::DiscCommand last_sample_command;  // in force from the last sample on
  };
  Mark mark() const {
    return {segments_.size(), samples_.size(), state_, time_s_,
            samples_.empty() ? dynamics::DiscCommand{} : samples_.back().command};
  }
  void Rollback(const Mark& m);

  // From now on, keeps the simulator's samples of every segment as it is held, every
  // sample_period_s (dynamics::SimulationOptions): the samples dynamics::Simulate gives when it
  // plays segments() from the start, without playing them again.
  // @throws std::invalid_argument if segments have been laid already or the period is not valid.
  void RecordSamples(double sample_period_s);
  // The recorded samples: the start, then those of each segment (empty unless recording).
  const std::vector<dynamics::Sample>& samples() const { return samples_; }

 private:
  // Holds a command for duration_s from the current state and records it; refused, the segment
  // laid, when a recorded sample leaves where the executor is confined.
  Moved Hold(const dynamics::DiscCommand& command, double duration_s, dynamics::Primitive primitive,
             SegmentRole role, int pass);
  // The three-point turn of ForbidTurnsInPlace (|angle_rad| ≤ 120°: RotateBy splits larger
  // turns; where neither arc fits, it is tried in two halves), back to
  // the line through `spot` (where the turn began: a turn in parts keeps to the first part's
  // spot). Returns nothing, laying nothing, when no version of it stays allowed; else what
  // holding it came to.
  std::optional<Moved> ThreePointTurn(double angle_rad, coverage::Point2 spot, SegmentRole role,
                                      int pass);
  // The arcs of a swerve from `from` onto the line through line_point (Swerve): their
  // durations, and how far along the line the machine is within 3 cm of it. Nothing where none
  // is found.
  struct SwerveArcs {
    dynamics::DiscCommand toward, away, line;
    double t1_s = 0.0, t2_s = 0.0, t3_s = 0.0, along_m = 0.0;
  };
  // `guess`, if given, holds the three arcs' durations to start Newton's method from.
  std::optional<SwerveArcs> SolveSwerve(const dynamics::State& from, coverage::Point2 line_point,
                                        double line_heading_rad, double speed_mps,
                                        const double* guess = nullptr) const;
  // The swerve by offset_m (rounded to the centimetre) from a steady cruise at speed_mps,
  // solved once and kept: the start of Newton's method for swerves from any state, and the
  // length SwerveLength_m gives.
  const std::optional<SwerveArcs>& SteadySwerve(double offset_m, double speed_mps) const;

  dynamics::Machine machine_;
  double step_s_;
  dynamics::State state_;
  double time_s_ = 0.0;
  std::vector<PlanSegment> segments_;
  bool recording_ = false;
  dynamics::SimulationOptions sampling_;
  std::vector<dynamics::Sample> samples_;
  // Bang-bang commands and their lags, computed once from the machine.
  dynamics::DiscCommand forward_, backward_, turn_left_, turn_right_, counter_left_, counter_right_;
  // Pivots about a disc at the diamond's edge: forward turning left (about the left disc) or
  // right, and their reverses (the same arcs driven backward).
  dynamics::DiscCommand pivot_forward_left_, pivot_forward_right_, pivot_back_left_,
      pivot_back_right_;
  mutable std::map<std::pair<long, long>, std::optional<SwerveArcs>> steady_swerves_;
  std::function<bool(const dynamics::State&)> allowed_;  // set: turns in place forbidden
  std::function<bool(const dynamics::State&)> within_;   // set: samples confined (Confine)
  double v_max_mps_ = 0.0, yaw_max_radps_ = 0.0, surge_tau_s_ = 0.0, yaw_tau_s_ = 0.0;
};

// Switch time t1 of a rest-to-rest bang-bang move of a first-order lag (time constant tau_s,
// command magnitude w) that covers `amount` (same unit as w·s); the reverse phase then lasts
// BrakeTime(t1). Exposed for tests.
double BangBangSwitchTime(double amount, double w, double tau_s);
double BangBangBrakeTime(double t1_s, double tau_s);

// The radius of a swerve's arcs (Executor::Swerve). The lags, not the radius, set how long a
// swerve takes, so the arcs are tight and slow (0.57 v_max on the reference machine): measured
// there, 0.9 m aside takes 3.4 m of lane at 0.6 m, 3.9 m at 0.8 m, 5.1 m at 1.5 m and 6.6 m at
// 3 m; of 0.6, 1.0 and 1.5 m, 0.6 m gave the fastest plans of the bundled maps with columns.
inline constexpr double kSwerveRadius_m = 0.6;
// The widest swerve (Executor::Swerve).
inline constexpr double kMaxSwerve_m = 3.0;

}  // namespace trowel::planner
