# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.20)
project(cuberelief VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(CUBERELIEF_WERROR "Treat warnings as errors (CI)" OFF)
option(CUBERELIEF_BUILD_TESTS "Build the tests" ON)
option(CUBERELIEF_BUILD_BENCH "Build the benchmark binary" ON)

# Warnings are attached per target through this interface target, never globally.
add_library(cuberelief_warnings INTERFACE)
target_compile_options(cuberelief_warnings INTERFACE
  -Wall -Wextra -Wpedantic $<$<BOOL:${CUBERELIEF_WERROR}>:-Werror>)

include(cmake/Dependencies.cmake)
include(cmake/Sanitizers.cmake)

add_subdirectory(src)
add_subdirectory(reference)
add_subdirectory(gpu)
include(cmake/Install.cmake)
if(CUBERELIEF_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CUBERELIEF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
