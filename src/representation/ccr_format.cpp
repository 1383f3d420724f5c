// SPDX-License-Identifier: MIT
#include <cuberelief/representation/ccr_format.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <vector>

#include <cuberelief/cells/cells.h>
#include <cuberelief/util/checksum.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>

namespace cr {

namespace {

constexpr size_t kCcrMaxHeaderBytes =
    kCcrHeaderFixedBytes + 4 * size_t(kCcrMaxStringBytes) + kCcrMaxTrials * kCcrTrialRecordBytes;

// Appends fields in little-endian order, whatever the host's.
class ByteWriter {
 public:
  explicit ByteWriter(std::string& out) : out_(out) {}
  void u8(uint8_t v) { out_.push_back(char(v)); }
  void u16(uint16_t v) {
    for (int b = 0; b < 2; ++b) out_.push_back(char((v >> (8 * b)) & 0xffu));
  }
  void u32(uint32_t v) {
    for (int b = 0; b < 4; ++b) out_.push_back(char((v >> (8 * b)) & 0xffu));
  }
  void u64(uint64_t v) {
    for (int b = 0; b < 8; ++b) out_.push_back(char((v >> (8 * b)) & 0xffu));
  }
  void i32(int32_t v) { u32(std::bit_cast<uint32_t>(v)); }
  void f32(float v) { u32(std::bit_cast<uint32_t>(v)); }
  void vec3(const glm::vec3& v) {
    for (int k = 0; k < 3; ++k) f32(v[k]);
  }
  void str(const std::string& s) {
    u32(uint32_t(s.size()));
    out_ += s;
  }

 private:
  std::string& out_;
};

// Reads fields in little-endian order from a range whose size the caller has checked; running
// past the end is still caught (as a malformed header) rather than trusted.
class ByteReader {
 public:
  ByteReader(std::string_view bytes, size_t pos, const std::string& name)
      : bytes_(bytes), pos_(pos), name_(name) {}
  size_t pos() const { return pos_; }
  uint8_t u8() { return uint8_t(take(1)[0]); }
  uint16_t u16() { return uint16_t(le(take(2), 2)); }
  uint32_t u32() { return uint32_t(le(take(4), 4)); }
  uint64_t u64() { return le(take(8), 8); }
  int32_t i32() { return std::bit_cast<int32_t>(u32()); }
  float f32() { return std::bit_cast<float>(u32()); }
  glm::vec3 vec3() {
    glm::vec3 v;
    for (int k = 0; k < 3; ++k) v[k] = f32();
    return v;
  }
  std::string str(const char* what) {
    const uint32_t n = u32();
    if (n > kCcrMaxStringBytes)
      throw Error(ExitCode::BadInput, name_ + ": implausible " + what + " length " +
                                          std::to_string(n) + " bytes (limit " +
                                          std::to_string(kCcrMaxStringBytes) +
                                          "): the file is corrupt");
    const char* p = take(n);
    return std::string(p, n);
  }

