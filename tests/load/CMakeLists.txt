# The load test of `trowel serve` (tests/load/serve_load.cc): a program, not a CTest test, since a
# meaningful run takes a minute or more. Run it on a Release build:
#   build/tests/load/trowel_serve_load --clients 32 --duration-s 60
add_executable(trowel_serve_load serve_load.cc)
target_link_libraries(trowel_serve_load PRIVATE
  trowel_server_test_support trowel_planner CLI11::CLI11 Threads::Threads)
add_dependencies(trowel_serve_load trowel)
trowel_target_warnings(trowel_serve_load)
