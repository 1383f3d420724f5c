// SPDX-License-Identifier: MIT
// A small, valid Representation made without a mesh or the sampler, for the file-format and CLI
// tests: G cells cycling through all ten base cases (rotated), the paper's projections, and maps of
// random codes with some empty texels. The same seed gives the same Representation.
#pragma once
#include <bit>
#include <random>
#include <vector>

#include <cuberelief/cells/cases.h>
#include <cuberelief/cells/octahedral.h>
#include <cuberelief/representation/codecs.h>
#include <cuberelief/representation/representation.h>

namespace cr::testing {

// One texel in this many is empty: enough of both kinds in a 2 x 2 map.
inline constexpr uint32_t kSyntheticEmptyOneIn = 5;

inline Representation makeSyntheticRepresentation(uint32_t seed, int grid_n, int texture_size,
                                                  int cell_count) {
  std::mt19937 rng(seed);
  Representation rep;
  rep.grid_n = grid_n;
  rep.texture_size = texture_size;
  rep.grid_lo = {-1.25f, 0.5f, -3.0f};
  rep.cell_size = 0.375f;
  // Spread the cells over the grid in ascending order; cell_count must not exceed N^3.
  const uint32_t total = uint32_t(grid_n * grid_n * grid_n);
  const uint32_t stride = total / uint32_t(cell_count);
  for (int g = 0; g < cell_count; ++g) {
    GreyCellRecord c;
    c.cell = uint32_t(g) * stride + (stride > 1 ? uint32_t(g) % 2 : 0);
    const BaseCase base = BaseCase(g % kBaseCaseCount);
    c.external_faces =
        rotateFaceMask(cubeRotations()[size_t(g * 7) % 24], canonicalExternalMask(base));
    const FaceConfiguration& fc = classifyFaces(c.external_faces);
    c.base_case = uint8_t(fc.baseCase);
    c.rotation = fc.rotation;
    c.projection = paperProjection(c.external_faces);
    c.first_layer = rep.layer_count;
    rep.layer_count += uint32_t(std::popcount(c.projection.domainMask));
    c.crossings = rng() % 1000;
    c.hidden_crossings = c.crossings / 3;
    rep.cells.push_back(c);
  }
  // B cells: every third cell between G cells (which sit at g * stride and g * stride + 1).
  for (uint32_t cell = 0; cell < total; ++cell) {
    const uint32_t offset = stride > 0 ? cell % stride : 0;
    if (offset >= 2 && cell % 3 == 0 && cell < uint32_t(cell_count) * stride)
      rep.black_cells.push_back(cell);
  }
  const size_t texels = size_t(rep.layer_count) * rep.texelsPerLayer();
  std::normal_distribution<float> gauss;
  std::vector<uint32_t> words;  // the sampler's color words: random colors and statuses
  for (size_t t = 0; t < texels; ++t) {
    const bool empty = rng() % kSyntheticEmptyOneIn == 0;
    rep.distance.push_back(empty ? kDistanceEmpty
                                 : uint16_t(rng() % (uint32_t(kDistanceMaxCode) + 1)));
    glm::vec3 n{gauss(rng), gauss(rng), gauss(rng)};
    if (glm::length(n) < 1e-3f) n = {0.0f, 0.0f, 1.0f};
    rep.normal.push_back(uint16_t(glsl::oct16PackPrecise(n)));
    words.push_back(uint32_t(rng()));
  }
  storeFirstLayer(rep, words);
  // Every third face keeps a second and every fifth a third crossing per texel, after the first
  // (codes ascend along a line), so multi-layer storage is exercised too.
  std::vector<std::vector<uint16_t>> extraDistance;
  for (uint32_t l = 0; l < rep.layer_count; ++l) {
    const uint32_t k = l % 5 == 0 ? 3 : (l % 3 == 0 ? 2 : 1);
    rep.face_layers.push_back(packFaceLayers(rep.extra_layers, k));
    for (uint32_t m = 1; m < k; ++m) {
      for (size_t t = 0; t < rep.texelsPerLayer(); ++t) {
        const size_t first = size_t(l) * rep.texelsPerLayer() + t;
        const uint16_t below = rep.distance[first];
        const bool empty = below == kDistanceEmpty || rng() % 2 == 0;
        const uint32_t from = below == kDistanceEmpty ? 0u : below;
        rep.distance.push_back(empty ? kDistanceEmpty
                                     : uint16_t(from + rng() % (kDistanceMaxCode - from + 1u)));
        rep.normal.push_back(uint16_t(glsl::oct16PackPrecise(glm::vec3(0.0f, 1.0f, 0.0f))));
      }
    }
    rep.extra_layers += k - 1;
  }
  rep.options.grid = 0;
  rep.options.texture_size = texture_size;
  rep.options.max_grid = 32;
  rep.options.error_p99 = 0.0625f;
  rep.options.error_disagreement = 0.03125f;
  rep.options.cop = "centroid";
  rep.options.max_layers = 3;
  rep.stats.source_faces = 16500;
  rep.stats.source_vertices = 8252;  // a closed genus-0 mesh's F / 2 + 2
  rep.stats.crossings = 1000 + seed;
  rep.stats.hidden_crossings = 37;
  rep.stats.crossings_beyond_layers = 5;
  rep.stats.orientation_breaks = 2;
  rep.stats.cells_seconds = 0.25;
  rep.stats.sampling_seconds = 1.5;
  rep.source_name = "synthetic mesh.ply";
  rep.source_hash = 0x0123456789abcdefull ^ seed;
  rep.source_bounds.lo = glm::vec3(-1.0f, -0.5f, -0.25f);
  rep.source_bounds.hi = glm::vec3(1.0f, 0.5f + 0.001f * float(seed), 0.25f);
  rep.grid_reason = "N = 2 meets the error budget (synthetic)";
  rep.surface_reason = "open mesh (6 boundary edges): solid measured better";
  for (int n : {1, 2}) {
    GridTrialRecord t;
    t.n = n;
    t.surface = n == 1 ? SurfaceRule::TwoSided : SurfaceRule::Solid;
    t.rules_tried = 2;
    t.grey_cells = uint32_t(n * n);
    t.interior_grey_cells = uint32_t(n - 1);
    t.domain_faces = uint32_t(3 * n);
    t.map_bytes = 40960ull * uint64_t(n);
    t.truncated_lines = uint64_t(n) + seed;
    t.overlap_ratio = 0.125f / float(n);
    t.error = {131072, 50000 + seed, 17, uint64_t(n), 1e-5f, 2e-4f, 6e-4f / float(n), 0.5f};
    t.has_other_rule = true;
    t.other_rule_error = {131072, 51000, 400, 3, 2e-5f, 3e-4f, 9e-3f, 0.75f};
    rep.grid_trials.push_back(t);
  }
  return rep;
}

}  // namespace cr::testing
