# Tests mirror the sources: tests/<module>/<file>_test.cc tests <module>/<file>.cc.
# CLI tests run the real `trowel` binary (TROWEL_BINARY) on real files.

add_library(trowel_test_support STATIC support/run_trowel.cc support/temp_dir.cc
            support/refusal.cc support/run_logs.cc)
target_include_directories(trowel_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trowel_test_support PUBLIC GTest::gtest)
target_compile_definitions(trowel_test_support PUBLIC
  TROWEL_BINARY="$<TARGET_FILE:trowel>"
  TROWEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
trowel_target_warnings(trowel_test_support)
if(TROWEL_SANITIZE)
  # Time bounds in tests get slack under the sanitizers (tests/support/run_trowel.h).
  target_compile_definitions(trowel_test_support PUBLIC TROWEL_SANITIZED=1)
endif()

# trowel_add_test(NAME [SERIAL] [TIMING gtest-filter] SOURCES a.cc b.cc LIBS lib1 lib2)
# SERIAL: the tests run alone rather than beside another test on the 2-core CI machine.
# TIMING: the tests that match the filter assert wall-clock bounds; they get the CTest label
# `timing`, which the sanitizer run of scripts/setup.sh leaves out (its slowdown is not the code's).
# No test uses either now: cancellation is bounded by the planner's polls, which are counted
# (tests/planner/cancellation_test.cc), and its latency is a benchmark figure
# (tests/benchmarks/server_benchmark.cc). They stay for a test that cannot be written otherwise.
function(trowel_add_test name)
  cmake_parse_arguments(T "SERIAL" "TIMING" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} trowel_test_support GTest::gtest_main)
  add_dependencies(${name} trowel)
  trowel_target_warnings(${name})
  set(properties TIMEOUT 600)
  if(T_SERIAL)
    list(APPEND properties RUN_SERIAL TRUE)
  endif()
  if(T_TIMING)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 TEST_FILTER "-${T_TIMING}"
                         PROPERTIES ${properties})
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 TEST_FILTER "${T_TIMING}"
                         PROPERTIES ${properties} LABELS timing)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES ${properties})
  endif()
endfunction()

add_subdirectory(dynamics)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/coverage/CMakeLists.txt)
  add_subdirectory(coverage)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/planner/CMakeLists.txt)
  add_subdirectory(planner)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/server/CMakeLists.txt)
  add_subdirectory(server)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/server/CMakeLists.txt)
  add_subdirectory(load)
endif()
if(TROWEL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# Comments and docs cite only files that exist (scripts/check_citations.py; setup.sh's test job
# also runs it before building).
add_test(NAME check_citations
         COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/check_citations.py ${PROJECT_SOURCE_DIR})
# Every tracked .cc and .h is laid out as .clang-format says (scripts/check_format.sh; skipped,
# exit status 77, where clang-format or git is missing).
add_test(NAME check_format
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_format.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(check_format PROPERTIES SKIP_RETURN_CODE 77)
set_tests_properties(check_citations check_format PROPERTIES LABELS lint)
