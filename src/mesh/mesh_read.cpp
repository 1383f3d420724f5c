// SPDX-License-Identifier: MIT
// Reading mesh files into a PolygonSoup (mesh_read.h).
//
// Every header count is checked against the file's size before anything is reserved for it, and
// every record against what the header promises: a file cut short in its faces is reported as
// truncated (the faces it holds are kept), one cut short in its vertices is refused.
//
// Text OFF and PLY are read here. A text body is cut into chunks at line ends; a first parallel
// pass counts each chunk's lines and records (so that each record's index, and so whether it is a
// vertex or a face, and its line number are known), a second parses the chunks in parallel, the
// vertices into their place, the faces into each chunk's own list, joined in file order. The first
// error in file order is the one reported. Binary PLY, binary OFF and OBJ are read in one pass.
// STL is read by OpenMesh after a scan that checks its numbers and counts.
#include <cuberelief/mesh/mesh_read.h>

// OpenMesh's VectorT leaves its components uninitialized by design, and GCC 12 warns where its
// property vectors copy a default-constructed one (Property.hh:120); the warning is about
// OpenMesh, not this file, and would break -Werror builds.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>
#include <optional>
#include <string_view>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <tbb/parallel_for.h>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/format.h>
#include "openmesh_support.h"

namespace cr {

namespace fs = std::filesystem;

namespace {

// Float colors keep what a file writes as floats; the importer scales 8-bit colors to [0,1] when
// it casts them.
struct ReadTraits : OpenMesh::DefaultTraits {
  using Color = OpenMesh::Vec3f;
};
using ReadMesh = OpenMesh::PolyMesh_ArrayKernelT<ReadTraits>;

// Least bytes one record can take in a text file, for the header-count check: "0 0 0\n" for a
// vertex (three one-digit numbers and their separators), "3 0 1 2\n" for a triangle. A header
// that claims more records than the file could hold at this density is refused before anything
// is reserved for it.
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
// Polygon corners are checked for repeats pairwise up to this many, by sorting beyond.
constexpr size_t kPairwiseRepeatCheck = 16;
// Text bodies are parsed in chunks of about this many bytes (enough to keep every core busy
// and balanced, few enough that the per-chunk lists cost nothing), at most kMaxTextChunks.
constexpr size_t kTextChunkBytes = size_t(1) << 20;
constexpr size_t kMaxTextChunks = 256;
// Indices are 32-bit in the Mesh and in Embree.
constexpr int64_t kMaxIndexCount = int64_t(std::numeric_limits<uint32_t>::max());

[[noreturn]] void badInput(const std::string& path, const std::string& cause) {
  throw Error(ExitCode::BadInput, path + ": " + cause);
}

bool isKnownFormat(const std::string& ext) {
  return ext == "ply" || ext == "off" || ext == "obj" || ext == "stl";
}

// Double, so a product of an absurd count and a record size cannot overflow.
// ---------------------------------------------------------------------------------------------
// Text

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && isSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && isSpace(s.back())) s.remove_suffix(1);
  return s;
}

