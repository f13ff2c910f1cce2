// The plan on every map, judged by the independent check; determinism; sites that cannot be
// covered everywhere.
#include "planner/plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <tuple>

#include "dynamics/steady_state.h"
#include "planner/check.h"
#include "tests/coverage/test_sites.h"
#include "tests/support/run_trowel.h"

namespace trowel::planner {
namespace {

using coverage::testing::LoadMap;
using coverage::testing::MapNames;

class PlanOnMap : public ::testing::TestWithParam<std::string> {};

// Must show: on every site in maps/, with 2 passes, `trowel check` passes (coverage ≥ 99.5 % per
// pass, no disc contact, replay within 1 cm, samples ≤ 0.1 s apart).
TEST_P(PlanOnMap, PassesTheIndependentCheck) {
  const coverage::Site site = LoadMap(GetParam());
  const Plan plan = PlanSite(site, dynamics::Machine{}, PlanOptions{});
  EXPECT_TRUE(plan.issues.empty());
  EXPECT_EQ(plan.status, PlanStatus::kComplete) << plan.status_message;
  const CheckReport r = CheckPlan(site, RecordOf(plan));
  EXPECT_TRUE(r.replay_ok);
  EXPECT_LE(r.max_replay_error_m, 0.01);
  EXPECT_TRUE(r.sampling_ok);
  EXPECT_LE(r.max_sample_spacing_s, 0.1 + 1e-9);
  EXPECT_TRUE(r.contact_ok) << r.first_violation;
  ASSERT_EQ(r.pass_coverage_ratio.size(), 2u);
  for (double ratio : r.pass_coverage_ratio) EXPECT_GE(ratio, 0.995);
  // The plan's own metrics (the planner's raster of its samples over its reachable region) and
  // the check's (its own replay, on its own rows, over the slab less the planned clearance) are
  // measured apart: they agree to within half a percent.
  EXPECT_NEAR(plan.metrics.coverage_ratio, r.coverage_ratio, 0.005);
  RecordProperty("duration_over_ideal",
                 std::to_string(plan.metrics.duration_s / plan.metrics.ideal_duration_s));
}

INSTANTIATE_TEST_SUITE_P(Maps, PlanOnMap, ::testing::ValuesIn(MapNames()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

// Every bundled map (maps/*.geojson, listed from the directory so that a new map is included),
// each in both modes.
std::vector<std::tuple<std::string, bool>> EveryMapInBothModes() {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(trowel::testing::SourcePath("maps")))
    if (entry.path().extension() == ".geojson") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  std::vector<std::tuple<std::string, bool>> cases;
  for (const std::string& name : names)
    for (const bool rotation_in_place : {true, false}) cases.emplace_back(name, rotation_in_place);
  return cases;
}

class PlanBound : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

// The lower bound is one: no complete plan takes less, and on these maps no incomplete one
// either (planned in 0.3–10 s a map and mode, 25 s in all, so one test per map and mode). It is
// positive on every (non-empty) site, and below the ideal, which a plan may beat (the narrow
// strip without rotation in place, in 0.82 of it).
TEST_P(PlanBound, NoPlanTakesLessThanTheLowerBound) {
  const auto& [map, rotation_in_place] = GetParam();
  const coverage::Site site = LoadMap(map);
  PlanOptions options;
  options.rotation_in_place = rotation_in_place;
  const Plan plan = PlanSite(site, dynamics::Machine{}, options);
  const PlanMetrics& m = plan.metrics;
  EXPECT_GT(m.lower_bound_duration_s, 0.0);
  EXPECT_GE(m.duration_s, m.lower_bound_duration_s);
  EXPECT_LT(m.lower_bound_duration_s, m.ideal_duration_s);
  EXPECT_DOUBLE_EQ(m.lower_bound_duration_s,
                   LowerBoundDuration_s(plan.machine, options.min_coverage * m.reachable_area_m2,
                                        options.passes));
  RecordProperty("duration_over_lower_bound",
                 std::to_string(m.duration_s / m.lower_bound_duration_s));
  RecordProperty("plan_status", PlanStatusName(plan.status));
}

INSTANTIATE_TEST_SUITE_P(Maps, PlanBound, ::testing::ValuesIn(EveryMapInBothModes()),
                         [](const ::testing::TestParamInfo<std::tuple<std::string, bool>>& info) {
                           return std::get<0>(info.param) +
                                  (std::get<1>(info.param) ? "" : "_without_rotation_in_place");
                         });

// The bound's arithmetic: per pass the area less the discs' standing footprint, over 2·R2 times
// the speed-sum bound; positive for any area larger than the footprint, zero for a smaller one.
TEST(CoverageFootprintOf, TouchingAndSeparatedDiscs) {
  const dynamics::Machine m;
  const coverage::Footprint f = CoverageFootprintOf(m);
  EXPECT_DOUBLE_EQ(f.disc_radius_m, 0.45);
  EXPECT_DOUBLE_EQ(f.half_spacing_m, 0.45);
  EXPECT_DOUBLE_EQ(f.swath_width_m(), 1.8);
  EXPECT_DOUBLE_EQ(f.gap_width_m(), 0.0);
  EXPECT_DOUBLE_EQ(f.reach_m(), 0.9);
  dynamics::Machine wide = m;
  wide.disc_half_spacing_m = 0.6;
  EXPECT_NEAR(CoverageFootprintOf(wide).gap_width_m(), 0.3, 1e-12);
  EXPECT_NEAR(CoverageFootprintOf(wide).swath_width_m(), 2.1, 1e-12);
}

TEST(Plan, TheLowerBoundIsTheSweepRateBound) {
  const dynamics::Machine m;
  const double rate = 2.0 * m.ring_outer_radius_m * dynamics::DiscSpeedSumBound(m);
  const double footprint = 2.0 * dynamics::kPi * m.ring_outer_radius_m * m.ring_outer_radius_m;
  EXPECT_NEAR(LowerBoundDuration_s(m, 100.0, 3), 3.0 * (100.0 - footprint) / rate, 1e-9);
  EXPECT_GT(LowerBoundDuration_s(m, footprint + 0.01, 1), 0.0);
  EXPECT_EQ(LowerBoundDuration_s(m, 0.5 * footprint, 2), 0.0);
}

// Must show: the warehouse bay (72 x 48 m, 15 columns) in at most 1.25 times the ideal.
// Measured 1.202: strips run past the columns across cells, lane ends pulled back from a column
// to a straight link, patches finished on the way, and routes round a column driven with fewer
// stops; each of those went in because the bay was 1.31 without them.
TEST(Plan, TheWarehouseBayTakesAtMostAQuarterMoreThanItsIdeal) {
  const coverage::Site site = LoadMap("warehouse_bay");
  const Plan plan = PlanSite(site, dynamics::Machine{}, PlanOptions{});
  EXPECT_LE(plan.metrics.duration_s, 1.25 * plan.metrics.ideal_duration_s);
  const CheckReport r = CheckPlan(site, RecordOf(plan));
  EXPECT_TRUE(r.contact_ok) << r.first_violation;
  for (double ratio : r.pass_coverage_ratio) EXPECT_GE(ratio, 0.995);
}

// Must show: the plain rectangle in at most 1.10 times the ideal. Measured 1.091: each
// pass drives once round the edge, then lanes that stop a reach short of it with U-turns at
// speed between them (1.246 with turns in place at the edge).
TEST(Plan, TheRectangleTakesAtMostATenthMoreThanItsIdeal) {
  const coverage::Site site = LoadMap("rectangle");
  const Plan plan = PlanSite(site, dynamics::Machine{}, PlanOptions{});
  EXPECT_LE(plan.metrics.duration_s, 1.10 * plan.metrics.ideal_duration_s);
  int arcs = 0;  // the U-turns' counter-yaw phases
  for (const PlanSegment& s : plan.segments)
    arcs += s.role == SegmentRole::kTurn && s.primitive == dynamics::Primitive::kArc;
  EXPECT_GT(arcs, 40);
  const CheckReport r = CheckPlan(site, RecordOf(plan));
  EXPECT_TRUE(r.contact_ok) << r.first_violation;
  EXPECT_TRUE(r.replay_ok);
  for (double ratio : r.pass_coverage_ratio) EXPECT_GE(ratio, 0.995);
}

// Without rotation in place: on the rectangle and on the L-shaped slab with its column (an
// edging run round the column too), the plan passes the check and no command turns tighter
// than radius L.
TEST(Plan, WithoutRotationInPlaceNoCommandTurnsOnTheSpotAndTheCheckPasses) {
  for (const char* map : {"rectangle", "l_shape"}) {
    const coverage::Site site = LoadMap(map);
    PlanOptions options;
    options.rotation_in_place = false;
    const Plan plan = PlanSite(site, dynamics::Machine{}, options);
    EXPECT_TRUE(plan.issues.empty()) << map << ": " << plan.issues.front().message;
    EXPECT_EQ(plan.status, PlanStatus::kComplete) << map << ": " << plan.status_message;
    const PlanRecord record = RecordOf(plan);
    EXPECT_FALSE(record.rotation_in_place);
    const CheckReport r = CheckPlan(site, record);
    EXPECT_TRUE(r.ok()) << map << ": " << r.first_violation;
    EXPECT_EQ(r.turns_in_place, 0) << map;
    EXPECT_GE(r.min_turn_radius_m, dynamics::Machine{}.disc_half_spacing_m * (1.0 - 1e-6));
    for (double ratio : r.pass_coverage_ratio) EXPECT_GE(ratio, 0.995) << map;
    RecordProperty(std::string(map) + "_duration_over_ideal",
                   std::to_string(plan.metrics.duration_s / plan.metrics.ideal_duration_s));
  }
}

// Without rotation in place, a corridor too narrow for a three-point turn (the narrow strip's
// admissible centres are 0.8 m wide) is shuttled: two lines along its sides, forward one way,
// backing the other, with a sidestep between them. The admissible centres stop L + R2 short of
// the strip's ends, but facing along it the machine's discs need only R2 there: the lines run on
// into the ends, off the admissible centres, and finish them (each pass 97.4 % before; 99.70 %
// measured now). Every disc still keeps the planned clearance, which the check measures on its
// own, and the plan is complete.
TEST(Plan, WithoutRotationInPlaceACorridorIsShuttledIntoItsEnds) {
  const coverage::Site site = LoadMap("narrow_strip");
  PlanOptions options;
  options.rotation_in_place = false;
  const Plan plan = PlanSite(site, dynamics::Machine{}, options);
  EXPECT_TRUE(plan.issues.empty());
  EXPECT_EQ(plan.status, PlanStatus::kComplete) << plan.status_message;
  const coverage::Region& admissible = plan.coverage.region.admissible_centres;
  // Along the strip (at 30 degrees), how far the centre went past the admissible centres' ends.
  const double c = std::cos(dynamics::kPi / 6), sn = std::sin(dynamics::kPi / 6);
  const double inf = std::numeric_limits<double>::infinity();
  double lo = inf, hi = -inf, s_lo = inf, s_hi = -inf;
  for (const auto& q : admissible.front().outer.points) {
    lo = std::min(lo, q.x_m * c + q.y_m * sn);
    hi = std::max(hi, q.x_m * c + q.y_m * sn);
  }
  for (const auto& sample : plan.trajectory) {
    const dynamics::State& q = sample.state;
    s_lo = std::min(s_lo, q.x_m * c + q.y_m * sn);
    s_hi = std::max(s_hi, q.x_m * c + q.y_m * sn);
  }
  // R2 + clearance = 0.46 m from the strip's end, not 0.91 m: 0.45 m on, less the 5 mm kept for
  // stopping.
  EXPECT_GT(lo - s_lo, 0.40);
  EXPECT_GT(s_hi - hi, 0.40);
  const CheckReport r = CheckPlan(site, RecordOf(plan));
  EXPECT_TRUE(r.replay_ok);
  EXPECT_TRUE(r.contact_ok) << r.first_violation;
  EXPECT_GE(r.min_clearance_m, 0.0095);  // planned 0.01 m, less the samples' tolerance
  EXPECT_TRUE(r.turning_ok);
  for (double ratio : r.pass_coverage_ratio) EXPECT_GT(ratio, 0.995);
  EXPECT_TRUE(r.ok()) << r.first_violation;

  // What is left (the scallops between the discs at each end, about 0.3 % of the strip) is
  // reported where more is asked: one issue per pass, how much and where, and the plan is
  // incomplete.
  options.min_coverage = 0.999;
  const Plan strict = PlanSite(site, dynamics::Machine{}, options);
  ASSERT_EQ(strict.issues.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(strict.issues[k].pass, k);
    const std::string& message = strict.issues[k].message;
    EXPECT_NE(message.find("cannot be reached without turning in place"), std::string::npos)
        << message;
    EXPECT_NE(message.find("short of the 99.90 % asked"), std::string::npos) << message;
  }
  EXPECT_EQ(strict.status, PlanStatus::kIncomplete);
  EXPECT_EQ(strict.status_message.rfind("incomplete: pass 1 covers 99.", 0), 0u)
      << strict.status_message;
}

// A slab in two pieces joined by a neck narrower than the machine: no drive joins them, so the
// piece the machine is set down on is planned, then it is lifted to the other, in both modes.
// Each sample is on one piece or the other, the lift jumps between them, and the check replays
// the plan through the lift.
TEST(Plan, ASlabInTwoPiecesIsPlannedPieceByPieceWithALiftBetween) {
  std::string error;
  const auto site = coverage::ReadSite(R"({"type": "FeatureCollection", "features": [
      {"type": "Feature", "properties": {"role": "pour", "name": "dumbbell"},
       "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [8, 0], [8, 3.5], [12, 3.5],
         [12, 0], [20, 0], [20, 8], [12, 8], [12, 4.5], [8, 4.5], [8, 8], [0, 8], [0, 0]]]}},
      {"type": "Feature", "properties": {"role": "entry", "heading_rad": 0},
       "geometry": {"type": "Point", "coordinates": [4, 2]}}]})",
                                       &error);
  ASSERT_TRUE(site) << error;
  for (const bool rotation : {true, false}) {
    SCOPED_TRACE(rotation ? "turning in place" : "without turns in place");
    PlanOptions options;
    options.passes = 1;
    options.rotation_in_place = rotation;
    const Plan plan = PlanSite(*site, dynamics::Machine{}, options);
    EXPECT_EQ(plan.metrics.lift_count, 1);
    size_t lift = plan.segments.size();
    for (size_t i = 0; i < plan.segments.size(); ++i)
      if (plan.segments[i].role == SegmentRole::kLift) lift = i;
    ASSERT_LT(lift, plan.segments.size());
    const PlanSegment& l = plan.segments[lift];
    EXPECT_GT(l.set_down.x_m, 12.0);  // set down on the far piece
    const double lift_end_s = l.start_s + l.duration_s;
    for (const dynamics::Sample& s : plan.trajectory) {
      if (s.t_s <= l.start_s + 1e-9) {
        ASSERT_LT(s.state.x_m, 8.0) << "t = " << s.t_s;
      }
      if (s.t_s >= lift_end_s - 1e-9) {
        ASSERT_GT(s.state.x_m, 12.0) << "t = " << s.t_s;
      }
      ASSERT_FALSE(s.t_s > l.start_s + 1e-9 && s.t_s < lift_end_s - 1e-9) << "sample in the air";
    }
    // Both pieces finished: most of the reachable slab, not half of it.
    EXPECT_GT(plan.metrics.passes[0].coverage_ratio, 0.95);
    const CheckReport r = CheckPlan(*site, RecordOf(plan));
    EXPECT_TRUE(r.replay_ok) << r.first_violation;
    EXPECT_TRUE(r.sampling_ok) << r.first_violation;
    EXPECT_TRUE(r.contact_ok) << r.first_violation;
    if (rotation) {
      EXPECT_EQ(plan.status, PlanStatus::kComplete) << plan.status_message;
      EXPECT_TRUE(r.ok()) << r.first_violation;
    }
  }
}

