// SPDX-License-Identifier: MIT
// Levels of detail of a representation's maps (the paper's section 3.5.1: the maps are
// geometry images, so they mip-map). Level 0 is the maps as stored (T x T); level L has
// size T >> L, down to 2 x 2. Each level keeps Representation's layer layout: distanceLayerCount()
// distance and normal layers (every stored crossing), layer_count color layers.
//
// HOW A COARSE TEXEL IS MADE FROM ITS 2 x 2 CHILDREN (per distance layer, so per crossing rank)
// - The children are texels (2i, 2j), (2i+1, 2j), (2i, 2j+1), (2i+1, 2j+1) of the finer level,
//   clamped to its size (an odd size repeats its last row and column). Their centers lie around
//   the coarse texel's center, half a fine texel away on both axes.
// - Empty children take no part. All four empty: the coarse texel is empty. Otherwise it holds a
//   value: the coarse level covers what any child covered, so coarse patches do not shrink away
//   from their neighbours at every level (a surface's edge moves by less than one coarse texel).
// - The non-empty children are split into sheets: two edge-adjacent children are on the same
//   sheet unless a jump separates them (continuousSurface below). The coarse texel takes the
//   largest sheet (ties: the one nearest the face, whose distance is smallest, as crossing 0 is
//   the nearest), and never mixes two: its distance code is the mean of that sheet's codes, its
//   normal their normalized mean, its color (the face's first crossing) the mean of their linear
//   colors.
// - Why a mean of codes: a code is d / L at the texel's own center (representation.h). For a
//   smooth surface d / L is a smooth function of (u, v), and the four children sit symmetrically
//   around the coarse center, so their mean is its value there to second order.
//
// THE JUMP TEST, and why its threshold is one texel
// Two texels' surface points Pa, Pb (cell-local) with stored normals na, nb are on one sheet when
// Pb lies within one texel spacing h (= 1 / size, the face's texel pitch at that level) of the
// tangent plane of Pa, or Pa within h of Pb's: min(|(Pb - Pa).na|, |(Pa - Pb).nb|) <= h.
// - A surface sampled every h cannot show detail finer than h: a smooth sheet whose radius of
//   curvature is above h/2 leaves its tangent plane by less than h between neighbouring samples
//   (s^2 / 2R with s ~ h), at any slope, since the test is along the normal, not along the line.
// - Two different sheets seen along the line (a front and the surface behind it, or the two
//   sides of an occluding contour) are apart along the line, which is not in their tangent
//   planes, so they differ by more than h unless they are closer than one texel, where the level
//   cannot separate them anyway.
// - The quantization of the codes (L / 65534, about 2e-5 of a cell) is far below h at any level.
// - The smaller of the two tests decides, so a crease, where one side's shading normal is off the
//   other side's tangent plane, is still one sheet.
// The reconstruction (reconstruct.h) makes a quad only between texels this test calls one sheet,
// so the mesh and the levels agree on where the surface jumps.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include <cuberelief/cells/projection.h>
#include <cuberelief/representation/representation.h>

namespace cr {

struct DistanceLevel {
  int size = 0;                    // texels per map side
  std::vector<uint16_t> distance;  // distanceLayerCount() * size^2 codes, kDistanceEmpty empty
  std::vector<uint16_t> normal;    // as distance: 16-bit octahedral codes (octahedral.h), 0 where
                                   // empty
  std::vector<uint32_t> color;     // layer_count * size^2: sRGB RGB8 (Representation::colorCode)
  size_t texelsPerLayer() const { return size_t(size) * size_t(size); }
  size_t index(uint32_t layer, int i, int j) const {
    return (size_t(layer) * size_t(size) + size_t(j)) * size_t(size) + size_t(i);
  }
};

// How many levels the maps have: sizes T, T >> 1, ... down to the last one >= 2.
int maxDistanceLevels(const Representation& rep);
// Throws cr::Error(Usage) naming `what` (the file) unless 0 <= level < maxDistanceLevels(rep).
void checkDistanceLevel(const Representation& rep, int level, const std::string& what);
// Size of level `level` of a T x T map: T >> level.
inline int distanceLevelSize(int textureSize, int level) { return textureSize >> level; }

// Levels 0 .. levels - 1 (level 0 a copy of the maps); `levels` is clamped to
// [1, maxDistanceLevels(rep)].
std::vector<DistanceLevel> buildDistanceLevels(const Representation& rep, int levels);

// What a distance layer is: which G cell (index into rep.cells), which face of that cell, which
// face layer (its color layer, 0..layer_count-1) and which crossing of the face's lines.
struct DistanceLayerInfo {
  uint32_t grey = 0;
  int face = 0;
  uint32_t face_layer = 0;
  int crossing = 0;
};
// One entry per distance layer (distanceLayerCount()).
std::vector<DistanceLayerInfo> distanceLayerInfo(const Representation& rep);

// The cell-local surface point of a texel of a level: its center's projection line at the stored
// fraction (code / kDistanceMaxCode) of the line's length. `code` must not be kDistanceEmpty.
glm::vec3 texelSurfacePoint(const glsl::CellProjection& projection, int face, glm::ivec2 texel,
                            int size, uint16_t code);

// The stored distance at `uv` on distance layer `layer` of a level, as a fraction of its projection
// line's length, as the ray-cast search reads it (relief_trace.glsl's reliefStoredFraction, the
// same code): bilinear between the four nearest texel centers, extrapolated linearly from the last
// two in the half texel along the face's border, the nearest texel's value next to an empty texel;
// -1 where the nearest texel is empty. `rep` is the representation the level was built from.
float storedFraction(const Representation& rep, const DistanceLevel& level, uint32_t layer,
                     glm::vec2 uv);

// The jump test above: true when the two texels' surface points (cell-local, with unit normals)
// are on one sheet at texel pitch `spacing` (cell-local).
bool continuousSurface(glm::vec3 pa, glm::vec3 na, glm::vec3 pb, glm::vec3 nb, float spacing);

}  // namespace cr
