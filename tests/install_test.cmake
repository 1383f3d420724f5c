# SPDX-License-Identifier: MIT
# ctest's InstallConsumerGL (tests/CMakeLists.txt), run as `cmake -P`: installs BUILD_DIR into
# WORK_DIR/prefix, configures and builds CONSUMER_SOURCE_DIR against it with find_package only
# (CMAKE_PREFIX_PATH, no path into the source or build tree), and runs the consumer. Any step that
# fails fails the test with its output. LINK_FLAGS (optional) are the consumer's linker flags.
cmake_minimum_required(VERSION 3.20)
foreach(v BUILD_DIR CONSUMER_SOURCE_DIR WORK_DIR GENERATOR CXX_COMPILER)
  if(NOT ${v})
    message(FATAL_ERROR "install_test.cmake: pass -D${v}=...")
  endif()
endforeach()
if(NOT CONFIG)
  set(CONFIG Release)
endif()

# A fresh prefix each run, so a header or target that the install lost cannot linger from before.
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")

function(run what)
  message(STATUS "install test: ${what}")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "install test: ${what} failed (${rc})")
  endif()
endfunction()

run("install ${BUILD_DIR} into ${prefix}"
  "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${prefix}" --config "${CONFIG}")
run("configure the consumer"
  "${CMAKE_COMMAND}" -S "${CONSUMER_SOURCE_DIR}" -B "${WORK_DIR}/build" -G "${GENERATOR}"
  "-DCMAKE_PREFIX_PATH=${prefix}" "-DCMAKE_BUILD_TYPE=${CONFIG}"
  "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}" "-DCONSUMER_WERROR=${WERROR}"
  # A sanitizer build's libraries need the sanitizers' runtime in the program that links them.
  "-DCMAKE_EXE_LINKER_FLAGS=${LINK_FLAGS}")
run("build the consumer" "${CMAKE_COMMAND}" --build "${WORK_DIR}/build" --config "${CONFIG}")

# Single-config generators put the executable in the build folder, multi-config ones below it.
set(consumer "${WORK_DIR}/build/cuberelief_consumer")
if(NOT EXISTS "${consumer}")
  set(consumer "${WORK_DIR}/build/${CONFIG}/cuberelief_consumer")
endif()
if(NOT EXISTS "${consumer}")
  message(FATAL_ERROR "install test: no cuberelief_consumer under ${WORK_DIR}/build")
endif()
# The host scene's image goes beside the consumer's build, where a failed run leaves it to look at.
run("run ${consumer}" "${consumer}" "${WORK_DIR}/host_scene.png")

# The installed cuberelief loads the image module installed beside it (lib/cuberelief/, found
# from the executable's own path), not the build tree's that it would fall back to.
set(cli "${prefix}/bin/cuberelief")
execute_process(COMMAND "${cli}" --version RESULT_VARIABLE rc OUTPUT_VARIABLE version ERROR_VARIABLE version)
file(REAL_PATH "${prefix}" real_prefix)
string(FIND "${version}" "image module: ${real_prefix}/" at)
if(NOT rc EQUAL 0 OR at EQUAL -1)
  message(FATAL_ERROR "install test: ${cli} --version (${rc}) does not load the module under ${real_prefix}:\n${version}")
endif()
message(STATUS "install test: ${version}")
