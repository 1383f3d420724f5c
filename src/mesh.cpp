// SPDX-License-Identifier: MIT
// Mesh input and output through OpenMesh, with the checks its readers leave out
// (DEPENDENCIES.md pitfall 8) and the coordinate limit Embree needs (pitfall 4).
//
// Loading is two passes. First our own scan of the file checks what OpenMesh would trust
// blindly: the header counts against the file size (before OpenMesh reserves memory for them),
// that the body holds the records the header promises, and that every coordinate written as
// text is a finite number in range (OpenMesh's text readers turn "nan" or a short file into
// invented vertices and repeated faces). Where the file is truncated or uses what OpenMesh cannot
// parse (comments in OFF), the scan hands OpenMesh a corrected copy. Then OpenMesh reads, and we
// triangulate, drop what cannot be rendered and count every drop in the LoadReport.
#include "mesh.h"

// OpenMesh's VectorT leaves its components uninitialized by design, and GCC 12 warns where its
// property vectors copy a default-constructed one (Property.hh:120); the warning is about
// OpenMesh, not this file, and would break -Werror builds.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include <algorithm>
#include <array>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <numeric>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include <unistd.h>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>
#include <tbb/parallel_sort.h>

#include "error.h"
#include "fileutil.h"

namespace cr {

namespace fs = std::filesystem;

namespace {

// Float colors keep what a PLY or OFF file writes as floats; the importer scales 8-bit colors
// to [0,1] when it casts them. Only for reading: OpenMesh's exporter cannot cast Vec3f colors.
struct ReadTraits : OpenMesh::DefaultTraits {
  using Color = OpenMesh::Vec3f;
};
using ReadMesh = OpenMesh::PolyMesh_ArrayKernelT<ReadTraits>;
using WriteMesh = OpenMesh::PolyMesh_ArrayKernelT<>;  // 8-bit colors, what the writers support
using LoopMesh = OpenMesh::TriMesh_ArrayKernelT<>;

// Least bytes one record can take in a text file, for the header-count check: "0 0 0\n" for a
// vertex (three one-digit numbers and their separators), "3 0 1 2\n" for a triangle. A header
// that claims more records than the file could hold at this density is refused before OpenMesh
// reserves memory for it.
constexpr int64_t kMinTextVertexBytes = 6;
constexpr int64_t kMinTextFaceBytes = 8;
constexpr int64_t kMinTextPropertyBytes = 2;  // one digit and a separator, for PLY properties
// The last record of a text file may lack its newline.
constexpr int64_t kMissingLastNewline = 1;
// Binary OFF: three float32 per vertex; a triangle is a count and three int32.
constexpr int64_t kBinaryOffVertexBytes = 12;
constexpr int64_t kBinaryOffFaceBytes = 16;
// Binary STL: 80-byte header, uint32 triangle count, then 50 bytes per triangle.
constexpr int64_t kStlHeaderBytes = 80;
constexpr int64_t kStlPreambleBytes = 84;
constexpr int64_t kStlTriangleBytes = 50;
// A polygon has at least three corners; PLY face lists are sized for that in the bound.
constexpr int64_t kMinPolygonCorners = 3;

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

// Double, so a product of an absurd count and a record size cannot overflow.
std::string formatBytes(double bytes) {
  char buf[64];
  if (bytes < 1e4) std::snprintf(buf, sizeof buf, "%.0f bytes", bytes);
  else if (bytes < 1e7) std::snprintf(buf, sizeof buf, "%.1f KB", bytes / 1e3);
  else if (bytes < 1e10) std::snprintf(buf, sizeof buf, "%.1f MB", bytes / 1e6);
  else std::snprintf(buf, sizeof buf, "%.3g GB", bytes / 1e9);
  return buf;
}

// ---------------------------------------------------------------------------------------------
// Text helpers for the scan

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && isSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && isSpace(s.back())) s.remove_suffix(1);
  return s;
}

void splitTokens(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && isSpace(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !isSpace(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
}

bool equalsNoCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

class LineReader {
 public:
  explicit LineReader(std::string_view text, size_t start = 0) : text_(text), pos_(start) {}
  // The next line without its end-of-line characters; false at the end of the text.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const size_t end = text_.find('\n', pos_);
    const size_t stop = end == std::string_view::npos ? text_.size() : end;
    line = text_.substr(pos_, stop - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end == std::string_view::npos ? text_.size() : end + 1;
    ++number_;
    return true;
  }
  int64_t number() const { return number_; }
  size_t offset() const { return pos_; }
  bool atEnd() const { return pos_ >= text_.size(); }

 private:
  std::string_view text_;
  size_t pos_;
  int64_t number_ = 0;
};

bool parseInt(std::string_view tok, int64_t& v) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  const auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  return ec == std::errc() && end == tok.data() + tok.size();
}

// Parses a whole token as a number, the way a C library would: "nan" and "inf" are numbers
// (so they can be refused by name), overflow gives infinity and underflow zero.
bool parseNumber(std::string_view tok, double& v) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  const auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (end != tok.data() + tok.size()) return false;
  if (ec == std::errc::result_out_of_range) {
    const std::string copy(tok);
    v = std::strtod(copy.c_str(), nullptr);  // ±HUGE_VAL on overflow, 0 or subnormal on underflow
    return true;
  }
  return ec == std::errc();
}

