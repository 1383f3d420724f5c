// SPDX-License-Identifier: MIT
// Reading OFF files, text and binary, into a PolygonSoup (mesh_read.h; read_common.h has what the
// readers share). Text OFF is parsed in parallel over its records; binary OFF in one pass.
//
// OFF: "[ST][C][N]OFF [BINARY]", counts "nV nF nE" (on the header's line or the next), one vertex
// per line ("x y z [nx ny nz] [color] [s t]"), one face per line ("n i1 .. in [color]"), '#'
// comments anywhere.
#include <cstring>

#include "read_common.h"

namespace cr::meshread {

namespace {

// Least bytes one record can take in a text file, for the header-count check: "0 0 0\n" for a
// vertex (three one-digit numbers and their separators), "3 0 1 2\n" for a triangle. A header
// that claims more records than the file could hold at this density is refused before anything
// is reserved for it.
constexpr int64_t kMinTextVertexBytes = 6;
constexpr int64_t kMinTextFaceBytes = 8;
// Binary OFF: three float32 per vertex; a triangle is a count and three int32.
constexpr int64_t kBinaryOffVertexBytes = 12;
constexpr int64_t kBinaryOffFaceBytes = 16;

// An OFF line's record: the line without its comment, trimmed.
std::string_view offRecord(std::string_view line) {
  const size_t hash = line.find('#');
  return trim(hash == std::string_view::npos ? line : line.substr(0, hash));
}

struct OffHeader {
  std::string magic;
  bool binary = false;
  bool colors = false;
  bool normals = false;
  bool texcoords = false;
  int64_t vertices = 0;
  int64_t faces = 0;
  size_t bodyStart = 0;  // text: after the counts' line; binary: the counts
  int64_t bodyLine = 0;  // lines before the body
};

OffHeader readOffHeader(const std::string& path, std::string_view data) {
  OffHeader h;
  LineReader lines(data);
  std::string_view line;
  std::vector<std::string_view> tok;
  auto nextSignificant = [&](std::string_view& out) {
    while (lines.next(out)) {
      out = offRecord(out);
      if (!out.empty()) return true;
    }
    return false;
  };
  if (!nextSignificant(line)) badInput(path, "holds no OFF header (the file is blank)");
  const bool magicOnFirstLine = lines.number() == 1;
  splitTokens(line, tok);
  h.magic = std::string(tok[0]);
  std::string_view m = tok[0];
  if (m.substr(0, 2) == "ST") {
    h.texcoords = true;
    m.remove_prefix(2);
  }
  h.colors = !m.empty() && m.front() == 'C';
  if (h.colors) m.remove_prefix(1);
  h.normals = !m.empty() && m.front() == 'N';
  if (h.normals) m.remove_prefix(1);
  if (!m.empty() && (m.front() == '4' || m.front() == 'n'))
    badInput(path,
             "is '" + h.magic + "': OFF files with other than 3 coordinates are not supported");
  if (m != "OFF") badInput(path, "does not start with an OFF header (found '" + h.magic + "')");

  size_t next = 1;
  if (tok.size() > 1 && tok[1] == "BINARY") {
    h.binary = true;
    if (!magicOnFirstLine) badInput(path, "binary OFF must have its header on the first line");
    const size_t countsAt = data.find('\n') + 1;
    if (countsAt == 0 || data.size() < countsAt + 12)
      badInput(path, "is truncated: binary OFF header without its counts");
    uint32_t counts[2];
    std::memcpy(counts, data.data() + countsAt, sizeof counts);  // little-endian, as OpenMesh reads
    h.vertices = counts[0];
    h.faces = counts[1];
    h.bodyStart = countsAt;
    checkHeaderCounts(
        path, int64_t(data.size() - countsAt - 12),
        {{h.vertices, kBinaryOffVertexBytes, "vertices"}, {h.faces, kBinaryOffFaceBytes, "faces"}});
    return h;
  }
  if (tok.size() == next) {
    if (!nextSignificant(line))
      badInput(path, "is truncated: the OFF header has no vertex and face counts");
    splitTokens(line, tok);
    next = 0;
  }
  if (tok.size() < next + 2 || !parseInt(tok[next], h.vertices) ||
      !parseInt(tok[next + 1], h.faces) || h.vertices < 0 || h.faces < 0)
    badInput(path, "OFF header line '" + std::string(line) +
                       "' does not hold a vertex and a face count (non-negative integers)");
  h.bodyStart = lines.offset();
  h.bodyLine = lines.number();
  checkHeaderCounts(
      path, int64_t(data.size() - h.bodyStart),
      {{h.vertices, kMinTextVertexBytes, "vertices"}, {h.faces, kMinTextFaceBytes, "faces"}});
  checkIndexRange(path, h.vertices, "vertices");
  return h;
}

// One OFF vertex record into the soup's arrays at index v.
void readOffVertex(const std::string& path, const OffHeader& h, const TextRecord& r,
                   PolygonSoup& soup, int64_t& clampedColors) {
  const int64_t v = r.index;
  Tokens tok(r.text);
  std::string_view t[3];
  for (int k = 0; k < 3; ++k) {
    if (!tok.next(t[k])) {
      if (r.lastLine) badInput(path, truncatedVertices(h.vertices, v));
      badInput(path, vertexPlace(v, r.line) + " has fewer than 3 coordinates");
    }
  }
  glm::vec3 p;
  for (int k = 0; k < 3; ++k) p[k] = textCoordinate(path, t[k], v, r.line);
  soup.positions[size_t(v)] = p;
  if (h.normals) {
    glm::vec3 n;
    for (int k = 0; k < 3; ++k) {
      std::string_view nt;
      if (!tok.next(nt)) {
        if (r.lastLine) badInput(path, truncatedVertices(h.vertices, v));
        badInput(path, vertexPlace(v, r.line) + " has no normal (" + h.magic +
                           " gives each vertex 3 coordinates and a normal)");
      }
      n[k] = float(textValue(path, nt, "normal", v, r.line));
    }
    soup.normals[size_t(v)] = n;
  }
  if (h.colors) {
    // OFF colors: 3 or 4 values after the position and normal (and before 2 texture
    // coordinates); integers in 0..255, floats where the first has a '.'. Anything else (a color
    // map index) leaves the vertex white.
    const size_t rest = tok.countRest();
    const size_t values = h.texcoords && rest >= 2 ? rest - 2 : rest;
    if (values == 3 || values == 4) {
      std::string_view c[3];
      for (int k = 0; k < 3; ++k) tok.next(c[k]);
      const bool eightBit = c[0].find('.') == std::string_view::npos;
      bool clamped = false;
      glm::vec3 color;
      for (int k = 0; k < 3; ++k)
        color[k] = colorComponent(textValue(path, c[k], "color", v, r.line), eightBit, clamped);
      soup.colors[size_t(v)] = color;
      clampedColors += clamped ? 1 : 0;
    }
  }
}

// One OFF face record into the list; one cut short by the end of the file is none (the file is
// truncated, and the face counted as missing).
void readOffFace(const std::string& path, const TextRecord& r, int64_t face, int64_t vertexCount,
                 FaceList& out) {
  Tokens tok(r.text);
  std::string_view t;
  int64_t corners = 0;
  if (!tok.next(t) || !parseInt(t, corners) || corners < 0)
    badInput(path, facePlace(face, r.line) + " does not start with its number of corners");
  out.index.clear();
  for (int64_t k = 0; k < corners; ++k) {
    if (!tok.next(t)) {
      if (r.lastLine) return;
      badInput(path, facePlace(face, r.line) + " lists fewer than its " + std::to_string(corners) +
                         " corners");
    }
    int64_t i = 0;
    if (!parseInt(t, i))
      badInput(path, facePlace(face, r.line) + " has corner '" + std::string(t) +
                         "', which is not a vertex index");
    out.index.push_back(i);
  }
  // What follows the corners (a face color, which OFF allows without a C header) is not read.
  out.add(vertexCount);
}

PolygonSoup readOffText(const std::string& path, std::string_view data, const OffHeader& h) {
  PolygonSoup soup;
  soup.report.header_vertices = h.vertices;
  soup.report.header_faces = h.faces;
  soup.positions.resize(size_t(h.vertices));
  if (h.normals) soup.normals.resize(size_t(h.vertices));
  if (h.colors) soup.colors.assign(size_t(h.vertices), glm::vec3(1.0f));
  const std::vector<TextChunk> chunks = textChunks(data, h.bodyStart, h.bodyLine, offRecord);
  std::vector<FaceList> faces(chunks.size());
  forEachChunk(chunks.size(), [&](size_t k) {
    visitRecords(data, chunks[k], offRecord, [&](const TextRecord& r) {
      if (r.index < h.vertices) {
        readOffVertex(path, h, r, soup, faces[k].clampedColors);
      } else if (r.index - h.vertices < h.faces) {
        readOffFace(path, r, r.index - h.vertices, h.vertices, faces[k]);
      }
      // Records beyond the header's counts are not read (as OpenMesh reads OFF).
    });
  });
  const int64_t records = chunks.empty() ? 0 : chunks.back().firstRecord + chunks.back().records;
  if (records < h.vertices) badInput(path, truncatedVertices(h.vertices, records));
  int64_t whole = 0;
  for (const FaceList& f : faces) whole += f.records;
  soup.report.truncated_faces = h.faces - whole;
  joinFaces(path, faces, soup);
  soup.report.loaded_vertices = h.vertices;
  soup.report.file_normals = h.normals;
  soup.report.file_colors = h.colors;
  return soup;
}

// Binary OFF ("OFF BINARY" on the first line), in the layout OpenMesh writes: int32 vertex, face
// and edge counts, three float32 per vertex, then per face an int32 corner count and that many
// int32 indices, all little-endian. Read here rather than by OpenMesh, whose reader trusts each
// face's count (a count of two billion grew one vector to 2 GiB: tests/fuzz/regressions/off).
PolygonSoup readOffBinary(const std::string& path, std::string_view data, const OffHeader& h) {
  if (h.colors || h.normals || h.texcoords)
    badInput(path, "is binary '" + h.magic +
                       "': binary OFF with colors, normals or texture coordinates is not "
                       "supported (write it as text OFF or PLY)");
  checkIndexRange(path, h.vertices, "vertices");
  PolygonSoup soup;
  soup.report.header_vertices = h.vertices;
  soup.report.header_faces = h.faces;
  size_t at = h.bodyStart + 12;  // after the three counts
  auto i32 = [&](size_t offset) {
    int32_t v;
    std::memcpy(&v, data.data() + offset, sizeof v);
    return v;
  };
  if (uint64_t(data.size() - at) < uint64_t(h.vertices) * uint64_t(kBinaryOffVertexBytes))
    badInput(path, truncatedVertices(h.vertices,
                                     int64_t((data.size() - at) / size_t(kBinaryOffVertexBytes))));
  soup.positions.resize(size_t(h.vertices));
  for (int64_t v = 0; v < h.vertices; ++v, at += size_t(kBinaryOffVertexBytes)) {
    float p[3];
    std::memcpy(p, data.data() + at, sizeof p);
    for (int k = 0; k < 3; ++k) checkBinaryCoordinate(path, double(p[k]), vertexPlace(v, 0));
    soup.positions[size_t(v)] = glm::vec3(p[0], p[1], p[2]);
  }
  soup.report.loaded_vertices = h.vertices;
  std::vector<FaceList> faces(1);
  FaceList& list = faces[0];
  for (int64_t f = 0; f < h.faces; ++f) {
    if (data.size() - at < 4) break;  // truncated: the faces not held are counted below
    const int32_t corners = i32(at);
    if (corners < 0)
      badInput(path, facePlace(f, 0) + " has a negative number of corners (" +
                         std::to_string(corners) + ")");
    if (uint64_t(data.size() - at - 4) < uint64_t(corners) * 4u) break;  // a last record cut short
    at += 4;
    list.index.clear();
    for (int32_t k = 0; k < corners; ++k, at += 4) list.index.push_back(i32(at));
    list.add(h.vertices);
  }
  soup.report.truncated_faces = h.faces - list.records;
  joinFaces(path, faces, soup);
  return soup;
}

}  // namespace

PolygonSoup readOff(const std::string& path, std::string_view data) {
  const OffHeader h = readOffHeader(path, data);
  return h.binary ? readOffBinary(path, data, h) : readOffText(path, data, h);
}

}  // namespace cr::meshread
