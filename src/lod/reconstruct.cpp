// SPDX-License-Identifier: MIT
#include <cuberelief/lod/reconstruct.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include <tbb/parallel_for.h>

#include <cuberelief/cells/cells.h>
#include <cuberelief/cells/octahedral.h>
#include <cuberelief/representation/codecs.h>
#include <cuberelief/util/stopwatch.h>

namespace cr {

namespace {

// Corner c of a 2 x 2 group is at texel offset (c % 2, c / 2); its edges and the two ways to cut
// it.
constexpr std::array<std::array<int, 2>, 4> kGroupEdges = {{{0, 1}, {0, 2}, {1, 3}, {2, 3}}};
using Tri = std::array<int, 3>;
constexpr std::array<std::array<Tri, 2>, 2> kQuadSplits = {{
    {{{0, 1, 3}, {0, 3, 2}}},  // diagonal 0-3
    {{{0, 1, 2}, {1, 3, 2}}},  // diagonal 1-2
}};

// One patch (distance layer) as it is built, before it joins the mesh.
struct Patch {
  std::vector<glm::vec3> positions, normals, colors;
  std::vector<glm::uvec3> triangles;
  std::vector<int> vertex_of;  // per node (PatchGrid): its vertex in `positions`, -1 for none
  uint64_t quads = 0, corners = 0, jumps = 0, isolated = 0;
};

// The nodes a patch's groups join: the texels of the level, and with border groups one more row
// and column on every side, on the face's border (node (x, y) is texel (x, y) - border, clamped).
struct PatchGrid {
  int size = 0;    // texels per side
  int border = 0;  // 1 with border groups
  int side() const { return size + 2 * border; }
  size_t nodes() const { return size_t(side()) * size_t(side()); }
  glm::ivec2 node(size_t k) const {
    return glm::ivec2(int(k % size_t(side())), int(k / size_t(side()))) - border;
  }
  glm::ivec2 texel(glm::ivec2 n) const {
    return glm::clamp(n, glm::ivec2(0), glm::ivec2(size - 1));
  }
};

struct LayerTexels {
  std::vector<glm::vec3> point;   // cell-local: the node's texel's surface point (the tests')
  std::vector<glm::vec3> drawn;   // cell-local: where the node is drawn (point, or on the border)
  std::vector<glm::vec3> normal;  // unit
  std::vector<bool> full;
};

// How well a triangle's plane agrees with its corners' stored normals (either winding).
float splitAgreement(const Tri& t, const std::array<glm::vec3, 4>& p,
                     const std::array<glm::vec3, 4>& n) {
  const glm::vec3 c =
      glm::cross(p[size_t(t[1])] - p[size_t(t[0])], p[size_t(t[2])] - p[size_t(t[0])]);
  const float len = glm::length(c);
  if (!(len > 0.0f)) return 0.0f;
  const glm::vec3 g = c / len;
  float s = 0.0f;
  for (int v : t) s += glm::dot(g, n[size_t(v)]);
  return std::abs(s);
}

Patch buildPatch(const Representation& rep, const DistanceLevel& level, uint32_t layer,
                 const DistanceLayerInfo& li, const PatchGrid& pg) {
  const int size = level.size, side = pg.side();
  const GreyCellRecord& cell = rep.cells[li.grey];
  Grid grid;
  grid.n = rep.grid_n;
  const glm::ivec3 ijk = grid.coords(cell.cell);
  LayerTexels lt;
  lt.point.resize(pg.nodes());
  lt.drawn.resize(pg.nodes());
  lt.normal.resize(pg.nodes());
  lt.full.assign(pg.nodes(), false);
  for (size_t k = 0; k < pg.nodes(); ++k) {
    const glm::ivec2 n = pg.node(k), t = pg.texel(n);
    const uint16_t code = level.distance[level.index(layer, t.x, t.y)];
    if (code == kDistanceEmpty) continue;
    lt.full[k] = true;
    lt.point[k] = texelSurfacePoint(cell.projection, li.face, t, size, code);
    lt.normal[k] = glsl::oct16Unpack(level.normal[level.index(layer, t.x, t.y)]);
    lt.drawn[k] = lt.point[k];
    if (n != t) {  // on the border, as mesh_raster.vert places it
      const glm::vec2 uv =
          glm::clamp((glm::vec2(n) + 0.5f) / float(size), glm::vec2(0.0f), glm::vec2(1.0f));
      const glsl::ProjectionLine line = glsl::projectionLine(cell.projection, li.face, uv);
      lt.drawn[k] = line.start +
                    std::max(storedFraction(rep, level, layer, uv), 0.0f) * line.length * line.dir;
      // Extrapolated across a jump, the corner keeps the edge texel's own distance.
      if (!continuousSurface(lt.point[k], lt.normal[k], lt.drawn[k], lt.normal[k],
                             1.0f / float(size)))
        lt.drawn[k] = line.start + float(code) / float(kDistanceMaxCode) * line.length * line.dir;
    }
  }
  const float spacing = 1.0f / float(size);
  Patch patch;
  std::vector<int>& vertexOf = patch.vertex_of;
  vertexOf.assign(pg.nodes(), -1);
  auto vertex = [&](size_t k) {
    if (vertexOf[k] >= 0) return uint32_t(vertexOf[k]);
    vertexOf[k] = int(patch.positions.size());
    patch.positions.push_back(glsl::cellLocalToWorld(rep.grid_lo, rep.cell_size, ijk, lt.drawn[k]));
    patch.normals.push_back(lt.normal[k]);
    const glm::ivec2 t = pg.texel(pg.node(k));
    patch.colors.push_back(
        glm::vec3(decodeColorSrgb8(level.color[level.index(li.face_layer, t.x, t.y)])));
    return uint32_t(vertexOf[k]);
  };
  for (int j = 0; j + 1 < side; ++j)
    for (int i = 0; i + 1 < side; ++i) {
      std::array<size_t, 4> k{};
      std::array<glm::vec3, 4> p{}, d{}, nrm{};
      std::array<bool, 4> full{};
      int count = 0;
      for (int c = 0; c < 4; ++c) {
        k[size_t(c)] = size_t(j + c / 2) * size_t(side) + size_t(i + c % 2);
        full[size_t(c)] = lt.full[k[size_t(c)]];
        p[size_t(c)] = lt.point[k[size_t(c)]];
        d[size_t(c)] = lt.drawn[k[size_t(c)]];
        nrm[size_t(c)] = lt.normal[k[size_t(c)]];
        count += full[size_t(c)] ? 1 : 0;
      }
      if (count < 3) continue;
      auto joined = [&](int a, int b) {
        return full[size_t(a)] && full[size_t(b)] &&
               continuousSurface(p[size_t(a)], nrm[size_t(a)], p[size_t(b)], nrm[size_t(b)],
                                 spacing);
      };
      std::vector<Tri> tris;
      bool allJoined = count == 4;
      for (const auto& e : kGroupEdges) allJoined = allJoined && joined(e[0], e[1]);
      if (allJoined) {
        const float a =
            splitAgreement(kQuadSplits[0][0], p, nrm) + splitAgreement(kQuadSplits[0][1], p, nrm);
        const float b =
            splitAgreement(kQuadSplits[1][0], p, nrm) + splitAgreement(kQuadSplits[1][1], p, nrm);
        const auto& split = kQuadSplits[b > a ? 1 : 0];
        tris = {split[0], split[1]};
        ++patch.quads;
      } else {
        // One triangle of three corners that are all joined (the fourth is empty or past a jump).
        for (int omit = 0; omit < 4 && tris.empty(); ++omit) {
          Tri t{};
          int m = 0;
          for (int c : {0, 1, 3, 2})  // around the group, so t keeps the group's winding
            if (c != omit) t[size_t(m++)] = c;
          if (joined(t[0], t[1]) && joined(t[1], t[2]) && joined(t[2], t[0])) tris.push_back(t);
        }
        if (tris.empty()) {
          ++patch.jumps;
        } else {
          ++patch.corners;
          if (count == 4) ++patch.jumps;
        }
      }
      for (const Tri& t : tris) {
        // Wound by the triangle as drawn (at a border group the tests' points coincide in pairs).
        const glm::vec3 g =
            glm::cross(d[size_t(t[1])] - d[size_t(t[0])], d[size_t(t[2])] - d[size_t(t[0])]);
        const glm::vec3 facing = nrm[size_t(t[0])] + nrm[size_t(t[1])] + nrm[size_t(t[2])];
        glm::uvec3 tri(vertex(k[size_t(t[0])]), vertex(k[size_t(t[1])]), vertex(k[size_t(t[2])]));
        if (glm::dot(g, facing) < 0.0f) std::swap(tri.y, tri.z);
        patch.triangles.push_back(tri);
      }
    }
  for (size_t k = 0; k < lt.full.size(); ++k) {
    const glm::ivec2 n = pg.node(k);
    patch.isolated += lt.full[k] && vertexOf[k] < 0 && n == pg.texel(n) ? 1 : 0;
  }
  return patch;
}

// Whether nodes ka and kb (indices y * side + x, PatchGrid) both lie on the same outer row or
// column of the face's nodes: an edge there is where the face's map ends, not a contour.
bool alongFaceBorder(size_t ka, size_t kb, int side) {
  const int ia = int(ka % size_t(side)), ja = int(ka / size_t(side));
  const int ib = int(kb % size_t(side)), jb = int(kb / size_t(side));
  const int last = side - 1;
  return (ia == ib && (ia == 0 || ia == last)) || (ja == jb && (ja == 0 || ja == last));
}

// Closes the contours where a sheet turns back along the lines (see reconstruct.h).
uint64_t stitchFolds(const Representation& rep, const std::vector<DistanceLayerInfo>& info,
                     const std::vector<Patch>& patches, const std::vector<uint32_t>& base, int side,
                     ReconstructedMesh& out) {
  Mesh& m = out.mesh;
  // Vertex -> node, to find the same node's vertex in the next crossing layer.
  std::vector<uint32_t> texelOf(m.positions.size());
  for (size_t layer = 0; layer < patches.size(); ++layer)
    for (size_t k = 0; k < patches[layer].vertex_of.size(); ++k)
      if (patches[layer].vertex_of[k] >= 0)
        texelOf[base[layer] + uint32_t(patches[layer].vertex_of[k])] = uint32_t(k);
  const std::vector<BoundaryEdge> boundary = boundaryEdges(m, out.triangle_layer);
  std::vector<uint64_t> boundaryKeys;
  boundaryKeys.reserve(boundary.size());
  for (const BoundaryEdge& e : boundary) boundaryKeys.push_back(edgeKey(e.a, e.b));
  std::sort(boundaryKeys.begin(), boundaryKeys.end());
  auto isBoundary = [&](uint32_t a, uint32_t b) {
    return std::binary_search(boundaryKeys.begin(), boundaryKeys.end(), edgeKey(a, b));
  };
  uint64_t folds = 0;
  for (const BoundaryEdge& e : boundary) {
    const DistanceLayerInfo& li = info[e.layer];
    const uint32_t fl = li.face_layer;
    const uint32_t next = uint32_t(li.crossing) + 1;
    if (next >= rep.crossingLayers(fl)) continue;
    const uint32_t nextLayer = rep.layer_count + rep.extraFirst(fl) + next - 1;
    const size_t ka = texelOf[e.a], kb = texelOf[e.b];
    if (alongFaceBorder(ka, kb, side)) continue;
    const int va = patches[nextLayer].vertex_of[ka], vb = patches[nextLayer].vertex_of[kb];
    if (va < 0 || vb < 0) continue;
    const uint32_t a2 = base[nextLayer] + uint32_t(va), b2 = base[nextLayer] + uint32_t(vb);
    if (!isBoundary(a2, b2)) continue;
    // A contour bends both sheets towards the open side of the edge (a convex one, the solid
    // between them) or both away from it (a concave one): their normals agree on that side. Two
    // unrelated sheets that happen to end at the same texels need not, and are left open.
    const glm::vec3 mid = 0.5f * (m.positions[e.a] + m.positions[e.b]);
    const glm::vec3 open = mid - m.positions[e.opposite];
    const float s1 = glm::dot(m.normals[e.a] + m.normals[e.b], open);
    const float s2 = glm::dot(m.normals[a2] + m.normals[b2], open);
    if (!(s1 * s2 > 0.0f)) continue;
    // The edge runs a -> b in its triangle, so the fold runs b -> a, down to the next sheet.
    m.triangles.push_back(glm::uvec3(e.b, e.a, a2));
    m.triangles.push_back(glm::uvec3(e.b, a2, b2));
    out.triangle_layer.insert(out.triangle_layer.end(), 2, e.layer);
    ++folds;
  }
  return folds;
}

}  // namespace

uint64_t edgeKey(uint32_t a, uint32_t b) { return uint64_t(std::min(a, b)) << 32 | std::max(a, b); }

std::vector<BoundaryEdge> boundaryEdges(const Mesh& mesh,
                                        const std::vector<uint32_t>& triangle_layer) {
  // Each edge by its key and where it is used; sorted, an edge used once is a boundary edge.
  struct Use {
    uint64_t key;
    uint32_t triangle;
    int corner;
    bool operator<(const Use& o) const { return key < o.key; }
  };
  std::vector<Use> uses;
  uses.reserve(mesh.triangles.size() * 3);
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c)
      uses.push_back(
          {edgeKey(mesh.triangles[t][c], mesh.triangles[t][(c + 1) % 3]), uint32_t(t), c});
  std::sort(uses.begin(), uses.end());
  std::vector<BoundaryEdge> out;
  for (size_t k = 0; k < uses.size();) {
    size_t end = k + 1;
    while (end < uses.size() && uses[end].key == uses[k].key) ++end;
    if (end - k == 1) {
      const glm::uvec3 t = mesh.triangles[uses[k].triangle];
      const int c = uses[k].corner;
      out.push_back({t[c], t[(c + 1) % 3], t[(c + 2) % 3], triangle_layer[uses[k].triangle]});
    }
    k = end;
  }
  return out;
}

