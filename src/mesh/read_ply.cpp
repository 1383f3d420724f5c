// SPDX-License-Identifier: MIT
// Reading PLY files, text and binary in either byte order, into a PolygonSoup (mesh_read.h;
// read_common.h has what the readers share). Text PLY is parsed in parallel over its records;
// binary PLY in one pass.
//
// PLY: a header of elements and their properties, then the elements in order, as text (one
// record a line) or binary. Read: the vertex element's x, y, z, nx, ny, nz, red, green, blue
// (8-bit integers or floats; "diffuse_red" and so on as well) and the face element's
// vertex_indices (or vertex_index) list; other properties and elements are skipped.
#include <cstring>

#include "read_common.h"

namespace cr::meshread {

namespace {

// Least bytes one property takes in a text file, for the header-count check: one digit and a
// separator. A header that claims more records than the file could hold at this density is
// refused before anything is reserved for it.
constexpr int64_t kMinTextPropertyBytes = 2;

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64, Unknown };

PlyType plyType(std::string_view t) {
  if (t == "char" || t == "int8") return PlyType::Int8;
  if (t == "uchar" || t == "uint8") return PlyType::UInt8;
  if (t == "short" || t == "int16") return PlyType::Int16;
  if (t == "ushort" || t == "uint16") return PlyType::UInt16;
  if (t == "int" || t == "int32") return PlyType::Int32;
  if (t == "uint" || t == "uint32") return PlyType::UInt32;
  if (t == "float" || t == "float32") return PlyType::Float32;
  if (t == "double" || t == "float64") return PlyType::Float64;
  return PlyType::Unknown;
}

int plyBytes(PlyType t) {
  switch (t) {
    case PlyType::Int8:
    case PlyType::UInt8: return 1;
    case PlyType::Int16:
    case PlyType::UInt16: return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32: return 4;
    case PlyType::Float64: return 8;
    case PlyType::Unknown: break;
  }
  return 0;
}

bool plyIsFloat(PlyType t) { return t == PlyType::Float32 || t == PlyType::Float64; }

// What a property is read for.
enum class PlyRole { Skip, X, Y, Z, NX, NY, NZ, Red, Green, Blue, Corners };

struct PlyProperty {
  std::string name;
  bool list = false;
  PlyType countType = PlyType::Unknown;  // a list's length
  PlyType type = PlyType::Unknown;       // the scalar, or a list's items
  PlyRole role = PlyRole::Skip;
};

struct PlyElement {
  std::string name;
  int64_t count = 0;
  std::vector<PlyProperty> props;
};

struct PlyHeader {
  bool binary = false;
  bool bigEndian = false;
  std::vector<PlyElement> elements;
  int vertexElement = -1;
  int faceElement = -1;
  bool normals = false;  // nx, ny, nz all present
  bool colors = false;   // red, green, blue all present
  size_t bodyStart = 0;
  int64_t bodyLine = 0;
};

PlyRole vertexRole(std::string_view n) {
  if (n == "x") return PlyRole::X;
  if (n == "y") return PlyRole::Y;
  if (n == "z") return PlyRole::Z;
  if (n == "nx") return PlyRole::NX;
  if (n == "ny") return PlyRole::NY;
  if (n == "nz") return PlyRole::NZ;
  if (n == "red" || n == "diffuse_red") return PlyRole::Red;
  if (n == "green" || n == "diffuse_green") return PlyRole::Green;
  if (n == "blue" || n == "diffuse_blue") return PlyRole::Blue;
  return PlyRole::Skip;
}

PlyHeader readPlyHeader(const std::string& path, std::string_view data) {
  PlyHeader h;
  LineReader lines(data);
  std::string_view line;
  std::vector<std::string_view> tok;
  if (!lines.next(line) || trim(line) != "ply") badInput(path, "does not start with 'ply'");
  std::string format;
  bool ended = false;
  while (lines.next(line)) {
    splitTokens(line, tok);
    if (tok.empty()) continue;
    if (tok[0] == "end_header") {
      ended = true;
      break;
    }
    if (tok[0] == "format" && tok.size() >= 2) {
      format = tok[1];
    } else if (tok[0] == "element" && tok.size() >= 3) {
      PlyElement e;
      e.name = tok[1];
      if (!parseInt(tok[2], e.count) || e.count < 0)
        badInput(path, "PLY header line '" + std::string(line) + "' has no valid count");
      h.elements.push_back(e);
    } else if (tok[0] == "property" && !h.elements.empty()) {
      PlyProperty p;
      if (tok.size() >= 5 && tok[1] == "list") {
        p.list = true;
        p.countType = plyType(tok[2]);
        p.type = plyType(tok[3]);
        p.name = tok[4];
        if (p.countType == PlyType::Unknown || p.type == PlyType::Unknown)
          badInput(path, "PLY header line '" + std::string(line) + "' has an unknown type");
      } else if (tok.size() >= 3) {
        p.type = plyType(tok[1]);
        p.name = tok[2];
        if (p.type == PlyType::Unknown)
          badInput(path, "PLY header line '" + std::string(line) + "' has an unknown type");
      } else {
        badInput(path, "PLY header line '" + std::string(line) + "' is not a property");
      }
      h.elements.back().props.push_back(p);
    }
  }
  if (!ended) badInput(path, "is truncated: the PLY header has no end_header line");
  h.bigEndian = format == "binary_big_endian";
  h.binary = format == "binary_little_endian" || h.bigEndian;
  if (!h.binary && format != "ascii") badInput(path, "has unknown PLY format '" + format + "'");
  h.bodyStart = lines.offset();
  h.bodyLine = lines.number();

  for (size_t ei = 0; ei < h.elements.size(); ++ei) {
    PlyElement& e = h.elements[ei];
    if (e.name == "vertex" && h.vertexElement < 0) {
      h.vertexElement = int(ei);
      bool has[int(PlyRole::Corners)] = {};
      for (PlyProperty& p : e.props) {
        p.role = p.list ? PlyRole::Skip : vertexRole(p.name);
        if (has[int(p.role)] && p.role != PlyRole::Skip)
          p.role = PlyRole::Skip;  // a repeat is not read
        has[int(p.role)] = true;
      }
      if (!has[int(PlyRole::X)] || !has[int(PlyRole::Y)] || !has[int(PlyRole::Z)])
        badInput(path, "PLY vertex element has no x, y and z properties");
      h.normals = has[int(PlyRole::NX)] && has[int(PlyRole::NY)] && has[int(PlyRole::NZ)];
      h.colors = has[int(PlyRole::Red)] && has[int(PlyRole::Green)] && has[int(PlyRole::Blue)];
    }
    if (e.name == "face" && h.faceElement < 0) {
      h.faceElement = int(ei);
      for (PlyProperty& p : e.props) {
        if (p.list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
          p.role = PlyRole::Corners;
          break;
        }
      }
    }
  }
  if (h.vertexElement < 0) badInput(path, "has no 'element vertex' in its PLY header");

  std::vector<HeaderCount> bound;
  for (const PlyElement& e : h.elements) {
    int64_t minBytes = 0;
    for (const PlyProperty& p : e.props) {
      const int64_t items = p.role == PlyRole::Corners ? kMinPolygonCorners : 0;
      minBytes +=
          h.binary ? (p.list ? plyBytes(p.countType) + items * plyBytes(p.type) : plyBytes(p.type))
                   : kMinTextPropertyBytes * (p.list ? 1 + items : 1);
    }
    bound.push_back({e.count, minBytes, e.name + " records"});
  }
  checkHeaderCounts(path, int64_t(data.size() - h.bodyStart), bound);
  checkIndexRange(path, h.elements[size_t(h.vertexElement)].count, "vertices");
  return h;
}

// The values of one vertex, as the roles ask, and where they go.
struct PlyVertex {
  glm::vec3 p{0.0f};
  glm::vec3 n{0.0f};
  glm::dvec3 c{0.0};
  bool eightBit[3] = {true, true, true};
};

void storePlyVertex(const PlyHeader& h, const PlyVertex& in, int64_t v, PolygonSoup& soup,
                    int64_t& clampedColors) {
  soup.positions[size_t(v)] = in.p;
  if (h.normals) soup.normals[size_t(v)] = in.n;
  if (h.colors) {
    bool clamped = false;
    glm::vec3 c;
    for (int k = 0; k < 3; ++k) c[k] = colorComponent(in.c[k], in.eightBit[k], clamped);
    soup.colors[size_t(v)] = c;
    clampedColors += clamped ? 1 : 0;
  }
}

void setPlyValue(PlyRole role, double value, PlyType type, PlyVertex& out) {
  switch (role) {
    case PlyRole::X:
    case PlyRole::Y:
    case PlyRole::Z: out.p[int(role) - int(PlyRole::X)] = float(value); break;
    case PlyRole::NX:
    case PlyRole::NY:
    case PlyRole::NZ: out.n[int(role) - int(PlyRole::NX)] = float(value); break;
    case PlyRole::Red:
    case PlyRole::Green:
    case PlyRole::Blue: {
      const int k = int(role) - int(PlyRole::Red);
      out.c[k] = value;
      out.eightBit[k] = !plyIsFloat(type);
      break;
    }
    case PlyRole::Skip:
    case PlyRole::Corners: break;
  }
}

// Elements hold records [first, first + count) of the body, in order; which element a record is of.
struct PlyLayout {
  std::vector<int64_t> first;
  int64_t total = 0;
  explicit PlyLayout(const PlyHeader& h) {
    for (const PlyElement& e : h.elements) {
      first.push_back(total);
      total += e.count;
    }
  }
  size_t elementOf(int64_t record) const {
    return size_t(std::upper_bound(first.begin(), first.end(), record) - first.begin()) - 1;
  }
};

// After the walk: `held` whole records of each element. A vertex element short of its count is a
// truncated file, refused; a face element short of it, faces missing.
void finishPly(const std::string& path, const PlyHeader& h, const std::vector<int64_t>& held,
               PolygonSoup& soup) {
  const int64_t vertices = h.elements[size_t(h.vertexElement)].count;
  if (held[size_t(h.vertexElement)] < vertices)
    badInput(path, truncatedVertices(vertices, held[size_t(h.vertexElement)]));
  if (h.faceElement >= 0) {
    soup.report.header_faces = h.elements[size_t(h.faceElement)].count;
    soup.report.truncated_faces = soup.report.header_faces - held[size_t(h.faceElement)];
  }
  soup.report.header_vertices = vertices;
  soup.report.loaded_vertices = vertices;
  soup.report.file_normals = h.normals;
  soup.report.file_colors = h.colors;
}

// A soup with room for the header's vertices and the attributes it declares.
PolygonSoup plySoupFor(const PlyHeader& h) {
  PolygonSoup soup;
  const size_t vertices = size_t(h.elements[size_t(h.vertexElement)].count);
  soup.positions.resize(vertices);
  if (h.normals) soup.normals.resize(vertices);
  if (h.colors) soup.colors.resize(vertices);
  return soup;
}

PolygonSoup readPlyText(const std::string& path, std::string_view data, const PlyHeader& h) {
  PolygonSoup soup = plySoupFor(h);
  const int64_t vertices = h.elements[size_t(h.vertexElement)].count;
  const PlyLayout layout(h);
  const std::vector<TextChunk> chunks = textChunks(data, h.bodyStart, h.bodyLine, trim);
  std::vector<FaceList> faces(chunks.size());
  std::vector<char> cut(chunks.size(), 0);  // the chunk's last record is cut short
  forEachChunk(chunks.size(), [&](size_t k) {
    visitRecords(data, chunks[k], trim, [&](const TextRecord& r) {
      if (r.index >= layout.total) return;
      const size_t ei = layout.elementOf(r.index);
      const PlyElement& e = h.elements[ei];
      const int64_t index = r.index - layout.first[ei];
      const bool isVertex = int(ei) == h.vertexElement;
      const bool isFace = int(ei) == h.faceElement;
      Tokens tok(r.text);
      PlyVertex v;
      bool hasCorners = false;
      for (const PlyProperty& p : e.props) {
        std::string_view t;
        auto need = [&] {
          if (tok.next(t)) return true;
          if (r.lastLine) return false;  // the last record, cut short: the file is truncated
          badInput(path, e.name + " record " + std::to_string(index) + " (line " +
                             std::to_string(r.line) + ") has fewer values than its properties");
        };
        if (!p.list) {
          if (!need()) {
            cut[k] = 1;
            return;
          }
          if (!isVertex || p.role == PlyRole::Skip) continue;
          const bool coordinate =
              p.role == PlyRole::X || p.role == PlyRole::Y || p.role == PlyRole::Z;
          const double value =
              coordinate
                  ? double(textCoordinate(path, t, index, r.line))
                  : textValue(path, t, p.role <= PlyRole::NZ ? "normal" : "color", index, r.line);
          setPlyValue(p.role, value, p.type, v);
          continue;
        }
        int64_t n = 0;
        if (!need()) {
          cut[k] = 1;
          return;
        }
        if (!parseInt(t, n) || n < 0)
          badInput(path, e.name + " record " + std::to_string(index) + " (line " +
                             std::to_string(r.line) + ") has list length '" + std::string(t) +
                             "', which is not a count");
        const bool corners = isFace && p.role == PlyRole::Corners && !hasCorners;
        if (corners) faces[k].index.clear();
        for (int64_t j = 0; j < n; ++j) {
          if (!need()) {
            cut[k] = 1;
            return;
          }
          if (!corners) continue;
          int64_t i = 0;
          if (!parseInt(t, i))
            badInput(path, facePlace(index, r.line) + " has corner '" + std::string(t) +
                               "', which is not a vertex index");
          faces[k].index.push_back(i);
        }
        hasCorners = hasCorners || corners;
      }
      if (isVertex) storePlyVertex(h, v, index, soup, faces[k].clampedColors);
      if (isFace) {
        if (hasCorners) {
          faces[k].add(vertices);
        } else {
          ++faces[k].records;  // a face without corners: refused
          ++faces[k].refused;
        }
      }
    });
  });
  int64_t records = chunks.empty() ? 0 : chunks.back().firstRecord + chunks.back().records;
  if (!cut.empty() && cut.back()) --records;  // only the file's last line can be cut short
  std::vector<int64_t> held(h.elements.size());
  for (size_t ei = 0; ei < h.elements.size(); ++ei)
    held[ei] = std::clamp<int64_t>(records - layout.first[ei], 0, h.elements[ei].count);
  finishPly(path, h, held, soup);
  joinFaces(path, faces, soup);
  return soup;
}

// The value of type T in the bytes at b (host order).
template <class T>
double loadAs(const unsigned char* b) {
  T v;
  std::memcpy(&v, b, sizeof v);
  return double(v);
}

// A binary PLY value at p.
double plyValue(const char* p, PlyType t, bool bigEndian) {
  unsigned char b[8];
  const int n = plyBytes(t);
  for (int k = 0; k < n; ++k) b[k] = static_cast<unsigned char>(p[bigEndian ? n - 1 - k : k]);
  switch (t) {
    case PlyType::Int8: return loadAs<int8_t>(b);
    case PlyType::UInt8: return b[0];
    case PlyType::Int16: return loadAs<int16_t>(b);
    case PlyType::UInt16: return loadAs<uint16_t>(b);
    case PlyType::Int32: return loadAs<int32_t>(b);
    case PlyType::UInt32: return loadAs<uint32_t>(b);
    case PlyType::Float32: return loadAs<float>(b);
    case PlyType::Float64: return loadAs<double>(b);
    case PlyType::Unknown: break;
  }
  return 0.0;
}

PolygonSoup readPlyBinary(const std::string& path, std::string_view data, const PlyHeader& h) {
  PolygonSoup soup = plySoupFor(h);
  const int64_t vertices = h.elements[size_t(h.vertexElement)].count;
  std::vector<FaceList> faces(1);
  FaceList& out = faces[0];
  std::vector<int64_t> held(h.elements.size(), 0);
  size_t pos = h.bodyStart;
  bool shortRecord = false;
  for (size_t ei = 0; ei < h.elements.size() && !shortRecord; ++ei) {
    const PlyElement& e = h.elements[ei];
    const bool isVertex = int(ei) == h.vertexElement;
    const bool isFace = int(ei) == h.faceElement;
    for (int64_t r = 0; r < e.count; ++r) {
      PlyVertex v;
      bool hasCorners = false;
      for (const PlyProperty& p : e.props) {
        const size_t itemBytes = size_t(plyBytes(p.type));
        if (!p.list) {
          if (pos + itemBytes > data.size()) {
            shortRecord = true;
            break;
          }
          if (isVertex && p.role != PlyRole::Skip) {
            const double value = plyValue(data.data() + pos, p.type, h.bigEndian);
            if (p.role <= PlyRole::Z) checkBinaryCoordinate(path, value, vertexPlace(r, 0));
            setPlyValue(p.role, value, p.type, v);
          }
          pos += itemBytes;
          continue;
        }
        const size_t countBytes = size_t(plyBytes(p.countType));
        if (pos + countBytes > data.size()) {
          shortRecord = true;
          break;
        }
        const double count = plyValue(data.data() + pos, p.countType, h.bigEndian);
        pos += countBytes;
        // More items than bytes left (or a negative count): short, and no overflow below.
        if (!(count >= 0.0) || count * double(itemBytes) > double(data.size() - pos)) {
          shortRecord = true;
          break;
        }
        const size_t n = size_t(count);
        const bool corners = isFace && p.role == PlyRole::Corners && !hasCorners;
        if (corners) {
          out.index.resize(n);
          for (size_t j = 0; j < n; ++j) {
            const double i = plyValue(data.data() + pos + j * itemBytes, p.type, h.bigEndian);
            // A fraction, or a value no 32-bit index reaches (a float or double list can hold
            // 1e275, whose conversion would be undefined: found by the fuzz target), is no index.
            const bool index = i == std::floor(i) && i >= 0.0 && i <= double(kMaxIndexCount);
            out.index[j] = index ? int64_t(i) : -1;
          }
        }
        hasCorners = hasCorners || corners;
        pos += n * itemBytes;
      }
      if (shortRecord) break;
      if (isVertex) storePlyVertex(h, v, r, soup, out.clampedColors);
      if (isFace) {
        if (hasCorners) {
          out.add(vertices);
        } else {
          ++out.records;
          ++out.refused;
        }
      }
      held[ei] = r + 1;
    }
  }
  finishPly(path, h, held, soup);
  joinFaces(path, faces, soup);
  return soup;
}

}  // namespace

PolygonSoup readPly(const std::string& path, std::string_view data) {
  const PlyHeader h = readPlyHeader(path, data);
  return h.binary ? readPlyBinary(path, data, h) : readPlyText(path, data, h);
}

}  // namespace cr::meshread
