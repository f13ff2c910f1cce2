# The machine model, its simulator and (with the calibration issue) parameter fitting.
# Depends on nothing of ours.
add_library(trowel_dynamics STATIC
  machine.cc
  steady_state.cc
  simulator.cc
  csv.cc
)
target_include_directories(trowel_dynamics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trowel_dynamics PRIVATE nlohmann_json::nlohmann_json)
trowel_target_warnings(trowel_dynamics)
