// Transit routes: how the machine gets from one pose to another across the slab, between cells
// and to the entry and exit, around columns and blockouts.
//
// The model is stop-turn-go. Time-optimal motion of a differential drive with bounded wheel
// speeds is made of straight lines and turns about the centre (Balkcom & Mason, "Time Optimal
// Trajectories for Bounded Velocity Differential Drive Vehicles", IJRR 21(3), 2002); in the
// steady-state model of this trowel the wheel speeds are the disc saturation speeds, so the
// machine drives straight at v_max or rotates in place at Ω_max = v_max / L
// (dynamics/steady_state.h). A route is a polygon of machine-centre waypoints driven forward,
// and its time is
//
//   time = Σ leg length / v_max + Σ |heading change| / Ω_max,
//
// counting the turn from the start heading onto the first leg and, when the goal heading
// matters, the turn from the last leg onto the goal heading. Lag (the machine's speed building
// up over ~1–2 s) is not in this model; planning the kinematic optimum first and then
// time-parameterising it with the lag model lost under 2 % against the lag-aware optimum in
// the measurements in docs/design.md ("Routes") (see lag_propagation.h for that second step).
//
// Where the centre may go: the admissible centres of coverage/region.h, the centres at which the
// circle of radius L + R2 about the centre lies on the slab and off every clearance-grown
// obstacle. Both disc circles lie inside that circle at every heading (each disc centre is L
// from the machine centre, its ring reaches R2 further), so a centre path inside the admissible
// region keeps both discs on the slab and clear of obstacles whatever the heading along it, and
// rotating in place is safe wherever the centre is. Testing the centre path against the region
// is therefore an exact test for the conservative reach-circle model: no sampling along the
// path and no heading dependence. It is conservative for the two discs themselves (they occupy
// only part of that circle), which is the price of heading-independence, and it is what lanes
// use too, so every pose a lane reaches can be routed to.
//
// Safety margin: the lag-realised motion deviates from the planned polygon by centimetres, so
// legs keep margin_m from the region's boundary, tested exactly as the distance from the leg
// (a segment) to every boundary edge (no CGAL, no polygon offsetting, no sampling). Starts and
// goals may lie nearer than that (lane ends and perimeter-run corners lie on the boundary): a
// leg from or to such an end must keep the end's own clearance less 10 µm, and at least 1 µm,
// so it never gets meaningfully closer to the boundary than the end already is, and may leave
// along the boundary, even from a corner. Ends on the boundary (to 1 µm) are checked from a
// point 2–16 µm inside, but the route keeps the caller's exact end points. Route corners sit
// at the mitred offset of the region's reflex corners, the margin (+0.1 µm) from both edge
// lines: the exact erosion by the margin would round those corners, so routes are a few
// millimetres to centimetres longer per corner than in the rounded erosion.
//
// The search, and why: the exact optimum of this model bends only at reflex corners of the
// region, along lines tangent to them (a bend elsewhere can be cut short without adding turn),
// so it is a shortest path in a tangent visibility graph with heading-dependent turn costs.
// The planner builds that graph once per map and answers each query with A* over (corner,
// incoming direction) states, exact for the model; from ends within the margin of the boundary
// every corner is tried, not only tangent ones. It runs inside OMPL: a trowel state space with
// the stop-turn-go time as its distance, an exact motion validator, the search as an
// ompl::base::Planner producing an ompl::geometric::PathGeometric (ompl_routes.cc). Why not a
// sampling planner: on the toy pour of docs/design.md geometric RRT*/PRM* given 1 s
// came to 1.05/1.08 of the optimum that this search finds in 0.1 ms, and control-based SST and
// KPIECE were 2–5x worse and missed goals. Measured here (tests/planner, route_benchmark):
// with margin 0 routes equal an independent brute-force optimum to 1e-5 on every map; with the
// default margin they come within 3 % of it from interior ends (the margin itself costs more on
// short hops between ends on the boundary), and the median query on the warehouse bay takes
// under a millisecond.
//
// Usage:
//   const auto reach = coverage::ReachableRegion(site, footprint);
//   const RoutePlanner planner(reach.admissible_centres, RouteOptions::ForMachine(machine));
//   const Route route = planner.Plan(from, to, /*goal_heading_matters=*/true);
//   if (!route.found) report(route.message);
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coverage/geometry.h"
#include "dynamics/machine.h"

namespace trowel::planner {

struct RouteOptions {
  // Straight-line speed v_max, m/s. No default: use ForMachine (dynamics MaxSpeed).
  double speed_mps = 0.0;
  // Rotation-in-place rate Ω_max, rad/s. No default: use ForMachine (dynamics MaxYawRate).
  double yaw_rate_radps = 0.0;
  // Distance legs keep from the admissible region's boundary, m (see above). Default 0.05: the
  // lag-realised motion of the reference machine stays within a few centimetres of the planned
  // polygon. 0 is allowed and means 1 µm (legs may not touch the boundary, which keeps the
  // geometry free of degenerate contacts); routes are then exact for the model.
  double margin_m = 0.05;

