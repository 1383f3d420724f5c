// SPDX-License-Identifier: MIT
// Helpers shared by the tests: a temporary folder that cleans up after itself, writing fixture
// files, and running the cuberelief binary with its output captured.
#pragma once
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

namespace cr::test {

// A random bit generator that costs nothing to seed, so every iteration can be reseeded from its
// own index (a failure then names an input that reruns alone). SplitMix64 (Steele et al. 2014).
struct SplitMix64 {
  using result_type = uint64_t;
  uint64_t state;
  explicit SplitMix64(uint64_t seed) : state(seed) {}
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type(0); }
  result_type operator()() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
};

// A fresh folder under the system temporary folder, removed with everything in it at the end
// of the scope.
class TempDir {
 public:
  TempDir() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "cuberelief-test-XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed for " + pattern);
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// Writes `bytes` to `path` (binary, no newline translation) and returns the path.
inline std::string writeFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) throw std::runtime_error("cannot write test fixture " + path);
  return path;
}

inline std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Single quotes for the shell, with embedded quotes escaped.
inline std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct CommandResult {
  int exit_code = -1;  // the process's exit status, or -1 when it did not exit normally
  std::string out;
  std::string err;
};

// Runs `command` through the shell with stdout and stderr captured into files of `scratch`.
inline CommandResult runCommand(const std::string& command, const TempDir& scratch) {
  static int counter = 0;
  const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const std::string outPath = scratch.file("stdout-" + tag),
                    errPath = scratch.file("stderr-" + tag);
  const std::string line = command + " >" + shellQuote(outPath) + " 2>" + shellQuote(errPath);
  const int status = std::system(line.c_str());
  CommandResult r;
  r.exit_code = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
  r.out = readFile(outPath);
  r.err = readFile(errPath);
  return r;
}

}  // namespace cr::test
