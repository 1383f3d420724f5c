// SPDX-License-Identifier: MIT
#include <cuberelief/util/fileutil.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include <unistd.h>

#include <cuberelief/util/error.h>

namespace cr {

namespace fs = std::filesystem;

namespace {

std::string temporaryNameFor(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const fs::path p(path);
  // Same folder (rename is atomic only within a file system), same extension (writers that pick
  // the format from the extension still pick the right one).
  // Appended piecewise: GCC 12 warns falsely (-Wrestrict, GCC bug 105329) on "literal" + string.
  std::string stem(".");
  stem += p.stem().string();
  stem += ".tmp";
  stem += std::to_string(::getpid());
  stem += '-';
  stem += std::to_string(counter++);
  return (p.parent_path() / (stem + p.extension().string())).string();
}

void renameInto(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error(ExitCode::OutputError, path + ": cannot write (" + ec.message() + ")");
  }
}

}  // namespace

void writeFileAtomic(const std::string& path, const std::string& bytes) {
  writeFileAtomicWith(path, [&](const std::string& tmp) {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f)
      throw Error(ExitCode::OutputError, path + ": cannot write (" + std::strerror(errno) + ")");
    const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    const int err = errno;
    if (std::fclose(f) != 0 || !ok)
      throw Error(ExitCode::OutputError, path + ": write failed (" + std::strerror(err) + ")");
  });
}

void writeFileAtomicWith(const std::string& path,
                         const std::function<void(const std::string&)>& write) {
  const std::string tmp = temporaryNameFor(path);
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  if (!fs::exists(tmp, ec))
    throw Error(ExitCode::OutputError, path + ": the writer produced no file");
  renameInto(tmp, path);
}

std::string readFileBytes(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw Error(ExitCode::BadInput, path + ": cannot open (" + std::strerror(errno) + ")");
  std::string bytes;
  constexpr size_t kReadChunk = size_t(1) << 20;
  for (;;) {
    const size_t old = bytes.size();
    bytes.resize(old + kReadChunk);
    const size_t n = std::fread(bytes.data() + old, 1, kReadChunk, f.get());
    bytes.resize(old + n);
    if (n < kReadChunk) break;
  }
  if (std::ferror(f.get()))
    throw Error(ExitCode::BadInput, path + ": read failed (" + std::strerror(errno) + ")");
  return bytes;
}

void ensureDirectory(const std::string& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec || !fs::is_directory(path))
    throw Error(ExitCode::OutputError, path + ": cannot create output folder (" +
                                           (ec ? ec.message() : "not a folder") + ")");
}

std::string lowerExtension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  if (!e.empty() && e[0] == '.') e.erase(0, 1);
  std::transform(e.begin(), e.end(), e.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

}  // namespace cr