  // The machine's v_max and Ω_max (dynamics/steady_state.h), default margin.
  static RouteOptions ForMachine(const dynamics::Machine& machine);

  // Speed and yaw rate finite and positive; margin finite, >= 0 and < 10 m.
  bool IsValid(std::string* error) const;
};

struct Route {
  bool found = false;
  // Why no route was found, naming the end and the reason; "ok" when found.
  std::string message;
  // Machine-centre corners from start to goal, both included (site frame, metres). The machine
  // turns in place at each and drives straight between them, heading along the leg.
  std::vector<coverage::Point2> waypoints;
  double time_s = 0.0;    // stop-turn-go time (see above)
  double length_m = 0.0;  // Σ leg lengths
  double turn_rad = 0.0;  // Σ |heading change|, start and goal turns included
};

// Smallest rotation taking heading from_rad to heading to_rad, in [0, π].
double HeadingChange(double from_rad, double to_rad);

// Stop-turn-go time of driving forward through `waypoints` (at least one) from heading
// start_heading_rad, ending with a turn to goal_heading_rad when goal_heading_matters.
// Zero-length legs are skipped.
double StopTurnGoTime(const std::vector<coverage::Point2>& waypoints, double start_heading_rad,
                      double goal_heading_rad, bool goal_heading_matters,
                      const RouteOptions& options);

namespace internal {
class RouteGraph;
}

// Plans transit routes on one admissible region. Construction builds the visibility graph
// (once per map, milliseconds); Plan is const and thread-safe (each call makes its own OMPL
// objects) and deterministic: the same region, options and query give the same route.
class RoutePlanner {
 public:
  // `admissible` is coverage::Reachability::admissible_centres (site frame). An empty region is
  // accepted; every query then reports that the start is outside it.
  // @throws std::invalid_argument if options are not valid (RouteOptions::IsValid), with
  //         the message "RoutePlanner: " + the reason.
  RoutePlanner(const coverage::Region& admissible, const RouteOptions& options);
  ~RoutePlanner();
  RoutePlanner(const RoutePlanner& other);
  RoutePlanner& operator=(const RoutePlanner& other);
  RoutePlanner(RoutePlanner&&) noexcept;
  RoutePlanner& operator=(RoutePlanner&&) noexcept;

  // The fastest stop-turn-go route from `from` to `to`. With goal_heading_matters false the
  // machine ends with the heading of its last leg and to.heading_rad is ignored. A start or goal
  // outside the admissible region, in a different connected part of it, or beyond a passage
  // narrower than the margin, gives found = false and a message saying which; non-finite poses
  // likewise. Never throws for a query.
  Route Plan(const coverage::Pose2& from, const coverage::Pose2& to,
             bool goal_heading_matters) const;

  // Plan(from, to, goal_heading_matters).time_s, or +inf where Plan finds no route, from the same
  // exact search without building OMPL's path: the cost oracle of cell ordering, which asks
  // thousands of these and drives only the winners (through Plan).
  double Time(const coverage::Pose2& from, const coverage::Pose2& to,
              bool goal_heading_matters) const;

  const RouteOptions& options() const { return options_; }
  // Graph size, for benchmarks and logs.
  int node_count() const;
  int edge_count() const;  // undirected

 private:
  friend class RouteTimes;
  struct Ends;
  // The query's ends moved a few µm inside the region, or the failure Plan reports.
  std::optional<Ends> Resolve(const coverage::Pose2& from, const coverage::Pose2& to,
                              Route* failure) const;

  RouteOptions options_;
  std::unique_ptr<internal::RouteGraph> graph_;
};

// RoutePlanner::Time for a caller that asks many routes among the same few poses (cell ordering
// asks thousands among a few hundred lane ends): how each end joins the visibility graph is
// worked out once and kept. Same answers as RoutePlanner::Time. Not thread-safe; the planner
// must outlive it.
class RouteTimes {
 public:
  explicit RouteTimes(const RoutePlanner& planner);
  ~RouteTimes();
  RouteTimes(const RouteTimes&) = delete;
  RouteTimes& operator=(const RouteTimes&) = delete;

  double Time(const coverage::Pose2& from, const coverage::Pose2& to, bool goal_heading_matters);

 private:
  struct End;
  const End& EndAt(coverage::Point2 p);

  const RoutePlanner& planner_;
  std::map<std::pair<double, double>, std::unique_ptr<End>> ends_;
};

}  // namespace trowel::planner
