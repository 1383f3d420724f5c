# SPDX-License-Identifier: MIT
# cuberelief::gpu: the relief backend's GL side. Headless EGL contexts, shader programs built from
# the shaders/ files embedded at build time, fences, timers, buffers and textures.
include(${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake)

file(GLOB GPU_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cuberelief_gpu ${GPU_SOURCES})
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
