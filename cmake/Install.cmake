# SPDX-License-Identifier: MIT
# `cmake --install` puts the libraries, their headers, the executables and a CMake package in the
# prefix, so a host renderer can use either backend without the command line:
#
#   find_package(cuberelief REQUIRED)
#   target_link_libraries(app PRIVATE cuberelief::core cuberelief::reference cuberelief::gpu)
#
# Layout: lib/libcuberelief_{core,reference,gpu}.a, include/cuberelief/<group>/*.h (and the .glsl
# files the headers include), bin/cuberelief and bin/cuberelief_gl_probe,
# lib/cuberelief/libcuberelief_oiio.so (the OpenImageIO module, src/cuberelief/util/image_io.h),
# lib/cmake/cuberelief/. The headers include each other as <cuberelief/<group>/name.h>, so the
# targets put include/ alone on a host's include path. tests/consumer builds against this (ctest -L
# install).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(CUBERELIEF_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/cuberelief)
set(CUBERELIEF_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/cuberelief)

install(TARGETS cuberelief_core cuberelief_reference cuberelief_gpu
  EXPORT cuberelief-targets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS cuberelief cuberelief_gl_probe RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The OpenImageIO module the libraries load for images (src/cuberelief/util/image_io.h).
install(TARGETS cuberelief_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/cuberelief)
# compare and sweep write index.html with it; an installed cuberelief looks in ../share/cuberelief.
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/make_report.py
  DESTINATION ${CMAKE_INSTALL_DATADIR}/cuberelief)

# The libraries' public headers, each folder of src/cuberelief/, reference/cuberelief/ and
# gpu/cuberelief/ to the same folder of include/cuberelief/ (src/cmd's headers are the
# executables' and stay out). The shaders are embedded in the gpu library; the GLSL that a header
# includes (quoted, so it is found beside that header) is installed beside it.
foreach(_root src reference gpu)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${_root}/cuberelief/
    DESTINATION ${CUBERELIEF_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
endforeach()
install(FILES ${PROJECT_SOURCE_DIR}/shaders/projection.glsl ${PROJECT_SOURCE_DIR}/shaders/octahedral.glsl
  DESTINATION ${CUBERELIEF_INSTALL_INCLUDEDIR}/cells)
install(FILES ${PROJECT_SOURCE_DIR}/shaders/map_codes.glsl
  DESTINATION ${CUBERELIEF_INSTALL_INCLUDEDIR}/representation)
install(FILES ${PROJECT_SOURCE_DIR}/shaders/relief_trace.glsl ${PROJECT_SOURCE_DIR}/shaders/relief_skip.glsl
  ${PROJECT_SOURCE_DIR}/shaders/skip_constants.glsl
  DESTINATION ${CUBERELIEF_INSTALL_INCLUDEDIR}/search)
install(FILES ${PROJECT_SOURCE_DIR}/shaders/relief_layout.glsl
  ${PROJECT_SOURCE_DIR}/shaders/sampler_layout.glsl
  DESTINATION ${CUBERELIEF_INSTALL_INCLUDEDIR}/gpu)

install(EXPORT cuberelief-targets
  NAMESPACE cuberelief::
  FILE cuberelief-targets.cmake
  DESTINATION ${CUBERELIEF_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/cuberelief-config.cmake.in
  ${PROJECT_BINARY_DIR}/cuberelief-config.cmake
  INSTALL_DESTINATION ${CUBERELIEF_INSTALL_CMAKEDIR})
# 0.x: a minor version may break the interface.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cuberelief-config-version.cmake
  VERSION ${PROJECT_VERSION}
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${PROJECT_BINARY_DIR}/cuberelief-config.cmake
  ${PROJECT_BINARY_DIR}/cuberelief-config-version.cmake
  DESTINATION ${CUBERELIEF_INSTALL_CMAKEDIR})
