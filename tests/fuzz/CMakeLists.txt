# libFuzzer targets (TROWEL_FUZZ=ON, clang++): one per reader of outside files and one for the
# whole pipeline. They are not tests; scripts/setup.sh test runs each for a minute over its
# corpus in corpus/<target>/ (a handful of seeds; the grown corpus stays outside the tree).
#   build-sanitize/tests/fuzz/site_reader_fuzz -dict=tests/fuzz/json.dict DIR tests/fuzz/corpus/site_reader
function(trowel_add_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  trowel_target_warnings(${name})
endfunction()

trowel_add_fuzzer(site_reader_fuzz trowel_coverage)
trowel_add_fuzzer(machine_reader_fuzz trowel_dynamics)
trowel_add_fuzzer(calibration_log_reader_fuzz trowel_dynamics)
trowel_add_fuzzer(pipeline_fuzz trowel_planner)
