// SPDX-License-Identifier: MIT
// The CPU host of shaders/relief_trace.glsl: the search and its map lookups compiled as C++ over
// arrays (src/search/relief_cpu.cpp's backend, src/lod/distance_lod.cpp's border extrapolation).
#pragma once
#include <cstddef>
#include <cstdint>

#include <cuberelief/cells/octahedral.h>
#include <cuberelief/cells/projection.h>
#include <cuberelief/representation/representation.h>
#include <cuberelief/search/skip_grid.h>

namespace cr {

namespace glsl {

// The storage functions relief_trace.glsl expects, over flat arrays in the Representation's layout
// (representation.h): the Representation's own, or one level of them (distance_lod.h, whose
// map_size is the level's); the shader text is included inside the struct so its functions become
// members that can reach them. `entries` (buildCellEntryTable) is read by the linear search alone,
// `skip_entries` and `subcell_codes` (skip_grid.h) by the skipping one.
struct ReliefCpuEnv {
  const int32_t* entries = nullptr;
  const GreyCellRecord* cells = nullptr;
  const uint16_t* distance = nullptr;
  const uint16_t* normal = nullptr;  // 16-bit octahedral codes
  const uint32_t* status = nullptr;  // Representation::status: a bit per first-layer texel
  const uint32_t* color = nullptr;   // first-layer colors, or null: uniform_color everywhere
  uint32_t uniform_color = 0;
  const uint32_t* face_layers = nullptr;
  int n = 1;
  int map_size = 1;
  const int32_t* skip_entries = nullptr;
  const uint8_t* subcell_codes = nullptr;
  int subcells = 1;

  size_t texel(int layer, ivec2 t) const {
    return (size_t(layer) * size_t(map_size) + size_t(t.y)) * size_t(map_size) + size_t(t.x);
  }
  int reliefCellEntry(ivec3 c) const { return entries[c.x + n * (c.y + n * c.z)]; }
  CellProjection reliefCellProjection(int g) const { return cells[g].projection; }
  int reliefFirstLayer(int g) const { return int(cells[g].first_layer); }
  uint reliefFaceLayers(int layer) const { return face_layers[layer]; }
  uint reliefDistanceCode(int layer, ivec2 t) const { return distance[texel(layer, t)]; }
  uint reliefNormalCode(int layer, ivec2 t) const { return normal[texel(layer, t)]; }
  uint reliefColorCode(int layer, ivec2 t) const {
    return color ? color[texel(layer, t)] : uniform_color;
  }
  bool reliefFacePointInside(int layer, ivec2 t) const {
    return statusBit(status, texel(layer, t));
  }
  int reliefSkipEntry(ivec3 c) const { return skip_entries[c.x + n * (c.y + n * c.z)]; }
  uint reliefSubcellCode(int g, int sub) const {
    return subcell_codes[size_t(g) * size_t(subcells * subcells * subcells) + size_t(sub)];
  }
  uvec4 reliefDistanceQuad(int layer, ivec2 a) const {
    const uint16_t* row = distance + texel(layer, a);
    return uvec4(row[0], row[1], row[map_size], row[map_size + 1]);
  }

#include "relief_trace.glsl"
  // relief_skip.glsl calls relief_trace.glsl's functions, so it comes after it.
#include "relief_skip.glsl"
};

}  // namespace glsl

struct ReliefSearchOptions;
struct SkipGrid;

// The host over `rep`'s own arrays; `entries` (buildCellEntryTable) and `skip` may be null where no
// search of that kind runs.
glsl::ReliefCpuEnv reliefCpuEnv(const Representation& rep, const int32_t* entries,
                                const SkipGrid* skip);
// The search's parameters for `rep` (`subcells`: the skip grid's B, 1 without one).
glsl::ReliefCpuEnv::ReliefParams reliefParams(const Representation& rep,
                                              const ReliefSearchOptions& options, int subcells);

}  // namespace cr
