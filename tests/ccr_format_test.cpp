// SPDX-License-Identifier: MIT
// The .ccr format: round trip, byte-identical output, every corruption class named by its own
// error (and every truncation and every flipped byte of a small file rejected cleanly), atomic
// writes, and the checksums against their published check values.
#include <bit>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/checksum.h>
#include <cuberelief/util/error.h>
#include "synthetic_representation.h"

namespace cr {
namespace {

namespace fs = std::filesystem;

// A small file (a few hundred bytes) keeps the every-prefix and every-byte loops fast.
Representation smallRep() { return testing::makeSyntheticRepresentation(7, 3, 2, 3); }
// Every base case at least once, larger maps.
Representation mediumRep() { return testing::makeSyntheticRepresentation(11, 6, 8, 23); }

void expectSameRepresentation(const Representation& a, const Representation& b) {
  // Floats compared bit for bit: the format stores their bits.
  auto bits = [](float f) { return std::bit_cast<uint32_t>(f); };
  for (int k = 0; k < 3; ++k) EXPECT_EQ(bits(a.grid_lo[k]), bits(b.grid_lo[k]));
  EXPECT_EQ(bits(a.cell_size), bits(b.cell_size));
  EXPECT_EQ(a.grid_n, b.grid_n);
  EXPECT_EQ(a.texture_size, b.texture_size);
  EXPECT_EQ(a.layer_count, b.layer_count);
  ASSERT_EQ(a.cells.size(), b.cells.size());
  for (size_t g = 0; g < a.cells.size(); ++g) {
    const GreyCellRecord &x = a.cells[g], &y = b.cells[g];
    SCOPED_TRACE("G cell #" + std::to_string(g));
    EXPECT_EQ(x.cell, y.cell);
    EXPECT_EQ(x.external_faces, y.external_faces);
    EXPECT_EQ(x.base_case, y.base_case);
    EXPECT_EQ(x.rotation, y.rotation);
    EXPECT_EQ(x.projection.kind, y.projection.kind);
    EXPECT_EQ(x.projection.domainMask, y.projection.domainMask);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(bits(x.projection.origin[k]), bits(y.projection.origin[k]));
      EXPECT_EQ(bits(x.projection.axis[k]), bits(y.projection.axis[k]));
    }
    EXPECT_EQ(x.first_layer, y.first_layer);
    EXPECT_EQ(x.crossings, y.crossings);
    EXPECT_EQ(x.hidden_crossings, y.hidden_crossings);
  }
  EXPECT_EQ(a.black_cells, b.black_cells);
  EXPECT_EQ(a.face_layers, b.face_layers);
  EXPECT_EQ(a.extra_layers, b.extra_layers);
  EXPECT_EQ(a.distance, b.distance);
  EXPECT_EQ(a.normal, b.normal);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.color, b.color);
  EXPECT_EQ(a.uniform_color, b.uniform_color);
  for (int r = 0; r < kStatusRuleCount; ++r)
    EXPECT_EQ(a.stats.status_rules[r], b.stats.status_rules[r]);
  EXPECT_EQ(a.options.grid, b.options.grid);
  EXPECT_EQ(a.options.texture_size, b.options.texture_size);
  EXPECT_EQ(a.options.max_grid, b.options.max_grid);
  EXPECT_EQ(bits(a.options.error_p99), bits(b.options.error_p99));
  EXPECT_EQ(bits(a.options.error_disagreement), bits(b.options.error_disagreement));
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(bits(a.source_bounds.lo[k]), bits(b.source_bounds.lo[k]));
    EXPECT_EQ(bits(a.source_bounds.hi[k]), bits(b.source_bounds.hi[k]));
  }
  EXPECT_EQ(a.grid_reason, b.grid_reason);
  EXPECT_EQ(a.surface_reason, b.surface_reason);
  ASSERT_EQ(a.grid_trials.size(), b.grid_trials.size());
  for (size_t i = 0; i < a.grid_trials.size(); ++i) {
    const GridTrialRecord& x = a.grid_trials[i];
    const GridTrialRecord& y = b.grid_trials[i];
    EXPECT_EQ(x.n, y.n);
    EXPECT_EQ(x.surface, y.surface);
    EXPECT_EQ(x.rules_tried, y.rules_tried);
    EXPECT_EQ(x.grey_cells, y.grey_cells);
    EXPECT_EQ(x.interior_grey_cells, y.interior_grey_cells);
    EXPECT_EQ(x.domain_faces, y.domain_faces);
    EXPECT_EQ(x.map_bytes, y.map_bytes);
    EXPECT_EQ(x.truncated_lines, y.truncated_lines);
    EXPECT_EQ(bits(x.overlap_ratio), bits(y.overlap_ratio));
    EXPECT_EQ(x.has_other_rule, y.has_other_rule);
    for (const auto& [e, f] :
         {std::pair{x.error, y.error}, std::pair{x.other_rule_error, y.other_rule_error}}) {
      EXPECT_EQ(e.rays, f.rays);
      EXPECT_EQ(e.hit_rays, f.hit_rays);
      EXPECT_EQ(e.relief_only, f.relief_only);
      EXPECT_EQ(e.reference_only, f.reference_only);
      EXPECT_EQ(bits(e.p50), bits(f.p50));
      EXPECT_EQ(bits(e.p90), bits(f.p90));
      EXPECT_EQ(bits(e.p99), bits(f.p99));
      EXPECT_EQ(bits(e.max), bits(f.max));
    }
  }
  EXPECT_EQ(a.options.cop, b.options.cop);
  EXPECT_EQ(a.options.max_layers, b.options.max_layers);
  EXPECT_EQ(a.surface, b.surface);
  EXPECT_EQ(a.stats.crossings_beyond_layers, b.stats.crossings_beyond_layers);
  EXPECT_EQ(a.stats.orientation_breaks, b.stats.orientation_breaks);
  EXPECT_EQ(a.stats.source_faces, b.stats.source_faces);
  EXPECT_EQ(a.stats.source_vertices, b.stats.source_vertices);
  EXPECT_EQ(a.stats.crossings, b.stats.crossings);
  EXPECT_EQ(a.stats.hidden_crossings, b.stats.hidden_crossings);
  EXPECT_EQ(a.source_name, b.source_name);
  EXPECT_EQ(a.source_hash, b.source_hash);
}

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void writeRaw(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

uint32_t getU32(const std::string& b, size_t at) {
  uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v |= uint32_t(uint8_t(b[at + size_t(k)])) << (8 * k);
  return v;
}
void putU32(std::string& b, size_t at, uint32_t v) {
  for (int k = 0; k < 4; ++k) b[at + size_t(k)] = char((v >> (8 * k)) & 0xffu);
}

size_t headerEnd(const std::string& b) { return kCcrPrefixBytes + getU32(b, kCcrOffsetHeaderSize); }
size_t payloadBegin(const std::string& b) { return headerEnd(b) + kCcrChecksumBytes; }

// Recomputes both checksums, so a test's edit reaches the check it is aimed at instead of
// stopping at a checksum mismatch.
void resign(std::string& b) {
  const size_t he = headerEnd(b);
  putU32(b, he, crc32(std::string_view(b).substr(0, he)));
  const size_t pb = he + kCcrChecksumBytes, pe = b.size() - kCcrChecksumBytes;
  putU32(b, pe, crc32(std::string_view(b).substr(pb, pe - pb)));
}

// Decodes and returns the BadInput message; fails the test on success or on any other outcome.
std::string decodeError(const std::string& bytes, const std::string& name = "model.ccr") {
  try {
    decodeRepresentation(bytes, name);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput) << e.what();
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos)
        << "message should name the file: " << e.what();
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected cr::Error, got std::exception: " << e.what();
    return "";
  }
  ADD_FAILURE() << "decoding should have failed";
  return "";
}