ReconstructedMesh reconstructMesh(const Representation& rep, const DistanceLevel& level,
                                  int levelIndex, const ReconstructOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<DistanceLayerInfo> info = distanceLayerInfo(rep);
  PatchGrid pg;
  pg.size = level.size;
  pg.border = options.border_groups ? 1 : 0;
  std::vector<Patch> patches(info.size());
  tbb::parallel_for(size_t(0), info.size(), [&](size_t layer) {
    patches[layer] = buildPatch(rep, level, uint32_t(layer), info[layer], pg);
  });
  ReconstructedMesh out;
  out.level = levelIndex;
  out.size = level.size;
  out.texel_world = rep.cell_size / float(level.size);
  Mesh& m = out.mesh;
  std::vector<uint32_t> bases(patches.size());
  for (size_t layer = 0; layer < patches.size(); ++layer) {
    Patch& p = patches[layer];
    const uint32_t base = uint32_t(m.positions.size());
    bases[layer] = base;
    m.positions.insert(m.positions.end(), p.positions.begin(), p.positions.end());
    m.normals.insert(m.normals.end(), p.normals.begin(), p.normals.end());
    m.colors.insert(m.colors.end(), p.colors.begin(), p.colors.end());
    for (const glm::uvec3& t : p.triangles) m.triangles.push_back(t + glm::uvec3(base));
    out.triangle_layer.insert(out.triangle_layer.end(), p.triangles.size(), uint32_t(layer));
    out.quads += p.quads;
    out.corner_triangles += p.corners;
    out.jump_groups += p.jumps;
    out.isolated_texels += p.isolated;
  }
  if (options.stitch_folds) out.fold_quads = stitchFolds(rep, info, patches, bases, pg.side(), out);
  computeBounds(m);
  m.report.format = "reconstruction";
  m.report.vertices = int64_t(m.positions.size());
  m.report.triangles = int64_t(m.triangles.size());
  out.seconds = secondsSince(start);
  return out;
}

ReconstructedMesh reconstructMesh(const Representation& rep, int level,
                                  const ReconstructOptions& options) {
  checkDistanceLevel(rep, level, "the model");
  const std::vector<DistanceLevel> all = buildDistanceLevels(rep, level + 1);
  return reconstructMesh(rep, all.back(), level, options);
}

}  // namespace cr
