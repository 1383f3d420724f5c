// SPDX-License-Identifier: MIT
// The CPU host of shaders/relief_trace.glsl: the search and its map lookups compiled as C++ over
// arrays (src/relief_cpu.cpp's backend, src/distance_lod.cpp's border extrapolation).
#pragma once
#include <cstddef>
#include <cstdint>

#include "octahedral.h"
#include "projection.h"
#include "representation.h"

namespace cr {

namespace glsl {

// The storage functions relief_trace.glsl expects, over flat arrays in the Representation's layout
// (representation.h): the Representation's own, or one level of them (distance_lod.h, whose
// map_size is the level's); the shader text is included inside the struct so its functions become
// members that can reach them. `entries` (buildCellEntryTable) is read by the search alone.
struct ReliefCpuEnv {
  const int32_t* entries;
  const GreyCellRecord* cells;
  const uint16_t* distance;
  const uint32_t* normal;
  const uint32_t* color;
  const uint32_t* face_layers;
  int n;
  int map_size;

  size_t texel(int layer, ivec2 t) const {
    return (size_t(layer) * size_t(map_size) + size_t(t.y)) * size_t(map_size) + size_t(t.x);
  }
  int reliefCellEntry(ivec3 c) const { return entries[c.x + n * (c.y + n * c.z)]; }
  CellProjection reliefCellProjection(int g) const { return cells[g].projection; }
  int reliefFirstLayer(int g) const { return int(cells[g].first_layer); }
  uint reliefFaceLayers(int layer) const { return face_layers[layer]; }
  uint reliefDistanceCode(int layer, ivec2 t) const { return distance[texel(layer, t)]; }
  uint reliefNormalCode(int layer, ivec2 t) const { return normal[texel(layer, t)]; }
  uint reliefColorCode(int layer, ivec2 t) const { return color[texel(layer, t)]; }

#include "relief_trace.glsl"
};

}  // namespace glsl

}  // namespace cr