#define EXPECT_CONTAINS(haystack, needle)                          \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) \
      << "'" << (haystack) << "' lacks '" << (needle) << "'"

class CcrFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("cuberelief-ccr-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  size_t entries() const {
    return size_t(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
  fs::path dir_;
};

TEST(Checksum, KnownValues) {
  // The standard check value of CRC-32/ISO-HDLC and FNV-1a 64 test vectors (Fowler, Noll, Vo).
  EXPECT_EQ(crc32("123456789"), 0xCBF43926u);
  EXPECT_EQ(crc32(""), 0u);
  EXPECT_EQ(fnv1a64(""), kFnv1a64Basis);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ull);
  EXPECT_EQ(hex64(0xaf63dc4c8601ec8cull), "af63dc4c8601ec8c");
}

TEST(Checksum, PiecesChain) {
  const std::string text = "relief mapping on cubic cell complexes";
  for (size_t cut = 0; cut <= text.size(); ++cut) {
    const std::string_view a = std::string_view(text).substr(0, cut),
                           b = std::string_view(text).substr(cut);
    EXPECT_EQ(crc32(b, crc32(a)), crc32(text)) << "cut " << cut;
    EXPECT_EQ(fnv1a64(b, fnv1a64(a)), fnv1a64(text)) << "cut " << cut;
  }
}

