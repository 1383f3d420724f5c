// SPDX-License-Identifier: MIT
// The texture helpers as the relief shader will use them: an integer 3D texture (cell indices) and
// 2D array textures (per-face maps) read with texelFetch, and a float 2D image written with
// imageStore. src/DESIGN.md 4.12 is the point: an integer texture with GL's default min filter
// reads 0 everywhere without an error, so each read here must see the uploaded values.
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include <cuberelief/gl/gl_program.h>
#include <cuberelief/gl/gl_util.h>
#include "gl_test_support.h"

namespace cr {
namespace {

class TextureGLTest : public test::GlTest {};

constexpr glm::ivec3 kVolume(5, 4, 3);
constexpr glm::ivec3 kLayers(6, 5, 7);  // width, height, layers

// One invocation per texel of the volume and of the array (the larger of the two counts).
const char* kFetchShader =
    "layout(local_size_x = 64) in;\n"
    "layout(binding = 0) uniform isampler3D uCells;\n"
    "layout(binding = 1) uniform usampler2DArray uBytes;\n"
    "layout(binding = 2) uniform sampler2DArray uDistances;\n"
    "layout(std430, binding = 0) writeonly buffer OutCells { int cells[]; };\n"
    "layout(std430, binding = 1) writeonly buffer OutBytes { uint bytes[]; };\n"
    "layout(std430, binding = 2) writeonly buffer OutDistances { float distances[]; };\n"
    "uniform ivec3 uVolume;\n"
    "uniform ivec3 uLayers;\n"
    "void main() {\n"
    "  int i = int(gl_GlobalInvocationID.x);\n"
    "  int nv = uVolume.x * uVolume.y * uVolume.z;\n"
    "  int nl = uLayers.x * uLayers.y * uLayers.z;\n"
    "  if (i < nv) {\n"
    "    ivec3 p = ivec3(i % uVolume.x, (i / uVolume.x) % uVolume.y, i / (uVolume.x * "
    "uVolume.y));\n"
    "    cells[i] = texelFetch(uCells, p, 0).r;\n"
    "  }\n"
    "  if (i < nl) {\n"
    "    ivec3 p = ivec3(i % uLayers.x, (i / uLayers.x) % uLayers.y, i / (uLayers.x * "
    "uLayers.y));\n"
    "    bytes[i] = texelFetch(uBytes, p, 0).r;\n"
    "    distances[i] = texelFetch(uDistances, p, 0).r;\n"
    "  }\n"
    "}\n";

TEST_F(TextureGLTest, IntegerAndArrayTexturesReadBackInAShader) {
  const int nv = kVolume.x * kVolume.y * kVolume.z;
  const int nl = kLayers.x * kLayers.y * kLayers.z;
  std::vector<int32_t> cells(nv);
  for (int i = 0; i < nv; ++i) cells[i] = i % 3 == 0 ? -1 : 1000 + i;  // -1: an empty cell
  std::vector<uint8_t> bytes(nl);
  std::vector<uint16_t> distances(nl);
  for (int i = 0; i < nl; ++i) {
    bytes[i] = uint8_t(i * 7 + 1);
    distances[i] = uint16_t(i * 257 + 3);  // unorm16, like the stored distances
  }
  // Odd widths: R8 and R16 rows are not multiples of 4 bytes (the helper's unpack alignment).
  GlTexture volume = GlTexture::create3D(GL_R32I, kVolume.x, kVolume.y, kVolume.z);
  volume.upload(GL_RED_INTEGER, GL_INT, cells.data());
  GlTexture byteLayers = GlTexture::create2DArray(GL_R8UI, kLayers.x, kLayers.y, kLayers.z);
  byteLayers.upload(GL_RED_INTEGER, GL_UNSIGNED_BYTE, bytes.data());
  GlTexture distanceLayers = GlTexture::create2DArray(GL_R16, kLayers.x, kLayers.y, kLayers.z);
  distanceLayers.upload(GL_RED, GL_UNSIGNED_SHORT, distances.data());
  EXPECT_EQ(volume.size(), kVolume);
  EXPECT_EQ(byteLayers.target(), static_cast<GLenum>(GL_TEXTURE_2D_ARRAY));

  GlProgram program =
      buildProgram("texture fetch", {{GL_COMPUTE_SHADER, {{"texture_fetch.comp", kFetchShader}}}});
  volume.bindUnit(0);
  byteLayers.bindUnit(1);
  distanceLayers.bindUnit(2);
  GlBuffer outCells(nv * sizeof(int32_t));
  GlBuffer outBytes(nl * sizeof(uint32_t));
  GlBuffer outDistances(nl * sizeof(float));
  outCells.bindBase(GL_SHADER_STORAGE_BUFFER, 0);
  outBytes.bindBase(GL_SHADER_STORAGE_BUFFER, 1);
  outDistances.bindBase(GL_SHADER_STORAGE_BUFFER, 2);
  program.use();
  program.setUniform("uVolume", kVolume);
  program.setUniform("uLayers", kLayers);
  dispatchCompute(workGroupsFor(glm::uvec3(std::max(nv, nl), 1, 1), program.computeLocalSize()));

  std::vector<int32_t> gotCells = outCells.download<int32_t>(nv);
  std::vector<uint32_t> gotBytes = outBytes.download<uint32_t>(nl);
  std::vector<float> gotDistances = outDistances.download<float>(nl);
  for (int i = 0; i < nv; ++i) ASSERT_EQ(gotCells[i], cells[i]) << "cell texel " << i;
  for (int i = 0; i < nl; ++i) {
    ASSERT_EQ(gotBytes[i], bytes[i]) << "R8UI texel " << i;
    // unorm16 -> float is c / 65535 to within GL's conversion rounding.
    ASSERT_NEAR(gotDistances[i], distances[i] / 65535.0f, 1e-6f) << "R16 texel " << i;
  }
  // The download helper returns the same bytes without a shader.
  std::vector<int32_t> readBack(nv);
  volume.download(GL_RED_INTEGER, GL_INT, readBack.data(), readBack.size() * sizeof(int32_t));
  EXPECT_EQ(readBack, cells);
}

TEST_F(TextureGLTest, ComputeWritesAFloatImage) {
  constexpr int kW = 7, kH = 3;
  GlTexture image = GlTexture::create2D(GL_RGBA32F, kW, kH);
  GlProgram program = buildProgram(
      "image store", {{GL_COMPUTE_SHADER,
                       {{"image_store.comp",
                         "layout(local_size_x = 8, local_size_y = 8) in;\n"
                         "layout(rgba32f, binding = 0) writeonly uniform image2D uImage;\n"
                         "void main() {\n"
                         "  ivec2 p = ivec2(gl_GlobalInvocationID.xy);\n"
                         "  if (any(greaterThanEqual(p, imageSize(uImage)))) return;\n"
                         "  imageStore(uImage, p, vec4(p, 0.5, 1.0));\n"
                         "}\n"}}}});
  image.bindImage(0, GL_WRITE_ONLY);
  program.use();
  dispatchCompute(workGroupsFor(glm::uvec3(kW, kH, 1), program.computeLocalSize()));
  std::vector<glm::vec4> pixels(kW * kH);
  image.download(GL_RGBA, GL_FLOAT, pixels.data(), pixels.size() * sizeof(glm::vec4));
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      ASSERT_EQ(pixels[y * kW + x], glm::vec4(x, y, 0.5f, 1.0f)) << x << "," << y;
}

TEST_F(TextureGLTest, MisuseIsAClearError) {
  // src/DESIGN.md 4.12 made impossible: a linear filter would make an integer texture incomplete.
  EXPECT_THROW(GlTexture::create3D(GL_R32I, 2, 2, 2, GL_LINEAR), Error);
  EXPECT_THROW(GlTexture::create2DArray(GL_R16, 2, 2, 2, GL_LINEAR_MIPMAP_LINEAR), Error);
  EXPECT_NO_THROW(GlTexture::create2DArray(GL_R16, 2, 2, 2, GL_LINEAR));
  EXPECT_THROW(GlTexture::create3D(GL_R32I, 0, 2, 2), Error);
  GLint maxLayers = 0;
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &maxLayers);
  try {
    GlTexture::create2DArray(GL_R16, 4, 4, maxLayers + 1, GL_NEAREST, "distance maps");
    ADD_FAILURE() << "no error for " << maxLayers + 1 << " layers";
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("GL_MAX_ARRAY_TEXTURE_LAYERS"), std::string::npos) << m;
    EXPECT_NE(m.find("distance maps"), std::string::npos) << m;
  }
  GlTexture t = GlTexture::create3D(GL_R32I, 2, 2, 2);
  int32_t value = 0;
  EXPECT_THROW(t.upload(GL_RED_INTEGER, GL_INT, &value, glm::ivec3(1), glm::ivec3(2)), Error);
  EXPECT_TRUE(isIntegerFormat(GL_R8UI) && isIntegerFormat(GL_RGBA32I));
  EXPECT_FALSE(isIntegerFormat(GL_R16) || isIntegerFormat(GL_RGBA32F));
}

}  // namespace
}  // namespace cr
