// Routes in OMPL: the trowel state space, the exact validity checker and motion validator, and
// the visibility-graph search as an ompl::base::Planner. All OMPL-facing route code is here
// (OMPL 2.0 changes some signatures; keep the surface small).
//
// OMPL 1.5.2 pitfalls handled (docs/design.md, "Routes"): the log level is WARN; PlannerStatus
// is compared with EXACT_SOLUTION (it converts to true for approximate solutions too); the
// motion validator is exact, never OMPL's default discrete one at 1 % of the extent; the planner
// has no time budget (the search is finite and exact), so results do not depend on timing; no
// random numbers are drawn.
#include "planner/internal/ompl_routes.h"

#include <ompl/base/Goal.h>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/Planner.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalRegion.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/util/Console.h>
#include <ompl/util/Exception.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <memory>
#include <mutex>
#include <sstream>
#include <utility>
#include <vector>

namespace trowel::planner::internal {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

constexpr double kPi = 3.14159265358979323846;

void QuietOmpl() {
  static std::once_flag once;
  std::call_once(once, [] { ompl::msg::setLogLevel(ompl::msg::LOG_WARN); });
}

// Into [-π, π), the range OMPL's SO2 bounds accept (π itself fails satisfiesBounds).
double WrapHeading(double h) {
  const double wrapped = coverage::WrapAngle(h);
  return wrapped == kPi ? -kPi : wrapped;
}

coverage::Pose2 PoseOf(const ob::State* s) {
  const auto* se2 = s->as<ob::SE2StateSpace::StateType>();
  return {se2->getX(), se2->getY(), se2->getYaw()};
}

void SetPose(ob::State* s, const coverage::Pose2& p) {
  auto* se2 = s->as<ob::SE2StateSpace::StateType>();
  se2->setXY(p.x_m, p.y_m);
  se2->setYaw(WrapHeading(p.heading_rad));
}

// The three phases of the stop-turn-go motion between two poses.
struct Phases {
  double turn1_rad = 0.0, bearing_rad = 0.0, length_m = 0.0, turn2_rad = 0.0;
};
// Positions closer than this are one position: the metric jumps by up to two half turns between
// coincident and barely distinct positions (the bearing of a nanometre step is arbitrary), and
// rounding in interpolation must not trigger that.
constexpr double kSamePosition_m = 1e-9;

Phases PhasesOf(const coverage::Pose2& a, const coverage::Pose2& b) {
  Phases p;
  p.length_m = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
  p.bearing_rad =
      p.length_m > kSamePosition_m ? std::atan2(b.y_m - a.y_m, b.x_m - a.x_m) : a.heading_rad;
  p.turn1_rad = coverage::WrapAngle(p.bearing_rad - a.heading_rad);
  p.turn2_rad = coverage::WrapAngle(b.heading_rad - p.bearing_rad);
  return p;
}

// SE2 with the stop-turn-go time as its distance: rotate onto the bearing at Ω_max, drive at
// v_max, rotate onto the target heading (Balkcom & Mason 2002: lines and turns about the centre
// are the time-optimal primitives of a bounded-speed differential drive). Driving is forward
// only, so the distance is not symmetric (from a to b straight ahead costs no turn, back from b
// to a costs two half turns) nor a metric: we say so, as OMPL's Dubins space does, and none of
// our code relies on symmetric nearest-neighbour structures.
class TrowelStateSpace : public ob::SE2StateSpace {
 public:
  TrowelStateSpace(double speed_mps, double yaw_rate_radps)
      : speed_mps_(speed_mps), yaw_rate_radps_(yaw_rate_radps) {
    setName("Trowel" + getName());
  }

  double distance(const ob::State* a, const ob::State* b) const override {
    return TrowelSpaceDistance(PoseOf(a), PoseOf(b), speed_mps_, yaw_rate_radps_);
  }

  void interpolate(const ob::State* from, const ob::State* to, double t,
                   ob::State* state) const override {
    SetPose(state,
            TrowelSpaceInterpolate(PoseOf(from), PoseOf(to), t, speed_mps_, yaw_rate_radps_));
  }

  bool hasSymmetricDistance() const override { return false; }
  bool hasSymmetricInterpolate() const override { return false; }
  bool isMetricSpace() const override { return false; }

  // The longest stop-turn-go time within the bounds: across the diagonal with two half turns.
  double getMaximumExtent() const override {
    const ob::RealVectorBounds& b = getBounds();
    const double diagonal = std::hypot(b.high[0] - b.low[0], b.high[1] - b.low[1]);
    return diagonal / speed_mps_ + 2.0 * kPi / yaw_rate_radps_;
  }

