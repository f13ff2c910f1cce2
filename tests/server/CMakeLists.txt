# `trowel serve` and its service, through the real binary and real gRPC clients
# (tests/server/serve_process.h starts the server on a socket in a temporary directory).
add_library(trowel_server_test_support STATIC serve_process.cc client.cc)
target_link_libraries(trowel_server_test_support PUBLIC trowel_proto trowel_test_support gRPC::grpc++)
trowel_target_warnings(trowel_server_test_support)

trowel_add_test(server_serve_command_test SOURCES serve_command_test.cc
                LIBS trowel_server_test_support)
trowel_add_test(server_service_test SOURCES service_test.cc
                LIBS trowel_server_test_support trowel_planner nlohmann_json::nlohmann_json)
if(TROWEL_HAVE_PYTHON_STUBS)
  target_compile_definitions(server_service_test PRIVATE
    TROWEL_PYTHON3="${TROWEL_PYTHON3}" TROWEL_PYTHON_STUBS_DIR="${TROWEL_PYTHON_STUBS_DIR}")
  add_dependencies(server_service_test trowel_python_stubs)
endif()
trowel_add_test(server_bad_input_cli_test SOURCES bad_input_cli_test.cc)
trowel_add_test(server_import_cli_test SOURCES import_cli_test.cc
                LIBS trowel_coverage GDAL::GDAL nlohmann_json::nlohmann_json)
trowel_add_test(server_resume_cli_test SOURCES resume_cli_test.cc LIBS nlohmann_json::nlohmann_json)
trowel_add_test(server_job_cli_test SOURCES job_cli_test.cc LIBS nlohmann_json::nlohmann_json)
