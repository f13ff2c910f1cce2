#include "planner/routes.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "dynamics/steady_state.h"
#include "planner/internal/ompl_routes.h"
#include "planner/internal/route_graph.h"

namespace trowel::planner {
namespace {

std::string Number(double v) {
  std::ostringstream s;
  s.precision(3);
  s << std::fixed << v;
  return s.str();
}

std::string Where(coverage::Point2 p) { return "(" + Number(p.x_m) + ", " + Number(p.y_m) + ")"; }

bool Finite(const coverage::Pose2& p) {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.heading_rad);
}

Route Failure(std::string message) {
  Route r;
  r.message = std::move(message);
  return r;
}

}  // namespace

RouteOptions RouteOptions::ForMachine(const dynamics::Machine& machine) {
  RouteOptions o;
  o.speed_mps = dynamics::MaxSpeed(machine);
  o.yaw_rate_radps = dynamics::MaxYawRate(machine);
  return o;
}

bool RouteOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* message) {
    if (error) *error = message;
    return false;
  };
  if (!std::isfinite(speed_mps) || !(speed_mps > 0.0))
    return fail("speed_mps must be a positive number (RouteOptions::ForMachine sets it)");
  if (!std::isfinite(yaw_rate_radps) || !(yaw_rate_radps > 0.0))
    return fail("yaw_rate_radps must be a positive number (RouteOptions::ForMachine sets it)");
  if (!std::isfinite(margin_m) || margin_m < 0.0 || margin_m >= 10.0)
    return fail("margin_m must be a number in [0, 10) m");
  return true;
}

double HeadingChange(double from_rad, double to_rad) {
  return std::fabs(coverage::WrapAngle(to_rad - from_rad));
}

double StopTurnGoTime(const std::vector<coverage::Point2>& waypoints, double start_heading_rad,
                      double goal_heading_rad, bool goal_heading_matters,
                      const RouteOptions& options) {
  double heading = start_heading_rad, turn = 0.0, length = 0.0;
  for (size_t k = 1; k < waypoints.size(); ++k) {
    const double dx = waypoints[k].x_m - waypoints[k - 1].x_m;
    const double dy = waypoints[k].y_m - waypoints[k - 1].y_m;
    const double leg = std::hypot(dx, dy);
    if (leg == 0.0) continue;
    const double bearing = std::atan2(dy, dx);
    turn += HeadingChange(heading, bearing);
    heading = bearing;
    length += leg;
  }
  if (goal_heading_matters) turn += HeadingChange(heading, goal_heading_rad);
  return length / options.speed_mps + turn / options.yaw_rate_radps;
}

RoutePlanner::RoutePlanner(const coverage::Region& admissible, const RouteOptions& options)
    : options_(options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("RoutePlanner: " + error);
  graph_ = std::make_unique<internal::RouteGraph>(
      admissible, std::max(options.margin_m, internal::kMinClearance_m));
}

RoutePlanner::~RoutePlanner() = default;
RoutePlanner::RoutePlanner(const RoutePlanner& other)
    : options_(other.options_), graph_(std::make_unique<internal::RouteGraph>(*other.graph_)) {}
RoutePlanner& RoutePlanner::operator=(const RoutePlanner& other) {
  if (this != &other) {
    options_ = other.options_;
    graph_ = std::make_unique<internal::RouteGraph>(*other.graph_);
  }
  return *this;
}
RoutePlanner::RoutePlanner(RoutePlanner&&) noexcept = default;
RoutePlanner& RoutePlanner::operator=(RoutePlanner&&) noexcept = default;

int RoutePlanner::node_count() const { return static_cast<int>(graph_->nodes().size()); }
int RoutePlanner::edge_count() const { return graph_->arc_count() / 2; }

struct RoutePlanner::Ends {
  coverage::Point2 start, goal;
};

std::optional<RoutePlanner::Ends> RoutePlanner::Resolve(const coverage::Pose2& from,
                                                        const coverage::Pose2& to,
                                                        Route* failure) const {
  auto fail = [&](std::string message) {
    *failure = Failure(std::move(message));
    return std::nullopt;
  };
  if (!Finite(from)) return fail("start pose is not finite");
  if (!Finite(to)) return fail("goal pose is not finite");
  const internal::BoundaryIndex& index = graph_->index();
  if (index.edges().empty())
    return fail("the admissible region is empty: no machine centre fits on the slab");
  const coverage::Point2 start{from.x_m, from.y_m}, goal{to.x_m, to.y_m};

  // Ends on the boundary are checked from a point a few µm inside (routes.h).
  const auto start_in = index.InteriorPointNear(start);
  if (!start_in) {
    return fail("start " + Where(start) + " is outside the admissible region of machine " +
                "centres (" + Number(index.Clearance(start)) + " m from it)");
  }
  const auto goal_in = index.InteriorPointNear(goal);
  if (!goal_in) {
    return fail("goal " + Where(goal) + " is outside the admissible region of machine " +
                "centres (" + Number(index.Clearance(goal)) + " m from it)");
  }
  const int start_part = index.ComponentOf(*start_in), goal_part = index.ComponentOf(*goal_in);
  if (start_part != goal_part) {
    return fail("start " + Where(start) + " and goal " + Where(goal) +
                " are in different connected parts of the admissible region (parts " +
                std::to_string(start_part) + " and " + std::to_string(goal_part) +
                "): no route joins them");
  }
  return Ends{*start_in, *goal_in};
}

double RoutePlanner::Time(const coverage::Pose2& from, const coverage::Pose2& to,
                          bool goal_heading_matters) const {
  RouteTimes times(*this);
  return times.Time(from, to, goal_heading_matters);
}

