// SPDX-License-Identifier: MIT
// Checksums of byte ranges: CRC-32 guards the .ccr file's sections against corruption, FNV-1a 64
// identifies the source mesh a representation was built from (stored in the file, shown by `info`).
// Neither is cryptographic; both are written here so their values never depend on a library.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace cr {

// CRC-32 of ISO-HDLC / zlib / PNG (reflected polynomial 0xEDB88320, initial value and final xor
// 0xFFFFFFFF): crc32("123456789") == 0xCBF43926. Feed a range in pieces by passing the previous
// result as `crc`.
uint32_t crc32(const void* data, size_t size, uint32_t crc = 0);
inline uint32_t crc32(std::string_view bytes, uint32_t crc = 0) {
  return crc32(bytes.data(), bytes.size(), crc);
}

// FNV-1a, 64 bit (offset basis 0xcbf29ce484222325, prime 0x100000001b3):
// fnv1a64("a") == 0xaf63dc4c8601ec8c. Feed a range in pieces by passing the previous result.
inline constexpr uint64_t kFnv1a64Basis = 0xcbf29ce484222325ull;
uint64_t fnv1a64(const void* data, size_t size, uint64_t hash = kFnv1a64Basis);
inline uint64_t fnv1a64(std::string_view bytes, uint64_t hash = kFnv1a64Basis) {
  return fnv1a64(bytes.data(), bytes.size(), hash);
}
// FNV-1a 64 of a file's bytes, read in chunks (a mesh may be larger than we want in memory twice).
// Throws cr::Error(BadInput) naming the file when it cannot be opened or read.
uint64_t fnv1a64File(const std::string& path);

// 16 lower-case hex digits, how hashes are printed and stored in JSON.
std::string hex64(uint64_t value);

}  // namespace cr
