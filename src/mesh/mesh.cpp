// SPDX-License-Identifier: MIT
// From a file's polygons to the validated Mesh (loadMesh; mesh_read.cpp reads the files): fan
// triangles, the drops, the vertices kept, windings, normals and bounds; and what the Mesh is
// measured by (welds, normals, volume, the load report). Writing is in mesh_write.cpp, Loop
// subdivision in subdivide.cpp, edge counts and the winding repair in mesh_orient.cpp.
#include <cuberelief/mesh/mesh.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <cuberelief/mesh/mesh_read.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/stopwatch.h>
#include "mesh_internal.h"

namespace cr {

namespace {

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

[[noreturn]] void badInput(const std::string& path, const std::string& cause) {
  throw Error(ExitCode::BadInput, path + ": " + cause);
}

bool isKnownFormat(const std::string& ext) {
  return ext == "ply" || ext == "off" || ext == "obj" || ext == "stl";
}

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

}  // namespace

namespace meshdetail {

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

}  // namespace meshdetail

namespace {

using meshdetail::angleWeightedNormals;
using meshdetail::edgeCounts;

// The fan triangles of the soup's polygons, less those with two corners at one point or no area
// (counted in report.dropped_degenerate). The soup's polygons are freed; its vertices are kept.
std::vector<glm::uvec3> fanTriangles(PolygonSoup& soup, const std::vector<uint32_t>& weld,
                                     LoadReport& report) {
  const std::vector<glm::vec3>& points = soup.positions;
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
  return candidates;
}

// The candidates less those that repeat an earlier one (counted in report.dropped_duplicate): a
// triangle repeats another where it has the same three points, in any order or orientation.
std::vector<glm::uvec3> dropDuplicates(std::vector<glm::uvec3> candidates,
                                       const std::vector<uint32_t>& weld, LoadReport& report) {
  const size_t kept = candidates.size();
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
  return triangles;
}

// Keeps only the vertices the mesh's triangles use, in file order: fills mesh.positions from
// `points` and renumbers the triangles to them. Returns, for each kept vertex, its index in the
// file.
std::vector<uint32_t> keepUsedVertices(const std::vector<glm::vec3>& points, Mesh& mesh) {
  const size_t n = points.size();
  std::vector<uint32_t> remap(n, UINT32_MAX);
  for (const glm::uvec3& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) remap[t[k]] = 0;
  std::vector<uint32_t> used;
  used.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (remap[i] == UINT32_MAX) continue;
    remap[i] = uint32_t(used.size());
    used.push_back(uint32_t(i));
  }
  for (glm::uvec3& t : mesh.triangles) t = glm::uvec3(remap[t.x], remap[t.y], remap[t.z]);
  mesh.positions.resize(used.size());
  for (size_t k = 0; k < used.size(); ++k) mesh.positions[k] = points[used[k]];
  return used;
}

// The weld of the used vertices (`weld` is the file's): the first used vertex of each position.
std::vector<uint32_t> weldOfUsed(const std::vector<uint32_t>& weld,
                                 const std::vector<uint32_t>& used) {
  std::vector<uint32_t> usedWeld(used.size());
  std::vector<uint32_t> firstUsed(weld.size(), UINT32_MAX);
  for (size_t k = 0; k < used.size(); ++k) {
    uint32_t& f = firstUsed[weld[used[k]]];
    if (f == UINT32_MAX) f = uint32_t(k);
    usedWeld[k] = f;
  }
  return usedWeld;
}

// The used vertices' colors (the file's, else white) and normals: the file's where they are
// usable; the angle-weighted normals are computed only where some vertex needs them. Sets
// report.file_colors and report.file_normals.
void fillColorsAndNormals(const PolygonSoup& soup, const std::vector<uint32_t>& used,
                          const std::vector<uint32_t>& usedWeld, Mesh& mesh, LoadReport& report) {
  mesh.colors.assign(used.size(), glm::vec3(1.0f));
  report.file_colors = !soup.colors.empty();
  if (report.file_colors)
    for (size_t k = 0; k < used.size(); ++k) mesh.colors[k] = soup.colors[used[k]];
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
  const std::vector<uint32_t> weld = weldByPosition(soup.positions);
  Mesh mesh;
  mesh.triangles = dropDuplicates(fanTriangles(soup, weld, report), weld, report);
  if (mesh.triangles.empty())
    badInput(path, "has no non-degenerate face: all " + std::to_string(report.dropped_degenerate) +
                       " triangles have zero area or a repeated vertex");
  const std::vector<uint32_t> used = keepUsedVertices(soup.positions, mesh);
  report.unreferenced_vertices = report.loaded_vertices - int64_t(used.size());
  const std::vector<uint32_t> usedWeld = weldOfUsed(weld, used);

  // Windings made consistent before the normals are computed from them.
  EdgeCounts edges = edgeCounts(mesh, usedWeld);
  if (edges.inconsistent > 0) {
    report.rewound_triangles = meshdetail::orientConsistently(mesh, usedWeld);
    edges = edgeCounts(mesh, usedWeld);
  }
  fillColorsAndNormals(soup, used, usedWeld, mesh, report);
  computeBounds(mesh);
  report.boundary_edges = edges.boundary;
  report.inconsistent_edges = edges.inconsistent;
  report.nonmanifold_edges = edges.nonmanifold;
  report.vertices = int64_t(mesh.positions.size());
  report.triangles = int64_t(mesh.triangles.size());
  mesh.report = std::move(report);
  return mesh;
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
