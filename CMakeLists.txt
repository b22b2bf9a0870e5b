cmake_minimum_required(VERSION 3.18)
project(mcsweep VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# The product alone by default: `mcsweep` needs none of the test libraries. The README's test
# command turns the suite on; the benchmarks are their own choice.
option(MCSWEEP_BUILD_TESTS "Build the GoogleTest suite" OFF)
option(MCSWEEP_BUILD_BENCH "Build the Google Benchmark binaries under tests/bench" OFF)
# Each target's sources compiled a few at a time as one unit: the heavy headers (protobuf's,
# json, fmt, spdlog, Eigen) are parsed and their templates compiled once a batch instead of once
# a file. Off gives one unit a file (to check that each file compiles with its own includes).
option(MCSWEEP_UNITY_BUILD "Compile each target's sources in batches (CMake's unity build)" ON)
set(CMAKE_UNITY_BUILD ${MCSWEEP_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
option(MCSWEEP_BUILD_FUZZ "Build the libFuzzer targets under tests/fuzz, everything with ASan and UBSan (clang)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(McsweepWarnings)

find_package(Threads REQUIRED)

if(MCSWEEP_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MCSWEEP_BUILD_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Every library instrumented for coverage and checked by the sanitizers; a finding aborts.
  add_compile_options(-fsanitize=address,undefined -fsanitize=fuzzer-no-link
                      -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(worker)
add_subdirectory(coordinator)
add_subdirectory(client)

if(MCSWEEP_BUILD_TESTS)
  enable_testing()
endif()
if(MCSWEEP_BUILD_TESTS OR MCSWEEP_BUILD_BENCH)
  add_subdirectory(tests)
endif()
if(MCSWEEP_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
