// SPDX-License-Identifier: MIT
#include <cuberelief/util/checksum.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include <cuberelief/util/error.h>

namespace cr {

namespace {

constexpr uint32_t kCrc32Polynomial = 0xEDB88320u;  // 0x04C11DB7 bit-reversed (LSB-first CRC)
constexpr uint64_t kFnv1a64Prime = 0x100000001b3ull;
// Large enough that reading costs one system call per 1 MiB, small enough to sit in L2.
constexpr size_t kHashChunkBytes = size_t(1) << 20;

// Slicing-by-8 tables: table[0][b] is the CRC register after shifting byte b through eight steps;
// table[k][b] is that of b followed by k zero bytes, so eight bytes fold in with eight independent
// lookups instead of a chain of eight (about 5x the byte-at-a-time speed; the .ccr maps are tens of
// MiB).
using CrcTables = std::array<std::array<uint32_t, 256>, 8>;
constexpr CrcTables makeCrcTables() {
  CrcTables t{};
  for (uint32_t b = 0; b < 256; ++b) {
    uint32_t r = b;
    for (int bit = 0; bit < 8; ++bit) r = (r & 1u) ? (r >> 1) ^ kCrc32Polynomial : r >> 1;
    t[0][b] = r;
  }
  for (size_t k = 1; k < 8; ++k)
    for (uint32_t b = 0; b < 256; ++b) t[k][b] = (t[k - 1][b] >> 8) ^ t[0][t[k - 1][b] & 0xffu];
  return t;
}
constexpr CrcTables kCrc = makeCrcTables();

}  // namespace

uint32_t crc32(const void* data, size_t size, uint32_t crc) {
  const auto* p = static_cast<const unsigned char*>(data);
  // The stored value is the register complemented; undo that so pieces chain.
  uint32_t r = ~crc;
  for (; size >= 8; size -= 8, p += 8) {
    // Little-endian order of the bytes, as the register consumes them (LSB first).
    const uint32_t lo =
        r ^ (uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24);
    const uint32_t hi =
        uint32_t(p[4]) | uint32_t(p[5]) << 8 | uint32_t(p[6]) << 16 | uint32_t(p[7]) << 24;
    r = kCrc[7][lo & 0xffu] ^ kCrc[6][(lo >> 8) & 0xffu] ^ kCrc[5][(lo >> 16) & 0xffu] ^
        kCrc[4][lo >> 24] ^ kCrc[3][hi & 0xffu] ^ kCrc[2][(hi >> 8) & 0xffu] ^
        kCrc[1][(hi >> 16) & 0xffu] ^ kCrc[0][hi >> 24];
  }
  for (; size > 0; --size, ++p) r = kCrc[0][(r ^ *p) & 0xffu] ^ (r >> 8);
  return ~r;
}

uint64_t fnv1a64(const void* data, size_t size, uint64_t hash) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    hash ^= p[i];
    hash *= kFnv1a64Prime;
  }
  return hash;
}

uint64_t fnv1a64File(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw Error(ExitCode::BadInput, path + ": cannot open (" + std::strerror(errno) + ")");
  std::vector<unsigned char> buffer(kHashChunkBytes);
  uint64_t hash = kFnv1a64Basis;
  for (;;) {
    const size_t n = std::fread(buffer.data(), 1, buffer.size(), f.get());
    hash = fnv1a64(buffer.data(), n, hash);
    if (n < buffer.size()) break;
  }
  if (std::ferror(f.get()))
    throw Error(ExitCode::BadInput, path + ": read failed (" + std::strerror(errno) + ")");
  return hash;
}

std::string hex64(uint64_t value) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(value));
  return text;
}

}  // namespace cr
