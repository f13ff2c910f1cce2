// The OMPL side of routes.h, declared in plain types so that no OMPL header leaves
// ompl_routes.cc. Internal to trowel_planner.
#pragma once

#include <string>
#include <vector>

#include "coverage/geometry.h"
#include "planner/internal/route_graph.h"

namespace trowel::planner::internal {

struct OmplRouteProblem {
  coverage::Pose2 start;  // clear of the boundary by at least kMinClearance_m
  coverage::Pose2 goal;   // likewise
  bool goal_heading_matters = false;
  double speed_mps = 0.0;
  double yaw_rate_radps = 0.0;
};

struct OmplRouteSolution {
  bool solved = false;  // PlannerStatus was EXACT_SOLUTION
  std::string status;   // PlannerStatus as text
  // The planner returned ABORT: its exact search proved the graph holds no route (OMPL 1.5 has
  // no INFEASIBLE status; ABORT prints as "Unknown status").
  bool no_route = false;
  // The ompl::geometric::PathGeometric's states: the start pose, each corner with the heading
  // of the leg arriving there, the goal (and, when its heading matters, the goal pose again
  // after the final turn).
  std::vector<coverage::Pose2> states;
  double path_time_s = 0.0;  // PathGeometric::length() in the trowel space: stop-turn-go time
  bool path_valid = false;   // PathGeometric::check() with the exact motion validator
};

// Poses the route problem in OMPL (trowel state space, exact validity checker and motion
// validator, start and goal) and solves it with the visibility-graph planner.
OmplRouteSolution SolveRouteWithOmpl(const RouteGraph& graph, const OmplRouteProblem& problem);

// The trowel state space's metric and interpolation, exposed for tests: stop-turn-go time from
// pose a to pose b (rotate onto the bearing, drive, rotate onto b's heading), and the pose at
// time fraction t of that motion.
double TrowelSpaceDistance(const coverage::Pose2& a, const coverage::Pose2& b, double speed_mps,
                           double yaw_rate_radps);
coverage::Pose2 TrowelSpaceInterpolate(const coverage::Pose2& a, const coverage::Pose2& b, double t,
                                       double speed_mps, double yaw_rate_radps);
// Runs ompl::base::StateSpace::sanityChecks() on the trowel space; returns the exception text
// on failure, empty on success.
std::string TrowelSpaceSanityCheck(double speed_mps, double yaw_rate_radps);

// The exact motion validator on its own (as OMPL's SpaceInformation::checkMotion calls it).
bool CheckMotionWithOmpl(const RouteGraph& graph, const coverage::Pose2& a,
                         const coverage::Pose2& b);

}  // namespace trowel::planner::internal