// The eight-byte folding against the definition, one bit at a time, on every length and alignment
// around the eight-byte blocks (all byte values occur).
TEST(Checksum, Crc32MatchesTheBitwiseDefinition) {
  auto bitwise = [](const unsigned char* p, size_t n) {
    uint32_t r = 0xffffffffu;
    for (size_t i = 0; i < n; ++i) {
      r ^= p[i];
      for (int bit = 0; bit < 8; ++bit) r = (r & 1u) ? (r >> 1) ^ 0xEDB88320u : r >> 1;
    }
    return ~r;
  };
  std::vector<unsigned char> bytes(300);
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = (unsigned char)((i * 2654435761u) >> 11);
  for (size_t offset = 0; offset < 8; ++offset)
    for (size_t n = 0; n + offset <= bytes.size(); n += (n < 40 ? 1 : 37))
      ASSERT_EQ(crc32(bytes.data() + offset, n), bitwise(bytes.data() + offset, n))
          << "offset " << offset << ", " << n << " bytes";
}

TEST_F(CcrFile, Fnv1a64FileMatchesBytes) {
  std::string bytes(3 << 20, '\0');  // over the 1 MiB read chunk, so chunks must chain
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = char((i * 2654435761u) >> 13);
  writeRaw(dir_ / "mesh.bin", bytes);
  EXPECT_EQ(fnv1a64File((dir_ / "mesh.bin").string()), fnv1a64(bytes));
  try {
    fnv1a64File((dir_ / "missing.ply").string());
    ADD_FAILURE() << "a missing file should not hash";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    EXPECT_CONTAINS(e.what(), "missing.ply");
  }
}

TEST_F(CcrFile, RoundTripKeepsEveryField) {
  Representation rep = mediumRep();
  rep.surface = SurfaceRule::TwoSided;  // not the default, so the field is seen to travel
  const std::string path = (dir_ / "model.ccr").string();
  saveRepresentation(rep, path);
  const Representation back = loadRepresentation(path);
  expectSameRepresentation(rep, back);
  // Timings are not stored (ccr_format.h): they differ between runs of the same build.
  EXPECT_EQ(back.stats.cells_seconds, 0.0);
  EXPECT_EQ(back.stats.sampling_seconds, 0.0);
  EXPECT_EQ(fs::file_size(path), encodeRepresentation(rep).size());
  EXPECT_EQ(entries(), 1u) << "no temporary file may remain";
}

TEST_F(CcrFile, RoundTripOfAnEmptyRepresentation) {
  Representation rep;  // no G cells, no layers: a mesh outside every cell is still a valid file
  rep.source_name = "";
  rep.options.cop = "";
  expectSameRepresentation(rep, decodeRepresentation(encodeRepresentation(rep), "empty.ccr"));
}

TEST_F(CcrFile, SameRepresentationGivesIdenticalBytes) {
  Representation a = mediumRep(), b = mediumRep();
  b.stats.cells_seconds = 99.0;  // timings vary between runs; they must not reach the file
  b.stats.sampling_seconds = 0.001;
  saveRepresentation(a, (dir_ / "a.ccr").string());
  saveRepresentation(b, (dir_ / "b.ccr").string());
  EXPECT_EQ(readAll(dir_ / "a.ccr"), readAll(dir_ / "b.ccr"));
  // And saving what was loaded reproduces the file.
  saveRepresentation(loadRepresentation((dir_ / "a.ccr").string()), (dir_ / "c.ccr").string());
  EXPECT_EQ(readAll(dir_ / "a.ccr"), readAll(dir_ / "c.ccr"));
}

