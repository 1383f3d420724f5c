# SPDX-License-Identifier: MIT
find_package(benchmark REQUIRED)
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(cuberelief_bench ${BENCH_SOURCES})
# cuberelief::gpu for the relief backend benchmarks (relief_bench.cpp).
target_link_libraries(cuberelief_bench PRIVATE cuberelief_warnings cuberelief::core
  cuberelief::reference cuberelief::gpu benchmark::benchmark embree TBB::tbb)
target_compile_definitions(cuberelief_bench PRIVATE CUBERELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
