// SPDX-License-Identifier: MIT
// The .ccr file: one Representation (representation.h) on disk, written field by field in
// little-endian order, so the bytes depend on neither the compiler's struct padding nor the host.
// The same Representation always gives the same bytes: nothing time- or machine-dependent is
// stored. That is why BuildStats' timings (cells_seconds, sampling_seconds) are NOT in the file;
// a loaded Representation has them at 0.
//
// LAYOUT, format version 5 (offsets in bytes; u32/u64/i32 little-endian, f32 IEEE-754 binary32
// little-endian, strings as a u32 byte count then that many UTF-8 bytes, no terminator)
//
//   offset       size        field
//   0            8           magic 89 43 43 52 0D 0A 1A 0A ("\x89CCR\r\n\x1a\n"; the high byte
//                            and the line endings catch 7-bit and text-mode transfers, as PNG's do)
//   8            4           u32 format version (kCcrVersion)
//   12           4           u32 H: size of the header body that follows
//   16           H           header body:
//     +0         12            f32[3] grid_lo (world)
//     +12        4             f32 cell_size (world)
//     +16        4             u32 grid_n (N)
//     +20        4             u32 texture_size (T)
//     +24        4             u32 C: number of G cells
//     +28        4             u32 L: layer_count (domain faces)
//     +32        4             u32 B: number of B cells (black_cells)
//     +36        4             i32 options.grid (0 = auto)
//     +40        4             i32 options.texture_size
//     +44        4             i32 options.max_grid
//     +48        4             f32 options.error_p99
//     +52        8             u64 stats.source_faces
//     +60        8             u64 stats.crossings
//     +68        8             u64 stats.hidden_crossings
//     +76        8             u64 source_hash (FNV-1a 64 of the source mesh file, checksum.h)
//     +84        4             u32 E: extra_layers (crossing layers beyond each face's first)
//     +88        4             i32 options.max_layers
//     +92        8             u64 stats.crossings_beyond_layers
//     +100       8             u64 stats.orientation_breaks
//     +108       4             u32 surface (representation.h SurfaceRule: 1 solid, 2 two-sided;
//                              never 0, auto)
//     +112       4             f32 options.error_disagreement
//     +116       24            f32[3] source_bounds.lo, f32[3] source_bounds.hi (world; an empty
//                              box, lo +inf and hi -inf, when unknown)
//     +140       8             u64 stats.source_vertices
//     +148       4             u32 M: 1 with color maps, 0 without (representation.h color)
//     +152       4             u32 uniform_color (sRGB8, R low; the high byte 0)
//     +156       32            u64[4] stats.status_rules (StatusRule order)
//     +188       4             u32 G: grid trials (at most kCcrMaxTrials)
//     +192       4 + n         string options.cop
//                4 + m         string source_name
//                4 + a         string grid_reason
//                4 + b         string surface_reason
//                144 G         grid trials (representation.h GridTrialRecord), in the order tried:
//                                +0 i32 n  +4 u32 surface  +8 i32 rules_tried  +12 u32 grey_cells
//                                +16 u32 interior_grey_cells  +20 u32 domain_faces
//                                +24 u64 map_bytes  +32 u64 truncated_lines  +40 f32 overlap_ratio
//                                +44 error (48 bytes: u64 rays, hit_rays, relief_only,
//                                    reference_only; f32 p50, p90, p99, max)
//                                +92 u32 has_other_rule  +96 other_rule_error (48 bytes, zero when
//                                    there is none)
//                              (so H = 208 + n + m + a + b + 144 G exactly)
//   16 + H       4           u32 CRC-32 (checksum.h) of bytes [0, 16 + H)
//   P = 20 + H               payload:
//     P          48 C          G-cell table, ascending cell index; record of 48 bytes:
//                                +0 u32 cell (i + N (j + N k))   +4 u8 external_faces
//                                +5 u8 base_case                  +6 u8 rotation
//                                +7 u8 projection kind            +8 u32 projection domainMask
//                                +12 f32[3] projection origin     +24 f32[3] projection axis
//                                +36 u32 first_layer              +40 u32 crossings
//                                +44 u32 hidden_crossings
//     P + 48 C   4 B           B cells: u32 linear cell index each, ascending
//     P + 48 C + 4 B   4 L     face_layers, u32 each (representation.h packFaceLayers)
//     D = P + 48 C + 4 B + 4 L, X = (L + E) T^2
//                2 X           distance codes, u16, in Representation::distance order
//     D + 2 X         2 X      normals, u16 (octahedral.h oct16PackPrecise)
//     D + 4 X         4 W      face point status, u32 words of 32 texels (W = ceil(L T^2 / 32),
//                              representation.h statusBit)
//     D + 4 X + 4 W   4 M L T^2  colors, u32, only with color maps (M = 1)
//   S - 4        4           u32 CRC-32 of the payload, bytes [P, S - 4)
//   file size S = 24 + H + 48 C + 4 B + 4 L + 4 (L + E) T^2 + 4 W + 4 M L T^2
//
// Versions 1 (one crossing per texel, no face point status), 2 (no surface rule), 3 (no source
// bounds, no grid trials) and 4 (32-bit normals, a color word with the status in alpha for every
// texel, no source vertex count) are refused with a message to rebuild.
//
// Loading checks, in this order, each failure a cr::Error(BadInput) naming the file and the
// cause: the magic; the version (newer and older each said so); the header's size and presence;
// the header checksum; the header's strings; implausible counts (beyond kCcr* limits, before any
// allocation); the file size against what the counts need (shorter: truncated; otherwise a count
// mismatch); the payload checksum; then the content (findRepresentationProblem).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include <cuberelief/representation/representation.h>
#include <cuberelief/representation/rules.h>