TEST_F(CcrFile, LayoutMatchesTheDocumentedSizes) {
  const Representation rep = mediumRep();
  const std::string b = encodeRepresentation(rep);
  EXPECT_EQ(std::memcmp(b.data(), kCcrMagic, sizeof kCcrMagic), 0);
  EXPECT_EQ(getU32(b, kCcrOffsetVersion), kCcrVersion);
  const size_t h = getU32(b, kCcrOffsetHeaderSize);
  EXPECT_EQ(h, kCcrHeaderFixedBytes + rep.options.cop.size() + rep.source_name.size() +
                   rep.grid_reason.size() + rep.surface_reason.size() +
                   kCcrTrialRecordBytes * rep.grid_trials.size());
  ASSERT_FALSE(rep.grid_trials.empty());
  EXPECT_EQ(getU32(b, kCcrOffsetTrialCount), rep.grid_trials.size());
  EXPECT_EQ(getU32(b, kCcrOffsetCopString), rep.options.cop.size());
  EXPECT_EQ(getU32(b, kCcrOffsetGridN), uint32_t(rep.grid_n));
  EXPECT_EQ(getU32(b, kCcrOffsetTextureSize), uint32_t(rep.texture_size));
  EXPECT_EQ(getU32(b, kCcrOffsetCellCount), rep.cells.size());
  EXPECT_EQ(getU32(b, kCcrOffsetLayerCount), rep.layer_count);
  EXPECT_EQ(getU32(b, kCcrOffsetBlackCount), rep.black_cells.size());
  ASSERT_FALSE(rep.black_cells.empty());
  ASSERT_GT(rep.extra_layers, 0u) << "multi-layer faces present";
  EXPECT_EQ(getU32(b, kCcrOffsetExtraLayers), rep.extra_layers);
  const size_t texels = size_t(rep.layer_count) * rep.texelsPerLayer();
  const size_t stored = size_t(rep.distanceLayerCount()) * rep.texelsPerLayer();
  ASSERT_TRUE(rep.hasColorMaps()) << "random colors";
  EXPECT_EQ(getU32(b, kCcrOffsetColorMaps), 1u);
  const size_t statusWords = (texels + 31) / 32;
  const size_t common = 24 + h + kCcrCellRecordBytes * rep.cells.size() +
                        kCcrBlackCellBytes * rep.black_cells.size() +
                        kCcrFaceLayersBytes * rep.layer_count + kCcrCrossingTexelBytes * stored +
                        kCcrStatusWordBytes * statusWords;
  EXPECT_EQ(b.size(), common + kCcrColorTexelBytes * texels);
  // Without color maps: a uniform color in the header, no color texels.
  Representation uniform = rep;
  uniform.color.clear();
  uniform.uniform_color = 0x00123456u;
  const std::string u = encodeRepresentation(uniform);
  EXPECT_EQ(getU32(u, kCcrOffsetColorMaps), 0u);
  EXPECT_EQ(u.size(), common);
  expectSameRepresentation(uniform, decodeRepresentation(u, "uniform.ccr"));
  const size_t p = payloadBegin(b);
  EXPECT_EQ(getU32(b, p + kCcrRecordCell), rep.cells[0].cell);
  EXPECT_EQ(getU32(b, p + kCcrCellRecordBytes + kCcrRecordFirstLayer), rep.cells[1].first_layer);
  EXPECT_EQ(getU32(b, p + kCcrCellRecordBytes + kCcrRecordCrossings), rep.cells[1].crossings);
  EXPECT_EQ(getU32(b, p + kCcrCellRecordBytes + kCcrRecordHiddenCrossings),
            rep.cells[1].hidden_crossings);
  const size_t black = p + kCcrCellRecordBytes * rep.cells.size();
  EXPECT_EQ(getU32(b, black), rep.black_cells[0]);
  // The face layer words right after the B cells, then the first distance code, little-endian.
  const size_t faces = black + kCcrBlackCellBytes * rep.black_cells.size();
  EXPECT_EQ(getU32(b, faces + kCcrFaceLayersBytes), rep.face_layers[1]);
  const size_t d = faces + kCcrFaceLayersBytes * rep.layer_count;
  EXPECT_EQ(uint16_t(uint8_t(b[d]) | (uint8_t(b[d + 1]) << 8)), rep.distance[0]);
}