Route RoutePlanner::Plan(const coverage::Pose2& from, const coverage::Pose2& to,
                         bool goal_heading_matters) const {
  Route failure;
  const std::optional<Ends> ends = Resolve(from, to, &failure);
  if (!ends) return failure;
  const coverage::Point2 start{from.x_m, from.y_m}, goal{to.x_m, to.y_m};
  internal::OmplRouteProblem problem;
  problem.start = {ends->start.x_m, ends->start.y_m, from.heading_rad};
  problem.goal = {ends->goal.x_m, ends->goal.y_m, to.heading_rad};
  problem.goal_heading_matters = goal_heading_matters;
  problem.speed_mps = options_.speed_mps;
  problem.yaw_rate_radps = options_.yaw_rate_radps;
  const internal::OmplRouteSolution solution = internal::SolveRouteWithOmpl(*graph_, problem);
  if (!solution.solved && !solution.no_route) {
    // Not expected: the problem was posed with valid, in-bounds ends.
    return Failure("route planner failed from start " + Where(start) + " to goal " + Where(goal) +
                   ": OMPL planner status " + solution.status);
  }
  if (!solution.solved) {
    std::ostringstream s;
    s << "no route from start " << Where(start) << " to goal " << Where(goal)
      << " keeps margin_m = " << options_.margin_m
      << " m from the boundary of the admissible region: a passage between them is narrower "
         "than twice the margin";
    return Failure(s.str());
  }

  Route route;
  route.found = true;
  route.message = "ok";
  for (const coverage::Pose2& state : solution.states) {
    const coverage::Point2 p{state.x_m, state.y_m};
    if (route.waypoints.empty() || p.x_m != route.waypoints.back().x_m ||
        p.y_m != route.waypoints.back().y_m)
      route.waypoints.push_back(p);
  }
  // The caller's own end points replace the nudged ones (they differ by micrometres).
  route.waypoints.front() = start;
  if (route.waypoints.size() == 1) route.waypoints.push_back(goal);
  route.waypoints.back() = goal;
  double heading = from.heading_rad;
  for (size_t k = 1; k < route.waypoints.size(); ++k) {
    const double dx = route.waypoints[k].x_m - route.waypoints[k - 1].x_m;
    const double dy = route.waypoints[k].y_m - route.waypoints[k - 1].y_m;
    if (dx == 0.0 && dy == 0.0) continue;
    const double bearing = std::atan2(dy, dx);
    route.turn_rad += HeadingChange(heading, bearing);
    route.length_m += std::hypot(dx, dy);
    heading = bearing;
  }
  if (goal_heading_matters) route.turn_rad += HeadingChange(heading, to.heading_rad);
  route.time_s = route.length_m / options_.speed_mps + route.turn_rad / options_.yaw_rate_radps;
  return route;
}

// ---------------------------------------------------------------------------------------------
// RouteTimes

// A query end as RoutePlanner::Resolve would move it, with its legs into the graph.
struct RouteTimes::End {
  bool valid = false;  // inside the region (to the tolerance); else every route to it fails
  internal::EndLegs legs;
};

RouteTimes::RouteTimes(const RoutePlanner& planner) : planner_(planner) {}
RouteTimes::~RouteTimes() = default;

const RouteTimes::End& RouteTimes::EndAt(coverage::Point2 p) {
  std::unique_ptr<End>& slot = ends_[{p.x_m, p.y_m}];
  if (slot) return *slot;
  slot = std::make_unique<End>();
  const internal::RouteGraph& graph = *planner_.graph_;
  const internal::BoundaryIndex& index = graph.index();
  if (index.edges().empty()) return *slot;
  const std::optional<coverage::Point2> inside = index.InteriorPointNear(p);
  if (!inside) return *slot;
  slot->valid = true;
  slot->legs = graph.LegsOf(*inside, internal::EndThreshold(index, graph.clearance_m(), *inside));
  return *slot;
}

double RouteTimes::Time(const coverage::Pose2& from, const coverage::Pose2& to,
                        bool goal_heading_matters) {
  constexpr double kNoRoute = std::numeric_limits<double>::infinity();
  if (!Finite(from) || !Finite(to)) return kNoRoute;
  const End& start = EndAt({from.x_m, from.y_m});
  const End& goal = EndAt({to.x_m, to.y_m});
  if (!start.valid || !goal.valid || start.legs.component != goal.legs.component) return kNoRoute;
  // The query VisibilityGraphPlanner poses (ompl_routes.cc).
  const RouteOptions& options = planner_.options();
  internal::RouteQuery query;
  query.start = start.legs.end;
  query.start_heading_rad = from.heading_rad;
  query.goal = goal.legs.end;
  if (goal_heading_matters) query.goal_heading_rad = to.heading_rad;
  query.start_threshold_m = start.legs.threshold_m;
  query.goal_threshold_m = goal.legs.threshold_m;
  query.speed_mps = options.speed_mps;
  query.yaw_rate_radps = options.yaw_rate_radps;
  internal::RouteSearchResult found = planner_.graph_->Search(query, start.legs, goal.legs);
  if (!found.found) return kNoRoute;
  // Timed between the caller's own ends, as Plan does.
  found.waypoints.front() = {from.x_m, from.y_m};
  if (found.waypoints.size() == 1) found.waypoints.push_back({to.x_m, to.y_m});
  found.waypoints.back() = {to.x_m, to.y_m};
  return StopTurnGoTime(found.waypoints, from.heading_rad, to.heading_rad, goal_heading_matters,
                        options);
}

}  // namespace trowel::planner