  double speed_mps() const { return speed_mps_; }
  double yaw_rate_radps() const { return yaw_rate_radps_; }

 private:
  double speed_mps_;
  double yaw_rate_radps_;
};

bool IsEndPoint(const std::vector<coverage::Point2>& ends, const coverage::Pose2& p) {
  return std::any_of(ends.begin(), ends.end(),
                     [&](const coverage::Point2& e) { return e.x_m == p.x_m && e.y_m == p.y_m; });
}

// A state is valid when its centre is inside the admissible region with the route clearance,
// or is one of the query's end points (which may lie nearer the boundary, see routes.h).
// Headings do not matter: the admissible region is heading-independent (routes.h).
class ClearanceValidityChecker : public ob::StateValidityChecker {
 public:
  ClearanceValidityChecker(ob::SpaceInformation* si, const RouteGraph& graph,
                           std::vector<coverage::Point2> ends)
      : ob::StateValidityChecker(si), graph_(graph), ends_(std::move(ends)) {}

  bool isValid(const ob::State* state) const override {
    const coverage::Pose2 p = PoseOf(state);
    const coverage::Point2 c{p.x_m, p.y_m};
    if (!graph_.index().Inside(c)) return false;
    const double clearance = graph_.index().Clearance(c);
    return clearance >= graph_.clearance_m() ||
           (IsEndPoint(ends_, p) && clearance >= kMinClearance_m);
  }

  double clearance(const ob::State* state) const override {
    const coverage::Pose2 p = PoseOf(state);
    return graph_.index().Clearance({p.x_m, p.y_m});
  }

 private:
  const RouteGraph& graph_;
  std::vector<coverage::Point2> ends_;
};

// The exact motion validator. The trowel space moves the centre along the straight segment
// between the two states (the rotations happen in place, always admissible), so a motion is
// valid iff that segment keeps EndThreshold from the boundary: a closed-form segment test, not
// OMPL's default sampling at a resolution.
class ExactMotionValidator : public ob::MotionValidator {
 public:
  ExactMotionValidator(ob::SpaceInformation* si, const RouteGraph& graph)
      : ob::MotionValidator(si), graph_(graph) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const bool ok = si_->isValid(s2) && Clear(PoseOf(s1), PoseOf(s2));
    ok ? ++valid_ : ++invalid_;
    return ok;
  }

  // On failure, bisects the translation for the last valid state (to 1e-9 of the motion).
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    if (checkMotion(s1, s2)) return true;
    const coverage::Pose2 a = PoseOf(s1), b = PoseOf(s2);
    double lo = 0.0, hi = 1.0;
    for (int k = 0; k < 30; ++k) {
      const double mid = 0.5 * (lo + hi);
      const coverage::Pose2 m{a.x_m + mid * (b.x_m - a.x_m), a.y_m + mid * (b.y_m - a.y_m), 0.0};
      (graph_.index().Inside({m.x_m, m.y_m}) && Clear(a, m) ? lo : hi) = mid;
    }
    last_valid.second = lo;
    if (last_valid.first != nullptr) {
      const coverage::Pose2 m{a.x_m + lo * (b.x_m - a.x_m), a.y_m + lo * (b.y_m - a.y_m),
                              PhasesOf(a, b).bearing_rad};
      SetPose(last_valid.first, m);
    }
    return false;
  }

 private:
  bool Clear(const coverage::Pose2& a, const coverage::Pose2& b) const {
    const coverage::Point2 p{a.x_m, a.y_m}, q{b.x_m, b.y_m};
    const BoundaryIndex& index = graph_.index();
    const double threshold = std::min(EndThreshold(index, graph_.clearance_m(), p),
                                      EndThreshold(index, graph_.clearance_m(), q));
    return threshold >= kMinClearance_m * (1.0 - 1e-9) && index.Inside(p) &&
           index.SegmentClear(p, q, threshold);
  }

  const RouteGraph& graph_;
};

// Goal: a centre position, any heading (routes whose goal heading does not matter).
class PositionGoal : public ob::GoalRegion {
 public:
  PositionGoal(const ob::SpaceInformationPtr& si, coverage::Point2 position)
      : ob::GoalRegion(si), position_(position) {
    setThreshold(1e-9);
  }
  double distanceGoal(const ob::State* st) const override {
    const coverage::Pose2 p = PoseOf(st);
    return std::hypot(p.x_m - position_.x_m, p.y_m - position_.y_m);
  }
  coverage::Point2 position() const { return position_; }

 private:
  coverage::Point2 position_;
};

