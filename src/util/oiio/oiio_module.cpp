// SPDX-License-Identifier: MIT
// The OpenImageIO module (libcuberelief_oiio.so): the only code that links OpenImageIO, loaded by
// src/util/image_io.cpp the first time an image is written or read. Debian's OpenImageIO brings
// about 230 shared libraries with it (OpenCV, FFmpeg, GDAL, GStreamer, ...), whose loading and
// relocation took 0.34 s before main() of every process that linked it; most commands write no
// image. A plain C interface, so that nothing but these functions crosses the boundary.
#include <algorithm>
#include <cstddef>
#include <cstring>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

#include "oiio_module.h"

namespace {

void setError(char* error, size_t size, const std::string& what) {
  if (!error || size == 0) return;
  const size_t n = std::min(size - 1, what.size());
  std::memcpy(error, what.data(), n);
  error[n] = '\0';
}

}  // namespace

extern "C" {

int cuberelief_oiio_abi() { return CUBERELIEF_OIIO_ABI; }

int cuberelief_oiio_write(const char* path, const CubereliefImageDesc* desc, const void* pixels,
                          char* error, size_t errorSize) {
  const OIIO::TypeDesc type = desc->is_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8;
  OIIO::ImageSpec spec(desc->width, desc->height, desc->channels, type);
  if (desc->names) {
    spec.channelnames.clear();
    for (int c = 0; c < desc->channels; ++c) spec.channelnames.emplace_back(desc->names[c]);
  }
  spec.alpha_channel = desc->alpha_channel;
  if (desc->compression) spec.attribute("compression", desc->compression);
  if (desc->software) spec.attribute("Software", desc->software);
  auto out = OIIO::ImageOutput::create(path);
  if (!out) {
    setError(error, errorSize, "no image writer (" + OIIO::geterror() + ")");
    return -1;
  }
  if (!out->open(path, spec) || !out->write_image(type, pixels) || !out->close()) {
    setError(error, errorSize, "cannot write image (" + out->geterror() + ")");
    return -1;
  }
  return 0;
}

int cuberelief_oiio_read(const char* path, void* context, CubereliefImageBuffer buffer, char* error,
                         size_t errorSize) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) {
    setError(error, errorSize, "cannot open image (" + OIIO::geterror() + ")");
    return -1;
  }
  const OIIO::ImageSpec& spec = in->spec();
  std::vector<const char*> names;
  for (const std::string& n : spec.channelnames) names.push_back(n.c_str());
  float* pixels = buffer(context, spec.width, spec.height, spec.nchannels, names.data());
  if (!pixels) {
    setError(error, errorSize, "no memory for the image");
    return -1;
  }
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels)) {
    setError(error, errorSize, "cannot read image (" + in->geterror() + ")");
    return -1;
  }
  return 0;
}

}  // extern "C"
