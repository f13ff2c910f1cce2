# Google Benchmark programs: speeds are measured here, never asserted in unit tests.
find_package(benchmark REQUIRED)

add_executable(trowel_dynamics_benchmark dynamics_benchmark.cc)
target_link_libraries(trowel_dynamics_benchmark PRIVATE trowel_dynamics benchmark::benchmark)
trowel_target_warnings(trowel_dynamics_benchmark)
