# SPDX-License-Identifier: MIT
# Tests that need a GL context (Mesa llvmpipe is enough), in their own binary; every test name
# ends in GLTest so `ctest -R GL` runs them and `ctest -E GL` leaves them out.
add_executable(cuberelief_gl_tests CompareCliGLTest.cpp ComputeGLTest.cpp ContextGLTest.cpp
  GpuSamplerGLTest.cpp MeshRasterGLTest.cpp OctahedralGLTest.cpp ProbeGLTest.cpp ProgramGLTest.cpp
  ProjectionGLTest.cpp ReliefGLTest.cpp RenderCliGLTest.cpp SyncGLTest.cpp TextureGLTest.cpp)
# The relief tests build representations of procedural meshes (construction samples the maps
# with Embree, whose header embree_scene.h includes), compare with the Embree reference, and
# share tests/'s synthetic representation and helpers; RenderCliGLTest runs the cuberelief binary.
target_link_libraries(cuberelief_gl_tests PRIVATE cuberelief_warnings cuberelief::gpu
  cuberelief::reference embree GTest::gtest GTest::gtest_main)
target_include_directories(cuberelief_gl_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(cuberelief_gl_tests PRIVATE
  CUBERELIEF_GL_PROBE="$<TARGET_FILE:cuberelief_gl_probe>"
  CUBERELIEF_CLI="$<TARGET_FILE:cuberelief>"
  CUBERELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cuberelief_gl_tests cuberelief_gl_probe cuberelief)
# llvmpipe has no watchdog (src/DESIGN.md 4.10): a hung shader must end as a failed test.
# The slowest test here takes a few seconds on two cores.
gtest_discover_tests(cuberelief_gl_tests DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120 LABELS gl ENVIRONMENT "${CUBERELIEF_TEST_ENVIRONMENT}")
