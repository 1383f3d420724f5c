// SPDX-License-Identifier: MIT
// From a file's polygons to the validated Mesh (mesh_read.cpp reads the files), mesh output
// through OpenMesh, Loop subdivision, normals and edge counts.
#include <cuberelief/mesh/mesh.h>

// OpenMesh's VectorT leaves its components uninitialized by design, and GCC 12 warns where its
// property vectors copy a default-constructed one (Property.hh:120); the warning is about
// OpenMesh, not this file, and would break -Werror builds.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>

#include <cuberelief/mesh/mesh_read.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/stopwatch.h>
#include "openmesh_support.h"

namespace cr {

namespace fs = std::filesystem;

namespace {

using WriteMesh = OpenMesh::PolyMesh_ArrayKernelT<>;  // 8-bit colors, what the writers support
using LoopMesh = OpenMesh::TriMesh_ArrayKernelT<>;

// A triangle is degenerate (zero area) when it is flat to within the precision of its own
// coordinates: the sine of its largest corner angle is below this. Exactly collinear float
// corners give ~1e-16 in double; float coordinates carry 6e-8 relative precision, so a
// triangle below 1e-12 cannot be told from a flat one by its coordinates.
constexpr double kDegenerateSine = 1e-12;
// A vertex normal read from a file shorter than this (or not finite) is replaced by the
// computed one.
constexpr float kMinFileNormalLength = 1e-6f;
// Normal for a vertex no valid triangle touches: any unit vector will do, this one is fixed so
// results are reproducible.
constexpr glm::vec3 kFallbackNormal{0.0f, 0.0f, 1.0f};
// ASCII writers: 9 significant digits round-trip every float (std::numeric_limits<float>::
// max_digits10). OpenMesh's OBJ writer uses fixed notation, so there it is 9 decimals.
constexpr std::streamsize kAsciiPrecision = 9;
// LoopT precomputes its vertex weights up to this valence by default and indexes past the end
// for higher valences, so we size the table from the mesh.
constexpr size_t kLoopDefaultMaxValence = 50;

[[noreturn]] void badInput(const std::string& path, const std::string& cause) {
  throw Error(ExitCode::BadInput, path + ": " + cause);
}

[[noreturn]] void outputError(const std::string& path, const std::string& cause) {
  throw Error(ExitCode::OutputError, path + ": " + cause);
}

bool isKnownFormat(const std::string& ext) {
  return ext == "ply" || ext == "off" || ext == "obj" || ext == "stl";
}

glm::vec3 toGlm(const OpenMesh::Vec3f& v) { return {v[0], v[1], v[2]}; }

// ---------------------------------------------------------------------------------------------
// From what the file holds to a validated Mesh

// Position bits with -0 turned into +0, so the two zeros weld; NaN never gets here.
uint32_t canonicalBits(float v) {
  const float w = v + 0.0f;
  uint32_t bits;
  std::memcpy(&bits, &w, sizeof bits);
  return bits;
}

bool isDegenerate(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
  const glm::dvec3 p[3] = {glm::dvec3(a), glm::dvec3(b), glm::dvec3(c)};
  // Measure at the corner between the two shorter edges (opposite the longest): its angle is
  // the largest, so a needle (two long edges and a short one) is not mistaken for a flat
  // triangle, and the cross product there is accurate to ~1e-16 of |e0| |e1|. Compared squared
  // (|e| < 4e18, so the products stay far inside double's range).
  double longest = -1.0;
  int apex = 0;
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3 opposite = p[(k + 2) % 3] - p[(k + 1) % 3];
    const double l = glm::dot(opposite, opposite);
    if (l > longest) longest = l, apex = k;
  }
  const glm::dvec3 e0 = p[(apex + 1) % 3] - p[apex], e1 = p[(apex + 2) % 3] - p[apex];
  const glm::dvec3 n = glm::cross(e0, e1);
  return !(glm::dot(n, n) >
           kDegenerateSine * kDegenerateSine * glm::dot(e0, e0) * glm::dot(e1, e1));
}

// Three 32-bit values and an index, ordered by the values then the index: sorting these finds
// equal triples (positions, triangles) and the first of each in one pass, faster than hashing.
struct TripleKey {
  uint64_t high;  // first two values
  uint64_t low;   // third value, then the index
  bool sameTriple(const TripleKey& o) const {
    return high == o.high && (low >> 32) == (o.low >> 32);
  }
  uint32_t index() const { return uint32_t(low); }
  bool operator<(const TripleKey& o) const { return high != o.high ? high < o.high : low < o.low; }
};

TripleKey makeTripleKey(uint32_t a, uint32_t b, uint32_t c, uint32_t index) {
  return {uint64_t(a) << 32 | b, uint64_t(c) << 32 | index};
}

// For each key's index, the smallest index with the same triple.
void firstOfEqualTriples(std::vector<TripleKey>& keys, std::vector<uint32_t>& first) {
  tbb::parallel_sort(keys.begin(), keys.end());
  for (size_t k = 0; k < keys.size();) {
    size_t e = k + 1;
    while (e < keys.size() && keys[e].sameTriple(keys[k])) ++e;
    for (size_t j = k; j < e; ++j) first[keys[j].index()] = keys[k].index();
    k = e;
  }
}

// Weighting each face by its corner angle makes the normal independent of how the surface
// around the vertex is triangulated (Thürmer and Wüthrich 1998); an unweighted sum
// (OpenMesh's update_vertex_normals) is not.
void angleWeightedNormals(Mesh& mesh, const std::vector<uint32_t>& weld) {
  std::vector<glm::dvec3> sum(mesh.positions.size(), glm::dvec3(0.0));
  for (const glm::uvec3& t : mesh.triangles) {
    const glm::dvec3 p[3] = {glm::dvec3(mesh.positions[t.x]), glm::dvec3(mesh.positions[t.y]),
                             glm::dvec3(mesh.positions[t.z])};
    const glm::dvec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
    const double len = glm::length(n);
    if (!(len > 0.0)) continue;
    const glm::dvec3 unit = n / len;
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
      // atan2 of |a x b| and a.b is accurate near 0 and pi, unlike acos of the dot; |a x b| is
      // twice the area at every corner, so it is `len` each time.
      const double angle = std::atan2(len, glm::dot(a, b));
      sum[weld[t[k]]] += angle * unit;
    }
  }
  mesh.normals.resize(mesh.positions.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::dvec3 s = sum[weld[i]];
    const double len = glm::length(s);
    mesh.normals[i] = (len > 0.0 && std::isfinite(len)) ? glm::vec3(s / len) : kFallbackNormal;
  }
}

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

