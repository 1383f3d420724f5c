// SPDX-License-Identifier: MIT
// The paper's representation (section 3.4): a lookup table of G cells with their projections,
// and one T x T distance and normal map per domain face (and per extra crossing layer), with a
// face point status bit per texel and, for a mesh of several colors, a color map.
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

#include <cuberelief/cells/projection.h>
#include <cuberelief/util/bounds.h>

namespace cr::glsl {
#include "map_codes.glsl"
}  // namespace cr::glsl

namespace cr {

// Distance encoding (shaders/map_codes.glsl, shared with the shaders): unorm16 of d / L, where L is
// the texel's projection-line length (projection.glsl). 65535 is reserved for "no surface on this
// texel's line" (empty), so stored distances use 0..kDistanceMaxCode.
inline constexpr uint16_t kDistanceEmpty = uint16_t(glsl::kDistanceEmpty);
inline constexpr uint16_t kDistanceMaxCode = uint16_t(glsl::kDistanceMaxCode);

// The face point status (src/DESIGN.md 3.2, 3.3): whether a texel's face point P' is inside
// the solid, and which rule decided it. The sampler writes both in the alpha byte of a texel's
// color word (SampledMaps, sampling.h: 255 - rule outside, the rule itself inside); the
// representation keeps one bit per texel (Representation::status) and the rules' counts
// (BuildStats::status_rules). The orientation of the line's first crossing decides (a back face
// first: the point is inside), on every face; on a line without one, an external face's point is
// outside (it touches a W cell), an IG cell's (case 6, whose faces lie next to B or G cells) takes
// the orientation of the first surface beyond the cell along the same line, or, with none, outside.
// The search's inside test is the status, toggled by every stored crossing closer than the sample
// (relief_trace.glsl).
enum class StatusRule : uint8_t {
  ExternalFace = 0,
  FirstCrossing = 1,
  BeyondCell = 2,
  NoSurface = 3
};
inline constexpr uint32_t kColorAlphaMask = 0xff000000u;
inline constexpr bool facePointInside(uint32_t color) { return (color >> 24) < 128u; }
inline constexpr StatusRule statusRule(uint32_t color) {
  const uint32_t a = color >> 24;
  return StatusRule(a < 128u ? a & 3u : (255u - a) & 3u);
}
inline constexpr uint32_t withFacePointStatus(uint32_t color, bool inside,
                                              StatusRule rule = StatusRule::ExternalFace) {
  return (color & ~kColorAlphaMask) | (inside ? uint32_t(rule) : 255u - uint32_t(rule)) << 24;
}
inline constexpr int kStatusRuleCount = 4;
// Bit t of a status array: first-layer texel t (layer * T^2 + j * T + i), 32 to a word, the
// lowest bit first; bits past the last texel are 0.
inline constexpr size_t statusWordCount(size_t texels) { return (texels + 31) / 32; }
inline bool statusBit(const uint32_t* words, size_t texel) {
  return ((words[texel >> 5] >> (texel & 31u)) & 1u) != 0;
}
inline void setStatusBit(uint32_t* words, size_t texel, bool inside) {
  const uint32_t bit = 1u << (texel & 31u);
  words[texel >> 5] = inside ? words[texel >> 5] | bit : words[texel >> 5] & ~bit;
}
// The color every crossing of a mesh without colors has: white, sRGB8 (codecs.h), R low.
inline constexpr uint32_t kWhiteColorCode = 0x00ffffffu;

// Crossings per texel line (src/DESIGN.md 3.1): a face stores up to BuildOptions::max_layers
// of its lines' crossings, as many as its own texels need. Per face layer l, face_layers[l] packs
// the number of crossing layers (low 4 bits, 1..kMaxCrossingLayers) and the first of its extra
// layers (the rest). Crossing 0 of face l is in distance/normal layer l; crossing m >= 1 in layer
// layer_count + extraFirst(l) + m - 1.
inline constexpr int kMaxCrossingLayers = 15;
// The default K: the largest within 1.5x the single-layer bytes on the five real meshes (the sweep
// is in construction.h, beside kDefaultOverlapThreshold's).
inline constexpr int kDefaultMaxLayers = 3;
// The default error budget of --grid auto (BuildOptions::error_p99, error_disagreement; why:
// construction.h).
inline constexpr float kDefaultErrorP99 = 5e-4f;
inline constexpr float kDefaultErrorDisagreement = 5e-4f;
inline constexpr int kDefaultMaxGrid = 32;
// The largest maps --grid auto builds (estimateMapBytes: 10 bytes per texel of every domain face,
// what the sampler fills):
// 512 MiB keeps a model within what the GPU backend can bind (2^27 texels per buffer texture on
// llvmpipe and NVIDIA alike, GL_MAX_TEXTURE_BUFFER_SIZE) and within a laptop's memory; a mesh
// that needs more for the budget stops at the N before (construction.h).
inline constexpr uint64_t kDefaultAutoMaxMapBytes = uint64_t(512) << 20;
inline constexpr uint32_t packFaceLayers(uint32_t extraFirst, uint32_t crossingLayers) {
  return extraFirst << 4 | crossingLayers;
}

struct GreyCellRecord {
  uint32_t cell = 0;           // linear cell index, i + N * (j + N * k)
  uint8_t external_faces = 0;  // bit f: face f is external (face order of projection.glsl)
  uint8_t base_case = 0;       // cases.h BaseCase
  uint8_t rotation = 0;        // cases.h rotation index taking the canonical form to this one
  glsl::CellProjection projection{};  // cell-local parameters; domainMask selects the map faces
  uint32_t first_layer = 0;           // first map layer of this cell's domain faces
  // Surface crossings along this cell's texel lines and those hidden behind each line's closest
  // one (the per-cell share of BuildStats' counts; `info --cells` shows hidden / crossings).
  uint32_t crossings = 0;
  uint32_t hidden_crossings = 0;
  double overlapRatio() const {
    return crossings ? double(hidden_crossings) / double(crossings) : 0.0;
  }
};

// How the surface bounds space (src/DESIGN.md 3.4). Solid: a closed surface, inside and outside
// hold along the whole ray (the paper). TwoSided: an open surface, a sheet a ray hits from either
// side: the search's inside/outside state is local to each G cell (relief_trace.glsl). Auto (build
// only): Solid on a closed mesh; on an open one, each grid size is built under both rules and
// the one with the smaller error on the probe rays is kept (a few-edge hole in a closed shape
// stays solid, a real sheet goes two-sided; construction.h). A built representation stores the
// rule it was given or chose, and why (Representation::surface_reason).
enum class SurfaceRule : uint8_t { Auto = 0, Solid = 1, TwoSided = 2 };
inline constexpr const char* surfaceRuleName(SurfaceRule r) {
  return r == SurfaceRule::Solid ? "solid" : r == SurfaceRule::TwoSided ? "two-sided" : "auto";
}

// Options that produced the representation; stored in the file and printed by `info`.
struct BuildOptions {
  int grid = 0;           // 0 = auto (section 3.3.3), else the fixed N
  int texture_size = 64;  // T
  // Largest N auto may choose. 32 bounds an auto build's maps to about half a GiB on meshes that
  // need it (knot1's 12K domain faces at N = 32); N = 64 would be GiB (construction.h).
  int max_grid = kDefaultMaxGrid;
  uint64_t auto_max_map_bytes = kDefaultAutoMaxMapBytes;  // not stored in the file
  // --grid auto doubles N until the error measured on probe rays (probe_error.h) meets both:
  // the p99 position error, a fraction of the bounding-box diagonal, and the fraction of the rays
  // hitting either surface that only one of them hits.
  float error_p99 = kDefaultErrorP99;
  float error_disagreement = kDefaultErrorDisagreement;
  std::string cop = "center";          // "center" (the paper) or "centroid" (fitted, future work)
  int max_layers = kDefaultMaxLayers;  // K: crossings stored per texel line, 1 = the paper
  SurfaceRule surface = SurfaceRule::Auto;
};

// The stored surface's error against the mesh on the build's probe rays (probe_error.h): the rays
// only one of the two hits, the position error where both hit (a fraction of the mesh's
// bounding-box diagonal).
struct MeasuredError {
  uint64_t rays = 0;            // probe rays traced (the disagreement's denominator)
  uint64_t hit_rays = 0;        // rays that either surface hits
  uint64_t relief_only = 0;     // the stored surface is hit, the mesh is not
  uint64_t reference_only = 0;  // the mesh is hit, the stored surface is not
  float p50 = 0, p90 = 0, p99 = 0, max = 0;

