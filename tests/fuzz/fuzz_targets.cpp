// SPDX-License-Identifier: MIT
#include "fuzz_targets.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <map>

#include <unistd.h>

#include <cuberelief/eval/gate.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/reference/scene.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/checksum.h>
#include <cuberelief/util/error.h>

namespace cr::fuzz {

namespace {

// A mesh as `cuberelief build` and `trace-ref` take it: loaded, checked, reported.
void loadMeshFile(const std::string& path) {
  const Mesh mesh = loadMesh(path);
  (void)formatLoadReport(mesh.report);
}

void loadModelFile(const std::string& path) { (void)loadRepresentation(path); }

// The header's CRC after its H bytes, the payload's in the last four (ccr_format.h), where the
// input is long enough to hold them.
void fixModelChecksums(std::string& b) {
  if (b.size() < kCcrPrefixBytes) return;
  uint32_t headerBody = 0;
  std::memcpy(&headerBody, b.data() + kCcrOffsetHeaderSize, 4);
  const size_t headerEnd = kCcrPrefixBytes + size_t(headerBody);
  if (b.size() < headerEnd + kCcrChecksumBytes) return;
  const uint32_t header = crc32(b.data(), headerEnd);
  std::memcpy(b.data() + headerEnd, &header, 4);
  const size_t payload = headerEnd + kCcrChecksumBytes;
  if (b.size() < payload + kCcrChecksumBytes) return;
  const uint32_t body = crc32(b.data() + payload, b.size() - payload - kCcrChecksumBytes);
  std::memcpy(b.data() + b.size() - kCcrChecksumBytes, &body, 4);
}
void loadCameraFile(const std::string& path) { (void)cameraFromJsonFile(path); }
void loadGateFile(const std::string& path) { (void)readGateFile(path); }
// A scene as trace-scene and compare-scene read it, before any of its files is opened (the
// meshes and models are the other targets').
void loadScene(const std::string& path) { (void)loadSceneFile(path); }

constexpr FuzzTarget kTargets[] = {
    {"off", "off", loadMeshFile},
    {"ply", "ply", loadMeshFile},
    {"obj", "obj", loadMeshFile},
    {"stl", "stl", loadMeshFile},
    {"ccr", "ccr", loadModelFile, fixModelChecksums},
    {"camera", "json", loadCameraFile},
    {"gate", "json", loadGateFile},
    {"scene", "json", loadScene},
};

// One input file per process and extension, in TMPDIR (or /tmp), removed at exit.
class InputFiles {
 public:
  ~InputFiles() {
    std::error_code ec;
    for (const auto& [ext, path] : paths_) std::filesystem::remove(path, ec);
  }
  const std::string& path(const std::string& extension) {
    auto it = paths_.find(extension);
    if (it != paths_.end()) return it->second;
    const char* tmp = std::getenv("TMPDIR");
    const std::filesystem::path dir = tmp && *tmp ? tmp : "/tmp";
    const std::string name = "cuberelief-fuzz-" + std::to_string(::getpid()) + "." + extension;
    return paths_.emplace(extension, (dir / name).string()).first->second;
  }

 private:
  std::map<std::string, std::string> paths_;
};

[[noreturn]] void finding(const FuzzTarget& target, const std::string& what) {
  std::fprintf(stderr, "fuzz target %s: %s\n", target.name, what.c_str());
  std::abort();
}

}  // namespace

std::span<const FuzzTarget> fuzzTargets() { return kTargets; }

const FuzzTarget* findFuzzTarget(std::string_view name) {
  for (const FuzzTarget& t : kTargets)
    if (name == t.name) return &t;
  return nullptr;
}

bool runFuzzInput(const FuzzTarget& target, const uint8_t* data, size_t size) {
  static InputFiles files;
  const std::string& path = files.path(target.extension);
  std::string bytes(reinterpret_cast<const char*>(data), size);
  if (target.prepare) target.prepare(bytes);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) finding(target, "cannot write the input file " + path);
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  if (std::fclose(f) != 0 || !written) finding(target, "cannot write the input file " + path);
  try {
    target.load(path);
    return true;
  } catch (const Error& e) {
    if (e.code() != ExitCode::BadInput)
      finding(target, "exit code " + std::to_string(int(e.code())) +
                          " where bad input (3) was due: " + e.what());
  } catch (const std::exception& e) {
    finding(target, std::string("an exception that is not cr::Error escaped: ") + e.what());
  }
  return false;
}

}  // namespace cr::fuzz