// Re-winds triangles so that every manifold edge is used once in each direction (FINDINGS.md
// section 4: the solid's inside and outside come from the winding). A breadth-first walk over the
// edges shared by exactly two triangles gives each connected piece one consistent winding; a
// closed piece is then turned outward (positive signed volume), an open one the way most of its
// triangles already were. Returns how many triangles were re-wound. Called only where the edge
// count found inconsistent edges, so a consistent mesh costs nothing.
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

// Fan triangles of the polygons, the degenerate and repeated ones dropped, the vertices no
// triangle uses left out, normals (the file's where they are usable, angle-weighted elsewhere),
// bounds and edge counts; every drop counted in the report.
Mesh buildMesh(PolygonSoup soup) {
  LoadReport report = std::move(soup.report);
  const std::string path = report.path;
  if (soup.polygonCount() == 0) {
    if (report.header_faces > 0)
      badInput(path,
               "has no faces the reader could use: all " + std::to_string(report.header_faces) +
                   " in the file were refused or missing (invalid vertex index or truncated file)");
    badInput(path, "has no faces");
  }
  const std::vector<glm::vec3>& points = soup.positions;
  const size_t n = points.size();
  const std::vector<uint32_t> weld = weldByPosition(points);

  // Polygon k's fan starts at triangle starts[k] - 2 k. A triangle is dropped where two corners
  // are one point or it has no area.
  const size_t polygons = soup.polygonCount();
  const size_t fan = soup.corners.size() - 2 * polygons;
  std::vector<glm::uvec3> candidates(fan);
  std::vector<uint8_t> usable(fan);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, polygons), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t k = r.begin(); k < r.end(); ++k) {
          const uint32_t s = soup.starts[k], e = soup.starts[k + 1];
          const size_t base = s - 2 * k;
          for (uint32_t j = s + 1; j + 1 < e; ++j) {
            const glm::uvec3 t(soup.corners[s], soup.corners[j], soup.corners[j + 1]);
            const uint32_t w[3] = {weld[t.x], weld[t.y], weld[t.z]};
            candidates[base + (j - s - 1)] = t;
            usable[base + (j - s - 1)] = !(w[0] == w[1] || w[1] == w[2] || w[0] == w[2] ||
                                           isDegenerate(points[t.x], points[t.y], points[t.z]));
          }
        }
      });
  soup.starts = {};
  soup.corners = {};
  size_t kept = 0;
  for (size_t k = 0; k < fan; ++k)
    if (usable[k]) candidates[kept++] = candidates[k];
  report.dropped_degenerate += int64_t(fan - kept);
  candidates.resize(kept);
  usable = {};
  // A triangle repeats another where it has the same three points, in any order or orientation.
  std::vector<TripleKey> keys(kept);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, kept), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t k = r.begin(); k < r.end(); ++k) {
      const glm::uvec3 t = candidates[k];
      uint32_t w[3] = {weld[t.x], weld[t.y], weld[t.z]};
      if (w[0] > w[1]) std::swap(w[0], w[1]);
      if (w[1] > w[2]) std::swap(w[1], w[2]);
      if (w[0] > w[1]) std::swap(w[0], w[1]);
      keys[k] = makeTripleKey(w[0], w[1], w[2], uint32_t(k));
    }
  });
  std::vector<uint32_t> firstSame(kept);
  firstOfEqualTriples(keys, firstSame);
  keys = {};
  std::vector<glm::uvec3> triangles;
  triangles.reserve(kept);
  for (size_t k = 0; k < kept; ++k) {
    if (firstSame[k] != k) {
      ++report.dropped_duplicate;
      continue;
    }
    triangles.push_back(candidates[k]);
  }
  candidates = {};
  if (triangles.empty())
    badInput(path, "has no non-degenerate face: all " + std::to_string(report.dropped_degenerate) +
                       " triangles have zero area or a repeated vertex");

  // Keep only the vertices triangles use, in file order.
  std::vector<uint32_t> remap(n, UINT32_MAX);
  for (const glm::uvec3& t : triangles)
    for (int k = 0; k < 3; ++k) remap[t[k]] = 0;
  std::vector<uint32_t> used;
  used.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (remap[i] == UINT32_MAX) continue;
    remap[i] = uint32_t(used.size());
    used.push_back(uint32_t(i));
  }
  report.unreferenced_vertices = report.loaded_vertices - int64_t(used.size());
  for (glm::uvec3& t : triangles) t = glm::uvec3(remap[t.x], remap[t.y], remap[t.z]);
  Mesh mesh;
  mesh.triangles = std::move(triangles);
  mesh.positions.resize(used.size());
  for (size_t k = 0; k < used.size(); ++k) mesh.positions[k] = points[used[k]];
  // The weld of the used vertices: the first used vertex of each position.
  std::vector<uint32_t> usedWeld(used.size());
  {
    std::vector<uint32_t> firstUsed(n, UINT32_MAX);
    for (size_t k = 0; k < used.size(); ++k) {
      uint32_t& f = firstUsed[weld[used[k]]];
      if (f == UINT32_MAX) f = uint32_t(k);
      usedWeld[k] = f;
    }
  }

  // Windings made consistent before the normals are computed from them.
  EdgeCounts edges = edgeCounts(mesh, usedWeld);
  if (edges.inconsistent > 0) {
    report.rewound_triangles = orientConsistently(mesh, usedWeld);
    edges = edgeCounts(mesh, usedWeld);
  }

  mesh.colors.assign(used.size(), glm::vec3(1.0f));
  report.file_colors = !soup.colors.empty();
  if (report.file_colors)
    for (size_t k = 0; k < used.size(); ++k) mesh.colors[k] = soup.colors[used[k]];
  // The file's normals where they are usable; the angle-weighted normals are computed only where
  // some vertex needs them.
  mesh.normals.assign(used.size(), glm::vec3(0.0f));
  size_t fromFile = 0;
  if (!soup.normals.empty()) {
    for (size_t k = 0; k < used.size(); ++k) {
      const glm::vec3 fileNormal = soup.normals[used[k]];
      const float len = glm::length(fileNormal);
      if (std::isfinite(len) && len > kMinFileNormalLength) {
        mesh.normals[k] = fileNormal / len;
        ++fromFile;
      }
    }
  }
  report.file_normals = fromFile > 0;
  if (fromFile < used.size()) {
    const std::vector<glm::vec3> fileNormals = std::move(mesh.normals);
    angleWeightedNormals(mesh, usedWeld);
    for (size_t k = 0; k < used.size() && fromFile > 0; ++k)
      if (fileNormals[k] != glm::vec3(0.0f)) mesh.normals[k] = fileNormals[k];
  }
  computeBounds(mesh);
  report.boundary_edges = edges.boundary;
  report.inconsistent_edges = edges.inconsistent;
  report.nonmanifold_edges = edges.nonmanifold;
  report.vertices = int64_t(mesh.positions.size());
  report.triangles = int64_t(mesh.triangles.size());
  mesh.report = std::move(report);
  return mesh;
}

