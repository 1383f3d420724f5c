// SPDX-License-Identifier: MIT
// cuberelief export-maps: a .ccr file's distance, normal and color maps as image atlases, for
// people (PNG) and for programs (EXR, float), with an index of which tile is which cell and face.
//
// ATLAS LAYOUT (the same for every file written)
// - Layer l (one domain face, representation.h) is the T x T tile at column l % C, row l / C, with
//   C = ceil(sqrt(L)) columns and ceil(L / C) rows: a near-square image of C T x rows T pixels.
// - Texel (i, j) of a layer (shaders/projection.glsl: u = (i + 0.5) / T, v = (j + 0.5) / T) is
//   pixel (C_l T + i, R_l T + j). Image rows go down, so v grows downwards in a viewer.
// - maps.json lists every tile: layer, column, row, pixel origin, the G cell (linear index, ijk),
//   its face (0..5 and "-x".."+z"), base case and projection kind.
//
// FILES
// - distance.exr, float32: "distance" = the decoded distance in world units (d / L * L * cell
//   size, L the texel's projection-line length), "normalized" = d / L in [0, 1] as stored, and
//   "A" = 1 on texels that hold a surface. Empty texels and pixels outside any tile are NaN in
//   "distance" and "normalized" and 0 in "A": both markers, so either test works. (OpenEXR
//   stores channels sorted by name; read them by name, not by position.)
// - normal.exr, float32: "N.X" "N.Y" "N.Z", the decoded unit normal; NaN where empty.
// - distance.png, 8-bit RGB: grey 255 (1 - d / L), so surfaces near the face are bright; empty
//   texels magenta (255, 0, 255), never a grey; pixels outside any tile black.
// - normal.png, 8-bit RGB: 255 (n + 1) / 2; empty texels and outside pixels black, which no unit
//   normal encodes to.
// - color.png, 8-bit RGBA: the stored sRGB color; alpha 255 on surface texels, 0 on empty texels
//   and outside pixels (every RGB is a valid color, so the mask needs its own channel).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <cuberelief/cells/cases.h>
#include <cuberelief/cells/cells.h>
#include <cuberelief/cells/octahedral.h>
#include <cuberelief/cells/projection.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/representation/codecs.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/image_io.h>
#include "cli_util.h"
#include "commands.h"