// An OFF line's record: the line without its comment, trimmed.
std::string_view offRecord(std::string_view line) {
  const size_t hash = line.find('#');
  return trim(hash == std::string_view::npos ? line : line.substr(0, hash));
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

bool equalsNoCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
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

std::string facePlace(int64_t face, int64_t line) {
  std::string s = "face " + std::to_string(face);
  if (line > 0) s += " (line " + std::to_string(line) + ")";
  return s;
}

// The single rule for coordinates, for text and binary files alike.
void checkCoordinate(const std::string& path, double v, std::string_view text,
                     const std::string& place) {
  if (!std::isfinite(v))
    badInput(path, place + " has coordinate '" + std::string(text) + "', which is NaN or infinite");
  if (std::abs(v) > double(kMaxCoordinate))
    badInput(path, place + " has coordinate " + std::string(text) +
                       ", beyond the limit of 1e18 in magnitude (Embree drops such vertices)");
}

void checkBinaryCoordinate(const std::string& path, double v, const std::string& place) {
  if (std::isfinite(v) && std::abs(v) <= double(kMaxCoordinate)) return;
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  checkCoordinate(path, v, text, place);
}

// A coordinate written as text, parsed to the float nearest to it and checked.
float textCoordinate(const std::string& path, std::string_view tok, int64_t vertex, int64_t line) {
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
double textValue(const std::string& path, std::string_view tok, const char* what, int64_t vertex,
                 int64_t line) {
  double v = 0.0;
  if (!parseNumber(tok, v))
    badInput(path, vertexPlace(vertex, line) + " has " + what + " '" + std::string(tok) +
                       "', which is not a number");
  return v;
}

// A color component into [0,1]: 8-bit integers are scaled by 1/255, floats taken as they are;
// either is clamped, and `clamped` says so.
float colorComponent(double v, bool eightBit, bool& clamped) {
  const double unit = eightBit ? v / 255.0 : v;
  const double c = std::isnan(unit) ? 0.0 : std::clamp(unit, 0.0, 1.0);
  clamped = clamped || c != unit;
  return float(c);
}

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
                       const std::vector<HeaderCount>& counts) {
  for (const HeaderCount& c : counts) {
    if (c.count <= 0 || c.minBytes <= 0) continue;
    if (c.count <= (available + kMissingLastNewline) / c.minBytes) continue;
    badInput(path,
             "header says " + std::to_string(c.count) + " " + c.what + ", which need at least " +
                 formatBytes(double(c.count) * double(c.minBytes)) + ", but the file holds only " +
                 formatBytes(double(available)) + " (corrupt header or truncated file)");
  }
}

void checkIndexRange(const std::string& path, int64_t count, const char* what) {
  if (count > kMaxIndexCount)
    badInput(path, "holds " + std::to_string(count) + " " + what +
                       ", more than the 4294967295 that 32-bit indices address");
}

std::string truncatedVertices(int64_t header, int64_t held) {
  return "is truncated: the header says " + std::to_string(header) + " vertices, the file holds " +
         std::to_string(held);
}

// A file's bytes, mapped where the file is a regular one (a read into fresh memory costs a page
// fault per 4 KiB, a quarter of a second for a 74 MB mesh here; a populated read-only mapping of
// the page cache a tenth of that), read otherwise.
class FileBytes {
 public:
  explicit FileBytes(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) badInput(path, std::string("cannot be opened (") + std::strerror(errno) + ")");
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      void* p = ::mmap(nullptr, size_t(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (p != MAP_FAILED) {
        map_ = p;
        bytes_ = std::string_view(static_cast<const char*>(p), size_t(st.st_size));
        ::close(fd);
        return;
      }
    }
    // Not mappable (a pipe, an empty file): read to the end.
    char buf[1 << 16];
    for (;;) {
      const ssize_t got = ::read(fd, buf, sizeof buf);
      if (got == 0) break;
      if (got < 0) {
        if (errno == EINTR) continue;
        const int err = errno;
        ::close(fd);
        badInput(path, std::string("cannot be read (") + std::strerror(err) + ")");
      }
      copy_.append(buf, size_t(got));
    }
    ::close(fd);
    bytes_ = copy_;
  }
  ~FileBytes() {
    if (map_) ::munmap(map_, bytes_.size());
  }
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  std::string_view bytes() const { return bytes_; }

 private:
  void* map_ = nullptr;
  std::string copy_;
  std::string_view bytes_;
};

// ---------------------------------------------------------------------------------------------
// Polygons, as every reader adds them

// Whether a polygon's corners make a face: at least three, each an index of a vertex, none twice
// (OpenMesh's importer refuses the others, and so do we).
bool acceptablePolygon(const int64_t* index, size_t n, int64_t vertexCount,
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
void joinFaces(const std::string& path, std::vector<FaceList>& parts, PolygonSoup& soup) {
  size_t polygons = 0, corners = 0;
  for (const FaceList& p : parts) {
    polygons += p.sizes.size();
    corners += p.corners.size();
    soup.report.dropped_invalid += p.refused;
    soup.report.clamped_colors += p.clampedColors;
  }
  checkIndexRange(path, int64_t(corners), "polygon corners");
  soup.starts.assign(1, 0);
  soup.starts.reserve(polygons + 1);
  soup.corners.reserve(corners);
  for (FaceList& p : parts) {
    for (uint32_t n : p.sizes) soup.starts.push_back(soup.starts.back() + n);
    soup.corners.insert(soup.corners.end(), p.corners.begin(), p.corners.end());
    p = FaceList();
  }
  soup.report.loaded_polygons = int64_t(soup.polygonCount());
}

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
// OFF: "[ST][C][N]OFF [BINARY]", counts "nV nF nE" (on the header's line or the next), one vertex
// per line ("x y z [nx ny nz] [color] [s t]"), one face per line ("n i1 .. in [color]"), '#'
// comments anywhere.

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

// ---------------------------------------------------------------------------------------------
// PLY: a header of elements and their properties, then the elements in order, as text (one
// record a line) or binary. Read: the vertex element's x, y, z, nx, ny, nz, red, green, blue
// (8-bit integers or floats; "diffuse_red" and so on as well) and the face element's
// vertex_indices (or vertex_index) list; other properties and elements are skipped.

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

// A binary PLY value at p.
double plyValue(const char* p, PlyType t, bool bigEndian) {
  unsigned char b[8];
  const int n = plyBytes(t);
  for (int k = 0; k < n; ++k) b[k] = static_cast<unsigned char>(p[bigEndian ? n - 1 - k : k]);
  switch (t) {
    case PlyType::Int8: {
      int8_t v;
      std::memcpy(&v, b, 1);
      return v;
    }
    case PlyType::UInt8: return b[0];
    case PlyType::Int16: {
      int16_t v;
      std::memcpy(&v, b, 2);
      return v;
    }
    case PlyType::UInt16: {
      uint16_t v;
      std::memcpy(&v, b, 2);
      return v;
    }
    case PlyType::Int32: {
      int32_t v;
      std::memcpy(&v, b, 4);
      return v;
    }
    case PlyType::UInt32: {
      uint32_t v;
      std::memcpy(&v, b, 4);
      return v;
    }
    case PlyType::Float32: {
      float v;
      std::memcpy(&v, b, 4);
      return v;
    }
    case PlyType::Float64: {
      double v;
      std::memcpy(&v, b, 8);
      return v;
    }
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

// ---------------------------------------------------------------------------------------------
// What OpenMesh reads (STL), after our scan

struct FileScan {
  int64_t header_vertices = -1;
  int64_t header_faces = -1;
  int64_t truncated_faces = 0;
};

void checkTextCoordinates(const std::string& path, const std::vector<std::string_view>& tokens,
                          size_t first, int64_t vertex, int64_t line) {
  for (size_t k = first; k < first + 3; ++k) textCoordinate(path, tokens[k], vertex, line);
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

// ---------------------------------------------------------------------------------------------
// OBJ: "v x y z [r g b]", "vn x y z", "vt ...", "f c1 c2 c3 ..." with each corner "v", "v/vt",
// "v//vn" or "v/vt/vn" (1-based, or negative: counted back from the line); everything else
// (groups, materials, smoothing, lines) is not read. Read here rather than by OpenMesh, whose
// reader asserts on a corner without a vertex index and writes a normal through an out-of-range
// vertex index (both found by the fuzz target: tests/fuzz/regressions/obj).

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

}  // namespace

// -----------------------------------------------------------------------------------------------

PolygonSoup readMeshFile(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory)
    badInput(path, "cannot be accessed (" + ec.message() + ")");
  if (!fs::exists(st)) badInput(path, "does not exist");
  if (fs::is_directory(st))
    badInput(path, "is a directory, not a mesh file (cannot be read as one)");
  const std::string ext = lowerExtension(path);
  if (::access(path.c_str(), R_OK) != 0)
    badInput(path, std::string("cannot be opened (") + std::strerror(errno) + ")");
  if (!isKnownFormat(ext))
    badInput(path,
             (ext.empty() ? std::string("has no extension") : "has unknown format '." + ext + "'") +
                 "; expected .ply, .off, .obj or .stl");

  PolygonSoup soup;
  std::optional<FileScan> scan;
  {  // the file's bytes are freed before OpenMesh reads it again
    const FileBytes file(path);
    const std::string_view data = file.bytes();
    if (data.empty()) badInput(path, "is empty (0 bytes)");
    if (ext == "off") {
      const OffHeader h = readOffHeader(path, data);
      soup = h.binary ? readOffBinary(path, data, h) : readOffText(path, data, h);
    } else if (ext == "ply") {
      const PlyHeader h = readPlyHeader(path, data);
      soup = h.binary ? readPlyBinary(path, data, h) : readPlyText(path, data, h);
    } else if (ext == "obj") {
      soup = readObjText(path, data);
    } else {
      scan = scanStl(path, data);
    }
  }
  if (scan) soup = readWithOpenMesh(path, ext, *scan);
  soup.report.path = path;
  soup.report.format = ext;
  return soup;
}

}  // namespace cr
