cmake_minimum_required(VERSION 3.18)
project(mcsweep VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MCSWEEP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MCSWEEP_BUILD_BENCH "Build the Google Benchmark binaries under tests/bench" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(McsweepWarnings)

find_package(Threads REQUIRED)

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