// The exact search of routes.h as an OMPL planner: A* over (corner, incoming direction) states
// of the tangent visibility graph, with the trowel space's speed and yaw rate. Accepts a
// GoalState (heading matters) or a PositionGoal. It ignores the termination condition: the
// search is finite (milliseconds) and stopping it early would make results timing-dependent.
class VisibilityGraphPlanner : public ob::Planner {
 public:
  VisibilityGraphPlanner(const ob::SpaceInformationPtr& si, const RouteGraph& graph)
      : ob::Planner(si, "TrowelVisibilityGraph"), graph_(graph) {
    specs_.approximateSolutions = false;
    specs_.optimizingPaths = true;
    specs_.directed = true;
    specs_.recognizedGoal = ob::GOAL_REGION;
  }

  using ob::Planner::solve;
  ob::PlannerStatus solve(const ob::PlannerTerminationCondition& /*ptc*/) override {
    checkValidity();
    const ob::State* start_state = pis_.nextStart();
    if (start_state == nullptr) return ob::PlannerStatus::INVALID_START;
    const auto* space = si_->getStateSpace()->as<TrowelStateSpace>();

    RouteQuery query;
    const coverage::Pose2 start = PoseOf(start_state);
    query.start = {start.x_m, start.y_m};
    query.start_heading_rad = start.heading_rad;
    const ob::Goal* goal = pdef_->getGoal().get();
    if (const auto* state_goal = dynamic_cast<const ob::GoalState*>(goal)) {
      const coverage::Pose2 g = PoseOf(state_goal->getState());
      query.goal = {g.x_m, g.y_m};
      query.goal_heading_rad = g.heading_rad;
    } else if (const auto* position_goal = dynamic_cast<const PositionGoal*>(goal)) {
      query.goal = position_goal->position();
    } else {
      return ob::PlannerStatus::UNRECOGNIZED_GOAL_TYPE;
    }
    const BoundaryIndex& index = graph_.index();
    query.start_threshold_m = EndThreshold(index, graph_.clearance_m(), query.start);
    query.goal_threshold_m = EndThreshold(index, graph_.clearance_m(), query.goal);
    query.speed_mps = space->speed_mps();
    query.yaw_rate_radps = space->yaw_rate_radps();

    const RouteSearchResult found = graph_.Search(query);
    // OMPL 1.5 has no INFEASIBLE status; ABORT is "no solution for some other reason": here the
    // exact search proved that the graph holds none.
    if (!found.found) return ob::PlannerStatus::ABORT;

    auto path = std::make_shared<og::PathGeometric>(si_);
    ob::State* s = si_->allocState();
    SetPose(s, start);
    path->append(s);
    for (size_t k = 1; k < found.waypoints.size(); ++k) {
      const coverage::Point2 a = found.waypoints[k - 1], b = found.waypoints[k];
      if (a.x_m == b.x_m && a.y_m == b.y_m) continue;
      SetPose(s, {b.x_m, b.y_m, std::atan2(b.y_m - a.y_m, b.x_m - a.x_m)});
      path->append(s);
    }
    if (query.goal_heading_rad) {
      SetPose(s, {query.goal.x_m, query.goal.y_m, *query.goal_heading_rad});
      path->append(s);
    }
    si_->freeState(s);
    pdef_->addSolutionPath(path, false, 0.0, getName());
    return ob::PlannerStatus::EXACT_SOLUTION;
  }

 private:
  const RouteGraph& graph_;
};

std::shared_ptr<TrowelStateSpace> MakeSpace(const coverage::Box2& box, double speed_mps,
                                            double yaw_rate_radps) {
  auto space = std::make_shared<TrowelStateSpace>(speed_mps, yaw_rate_radps);
  ob::RealVectorBounds bounds(2);
  if (box.empty) {
    bounds.setLow(-1.0);
    bounds.setHigh(1.0);
  } else {
    bounds.setLow(0, box.min_x_m - 1.0);
    bounds.setHigh(0, box.max_x_m + 1.0);
    bounds.setLow(1, box.min_y_m - 1.0);
    bounds.setHigh(1, box.max_y_m + 1.0);
  }
  space->setBounds(bounds);
  return space;
}

std::shared_ptr<ob::SpaceInformation> MakeSpaceInformation(const RouteGraph& graph,
                                                           double speed_mps, double yaw_rate_radps,
                                                           std::vector<coverage::Point2> ends) {
  auto si = std::make_shared<ob::SpaceInformation>(
      MakeSpace(graph.index().bounds(), speed_mps, yaw_rate_radps));
  // Raw-pointer constructors: the checker and validator live in si, so a shared_ptr back to
  // it would be a cycle.
  si->setStateValidityChecker(
      std::make_shared<ClearanceValidityChecker>(si.get(), graph, std::move(ends)));
  si->setMotionValidator(std::make_shared<ExactMotionValidator>(si.get(), graph));
  si->setup();
  return si;
}

}  // namespace