namespace cr::cmd {

namespace {

namespace fs = std::filesystem;

struct ExportArgs {
  std::string model;
  std::string out;
};

constexpr int kFaceCount = 6;
constexpr uint8_t kByteMax = 255;
const char* const kFaceNames[kFaceCount] = {"-x", "+x", "-y", "+y", "-z", "+z"};
const char* const kProjectionNames[] = {"perspective", "axial", "planar", "parallel"};

struct Atlas {
  int tile = 0;  // T
  int columns = 0, rows = 0;
  int width() const { return columns * tile; }
  int height() const { return rows * tile; }
  // Index of the pixel holding texel (i, j) of layer l, in a width x height image.
  size_t pixel(uint32_t layer, int i, int j) const {
    const size_t x = size_t(layer % uint32_t(columns)) * size_t(tile) + size_t(i);
    const size_t y = size_t(layer / uint32_t(columns)) * size_t(tile) + size_t(j);
    return y * size_t(width()) + x;
  }
  size_t pixelCount() const { return size_t(width()) * size_t(height()); }
};

Atlas atlasFor(const Representation& rep) {
  Atlas a;
  a.tile = rep.texture_size;
  a.columns = int(std::ceil(std::sqrt(double(rep.layer_count))));
  a.rows = int((rep.layer_count + uint32_t(a.columns) - 1) / uint32_t(a.columns));
  return a;
}

// Which cell and face each layer holds: a cell's domain faces fill its layers from first_layer in
// ascending face order (representation.h).
struct LayerOwner {
  size_t cell = 0;  // index into rep.cells
  int face = 0;
};

std::vector<LayerOwner> layerOwners(const Representation& rep) {
  std::vector<LayerOwner> owners(rep.layer_count);
  for (size_t g = 0; g < rep.cells.size(); ++g) {
    uint32_t layer = rep.cells[g].first_layer;
    for (int f = 0; f < kFaceCount; ++f)
      if (glsl::isDomainFace(rep.cells[g].projection, f)) owners[layer++] = {g, f};
  }
  return owners;
}

void writeMap(const std::string& path, int width, int height,
              const std::vector<std::string>& channels, PixelType type, const void* pixels,
              int alpha_channel) {
  ImageDesc desc;
  desc.width = width;
  desc.height = height;
  desc.channels = channels;
  desc.type = type;
  desc.alphaChannel = alpha_channel;
  if (type == PixelType::Float32) desc.compression = "zip";
  desc.software = "cuberelief export-maps";
  writeImage(path, desc, pixels);
}

uint8_t unitToByte(float x) {
  return uint8_t(std::lround(std::clamp(x, 0.0f, 1.0f) * float(kByteMax)));
}

// The five images of the atlas (FILES above), pixel by pixel.
struct AtlasImages {
  std::vector<float> distance_exr, normal_exr;  // distance, normalized, A; N.X, N.Y, N.Z
  std::vector<uint8_t> distance_png, normal_png, color_png;
};

// The images before any tile: every pixel outside (NaN, A = 0; black, alpha 0).
AtlasImages emptyAtlasImages(size_t n) {
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  AtlasImages im;
  im.distance_exr.assign(n * 3, kNaN);
  im.normal_exr.assign(n * 3, kNaN);
  for (size_t p = 0; p < n; ++p) im.distance_exr[p * 3 + 2] = 0.0f;
  im.distance_png.assign(n * 3, 0);
  im.normal_png.assign(n * 3, 0);
  im.color_png.assign(n * 4, 0);
  return im;
}

// Layer l's texels into its tile of every image.
void fillTile(const Representation& rep, const Atlas& atlas, uint32_t l, const LayerOwner& owner,
              AtlasImages& im) {
  const GreyCellRecord& cell = rep.cells[owner.cell];
  const int T = rep.texture_size;
  for (int j = 0; j < T; ++j)
    for (int i = 0; i < T; ++i) {
      const size_t t = (size_t(l) * size_t(T) + size_t(j)) * size_t(T) + size_t(i);
      const size_t p = atlas.pixel(l, i, j);
      const uint16_t code = rep.distance[t];
      if (code == kDistanceEmpty) {
        im.distance_png[p * 3 + 0] = kByteMax;
        im.distance_png[p * 3 + 2] = kByteMax;
        continue;
      }
      // decodeDistance is the sampler's own inverse (codecs.h), so the export cannot drift
      // from the encoding; d / L is the same decode on a line of length 1.
      const float normalized = decodeDistance(code, 1.0f);
      const float line = glsl::projectionLine(cell.projection, owner.face,
                                              glsl::texelCenterUV(glm::ivec2(i, j), T))
                             .length;
      im.distance_exr[p * 3 + 0] = decodeDistance(code, line) * rep.cell_size;
      im.distance_exr[p * 3 + 1] = normalized;
      im.distance_exr[p * 3 + 2] = 1.0f;
      const uint8_t grey = unitToByte(1.0f - normalized);
      for (int k = 0; k < 3; ++k) im.distance_png[p * 3 + size_t(k)] = grey;

      const glm::vec3 normal = glsl::oct16Unpack(rep.normal[t]);
      for (int k = 0; k < 3; ++k) {
        im.normal_exr[p * 3 + size_t(k)] = normal[k];
        im.normal_png[p * 3 + size_t(k)] = unitToByte(0.5f * (normal[k] + 1.0f));
      }
      const uint32_t rgba = rep.colorCode(t);
      for (int k = 0; k < 3; ++k)
        im.color_png[p * 4 + size_t(k)] = uint8_t((rgba >> (8 * k)) & 0xffu);
      im.color_png[p * 4 + 3] = kByteMax;
    }
}

void writeAtlasImages(const fs::path& dir, const Atlas& atlas, const AtlasImages& im) {
  const int w = atlas.width(), h = atlas.height();
  writeMap((dir / "distance.exr").string(), w, h, {"distance", "normalized", "A"},
           PixelType::Float32, im.distance_exr.data(), 2);
  writeMap((dir / "normal.exr").string(), w, h, {"N.X", "N.Y", "N.Z"}, PixelType::Float32,
           im.normal_exr.data(), -1);
  writeMap((dir / "distance.png").string(), w, h, {"R", "G", "B"}, PixelType::UInt8,
           im.distance_png.data(), -1);
  writeMap((dir / "normal.png").string(), w, h, {"R", "G", "B"}, PixelType::UInt8,
           im.normal_png.data(), -1);
  writeMap((dir / "color.png").string(), w, h, {"R", "G", "B", "A"}, PixelType::UInt8,
           im.color_png.data(), 3);
}

// maps.json's "tiles": which cell and face each tile holds, and where.
nlohmann::json tilesJson(const Representation& rep, const Atlas& atlas,
                         const std::vector<LayerOwner>& owners) {
  const int T = rep.texture_size;
  Grid grid;
  grid.n = rep.grid_n;
  nlohmann::json tiles = nlohmann::json::array();
  for (uint32_t l = 0; l < rep.layer_count; ++l) {
    const GreyCellRecord& cell = rep.cells[owners[l].cell];
    const glm::ivec3 ijk = grid.coords(cell.cell);
    const int column = int(l % uint32_t(atlas.columns)), row = int(l / uint32_t(atlas.columns));
    tiles.push_back({{"layer", l},
                     {"column", column},
                     {"row", row},
                     {"x", column * T},
                     {"y", row * T},
                     {"cell", cell.cell},
                     {"ijk", {ijk.x, ijk.y, ijk.z}},
                     {"face", owners[l].face},
                     {"face_name", kFaceNames[owners[l].face]},
                     {"case", baseCaseName(BaseCase(cell.base_case))},
                     {"projection", kProjectionNames[cell.projection.kind]}});
  }
  return tiles;
}

nlohmann::json mapsIndexJson(const std::string& model, const Representation& rep,
                             const Atlas& atlas, const std::vector<LayerOwner>& owners) {
  return {
      {"model", model},
      {"texture_size", rep.texture_size},
      {"layers", rep.layer_count},
      {"columns", atlas.columns},
      {"rows", atlas.rows},
      {"width", atlas.width()},
      {"height", atlas.height()},
      {"cell_size", rep.cell_size},
      {"texel_to_pixel",
       "texel (i, j) of a tile is pixel (x + i, y + j); v = (j + 0.5) / T grows downwards"},
      {"files",
       {{"distance.exr",
         "float: distance = world units, normalized = d / L in [0,1], A = 1 on surface texels; NaN "
         "where "
         "empty"},
        {"normal.exr", "float: N.X N.Y N.Z unit normal; NaN where empty"},
        {"distance.png", "grey = 255 (1 - d / L); empty texels magenta; outside tiles black"},
        {"normal.png", "RGB = 255 (n + 1) / 2; empty texels black"},
        {"color.png", "sRGB color; alpha 0 on empty texels"}}},
      {"tiles", tilesJson(rep, atlas, owners)},
  };
}

void runExportMaps(const ExportArgs& a) {
  requireImageModule();  // its outputs include images
  const Representation rep = loadRepresentation(a.model);
  if (rep.layer_count == 0)
    throw Error(ExitCode::BadInput,
                a.model + ": has no domain faces, so there are no maps to export");
  ensureDirectory(a.out);

  const Atlas atlas = atlasFor(rep);
  const std::vector<LayerOwner> owners = layerOwners(rep);
  AtlasImages images = emptyAtlasImages(atlas.pixelCount());
  for (uint32_t l = 0; l < rep.layer_count; ++l) fillTile(rep, atlas, l, owners[l], images);
  const fs::path dir(a.out);
  writeAtlasImages(dir, atlas, images);
  writeJsonFile(dir / "maps.json", mapsIndexJson(a.model, rep, atlas, owners));
  const int T = rep.texture_size;
  std::printf(
      "wrote %s/{distance.exr, normal.exr, distance.png, normal.png, color.png, maps.json}: %u "
      "layers "
      "of %dx%d in a %dx%d atlas (%d x %d tiles)\n",
      a.out.c_str(), rep.layer_count, T, T, atlas.width(), atlas.height(), atlas.columns,
      atlas.rows);
}

void describeExportMaps(CLI::App& sub, ExportArgs& args) {
  sub.description("Write a .ccr file's distance, normal and color maps as EXR and PNG atlases");
  addModelFile(sub, args.model);
  addOutputFolder(sub, args.out);
}

}  // namespace

constinit const Command kExportMaps{"export-maps",
                                    defineCommand<runExportMaps, describeExportMaps>};

}  // namespace cr::cmd
