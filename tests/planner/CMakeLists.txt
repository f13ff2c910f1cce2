trowel_add_test(planner_routes_test SOURCES routes_test.cc LIBS trowel_planner)
trowel_add_test(planner_route_optimality_test SOURCES route_optimality_test.cc LIBS trowel_planner)
trowel_add_test(planner_lag_propagation_test SOURCES lag_propagation_test.cc LIBS trowel_planner)
trowel_add_test(planner_primitives_test SOURCES primitives_test.cc LIBS trowel_planner)
trowel_add_test(planner_ordering_test SOURCES ordering_test.cc LIBS trowel_planner)
trowel_add_test(planner_plan_test SOURCES plan_test.cc LIBS trowel_planner)
trowel_add_test(planner_pass_planner_test SOURCES pass_planner_test.cc LIBS trowel_planner)
trowel_add_test(planner_cancellation_test SOURCES cancellation_test.cc LIBS trowel_planner)
trowel_add_test(planner_check_test SOURCES check_test.cc LIBS trowel_planner)
trowel_add_test(plan_cli_test SOURCES plan_cli_test.cc LIBS trowel_planner)
trowel_add_test(planner_check_geometry_test SOURCES check_geometry_test.cc LIBS trowel_planner)
trowel_add_test(planner_trajectory_test SOURCES trajectory_test.cc LIBS trowel_planner)

# The corpus (tests/data/real, tests/data/random): every site in both modes through the real
# binary. All its tests are labelled `corpus`; a few quick sites also `corpus_quick`, the rest
# `corpus_full`, which the sanitizer run of scripts/setup.sh leaves out (minutes of planning there
# would check the planner's speed under ASan, not its memory safety; the quick ones still run).
set(corpus_quick_filter
    "Sites/Corpus.*/real_eth_cleaning_polygon_*:Sites/Corpus.*/real_osm_kaiser_garage_oakland_*:Sites/Corpus.*/random_07_narrow_*")
add_executable(planner_corpus_test corpus_test.cc)
# The test finds the site files when it runs; a site added or removed re-runs CMake (the glob),
# and the object's dependence on the files rebuilds the program, whose cases are then listed anew.
file(GLOB corpus_sites CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/data/real/*.geojson
     ${PROJECT_SOURCE_DIR}/tests/data/random/*.geojson)
set_property(SOURCE corpus_test.cc APPEND PROPERTY OBJECT_DEPENDS ${corpus_sites})
target_link_libraries(planner_corpus_test PRIVATE nlohmann_json::nlohmann_json trowel_test_support
                                                  GTest::gtest_main)
add_dependencies(planner_corpus_test trowel)
trowel_target_warnings(planner_corpus_test)
# Two labels each: PROPERTIES cannot carry a list through gtest_discover_tests, so the labels are
# set by a script CTest reads after the discovered tests (TEST_LIST names them).
gtest_discover_tests(planner_corpus_test DISCOVERY_TIMEOUT 120 TEST_FILTER "${corpus_quick_filter}"
                     TEST_LIST corpus_quick_tests PROPERTIES TIMEOUT 600)
gtest_discover_tests(planner_corpus_test DISCOVERY_TIMEOUT 120 TEST_FILTER "-${corpus_quick_filter}"
                     TEST_LIST corpus_full_tests PROPERTIES TIMEOUT 600)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/corpus_labels.cmake
     "set_tests_properties(\${corpus_quick_tests} PROPERTIES LABELS \"corpus;corpus_quick\")\n"
     "set_tests_properties(\${corpus_full_tests} PROPERTIES LABELS \"corpus;corpus_full\")\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/corpus_labels.cmake)

# The rest of interrupted plans (resume_test.cc): every bundled map and two corpus sites in both
# modes, four interruptions each. Labelled like the corpus: the rectangle's case and the log
# refusals `corpus_quick`, the rest `corpus_full` (left out of the sanitizer run).
set(resume_quick_filter "Sites/Rest.*/rectangle_turning:RestLog.*")
add_executable(planner_resume_test resume_test.cc)
target_link_libraries(planner_resume_test PRIVATE trowel_planner trowel_test_support
                                                  GTest::gtest_main)
add_dependencies(planner_resume_test trowel)
trowel_target_warnings(planner_resume_test)
gtest_discover_tests(planner_resume_test DISCOVERY_TIMEOUT 120 TEST_FILTER "${resume_quick_filter}"
                     TEST_LIST resume_quick_tests PROPERTIES TIMEOUT 900)
gtest_discover_tests(planner_resume_test DISCOVERY_TIMEOUT 120 TEST_FILTER "-${resume_quick_filter}"
                     TEST_LIST resume_full_tests PROPERTIES TIMEOUT 900)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/resume_labels.cmake
     "set_tests_properties(\${resume_quick_tests} PROPERTIES LABELS \"corpus;corpus_quick\")\n"
     "set_tests_properties(\${resume_full_tests} PROPERTIES LABELS \"corpus;corpus_full\")\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/resume_labels.cmake)

# Finishing jobs (job_test.cc): `trowel job` through the real binary, each schedule judged by
# CheckSchedule on the files it wrote. The small slab's cases `corpus_quick`; the warehouse bay's
# (minutes of planning under the sanitizers) `corpus_full`.
add_executable(planner_job_test job_test.cc)
target_link_libraries(planner_job_test PRIVATE trowel_cli nlohmann_json::nlohmann_json
                                               trowel_test_support GTest::gtest_main)
add_dependencies(planner_job_test trowel)
trowel_target_warnings(planner_job_test)
gtest_discover_tests(planner_job_test DISCOVERY_TIMEOUT 120 TEST_FILTER "JobScheduleQuick.*"
                     TEST_LIST job_quick_tests PROPERTIES TIMEOUT 900)
gtest_discover_tests(planner_job_test DISCOVERY_TIMEOUT 120 TEST_FILTER "-JobScheduleQuick.*"
                     TEST_LIST job_full_tests PROPERTIES TIMEOUT 900)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/job_labels.cmake
     "set_tests_properties(\${job_quick_tests} PROPERTIES LABELS \"corpus;corpus_quick\")\n"
     "set_tests_properties(\${job_full_tests} PROPERTIES LABELS \"corpus;corpus_full\")\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/job_labels.cmake)