// The headland layout with an edging run round a column: on the L-shaped slab (one column) it
// measured 1.232 times the ideal, against 1.753 for the standard layout alone.
TEST(Plan, AnEdgingRunRoundAColumnMakesTheLShapedSlabFaster) {
  const coverage::Site site = LoadMap("l_shape");
  const Plan plan = PlanSite(site, dynamics::Machine{}, PlanOptions{});
  EXPECT_LE(plan.metrics.duration_s, 1.30 * plan.metrics.ideal_duration_s);
  const CheckReport r = CheckPlan(site, RecordOf(plan));
  EXPECT_TRUE(r.ok()) << r.first_violation;
}

// The flow layout: on the parking deck with holes (two openings, three drains, an embed plate),
// lanes run straight through where the small obstacles are and swerve round them at
// speed. Measured 1.480 times the ideal, against 1.692 with the other layouts alone.
TEST(Plan, LanesSwerveRoundTheSmallObstaclesOfTheDeckWithHoles) {
  const coverage::Site site = LoadMap("deck_with_holes");
  const Plan plan = PlanSite(site, dynamics::Machine{}, PlanOptions{});
  EXPECT_EQ(plan.status, PlanStatus::kComplete) << plan.status_message;
  EXPECT_LE(plan.metrics.duration_s, 1.60 * plan.metrics.ideal_duration_s);
  // A swerve is a lane's arcs: the other layouts drive lanes as straight lines only.
  const auto swerving = std::count_if(plan.segments.begin(), plan.segments.end(), [](auto& s) {
    return s.role == SegmentRole::kLane && s.primitive == dynamics::Primitive::kArc;
  });
  EXPECT_GE(swerving, 3 * 10);
  const CheckReport r = CheckPlan(site, RecordOf(plan));
  EXPECT_TRUE(r.ok()) << r.first_violation;
}

