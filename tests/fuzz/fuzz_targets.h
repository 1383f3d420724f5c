// SPDX-License-Identifier: MIT
// The fuzz targets (tests/fuzz/README.md): each input format through the entry point the command
// line uses, from a file of the format's extension, as a user's file would arrive. Built as one
// libFuzzer binary per target (fuzz_main.cpp, -DCUBERELIEF_FUZZ=ON) and, in every build, as the
// replay tool ctest runs over the seed and regression corpora (replay_main.cpp).
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace cr::fuzz {

struct FuzzTarget {
  const char* name;       // "off", "ply", ...: the corpus folders' names too
  const char* extension;  // the input file's, which picks the reader
  void (*load)(const std::string& path);
  // Applied to the input before it is written, or null: the .ccr target recomputes the file's two
  // CRC-32s, without which almost every mutation stops at the checksum test and the structure
  // behind it is never reached (the checksum test itself is ccr_format_test's).
  void (*prepare)(std::string& bytes) = nullptr;
};

std::span<const FuzzTarget> fuzzTargets();
// The target of that name, or null.
const FuzzTarget* findFuzzTarget(std::string_view name);

// Writes the input to this process's file of the target's extension and loads it. The refusal
// every bad input must get, cr::Error(BadInput), returns; anything else (another exit code, any
// other exception) prints what it was and aborts, so that libFuzzer keeps it as a crash and the
// replay fails. Crashes and sanitizer reports abort by themselves. True where the input loaded.
bool runFuzzInput(const FuzzTarget& target, const uint8_t* data, size_t size);

}  // namespace cr::fuzz
