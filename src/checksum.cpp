// SPDX-License-Identifier: MIT
#include "checksum.h"

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "error.h"

namespace cr {

namespace {

constexpr uint32_t kCrc32Polynomial = 0xEDB88320u;  // 0x04C11DB7 bit-reversed (LSB-first CRC)
constexpr uint64_t kFnv1a64Prime = 0x100000001b3ull;
// Large enough that reading costs one system call per 1 MiB, small enough to sit in L2.
constexpr size_t kHashChunkBytes = size_t(1) << 20;

// Byte-at-a-time table: entry b is the CRC register after shifting b through eight steps.
constexpr std::array<uint32_t, 256> makeCrcTable() {
  std::array<uint32_t, 256> table{};
  for (uint32_t b = 0; b < 256; ++b) {
    uint32_t r = b;
    for (int bit = 0; bit < 8; ++bit) r = (r & 1u) ? (r >> 1) ^ kCrc32Polynomial : r >> 1;
    table[b] = r;
  }
  return table;
}
constexpr std::array<uint32_t, 256> kCrcTable = makeCrcTable();

}  // namespace

uint32_t crc32(const void* data, size_t size, uint32_t crc) {
  const auto* p = static_cast<const unsigned char*>(data);
  // The stored value is the register complemented; undo that so pieces chain.
  uint32_t r = ~crc;
  for (size_t i = 0; i < size; ++i) r = kCrcTable[(r ^ p[i]) & 0xffu] ^ (r >> 8);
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