std::string vertexPlace(int64_t vertex, int64_t line) {
  std::string s = "vertex " + std::to_string(vertex);
  if (line > 0) s += " (line " + std::to_string(line) + ")";
  return s;
}

// The single rule for coordinates, shared by the text scan and the check after loading.
void checkCoordinate(const std::string& path, double v, std::string_view text, const std::string& place) {
  if (!std::isfinite(v))
    badInput(path, place + " has coordinate '" + std::string(text) + "', which is NaN or infinite");
  if (std::abs(v) > double(kMaxCoordinate))
    badInput(path, place + " has coordinate " + std::string(text) +
                       ", beyond the limit of 1e18 in magnitude (Embree drops such vertices)");
}

void checkTextCoordinates(const std::string& path, const std::vector<std::string_view>& tokens,
                          size_t first, int64_t vertex, int64_t line) {
  for (size_t k = first; k < first + 3; ++k) {
    double v = 0.0;
    if (!parseNumber(tokens[k], v))
      badInput(path, vertexPlace(vertex, line) + " has coordinate '" + std::string(tokens[k]) +
                         "', which is not a number");
    checkCoordinate(path, v, tokens[k], vertexPlace(vertex, line));
  }
}

// A count in a header, the least bytes one of its records takes, and what it counts.
struct HeaderCount {
  int64_t count;
  int64_t minBytes;
  std::string what;  // "vertices", "face records", ...
};

// Refuses a header count that claims more records than the whole file could hold at the least
// bytes per record: a corrupt header, which OpenMesh would reserve memory for. Each count is
// checked on its own, so a file cut short in its faces still passes here and is reported as
// truncated by the record walk that follows.
void checkHeaderCounts(const std::string& path, int64_t available, const std::vector<HeaderCount>& counts) {
  for (const HeaderCount& c : counts) {
    if (c.count <= 0 || c.minBytes <= 0) continue;
    if (c.count <= (available + kMissingLastNewline) / c.minBytes) continue;
    badInput(path, "header says " + std::to_string(c.count) + " " + c.what + ", which need at least " +
                       formatBytes(double(c.count) * double(c.minBytes)) + ", but the file holds only " +
                       formatBytes(double(available)) + " (corrupt header or truncated file)");
  }
}

// ---------------------------------------------------------------------------------------------
// The scan: what the file says, checked against what it holds

struct FileScan {
  bool binary = false;
  int64_t header_vertices = -1;
  int64_t header_faces = -1;
  int64_t truncated_faces = 0;
  // Non-empty: OpenMesh reads this instead of the file (corrected counts, comments removed).
  std::string replacement;
};

std::string readWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) badInput(path, std::string("cannot be opened (") + std::strerror(errno) + ")");
  std::string data;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) badInput(path, "cannot be read (cannot tell its size)");
  data.resize(static_cast<size_t>(size));
  in.seekg(0, std::ios::beg);
  if (!in.read(data.data(), size)) badInput(path, std::string("cannot be read (") + std::strerror(errno) + ")");
  return data;
}

std::string truncatedVertices(int64_t header, int64_t held) {
  return "is truncated: the header says " + std::to_string(header) + " vertices, the file holds " +
         std::to_string(held);
}