// Builds the mesh LoopT works on. A face OpenMesh refuses (a third face on an edge) gets its own
// copies of its corners, as OpenMesh's importer does, so the topology depends on the indices
// only: two calls with the same triangles give meshes LoopT subdivides identically.
LoopMesh buildLoopMesh(const std::vector<glm::vec3>& points, const std::vector<glm::uvec3>& tris) {
  std::lock_guard<std::mutex> lock(openMeshMutex());
  OpenMeshLogCapture log;  // add_face logs each "complex edge" it refuses; we handle them
  LoopMesh om;
  om.reserve(points.size(), points.size() * 3, tris.size());
  for (const glm::vec3& p : points) om.add_vertex(LoopMesh::Point(p.x, p.y, p.z));
  for (const glm::uvec3& t : tris) {
    OpenMesh::VertexHandle v[3] = {OpenMesh::VertexHandle(int(t.x)),
                                   OpenMesh::VertexHandle(int(t.y)),
                                   OpenMesh::VertexHandle(int(t.z))};
    if (om.add_face(v[0], v[1], v[2]).is_valid()) continue;
    for (auto& h : v) h = om.add_vertex(LoopMesh::Point(om.point(h)));
    om.add_face(v[0], v[1], v[2]);
  }
  return om;
}

void loopSubdivide(LoopMesh& om, int levels) {
  size_t maxValence = 0;
  for (auto v : om.vertices()) maxValence = std::max<size_t>(maxValence, om.valence(v));
  OpenMesh::Subdivider::Uniform::LoopT<LoopMesh> loop;
  loop.init_weights(std::max(kLoopDefaultMaxValence, maxValence + 1));
  loop.attach(om);
  loop(size_t(levels));
  loop.detach();
}

}  // namespace

