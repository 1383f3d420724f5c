// SPDX-License-Identifier: MIT
#include <cuberelief/search/relief_cpu_env.h>

#include <cuberelief/search/search_options.h>
#include <cuberelief/search/skip_grid.h>

namespace cr {

glsl::ReliefCpuEnv reliefCpuEnv(const Representation& rep, const int32_t* entries,
                                const SkipGrid* skip) {
  glsl::ReliefCpuEnv env;
  env.entries = entries;
  env.cells = rep.cells.data();
  env.distance = rep.distance.data();
  env.normal = rep.normal.data();
  env.status = rep.status.data();
  env.color = rep.hasColorMaps() ? rep.color.data() : nullptr;
  env.uniform_color = rep.uniform_color;
  env.face_layers = rep.face_layers.data();
  env.n = rep.grid_n;
  env.map_size = rep.texture_size;
  if (skip) {
    env.skip_entries = skip->entries.data();
    env.subcell_codes = skip->codes.data();
    env.subcells = skip->subcells;
  }
  return env;
}

glsl::ReliefCpuEnv::ReliefParams reliefParams(const Representation& rep,
                                              const ReliefSearchOptions& options, int subcells) {
  glsl::ReliefCpuEnv::ReliefParams params;
  params.gridLo = rep.grid_lo;
  params.cellSize = rep.cell_size;
  params.gridN = rep.grid_n;
  params.mapSize = rep.texture_size;
  params.linearSteps = options.linear_steps;
  params.binarySteps = options.binary_steps;
  params.layerCount = int(rep.layer_count);
  params.twoSided = rep.surface == SurfaceRule::TwoSided;
  params.subcells = subcells;
  params.raysFromOutside = false;
  return params;
}

}  // namespace cr