namespace cr {

inline constexpr uint32_t kCcrVersion = 5;
inline constexpr unsigned char kCcrMagic[8] = {0x89, 'C', 'C', 'R', '\r', '\n', 0x1a, '\n'};

// Section sizes and offsets of the layout above, for code (and tests) that look inside a file.
inline constexpr size_t kCcrPrefixBytes = 16;        // magic, version, H
inline constexpr size_t kCcrHeaderFixedBytes = 208;  // H without the strings' bytes and trials
inline constexpr size_t kCcrTrialRecordBytes = 144;
// Grid trials a header may hold: auto tries the powers of two up to kMaxGridSize, 11 of them.
inline constexpr size_t kCcrMaxTrials = 16;
inline constexpr size_t kCcrChecksumBytes = 4;
inline constexpr size_t kCcrCellRecordBytes = 48;
inline constexpr size_t kCcrBlackCellBytes = 4;
inline constexpr size_t kCcrFaceLayersBytes = 4;
inline constexpr size_t kCcrCrossingTexelBytes = 2 + 2;  // distance, normal per stored crossing
inline constexpr size_t kCcrColorTexelBytes = 4;
inline constexpr size_t kCcrStatusWordBytes = 4;
inline constexpr size_t kCcrOffsetColorMaps = kCcrPrefixBytes + 148;
inline constexpr size_t kCcrOffsetVersion = 8;
inline constexpr size_t kCcrOffsetHeaderSize = 12;
// Offsets of header fields from the start of the file (16 + the body offsets above).
inline constexpr size_t kCcrOffsetGridN = kCcrPrefixBytes + 16;
inline constexpr size_t kCcrOffsetTextureSize = kCcrPrefixBytes + 20;
inline constexpr size_t kCcrOffsetCellCount = kCcrPrefixBytes + 24;
inline constexpr size_t kCcrOffsetLayerCount = kCcrPrefixBytes + 28;
inline constexpr size_t kCcrOffsetBlackCount = kCcrPrefixBytes + 32;
inline constexpr size_t kCcrOffsetExtraLayers = kCcrPrefixBytes + 84;
inline constexpr size_t kCcrOffsetSurface = kCcrPrefixBytes + 108;
inline constexpr size_t kCcrOffsetTrialCount = kCcrPrefixBytes + 188;
inline constexpr size_t kCcrOffsetCopString = kCcrPrefixBytes + 192;  // its u32 length
// Offsets of cell record fields from the start of the record.
inline constexpr size_t kCcrRecordCell = 0;
inline constexpr size_t kCcrRecordKind = 7;
inline constexpr size_t kCcrRecordOrigin = 12;
inline constexpr size_t kCcrRecordFirstLayer = 36;
inline constexpr size_t kCcrRecordCrossings = 40;
inline constexpr size_t kCcrRecordHiddenCrossings = 44;

// Limits beyond which a count is taken as corruption rather than a real model; each is far
// above what construction makes (N up to cells.h's kMaxGridSize; a 4096^2 map layer is 160 MiB).
inline constexpr uint32_t kCcrMaxTextureSize = 4096;
inline constexpr uint32_t kCcrMaxStringBytes = 4096;  // cop name, source file name

// The whole file's bytes. Throws std::invalid_argument when `rep` is inconsistent
// (findRepresentationProblem, rules.h): a caller's bug, never a file a user can later fail to load.
std::string encodeRepresentation(const Representation& rep);
// Parses a whole file's bytes; `name` (the path) heads every error message. Throws only
// cr::Error(BadInput), for any input.
Representation decodeRepresentation(std::string_view bytes, const std::string& name);

// Writes atomically (fileutil.h): a failed write leaves the old file, or none. Throws
// cr::Error(OutputError) naming the file when it cannot be written.
void saveRepresentation(const Representation& rep, const std::string& path);
// Reads and validates a .ccr file. Throws cr::Error(BadInput) naming the file and the cause.
Representation loadRepresentation(const std::string& path);

}  // namespace cr