// -----------------------------------------------------------------------------------------------

bool hasMeshExtension(const std::string& path) { return isKnownFormat(lowerExtension(path)); }

Mesh loadMesh(const std::string& path) {
  const auto t0 = std::chrono::steady_clock::now();
  PolygonSoup soup = readMeshFile(path);
  const double read = secondsSince(t0);
  const auto t1 = std::chrono::steady_clock::now();
  Mesh mesh = buildMesh(std::move(soup));
  mesh.report.read_seconds = read;
  mesh.report.mesh_seconds = secondsSince(t1);
  return mesh;
}

void saveMesh(const Mesh& mesh, const std::string& path) {
  const std::string ext = lowerExtension(path);
  if (!isKnownFormat(ext))
    outputError(path, (ext.empty() ? std::string("has no extension")
                                   : "has unknown format '." + ext + "'") +
                          "; expected .ply, .off, .obj or .stl");
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec))
    outputError(path, "cannot write: folder '" + parent.string() + "' does not exist");
  if (fs::is_directory(path, ec)) outputError(path, "cannot write: it is a directory");

  const bool colored = std::any_of(mesh.colors.begin(), mesh.colors.end(),
                                   [](const glm::vec3& c) { return c != glm::vec3(1.0f); });
  WriteMesh om;
  om.request_vertex_normals();
  om.request_vertex_colors();
  om.reserve(mesh.positions.size(), mesh.positions.size() * 3, mesh.triangles.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::vec3& p = mesh.positions[i];
    const auto v = om.add_vertex(WriteMesh::Point(p.x, p.y, p.z));
    if (i < mesh.normals.size())
      om.set_normal(v, WriteMesh::Normal(mesh.normals[i].x, mesh.normals[i].y, mesh.normals[i].z));
    const glm::vec3 c =
        i < mesh.colors.size() ? glm::clamp(mesh.colors[i], 0.0f, 1.0f) : glm::vec3(1.0f);
    const glm::vec3 c8 = glm::round(c * 255.0f);
    om.set_color(v, WriteMesh::Color(uint8_t(c8.r), uint8_t(c8.g), uint8_t(c8.b)));
  }
  std::unique_lock<std::mutex> lock(openMeshMutex());
  std::optional<OpenMeshLogCapture> log(std::in_place);  // add_face logs each "complex edge"
  for (const glm::uvec3& t : mesh.triangles) {
    OpenMesh::VertexHandle v[3] = {OpenMesh::VertexHandle(int(t.x)),
                                   OpenMesh::VertexHandle(int(t.y)),
                                   OpenMesh::VertexHandle(int(t.z))};
    if (om.add_face(v[0], v[1], v[2]).is_valid()) continue;
    // OpenMesh's halfedge mesh cannot hold a third face on an edge: that face gets its own
    // vertices, as when OpenMesh reads such a file.
    for (auto& h : v) {
      // By value: add_vertex may grow the property arrays that om.point(h) refers into.
      const WriteMesh::Point point = om.point(h);
      const WriteMesh::Normal normal = om.normal(h);
      const WriteMesh::Color color = om.color(h);
      const auto copy = om.add_vertex(point);
      om.set_normal(copy, normal);
      om.set_color(copy, color);
      h = copy;
    }
    om.add_face(v[0], v[1], v[2]);
  }
  log.reset();
  lock.unlock();

  using Opt = OpenMesh::IO::Options;
  Opt opt;
  if (ext == "ply") opt = Opt(Opt::Binary) | Opt::VertexNormal;
  if (ext == "off" || ext == "obj") opt = Opt(Opt::VertexNormal);
  if (ext == "stl") {
    opt = Opt(Opt::Binary);
    om.request_face_normals();
    om.update_face_normals();
  }
  if (colored && (ext == "ply" || ext == "off")) opt += Opt::VertexColor;  // OBJ writer has none

  writeFileAtomicWith(path, [&](const std::string& tmp) {
    std::lock_guard<std::mutex> lock(openMeshMutex());
    OpenMeshLogCapture log;
    if (!OpenMesh::IO::write_mesh(om, tmp, opt, kAsciiPrecision)) {
      const std::string why = log.firstLine();
      outputError(path, "OpenMesh could not write it" + (why.empty() ? "" : " (" + why + ")"));
    }
  });
}

