# SPDX-License-Identifier: MIT
# cuberelief::core, one library whose folders are the paper's stages (README "Layout"); each
# folder's public headers are in cuberelief/<folder>/. No GL; Embree is in its interface because
# construction traces projection lines with it (construction/embree_scene.h hands out its scene).
include(GNUInstallDirs)

# The OpenImageIO module (src/util/oiio/oiio_module.cpp, loaded by image_io.cpp when an image is first
# written or read): the only target that links OpenImageIO, whose 230 shared libraries cost every
# process that links them 0.34 s at start. In the build tree beside the executables as installed:
# bin/ and lib/cuberelief/.
add_library(cuberelief_oiio MODULE util/oiio/oiio_module.cpp)
target_link_libraries(cuberelief_oiio PRIVATE cuberelief_warnings OpenImageIO::OpenImageIO)
set_target_properties(cuberelief_oiio PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/cuberelief)

add_library(cuberelief_core
  # util: errors, files, checksums, images, formatting
  util/checksum.cpp util/error.cpp util/fileutil.cpp util/format.cpp util/image_io.cpp
  # mesh: reading mesh files (one reader per format), validating them into a Mesh, edge counts
  # and winding repair, writing, subdivision, meshes made in code
  mesh/mesh_read.cpp mesh/read_common.cpp mesh/read_off.cpp mesh/read_ply.cpp mesh/read_obj.cpp
  mesh/read_stl.cpp mesh/mesh.cpp mesh/mesh_orient.cpp mesh/mesh_write.cpp mesh/subdivide.cpp
  mesh/procedural.cpp
  # cells: the grid's W/G/B cells, the ten base cases and their projections (paper 3.1, 3.2)
  cells/cells.cpp cells/cases.cpp
  # construction: sampling the maps, choosing the grid by measured error (paper 3.3)
  construction/construction.cpp construction/sampling.cpp construction/probe_error.cpp
  construction/embree_scene.cpp
  # representation: the data model, its codecs and rules, the .ccr file (paper 3.4)
  representation/ccr_format.cpp representation/codecs.cpp representation/rules.cpp
  # search: the relief search's CPU side and its empty-space tables (paper 3.5.2)
  search/search_options.cpp search/skip_grid.cpp search/relief_cpu_env.cpp
  search/relief_cpu.cpp search/model_bytes.cpp
  # lod: the maps as geometry images, levels of detail, reconstruction (paper 3.5.1)
  lod/distance_lod.cpp lod/reconstruct.cpp
  # render: rays, camera, the integrator, per-ray outputs
  render/camera.cpp render/integrator.cpp render/aov.cpp
  # eval: ray-by-ray comparison, the regression gate, where the stored surface's error comes from
  eval/compare.cpp eval/gate.cpp eval/stored_error.cpp)
add_library(cuberelief::core ALIAS cuberelief_core)
set_target_properties(cuberelief_core PROPERTIES EXPORT_NAME core)  # cuberelief::core when installed
target_include_directories(cuberelief_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/shaders>   # GLSL shared with C++ (projection math)
  $<INSTALL_INTERFACE:include>)
# The headers use std::span: consumers of the installed package need C++20 too.
target_compile_features(cuberelief_core PUBLIC cxx_std_20)
# cuberelief_warnings is a build-tree helper: BUILD_INTERFACE keeps it out of the installed export
# (a static library's PRIVATE links are exported as link-only dependencies).
target_link_libraries(cuberelief_core
  PUBLIC glm::glm nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:cuberelief_warnings>
          OpenMeshCore OpenMeshTools TBB::tbb ${CMAKE_DL_LIBS})
# Where image_io.cpp looks for the module after CUBERELIEF_OIIO_MODULE: beside the executable (as
# installed), then this build tree, then the install tree.
add_dependencies(cuberelief_core cuberelief_oiio)
target_compile_definitions(cuberelief_core PRIVATE
  CUBERELIEF_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}"
  CUBERELIEF_OIIO_MODULE_BUILD_PATH="$<TARGET_FILE:cuberelief_oiio>"
  CUBERELIEF_OIIO_MODULE_INSTALL_PATH="${CMAKE_INSTALL_FULL_LIBDIR}/cuberelief/$<TARGET_FILE_NAME:cuberelief_oiio>")
# Construction traces projection lines with Embree (construction/embree_scene.h exposes its
# types); the reference backend adds the RayBackend on top of the same scene.
target_link_libraries(cuberelief_core PUBLIC embree)

add_executable(cuberelief
  cmd/main.cpp cmd/cmd_build.cpp cmd/cmd_compare.cpp cmd/cmd_errors.cpp cmd/cmd_export_maps.cpp cmd/cmd_extract.cpp
  cmd/cmd_gate.cpp cmd/cmd_info.cpp cmd/cmd_render.cpp cmd/cmd_scene.cpp cmd/cmd_subdivide.cpp
  cmd/cmd_sweep.cpp cmd/cmd_trace_ref.cpp cmd/build_options.cpp cmd/comparison.cpp
  cmd/relief_options.cpp cmd/render_options.cpp cmd/cli_util.cpp)
# cuberelief::gpu (the relief backend, for `render`) is defined later, in gpu/; CMake resolves
# target names when it generates, so linking it by name here works.
target_link_libraries(cuberelief PRIVATE cuberelief_warnings cuberelief::core cuberelief::reference
  cuberelief::gpu CLI11::CLI11 TBB::tbb)
# The version goes into every report; the source dir lets an uninstalled binary find
# scripts/make_report.py (an installed one finds it in share/cuberelief first).
target_compile_definitions(cuberelief PRIVATE CUBERELIEF_VERSION="${PROJECT_VERSION}"
  CUBERELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
