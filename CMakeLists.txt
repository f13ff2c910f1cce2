# trowel: coverage planning for an autonomous double-disc power trowel.
#
# One library per folder, layered by their links (no include runs upward):
#   trowel_dynamics, trowel_coverage  -> nothing of ours
#   trowel_planner                    -> dynamics, coverage
#   trowel_server (gRPC + CLI)        -> planner
cmake_minimum_required(VERSION 3.20)

# The build type must be set before CGAL is found, or CGAL warns about performance.
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

project(trowel VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(TROWEL_BUILD_TESTS "Build the test suite" ON)
option(TROWEL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

# Hardening builds (tests/fuzz, scripts/setup.sh test). TROWEL_SANITIZE is the -fsanitize= list
# (e.g. "address,undefined") for every target of ours, tests included; undefined behaviour then
# stops the program instead of printing and going on, so a test cannot pass over it.
# TROWEL_FUZZ (clang only) builds the libFuzzer targets of tests/fuzz: the libraries get
# libFuzzer's coverage instrumentation (fuzzer-no-link) and only the fuzz targets link its main,
# so one sanitizer tree runs both the test suite and the fuzzers.
set(TROWEL_SANITIZE "" CACHE STRING "Sanitizers for all our targets, e.g. address,undefined")
option(TROWEL_FUZZ "Build the libFuzzer targets of tests/fuzz (clang)" OFF)
if(TROWEL_SANITIZE)
  add_compile_options(-fsanitize=${TROWEL_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${TROWEL_SANITIZE})
endif()
if(TROWEL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TROWEL_FUZZ needs clang++ (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)          # ZLIB::ZLIB: gzip'd plan files
find_package(Protobuf REQUIRED)     # protobuf::libprotobuf, protobuf::protoc
find_package(gRPC CONFIG REQUIRED)  # gRPC::grpc++, gRPC::grpc++_reflection, gRPC::grpc_cpp_plugin
find_package(GDAL REQUIRED)         # GDAL::GDAL: sites from CAD and GIS files (server/site_import.h)

# Warnings as errors on our own targets only; third-party headers come in as SYSTEM.
function(trowel_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
endfunction()

add_subdirectory(dynamics)
add_subdirectory(coverage)
add_subdirectory(planner)
add_subdirectory(server)

if(TROWEL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(TROWEL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