Mesh subdivideLoop(const Mesh& mesh, int levels) {
  if (levels < 0) throw std::invalid_argument("subdivideLoop: negative level count");
  if (levels == 0) return mesh;

  // Weld, and drop what LoopT cannot take (a triangle with a repeated welded corner).
  const std::vector<uint32_t> weld = weldByPosition(mesh.positions);
  std::vector<uint32_t> index(mesh.positions.size(), UINT32_MAX);
  std::vector<glm::vec3> points, colors;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    if (weld[i] != i) continue;
    index[i] = uint32_t(points.size());
    points.push_back(mesh.positions[i]);
    colors.push_back(i < mesh.colors.size() ? mesh.colors[i] : glm::vec3(1.0f));
  }
  std::vector<glm::uvec3> tris;
  tris.reserve(mesh.triangles.size());
  for (const glm::uvec3& t : mesh.triangles) {
    const glm::uvec3 w(index[weld[t.x]], index[weld[t.y]], index[weld[t.z]]);
    if (w.x != w.y && w.y != w.z && w.x != w.z) tris.push_back(w);
  }
  const bool colored = std::any_of(colors.begin(), colors.end(),
                                   [&](const glm::vec3& c) { return c != colors.front(); });

  LoopMesh geometry = buildLoopMesh(points, tris);
  loopSubdivide(geometry, levels);
  Mesh out;
  out.positions.reserve(geometry.n_vertices());
  for (auto v : geometry.vertices()) out.positions.push_back(toGlm(geometry.point(v)));
  out.triangles.reserve(geometry.n_faces());
  for (auto f : geometry.faces()) {
    glm::uvec3 t;
    int k = 0;
    for (auto v : geometry.fv_range(f)) t[k++] = uint32_t(v.idx());
    out.triangles.push_back(t);
  }
  if (colored) {
    // Colors as points of a second mesh with the same triangles: LoopT's result depends on the
    // topology only, so its vertices match the geometry's one for one, and its masks are convex.
    LoopMesh shade = buildLoopMesh(colors, tris);
    loopSubdivide(shade, levels);
    out.colors.reserve(shade.n_vertices());
    for (auto v : shade.vertices())
      out.colors.push_back(glm::clamp(toGlm(shade.point(v)), 0.0f, 1.0f));
  } else {
    out.colors.assign(out.positions.size(), colors.empty() ? glm::vec3(1.0f) : colors.front());
  }
  const std::vector<uint32_t> outWeld = weldByPosition(out.positions);
  angleWeightedNormals(out, outWeld);
  computeBounds(out);
  out.report.path = mesh.report.path;
  out.report.format = mesh.report.format;
  out.report.loaded_vertices = int64_t(points.size());
  out.report.loaded_polygons = int64_t(tris.size());
  out.report.vertices = int64_t(out.positions.size());
  out.report.triangles = int64_t(out.triangles.size());
  out.report.file_colors = mesh.report.file_colors;
  const EdgeCounts edges = edgeCounts(out, outWeld);
  out.report.boundary_edges = edges.boundary;
  out.report.inconsistent_edges = edges.inconsistent;
  out.report.nonmanifold_edges = edges.nonmanifold;
  return out;
}