TEST(Plan, SegmentsTileTimeAndTheTrajectoryIsTheirReplay) {
  const coverage::Site site = LoadMap("rectangle");
  PlanOptions options;
  options.passes = 1;
  options.lane_speed_mps = 0.6;
  const Plan plan = PlanSite(site, dynamics::Machine{}, options);
  ASSERT_FALSE(plan.segments.empty());
  double t = 0.0;
  for (const PlanSegment& s : plan.segments) {
    EXPECT_NEAR(s.start_s, t, 1e-9);
    t += s.duration_s;
    std::string error;
    EXPECT_TRUE(dynamics::ValidateCommand(plan.machine, s.command, &error)) << error;
    if (s.role == SegmentRole::kLane && s.duration_s > 5.0) {
      // Cruising on a lane holds the lane speed.
      EXPECT_NEAR(dynamics::SteadyStateOf(plan.machine, s.command).u_mps, 0.6, 1e-9);
    }
  }
  EXPECT_NEAR(plan.metrics.duration_s, t, 1e-9);
  EXPECT_EQ(plan.trajectory.front().state.x_m, plan.start.x_m);
  EXPECT_GT(plan.metrics.lane_count, 10);
  EXPECT_EQ(plan.metrics.turn_count, plan.metrics.lane_count - 1);
}