TEST(CcrDecode, WrongMagic) {
  std::string b = encodeRepresentation(smallRep());
  b[1] = 'X';
  EXPECT_CONTAINS(decodeError(b), "wrong magic");
  EXPECT_CONTAINS(decodeError("ply\nformat ascii 1.0\n"), "wrong magic");
}

TEST(CcrDecode, NewerAndOlderVersions) {
  std::string b = encodeRepresentation(smallRep());
  putU32(b, kCcrOffsetVersion, kCcrVersion + 1);
  EXPECT_CONTAINS(decodeError(b), "newer");
  putU32(b, kCcrOffsetVersion, kCcrVersion - 1);
  EXPECT_CONTAINS(decodeError(b), "older");
  EXPECT_CONTAINS(decodeError(b), "rebuild");
  putU32(b, kCcrOffsetVersion, 4);
  EXPECT_CONTAINS(decodeError(b), "does not record the source mesh's vertex count");
  putU32(b, kCcrOffsetVersion, 3);
  EXPECT_CONTAINS(decodeError(b), "does not record the source mesh's bounds");
  putU32(b, kCcrOffsetVersion, 2);
  EXPECT_CONTAINS(decodeError(b), "does not record the surface rule");
  putU32(b, kCcrOffsetVersion, 1);
  EXPECT_CONTAINS(decodeError(b), "one crossing per texel");
}

TEST(CcrDecode, EveryTruncationIsRejected) {
  const std::string b = encodeRepresentation(smallRep());
  ASSERT_LT(b.size(), 2000u) << "keep this file small";
  ASSERT_FALSE(smallRep().black_cells.empty()) << "every section present";
  for (size_t n = 0; n < b.size(); ++n) {
    SCOPED_TRACE("prefix of " + std::to_string(n) + " of " + std::to_string(b.size()) + " bytes");
    // Copied, so a read past the prefix would be an out-of-bounds read that sanitizers catch.
    const std::string prefix = b.substr(0, n);
    EXPECT_CONTAINS(decodeError(prefix), "truncated");
  }
}

TEST(CcrDecode, EveryFlippedByteIsRejected) {
  // CRC-32 detects every error confined to 32 consecutive bits, so no single corrupted byte
  // anywhere in the file may load; what matters here is that none crashes or escapes as another
  // exception type.
  const std::string b = encodeRepresentation(smallRep());
  for (size_t i = 0; i < b.size(); ++i) {
    SCOPED_TRACE("byte " + std::to_string(i));
    std::string c = b;
    c[i] = char(c[i] ^ 0x5a);
    decodeError(c);
  }
}

TEST(CcrDecode, HeaderChecksumMismatch) {
  std::string b = encodeRepresentation(smallRep());
  b[kCcrPrefixBytes + 2] ^= 0x01;  // inside grid_lo.x
  EXPECT_CONTAINS(decodeError(b), "header checksum mismatch");
}

TEST(CcrDecode, PayloadChecksumMismatch) {
  std::string b = encodeRepresentation(smallRep());
  b[b.size() - kCcrChecksumBytes - 3] ^= 0x10;  // inside the color map
  EXPECT_CONTAINS(decodeError(b), "payload checksum mismatch");
  b = encodeRepresentation(smallRep());
  b[payloadBegin(b) + 1] ^= 0x01;  // the first cell's index
  EXPECT_CONTAINS(decodeError(b), "payload checksum mismatch");
}

TEST(CcrDecode, CountsThatDoNotMatchTheFileSize) {
  const Representation rep = smallRep();
  std::string b = encodeRepresentation(rep);
  putU32(b, kCcrOffsetLayerCount, rep.layer_count - 1);  // one layer fewer than the maps hold
  resign(b);
  EXPECT_CONTAINS(decodeError(b), "do not match the file size");

  b = encodeRepresentation(rep);
  b.insert(b.size() - kCcrChecksumBytes, 7, '\0');  // bytes the counts do not account for
  resign(b);
  EXPECT_CONTAINS(decodeError(b), "do not match the file size");

  b = encodeRepresentation(rep);
  putU32(b, kCcrOffsetLayerCount, rep.layer_count + 1);  // more than the file holds
  resign(b);
  EXPECT_CONTAINS(decodeError(b), "truncated");
}