// OFF: "[ST][C][N]OFF [BINARY]", counts "nV nF nE", one vertex per line, one face per line
// ("n i1 .. in [color]"), '#' comments. OpenMesh's reader takes the counts from the second line
// only and knows no comments, so text OFF is always handed over rewritten.
FileScan scanOff(const std::string& path, std::string_view data) {
  FileScan scan;
  LineReader lines(data);
  std::string_view line;
  std::vector<std::string_view> tok;
  auto nextSignificant = [&](std::string_view& out) {
    while (lines.next(out)) {
      const size_t hash = out.find('#');
      if (hash != std::string_view::npos) out = out.substr(0, hash);
      out = trim(out);
      if (!out.empty()) return true;
    }
    return false;
  };
  if (!nextSignificant(line)) badInput(path, "holds no OFF header (the file is blank)");
  const bool magicOnFirstLine = lines.number() == 1;
  splitTokens(line, tok);
  std::string_view magic = tok[0];
  const std::string magicText(magic);
  std::string_view m = magic;
  if (m.substr(0, 2) == "ST") m.remove_prefix(2);
  const bool hasColors = !m.empty() && m.front() == 'C';
  if (hasColors) m.remove_prefix(1);
  if (!m.empty() && m.front() == 'N') m.remove_prefix(1);
  if (!m.empty() && (m.front() == '4' || m.front() == 'n'))
    badInput(path, "is '" + magicText + "': OFF files with other than 3 coordinates are not supported");
  if (m != "OFF") badInput(path, "does not start with an OFF header (found '" + magicText + "')");

  size_t next = 1;
  if (tok.size() > 1 && tok[1] == "BINARY") {
    scan.binary = true;
    if (!magicOnFirstLine) badInput(path, "binary OFF must have its header on the first line");
    const size_t countsAt = data.find('\n') + 1;
    if (countsAt == 0 || data.size() < countsAt + 12)
      badInput(path, "is truncated: binary OFF header without its counts");
    uint32_t counts[2];
    std::memcpy(counts, data.data() + countsAt, sizeof counts);  // little-endian, as OpenMesh reads
    scan.header_vertices = counts[0];
    scan.header_faces = counts[1];
    checkHeaderCounts(path, int64_t(data.size() - countsAt - 12),
                      {{scan.header_vertices, kBinaryOffVertexBytes, "vertices"},
                       {scan.header_faces, kBinaryOffFaceBytes, "faces"}});
    return scan;
  }

  if (tok.size() == next) {
    if (!nextSignificant(line)) badInput(path, "is truncated: the OFF header has no vertex and face counts");
    splitTokens(line, tok);
    next = 0;
  }
  if (tok.size() < next + 2 || !parseInt(tok[next], scan.header_vertices) ||
      !parseInt(tok[next + 1], scan.header_faces) || scan.header_vertices < 0 || scan.header_faces < 0)
    badInput(path, "OFF header line '" + std::string(line) +
                       "' does not hold a vertex and a face count (non-negative integers)");
  checkHeaderCounts(path, int64_t(data.size() - lines.offset()),
                    {{scan.header_vertices, kMinTextVertexBytes, "vertices"},
                     {scan.header_faces, kMinTextFaceBytes, "faces"}});

  std::string body;
  body.reserve(data.size() - lines.offset());
  auto appendRecord = [&] {
    for (size_t k = 0; k < tok.size(); ++k) {
      if (k) body += ' ';
      body.append(tok[k]);
    }
    body += '\n';
  };
  for (int64_t v = 0; v < scan.header_vertices; ++v) {
    if (!nextSignificant(line)) badInput(path, truncatedVertices(scan.header_vertices, v));
    splitTokens(line, tok);
    if (tok.size() < 3) {
      if (lines.atEnd()) badInput(path, truncatedVertices(scan.header_vertices, v));
      badInput(path, vertexPlace(v, lines.number()) + " has fewer than 3 coordinates");
    }
    checkTextCoordinates(path, tok, 0, v, lines.number());
    appendRecord();
  }
  int64_t faces = 0;
  for (; faces < scan.header_faces; ++faces) {
    if (!nextSignificant(line)) break;
    splitTokens(line, tok);
    int64_t corners = 0;
    if (!parseInt(tok[0], corners) || corners < 0)
      badInput(path, "face " + std::to_string(faces) + " (line " + std::to_string(lines.number()) +
                         ") does not start with its number of corners");
    if (int64_t(tok.size()) < corners + 1) {
      if (lines.atEnd()) break;  // the last record, cut short: the file is truncated
      badInput(path, "face " + std::to_string(faces) + " (line " + std::to_string(lines.number()) +
                         ") lists fewer than its " + std::to_string(corners) + " corners");
    }
    // OFF allows a color after any face; OpenMesh reads it only under a C header, and
    // otherwise takes its numbers for the next face.
    if (!hasColors) tok.resize(size_t(corners) + 1);
    appendRecord();
  }
  scan.truncated_faces = scan.header_faces - faces;
  scan.replacement = magicText + "\n" + std::to_string(scan.header_vertices) + " " +
                     std::to_string(faces) + " 0\n" + body;
  return scan;
}

// PLY: header of elements and their properties, then the elements in order, text (one record a
// line) or binary. The scan walks every record, so a short file is found in either encoding.
struct PlyProperty {
  std::string name;
  bool list = false;
  int countBytes = 0;  // list length type
  int itemBytes = 0;   // scalar type, or list item type
  std::string itemType;
};
struct PlyElement {
  std::string name;
  int64_t count = 0;
  std::vector<PlyProperty> props;
  size_t headerLine = 0;  // index in the header's lines, to rewrite the count
};