TEST(Plan, SameInputsSamePlan) {
  const coverage::Site site = LoadMap("deck_with_holes");
  const Plan a = PlanSite(site, dynamics::Machine{}, PlanOptions{});
  const Plan b = PlanSite(site, dynamics::Machine{}, PlanOptions{});
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (size_t i = 0; i < a.segments.size(); ++i) {
    EXPECT_EQ(a.segments[i].duration_s, b.segments[i].duration_s);
    EXPECT_EQ(a.segments[i].command.theta1_rad, b.segments[i].command.theta1_rad);
  }
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  EXPECT_EQ(a.trajectory.back().state.x_m, b.trajectory.back().state.x_m);
  EXPECT_EQ(a.metrics.coverage_ratio, b.metrics.coverage_ratio);
}

// Two rooms joined by a doorway narrower than the machine: the far room is reached by a lift and
// planned in full; no cell is left unreachable.
TEST(Plan, ARoomBeyondADoorwayNarrowerThanTheMachineIsReachedByALift) {
  const coverage::Site site = coverage::testing::TwoRoomsAndANarrowDoorway();
  PlanOptions options;
  options.passes = 1;
  const Plan plan = PlanSite(site, dynamics::Machine{}, options);
  EXPECT_EQ(plan.metrics.lift_count, 1);
  for (const PlanIssue& issue : plan.issues)
    EXPECT_EQ(issue.message.find("cannot be reached"), std::string::npos) << issue.message;
  EXPECT_EQ(plan.status, PlanStatus::kComplete) << plan.status_message;
  const CheckReport r = CheckPlan(site, RecordOf(plan));
  EXPECT_TRUE(r.ok()) << r.first_violation;
}

