# SPDX-License-Identifier: MIT
# CUBERELIEF_SANITIZE=address,undefined builds everything (libraries, binaries, tests, the image
# module) with those sanitizers; CUBERELIEF_FUZZ=ON (clang) adds libFuzzer's coverage to all of it
# and builds the fuzz targets of tests/fuzz/ with address and undefined implied. Both are for their
# own build folders (scripts/fuzz.sh, scripts/test.sh); neither is for an installed build.
set(CUBERELIEF_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined")
option(CUBERELIEF_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)

if(CUBERELIEF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CUBERELIEF_FUZZ needs clang (libFuzzer); configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  if(NOT CUBERELIEF_SANITIZE)
    set(CUBERELIEF_SANITIZE "address,undefined" CACHE STRING "" FORCE)
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(CUBERELIEF_SANITIZE)
  # Every undefined-behaviour finding stops the run (no "recover and go on"), so a test or a
  # fuzzer cannot pass past one; frame pointers and line tables for readable reports.
  add_compile_options(-fsanitize=${CUBERELIEF_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${CUBERELIEF_SANITIZE})
  add_compile_definitions(CUBERELIEF_SANITIZED)  # gpu/gl/gl_context.cpp keeps the GL driver loaded
endif()

# The tests' environment under sanitizers: LeakSanitizer reads the third-party suppressions
# (tests/lsan.supp, each with its reason); empty otherwise. The gtest_discover_tests calls and the
# fuzz replays pass it on.
set(CUBERELIEF_TEST_ENVIRONMENT "")
if(CUBERELIEF_SANITIZE)
  set(CUBERELIEF_TEST_ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp")
endif()
