// SPDX-License-Identifier: MIT
#include <cuberelief/util/image_io.h>

#include <filesystem>
#include <mutex>

#include <dlfcn.h>

#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include "oiio/oiio_module.h"

namespace cr {

namespace {

namespace fs = std::filesystem;

constexpr const char* kModuleName = "libcuberelief_oiio.so";
// Room for OpenImageIO's error text.
constexpr size_t kErrorBytes = 2048;

struct Module {
  std::string path;
  CubereliefOiioWriteFn write = nullptr;
  CubereliefOiioReadFn read = nullptr;
};

// The places the module may be: the environment's choice alone where it makes one (a wrong path
// there is an error, not a reason to load another module); else, in order, beside the executable
// as installed (bin/ and lib/cuberelief/ under one prefix), the build tree that compiled this
// file, the install tree it was configured for.
std::vector<std::string> candidates() {
  std::vector<std::string> c;
  if (const char* env = std::getenv("CUBERELIEF_OIIO_MODULE"); env && *env) return {env};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec)
    c.push_back((exe.parent_path() / ".." / CUBERELIEF_INSTALL_LIBDIR / "cuberelief" / kModuleName)
                    .lexically_normal()
                    .string());
  c.emplace_back(CUBERELIEF_OIIO_MODULE_BUILD_PATH);
  c.emplace_back(CUBERELIEF_OIIO_MODULE_INSTALL_PATH);
  return c;
}

const Module& module() {
  static Module m;
  static std::once_flag once;
  static std::string failure;
  std::call_once(once, [] {
    std::string tried;
    for (const std::string& path : candidates()) {
      std::error_code ec;
      if (!fs::exists(path, ec)) {
        tried += "\n  " + path + " (no such file)";
        continue;
      }
      void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!handle) {
        const char* why = ::dlerror();
        tried += "\n  " + path + " (" + (why ? why : "dlopen failed") + ")";
        continue;
      }
      auto abi = reinterpret_cast<CubereliefOiioAbiFn>(::dlsym(handle, "cuberelief_oiio_abi"));
      if (!abi || abi() != CUBERELIEF_OIIO_ABI) {
        tried += "\n  " + path + " (another version of the module)";
        ::dlclose(handle);
        continue;
      }
      m.path = path;
      m.write = reinterpret_cast<CubereliefOiioWriteFn>(::dlsym(handle, "cuberelief_oiio_write"));
      m.read = reinterpret_cast<CubereliefOiioReadFn>(::dlsym(handle, "cuberelief_oiio_read"));
      if (m.write && m.read) return;  // kept loaded for the process's life
      tried += "\n  " + path + " (lacks the module's functions)";
      m = Module();
      ::dlclose(handle);
    }
    failure = "cannot load the OpenImageIO module " + std::string(kModuleName) +
              ", which reads and writes images; looked for it at:" + tried +
              "\n(set CUBERELIEF_OIIO_MODULE to its path, or reinstall cuberelief)";
  });
  if (!m.write) throw Error(ExitCode::Failure, failure);
  return m;
}

}  // namespace

int FloatImage::channelIndex(const std::string& name) const {
  for (size_t c = 0; c < channels.size(); ++c)
    if (channels[c] == name) return int(c);
  return -1;
}

std::string imageModulePath() { return module().path; }

void requireImageModule() { module(); }

void writeImage(const std::string& path, const ImageDesc& desc, const void* pixels) {
  const Module& m = module();
  std::vector<const char*> names;
  for (const std::string& n : desc.channels) names.push_back(n.c_str());
  CubereliefImageDesc d{};
  d.width = desc.width;
  d.height = desc.height;
  d.channels = int(desc.channels.size());
  d.is_float = desc.type == PixelType::Float32 ? 1 : 0;
  d.names = names.data();
  d.alpha_channel = desc.alphaChannel;
  d.compression = desc.compression.empty() ? nullptr : desc.compression.c_str();
  d.software = desc.software.empty() ? nullptr : desc.software.c_str();
  writeFileAtomicWith(path, [&](const std::string& tmp) {
    char error[kErrorBytes] = {};
    if (m.write(tmp.c_str(), &d, pixels, error, sizeof error) != 0)
      throw Error(ExitCode::OutputError, path + ": " + error);
  });
}

FloatImage readImage(const std::string& path) {
  const Module& m = module();
  FloatImage image;
  auto buffer = [](void* context, int width, int height, int channels,
                   const char* const* names) -> float* {
    auto* im = static_cast<FloatImage*>(context);
    if (width <= 0 || height <= 0 || channels <= 0) return nullptr;
    im->width = width;
    im->height = height;
    im->channels.assign(names, names + channels);
    im->pixels.assign(size_t(width) * size_t(height) * size_t(channels), 0.0f);
    return im->pixels.data();
  };
  char error[kErrorBytes] = {};
  if (m.read(path.c_str(), &image, buffer, error, sizeof error) != 0)
    throw Error(ExitCode::BadInput, path + ": " + error);
  return image;
}

}  // namespace cr
