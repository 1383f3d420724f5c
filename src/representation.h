// SPDX-License-Identifier: MIT
// The paper's representation (section 3.4): a lookup table of G cells with their projections,
// and one T x T distance, normal and color map per domain face, as layers of three arrays.
// This is what construction produces, what the .ccr file stores and what the GPU uploads.
//
// Map layout: layer l, texel (i, j) is element (l * T + j) * T + i (row-major per layer, texel
// conventions in shaders/projection.glsl). A G cell's domain faces occupy consecutive layers
// from first_layer, in ascending face order (0:-x .. 5:+z) over the set bits of domainMask.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "projection.h"

namespace cr {

// Distance encoding: unorm16 of d / L, where L is the texel's projection-line length
// (projection.glsl). 65535 is reserved for "no surface on this texel's line" (empty), so stored
// distances use 0..kDistanceMaxCode.
inline constexpr uint16_t kDistanceEmpty = 0xffff;
inline constexpr uint16_t kDistanceMaxCode = 0xfffe;

// The face point status (FINDINGS.md section 3): whether a texel's face point P' is inside the
// solid, in the alpha byte of its color: 0 inside, 255 outside. External faces' points are always
// outside; an IG cell's (case 6) faces lie next to B or G cells, where a point before the line's
// first crossing may be inside. The search's inside test is the status, toggled past the stored
// crossing (relief_trace.glsl).
inline constexpr uint32_t kColorAlphaMask = 0xff000000u;
inline constexpr bool facePointInside(uint32_t color) { return (color >> 24) < 128u; }
inline constexpr uint32_t withFacePointStatus(uint32_t color, bool inside) {
  return (color & ~kColorAlphaMask) | (inside ? 0u : kColorAlphaMask);
}

struct GreyCellRecord {
  uint32_t cell = 0;            // linear cell index, i + N * (j + N * k)
  uint8_t external_faces = 0;   // bit f: face f is external (face order of projection.glsl)
  uint8_t base_case = 0;        // cases.h BaseCase
  uint8_t rotation = 0;         // cases.h rotation index taking the canonical form to this one
  glsl::CellProjection projection{};  // cell-local parameters; domainMask selects the map faces
  uint32_t first_layer = 0;     // first map layer of this cell's domain faces
  // Surface crossings along this cell's texel lines and those hidden behind each line's closest
  // one (the per-cell share of BuildStats' counts; `info --cells` shows hidden / crossings).
  uint32_t crossings = 0;
  uint32_t hidden_crossings = 0;
  double overlapRatio() const { return crossings ? double(hidden_crossings) / double(crossings) : 0.0; }
};

// Options that produced the representation; stored in the file and printed by `info`.
struct BuildOptions {
  int grid = 0;                      // 0 = auto (section 3.3.3), else the fixed N
  int texture_size = 64;             // T
  int max_grid = 64;                 // largest N auto may choose
  float overlap_threshold = 0.07f;   // auto doubles N while the overlap ratio is above this
                                     // (why 7%: kDefaultOverlapThreshold in construction.h)
  std::string cop = "center";        // "center" (the paper) or "centroid" (fitted, future work)
};

// What construction measured; stored so `info` reports it without the mesh.
struct BuildStats {
  uint64_t source_faces = 0;
  double cells_seconds = 0.0;
  double sampling_seconds = 0.0;
  // Surface crossings along all texels' projection lines, and those hidden behind the closest
  // one: hidden / total is the overlap ratio (the paper's stencil count, section 3.3.3).
  uint64_t crossings = 0;
  uint64_t hidden_crossings = 0;
  double overlapRatio() const { return crossings ? double(hidden_crossings) / double(crossings) : 0.0; }
};

struct Representation {
  // The grid: cell (i, j, k) is the cube grid_lo + cell_size * ([i, i+1] x [j, j+1] x [k, k+1]).
  glm::vec3 grid_lo{0.0f};
  float cell_size = 1.0f;
  int grid_n = 1;
  int texture_size = 64;

  std::vector<GreyCellRecord> cells;  // ascending cell index
  // B cells (inside the solid), ascending linear cell index. Every other non-G cell is W. The
  // raycaster needs the distinction: a ray inside the solid (refracted) crosses B cells as inside.
  std::vector<uint32_t> black_cells;
  uint32_t layer_count = 0;           // domain faces
  std::vector<uint16_t> distance;     // layer_count * T * T, see kDistanceEmpty
  std::vector<uint32_t> normal;       // octahedral unit normal, x in the low 16 bits (octahedral.h)
  std::vector<uint32_t> color;        // RGB8, R in the low byte, sRGB-encoded; alpha: face point
                                      // status (facePointInside)

  BuildOptions options;
  BuildStats stats;
  std::string source_name;    // file name of the source mesh (no directory)
  uint64_t source_hash = 0;   // FNV-1a 64 of the source mesh file's bytes

  size_t texelsPerLayer() const { return size_t(texture_size) * size_t(texture_size); }
  // Bytes of the maps and the cell table as the paper counts them (2 bytes per distance, plus
  // 4 per normal and 4 per color) and the G-cell table.
  size_t mapBytes() const { return size_t(layer_count) * texelsPerLayer() * (2 + 4 + 4); }
  size_t distanceBytes() const { return size_t(layer_count) * texelsPerLayer() * 2; }
};

}  // namespace cr
