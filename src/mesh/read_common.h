// SPDX-License-Identifier: MIT
// What the mesh file readers share (read_off.cpp, read_ply.cpp, read_obj.cpp, read_stl.cpp, and
// mesh_read.cpp, which picks one): tokens and lines, the checks of numbers and header counts, the
// acceptance of polygons, and the two-pass parallel walk over a text body. Private to src/mesh/.
//
// Every header count is checked against the file's size before anything is reserved for it, and
// every record against what the header promises: a file cut short in its faces is reported as
// truncated (the faces it holds are kept), one cut short in its vertices is refused.
//
// A text body (OFF, PLY) is cut into chunks at line ends; a first parallel pass counts each
// chunk's lines and records (so that each record's index, and so whether it is a vertex or a
// face, and its line number are known), a second parses the chunks in parallel, the vertices
// into their place, the faces into each chunk's own list, joined in file order. The first error
// in file order is the one reported.
//
// What runs once per number or record is inline here, so that each reader's loops compile as
// they did when the readers were one file; what runs once per file or on an error is in
// read_common.cpp.
#pragma once
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <tbb/parallel_for.h>

#include <cuberelief/mesh/mesh_read.h>
#include <cuberelief/util/error.h>

namespace cr::meshread {

// A polygon has at least three corners; PLY face lists are sized for that in the bound.
constexpr int64_t kMinPolygonCorners = 3;
// Polygon corners are checked for repeats pairwise up to this many, by sorting beyond.
constexpr size_t kPairwiseRepeatCheck = 16;
// Text bodies are parsed in chunks of about this many bytes (enough to keep every core busy
// and balanced, few enough that the per-chunk lists cost nothing), at most kMaxTextChunks.
constexpr size_t kTextChunkBytes = size_t(1) << 20;
constexpr size_t kMaxTextChunks = 256;
// Indices are 32-bit in the Mesh and in Embree.
constexpr int64_t kMaxIndexCount = int64_t(std::numeric_limits<uint32_t>::max());

[[noreturn]] inline void badInput(const std::string& path, const std::string& cause) {
  throw Error(ExitCode::BadInput, path + ": " + cause);
}

// ---------------------------------------------------------------------------------------------
// Text

inline bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && isSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && isSpace(s.back())) s.remove_suffix(1);
  return s;
}

inline void splitTokens(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && isSpace(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !isSpace(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
}

// The whitespace-separated tokens of one record, one at a time.
class Tokens {
 public:
  explicit Tokens(std::string_view s) : s_(s) {}
  bool next(std::string_view& tok) {
    while (i_ < s_.size() && isSpace(s_[i_])) ++i_;
    if (i_ >= s_.size()) return false;
    const size_t start = i_;
    while (i_ < s_.size() && !isSpace(s_[i_])) ++i_;
    tok = s_.substr(start, i_ - start);
    return true;
  }
  size_t countRest() const {
    Tokens t = *this;
    size_t n = 0;
    for (std::string_view tok; t.next(tok);) ++n;
    return n;
  }

 private:
  std::string_view s_;
  size_t i_ = 0;
};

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

inline bool parseInt(std::string_view tok, int64_t& v) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  const auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  return ec == std::errc() && end == tok.data() + tok.size();
}

// Parses a whole token as a number, the way a C library would: "nan" and "inf" are numbers
// (so they can be refused by name), overflow gives infinity and underflow zero.
inline bool parseNumber(std::string_view tok, double& v) {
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

// "vertex 4 (line 9)", "face 2 (line 17)": where a record is, for messages (no line where
// `line` is 0, as in binary files).
std::string vertexPlace(int64_t vertex, int64_t line);
std::string facePlace(int64_t face, int64_t line);

// The single rule for coordinates, for text and binary files alike.
void checkCoordinate(const std::string& path, double v, std::string_view text,
                     const std::string& place);

inline void checkBinaryCoordinate(const std::string& path, double v, const std::string& place) {
  if (std::isfinite(v) && std::abs(v) <= double(kMaxCoordinate)) return;
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  checkCoordinate(path, v, text, place);
}

// A coordinate written as text, parsed to the float nearest to it and checked.
inline float textCoordinate(const std::string& path, std::string_view tok, int64_t vertex,
                            int64_t line) {
  float f = 0.0f;
  std::string_view t = tok;
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), f);
  if (ec == std::errc() && end == t.data() + t.size() && std::isfinite(f) &&
      std::abs(f) <= kMaxCoordinate)
    return f;
  // Not a number, NaN, infinite, out of float's range or beyond the limit: say which.
  double v = 0.0;
  if (!parseNumber(tok, v))
    badInput(path, vertexPlace(vertex, line) + " has coordinate '" + std::string(tok) +
                       "', which is not a number");
  checkCoordinate(path, v, tok, vertexPlace(vertex, line));
  return float(v);  // a float underflow: 0 or subnormal
}

