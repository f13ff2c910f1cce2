# The machine model, its simulator and (with the calibration issue) parameter fitting.
# Depends on nothing of ours.
add_library(trowel_dynamics STATIC
  machine.cc
  steady_state.cc
  simulator.cc
  csv.cc
  calibration_log.cc
  calibration.cc
)
target_include_directories(trowel_dynamics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trowel_dynamics PRIVATE nlohmann_json::nlohmann_json)
# Ceres stays inside calibration.cc (its header uses only our types). Debian's Ceres is built for
# generic x86-64: never add -march=native here (docs/development.md).
find_package(Ceres 2.1 REQUIRED)
target_link_libraries(trowel_dynamics PRIVATE Ceres::ceres)
trowel_target_warnings(trowel_dynamics)
