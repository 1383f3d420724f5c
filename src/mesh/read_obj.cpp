// SPDX-License-Identifier: MIT
// Reading OBJ files into a PolygonSoup (mesh_read.h; read_common.h has what the readers share),
// in one pass after a count of the vertices.
//
// OBJ: "v x y z [r g b]", "vn x y z", "vt ...", "f c1 c2 c3 ..." with each corner "v", "v/vt",
// "v//vn" or "v/vt/vn" (1-based, or negative: counted back from the line); everything else
// (groups, materials, smoothing, lines) is not read. Read here rather than by OpenMesh, whose
// reader asserts on a corner without a vertex index and writes a normal through an out-of-range
// vertex index (both found by the fuzz target: tests/fuzz/regressions/obj).
#include <array>

#include "read_common.h"

namespace cr::meshread {

namespace {

// Index k of one corner part (0 vertex, 1 texture coordinate, 2 normal) as a 0-based index: a
// non-zero integer, negative ones counted back from the `defined` so far. A texture coordinate or
// normal must be defined before the line (as OBJ requires); a vertex index out of range is the
// face's problem (refused with it, and counted), as in the other formats.
int64_t objIndex(const std::string& path, std::string_view corner, std::string_view part, int k,
                 int64_t defined, int64_t line) {
  static constexpr const char* kWhat[3] = {"vertex", "texture coordinate", "normal"};
  auto bad = [&](const std::string& why) {
    badInput(path, "face (line " + std::to_string(line) + ") has corner '" + std::string(corner) +
                       "', " + why);
  };
  int64_t i = 0;
  if (!parseInt(part, i) || i == 0)
    bad("whose " + std::string(kWhat[k]) + " index is not a non-zero integer");
  const int64_t index = i > 0 ? i - 1 : defined + i;
  if (k > 0 && (index < 0 || index >= defined))
    bad("which names " + std::string(kWhat[k]) + " " + std::to_string(i) + " where " +
        std::to_string(defined) + " are defined before it");
  return index;  // a vertex index before the first vertex stays negative: refused with its face
}

}  // namespace

PolygonSoup readObjText(const std::string& path, std::string_view data) {
  // First pass: how many vertices, so that faces can be checked against them as they come.
  int64_t vertices = 0;
  std::vector<std::string_view> tok;
  {
    LineReader lines(data);
    std::string_view line;
    while (lines.next(line)) {
      splitTokens(line, tok);
      if (!tok.empty() && tok[0] == "v") ++vertices;
    }
  }
  checkIndexRange(path, vertices, "vertices");
  PolygonSoup soup;
  soup.positions.reserve(size_t(vertices));
  std::vector<glm::vec3> colors, normals, fileNormals;
  bool anyColor = false, anyNormal = false;
  std::vector<FaceList> faces(1);
  FaceList& list = faces[0];
  LineReader lines(data);
  std::string_view line;
  std::array<int64_t, 3> defined{};  // v, vt, vn so far
  while (lines.next(line)) {
    splitTokens(line, tok);
    if (tok.empty() || tok[0].front() == '#') continue;
    const int64_t number = lines.number();
    if (tok[0] == "v") {
      const int64_t v = defined[0];
      if (tok.size() < 4) {
        if (lines.atEnd())
          badInput(path, "is truncated: its last vertex has fewer than 3 coordinates");
        badInput(path, vertexPlace(v, number) + " has fewer than 3 coordinates");
      }
      glm::vec3 p;
      for (int k = 0; k < 3; ++k) p[k] = textCoordinate(path, tok[size_t(k) + 1], v, number);
      soup.positions.push_back(p);
      glm::vec3 c(1.0f);
      const bool colored = tok.size() >= 7;
      if (colored) {
        bool clamped = false;
        for (int k = 0; k < 3; ++k)
          c[k] = colorComponent(textValue(path, tok[size_t(k) + 4], "color", v, number), false,
                                clamped);
        soup.report.clamped_colors += clamped ? 1 : 0;
        anyColor = true;
      }
      colors.push_back(c);
      ++defined[0];
    } else if (tok[0] == "vt") {
      ++defined[1];
    } else if (tok[0] == "vn") {
      const std::string place =
          "normal " + std::to_string(defined[2]) + " (line " + std::to_string(number) + ")";
      if (tok.size() < 4) badInput(path, place + " has fewer than 3 components");
      glm::vec3 n;
      for (int k = 0; k < 3; ++k) {
        double c = 0.0;
        if (!parseNumber(tok[size_t(k) + 1], c))
          badInput(path, place + " has component '" + std::string(tok[size_t(k) + 1]) +
                             "', which is not a number");
        n[k] = float(c);
      }
      normals.push_back(n);
      ++defined[2];
    } else if (tok[0] == "f") {
      if (tok.size() < 4)
        badInput(path, "face (line " + std::to_string(number) + ") has fewer than 3 corners");
      list.index.clear();
      for (size_t k = 1; k < tok.size(); ++k) {
        const std::string_view corner = tok[k];
        if (std::count(corner.begin(), corner.end(), '/') > 2)
          badInput(path, "face (line " + std::to_string(number) + ") has corner '" +
                             std::string(corner) + "', which has more than three indices");
        std::array<std::string_view, 3> part{};
        std::string_view rest = corner;
        for (int j = 0; j < 3; ++j) {
          const size_t slash = rest.find('/');
          part[size_t(j)] = rest.substr(0, slash);
          if (slash == std::string_view::npos) break;
          rest.remove_prefix(slash + 1);
        }
        if (part[0].empty())
          badInput(path, "face (line " + std::to_string(number) + ") has corner '" +
                             std::string(corner) + "', which has no vertex index");
        const int64_t v = objIndex(path, corner, part[0], 0, defined[0], number);
        if (!part[1].empty()) (void)objIndex(path, corner, part[1], 1, defined[1], number);
        if (!part[2].empty()) {
          const int64_t n = objIndex(path, corner, part[2], 2, defined[2], number);
          if (v >= 0 &&
              v < vertices) {  // the corner's normal becomes its vertex's (the last one named)
            if (fileNormals.empty()) fileNormals.assign(size_t(vertices), glm::vec3(0.0f));
            fileNormals[size_t(v)] = normals[size_t(n)];
            anyNormal = true;
          }
        }
        list.index.push_back(v);
      }
      list.add(vertices);
    }
  }
  soup.report.header_vertices = vertices;
  soup.report.loaded_vertices = vertices;
  soup.report.header_faces = list.records;
  if (anyColor) soup.colors = std::move(colors);
  if (anyNormal) soup.normals = std::move(fileNormals);
  joinFaces(path, faces, soup);
  return soup;
}

}  // namespace cr::meshread
