// SPDX-License-Identifier: MIT
// How a mesh's triangles share their edges (countEdges: boundary, inconsistently wound and
// non-manifold edges) and the repair of inconsistent windings that loadMesh applies
// (LoadReport::rewound_triangles), both on vertices welded by position.
#include <algorithm>
#include <array>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include "mesh_internal.h"

namespace cr {

namespace meshdetail {

EdgeCounts edgeCounts(const Mesh& mesh, const std::vector<uint32_t>& weld) {
  // Each edge between welded vertices a < b is listed under a, as b and its direction (a to b,
  // or b to a); then each vertex's short list is sorted and its runs of one b counted. Linear in
  // the triangles, where sorting all edges together is not.
  const size_t n = weld.size();
  auto forEachEdge = [&](const glm::uvec3& t, auto&& visit) {
    const uint32_t w[3] = {weld[t.x], weld[t.y], weld[t.z]};
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) return;
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = w[k], b = w[(k + 1) % 3];
      visit(std::min(a, b), std::max(a, b), a > b);
    }
  };
  std::vector<uint32_t> start(n + 1, 0);
  for (const glm::uvec3& t : mesh.triangles)
    forEachEdge(t, [&](uint32_t a, uint32_t, bool) { ++start[a + 1]; });
  for (size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<uint64_t> other(start[n]);
  {
    std::vector<uint32_t> cursor(start.begin(), start.end() - 1);
    for (const glm::uvec3& t : mesh.triangles)
      forEachEdge(t, [&](uint32_t a, uint32_t b, bool backward) {
        other[cursor[a]++] = uint64_t(b) << 1 | (backward ? 1 : 0);
      });
  }
  return tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, n), EdgeCounts{},
      [&](const tbb::blocked_range<size_t>& r, EdgeCounts counts) {
        for (size_t a = r.begin(); a < r.end(); ++a) {
          const auto first = other.begin() + start[a], last = other.begin() + start[a + 1];
          std::sort(first, last);
          for (auto it = first; it != last;) {
            int64_t forward = 0, backward = 0;
            const uint64_t b = *it >> 1;
            for (; it != last && (*it >> 1) == b; ++it) ++((*it & 1) ? backward : forward);
            if (forward + backward == 1)
              ++counts.boundary;
            else if (forward + backward > 2)
              ++counts.nonmanifold;
            else if (forward == 2 || backward == 2)
              ++counts.inconsistent;
          }
        }
        return counts;
      },
      [](EdgeCounts x, const EdgeCounts& y) {
        x.boundary += y.boundary;
        x.inconsistent += y.inconsistent;
        x.nonmanifold += y.nonmanifold;
        return x;
      });
}

// Re-winds triangles so that every manifold edge is used once in each direction (the sampling
// tells a point inside the solid from one outside by the side of the triangle a line crosses
// first, construction/sampling.cpp). A breadth-first walk over the edges shared by exactly two
// triangles gives each connected piece one consistent winding; a closed piece is then turned
// outward (positive signed volume), an open one the way most of its triangles already were.
// Returns how many triangles were re-wound. Called only where the edge count found inconsistent
// edges, so a consistent mesh costs nothing.
int64_t orientConsistently(Mesh& mesh, const std::vector<uint32_t>& weld) {
  const size_t f = mesh.triangles.size();
  struct EdgeUse {
    uint64_t key;  // welded end points, smaller first
    uint32_t tri;
    uint32_t backward;  // the triangle runs the edge from the larger to the smaller point
    bool operator<(const EdgeUse& o) const { return key < o.key || (key == o.key && tri < o.tri); }
  };
  std::vector<EdgeUse> uses;
  uses.reserve(3 * f);
  for (size_t t = 0; t < f; ++t) {
    const glm::uvec3 tri = mesh.triangles[t];
    const uint32_t w[3] = {weld[tri.x], weld[tri.y], weld[tri.z]};
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = w[k], b = w[(k + 1) % 3];
      uses.push_back(
          {uint64_t(std::min(a, b)) << 32 | std::max(a, b), uint32_t(t), a > b ? 1u : 0u});
    }
  }
  tbb::parallel_sort(uses.begin(), uses.end());
  // Up to three neighbours per triangle across its manifold edges; bit 31: same direction there
  // (one of the two must be re-wound).
  constexpr uint32_t kNone = UINT32_MAX, kSame = 1u << 31;
  std::vector<std::array<uint32_t, 3>> next(f, {kNone, kNone, kNone});
  std::vector<uint8_t> open(f, 0);
  auto link = [&](uint32_t t, uint32_t v) {
    for (uint32_t& slot : next[t])
      if (slot == kNone) {
        slot = v;
        return;
      }
  };
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    if (j - i == 1) open[uses[i].tri] = 1;
    if (j - i == 2) {
      const uint32_t same = uses[i].backward == uses[i + 1].backward ? kSame : 0u;
      link(uses[i].tri, uses[i + 1].tri | same);
      link(uses[i + 1].tri, uses[i].tri | same);
    }
    i = j;
  }
  uses = {};
  std::vector<int8_t> flip(f, -1);
  std::vector<uint32_t> piece;
  int64_t rewound = 0;
  for (size_t seed = 0; seed < f; ++seed) {
    if (flip[seed] >= 0) continue;
    piece.assign(1, uint32_t(seed));
    flip[seed] = 0;
    bool isOpen = false;
    for (size_t q = 0; q < piece.size(); ++q) {
      const uint32_t t = piece[q];
      isOpen |= open[t] != 0;
      for (uint32_t v : next[t]) {
        if (v == kNone) continue;
        const uint32_t u = v & ~kSame;
        if (flip[u] >= 0) continue;  // seen (a non-orientable piece keeps the first choice)
        flip[u] = int8_t(flip[t] ^ ((v & kSame) ? 1 : 0));
        piece.push_back(u);
      }
    }
    // Outward for a closed piece; the majority's winding for an open one.
    bool invert = false;
    if (!isOpen) {
      double sixTimes = 0.0;
      for (uint32_t t : piece) {
        const glm::uvec3 tri = mesh.triangles[t];
        const glm::dvec3 a(mesh.positions[tri.x]), b(mesh.positions[tri.y]),
            c(mesh.positions[tri.z]);
        sixTimes += (flip[t] ? -1.0 : 1.0) * glm::dot(a, glm::cross(b, c));
      }
      invert = sixTimes < 0.0;
    } else {
      size_t flipped = 0;
      for (uint32_t t : piece) flipped += size_t(flip[t]);
      invert = 2 * flipped > piece.size();
    }
    for (uint32_t t : piece) {
      if ((flip[t] != 0) == invert) continue;
      std::swap(mesh.triangles[t].y, mesh.triangles[t].z);
      ++rewound;
    }
  }
  return rewound;
}

}  // namespace meshdetail

EdgeCounts countEdges(const Mesh& mesh) {
  return meshdetail::edgeCounts(mesh, weldByPosition(mesh.positions));
}

}  // namespace cr
