# The CLI front end and the gRPC service (`trowel serve`).
# C++ stubs of the one schema, proto/trowel/v1/trowel.proto, generated at build time. The
# generated code is compiled without our warnings-as-errors and included as SYSTEM headers.
set(TROWEL_PROTO_DIR ${PROJECT_SOURCE_DIR}/proto)
set(TROWEL_PROTO ${TROWEL_PROTO_DIR}/trowel/v1/trowel.proto)
set(TROWEL_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(TROWEL_GEN_SOURCES
  ${TROWEL_GEN_DIR}/trowel/v1/trowel.pb.cc
  ${TROWEL_GEN_DIR}/trowel/v1/trowel.grpc.pb.cc)
set(TROWEL_GEN_HEADERS
  ${TROWEL_GEN_DIR}/trowel/v1/trowel.pb.h
  ${TROWEL_GEN_DIR}/trowel/v1/trowel.grpc.pb.h)
add_custom_command(
  OUTPUT ${TROWEL_GEN_SOURCES} ${TROWEL_GEN_HEADERS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${TROWEL_GEN_DIR}
  COMMAND protobuf::protoc -I ${TROWEL_PROTO_DIR} -I ${Protobuf_INCLUDE_DIRS}
          --cpp_out=${TROWEL_GEN_DIR} --grpc_out=${TROWEL_GEN_DIR}
          --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
          ${TROWEL_PROTO}
  DEPENDS ${TROWEL_PROTO}
  COMMENT "protoc: C++ stubs of trowel/v1/trowel.proto")
add_library(trowel_proto STATIC ${TROWEL_GEN_SOURCES})
target_include_directories(trowel_proto SYSTEM PUBLIC ${TROWEL_GEN_DIR})
target_link_libraries(trowel_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

# Python stubs for scripts/plan_client.py, in build/python (trowel/v1/trowel_pb2*.py). Debian's
# python3-grpc-tools is the generator; it must be the interpreter that has it (on a machine with
# another python3 first on PATH, /usr/bin/python3). Without it the stubs are skipped.
find_program(TROWEL_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT TROWEL_PYTHON3)
  find_program(TROWEL_PYTHON3 NAMES python3)
endif()
set(TROWEL_PYTHON_STUBS_DIR ${PROJECT_BINARY_DIR}/python)
set(TROWEL_HAVE_PYTHON_STUBS OFF)
if(TROWEL_PYTHON3)
  execute_process(COMMAND ${TROWEL_PYTHON3} -c "import grpc, grpc_tools.protoc"
                  RESULT_VARIABLE trowel_grpc_tools_missing OUTPUT_QUIET ERROR_QUIET)
  if(trowel_grpc_tools_missing EQUAL 0)
    set(TROWEL_HAVE_PYTHON_STUBS ON)
  endif()
endif()
if(TROWEL_HAVE_PYTHON_STUBS)
  set(TROWEL_PY_STUBS
    ${TROWEL_PYTHON_STUBS_DIR}/trowel/v1/trowel_pb2.py
    ${TROWEL_PYTHON_STUBS_DIR}/trowel/v1/trowel_pb2_grpc.py)
  add_custom_command(
    OUTPUT ${TROWEL_PY_STUBS}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${TROWEL_PYTHON_STUBS_DIR}
    COMMAND ${TROWEL_PYTHON3} -m grpc_tools.protoc -I ${TROWEL_PROTO_DIR} -I ${Protobuf_INCLUDE_DIRS}
            --python_out=${TROWEL_PYTHON_STUBS_DIR} --grpc_python_out=${TROWEL_PYTHON_STUBS_DIR}
            ${TROWEL_PROTO}
    DEPENDS ${TROWEL_PROTO}
    COMMENT "grpc_tools.protoc: Python stubs of trowel/v1/trowel.proto")
  add_custom_target(trowel_python_stubs ALL DEPENDS ${TROWEL_PY_STUBS})
else()
  message(STATUS "trowel: no python3 with grpc_tools (python3-grpc-tools); Python stubs skipped")
endif()
set(TROWEL_PYTHON3 ${TROWEL_PYTHON3} PARENT_SCOPE)
set(TROWEL_PYTHON_STUBS_DIR ${TROWEL_PYTHON_STUBS_DIR} PARENT_SCOPE)
set(TROWEL_HAVE_PYTHON_STUBS ${TROWEL_HAVE_PYTHON_STUBS} PARENT_SCOPE)

add_library(trowel_cli STATIC
  output.cc
  svg.cc
  inputs.cc
  messages.cc
  plan_io.cc
  site_import.cc
  import_command.cc
  plan_command.cc
  resume_command.cc
  job_command.cc
  job_io.cc
  rest_inputs.cc
  simulate_command.cc
  calibrate_command.cc
  coverage_command.cc
  service.cc
  calls_in_flight.cc
  unix_socket.cc
  serve_command.cc
)
target_include_directories(trowel_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trowel_cli
  PUBLIC trowel_planner trowel_proto CLI11::CLI11
  PRIVATE nlohmann_json::nlohmann_json gRPC::grpc++_reflection Threads::Threads ZLIB::ZLIB
          GDAL::GDAL)
trowel_target_warnings(trowel_cli)

add_executable(trowel main.cc)
target_link_libraries(trowel PRIVATE trowel_cli)
trowel_target_warnings(trowel)
# The binary sits at the top of the build tree: build/trowel.
set_target_properties(trowel PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