  // The fraction of the rays only one surface hits: `compare`'s hit agreement is 1 minus this over
  // the pixels of views that frame the same bounding sphere.
  double disagreement() const {
    return rays ? double(relief_only + reference_only) / double(rays) : 0.0;
  }
  // The larger of the two figures over its budget: at most 1 meets the budget.
  double score(float p99Budget, float disagreementBudget) const;
  // "p99 0.031%, 0.021% of rays disagree"
  std::string describe() const;
};

// One grid size a build tried (all of them for --grid auto, one for a fixed N), as the file keeps
// it.
struct GridTrialRecord {
  int n = 0;
  SurfaceRule surface = SurfaceRule::Solid;  // the rule of this trial's maps
  int rules_tried = 1;  // 2: --surface auto on an open mesh built this N under both rules
  uint32_t grey_cells = 0;
  uint32_t interior_grey_cells = 0;  // case 6
  uint32_t domain_faces = 0;
  uint64_t map_bytes = 0;
  uint64_t truncated_lines = 0;  // texel lines cut at kMaxCrossingsPerLine
  float overlap_ratio = 0.0f;
  MeasuredError error;
  bool has_other_rule = false;  // rules_tried == 2: the losing rule's error
  MeasuredError other_rule_error;
};

// What construction measured; stored so `info` reports it without the mesh.
struct BuildStats {
  uint64_t source_faces = 0;     // the source mesh's triangles
  uint64_t source_vertices = 0;  // and the vertices they use
  double cells_seconds = 0.0;
  double sampling_seconds = 0.0;
  // Surface crossings along all texels' projection lines, and those hidden behind the closest
  // one: hidden / total is the overlap ratio (the paper's stencil count, section 3.3.3).
  uint64_t crossings = 0;
  uint64_t hidden_crossings = 0;
  double overlapRatio() const {
    return crossings ? double(hidden_crossings) / double(crossings) : 0.0;
  }
  // First-layer texels by the rule that decided their face point's status (StatusRule order).
  uint64_t status_rules[kStatusRuleCount] = {};
  // Crossings past the max_layers stored ones: the overlap that remains.
  uint64_t crossings_beyond_layers = 0;
  // Texel lines whose stored crossings do not alternate front/back from the face point's status
  // (an open or inconsistently oriented mesh there): the toggling test is wrong along them.
  uint64_t orientation_breaks = 0;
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
  std::vector<uint32_t> face_layers;  // per domain face, packFaceLayers (see above)
  uint32_t extra_layers = 0;          // layers of the crossings beyond each face's first
  std::vector<uint16_t> distance;     // distanceLayerCount() * T * T, see kDistanceEmpty
  std::vector<uint16_t> normal;       // as distance: 16-bit octahedral unit normal of each stored
                                      // crossing (octahedral.h oct16PackPrecise)
  // statusWordCount(layer_count * T * T) words: the face point status of every texel of the
  // first layer, a bit each (statusBit), 1 inside.
  std::vector<uint32_t> status;
  // The first crossing's color, sRGB8 with R in the low byte (codecs.h; the high byte 0): either
  // layer_count * T * T of them, or none when every crossing has the same color, uniform_color (a
  // mesh without colors: kWhiteColorCode).
  std::vector<uint32_t> color;
  uint32_t uniform_color = kWhiteColorCode;