 private:
  const char* take(size_t n) {
    if (n > bytes_.size() - pos_)
      throw Error(ExitCode::BadInput,
                  name_ + ": malformed header: a field runs past the header's end at byte " +
                      std::to_string(bytes_.size()) + ": the file is corrupt");
    const char* p = bytes_.data() + pos_;
    pos_ += n;
    return p;
  }
  static uint64_t le(const char* p, int n) {
    uint64_t v = 0;
    for (int b = 0; b < n; ++b) v |= uint64_t(static_cast<unsigned char>(p[b])) << (8 * b);
    return v;
  }
  std::string_view bytes_;
  size_t pos_;
  const std::string& name_;
};

uint32_t readU32At(std::string_view bytes, size_t offset) {
  uint32_t v = 0;
  for (int b = 0; b < 4; ++b)
    v |= uint32_t(static_cast<unsigned char>(bytes[offset + size_t(b)])) << (8 * b);
  return v;
}

std::string hex32(uint32_t v) {
  char text[11];
  std::snprintf(text, sizeof text, "0x%08x", v);
  return text;
}

// The counts that fix every size in the file. 64-bit arithmetic cannot overflow with the limits
// checked first: at most 2^32 layers of 4096^2 texels of 10 bytes is under 2^60.
struct Counts {
  uint32_t grid_n, texture_size, cells, layers, black, extra;
  bool color_maps;
  uint64_t texels() const { return uint64_t(layers) * texture_size * texture_size; }
  uint64_t storedTexels() const {
    return uint64_t(layers + uint64_t(extra)) * texture_size * texture_size;
  }
  uint64_t payloadBytes() const {
    return uint64_t(cells) * kCcrCellRecordBytes + uint64_t(black) * kCcrBlackCellBytes +
           uint64_t(layers) * kCcrFaceLayersBytes + storedTexels() * kCcrCrossingTexelBytes +
           statusWordCount(texels()) * kCcrStatusWordBytes +
           (color_maps ? texels() * kCcrColorTexelBytes : 0);
  }
  std::string describe() const {
    const std::string t = std::to_string(texture_size);
    return std::to_string(cells) + " G cells, " + std::to_string(black) + " B cells, " +
           std::to_string(layers) + " layers and " + std::to_string(extra) +
           " extra crossing layers of " + t + "x" + t + " texels" +
           (color_maps ? " with color maps" : "");
  }
};

// A count beyond the format's limits: checked before the file size, so a corrupt count is named as
// such and never becomes an allocation.
std::string implausibleCount(const Counts& c) {
  if (c.grid_n == 0 || c.grid_n > uint32_t(kMaxGridSize))
    return "grid size N = " + std::to_string(c.grid_n) + " (valid: 1.." +
           std::to_string(kMaxGridSize) + ")";
  if (c.texture_size == 0 || c.texture_size > kCcrMaxTextureSize)
    return "texture size T = " + std::to_string(c.texture_size) + " (valid: 1.." +
           std::to_string(kCcrMaxTextureSize) + ")";
  const uint64_t n = c.grid_n;
  if (c.cells > n * n * n)
    return std::to_string(c.cells) + " G cells in a grid of N^3 = " + std::to_string(n * n * n);
  if (uint64_t(c.black) > n * n * n - c.cells)
    return std::to_string(c.black) + " B cells beside " + std::to_string(c.cells) +
           " G cells in a grid of N^3 = " + std::to_string(n * n * n);
  // Every G cell has at most six domain faces, one layer each (representation.h).
  if (uint64_t(c.layers) > uint64_t(c.cells) * 6)
    return std::to_string(c.layers) + " layers for " + std::to_string(c.cells) +
           " G cells (at most 6 each)";
  if (uint64_t(c.extra) > uint64_t(c.layers) * (kMaxCrossingLayers - 1))
    return std::to_string(c.extra) + " extra crossing layers for " + std::to_string(c.layers) +
           " faces (at most " + std::to_string(kMaxCrossingLayers - 1) + " each)";
  return "";
}

void writeError(ByteWriter& w, const MeasuredError& e) {
  w.u64(e.rays);
  w.u64(e.hit_rays);
  w.u64(e.relief_only);
  w.u64(e.reference_only);
  w.f32(e.p50);
  w.f32(e.p90);
  w.f32(e.p99);
  w.f32(e.max);
}

MeasuredError readError(ByteReader& r) {
  MeasuredError e;
  e.rays = r.u64();
  e.hit_rays = r.u64();
  e.relief_only = r.u64();
  e.reference_only = r.u64();
  e.p50 = r.f32();
  e.p90 = r.f32();
  e.p99 = r.f32();
  e.max = r.f32();
  return e;
}

void writeTrial(ByteWriter& w, const GridTrialRecord& t) {
  w.i32(t.n);
  w.u32(uint32_t(t.surface));
  w.i32(t.rules_tried);
  w.u32(t.grey_cells);
  w.u32(t.interior_grey_cells);
  w.u32(t.domain_faces);
  w.u64(t.map_bytes);
  w.u64(t.truncated_lines);
  w.f32(t.overlap_ratio);
  writeError(w, t.error);
  w.u32(t.has_other_rule ? 1u : 0u);
  writeError(w, t.other_rule_error);
}

GridTrialRecord readTrial(ByteReader& r) {
  GridTrialRecord t;
  t.n = r.i32();
  t.surface = SurfaceRule(r.u32());
  t.rules_tried = r.i32();
  t.grey_cells = r.u32();
  t.interior_grey_cells = r.u32();
  t.domain_faces = r.u32();
  t.map_bytes = r.u64();
  t.truncated_lines = r.u64();
  t.overlap_ratio = r.f32();
  t.error = readError(r);
  const uint32_t other = r.u32();
  t.has_other_rule = other != 0;
  t.other_rule_error = readError(r);
  return t;
}

}  // namespace

std::string encodeRepresentation(const Representation& rep) {
  const std::string problem = findRepresentationProblem(rep);
  if (!problem.empty())
    throw std::invalid_argument("encodeRepresentation: inconsistent representation: " + problem);

  std::string out;
  const size_t header_body = kCcrHeaderFixedBytes + rep.options.cop.size() +
                             rep.source_name.size() + rep.grid_reason.size() +
                             rep.surface_reason.size() +
                             rep.grid_trials.size() * kCcrTrialRecordBytes;
  out.reserve(kCcrPrefixBytes + header_body + 2 * kCcrChecksumBytes +
              rep.cells.size() * kCcrCellRecordBytes + rep.black_cells.size() * kCcrBlackCellBytes +
              rep.face_layers.size() * kCcrFaceLayersBytes +
              rep.distance.size() * kCcrCrossingTexelBytes +
              rep.status.size() * kCcrStatusWordBytes + rep.color.size() * kCcrColorTexelBytes);
  ByteWriter w(out);
  for (unsigned char b : kCcrMagic) w.u8(b);
  w.u32(kCcrVersion);
  w.u32(uint32_t(header_body));
  w.vec3(rep.grid_lo);
  w.f32(rep.cell_size);
  w.u32(uint32_t(rep.grid_n));
  w.u32(uint32_t(rep.texture_size));
  w.u32(uint32_t(rep.cells.size()));
  w.u32(rep.layer_count);
  w.u32(uint32_t(rep.black_cells.size()));
  w.i32(rep.options.grid);
  w.i32(rep.options.texture_size);
  w.i32(rep.options.max_grid);
  w.f32(rep.options.error_p99);
  w.u64(rep.stats.source_faces);
  w.u64(rep.stats.crossings);
  w.u64(rep.stats.hidden_crossings);
  w.u64(rep.source_hash);
  w.u32(rep.extra_layers);
  w.i32(rep.options.max_layers);
  w.u64(rep.stats.crossings_beyond_layers);
  w.u64(rep.stats.orientation_breaks);
  w.u32(uint32_t(rep.surface));
  w.f32(rep.options.error_disagreement);
  w.vec3(rep.source_bounds.lo);
  w.vec3(rep.source_bounds.hi);
  w.u64(rep.stats.source_vertices);
  w.u32(rep.hasColorMaps() ? 1u : 0u);
  w.u32(rep.uniform_color);
  for (uint64_t count : rep.stats.status_rules) w.u64(count);
  w.u32(uint32_t(rep.grid_trials.size()));
  w.str(rep.options.cop);
  w.str(rep.source_name);
  w.str(rep.grid_reason);
  w.str(rep.surface_reason);
  for (const GridTrialRecord& t : rep.grid_trials) writeTrial(w, t);
  w.u32(crc32(out));

  const size_t payload = out.size();
  for (const GreyCellRecord& c : rep.cells) {
    w.u32(c.cell);
    w.u8(c.external_faces);
    w.u8(c.base_case);
    w.u8(c.rotation);
    w.u8(uint8_t(c.projection.kind));
    w.u32(c.projection.domainMask);
    w.vec3(c.projection.origin);
    w.vec3(c.projection.axis);
    w.u32(c.first_layer);
    w.u32(c.crossings);
    w.u32(c.hidden_crossings);
  }
  for (uint32_t b : rep.black_cells) w.u32(b);
  for (uint32_t f : rep.face_layers) w.u32(f);
  for (uint16_t d : rep.distance) w.u16(d);
  for (uint16_t v : rep.normal) w.u16(v);
  for (uint32_t v : rep.status) w.u32(v);
  for (uint32_t v : rep.color) w.u32(v);
  w.u32(crc32(std::string_view(out).substr(payload)));
  return out;
}

namespace {

Error corrupt(const std::string& name, const std::string& cause) {
  return Error(ExitCode::BadInput, name + ": " + cause);
}

// The prefix (magic, version, header size) and the header's checksum; returns where the header
// ends (its checksum follows).
size_t checkPrefix(std::string_view bytes, const std::string& name) {
  const size_t size = bytes.size();
  // Magic first, over as much of it as there is, so a short file of another kind is named as such.
  const size_t magic_seen = std::min(size, sizeof kCcrMagic);
  if (magic_seen > 0 && std::memcmp(bytes.data(), kCcrMagic, magic_seen) != 0)
    throw corrupt(name, "not a cuberelief representation (.ccr): wrong magic number");
  if (size < kCcrPrefixBytes)
    throw corrupt(name, "truncated: " + std::to_string(size) + " bytes, shorter than the " +
                            std::to_string(kCcrPrefixBytes) + "-byte file prefix");
  const uint32_t version = readU32At(bytes, kCcrOffsetVersion);
  if (version > kCcrVersion)
    throw corrupt(name, "format version " + std::to_string(version) +
                            " is newer than this cuberelief reads (" + std::to_string(kCcrVersion) +
                            "); use a newer cuberelief");
  if (version < kCcrVersion) {
    const char* lacks =
        version == 1   ? ": version 1 has one crossing per texel and no face point status"
        : version == 2 ? ": version 2 does not record the surface rule (solid or two-sided)"
        : version == 3 ? ": version 3 does not record the source mesh's bounds or the error each "
                         "grid size measured"
        : version == 4 ? ": version 4 stores 32-bit normals and a color word for every texel, "
                         "and does not record the source mesh's vertex count"
                       : "";
    throw corrupt(name, "format version " + std::to_string(version) +
                            " is older than this cuberelief reads (" + std::to_string(kCcrVersion) +
                            lacks + "); rebuild the representation with `cuberelief build`");
  }
  const uint32_t header_body = readU32At(bytes, kCcrOffsetHeaderSize);
  if (header_body < kCcrHeaderFixedBytes || header_body > kCcrMaxHeaderBytes)
    throw corrupt(name, "implausible header size " + std::to_string(header_body) +
                            " bytes (valid: " + std::to_string(kCcrHeaderFixedBytes) + ".." +
                            std::to_string(kCcrMaxHeaderBytes) + "): the file is corrupt");
  const size_t header_end = kCcrPrefixBytes + header_body;
  if (size < header_end + kCcrChecksumBytes)
    throw corrupt(name, "truncated: " + std::to_string(size) +
                            " bytes, inside the header, which needs " +
                            std::to_string(header_end + kCcrChecksumBytes));
  const uint32_t header_crc = crc32(bytes.substr(0, header_end));
  const uint32_t header_stored = readU32At(bytes, header_end);
  if (header_crc != header_stored)
    throw corrupt(name, "header checksum mismatch (stored " + hex32(header_stored) + ", computed " +
                            hex32(header_crc) + "): the file is corrupt");
  return header_end;
}

// The header's fields into `rep`, the counts that size the payload into `counts`.
void readHeader(std::string_view bytes, size_t header_end, const std::string& name,
                Representation& rep, Counts& counts) {
  ByteReader h(bytes.substr(0, header_end), kCcrPrefixBytes, name);
  rep.grid_lo = h.vec3();
  rep.cell_size = h.f32();
  counts.grid_n = h.u32();
  counts.texture_size = h.u32();
  counts.cells = h.u32();
  counts.layers = h.u32();
  counts.black = h.u32();
  rep.options.grid = h.i32();
  rep.options.texture_size = h.i32();
  rep.options.max_grid = h.i32();
  rep.options.error_p99 = h.f32();
  rep.stats.source_faces = h.u64();
  rep.stats.crossings = h.u64();
  rep.stats.hidden_crossings = h.u64();
  rep.source_hash = h.u64();
  counts.extra = h.u32();
  rep.options.max_layers = h.i32();
  rep.stats.crossings_beyond_layers = h.u64();
  rep.stats.orientation_breaks = h.u64();
  rep.surface = SurfaceRule(h.u32());
  rep.options.surface = rep.surface;  // the request that gives the same rule
  rep.options.error_disagreement = h.f32();
  rep.source_bounds.lo = h.vec3();
  rep.source_bounds.hi = h.vec3();
  rep.stats.source_vertices = h.u64();
  const uint32_t color_maps = h.u32();
  if (color_maps > 1)
    throw corrupt(name, "implausible header: color map flag " + std::to_string(color_maps) +
                            " (0 or 1): the file is corrupt");
  counts.color_maps = color_maps == 1;
  rep.uniform_color = h.u32();
  for (uint64_t& count : rep.stats.status_rules) count = h.u64();
  const uint32_t trials = h.u32();
  rep.options.cop = h.str("cop option");
  rep.source_name = h.str("source name");
  rep.grid_reason = h.str("grid reason");
  rep.surface_reason = h.str("surface reason");
  if (trials > kCcrMaxTrials)
    throw corrupt(name, "implausible header: " + std::to_string(trials) + " grid trials (at most " +
                            std::to_string(kCcrMaxTrials) + "): the file is corrupt");
  rep.grid_trials.reserve(trials);
  for (uint32_t i = 0; i < trials; ++i) rep.grid_trials.push_back(readTrial(h));
  if (h.pos() != header_end)
    throw corrupt(name, "malformed header: " + std::to_string(header_end - h.pos()) +
                            " bytes after its last field: the file is corrupt");
}

// The payload's size against the header's counts (checked for plausibility first, so a corrupt
// count never becomes an allocation) and its checksum; returns where the payload ends.
size_t checkPayload(std::string_view bytes, size_t payload_begin, const Counts& counts,
                    const std::string& name) {
  const size_t size = bytes.size();
  const std::string implausible = implausibleCount(counts);
  if (!implausible.empty())
    throw corrupt(name, "implausible header: " + implausible + ": the file is corrupt");
  const uint64_t expected = uint64_t(payload_begin) + counts.payloadBytes() + kCcrChecksumBytes;
  if (size < expected)
    throw corrupt(name, "truncated: " + std::to_string(size) + " bytes, but its header's counts (" +
                            counts.describe() + ") need " + std::to_string(expected));
  if (size > expected)
    throw corrupt(name, "header counts do not match the file size: " + counts.describe() +
                            " need " + std::to_string(expected) + " bytes, the file has " +
                            std::to_string(size));
  const size_t payload_end = size - kCcrChecksumBytes;
  const uint32_t payload_crc = crc32(bytes.substr(payload_begin, payload_end - payload_begin));
  const uint32_t payload_stored = readU32At(bytes, payload_end);
  if (payload_crc != payload_stored)
    throw corrupt(name, "payload checksum mismatch (stored " + hex32(payload_stored) +
                            ", computed " + hex32(payload_crc) + "): the file is corrupt");
  return payload_end;
}

// The cells and maps, every size backed by the file's bytes (checkPayload).
void readPayload(ByteReader& p, const Counts& counts, Representation& rep) {
  rep.grid_n = int(counts.grid_n);
  rep.texture_size = int(counts.texture_size);
  rep.layer_count = counts.layers;
  rep.extra_layers = counts.extra;
  rep.cells.resize(counts.cells);
  for (GreyCellRecord& c : rep.cells) {
    c.cell = p.u32();
    c.external_faces = p.u8();
    c.base_case = p.u8();
    c.rotation = p.u8();
    c.projection.kind = int(p.u8());
    c.projection.domainMask = p.u32();
    c.projection.origin = p.vec3();
    c.projection.axis = p.vec3();
    c.first_layer = p.u32();
    c.crossings = p.u32();
    c.hidden_crossings = p.u32();
  }
  rep.black_cells.resize(counts.black);
  for (uint32_t& b : rep.black_cells) b = p.u32();
  rep.face_layers.resize(counts.layers);
  for (uint32_t& f : rep.face_layers) f = p.u32();
  rep.distance.resize(size_t(counts.storedTexels()));
  for (uint16_t& d : rep.distance) d = p.u16();
  rep.normal.resize(size_t(counts.storedTexels()));
  for (uint16_t& v : rep.normal) v = p.u16();
  rep.status.resize(size_t(statusWordCount(counts.texels())));
  for (uint32_t& v : rep.status) v = p.u32();
  rep.color.resize(counts.color_maps ? size_t(counts.texels()) : 0);
  for (uint32_t& v : rep.color) v = p.u32();
}

}  // namespace

Representation decodeRepresentation(std::string_view bytes, const std::string& name) {
  const size_t header_end = checkPrefix(bytes, name);
  Representation rep;
  Counts counts{};
  readHeader(bytes, header_end, name, rep, counts);
  const size_t payload_begin = header_end + kCcrChecksumBytes;
  const size_t payload_end = checkPayload(bytes, payload_begin, counts, name);
  ByteReader p(bytes.substr(0, payload_end), payload_begin, name);
  readPayload(p, counts, rep);
  const std::string problem = findRepresentationProblem(rep);
  if (!problem.empty()) throw corrupt(name, "invalid content: " + problem);
  return rep;
}

void saveRepresentation(const Representation& rep, const std::string& path) {
  writeFileAtomic(path, encodeRepresentation(rep));
}

Representation loadRepresentation(const std::string& path) {
  return decodeRepresentation(readFileBytes(path), path);
}

}  // namespace cr