TEST(CcrDecode, AbsurdSizesAreRejectedBeforeAllocating) {
  const std::string good = encodeRepresentation(smallRep());
  auto withCounts = [&](uint32_t n, uint32_t t, uint32_t cells, uint32_t layers) {
    std::string b = good;
    putU32(b, kCcrOffsetGridN, n);
    putU32(b, kCcrOffsetTextureSize, t);
    putU32(b, kCcrOffsetCellCount, cells);
    putU32(b, kCcrOffsetLayerCount, layers);
    resign(b);
    return b;
  };
  const uint32_t kMax = std::numeric_limits<uint32_t>::max();
  EXPECT_CONTAINS(decodeError(withCounts(2, kMax, 3, 12)), "implausible header: texture size");
  EXPECT_CONTAINS(decodeError(withCounts(kMax, 2, 3, 12)), "implausible header: grid size");
  EXPECT_CONTAINS(decodeError(withCounts(2, 2, kMax, 12)), "implausible header");
  EXPECT_CONTAINS(decodeError(withCounts(2, 2, 3, kMax)), "implausible header");
  EXPECT_CONTAINS(decodeError(withCounts(0, 2, 3, 12)), "implausible header: grid size");
  // Within every limit, yet some 10^17 bytes: refused by the file size, never allocated (a
  // std::bad_alloc would fail decodeError).
  const uint32_t grid = uint32_t(kMaxGridSize), cells = (1u << 30) - 1024;  // room for the B cells
  EXPECT_CONTAINS(decodeError(withCounts(grid, kCcrMaxTextureSize, cells, kMax)), "truncated");
  // An absurd header size or string length.
  std::string b = good;
  putU32(b, kCcrOffsetHeaderSize, kMax);
  EXPECT_CONTAINS(decodeError(b), "implausible header size");
  b = good;
  putU32(b, kCcrOffsetCopString, kMax);
  resign(b);
  EXPECT_CONTAINS(decodeError(b), "implausible cop option length");
  // A surface rule that is neither solid nor two-sided (0, auto, is a build request, never stored).
  for (uint32_t rule : {0u, 3u}) {
    b = good;
    putU32(b, kCcrOffsetSurface, rule);
    resign(b);
    EXPECT_CONTAINS(decodeError(b), "surface rule " + std::to_string(rule) + " is neither");
  }
}