  BuildOptions options;
  BuildStats stats;
  SurfaceRule surface = SurfaceRule::Solid;  // never Auto: the rule the build chose
  // How the grid and the surface rule were chosen: every grid size tried, in order (the last is
  // this representation's unless the search kept an earlier, better one), and why each choice.
  std::vector<GridTrialRecord> grid_trials;
  std::string grid_reason;
  std::string surface_reason;
  // The source mesh's bounding box (the cameras of the standard views frame it, camera.h).
  Bounds3 source_bounds;
  std::string source_name;   // file name of the source mesh (no directory)
  uint64_t source_hash = 0;  // FNV-1a 64 of the source mesh file's bytes

  size_t texelsPerLayer() const { return size_t(texture_size) * size_t(texture_size); }
  size_t firstLayerTexels() const { return size_t(layer_count) * texelsPerLayer(); }
  bool hasColorMaps() const { return !color.empty(); }
  // First-layer texel t's face point status and color.
  bool insideAt(size_t t) const { return statusBit(status.data(), t); }
  uint32_t colorCode(size_t t) const { return color.empty() ? uniform_color : color[t]; }
  uint32_t crossingLayers(uint32_t layer) const { return face_layers[layer] & 15u; }
  uint32_t extraFirst(uint32_t layer) const { return face_layers[layer] >> 4; }
  uint32_t distanceLayerCount() const { return layer_count + extra_layers; }
  // Bytes of the maps: 2 per distance and 2 per normal for every stored crossing, the status words,
  // 4 per color where there are color maps; and what the same faces cost with one crossing per
  // texel.
  size_t mapBytes() const {
    return size_t(distanceLayerCount()) * texelsPerLayer() * (2 + 2) + firstLayerMapBytes();
  }
  size_t singleLayerMapBytes() const {
    return size_t(layer_count) * texelsPerLayer() * (2 + 2) + firstLayerMapBytes();
  }
  size_t firstLayerMapBytes() const {
    return statusWordCount(firstLayerTexels()) * 4 + color.size() * 4;
  }
  size_t distanceBytes() const { return size_t(distanceLayerCount()) * texelsPerLayer() * 2; }
};

}  // namespace cr