int plyTypeBytes(std::string_view t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

bool isFaceIndexList(const PlyElement& e, const PlyProperty& p) {
  return e.name == "face" && p.list && (p.name == "vertex_indices" || p.name == "vertex_index");
}

uint64_t readUnsigned(const char* p, int bytes, bool bigEndian) {
  uint64_t v = 0;
  for (int k = 0; k < bytes; ++k) {
    const uint64_t b = static_cast<unsigned char>(p[bigEndian ? k : bytes - 1 - k]);
    v = (v << 8) | b;
  }
  return v;
}

FileScan scanPly(const std::string& path, std::string_view data) {
  FileScan scan;
  LineReader lines(data);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::vector<std::string> header;
  if (!lines.next(line) || trim(line) != "ply") badInput(path, "does not start with 'ply'");
  header.emplace_back("ply");
  std::string format;
  std::vector<PlyElement> elements;
  bool ended = false;
  while (lines.next(line)) {
    header.emplace_back(line);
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
      e.headerLine = header.size() - 1;
      if (!parseInt(tok[2], e.count) || e.count < 0)
        badInput(path, "PLY header line '" + std::string(line) + "' has no valid count");
      elements.push_back(e);
    } else if (tok[0] == "property" && !elements.empty()) {
      PlyProperty p;
      if (tok.size() >= 5 && tok[1] == "list") {
        p.list = true;
        p.countBytes = plyTypeBytes(tok[2]);
        p.itemBytes = plyTypeBytes(tok[3]);
        p.itemType = tok[3];
        p.name = tok[4];
        if (!p.countBytes || !p.itemBytes) badInput(path, "PLY header line '" + std::string(line) + "' has an unknown type");
      } else if (tok.size() >= 3) {
        p.itemBytes = plyTypeBytes(tok[1]);
        p.itemType = tok[1];
        p.name = tok[2];
        if (!p.itemBytes) badInput(path, "PLY header line '" + std::string(line) + "' has an unknown type");
      }
      elements.back().props.push_back(p);
    }
  }
  if (!ended) badInput(path, "is truncated: the PLY header has no end_header line");
  const bool bigEndian = format == "binary_big_endian";
  scan.binary = format == "binary_little_endian" || bigEndian;
  if (!scan.binary && format != "ascii") badInput(path, "has unknown PLY format '" + format + "'");

  const PlyElement* vertexElement = nullptr;
  for (const PlyElement& e : elements) {
    if (e.name == "vertex") {
      vertexElement = &e;
      scan.header_vertices = e.count;
    }
    if (e.name == "face") scan.header_faces = e.count;
  }
  if (!vertexElement) badInput(path, "has no 'element vertex' in its PLY header");

  const size_t bodyStart = lines.offset();
  const int64_t bodyBytes = int64_t(data.size() - bodyStart);
  std::vector<HeaderCount> bound;
  for (const PlyElement& e : elements) {
    int64_t minBytes = 0;
    for (const PlyProperty& p : e.props) {
      const int64_t items = isFaceIndexList(e, p) ? kMinPolygonCorners : 0;
      minBytes += scan.binary ? (p.list ? p.countBytes + items * p.itemBytes : p.itemBytes)
                              : kMinTextPropertyBytes * (p.list ? 1 + items : 1);
    }
    bound.push_back({e.count, minBytes, e.name + " records"});
  }
  checkHeaderCounts(path, bodyBytes, bound);

  // Walk the records. `complete` ends as the number of whole records of the first element that
  // is short, if any; everything after it is missing.
  int xyz[3] = {-1, -1, -1};
  for (size_t k = 0; k < vertexElement->props.size(); ++k) {
    const std::string& n = vertexElement->props[k].name;
    if (n == "x") xyz[0] = int(k);
    if (n == "y") xyz[1] = int(k);
    if (n == "z") xyz[2] = int(k);
  }
  size_t shortElement = elements.size();
  int64_t complete = 0;
  size_t endOfComplete = bodyStart;
  size_t pos = bodyStart;
  LineReader body(data, bodyStart);
  for (size_t ei = 0; ei < elements.size() && shortElement == elements.size(); ++ei) {
    const PlyElement& e = elements[ei];
    const bool isVertex = &e == vertexElement;
    for (int64_t r = 0; r < e.count; ++r) {
      bool whole = true;
      if (scan.binary) {
        for (const PlyProperty& p : e.props) {
          if (!p.list) {
            pos += p.itemBytes;
            continue;
          }
          if (pos + p.countBytes > data.size()) {
            whole = false;
            break;
          }
          const uint64_t n = readUnsigned(data.data() + pos, p.countBytes, bigEndian);
          if (n > data.size()) {  // more items than bytes left: short, and no overflow below
            whole = false;
            break;
          }
          pos += p.countBytes + n * p.itemBytes;
        }
        whole = whole && pos <= data.size();
      } else {
        do {
          whole = body.next(line);
          line = trim(line);
        } while (whole && line.empty());
        if (whole) {
          splitTokens(line, tok);
          size_t t = 0;
          std::array<int64_t, 3> coordToken = {-1, -1, -1};
          for (size_t k = 0; k < e.props.size() && whole; ++k) {
            for (int c = 0; c < 3; ++c)
              if (isVertex && xyz[c] == int(k)) coordToken[c] = int64_t(t);
            if (!e.props[k].list) {
              whole = t + 1 <= tok.size();
              t += 1;
              continue;
            }
            int64_t n = 0;
            if (t >= tok.size() || !parseInt(tok[t], n) || n < 0) {
              whole = false;
              break;
            }
            t += 1 + size_t(n);
            whole = t <= tok.size();
          }
          if (!whole && !body.atEnd())
            badInput(path, e.name + " record " + std::to_string(r) + " (line " +
                               std::to_string(body.number() + int64_t(header.size())) +
                               ") has fewer values than its properties");
          if (whole && isVertex && coordToken[0] >= 0 && coordToken[1] >= 0 && coordToken[2] >= 0) {
            for (int c = 0; c < 3; ++c) {
              double v = 0.0;
              const std::string_view text = tok[size_t(coordToken[c])];
              if (!parseNumber(text, v))
                badInput(path, vertexPlace(r, body.number() + int64_t(header.size())) +
                                   " has coordinate '" + std::string(text) + "', which is not a number");
              checkCoordinate(path, v, text, vertexPlace(r, body.number() + int64_t(header.size())));
            }
          }
          pos = body.offset();
        }
      }
      if (!whole) {
        shortElement = ei;
        complete = r;
        break;
      }
      endOfComplete = pos;
    }
  }
  if (shortElement == elements.size()) return scan;

  if (&elements[shortElement] == vertexElement)
    badInput(path, truncatedVertices(scan.header_vertices, complete));
  bool vertexAfterShort = false;
  for (size_t ei = shortElement + 1; ei < elements.size(); ++ei)
    vertexAfterShort = vertexAfterShort || &elements[ei] == vertexElement;
  if (vertexAfterShort) badInput(path, truncatedVertices(scan.header_vertices, 0));

  int64_t facesHeld = 0;
  for (size_t ei = 0; ei < elements.size(); ++ei) {
    int64_t held = ei < shortElement ? elements[ei].count : ei == shortElement ? complete : 0;
    if (elements[ei].name == "face") facesHeld = held;
    header[elements[ei].headerLine] = "element " + elements[ei].name + " " + std::to_string(held);
  }
  scan.truncated_faces = scan.header_faces - facesHeld;
  for (const std::string& h : header) scan.replacement += h + "\n";
  scan.replacement.append(data.substr(bodyStart, endOfComplete - bodyStart));
  return scan;
}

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
      scan.binary = true;
      scan.header_faces = count;
      // OpenMesh's STL reader merges corners in a map, where a NaN corner vanishes with its
      // faces: check the coordinates here, in the file.
      constexpr int64_t kCornerOffset = 12;  // after the facet normal
      for (int64_t t = 0; t < int64_t(count); ++t)
        for (int64_t k = 0; k < 9; ++k) {
          float v;
          std::memcpy(&v, data.data() + kStlPreambleBytes + t * kStlTriangleBytes + kCornerOffset + 4 * k, sizeof v);
          if (std::isfinite(v) && std::abs(v) <= kMaxCoordinate) continue;
          char text[32];
          std::snprintf(text, sizeof text, "%g", double(v));
          checkCoordinate(path, double(v), text, "triangle " + std::to_string(t) + " corner " + std::to_string(k / 3));
        }
      return scan;
    }
    if (!saysSolid)
      badInput(path, "header says " + std::to_string(count) + " triangles, which need " +
                         formatBytes(double(expected)) + ", but the file holds " + formatBytes(double(data.size())) +
                         " (truncated binary STL, or not an STL file)");
  } else if (!saysSolid) {
    badInput(path, "is neither text STL (no 'solid') nor binary STL (shorter than its 84-byte header)");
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

// OBJ: counts "v" and "f" lines (there is no header); checks the coordinates of every "v".
FileScan scanObj(const std::string& path, std::string_view data) {
  FileScan scan;
  LineReader lines(data);
  std::string_view line;
  std::vector<std::string_view> tok;
  int64_t vertices = 0, faces = 0;
  while (lines.next(line)) {
    splitTokens(line, tok);
    if (tok.empty()) continue;
    if (tok[0] == "v") {
      if (tok.size() < 4) {
        if (lines.atEnd()) badInput(path, "is truncated: its last vertex has fewer than 3 coordinates");
        badInput(path, vertexPlace(vertices, lines.number()) + " has fewer than 3 coordinates");
      }
      checkTextCoordinates(path, tok, 1, vertices, lines.number());
      ++vertices;
    } else if (tok[0] == "f") {
      ++faces;
    }
  }
  scan.header_vertices = vertices;
  scan.header_faces = faces;
  return scan;
}

// ---------------------------------------------------------------------------------------------
// OpenMesh calls

// OpenMesh's readers and writers are singletons with state, and its log streams are global:
// one call at a time.
std::mutex& openMeshMutex() {
  static std::mutex m;
  return m;
}

// Collects what OpenMesh logs during one call instead of letting it reach the terminal; our own
// report says what was dropped, and a failure quotes the log's first line.
class OpenMeshLogCapture {
 public:
  OpenMeshLogCapture() {
    for (size_t k = 0; k < streams_.size(); ++k) {
      for (size_t t = 0; t < targets_.size(); ++t) wasConnected_[k][t] = streams_[k]->disconnect(*targets_[t]);
      streams_[k]->connect(log_);
    }
  }
  ~OpenMeshLogCapture() {
    for (size_t k = 0; k < streams_.size(); ++k) {
      streams_[k]->flush();
      streams_[k]->disconnect(log_);
      for (size_t t = 0; t < targets_.size(); ++t)
        if (wasConnected_[k][t]) streams_[k]->connect(*targets_[t]);
    }
  }
  OpenMeshLogCapture(const OpenMeshLogCapture&) = delete;
  OpenMeshLogCapture& operator=(const OpenMeshLogCapture&) = delete;

  std::string firstLine() {
    for (auto* s : streams_) s->flush();
    const std::string text = log_.str();
    return std::string(trim(std::string_view(text).substr(0, text.find('\n'))));
  }

 private:
  std::array<OpenMesh::mostream*, 3> streams_ = {&::omerr(), &::omlog(), &::omout()};
  std::array<std::ostream*, 3> targets_ = {&std::cerr, &std::clog, &std::cout};
  std::array<std::array<bool, 3>, 3> wasConnected_{};
  std::ostringstream log_;
};

// A copy OpenMesh reads instead of the original; removed when done.
class TemporaryCopy {
 public:
  TemporaryCopy(const std::string& ext, const std::string& bytes) {
    static std::atomic<unsigned> counter{0};
    path_ = (fs::temp_directory_path() / ("cuberelief-" + std::to_string(::getpid()) + "-" +
                                          std::to_string(counter++) + "." + ext))
                .string();
    std::ofstream out(path_, std::ios::binary);
    if (!out.write(bytes.data(), std::streamsize(bytes.size())) || !out.flush())
      throw Error(ExitCode::Failure, path_ + ": cannot write a temporary copy (" + std::strerror(errno) + ")");
  }
  ~TemporaryCopy() {
    std::error_code ec;
    fs::remove(path_, ec);
  }
  TemporaryCopy(const TemporaryCopy&) = delete;
  TemporaryCopy& operator=(const TemporaryCopy&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

glm::vec3 toGlm(const OpenMesh::Vec3f& v) { return {v[0], v[1], v[2]}; }

// ---------------------------------------------------------------------------------------------
// From what OpenMesh read to a validated Mesh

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
  // triangle, and the cross product there is accurate to ~1e-16 of |e0| |e1|.
  double longest = -1.0;
  int apex = 0;
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3 opposite = p[(k + 2) % 3] - p[(k + 1) % 3];
    const double l = glm::dot(opposite, opposite);
    if (l > longest) longest = l, apex = k;
  }
  const glm::dvec3 e0 = p[(apex + 1) % 3] - p[apex], e1 = p[(apex + 2) % 3] - p[apex];
  return !(glm::length(glm::cross(e0, e1)) > kDegenerateSine * glm::length(e0) * glm::length(e1));
}

// Three 32-bit values and an index, ordered by the values then the index: sorting these finds
// equal triples (positions, triangles) and the first of each in one pass, faster than hashing.
struct TripleKey {
  uint64_t high;  // first two values
  uint64_t low;   // third value, then the index
  bool sameTriple(const TripleKey& o) const { return high == o.high && (low >> 32) == (o.low >> 32); }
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
  // An edge a->b with a < b goes in `forward`, b->a in `backward`, both keyed (min, max).
  std::vector<uint64_t> forward, backward;
  forward.reserve(mesh.triangles.size() * 3 / 2 + 1);
  backward.reserve(mesh.triangles.size() * 3 / 2 + 1);
  for (const glm::uvec3& t : mesh.triangles) {
    const uint32_t w[3] = {weld[t.x], weld[t.y], weld[t.z]};
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;
    for (int k = 0; k < 3; ++k) {
      const uint64_t a = w[k], b = w[(k + 1) % 3];
      (a < b ? forward : backward).push_back(a < b ? (a << 32 | b) : (b << 32 | a));
    }
  }
  tbb::parallel_sort(forward.begin(), forward.end());
  tbb::parallel_sort(backward.begin(), backward.end());
  EdgeCounts counts;
  size_t i = 0, j = 0;
  while (i < forward.size() || j < backward.size()) {
    const uint64_t key = j == backward.size() || (i < forward.size() && forward[i] < backward[j]) ? forward[i] : backward[j];
    int64_t f = 0, b = 0;
    while (i < forward.size() && forward[i] == key) ++f, ++i;
    while (j < backward.size() && backward[j] == key) ++b, ++j;
    if (f + b == 1) ++counts.boundary;
    else if (f + b > 2) ++counts.nonmanifold;
    else if (f == 2 || b == 2) ++counts.inconsistent;
  }
  return counts;
}

void checkLoadedPositions(const std::string& path, const ReadMesh& om) {
  for (auto v : om.vertices()) {
    const auto& p = om.point(v);
    for (int k = 0; k < 3; ++k) {
      if (std::isfinite(p[k]) && std::abs(p[k]) <= kMaxCoordinate) continue;
      char text[32];
      std::snprintf(text, sizeof text, "%g", double(p[k]));
      checkCoordinate(path, double(p[k]), text, vertexPlace(v.idx(), 0));
    }
  }
}

Mesh buildMesh(const std::string& path, const ReadMesh& om, const OpenMesh::IO::Options& opt,
               LoadReport report) {
  const size_t n = om.n_vertices();
  std::vector<glm::vec3> points(n);
  for (auto v : om.vertices()) points[size_t(v.idx())] = toGlm(om.point(v));
  const std::vector<uint32_t> weld = weldByPosition(points);

  // The reader's copies for non-manifold faces go back to the first file vertex at their
  // position (never a copy itself: a copy repeats a point that already exists).
  std::vector<uint32_t> source(n);
  for (auto v : om.vertices()) {
    const size_t i = size_t(v.idx());
    const bool copy = om.status(v).fixed_nonmanifold();
    report.duplicated_vertices += copy ? 1 : 0;
    source[i] = copy ? weld[i] : uint32_t(i);
  }
  report.loaded_vertices = int64_t(n) - report.duplicated_vertices;
  report.loaded_polygons = int64_t(om.n_faces());
  if (report.header_faces >= 0) {
    const int64_t refused = std::max<int64_t>(0, report.header_faces - report.truncated_faces - report.loaded_polygons);
    // OpenMesh's STL reader merges corners by position, so a face it refuses is one whose
    // corners coincide: degenerate. Elsewhere the reader refuses invalid or repeated indices.
    (report.format == "stl" ? report.dropped_degenerate : report.dropped_invalid) += refused;
  }

  if (report.header_vertices > report.loaded_vertices)
    badInput(path, truncatedVertices(report.header_vertices, report.loaded_vertices));
  if (report.loaded_polygons == 0) {
    if (report.header_faces > 0)
      badInput(path, "has no faces the reader could use: all " + std::to_string(report.header_faces) +
                         " in the file were refused or missing (invalid vertex index or truncated file)");
    badInput(path, "has no faces");
  }
  checkLoadedPositions(path, om);

  std::vector<glm::uvec3> candidates;
  candidates.reserve(om.n_faces() * 2);
  std::vector<TripleKey> keys;
  keys.reserve(om.n_faces() * 2);
  std::vector<uint32_t> corners;
  for (auto f : om.faces()) {
    corners.clear();
    for (auto v : om.fv_range(f)) corners.push_back(source[size_t(v.idx())]);
    for (size_t k = 1; k + 1 < corners.size(); ++k) {
      const glm::uvec3 t(corners[0], corners[k], corners[k + 1]);
      std::array<uint32_t, 3> w = {weld[t.x], weld[t.y], weld[t.z]};
      if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2] || isDegenerate(points[t.x], points[t.y], points[t.z])) {
        ++report.dropped_degenerate;
        continue;
      }
      std::sort(w.begin(), w.end());  // the same three points in any order or orientation
      keys.push_back(makeTripleKey(w[0], w[1], w[2], uint32_t(candidates.size())));
      candidates.push_back(t);
    }
  }
  std::vector<uint32_t> firstSame(candidates.size());
  firstOfEqualTriples(keys, firstSame);
  keys = {};
  std::vector<glm::uvec3> triangles;
  triangles.reserve(candidates.size());
  for (size_t k = 0; k < candidates.size(); ++k) {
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
  Mesh mesh;
  std::vector<uint32_t> kept;
  for (size_t i = 0; i < n; ++i) {
    if (remap[i] == UINT32_MAX) continue;
    remap[i] = uint32_t(kept.size());
    kept.push_back(uint32_t(i));
  }
  report.unreferenced_vertices = report.loaded_vertices - int64_t(kept.size());
  for (glm::uvec3& t : triangles) t = glm::uvec3(remap[t.x], remap[t.y], remap[t.z]);
  mesh.triangles = std::move(triangles);
  mesh.positions.reserve(kept.size());
  for (uint32_t i : kept) mesh.positions.push_back(points[i]);
  // The weld of the kept vertices: the first kept vertex of each position.
  std::vector<uint32_t> keptWeld(kept.size());
  {
    std::vector<uint32_t> firstKept(n, UINT32_MAX);
    for (size_t k = 0; k < kept.size(); ++k) {
      uint32_t& f = firstKept[weld[kept[k]]];
      if (f == UINT32_MAX) f = uint32_t(k);
      keptWeld[k] = f;
    }
  }

  // STL has no vertex attributes, whatever the reader leaves in the options.
  const bool colorsInFile = report.format != "stl" && opt.check(OpenMesh::IO::Options::VertexColor);
  const bool normalsInFile = report.format != "stl" && opt.check(OpenMesh::IO::Options::VertexNormal);
  mesh.colors.assign(kept.size(), glm::vec3(1.0f));
  if (colorsInFile) {
    for (size_t k = 0; k < kept.size(); ++k)
      mesh.colors[k] = glm::clamp(toGlm(om.color(OpenMesh::VertexHandle(int(kept[k])))), 0.0f, 1.0f);
    report.file_colors = true;
  }
  angleWeightedNormals(mesh, keptWeld);
  if (normalsInFile) {
    for (size_t k = 0; k < kept.size(); ++k) {
      const glm::vec3 fileNormal = toGlm(om.normal(OpenMesh::VertexHandle(int(kept[k]))));
      const float len = glm::length(fileNormal);
      if (std::isfinite(len) && len > kMinFileNormalLength) {
        mesh.normals[k] = fileNormal / len;
        report.file_normals = true;
      }
    }
  }
  computeBounds(mesh);
  const EdgeCounts edges = edgeCounts(mesh, keptWeld);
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
    OpenMesh::VertexHandle v[3] = {OpenMesh::VertexHandle(int(t.x)), OpenMesh::VertexHandle(int(t.y)),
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
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory)
    badInput(path, "cannot be accessed (" + ec.message() + ")");
  if (!fs::exists(st)) badInput(path, "does not exist");
  if (fs::is_directory(st)) badInput(path, "is a directory, not a mesh file (cannot be read as one)");
  const std::string ext = lowerExtension(path);
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) badInput(path, std::string("cannot be opened (") + std::strerror(errno) + ")");
  }
  if (!isKnownFormat(ext))
    badInput(path, (ext.empty() ? std::string("has no extension") : "has unknown format '." + ext + "'") +
                       "; expected .ply, .off, .obj or .stl");

  FileScan scan = [&] {  // the file's bytes are freed before OpenMesh reads it again
    const std::string data = readWholeFile(path);
    if (data.empty()) badInput(path, "is empty (0 bytes)");
    return ext == "off"   ? scanOff(path, data)
           : ext == "ply" ? scanPly(path, data)
           : ext == "stl" ? scanStl(path, data)
                          : scanObj(path, data);
  }();

  LoadReport report;
  report.path = path;
  report.format = ext;
  report.header_vertices = scan.header_vertices;
  report.header_faces = scan.header_faces;
  report.truncated_faces = scan.truncated_faces;

  ReadMesh om;
  om.request_vertex_colors();
  om.request_vertex_normals();
  om.request_vertex_status();  // the importer marks the vertices it copies for non-manifold faces
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::VertexColor | OpenMesh::IO::Options::VertexNormal;
  std::optional<TemporaryCopy> copy;
  if (!scan.replacement.empty()) copy.emplace(ext, scan.replacement);
  scan.replacement.clear();
  {
    std::lock_guard<std::mutex> lock(openMeshMutex());
    OpenMeshLogCapture log;
    if (!OpenMesh::IO::read_mesh(om, copy ? copy->path() : path, opt)) {
      const std::string why = log.firstLine();
      badInput(path, "OpenMesh could not read it as " + ext + (why.empty() ? "" : " (" + why + ")"));
    }
  }
  copy.reset();
  return buildMesh(path, om, opt, std::move(report));
}

