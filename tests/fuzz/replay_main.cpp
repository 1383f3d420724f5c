// SPDX-License-Identifier: MIT
// cuberelief_fuzz_replay TARGET PATH...: runs every file under the paths (files or folders, read
// recursively) through the fuzz target, as libFuzzer would, in any build. ctest replays the seed
// and regression corpora of every target with it (tests/fuzz/CMakeLists.txt), so an input that
// once crashed a reader keeps failing the suite if the fix is lost.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_targets.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s TARGET PATH...\ntargets:", argv[0]);
    for (const auto& t : cr::fuzz::fuzzTargets()) std::fprintf(stderr, " %s", t.name);
    std::fprintf(stderr, "\n");
    return 2;
  }
  const cr::fuzz::FuzzTarget* target = cr::fuzz::findFuzzTarget(argv[1]);
  if (!target) {
    std::fprintf(stderr, "no fuzz target '%s'\n", argv[1]);
    return 2;
  }
  std::vector<fs::path> files;
  for (int i = 2; i < argc; ++i) {
    std::error_code ec;
    if (fs::is_directory(argv[i], ec)) {
      for (const auto& e : fs::recursive_directory_iterator(argv[i]))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (fs::is_regular_file(argv[i], ec)) {
      files.emplace_back(argv[i]);
    } else {
      std::fprintf(stderr, "%s: no such file or folder\n", argv[i]);
      return 2;
    }
  }
  std::sort(files.begin(), files.end());
  size_t loaded = 0;
  for (const fs::path& file : files) {
    std::ifstream in(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::fprintf(stderr, "%s\n", file.string().c_str());
    if (cr::fuzz::runFuzzInput(*target, reinterpret_cast<const uint8_t*>(bytes.data()),
                               bytes.size()))
      ++loaded;
  }
  std::printf("%s: %zu inputs replayed, none crashed: %zu loaded, %zu refused as bad input\n",
              target->name, files.size(), loaded, files.size() - loaded);
  return files.empty() ? 1 : 0;
}