// Another number of a vertex (a normal or a color component), where any number will do.
inline double textValue(const std::string& path, std::string_view tok, const char* what,
                        int64_t vertex, int64_t line) {
  double v = 0.0;
  if (!parseNumber(tok, v))
    badInput(path, vertexPlace(vertex, line) + " has " + what + " '" + std::string(tok) +
                       "', which is not a number");
  return v;
}

// A color component into [0,1]: 8-bit integers are scaled by 1/255, floats taken as they are;
// either is clamped, and `clamped` says so.
inline float colorComponent(double v, bool eightBit, bool& clamped) {
  const double unit = eightBit ? v / 255.0 : v;
  const double c = std::isnan(unit) ? 0.0 : std::clamp(unit, 0.0, 1.0);
  clamped = clamped || c != unit;
  return float(c);
}

// ---------------------------------------------------------------------------------------------
// Header counts

// A count in a header, the least bytes one of its records takes, and what it counts.
struct HeaderCount {
  int64_t count;
  int64_t minBytes;
  std::string what;  // "vertices", "face records", ...
};

// Refuses a header count that claims more records than the whole file could hold at the least
// bytes per record: a corrupt header, which a reader would reserve memory for. Each count is
// checked on its own, so a file cut short in its faces still passes here and is reported as
// truncated by the record walk that follows.
void checkHeaderCounts(const std::string& path, int64_t available,
                       const std::vector<HeaderCount>& counts);

// Refuses more than 32-bit indices address.
void checkIndexRange(const std::string& path, int64_t count, const char* what);

// "is truncated: the header says H vertices, the file holds N".
std::string truncatedVertices(int64_t header, int64_t held);

// ---------------------------------------------------------------------------------------------
// Polygons, as every reader adds them

// Whether a polygon's corners make a face: at least three, each an index of a vertex, none twice
// (OpenMesh's importer refuses the others, and so do we).
inline bool acceptablePolygon(const int64_t* index, size_t n, int64_t vertexCount,
                              std::vector<int64_t>& scratch) {
  if (n < size_t(kMinPolygonCorners)) return false;
  for (size_t k = 0; k < n; ++k)
    if (index[k] < 0 || index[k] >= vertexCount) return false;
  if (n <= kPairwiseRepeatCheck) {
    for (size_t a = 0; a < n; ++a)
      for (size_t b = a + 1; b < n; ++b)
        if (index[a] == index[b]) return false;
    return true;
  }
  scratch.assign(index, index + n);
  std::sort(scratch.begin(), scratch.end());
  return std::adjacent_find(scratch.begin(), scratch.end()) == scratch.end();
}

// The faces one part of a file holds, in file order.
struct FaceList {
  std::vector<uint32_t> sizes;    // corners of each accepted polygon
  std::vector<uint32_t> corners;  // their indices
  int64_t records = 0;            // whole face records read
  int64_t refused = 0;            // of which not acceptable
  int64_t clampedColors = 0;      // vertices (in this part) whose color was clamped
  std::vector<int64_t> index;     // one record's corners, reused
  std::vector<int64_t> scratch;

  void add(int64_t vertexCount) {
    ++records;
    if (!acceptablePolygon(index.data(), index.size(), vertexCount, scratch)) {
      ++refused;
      return;
    }
    sizes.push_back(uint32_t(index.size()));
    for (int64_t i : index) corners.push_back(uint32_t(i));
  }
};

// Joins the parts' faces, in order, into the soup.
void joinFaces(const std::string& path, std::vector<FaceList>& parts, PolygonSoup& soup);

// ---------------------------------------------------------------------------------------------
// Text bodies in parallel

// A piece of a text body that starts at a line and ends after one, with the index of its first
// line and record (a line its format's `record` function leaves non-empty).
struct TextChunk {
  size_t begin = 0;
  size_t end = 0;
  int64_t firstLine = 0;
  int64_t firstRecord = 0;
  int64_t lines = 0;
  int64_t records = 0;
};

