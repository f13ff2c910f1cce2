# Routes, ordering and plan assembly: depends on dynamics and coverage.
# Until the planner issue lands this is an interface library over both.
add_library(trowel_planner INTERFACE)
target_link_libraries(trowel_planner INTERFACE trowel_dynamics trowel_coverage)