double TrowelSpaceDistance(const coverage::Pose2& a, const coverage::Pose2& b, double speed_mps,
                           double yaw_rate_radps) {
  const Phases p = PhasesOf(a, b);
  return (std::fabs(p.turn1_rad) + std::fabs(p.turn2_rad)) / yaw_rate_radps +
         p.length_m / speed_mps;
}

coverage::Pose2 TrowelSpaceInterpolate(const coverage::Pose2& a, const coverage::Pose2& b, double t,
                                       double speed_mps, double yaw_rate_radps) {
  if (t <= 0.0) return a;
  if (t >= 1.0) return b;
  const Phases p = PhasesOf(a, b);
  const double t1 = std::fabs(p.turn1_rad) / yaw_rate_radps;
  const double t2 = p.length_m / speed_mps;
  const double t3 = std::fabs(p.turn2_rad) / yaw_rate_radps;
  const double tau = t * (t1 + t2 + t3);
  if (tau <= t1 && t1 > 0.0)
    return {a.x_m, a.y_m, WrapHeading(a.heading_rad + p.turn1_rad * tau / t1)};
  if (tau <= t1 + t2 && t2 > 0.0) {
    const double f = (tau - t1) / t2;
    return {a.x_m + f * (b.x_m - a.x_m), a.y_m + f * (b.y_m - a.y_m), p.bearing_rad};
  }
  if (t3 <= 0.0) return b;
  return {b.x_m, b.y_m, WrapHeading(p.bearing_rad + p.turn2_rad * (tau - t1 - t2) / t3)};
}

std::string TrowelSpaceSanityCheck(double speed_mps, double yaw_rate_radps) {
  QuietOmpl();
  coverage::Box2 box;
  box.min_x_m = 0.0;
  box.min_y_m = 0.0;
  box.max_x_m = 72.0;
  box.max_y_m = 48.0;
  box.empty = false;
  auto space = MakeSpace(box, speed_mps, yaw_rate_radps);
  try {
    space->setup();
    space->sanityChecks();
  } catch (const ompl::Exception& e) {
    return e.what();
  }
  return "";
}

bool CheckMotionWithOmpl(const RouteGraph& graph, const coverage::Pose2& a,
                         const coverage::Pose2& b) {
  QuietOmpl();
  auto si = MakeSpaceInformation(graph, 1.0, 1.0, {{a.x_m, a.y_m}, {b.x_m, b.y_m}});
  ob::ScopedState<> s1(si), s2(si);
  SetPose(s1.get(), a);
  SetPose(s2.get(), b);
  return si->checkMotion(s1.get(), s2.get());
}

OmplRouteSolution SolveRouteWithOmpl(const RouteGraph& graph, const OmplRouteProblem& problem) {
  QuietOmpl();
  OmplRouteSolution out;
  const coverage::Point2 start{problem.start.x_m, problem.start.y_m};
  const coverage::Point2 goal{problem.goal.x_m, problem.goal.y_m};
  auto si = MakeSpaceInformation(graph, problem.speed_mps, problem.yaw_rate_radps, {start, goal});

  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<> start_state(si);
  SetPose(start_state.get(), problem.start);
  pdef->addStartState(start_state);
  if (problem.goal_heading_matters) {
    ob::ScopedState<> goal_state(si);
    SetPose(goal_state.get(), problem.goal);
    pdef->setGoalState(goal_state, 1e-9);
  } else {
    pdef->setGoal(std::make_shared<PositionGoal>(si, goal));
  }
  pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));

  VisibilityGraphPlanner planner(si, graph);
  planner.setProblemDefinition(pdef);
  planner.setup();
  const ob::PlannerStatus status = planner.solve(ob::plannerNonTerminatingCondition());
  std::ostringstream text;
  text << status;
  out.status = text.str();
  const auto type = static_cast<ob::PlannerStatus::StatusType>(status);
  out.solved = type == ob::PlannerStatus::EXACT_SOLUTION;
  out.no_route = type == ob::PlannerStatus::ABORT;
  if (!out.solved) return out;

  auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
  for (const ob::State* s : path->getStates()) out.states.push_back(PoseOf(s));
  out.path_time_s = path->length();
  out.path_valid = path->check();
  return out;
}

}  // namespace trowel::planner::internal
