// SPDX-License-Identifier: MIT
// Images (EXR, PNG, any format OpenImageIO knows by the extension), through the OpenImageIO
// module (src/util/oiio/oiio_module.h), loaded the first time an image is written or read, so that
// a process that writes none never loads OpenImageIO and the 230 libraries it brings.
#pragma once
#include <string>
#include <vector>

namespace cr {

enum class PixelType { Float32, UInt8 };

struct ImageDesc {
  int width = 0;
  int height = 0;
  std::vector<std::string> channels;  // one name per channel
  PixelType type = PixelType::Float32;
  int alphaChannel = -1;    // index of the alpha channel, or -1
  std::string compression;  // e.g. "zip" for EXR; empty for the format's default
  std::string software;     // the file's Software attribute; empty for none
};

// Writes width * height pixels of the channels, interleaved, atomically (writeFileAtomicWith).
// Throws cr::Error(OutputError) naming the file and the cause, or cr::Error(Failure) where the
// module cannot be loaded.
void writeImage(const std::string& path, const ImageDesc& desc, const void* pixels);

struct FloatImage {
  int width = 0;
  int height = 0;
  std::vector<std::string> channels;
  std::vector<float> pixels;  // width * height * channels.size(), interleaved
  // Index of the named channel, or -1.
  int channelIndex(const std::string& name) const;
};

// Reads an image as floats. Throws cr::Error(BadInput) naming the file and the cause.
FloatImage readImage(const std::string& path);

// Where the OpenImageIO module was found, loading it; throws cr::Error(Failure) listing where it
// was looked for: CUBERELIEF_OIIO_MODULE alone where set, else beside the executable, then the
// build and install trees.
std::string imageModulePath();

// Loads the module, so that a command that will write images fails at its start, before any long
// work, where it cannot. Throws as imageModulePath.
void requireImageModule();

}  // namespace cr