TEST(Plan, RejectsBadOptions) {
  const coverage::Site site = LoadMap("rectangle");
  PlanOptions options;
  options.lane_speed_mps = 5.0;
  try {
    PlanSite(site, dynamics::Machine{}, options);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("lane speed 5 m/s exceeds the machine's v_max", 0), 0u)
        << e.what();
  }
  options = PlanOptions{};
  options.passes = 0;
  EXPECT_THROW(PlanSite(site, dynamics::Machine{}, options), std::invalid_argument);
  options = PlanOptions{};
  options.sample_period_s = 0.2;
  EXPECT_THROW(PlanSite(site, dynamics::Machine{}, options), std::invalid_argument);
  for (const double bad : {0.0, -0.1, 1.5, std::nan("")}) {
    options = PlanOptions{};
    options.min_coverage = bad;
    try {
      PlanSite(site, dynamics::Machine{}, options);
      FAIL() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind("plan options: min_coverage must be in (0, 1]", 0), 0u)
          << e.what();
    }
  }
}

// Found by tests/fuzz/pipeline_fuzz: with the entry on the slab's edge the plan started with a
// disc 0.45 m over the edge, and `trowel check` failed it at t = 0. An entry the machine does
// not fit at is now refused, naming it; the same site with the entry moved in plans cleanly.
TEST(Plan, AnEntryWhereTheMachineDoesNotFitIsRefused) {
  std::string error;
  const auto site = coverage::ReadSiteFile(
      trowel::testing::SourcePath("tests/data/fuzz/pipeline_entry_on_the_edge.geojson"), &error);
  ASSERT_TRUE(site) << error;
  try {
    PlanSite(*site, dynamics::Machine{}, PlanOptions{});
    FAIL() << "planned from an entry on the slab's edge";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "feature 1: entry (0, 1) is closer than the machine's reach (L + R2 = 0.9 m) to "
                 "the slab's edge or to an obstacle: set down there, a disc would be off the slab "
                 "or over the obstacle");
  }
  coverage::Site moved = *site;
  moved.entry->x_m = 1.0;
  const Plan plan = PlanSite(moved, dynamics::Machine{}, PlanOptions{});
  const CheckReport r = CheckPlan(moved, RecordOf(plan));
  EXPECT_TRUE(r.contact_ok) << r.first_violation;
  EXPECT_TRUE(r.replay_ok);
}

