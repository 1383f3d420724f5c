# SPDX-License-Identifier: MIT
# cuberelief::reference: Embree 3 on the original mesh, behind the RayBackend interface.
add_library(cuberelief_reference embree_backend.cpp point_distance.cpp relief_geometry.cpp
  scene_file.cpp scene_backend.cpp)
add_library(cuberelief::reference ALIAS cuberelief_reference)
set_target_properties(cuberelief_reference PROPERTIES EXPORT_NAME reference)
target_include_directories(cuberelief_reference PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(cuberelief_reference
  PUBLIC cuberelief::core
  PRIVATE $<BUILD_INTERFACE:cuberelief_warnings> embree TBB::tbb)  # see src/CMakeLists.txt
