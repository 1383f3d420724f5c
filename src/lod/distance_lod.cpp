// SPDX-License-Identifier: MIT
#include <cuberelief/lod/distance_lod.h>

#include <algorithm>
#include <array>
#include <cmath>

#include <tbb/parallel_for.h>

#include <cuberelief/cells/octahedral.h>
#include <cuberelief/cells/projection.h>
#include <cuberelief/representation/codecs.h>
#include <cuberelief/search/relief_cpu_env.h>
#include <cuberelief/util/error.h>

namespace cr {

namespace {

constexpr int kMinLevelSize = 2;
constexpr int kChildren = 4;  // child c is at offset (c % 2, c / 2)
// Edge-adjacent child pairs of a 2 x 2 group (the diagonal pairs are joined through these).
constexpr std::array<std::array<int, 2>, 4> kChildEdges = {{{0, 1}, {0, 2}, {1, 3}, {2, 3}}};

// The surface points and normals of one distance layer of a level, for the jump test.
struct LayerPoints {
  std::vector<glm::vec3> point;
  std::vector<glm::vec3> normal;
};

LayerPoints layerPoints(const DistanceLevel& level, uint32_t layer,
                        const glsl::CellProjection& proj, int face) {
  LayerPoints lp;
  lp.point.resize(level.texelsPerLayer());
  lp.normal.resize(level.texelsPerLayer());
  for (int j = 0; j < level.size; ++j)
    for (int i = 0; i < level.size; ++i) {
      const size_t k = size_t(j) * size_t(level.size) + size_t(i);
      const size_t at = level.index(layer, i, j);
      if (level.distance[at] == kDistanceEmpty) continue;
      lp.point[k] = texelSurfacePoint(proj, face, glm::ivec2(i, j), level.size, level.distance[at]);
      lp.normal[k] = glsl::oct16Unpack(level.normal[at]);
    }
  return lp;
}

// Which children of a group form the chosen sheet (bit c for child c), from their texel indices
// in the layer (k[c]) and whether they hold a crossing.
unsigned chooseSheet(const std::array<size_t, kChildren>& k,
                     const std::array<bool, kChildren>& full,
                     const std::array<uint16_t, kChildren>& code, const LayerPoints& lp,
                     float spacing) {
  std::array<int, kChildren> root = {0, 1, 2, 3};
  auto find = [&](int c) {
    while (root[size_t(c)] != c) c = root[size_t(c)];
    return c;
  };
  for (const auto& e : kChildEdges) {
    const size_t a = size_t(e[0]), b = size_t(e[1]);
    if (!full[a] || !full[b]) continue;
    if (continuousSurface(lp.point[k[a]], lp.normal[k[a]], lp.point[k[b]], lp.normal[k[b]],
                          spacing))
      root[size_t(find(e[1]))] = find(e[0]);
  }
  unsigned best = 0;
  int bestCount = 0;
  double bestMean = 0.0;
  for (int r = 0; r < kChildren; ++r) {
    unsigned mask = 0;
    int count = 0;
    double sum = 0.0;
    for (int c = 0; c < kChildren; ++c)
      if (full[size_t(c)] && find(c) == r) {
        mask |= 1u << c;
        ++count;
        sum += code[size_t(c)];
      }
    if (count == 0) continue;
    const double mean = sum / count;
    if (count > bestCount || (count == bestCount && mean < bestMean)) {
      best = mask;
      bestCount = count;
      bestMean = mean;
    }
  }
  return best;
}

DistanceLevel coarsen(const Representation& rep, const std::vector<DistanceLayerInfo>& info,
                      const DistanceLevel& fine) {
  DistanceLevel out;
  out.size = fine.size / 2;
  const size_t layers = rep.distanceLayerCount();
  out.distance.assign(layers * out.texelsPerLayer(), kDistanceEmpty);
  out.normal.assign(layers * out.texelsPerLayer(), 0u);
  out.color.assign(size_t(rep.layer_count) * out.texelsPerLayer(), 0u);
  const float spacing = 1.0f / float(fine.size);
  tbb::parallel_for(size_t(0), layers, [&](size_t layer) {
    const DistanceLayerInfo& li = info[layer];
    const glsl::CellProjection& proj = rep.cells[li.grey].projection;
    const LayerPoints lp = layerPoints(fine, uint32_t(layer), proj, li.face);
    const bool withColor = layer < rep.layer_count;
    for (int j = 0; j < out.size; ++j)
      for (int i = 0; i < out.size; ++i) {
        std::array<size_t, kChildren> k{};
        std::array<size_t, kChildren> at{};
        std::array<bool, kChildren> full{};
        std::array<uint16_t, kChildren> code{};
        for (int c = 0; c < kChildren; ++c) {
          const int ci = std::min(2 * i + c % 2, fine.size - 1),
                    cj = std::min(2 * j + c / 2, fine.size - 1);
          k[size_t(c)] = size_t(cj) * size_t(fine.size) + size_t(ci);
          at[size_t(c)] = fine.index(uint32_t(layer), ci, cj);
          code[size_t(c)] = fine.distance[at[size_t(c)]];
          full[size_t(c)] = code[size_t(c)] != kDistanceEmpty;
        }
        const size_t dst = out.index(uint32_t(layer), i, j);
        const unsigned sheet = chooseSheet(k, full, code, lp, spacing);
        if (sheet == 0) {
          if (withColor) out.color[dst] = fine.color[at[0]];
          continue;
        }
        double sum = 0.0;
        glm::vec3 n(0.0f), color(0.0f);
        int count = 0, first = -1;
        for (int c = 0; c < kChildren; ++c) {
          if (!((sheet >> c) & 1u)) continue;
          if (first < 0) first = c;
          ++count;
          sum += code[size_t(c)];
          n += lp.normal[k[size_t(c)]];
          if (withColor) color += glm::vec3(decodeColorSrgb8(fine.color[at[size_t(c)]]));
        }
        out.distance[dst] = uint16_t(std::lround(sum / count));
        out.normal[dst] = uint16_t(glsl::oct16PackPrecise(
            glm::dot(n, n) > 0.0f ? glm::normalize(n) : lp.normal[k[size_t(first)]]));
        if (withColor) out.color[dst] = encodeColorSrgb8(color / float(count)) & ~kColorAlphaMask;
      }
  });
  return out;
}

}  // namespace

int maxDistanceLevels(const Representation& rep) {
  int levels = 1;
  while (distanceLevelSize(rep.texture_size, levels) >= kMinLevelSize) ++levels;
  return levels;
}

void checkDistanceLevel(const Representation& rep, int level, const std::string& what) {
  const int levels = maxDistanceLevels(rep);
  if (level < 0 || level >= levels)
    throw Error(ExitCode::Usage, "--lod " + std::to_string(level) + " is outside [0, " +
                                     std::to_string(levels - 1) + "] for " + what + " (maps of " +
                                     std::to_string(rep.texture_size) + " x " +
                                     std::to_string(rep.texture_size) + " texels)");
}

std::vector<DistanceLayerInfo> distanceLayerInfo(const Representation& rep) {
  std::vector<DistanceLayerInfo> info(rep.distanceLayerCount());
  for (uint32_t g = 0; g < rep.cells.size(); ++g) {
    const GreyCellRecord& cell = rep.cells[g];
    uint32_t layer = cell.first_layer;
    for (int face = 0; face < 6; ++face) {
      if (!glsl::isDomainFace(cell.projection, face)) continue;
      for (uint32_t m = 0; m < rep.crossingLayers(layer); ++m) {
        const uint32_t at = m == 0 ? layer : rep.layer_count + rep.extraFirst(layer) + m - 1;
        info[at] = {g, face, layer, int(m)};
      }
      ++layer;
    }
  }
  return info;
}

glm::vec3 texelSurfacePoint(const glsl::CellProjection& projection, int face, glm::ivec2 texel,
                            int size, uint16_t code) {
  const glm::vec2 uv = glsl::texelCenterUV(texel, size);
  const glsl::ProjectionLine line = glsl::projectionLine(projection, face, uv);
  return line.start + decodeDistance(code, line.length) * line.dir;
}

float storedFraction(const Representation& rep, const DistanceLevel& level, uint32_t layer,
                     glm::vec2 uv) {
  // No search runs here, so no cell is entered: the entry tables are left out. The level's maps.
  glsl::ReliefCpuEnv env = reliefCpuEnv(rep, nullptr, nullptr);
  env.distance = level.distance.data();
  env.normal = level.normal.data();
  env.color = level.color.data();  // (the status is level 0's: only distances are read here)
  env.map_size = level.size;
  return env.reliefStoredFraction(int(layer), uv, level.size);
}

bool continuousSurface(glm::vec3 pa, glm::vec3 na, glm::vec3 pb, glm::vec3 nb, float spacing) {
  const glm::vec3 d = pb - pa;
  return std::min(std::abs(glm::dot(d, na)), std::abs(glm::dot(d, nb))) <= spacing;
}

std::vector<DistanceLevel> buildDistanceLevels(const Representation& rep, int levels) {
  levels = std::clamp(levels, 1, maxDistanceLevels(rep));
  std::vector<DistanceLevel> out;
  out.reserve(size_t(levels));
  DistanceLevel base;
  base.size = rep.texture_size;
  base.distance = rep.distance;
  base.normal = rep.normal;
  base.color.resize(rep.firstLayerTexels());
  for (size_t t = 0; t < base.color.size(); ++t) base.color[t] = rep.colorCode(t);
  out.push_back(std::move(base));
  if (levels > 1) {
    const std::vector<DistanceLayerInfo> info = distanceLayerInfo(rep);
    while (int(out.size()) < levels) out.push_back(coarsen(rep, info, out.back()));
  }
  return out;
}

}  // namespace cr
