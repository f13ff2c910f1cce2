# Google Benchmark programs: speeds are measured here, never asserted in unit tests.
find_package(benchmark REQUIRED)

add_executable(trowel_dynamics_benchmark dynamics_benchmark.cc)
target_link_libraries(trowel_dynamics_benchmark PRIVATE trowel_dynamics benchmark::benchmark)
trowel_target_warnings(trowel_dynamics_benchmark)

add_executable(trowel_route_benchmark route_benchmark.cc)
target_link_libraries(trowel_route_benchmark PRIVATE trowel_planner benchmark::benchmark)
target_compile_definitions(trowel_route_benchmark PRIVATE TROWEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
trowel_target_warnings(trowel_route_benchmark)

add_executable(trowel_calibration_benchmark calibration_benchmark.cc)
target_link_libraries(trowel_calibration_benchmark PRIVATE trowel_dynamics benchmark::benchmark)
trowel_target_warnings(trowel_calibration_benchmark)

add_executable(trowel_coverage_benchmark coverage_benchmark.cc)
target_link_libraries(trowel_coverage_benchmark PRIVATE trowel_coverage benchmark::benchmark)
target_compile_definitions(trowel_coverage_benchmark PRIVATE TROWEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
trowel_target_warnings(trowel_coverage_benchmark)

add_executable(trowel_planner_benchmark planner_benchmark.cc)
# (The test support's log maker: logs of a plan's run to resume from.)
target_link_libraries(trowel_planner_benchmark PRIVATE trowel_planner trowel_test_support
                      benchmark::benchmark)
target_compile_definitions(trowel_planner_benchmark PRIVATE TROWEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
trowel_target_warnings(trowel_planner_benchmark)

# `trowel serve` under 8 concurrent clients: p50/p99 latency of routes and small plans, peak RSS.
add_executable(trowel_server_benchmark server_benchmark.cc)
target_link_libraries(trowel_server_benchmark PRIVATE trowel_server_test_support)
add_dependencies(trowel_server_benchmark trowel)
trowel_target_warnings(trowel_server_benchmark)

# A finishing job: 10,000 m² in six zones, four machines (planner/job.h).
add_executable(trowel_job_benchmark job_benchmark.cc)
target_link_libraries(trowel_job_benchmark PRIVATE trowel_planner benchmark::benchmark)
trowel_target_warnings(trowel_job_benchmark)