// Found by tests/fuzz/pipeline_fuzz: a slab smaller than the machine gave an empty plan that
// started at the origin, off the slab, and `trowel check` failed it at t = 0. Such a slab is now
// refused, naming it.
TEST(Plan, ASlabTheMachineFitsNowhereOnIsRefused) {
  std::string error;
  const auto site = coverage::ReadSiteFile(
      trowel::testing::SourcePath("tests/data/fuzz/pipeline_slab_smaller_than_the_machine.geojson"),
      &error);
  ASSERT_TRUE(site) << error;
  try {
    PlanSite(*site, dynamics::Machine{}, PlanOptions{});
    FAIL() << "planned a slab smaller than the machine";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "feature 0 (\"slab\"): the machine fits nowhere on this slab: it needs a circle "
                 "of radius L + R2 = 0.9 m clear of the slab's edge and of every obstacle (grown "
                 "by its clearance); the pour is only 0.6 x 0.6 m");
  }
}

// Found by tests/fuzz/pipeline_fuzz: on this outline (a narrow neck between reflex corners)
// CGAL's straight skeleton returned a non-simple inset however it was retried, and planning
// failed with that message. The centres are now cut out by capsules round the edges instead:
// the neck is narrower than the machine, so the far part is reached by a lift, and both are
// planned, on the slab and off nothing.
TEST(Plan, AnOutlineTheSkeletonFailsOnIsStillPlanned) {
  std::string error;
  const auto site = coverage::ReadSiteFile(
      trowel::testing::SourcePath("tests/data/fuzz/pipeline_inset_not_simple.geojson"), &error);
  ASSERT_TRUE(site) << error;
  const Plan plan = PlanSite(*site, dynamics::Machine{}, PlanOptions{});
  EXPECT_EQ(plan.coverage.region.admissible_centres.size(), 2u);  // both sides of the neck
  EXPECT_EQ(plan.metrics.lift_count, 1);                          // the far side reached by a lift
  const CheckReport r = CheckPlan(*site, RecordOf(plan));
  EXPECT_TRUE(r.contact_ok) << r.first_violation;
  EXPECT_TRUE(r.replay_ok);
  EXPECT_TRUE(r.sampling_ok);
  EXPECT_GT(plan.metrics.lane_count, 0);
}

TEST(Plan, ProgressReachesTheEndAndCanCancel) {
  const coverage::Site site = LoadMap("rectangle");
  std::vector<double> seen;
  PlanSite(site, dynamics::Machine{}, PlanOptions{}, [&](double f, const std::string&) {
    seen.push_back(f);
    return true;
  });
  ASSERT_GE(seen.size(), 4u);
  EXPECT_EQ(seen.front(), 0.0);
  EXPECT_EQ(seen.back(), 1.0);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_THROW(PlanSite(site, dynamics::Machine{}, PlanOptions{},
                        [](double f, const std::string&) { return f < 0.5; }),
               PlanCancelled);
}

}  // namespace
}  // namespace trowel::planner
