# The CLI front end (and, with the server issue, the gRPC service).
add_library(trowel_cli STATIC
  output.cc
  svg.cc
  simulate_command.cc
)
target_include_directories(trowel_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trowel_cli PUBLIC trowel_planner CLI11::CLI11 PRIVATE nlohmann_json::nlohmann_json)
trowel_target_warnings(trowel_cli)

add_executable(trowel main.cc)
target_link_libraries(trowel PRIVATE trowel_cli)
trowel_target_warnings(trowel)
# The binary sits at the top of the build tree: build/trowel.
set_target_properties(trowel PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