void computeBounds(Mesh& mesh) {
  mesh.bounds = Bounds3{};
  for (const glm::vec3& p : mesh.positions) mesh.bounds.extend(p);
}

void computeAngleWeightedNormals(Mesh& mesh) {
  angleWeightedNormals(mesh, weldByPosition(mesh.positions));
}

std::vector<uint32_t> weldByPosition(const std::vector<glm::vec3>& positions) {
  std::vector<TripleKey> keys(positions.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, positions.size()),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t i = r.begin(); i < r.end(); ++i) {
                        const glm::vec3& p = positions[i];
                        keys[i] = makeTripleKey(canonicalBits(p.x), canonicalBits(p.y),
                                                canonicalBits(p.z), uint32_t(i));
                      }
                    });
  std::vector<uint32_t> first(positions.size());
  firstOfEqualTriples(keys, first);
  return first;
}

EdgeCounts countEdges(const Mesh& mesh) { return edgeCounts(mesh, weldByPosition(mesh.positions)); }

double signedVolume(const Mesh& mesh) {
  double sixTimes = 0.0;
  for (const glm::uvec3& t : mesh.triangles) {
    const glm::dvec3 a(mesh.positions[t.x]), b(mesh.positions[t.y]), c(mesh.positions[t.z]);
    sixTimes += glm::dot(a, glm::cross(b, c));
  }
  return sixTimes / 6.0;
}

std::string formatLoadReport(const LoadReport& r) {
  std::ostringstream s;
  std::string format = r.format;
  std::transform(format.begin(), format.end(), format.begin(),
                 [](unsigned char c) { return char(std::toupper(c)); });
  s << r.path << " (" << format << "): " << r.loaded_vertices << " vertices, " << r.loaded_polygons
    << " polygons -> " << r.vertices << " vertices, " << r.triangles << " triangles; normals "
    << (r.file_normals ? "from the file" : "computed (angle-weighted)") << ", "
    << (r.file_colors ? "colors from the file" : "no colors (white)");
  if (r.read_seconds > 0.0) {
    char times[96];
    std::snprintf(times, sizeof times, " (read and checked %.3f s, triangles and normals %.3f s)",
                  r.read_seconds, r.mesh_seconds);
    s << times;
  }
  auto warn = [&](int64_t count, const std::string& what) {
    if (count > 0) s << "\n  warning: " << count << " " << what;
  };
  warn(r.truncated_faces, "faces missing: the file is truncated (its header counts " +
                              std::to_string(r.header_faces) + ")");
  warn(r.dropped_invalid,
       "faces dropped: the reader refused them (invalid or repeated vertex index)");
  warn(r.dropped_degenerate, "degenerate triangles dropped (zero area or a repeated vertex)");
  warn(r.dropped_duplicate, "duplicate triangles dropped (same three points as an earlier one)");
  warn(r.duplicated_vertices,
       "vertices the reader duplicated for non-manifold faces (mapped back)");
  warn(r.unreferenced_vertices, "vertices no triangle uses (left out)");
  warn(r.clamped_colors, "vertex colors outside [0,1] (or 0..255) clamped into it");
  warn(r.boundary_edges, "boundary edges: the mesh is open");
  warn(r.rewound_triangles,
       "triangles re-wound to agree with their neighbours (the file's winding "
       "was inconsistent; closed pieces now face outward)");
  warn(r.inconsistent_edges, "edges with inconsistent orientation (neighbours wound oppositely)");
  warn(r.nonmanifold_edges, "non-manifold edges (shared by more than two triangles)");
  return s.str();
}

}  // namespace cr
