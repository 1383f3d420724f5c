# SPDX-License-Identifier: MIT
# Every dependency is a Debian 12 package (scripts/common.sh); src/DESIGN.md 4 has their pitfalls.
find_package(embree 3 REQUIRED)          # target: embree (no namespace)
find_package(TBB REQUIRED)               # TBB::tbb
find_package(OpenMesh REQUIRED)          # OpenMeshCore, OpenMeshTools (no version file)
find_package(glm REQUIRED)               # glm::glm
find_package(CLI11 REQUIRED)             # CLI11::CLI11
find_package(nlohmann_json REQUIRED)     # nlohmann_json::nlohmann_json
find_package(OpenImageIO CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)

# src/DESIGN.md 4.1: Debian's OpenImageIO target lists /usr/include/opencv4, which only exists with
# libopencv-dev installed; CMake refuses a target with a non-existent include path.
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
if(_oiio_inc)
  list(FILTER _oiio_inc EXCLUDE REGEX "opencv4")
  set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_inc}")
endif()
