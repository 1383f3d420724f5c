# SPDX-License-Identifier: MIT
find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that need no GL context. GL tests (names ending in GLTest) live in their own binary
# so `ctest -R GL` / `-E GL` selects them.
add_executable(cuberelief_tests cases_test.cpp ccr_format_test.cpp cells_test.cpp cli_test.cpp
  compare_test.cpp construction_test.cpp info_cli_test.cpp integrator_test.cpp mesh_test.cpp
  probe_error_test.cpp procedural_test.cpp projection_test.cpp reconstruct_test.cpp
  reference_test.cpp relief_cpu_test.cpp relief_geometry_test.cpp relief_skip_test.cpp
  sampling_test.cpp scene_test.cpp stored_error_test.cpp)
target_link_libraries(cuberelief_tests PRIVATE cuberelief_warnings cuberelief::core
  cuberelief::reference GTest::gtest GTest::gtest_main TBB::tbb)
target_compile_definitions(cuberelief_tests PRIVATE
  CUBERELIEF_CLI="$<TARGET_FILE:cuberelief>"
  CUBERELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cuberelief_tests cuberelief)
gtest_discover_tests(cuberelief_tests DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300 ENVIRONMENT "${CUBERELIEF_TEST_ENVIRONMENT}")

add_subdirectory(gl)
add_subdirectory(fuzz)

# The installed package: `cmake --install` of this build into a prefix under the build folder, then
# tests/consumer configured against it with find_package, built, and run (it traces rays with the
# Embree and relief backends and compares them). It needs a GL context like the GL tests, hence the
# name; CUBERELIEF_GL_OPTIONAL=1 lets it run without one. It takes about 10 s on two cores
# (configure, one source file to compile, a second to run).
set(CUBERELIEF_CONSUMER_LINK_FLAGS "")
if(CUBERELIEF_SANITIZE)
  set(CUBERELIEF_CONSUMER_LINK_FLAGS "-fsanitize=${CUBERELIEF_SANITIZE}")
endif()
add_test(NAME InstallConsumerGL
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test
    -DCONFIG=$<CONFIG>
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DWERROR=${CUBERELIEF_WERROR}
    "-DLINK_FLAGS=${CUBERELIEF_CONSUMER_LINK_FLAGS}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(InstallConsumerGL PROPERTIES LABELS "install;gl" TIMEOUT 300
  ENVIRONMENT "${CUBERELIEF_TEST_ENVIRONMENT}")
add_subdirectory(report)

# The accuracy regression gate (results/gate.json, README "The regression gate") as a test, so
# that ctest alone checks accuracy: relief against Embree on the default models, every threshold.
# About a minute and a half on two cores; it needs GL and the fetched meshes.
add_test(NAME AccuracyGateGL COMMAND $<TARGET_FILE:cuberelief> gate ${PROJECT_SOURCE_DIR}/results/gate.json)
set_tests_properties(AccuracyGateGL PROPERTIES LABELS "gate;gl" TIMEOUT 900
  ENVIRONMENT "${CUBERELIEF_TEST_ENVIRONMENT}")
