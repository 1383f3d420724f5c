# SPDX-License-Identifier: MIT
find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that need no GL context. GL tests (names ending in GLTest) live in their own binary
# so `ctest -R GL` / `-E GL` selects them.
file(GLOB UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(cuberelief_tests ${UNIT_TESTS})
target_link_libraries(cuberelief_tests PRIVATE cuberelief_warnings cuberelief::core
  cuberelief::reference GTest::gtest GTest::gtest_main TBB::tbb)
target_compile_definitions(cuberelief_tests PRIVATE
  CUBERELIEF_CLI="$<TARGET_FILE:cuberelief>"
  CUBERELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cuberelief_tests cuberelief)
gtest_discover_tests(cuberelief_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

add_subdirectory(gl)
