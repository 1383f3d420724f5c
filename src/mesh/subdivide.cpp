// SPDX-License-Identifier: MIT
// Loop subdivision of a Mesh through OpenMesh's LoopT (subdivideLoop, mesh.h): positions, and
// colors as the points of a second mesh with the same triangles.

// OpenMesh's VectorT leaves its components uninitialized by design, and GCC 12 warns where its
// property vectors copy a default-constructed one (Property.hh:120); the warning is about
// OpenMesh, not this file, and would break -Werror builds.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <algorithm>
#include <mutex>
#include <stdexcept>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>

#include "mesh_internal.h"
#include "openmesh_support.h"

namespace cr {

namespace {

using LoopMesh = OpenMesh::TriMesh_ArrayKernelT<>;

// LoopT precomputes its vertex weights up to this valence by default and indexes past the end
// for higher valences, so we size the table from the mesh.
constexpr size_t kLoopDefaultMaxValence = 50;

glm::vec3 toGlm(const OpenMesh::Vec3f& v) { return {v[0], v[1], v[2]}; }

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
  meshdetail::angleWeightedNormals(out, outWeld);
  computeBounds(out);
  out.report.path = mesh.report.path;
  out.report.format = mesh.report.format;
  out.report.loaded_vertices = int64_t(points.size());
  out.report.loaded_polygons = int64_t(tris.size());
  out.report.vertices = int64_t(out.positions.size());
  out.report.triangles = int64_t(out.triangles.size());
  out.report.file_colors = mesh.report.file_colors;
  const EdgeCounts edges = meshdetail::edgeCounts(out, outWeld);
  out.report.boundary_edges = edges.boundary;
  out.report.inconsistent_edges = edges.inconsistent;
  out.report.nonmanifold_edges = edges.nonmanifold;
  return out;
}

}  // namespace cr