TEST(CcrDecode, InvalidContent) {
  const Representation rep = smallRep();
  const std::string good = encodeRepresentation(rep);
  const size_t p = payloadBegin(good);
  auto record = [&](size_t g, size_t field) { return p + g * kCcrCellRecordBytes + field; };
  auto patched = [&](size_t at, uint32_t v) {
    std::string b = good;
    putU32(b, at, v);
    resign(b);
    return b;
  };
  const uint32_t cells_in_grid = uint32_t(rep.grid_n * rep.grid_n * rep.grid_n);
  EXPECT_CONTAINS(decodeError(patched(record(2, kCcrRecordCell), cells_in_grid)),
                  "G cell #2: cell index " + std::to_string(cells_in_grid) + " >= N^3");
  EXPECT_CONTAINS(decodeError(patched(record(1, kCcrRecordCell), rep.cells[0].cell)),
                  "not increasing");
  EXPECT_CONTAINS(decodeError(patched(record(2, kCcrRecordFirstLayer), rep.layer_count)),
                  "beyond the");
  EXPECT_CONTAINS(decodeError(patched(record(0, kCcrRecordFirstLayer), rep.cells[1].first_layer)),
                  "already belongs to another G cell");
  EXPECT_CONTAINS(
      decodeError(patched(record(0, kCcrRecordOrigin), std::bit_cast<uint32_t>(std::nanf("")))),
      "NaN");
  EXPECT_CONTAINS(
      decodeError(patched(record(1, kCcrRecordOrigin + 4),
                          std::bit_cast<uint32_t>(std::numeric_limits<float>::infinity()))),
      "NaN or infinite");
  EXPECT_CONTAINS(
      decodeError(patched(record(1, kCcrRecordHiddenCrossings), rep.cells[1].crossings + 1)),
      "more hidden crossings");
  std::string b = good;
  b[record(0, kCcrRecordKind)] = 7;
  resign(b);
  EXPECT_CONTAINS(decodeError(b), "projection kind 7 out of range");
  b = good;
  b[record(0, 5)] = char((rep.cells[0].base_case + 1) % kBaseCaseCount);  // base case
  resign(b);
  EXPECT_CONTAINS(decodeError(b), "does not match its external faces");
  b = good;
  b[record(0, 5)] = 42;
  resign(b);
  EXPECT_CONTAINS(decodeError(b), "base case 42 out of range");
  b = good;
  putU32(b, kCcrPrefixBytes + 12, std::bit_cast<uint32_t>(-1.0f));  // cell size
  resign(b);
  EXPECT_CONTAINS(decodeError(b), "cell size");
  // Face layer words: a face with no crossing layer, and extra layers that do not follow on.
  const size_t faces =
      p + kCcrCellRecordBytes * rep.cells.size() + kCcrBlackCellBytes * rep.black_cells.size();
  ASSERT_GE(rep.layer_count, 2u);
  EXPECT_CONTAINS(decodeError(patched(faces, packFaceLayers(0, 0))), "0 crossing layers");
  EXPECT_CONTAINS(
      decodeError(patched(faces + kCcrFaceLayersBytes,
                          packFaceLayers(rep.extraFirst(1) + 1, rep.crossingLayers(1)))),
      "extra layers start at");
}

TEST(CcrDecode, InvalidBlackCells) {
  const Representation rep = mediumRep();
  ASSERT_GE(rep.black_cells.size(), 2u);
  const std::string good = encodeRepresentation(rep);
  const size_t black = payloadBegin(good) + kCcrCellRecordBytes * rep.cells.size();
  auto patched = [&](size_t index, uint32_t v) {
    std::string b = good;
    putU32(b, black + index * kCcrBlackCellBytes, v);
    resign(b);
    return b;
  };
  const uint32_t cells_in_grid = uint32_t(rep.grid_n * rep.grid_n * rep.grid_n);
  EXPECT_CONTAINS(decodeError(patched(rep.black_cells.size() - 1, cells_in_grid)), "B cell #");
  EXPECT_CONTAINS(decodeError(patched(1, rep.black_cells[0])), "not increasing");
  // A B cell that is also a G cell: B cell #k moved onto a G cell between its neighbours, so the
  // list stays ascending and only the overlap is wrong.
  const std::vector<uint32_t>& black_cells = rep.black_cells;
  size_t k = 0;
  uint32_t grey = 0;
  for (size_t i = 1; i + 1 < black_cells.size() && grey == 0; ++i)
    for (const GreyCellRecord& c : rep.cells)
      if (c.cell > black_cells[i - 1] && c.cell < black_cells[i + 1]) {
        k = i;
        grey = c.cell;
        break;
      }
  ASSERT_NE(grey, 0u) << "the synthetic model puts G cells between B cells";
  EXPECT_CONTAINS(decodeError(patched(k, grey)), "is also G cell");
  // More B cells than the grid has room for beside the G cells.
  std::string b = good;
  putU32(b, kCcrOffsetBlackCount, cells_in_grid);
  resign(b);
  EXPECT_CONTAINS(decodeError(b), "implausible header");
}

TEST(CcrEncode, RefusesAnInconsistentRepresentation) {
  Representation rep = smallRep();
  rep.distance.pop_back();
  EXPECT_THROW(encodeRepresentation(rep), std::invalid_argument);
  rep = smallRep();
  rep.cells[0].projection.kind = 9;
  EXPECT_THROW(encodeRepresentation(rep), std::invalid_argument);
  EXPECT_EQ(findRepresentationProblem(smallRep()), "");
  EXPECT_EQ(findRepresentationProblem(mediumRep()), "");
}

