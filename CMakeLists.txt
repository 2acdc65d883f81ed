cmake_minimum_required(VERSION 3.25)
project(granair VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 probes with a C compiler

# granair: DEM + CFD co-simulation; three processes talking protobuf over ZeroMQ.
# Presets (CMakePresets.json) name the supported builds: release, debug, asan (ASan+UBSan).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRANAIR_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(GRANAIR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GRANAIR_TESTS "Build the test suites" ON)
option(GRANAIR_BENCH "Build the benchmarks in bench/" ON)
# The libFuzzer harnesses in fuzz/ and only the libraries they need (clang: preset "fuzz").
option(GRANAIR_FUZZ "Build the libFuzzer harnesses (fuzz/) instead of the programs" OFF)

# Warnings for our own targets only (generated protobuf code is compiled without -Werror).
add_library(granair_warnings INTERFACE)
target_compile_options(granair_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual)
if(GRANAIR_WERROR)
  target_compile_options(granair_warnings INTERFACE -Werror)
endif()
if(GRANAIR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Dependencies: Debian 12 packages only (tools/granair.sh installs them).
find_package(Protobuf REQUIRED)
find_package(cppzmq REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)
if(NOT GRANAIR_FUZZ)
  find_package(OpenMP REQUIRED COMPONENTS CXX)  # the DEM's threads (GCC's libgomp)
endif()
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)

# Includes are written from the repo root ("common/core/check.hpp").
set(GRANAIR_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
# All executables side by side, so the coordinator finds the nodes next to itself.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(GRANAIR_FUZZ)  # fuzz/CMakeLists.txt: protobuf code, messaging and config, under sanitizers
  enable_testing()
  add_subdirectory(fuzz)
  return()
endif()

add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(dem-node)
add_subdirectory(cfd-node)
include(liggghts-node/liggghts.cmake)  # GRANAIR_LIGGGHTS: AUTO, ON, OFF
if(GRANAIR_HAVE_LIGGGHTS)
  add_subdirectory(liggghts-node)
endif()
add_subdirectory(coordinator)
add_subdirectory(python-node)  # bin/python-dem-node, when Debian's Python modules are there
if(GRANAIR_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
  if(GRANAIR_PYTHON_NODE)  # the conformance suite (tests/conformance) against python-dem-node
    granair_add_conformance(python-dem-node dem ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/python-dem-node)
  endif()
endif()
if(GRANAIR_BENCH AND GRANAIR_TESTS)  # the benchmarks use tests/support (process launcher)
  add_subdirectory(bench)
endif()