void saveMesh(const Mesh& mesh, const std::string& path) {
  const std::string ext = lowerExtension(path);
  if (!isKnownFormat(ext))
    outputError(path, (ext.empty() ? std::string("has no extension") : "has unknown format '." + ext + "'") +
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
    if (i < mesh.normals.size()) om.set_normal(v, WriteMesh::Normal(mesh.normals[i].x, mesh.normals[i].y, mesh.normals[i].z));
    const glm::vec3 c = i < mesh.colors.size() ? glm::clamp(mesh.colors[i], 0.0f, 1.0f) : glm::vec3(1.0f);
    const glm::vec3 c8 = glm::round(c * 255.0f);
    om.set_color(v, WriteMesh::Color(uint8_t(c8.r), uint8_t(c8.g), uint8_t(c8.b)));
  }
  std::unique_lock<std::mutex> lock(openMeshMutex());
  std::optional<OpenMeshLogCapture> log(std::in_place);  // add_face logs each "complex edge"
  for (const glm::uvec3& t : mesh.triangles) {
    OpenMesh::VertexHandle v[3] = {OpenMesh::VertexHandle(int(t.x)), OpenMesh::VertexHandle(int(t.y)),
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
    for (auto v : shade.vertices()) out.colors.push_back(glm::clamp(toGlm(shade.point(v)), 0.0f, 1.0f));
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

void computeAngleWeightedNormals(Mesh& mesh) { angleWeightedNormals(mesh, weldByPosition(mesh.positions)); }

std::vector<uint32_t> weldByPosition(const std::vector<glm::vec3>& positions) {
  std::vector<TripleKey> keys(positions.size());
  for (size_t i = 0; i < positions.size(); ++i) {
    const glm::vec3& p = positions[i];
    keys[i] = makeTripleKey(canonicalBits(p.x), canonicalBits(p.y), canonicalBits(p.z), uint32_t(i));
  }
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
  std::transform(format.begin(), format.end(), format.begin(), [](unsigned char c) { return char(std::toupper(c)); });
  s << r.path << " (" << format << "): " << r.loaded_vertices << " vertices, " << r.loaded_polygons
    << " polygons -> " << r.vertices << " vertices, " << r.triangles << " triangles; normals "
    << (r.file_normals ? "from the file" : "computed (angle-weighted)") << ", "
    << (r.file_colors ? "colors from the file" : "no colors (white)");
  auto warn = [&](int64_t count, const std::string& what) {
    if (count > 0) s << "\n  warning: " << count << " " << what;
  };
  warn(r.truncated_faces, "faces missing: the file is truncated (its header counts " +
                              std::to_string(r.header_faces) + ")");
  warn(r.dropped_invalid, "faces dropped: the reader refused them (invalid or repeated vertex index)");
  warn(r.dropped_degenerate, "degenerate triangles dropped (zero area or a repeated vertex)");
  warn(r.dropped_duplicate, "duplicate triangles dropped (same three points as an earlier one)");
  warn(r.duplicated_vertices, "vertices the reader duplicated for non-manifold faces (mapped back)");
  warn(r.unreferenced_vertices, "vertices no triangle uses (left out)");
  warn(r.boundary_edges, "boundary edges: the mesh is open");
  warn(r.inconsistent_edges, "edges with inconsistent orientation (neighbours wound oppositely)");
  warn(r.nonmanifold_edges, "non-manifold edges (shared by more than two triangles)");
  return s.str();
}

}  // namespace cr
