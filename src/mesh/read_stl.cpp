// SPDX-License-Identifier: MIT
// Reading STL files, text and binary, into a PolygonSoup (mesh_read.h; read_common.h has what the
// readers share): a scan of the bytes checks the coordinates and counts the faces, then OpenMesh
// reads the file, and the vertices it copies for non-manifold faces are mapped back to the file's.
#include <array>
#include <cctype>
#include <mutex>

// OpenMesh's VectorT leaves its components uninitialized by design, and GCC 12 warns where its
// property vectors copy a default-constructed one (Property.hh:120); the warning is about
// OpenMesh, not this file, and would break -Werror builds.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <cuberelief/util/format.h>
#include "openmesh_support.h"
#include "read_common.h"

namespace cr::meshread {

namespace {

// Float colors keep what a file writes as floats; the importer scales 8-bit colors to [0,1] when
// it casts them.
struct ReadTraits : OpenMesh::DefaultTraits {
  using Color = OpenMesh::Vec3f;
};
using ReadMesh = OpenMesh::PolyMesh_ArrayKernelT<ReadTraits>;

// Binary STL: 80-byte header, uint32 triangle count, then 50 bytes per triangle.
constexpr int64_t kStlHeaderBytes = 80;
constexpr int64_t kStlPreambleBytes = 84;
constexpr int64_t kStlTriangleBytes = 50;

bool equalsNoCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

void checkTextCoordinates(const std::string& path, const std::vector<std::string_view>& tokens,
                          size_t first, int64_t vertex, int64_t line) {
  for (size_t k = first; k < first + 3; ++k) textCoordinate(path, tokens[k], vertex, line);
}

glm::vec3 toGlm(const OpenMesh::Vec3f& v) { return {v[0], v[1], v[2]}; }

// Position bits with -0 turned into +0, so that the two zeros are one position.
std::array<uint32_t, 3> positionBits(const glm::vec3& p) {
  std::array<uint32_t, 3> bits;
  for (int k = 0; k < 3; ++k) {
    const float w = p[k] + 0.0f;
    std::memcpy(&bits[size_t(k)], &w, sizeof w);
  }
  return bits;
}

}  // namespace

// STL: binary when the size matches the count at byte 80, otherwise text starting with
// "solid". OpenMesh reads truncated text STL correctly; we only count and check.
FileScan scanStl(const std::string& path, std::string_view data) {
  FileScan scan;
  const std::string_view start = trim(data.substr(0, std::min<size_t>(data.size(), 80)));
  const bool saysSolid = start.size() >= 5 && equalsNoCase(start.substr(0, 5), "solid");
  if (int64_t(data.size()) >= kStlPreambleBytes) {
    uint32_t count = 0;
    std::memcpy(&count, data.data() + kStlHeaderBytes, sizeof count);  // little-endian
    const int64_t expected = kStlPreambleBytes + int64_t(count) * kStlTriangleBytes;
    if (expected == int64_t(data.size())) {
      scan.header_faces = count;
      // OpenMesh's STL reader merges corners in a map, where a NaN corner vanishes with its
      // faces: check the coordinates here, in the file.
      constexpr int64_t kCornerOffset = 12;  // after the facet normal
      for (int64_t t = 0; t < int64_t(count); ++t)
        for (int64_t k = 0; k < 9; ++k) {
          float v;
          std::memcpy(
              &v, data.data() + kStlPreambleBytes + t * kStlTriangleBytes + kCornerOffset + 4 * k,
              sizeof v);
          checkBinaryCoordinate(
              path, double(v),
              "triangle " + std::to_string(t) + " corner " + std::to_string(k / 3));
        }
      return scan;
    }
    if (!saysSolid)
      badInput(path, "header says " + std::to_string(count) + " triangles, which need " +
                         formatBytes(double(expected)) + ", but the file holds " +
                         formatBytes(double(data.size())) +
                         " (truncated binary STL, or not an STL file)");
  } else if (!saysSolid) {
    badInput(path,
             "is neither text STL (no 'solid') nor binary STL (shorter than its 84-byte header)");
  }
  LineReader lines(data);
  std::string_view line;
  std::vector<std::string_view> tok;
  int64_t facets = 0, complete = 0, corners = 0;
  while (lines.next(line)) {
    splitTokens(line, tok);
    if (tok.empty()) continue;
    if (equalsNoCase(tok[0], "facet")) {
      ++facets;
    } else if (equalsNoCase(tok[0], "endfacet")) {
      ++complete;
    } else if (equalsNoCase(tok[0], "vertex")) {
      if (tok.size() < 4) {
        if (lines.atEnd()) break;
        badInput(path, vertexPlace(corners, lines.number()) + " has fewer than 3 coordinates");
      }
      checkTextCoordinates(path, tok, 1, corners, lines.number());
      ++corners;
    }
  }
  scan.header_faces = facets;
  scan.truncated_faces = facets - complete;
  return scan;
}

PolygonSoup readWithOpenMesh(const std::string& path, const std::string& ext,
                             const FileScan& scan) {
  ReadMesh om;
  om.request_vertex_colors();
  om.request_vertex_normals();
  om.request_vertex_status();  // the importer marks the vertices it copies for non-manifold faces
  OpenMesh::IO::Options opt =
      OpenMesh::IO::Options::VertexColor | OpenMesh::IO::Options::VertexNormal;
  {
    std::lock_guard<std::mutex> lock(openMeshMutex());
    OpenMeshLogCapture log;
    if (!OpenMesh::IO::read_mesh(om, path, opt)) {
      const std::string why = log.firstLine();
      badInput(path,
               "OpenMesh could not read it as " + ext + (why.empty() ? "" : " (" + why + ")"));
    }
  }

  PolygonSoup soup;
  LoadReport& report = soup.report;
  report.header_vertices = scan.header_vertices;
  report.header_faces = scan.header_faces;
  report.truncated_faces = scan.truncated_faces;
  const size_t n = om.n_vertices();
  soup.positions.resize(n);
  for (auto v : om.vertices()) {
    const auto& p = om.point(v);
    for (int k = 0; k < 3; ++k) checkBinaryCoordinate(path, double(p[k]), vertexPlace(v.idx(), 0));
    soup.positions[size_t(v.idx())] = toGlm(p);
  }
  // The reader's copies for non-manifold faces go back to the first file vertex at their
  // position (a copy repeats a point that already exists, so that vertex is no copy).
  std::vector<uint32_t> source(n);
  std::vector<std::pair<std::array<uint32_t, 3>, uint32_t>> firstAt;
  for (auto v : om.vertices()) {
    const bool isCopy = om.status(v).fixed_nonmanifold();
    report.duplicated_vertices += isCopy ? 1 : 0;
    source[size_t(v.idx())] = uint32_t(v.idx());
  }
  if (report.duplicated_vertices > 0) {
    for (auto v : om.vertices())
      if (!om.status(v).fixed_nonmanifold())
        firstAt.push_back({positionBits(soup.positions[size_t(v.idx())]), uint32_t(v.idx())});
    std::sort(firstAt.begin(), firstAt.end());
    for (auto v : om.vertices()) {
      if (!om.status(v).fixed_nonmanifold()) continue;
      const auto key = std::make_pair(positionBits(soup.positions[size_t(v.idx())]), uint32_t(0));
      const auto it = std::lower_bound(firstAt.begin(), firstAt.end(), key);
      if (it != firstAt.end() && it->first == key.first) source[size_t(v.idx())] = it->second;
    }
  }
  report.loaded_vertices = int64_t(n) - report.duplicated_vertices;
  if (report.header_vertices > report.loaded_vertices)
    badInput(path, truncatedVertices(report.header_vertices, report.loaded_vertices));

  for (auto f : om.faces()) {
    for (auto v : om.fv_range(f)) soup.corners.push_back(source[size_t(v.idx())]);
    soup.starts.push_back(uint32_t(soup.corners.size()));
  }
  report.loaded_polygons = int64_t(om.n_faces());
  if (report.header_faces >= 0) {
    const int64_t refused =
        std::max<int64_t>(0, report.header_faces - report.truncated_faces - report.loaded_polygons);
    // OpenMesh's STL reader merges corners by position, so a face it refuses is one whose
    // corners coincide: degenerate. Elsewhere the reader refuses invalid or repeated indices.
    (ext == "stl" ? report.dropped_degenerate : report.dropped_invalid) += refused;
  }
  // STL has no vertex attributes, whatever the reader leaves in the options.
  if (ext != "stl" && opt.check(OpenMesh::IO::Options::VertexColor)) {
    soup.colors.resize(n);
    for (auto v : om.vertices()) {
      const glm::vec3 c = toGlm(om.color(v));
      const glm::vec3 clamped = glm::clamp(c, 0.0f, 1.0f);
      report.clamped_colors += clamped != c ? 1 : 0;
      soup.colors[size_t(v.idx())] = clamped;
    }
    report.file_colors = true;
  }
  if (ext != "stl" && opt.check(OpenMesh::IO::Options::VertexNormal)) {
    soup.normals.resize(n);
    for (auto v : om.vertices()) soup.normals[size_t(v.idx())] = toGlm(om.normal(v));
    report.file_normals = true;
  }
  return soup;
}

}  // namespace cr::meshread
