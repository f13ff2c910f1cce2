#include "planner/primitives.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "coverage/geometry.h"

namespace trowel::planner {
namespace {

using dynamics::kPi;

TEST(BangBang, ClosedFormCoversTheAmount) {
  for (double tau : {0.3, 0.73, 1.1}) {
    for (double amount : {0.01, 0.3, 1.0, 5.0, 40.0}) {
      const double w = 1.2;
      const double t1 = BangBangSwitchTime(amount, w, tau);
      const double t2 = BangBangBrakeTime(t1, tau);
      // Integrate the lag numerically: x' = v, v' = (±w − v)/τ.
      double v = 0.0, x = 0.0;
      const int n = 200000;
      for (int i = 0; i < n; ++i) {
        const double h = (t1 + t2) / n, t = (i + 0.5) * h;
        const double command = t < t1 ? w : -w;
        const double dv = (command - v) / tau * h;
        x += (v + 0.5 * dv) * h;
        v += dv;
      }
      EXPECT_NEAR(x, amount, 1e-3 * amount + 1e-6) << tau << " " << amount;
      EXPECT_NEAR(v, 0.0, 1e-3) << tau << " " << amount;
    }
  }
  EXPECT_EQ(BangBangSwitchTime(0.0, 1.0, 1.0), 0.0);
}

TEST(Executor, RotationsAndLinesEndAtRestOnTarget) {
  const dynamics::Machine m;
  Executor ex(m, dynamics::State{});
  ASSERT_TRUE(ex.Advance(12.5, dynamics::MaxSpeed(m), SegmentRole::kLane, 0));
  EXPECT_NEAR(ex.state().x_m, 12.5, 1e-7);
  EXPECT_NEAR(ex.state().y_m, 0.0, 1e-12);
  EXPECT_NEAR(ex.state().u_mps, 0.0, 1e-6);
  ASSERT_TRUE(ex.RotateTo(kPi / 2, SegmentRole::kTurn, 0));
  EXPECT_NEAR(ex.state().heading_rad, kPi / 2, 1e-8);
  EXPECT_NEAR(ex.state().omega_radps, 0.0, 1e-6);
  EXPECT_NEAR(ex.state().x_m, 12.5, 1e-7);  // turning in place does not move the centre
  ASSERT_TRUE(ex.Advance(0.9, 0.6, SegmentRole::kTurn, 0));
  EXPECT_NEAR(ex.state().y_m, 0.9, 1e-7);
  ASSERT_TRUE(ex.RotateTo(-kPi, SegmentRole::kTurn, 0));
  EXPECT_NEAR(std::fabs(coverage::WrapAngle(ex.state().heading_rad - kPi)), 0.0, 1e-8);
  ASSERT_TRUE(ex.MoveTo({-3.0, 4.0}, 0.8, SegmentRole::kTransit, 1));
  EXPECT_NEAR(ex.state().x_m, -3.0, 1e-6);
  EXPECT_NEAR(ex.state().y_m, 4.0, 1e-6);
  // The segments replayed by the simulator give the same end, and tilts stay in range.
  std::vector<dynamics::HeldCommand> schedule;
  double t = 0.0;
  for (const PlanSegment& s : ex.segments()) {
    EXPECT_NEAR(s.start_s, t, 1e-9);
    t += s.duration_s;
    EXPECT_LE(std::fabs(s.command.theta1_rad), m.tilt_limit_rad + 1e-12);
    schedule.push_back({s.command, s.duration_s});
  }
  EXPECT_NEAR(ex.time_s(), t, 1e-9);
  const auto samples = dynamics::Simulate(m, dynamics::State{}, schedule, {});
  EXPECT_EQ(samples.back().state.x_m, ex.state().x_m);
  EXPECT_EQ(samples.back().state.y_m, ex.state().y_m);
  EXPECT_EQ(ex.segments().back().pass, 1);
}

TEST(Executor, LaneSpeedIsHeldWhileCruising) {
  const dynamics::Machine m;
  Executor ex(m, dynamics::State{});
  ASSERT_TRUE(ex.Advance(20.0, 0.5, SegmentRole::kLane, 0));
  ASSERT_EQ(ex.segments().size(), 3u);  // accelerate, cruise, brake
  const dynamics::SteadyMotion cruise = dynamics::SteadyStateOf(m, ex.segments()[1].command);
  EXPECT_NEAR(cruise.u_mps, 0.5, 1e-12);
  EXPECT_EQ(cruise.primitive, dynamics::Primitive::kLine);
  // Mid-cruise the machine is at the lane speed.
  const auto at = dynamics::Propagate(m, dynamics::State{}, ex.segments()[0].command,
                                      ex.segments()[0].duration_s);
  EXPECT_NEAR(at.u_mps, 0.5, 1e-6);
  EXPECT_NEAR(ex.state().x_m, 20.0, 1e-7);
  // Rest to rest at cruise speed takes longer than at full speed.
  Executor fast(m, dynamics::State{});
  ASSERT_TRUE(fast.Advance(20.0, dynamics::MaxSpeed(m), SegmentRole::kLane, 0));
  EXPECT_LT(fast.time_s(), ex.time_s());
}

// A long rest-to-rest move costs the kinematic time plus 2·ln 2·τ ≈ 1.39 τ: the price of one stop
// (docs/design.md, "Routes", measured the same 1.39 τ).
TEST(Executor, RestToRestCostsTwoLnTwoTimeConstants) {
  const dynamics::Machine m;
  Executor ex(m, dynamics::State{});
  ASSERT_TRUE(ex.Advance(8.0, dynamics::MaxSpeed(m), SegmentRole::kLane, 0));
  const double tau = dynamics::TimeConstantsOf(m, ex.segments()[0].command).surge_s;
  EXPECT_NEAR(ex.time_s(), 8.0 / dynamics::MaxSpeed(m) + 2.0 * std::log(2.0) * tau, 1e-4);
}

// Out of a U-turn the machine settles onto the next lane: a lane 0.9 m over, run back, is driven
// on its line with its heading, and the turn stays behind the lane's end. It costs less than
// stopping at the lane end and turning in place twice (the pivot turn), measured here on the same
// two lanes, and it is refused, with nothing committed, where it would leave the allowed region.
TEST(Executor, AUTurnAtSpeedLandsOnTheNextLaneFasterThanAPivotTurn) {
  const dynamics::Machine m;
  const double v = dynamics::MaxSpeed(m);
  Executor ex(m, dynamics::State{});
  ASSERT_TRUE(ex.Cruise(20.0 - ex.UTurnBrakeDistance(v), 0.0, v, SegmentRole::kLane, 0));
  EXPECT_NEAR(ex.state().u_mps, v, 1e-3);  // still cruising
  const Executor::Mark lane_end = ex.mark();
  double furthest = -1e9;
  ASSERT_TRUE(ex.UTurn(
      {20.0, 0.9}, kPi, v,
      [&](const dynamics::State& s) {
        furthest = std::max(furthest, s.x_m);
        return true;
      },
      SegmentRole::kTurn, 0));
  EXPECT_LT(furthest, 20.05);  // it brakes first, so it barely passes the lane's end
  ASSERT_TRUE(ex.CruiseToStop(ex.state().x_m - 0.0, kPi, v, SegmentRole::kLane, 0));
  EXPECT_NEAR(ex.state().x_m, 0.0, 0.01);
  EXPECT_NEAR(ex.state().y_m, 0.9, 0.03);
  EXPECT_NEAR(coverage::WrapAngle(ex.state().heading_rad - kPi), 0.0, 3e-3);
  EXPECT_NEAR(ex.state().u_mps, 0.0, 1e-3);
  const double with_uturn = ex.time_s();

  Executor pivot(m, dynamics::State{});
  ASSERT_TRUE(pivot.Advance(20.0, v, SegmentRole::kLane, 0));
  ASSERT_TRUE(pivot.RotateTo(kPi / 2, SegmentRole::kTurn, 0));
  ASSERT_TRUE(pivot.Advance(0.9, v, SegmentRole::kTurn, 0));
  ASSERT_TRUE(pivot.RotateTo(kPi, SegmentRole::kTurn, 0));
  ASSERT_TRUE(pivot.Advance(20.0, v, SegmentRole::kLane, 0));
  EXPECT_LT(with_uturn, pivot.time_s() - 2.0);

  // Refused: nothing beyond x = 19.9 is allowed, and the turn needs a little more.
  ex.Rollback(lane_end);
  const size_t segments = ex.segments().size();
  EXPECT_FALSE(ex.UTurn(
      {20.0, 0.9}, kPi, v, [](const dynamics::State& s) { return s.x_m < 19.9; },
      SegmentRole::kTurn, 0));
  EXPECT_EQ(ex.segments().size(), segments);
  EXPECT_EQ(ex.state().x_m, lane_end.state.x_m);
}

// With turns in place forbidden, a turn is a three-point turn: the machine ends facing the new
// way and, once the lateral slip it leaves has died out, on the line through the spot it turned
// at; no command drives the discs' centres opposite ways (steady turn radius at least L).
TEST(Executor, WithoutTurnsInPlaceATurnIsAThreePointTurnOnTheSpot) {
  const dynamics::Machine m;
  const double v = dynamics::MaxSpeed(m), L = m.disc_half_spacing_m;
  auto anywhere = [](const dynamics::State&) { return true; };
  for (const double angle : {0.5 * kPi, -0.5 * kPi, 0.75 * kPi, kPi, 0.01}) {
    Executor ex(m, dynamics::State{});
    ex.ForbidTurnsInPlace(anywhere);
    EXPECT_FALSE(ex.turns_in_place());
    ASSERT_TRUE(ex.RotateBy(angle, SegmentRole::kTurn, 0));
    EXPECT_NEAR(coverage::WrapAngle(ex.state().heading_rad - angle), 0.0, 1e-4) << angle;
    EXPECT_NEAR(ex.state().u_mps, 0.0, 1e-6);
    ASSERT_TRUE(ex.Advance(5.0, v, SegmentRole::kLane, 0));
    const double c = std::cos(angle), sn = std::sin(angle);
    const double x = ex.state().x_m, y = ex.state().y_m;
    EXPECT_NEAR(-sn * x + c * y, 0.0, 0.01) << angle;  // on the line through the spot
    // Along it, where a turn below 2° is the arc alone, which moves the centre on a little.
    EXPECT_NEAR(c * x + sn * y, 5.0, std::fabs(angle) < 0.035 ? 0.03 : 0.01) << angle;
    for (const PlanSegment& s : ex.segments())
      EXPECT_GE(std::fabs(dynamics::SteadyStateOf(m, s.command).radius_m), L * (1.0 - 1e-6));
  }
  // Turning in place, the same turn has radius 0.
  Executor free(m, dynamics::State{});
  ASSERT_TRUE(free.RotateBy(0.5 * kPi, SegmentRole::kTurn, 0));
  EXPECT_EQ(dynamics::SteadyStateOf(m, free.segments().front().command).radius_m, 0.0);

  // In a corner: the machine faces the wall x = 0, with the wall y = 0 on its right, and turns
  // left along it without a state past either wall.
  Executor corner(m, dynamics::State{});
  corner.ForbidTurnsInPlace(
      [](const dynamics::State& s) { return s.x_m <= 1e-3 && s.y_m >= -1e-3; });
  ASSERT_TRUE(corner.RotateBy(0.5 * kPi, SegmentRole::kTurn, 0));
  EXPECT_NEAR(corner.state().heading_rad, 0.5 * kPi, 1e-4);
  EXPECT_LE(corner.state().x_m, 1e-3);
  EXPECT_GE(corner.state().y_m, -1e-3);

  // No room: within 3 cm of the spot no three-point turn fits, and nothing is laid.
  Executor cramped(m, dynamics::State{});
  cramped.ForbidTurnsInPlace(
      [](const dynamics::State& s) { return std::hypot(s.x_m, s.y_m) < 0.03; });
  const Moved refused = cramped.RotateBy(0.5 * kPi, SegmentRole::kTurn, 0);
  EXPECT_FALSE(refused);
  EXPECT_NE(refused.why().find("no three-point turn"), std::string::npos) << refused.why();
  EXPECT_TRUE(cramped.segments().empty());  // nothing of the refused turn is laid
  EXPECT_THROW(cramped.ForbidTurnsInPlace({}), std::invalid_argument);
}

// Without turns in place the U-turn pivots about the inner disc instead of yawing on the spot;
// it still lands on the next lane.
TEST(Executor, WithoutTurnsInPlaceAUTurnPivotsOntoTheNextLane) {
  const dynamics::Machine m;
  const double v = dynamics::MaxSpeed(m), L = m.disc_half_spacing_m;
  auto anywhere = [](const dynamics::State&) { return true; };
  Executor ex(m, dynamics::State{});
  ex.ForbidTurnsInPlace(anywhere);
  ASSERT_TRUE(ex.Cruise(20.0 - ex.UTurnBrakeDistance(v), 0.0, v, SegmentRole::kLane, 0));
  ASSERT_TRUE(ex.UTurn({20.0, 0.9}, kPi, v, anywhere, SegmentRole::kTurn, 0));
  ASSERT_TRUE(ex.CruiseToStop(ex.state().x_m, kPi, v, SegmentRole::kLane, 0));
  EXPECT_NEAR(ex.state().x_m, 0.0, 0.01);
  EXPECT_NEAR(ex.state().y_m, 0.9, 0.03);
  EXPECT_NEAR(coverage::WrapAngle(ex.state().heading_rad - kPi), 0.0, 3e-3);
  for (const PlanSegment& s : ex.segments())
    EXPECT_GE(std::fabs(dynamics::SteadyStateOf(m, s.command).radius_m), L * (1.0 - 1e-6));
}

// A sidestep moves the machine onto a parallel line without turning in place: two pivot arcs,
// the heading the same again, and the centre on the new line once the slip has died out.
TEST(Executor, ASidestepEndsOnAParallelLine) {
  const dynamics::Machine m;
  const double v = dynamics::MaxSpeed(m), L = m.disc_half_spacing_m;
  for (const double offset : {0.76, -0.76, 0.3}) {
    Executor ex(m, dynamics::State{});
    double lowest = 0.0, highest = 0.0;
    ASSERT_TRUE(ex.Sidestep(
        offset,
        [&](const dynamics::State& s) {
          lowest = std::min(lowest, s.y_m);
          highest = std::max(highest, s.y_m);
          return true;
        },
        SegmentRole::kTurn, 0));
    EXPECT_NEAR(coverage::WrapAngle(ex.state().heading_rad), 0.0, 1e-5);
    EXPECT_LE(highest, std::max(0.0, offset) + 1e-3);  // never past the new line
    EXPECT_GE(lowest, std::min(0.0, offset) - 1e-3);
    ASSERT_TRUE(ex.Advance(5.0, v, SegmentRole::kLane, 0));
    EXPECT_NEAR(ex.state().y_m, offset, 2e-3) << offset;
    for (const PlanSegment& s : ex.segments())
      EXPECT_GE(std::fabs(dynamics::SteadyStateOf(m, s.command).radius_m), L * (1.0 - 1e-6));
  }
  // Refused where the machine may not go: nothing laid.
  Executor ex(m, dynamics::State{});
  EXPECT_FALSE(ex.Sidestep(
      0.76, [](const dynamics::State& s) { return s.x_m < 0.5; }, SegmentRole::kTurn, 0));
  EXPECT_TRUE(ex.segments().empty());
}

TEST(Executor, CruisesCoverTheirDistanceFromAnySpeed) {
  const dynamics::Machine m;
  const double v = dynamics::MaxSpeed(m);
  Executor ex(m, dynamics::State{});
  ASSERT_TRUE(ex.Cruise(7.0, 0.0, 0.8, SegmentRole::kLane, 0));  // from rest
  EXPECT_NEAR(ex.state().x_m, 7.0, 1e-4);
  EXPECT_GT(ex.state().u_mps, 0.5);
  ASSERT_TRUE(ex.Cruise(5.0, 0.0, v, SegmentRole::kLane, 0));  // from 0.8 m/s up to v_max
  EXPECT_NEAR(ex.state().x_m, 12.0, 1e-4);
  ASSERT_TRUE(
      ex.CruiseToStop(6.0, 0.0, 0.5, SegmentRole::kLane, 0));  // down to 0.5 m/s, then brake
  EXPECT_NEAR(ex.state().x_m, 18.0, 1e-3);
  EXPECT_NEAR(ex.state().u_mps, 0.0, 1e-4);
  {
    // Backwards from rest, then on backwards at full speed.
    Executor back = ex;
    ASSERT_TRUE(back.Cruise(6.0, 0.0, -0.8, SegmentRole::kLane, 0));
    EXPECT_NEAR(back.state().x_m, 12.0, 1e-4);
    EXPECT_LT(back.state().u_mps, -0.5);
    ASSERT_TRUE(back.Cruise(4.0, 0.0, -v, SegmentRole::kLane, 0));
    EXPECT_NEAR(back.state().x_m, 8.0, 1e-4);
  }
  const Executor::Mark stopped = ex.mark();
  ASSERT_TRUE(ex.RotateBy(1.0, SegmentRole::kTurn, 0));
  ex.Rollback(stopped);
  EXPECT_EQ(ex.segments().size(), stopped.segments);
  EXPECT_EQ(ex.state().heading_rad, stopped.state.heading_rad);
  EXPECT_EQ(ex.time_s(), stopped.time_s);
}

// Recorded samples are those of simulating the laid segments from the start, bit for bit.
TEST(Executor, RecordedSamplesAreTheSimulationOfItsSegments) {
  const dynamics::Machine m;
  const dynamics::State start{2.0, -1.0, 0.3, 0.0, 0.0, 0.0};
  Executor ex(m, start);
  ex.RecordSamples(0.1);
  ASSERT_TRUE(ex.Advance(7.3, dynamics::MaxSpeed(m), SegmentRole::kLane, 0));
  ASSERT_TRUE(ex.RotateBy(2.0 * kPi, SegmentRole::kTurn, 0));
  ASSERT_TRUE(ex.MoveTo({-3.0, 4.0}, 0.6, SegmentRole::kTransit, 1));
  std::vector<dynamics::HeldCommand> schedule;
  for (const PlanSegment& s : ex.segments()) schedule.push_back({s.command, s.duration_s});
  const auto whole = dynamics::Simulate(m, start, schedule, {0.01, 0.1});
  ASSERT_EQ(ex.samples().size(), whole.size());
  for (size_t i = 0; i < whole.size(); ++i) {
    EXPECT_EQ(ex.samples()[i].t_s, whole[i].t_s) << i;
    EXPECT_EQ(ex.samples()[i].state.x_m, whole[i].state.x_m) << i;
    EXPECT_EQ(ex.samples()[i].state.y_m, whole[i].state.y_m) << i;
    EXPECT_EQ(ex.samples()[i].state.heading_rad, whole[i].state.heading_rad) << i;
    EXPECT_EQ(ex.samples()[i].state.omega_radps, whole[i].state.omega_radps) << i;
    EXPECT_EQ(ex.samples()[i].command.theta1_rad, whole[i].command.theta1_rad) << i;
  }
  EXPECT_EQ(ex.samples().back().state.x_m, ex.state().x_m);
  // Recording starts with the first segment or not at all.
  EXPECT_THROW(ex.RecordSamples(0.1), std::invalid_argument);
  Executor fresh(m, start);
  EXPECT_THROW(fresh.RecordSamples(0.015), std::invalid_argument);  // not a multiple of the step
}

TEST(Executor, RejectsBadMoves) {
  const dynamics::Machine m;
  Executor ex(m, dynamics::State{});
  EXPECT_THROW((void)ex.Advance(-1.0, 0.5, SegmentRole::kLane, 0), std::invalid_argument);
  EXPECT_THROW((void)ex.Advance(1.0, 5.0, SegmentRole::kLane, 0), std::invalid_argument);
  dynamics::Machine bad;
  bad.mass_kg = -1;
  EXPECT_THROW(Executor(bad, dynamics::State{}), std::invalid_argument);
}

// Confined, a move whose samples leave the region is refused, its segment laid, and a rollback
// to the mark taken before it takes it back whole.
TEST(Executor, AMoveLeavingWhereItIsConfinedIsRefusedAndRolledBack) {
  const dynamics::Machine m;
  Executor ex(m, dynamics::State{});
  ex.RecordSamples(0.1);
  ex.Confine([](const dynamics::State& s) { return s.x_m < 3.0; });
  ASSERT_TRUE(ex.Advance(2.0, dynamics::MaxSpeed(m), SegmentRole::kLane, 0));
  const Executor::Mark before = ex.mark();
  const Moved too_far = ex.Advance(5.0, dynamics::MaxSpeed(m), SegmentRole::kLane, 0);
  EXPECT_FALSE(too_far);
  EXPECT_NE(too_far.why().find("leaves the admissible centres"), std::string::npos)
      << too_far.why();
  EXPECT_GT(ex.segments().size(), before.segments);
  ex.Rollback(before);
  EXPECT_EQ(ex.segments().size(), before.segments);
  EXPECT_EQ(ex.samples().size(), before.samples);
  EXPECT_NEAR(ex.state().x_m, 2.0, 1e-3);
}

// A swerve at speed lands on the parallel line, heading unchanged, for offsets up to two
// lanes either side, in a few metres of lane and a few seconds more than running straight.
// (Measured on the reference machine: 1.8 m of lane for 0.15 m aside, 3.4 m for 0.9 m, 4.0 m for
// 2 m; 0.9 to 4.0 s lost.)
TEST(Executor, ASwerveAtSpeedLandsOnTheParallelLine) {
  const dynamics::Machine m;
  const double v = dynamics::MaxSpeed(m);
  for (const double offset : {-2.0, -0.9, -0.3, -0.05, 0.05, 0.15, 0.6, 1.3, 2.0}) {
    Executor ex(m, dynamics::State{});
    ASSERT_TRUE(ex.Cruise(10.0, 0.0, v, SegmentRole::kLane, 0));
    const double x0 = ex.state().x_m, t0 = ex.time_s();
    const auto anywhere = [](const dynamics::State&) { return true; };
    ASSERT_TRUE(ex.Swerve({0.0, offset}, 0.0, v, anywhere, SegmentRole::kLane, 0)) << offset;
    ASSERT_TRUE(ex.Cruise(15.0, 0.0, v, SegmentRole::kLane, 0));
    EXPECT_NEAR(ex.state().y_m, offset, 5e-3) << offset;
    EXPECT_NEAR(ex.state().heading_rad, 0.0, 1e-3) << offset;
    const double lost_s = (ex.time_s() - t0) - (ex.state().x_m - x0) / v;
    EXPECT_LT(lost_s, 4.5) << offset;
    EXPECT_LT(ex.SwerveLength_m(offset, v), 4.5) << offset;
  }
}

// A swerve whose path leaves where it is allowed is refused and lays nothing.
TEST(Executor, ASwerveWithoutRoomIsRefusedAndLaysNothing) {
  const dynamics::Machine m;
  const double v = dynamics::MaxSpeed(m);
  Executor ex(m, dynamics::State{});
  ASSERT_TRUE(ex.Cruise(10.0, 0.0, v, SegmentRole::kLane, 0));
  const size_t segments = ex.segments().size();
  const auto below_half_a_metre = [](const dynamics::State& q) { return q.y_m < 0.5; };
  const Moved m1 = ex.Swerve({0.0, 0.9}, 0.0, v, below_half_a_metre, SegmentRole::kLane, 0);
  EXPECT_FALSE(m1);
  EXPECT_FALSE(m1.why().empty());
  EXPECT_EQ(ex.segments().size(), segments);
  EXPECT_FALSE(ex.Swerve({0.0, 3.5}, 0.0, v, below_half_a_metre, SegmentRole::kLane, 0));
  EXPECT_EQ(ex.segments().size(), segments);
}

}  // namespace
}  // namespace trowel::planner
