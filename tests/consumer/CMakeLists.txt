# SPDX-License-Identifier: MIT
# A host program built against the installed cuberelief package, as an application outside this
# repository would build it: nothing here points into the source or build tree, only
# CMAKE_PREFIX_PATH at the install prefix. ctest's InstallConsumerGL (tests/install_test.cmake)
# installs the build, configures this project, builds and runs it.
cmake_minimum_required(VERSION 3.20)
project(cuberelief_consumer LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(CONSUMER_WERROR "Treat warnings as errors" OFF)

find_package(cuberelief 0.1 REQUIRED)

add_executable(cuberelief_consumer main.cpp host_scene.cpp)
# C++20 comes with cuberelief::core (its headers use std::span).
target_link_libraries(cuberelief_consumer PRIVATE
  cuberelief::core cuberelief::reference cuberelief::gpu)
target_compile_options(cuberelief_consumer PRIVATE
  -Wall -Wextra -Wpedantic $<$<BOOL:${CONSUMER_WERROR}>:-Werror>)

# A host's include path gains only the folder name cuberelief/: no header of the package may sit
# directly in a directory its targets put on the path, where it would shadow the host's own
# camera.h, mesh.h or error.h.
foreach(target cuberelief::core cuberelief::reference cuberelief::gpu)
  get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
  foreach(dir ${dirs})
    file(GLOB bare "${dir}/*.h")
    if(bare)
      message(FATAL_ERROR "${target} puts ${dir} on the include path, which holds ${bare}")
    endif()
  endforeach()
endforeach()
