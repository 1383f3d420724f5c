// SPDX-License-Identifier: MIT
// The tables behind the relief search's empty-space skipping (shaders/relief_skip.glsl), derived
// from a Representation when a backend loads it:
// - per grid cell: its G index, or for a W or B cell its reach r: every cell within r of it along
//   each axis (the (2r+1)^3 box around it, clipped to the grid) is of its kind;
// - per G cell, B x B x B sub-cells: occupied (0) where the inside test of the search may change
//   value, else the test's constant answer (bit 7, kSubcellInside) and 1 + the reach of the empty
//   box around it in this cell (bits 0..6).
//
// A sub-cell is proved empty, not sampled: every place where the inside test can change marks the
// sub-cells its bounding box touches (dilated by kSkipDilation). Those places, per domain face and
// per quad of four texel centers (the bilinear lookup's cell, extended by the half texel of border
// extrapolation):
// - each stored crossing layer: its values over the quad lie within the range of its bilinear
//   patch (the corners of the extended quad) or of its codes (the nearest-texel fallback where a
//   code is empty), and where some of the four texels have the layer and some not, the lines
//   differ from that range on to the line's end;
// - the face point's status, where the search reads it: where the four disagree, the whole line;
// - the boundary between two adjacent domain faces' regions (the lines through their common edge)
//   and, for the planar kind, the plane where the two faces' lines meet: wherever the two faces'
//   edge lines answer differently away from their own crossings.
// Each place is a box of (u, v) times a range of delta (the fraction of the line); its points are
// P' + delta (E - P'), multilinear in (u, v, delta) for every kind, so the box's 8 corners bound
// it.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <cuberelief/representation/representation.h>

namespace cr::glsl {
#include "skip_constants.glsl"
}  // namespace cr::glsl

namespace cr {

// B, the sub-cells per G cell side, chosen by measurement (results/bench/README.md).
inline constexpr int kDefaultSubcells = 24;
// The codes hold 1 + reach in 7 bits, so B <= 127; 32 already costs 32 KiB per G cell.
inline constexpr int kMaxSubcells = 32;
// Sub-cell code bits (shaders/skip_constants.glsl, shared with the search).
inline constexpr uint8_t kSubcellInside = uint8_t(glsl::kSubcellInside);
inline constexpr uint8_t kSubcellReachMask = uint8_t(glsl::kSubcellReachMask);
// Dilation of every changing place's box, in cells: a few hundred float ulps of the search's
// cell-local coordinates (rays from ten cell lengths away keep ~1e-6 of a cell), so a sample whose
// rounding moves it across a box's edge still sees its sub-cell marked.
inline constexpr float kSkipDilation = 2.0e-4f;

// A W or B cell's entry, as relief_skip.glsl decodes it.
constexpr int32_t skipEntryCode(bool black, int reach) {
  return -1 - (2 * reach + (black ? 1 : 0));
}
// Whether a W or B cell's entry (< 0) is a B cell's.
constexpr bool skipEntryBlack(int32_t entry) { return ((-entry - 1) & 1) != 0; }

struct SkipGrid {
  int subcells = 0;              // B
  std::vector<int32_t> entries;  // per grid cell (linear index): G index, or skipEntryCode
  std::vector<uint8_t> codes;    // per G cell B^3 codes, sub-cell x + B (y + B z)
  size_t occupied = 0;           // occupied sub-cells, over all G cells
  double seconds = 0.0;          // time to build
  size_t bytes() const { return entries.size() * sizeof(int32_t) + codes.size(); }
  double occupiedFraction() const {
    return codes.empty() ? 0.0 : double(occupied) / double(codes.size());
  }
};

// Per cell of the N^3 grid: its G index, or -1 (W) / -2 (B), as relief_trace.glsl's
// reliefCellEntry returns it. The GPU uploads the same table.
std::vector<int32_t> buildCellEntryTable(const Representation& rep);

// Throws cr::Error(Usage) for B outside 1..kMaxSubcells; `rep` must be consistent (the .ccr
// reader's and the construction's checks).
SkipGrid buildSkipGrid(const Representation& rep, int subcells = kDefaultSubcells);

}  // namespace cr
