// SPDX-License-Identifier: MIT
// Writing a Mesh to PLY, OFF, OBJ or STL through OpenMesh's writers (saveMesh, mesh.h).

// OpenMesh's VectorT leaves its components uninitialized by design, and GCC 12 warns where its
// property vectors copy a default-constructed one (Property.hh:120); the warning is about
// OpenMesh, not this file, and would break -Werror builds.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <algorithm>
#include <filesystem>
#include <mutex>
#include <optional>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include "openmesh_support.h"

namespace cr {

namespace fs = std::filesystem;

namespace {

using WriteMesh = OpenMesh::PolyMesh_ArrayKernelT<>;  // 8-bit colors, what the writers support

// ASCII writers: 9 significant digits round-trip every float (std::numeric_limits<float>::
// max_digits10). OpenMesh's OBJ writer uses fixed notation, so there it is 9 decimals.
constexpr std::streamsize kAsciiPrecision = 9;

[[noreturn]] void outputError(const std::string& path, const std::string& cause) {
  throw Error(ExitCode::OutputError, path + ": " + cause);
}

}  // namespace

void saveMesh(const Mesh& mesh, const std::string& path) {
  const std::string ext = lowerExtension(path);
  if (!hasMeshExtension(path))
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

}  // namespace cr
