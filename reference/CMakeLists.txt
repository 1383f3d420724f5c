# SPDX-License-Identifier: MIT
# cuberelief::reference: Embree 3 on the original mesh, behind the RayBackend interface.
file(GLOB REF_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cuberelief_reference ${REF_SOURCES})
add_library(cuberelief::reference ALIAS cuberelief_reference)
set_target_properties(cuberelief_reference PROPERTIES EXPORT_NAME reference)
target_include_directories(cuberelief_reference PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(cuberelief_reference
  PUBLIC cuberelief::core
  PRIVATE $<BUILD_INTERFACE:cuberelief_warnings> embree TBB::tbb)  # see src/CMakeLists.txt
