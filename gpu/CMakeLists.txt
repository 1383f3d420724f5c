# SPDX-License-Identifier: MIT
# cuberelief::gpu: the relief backend's GL side. Headless EGL contexts, shader programs built from
# the shaders/ files embedded at build time, fences, timers, buffers and textures.
include(${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake)

add_library(cuberelief_gpu
  # gl: the platform layer (headless EGL contexts, programs, GL objects and waits, the shaders'
  # embedded text), public headers in cuberelief/gl/
  gl/gl_context.cpp gl/gl_program.cpp gl/gl_util.cpp gl/gl_smoke.cpp gl/shader_sources.cpp
  # the paper's GPU code, public headers in cuberelief/gpu/: the relief raycaster (3.5.2), the
  # rasterizing sampler (3.3.2), the geometry-image raster (3.5.1)
  relief_gpu.cpp gpu_sampler.cpp mesh_raster.cpp)
add_library(cuberelief::gpu ALIAS cuberelief_gpu)
set_target_properties(cuberelief_gpu PROPERTIES EXPORT_NAME gpu)
cuberelief_embed_shaders(cuberelief_gpu ${PROJECT_SOURCE_DIR}/shaders)
target_include_directories(cuberelief_gpu PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include>)
# epoxy is public: the headers hand out GLenum / GLuint and callers issue GL calls themselves.
target_link_libraries(cuberelief_gpu
  PUBLIC cuberelief::core PkgConfig::EPOXY
  PRIVATE $<BUILD_INTERFACE:cuberelief_warnings>)  # see src/CMakeLists.txt

# Says whether this machine can run the relief backend (and which GPU it would use).
add_executable(cuberelief_gl_probe ${CMAKE_CURRENT_SOURCE_DIR}/cmd/gl_probe.cpp)
target_link_libraries(cuberelief_gl_probe PRIVATE cuberelief_warnings cuberelief::gpu
  CLI11::CLI11)