// A record, and where it is.
struct TextRecord {
  std::string_view text;
  int64_t index;  // among the body's records
  int64_t line;   // in the file, from 1
  bool lastLine;  // the file's last line: a record cut short there means a truncated file
};

// Runs body(k) for k in [0, n) in parallel; the exception of the smallest k that threw, if any,
// is rethrown (the first error in file order, whatever the threads' timing).
template <class Body>
void forEachChunk(size_t n, const Body& body) {
  std::vector<std::exception_ptr> errors(n);
  tbb::parallel_for(size_t(0), n, [&](size_t k) {
    try {
      body(k);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  });
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

// Calls visit(line, lineEnd) for each line of [begin, end); lineEnd is where the line's '\n' is
// (or end).
template <class Visit>
void forEachLine(std::string_view data, size_t begin, size_t end, const Visit& visit) {
  size_t pos = begin;
  while (pos < end) {
    const void* nl = std::memchr(data.data() + pos, '\n', end - pos);
    const size_t stop = nl ? size_t(static_cast<const char*>(nl) - data.data()) : end;
    visit(data.substr(pos, stop - pos), stop);
    pos = stop + 1;
  }
}

// The chunks of data[begin, end of data), counted: the first pass.
template <class RecordOf>
std::vector<TextChunk> textChunks(std::string_view data, size_t begin, int64_t firstLine,
                                  const RecordOf& recordOf) {
  const size_t bytes = data.size() - begin;
  const size_t n = std::clamp<size_t>(bytes / kTextChunkBytes, 1, kMaxTextChunks);
  std::vector<TextChunk> chunks;
  size_t at = begin;
  for (size_t k = 0; k < n && at < data.size(); ++k) {
    size_t stop = k + 1 == n ? data.size() : std::max(at, begin + bytes / n * (k + 1));
    if (stop < data.size()) {
      const void* nl = std::memchr(data.data() + stop, '\n', data.size() - stop);
      stop = nl ? size_t(static_cast<const char*>(nl) - data.data()) + 1 : data.size();
    }
    if (stop > at) chunks.push_back({at, stop, 0, 0, 0, 0});
    at = stop;
  }
  forEachChunk(chunks.size(), [&](size_t k) {
    TextChunk& c = chunks[k];
    forEachLine(data, c.begin, c.end, [&](std::string_view line, size_t) {
      ++c.lines;
      if (!recordOf(line).empty()) ++c.records;
    });
  });
  int64_t line = firstLine, record = 0;
  for (TextChunk& c : chunks) {
    c.firstLine = line;
    c.firstRecord = record;
    line += c.lines;
    record += c.records;
  }
  return chunks;
}

// The second pass over one chunk: visit(TextRecord) for each of its records, in order.
template <class RecordOf, class Visit>
void visitRecords(std::string_view data, const TextChunk& c, const RecordOf& recordOf,
                  const Visit& visit) {
  int64_t line = c.firstLine, record = c.firstRecord;
  forEachLine(data, c.begin, c.end, [&](std::string_view text, size_t lineEnd) {
    ++line;
    const std::string_view r = recordOf(text);
    if (r.empty()) return;
    visit(TextRecord{r, record++, line, lineEnd + 1 >= data.size()});
  });
}

// ---------------------------------------------------------------------------------------------
// The readers, each of a whole file's bytes (mesh_read.cpp maps them and picks one)

// Text OFF ("[ST][C][N]OFF") and binary OFF ("OFF BINARY"), read_off.cpp.
PolygonSoup readOff(const std::string& path, std::string_view data);
// PLY, text and binary in either byte order, read_ply.cpp.
PolygonSoup readPly(const std::string& path, std::string_view data);
// OBJ, read_obj.cpp.
PolygonSoup readObjText(const std::string& path, std::string_view data);

// STL, read_stl.cpp: scanStl checks the bytes and counts the faces, then readWithOpenMesh reads
// the file again through OpenMesh (after the bytes are freed) and reports with the scan's counts.
struct FileScan {
  int64_t header_vertices = -1;
  int64_t header_faces = -1;
  int64_t truncated_faces = 0;
};
FileScan scanStl(const std::string& path, std::string_view data);
PolygonSoup readWithOpenMesh(const std::string& path, const std::string& ext, const FileScan& scan);

}  // namespace cr::meshread
