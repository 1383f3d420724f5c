# SPDX-License-Identifier: MIT
find_package(benchmark REQUIRED)
add_executable(cuberelief_bench bench_main.cpp bench_models.cpp construction_bench.cpp
  embree_bench.cpp relief_bench.cpp relief_embree_bench.cpp scene_bench.cpp)
# cuberelief::gpu for the relief backend benchmarks (relief_bench.cpp).
target_link_libraries(cuberelief_bench PRIVATE cuberelief_warnings cuberelief::core
  cuberelief::reference cuberelief::gpu benchmark::benchmark embree TBB::tbb)
target_compile_definitions(cuberelief_bench PRIVATE CUBERELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(CUBERELIEF_BUILD_TESTS)
  # The bench binary runs: one small relief GPU case (bunny00, 256 x 256 primary rays), which also
  # loads the model, builds its representation and makes the batches; a few seconds on llvmpipe.
  # It must exit 0 and print the case's line with its rate (tests/expect_output.cmake: a
  # PASS_REGULAR_EXPRESSION here would make ctest ignore the exit code), and report no error.
  enable_testing()
  add_test(NAME BenchSmokeGLTest COMMAND ${CMAKE_COMMAND}
    "-DEXPECT=relief/bunny00/primary/gpu-compute/256/[^\n]*rays_per_second"
    -P ${PROJECT_SOURCE_DIR}/tests/expect_output.cmake --
    $<TARGET_FILE:cuberelief_bench> --benchmark_filter=^relief/bunny00/primary/gpu-compute/256/)
  set_tests_properties(BenchSmokeGLTest PROPERTIES TIMEOUT 60 LABELS gl
    FAIL_REGULAR_EXPRESSION "ERROR OCCURRED")
endif()