TEST_F(CcrFile, LoadNamesAMissingFile) {
  try {
    loadRepresentation((dir_ / "nothing.ccr").string());
    ADD_FAILURE() << "should not load";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    EXPECT_CONTAINS(e.what(), "nothing.ccr");
  }
}

TEST_F(CcrFile, LoadRejectsACorruptFileByName) {
  std::string b = encodeRepresentation(smallRep());
  b.resize(b.size() / 2);
  writeRaw(dir_ / "half.ccr", b);
  try {
    loadRepresentation((dir_ / "half.ccr").string());
    ADD_FAILURE() << "should not load";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    EXPECT_CONTAINS(e.what(), "half.ccr");
    EXPECT_CONTAINS(e.what(), "truncated");
  }
}

ExitCode saveErrorCode(const Representation& rep, const std::string& path) {
  try {
    saveRepresentation(rep, path);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    return e.code();
  }
  ADD_FAILURE() << "saving to " << path << " should have failed";
  return ExitCode::Ok;
}

// The tests run as root, for whom file permissions do not stop a write, so a read-only folder
// cannot be made with chmod. These stand in for it: a folder that does not exist, /proc (where
// nobody may create files), a target that is a folder (the rename fails after the temporary file
// was written), and a file-size limit (the write itself fails half-way, as on a full disk).
TEST_F(CcrFile, WriteIntoAMissingFolderFailsAndLeavesNothing) {
  const fs::path path = dir_ / "no-such-folder" / "model.ccr";
  EXPECT_EQ(saveErrorCode(smallRep(), path.string()), ExitCode::OutputError);
  EXPECT_FALSE(fs::exists(path.parent_path()));
  EXPECT_EQ(entries(), 0u);
}

TEST_F(CcrFile, WriteIntoProcFails) {
  const fs::path path = "/proc/cuberelief-ccr-test-" + std::to_string(::getpid()) + ".ccr";
  EXPECT_EQ(saveErrorCode(smallRep(), path.string()), ExitCode::OutputError);
  EXPECT_FALSE(fs::exists(path));
}

TEST_F(CcrFile, FailedRenameRemovesTheTemporaryFile) {
  const fs::path target = dir_ / "model.ccr";
  fs::create_directories(target / "occupied");  // a non-empty folder cannot be renamed over
  EXPECT_EQ(saveErrorCode(smallRep(), target.string()), ExitCode::OutputError);
  EXPECT_TRUE(fs::is_directory(target / "occupied"));
  EXPECT_EQ(entries(), 1u) << "only the folder may remain, no temporary file";
}

TEST_F(CcrFile, InterruptedWriteKeepsTheOldFile) {
  const fs::path path = dir_ / "model.ccr";
  saveRepresentation(smallRep(), path.string());
  const std::string old = readAll(path);
  const std::string bigger = encodeRepresentation(mediumRep());
  ASSERT_GT(bigger.size(), 2 * old.size());

  // RLIMIT_FSIZE binds root too: writes past the limit fail with EFBIG (SIGXFSZ ignored so the
  // process survives to see the error), like a disk filling up in the middle of the file.
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  rlimit limited = saved;
  limited.rlim_cur = rlim_t(old.size() + 16);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &limited), 0);
  ExitCode code = ExitCode::Ok;
  try {
    saveRepresentation(mediumRep(), path.string());
  } catch (const Error& e) {
    code = e.code();
  }
  ::setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, old_handler);

  EXPECT_EQ(code, ExitCode::OutputError);
  EXPECT_EQ(readAll(path), old) << "the old file must survive a failed overwrite";
  EXPECT_EQ(entries(), 1u) << "no temporary file may remain";
  expectSameRepresentation(loadRepresentation(path.string()), smallRep());
}

TEST_F(CcrFile, RefusedRepresentationKeepsTheOldFile) {
  const fs::path path = dir_ / "model.ccr";
  saveRepresentation(smallRep(), path.string());
  const std::string old = readAll(path);
  Representation broken = mediumRep();
  broken.cells[3].cell = broken.cells[2].cell;
  EXPECT_THROW(saveRepresentation(broken, path.string()), std::invalid_argument);
  EXPECT_EQ(readAll(path), old);
  EXPECT_EQ(entries(), 1u);
}

}  // namespace
}  // namespace cr
