# Routes, ordering and plan assembly: depends on dynamics and coverage.
#
# OMPL stays inside the ompl_*.cc files (PRIVATE, SYSTEM includes); the public headers use our
# own plain types. OMPL 1.5.2 has no imported target: OMPL_INCLUDE_DIRS / OMPL_LIBRARIES.
find_package(ompl REQUIRED)

add_library(trowel_planner STATIC
  routes.cc
  route_graph.cc
  ompl_routes.cc
  ompl_lag_propagation.cc
  primitives.cc
  ordering.cc
  plan.cc
  resume.cc
  check.cc
  job.cc
  job_check.cc
  trajectory.cc
  internal/check_geometry.cc
  internal/plan_context.cc
  internal/pass_planner.cc
  internal/headland.cc
  internal/flow.cc
  internal/stabs.cc
  internal/rest.cc
)
target_include_directories(trowel_planner PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(trowel_planner SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(trowel_planner PUBLIC trowel_dynamics trowel_coverage PRIVATE ${OMPL_LIBRARIES}
                      Threads::Threads)
trowel_target_warnings(trowel_planner)
