# SPDX-License-Identifier: MIT
# `cmake --install` puts the libraries, their headers, the executables and a CMake package in the
# prefix, so a host renderer can use either backend without the command line:
#
#   find_package(cuberelief REQUIRED)
#   target_link_libraries(app PRIVATE cuberelief::core cuberelief::reference cuberelief::gpu)
#
# Layout: lib/libcuberelief_{core,reference,gpu}.a, include/cuberelief/*.h (and the .glsl files the
# headers include), bin/cuberelief and bin/cuberelief_gl_probe, lib/cuberelief/libcuberelief_oiio.so
# (the OpenImageIO module, src/cuberelief/image_io.h), lib/cmake/cuberelief/. The headers
# include each other by bare name ("ray.h"), so they share one directory, which the targets put on
# their include path. tests/consumer builds against this (ctest -L install).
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
# The OpenImageIO module the libraries load for images (src/cuberelief/image_io.h).
install(TARGETS cuberelief_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/cuberelief)
# compare and sweep write index.html with it; an installed cuberelief looks in ../share/cuberelief.
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/make_report.py
  DESTINATION ${CMAKE_INSTALL_DATADIR}/cuberelief)

# The libraries' own headers (each library's cuberelief/ folder); src/cmd's are the executables'
# and stay out. The shaders are embedded
# in the gpu library; only the GLSL that C++ headers include (projection.h, octahedral.h,
# relief_gpu_layout.h) is needed, and all .glsl files are shared code of that kind.
file(GLOB _cuberelief_headers CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/src/cuberelief/*.h
  ${PROJECT_SOURCE_DIR}/reference/cuberelief/*.h
  ${PROJECT_SOURCE_DIR}/gpu/cuberelief/*.h
  ${PROJECT_SOURCE_DIR}/shaders/*.glsl)
install(FILES ${_cuberelief_headers} DESTINATION ${CUBERELIEF_INSTALL_INCLUDEDIR})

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
