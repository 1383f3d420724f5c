// SPDX-License-Identifier: MIT
#include <cuberelief/gpu/mesh_raster.h>

#include <algorithm>
#include <chrono>
#include <climits>

#include <cuberelief/cells/octahedral.h>
#include <cuberelief/lod/distance_lod.h>
#include <cuberelief/representation/codecs.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/glsl_compat.h>
#include <cuberelief/util/stopwatch.h>

namespace cr {

namespace glsl {
#include "mesh_raster_layout.glsl"
}  // namespace glsl

namespace {

using Clock = std::chrono::steady_clock;

// The warm-up's image side: a few fragments of every triangle kind make the driver compile all.
constexpr int kWarmUpImageSide = 16;
// The warm-up draws this many groups of the list: the driver compiles the shaders at the first
// draw whatever its size, and the whole draw would be a frame's time (seconds at level 0).
constexpr uint64_t kWarmUpGroups = 4096;

// GL_RGB10_A2 texel of a unit normal, n * 0.5 + 0.5 on 10 bits (1023 steps: an angle error below
// 0.1 degrees); an empty texel is the zero vector, so bilinear filtering sums the stored normals
// only (the shader normalizes).
uint32_t packNormal10(const glm::vec3& n) {
  const glm::uvec3 q = glm::uvec3(glm::round(glm::clamp(n * 0.5f + 0.5f, 0.0f, 1.0f) * 1023.0f));
  return q.x | q.y << 10 | q.z << 20 | 3u << 30;
}

}  // namespace

MeshRasterBackend::MeshRasterBackend(GlContext& /*context: current, as the constructor needs*/,
                                     const Representation& rep, ReliefGpuBackend& relief, int lod)
    : relief_(relief) {
  const int levels = maxDistanceLevels(rep);
  if (lod < 0 || lod >= levels)
    throw Error(ExitCode::Usage,
                "--lod " + std::to_string(lod) + " is out of range: this model's " +
                    std::to_string(rep.texture_size) + "^2 maps have levels 0.." +
                    std::to_string(levels - 1) + " (sizes " + std::to_string(rep.texture_size) +
                    " down to " + std::to_string(distanceLevelSize(rep.texture_size, levels - 1)) +
                    ").");
  const std::vector<DistanceLevel> chain = buildDistanceLevels(rep, lod + 1);
  const DistanceLevel& level = chain.back();
  level_ = lod;
  level_size_ = level.size;
  distance_layers_ = rep.distanceLayerCount();
  grid_lo_ = rep.grid_lo;
  grid_side_ = rep.cell_size * float(rep.grid_n);
  level_distance_ = level.distance;
  uploadGroups();
  // The level's codes, read by relief_storage.glsl's buffer functions at uMapSize = the level's
  // size.
  distance_ = makeCode16Buffer(level.distance, "mesh raster distance level");
  normal_codes_ = makeCode16Buffer(level.normal, "mesh raster normal level");
  distance_texture_ = GlTexture::createBuffer(GL_R16UI, distance_, "mesh raster distance level");
  normal_code_texture_ =
      GlTexture::createBuffer(GL_R16UI, normal_codes_, "mesh raster normal level");
  std::vector<glm::uvec4> layers;
  for (const DistanceLayerInfo& li : distanceLayerInfo(rep))
    layers.emplace_back(li.face_layer, li.grey, uint32_t(li.face), uint32_t(li.crossing));
  if (layers.empty()) layers.emplace_back(0u);
  layers_ = GlBuffer::fromSpan(std::span<const glm::uvec4>(layers), GL_DYNAMIC_STORAGE_BIT,
                               "mesh raster layers");
  counter_ = GlBuffer(sizeof(uint32_t), nullptr, GL_DYNAMIC_STORAGE_BIT, "mesh raster triangles");

  // Level 0's normals and colors, filtered by the hardware at the fragment's uv, tiled as the
  // relief maps are where the layers outnumber the array's slices (the fragment clamps uv half a
  // texel inside its tile, so the filter reads no neighbouring tile).
  const int T = rep.texture_size;
  tiling_ = mapTiling(distance_layers_, T, "mesh raster");
  normal_map_ = GlTexture::create2DArray(GL_RGB10_A2, tiling_.width, tiling_.height, tiling_.slices,
                                         GL_LINEAR, "mesh normal map");
  // Without color maps every crossing has the uniform color: a one-texel map, left unread.
  const bool colors = rep.hasColorMaps();
  const int colorSlices =
      int((std::max<uint32_t>(rep.layer_count, 1) + (1u << tiling_.shift_slice) - 1) >>
          tiling_.shift_slice);
  color_map_ =
      colors ? GlTexture::create2DArray(GL_SRGB8_ALPHA8, tiling_.width, tiling_.height, colorSlices,
                                        GL_LINEAR, "mesh color map")
             : GlTexture::create2DArray(GL_SRGB8_ALPHA8, 1, 1, 1, GL_LINEAR, "mesh color map");
  const size_t per = rep.texelsPerLayer();
  std::vector<uint32_t> packed(per);
  for (uint32_t l = 0; l < distance_layers_; ++l) {
    for (size_t i = 0; i < per; ++i) {
      const size_t k = l * per + i;
      packed[i] = rep.distance[k] == kDistanceEmpty
                      ? packNormal10(glm::vec3(0.0f))
                      : packNormal10(glsl::oct16Unpack(rep.normal[k]));
    }
    const glm::ivec3 at = tiling_.origin(l, T);
    normal_map_.upload(GL_RGBA, GL_UNSIGNED_INT_2_10_10_10_REV, packed.data(), at,
                       glm::ivec3(T, T, 1));
    if (colors && l < rep.layer_count)  // R in the low byte: the bytes are RGBA in memory
      color_map_.upload(GL_RGBA, GL_UNSIGNED_BYTE, rep.color.data() + l * per, at,
                        glm::ivec3(T, T, 1));
  }

  std::vector<std::string> vertex = {
      "projection.glsl",     "octahedral.glsl",   "map_codes.glsl",          "relief_layout.glsl",
      "relief_storage.glsl", "relief_trace.glsl", "mesh_raster_layout.glsl", "mesh_raster.vert"};
  program_ =
      buildEmbeddedProgram("mesh raster",
                           {{GL_VERTEX_SHADER, vertex},
                            {GL_GEOMETRY_SHADER, {"mesh_raster_layout.glsl", "mesh_raster.geom"}},
                            {GL_FRAGMENT_SHADER, {"mesh_raster_layout.glsl", "mesh_raster.frag"}}},
                           {{"RELIEF_MAPS_IN_BUFFERS", ""}});
  program_.setUniform("uGridLo", rep.grid_lo);
  program_.setUniform("uCellSize", rep.cell_size);
  program_.setUniform("uGridN", rep.grid_n);
  program_.setUniform("uMapSize", level_size_);
  program_.setUniform("uMeshMapSize", T);
  program_.setUniform("uMeshTileShiftX", tiling_.shift_x);
  program_.setUniform("uMeshTileShiftSlice", tiling_.shift_slice);
  program_.setUniform("uMeshColorMaps", colors ? 1 : 0);
  program_.setUniform("uMeshUniformColor", glm::vec3(decodeColorSrgb8(rep.uniform_color)));
  glCreateVertexArrays(1, vertex_array_.out());
  checkGlError("uploading the mesh raster's maps");
}

MeshRasterBackend::~MeshRasterBackend() = default;

void MeshRasterBackend::setBorderGroups(bool on) {
  if (on == border_) return;
  border_ = on;
  uploadGroups();
}

void MeshRasterBackend::uploadGroups() {
  // The groups with three or more crossings (fewer make no triangle: mesh_raster.vert), corner k
  // of a group at texel k - 1 with border groups, clamped to the map.
  const int S = level_size_, b = border_ ? 1 : 0, side = S - 1 + 2 * b;
  std::vector<glm::uvec2> groups;
  const size_t perLayer = size_t(S) * size_t(S);
  for (uint32_t l = 0; l < distance_layers_; ++l) {
    const uint16_t* codes = level_distance_.data() + l * perLayer;
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) {
        int full = 0;
        for (int c = 0; c < 4; ++c) {
          const int i = std::clamp(x + c % 2 - b, 0, S - 1),
                    j = std::clamp(y + c / 2 - b, 0, S - 1);
          full += codes[size_t(j) * size_t(S) + size_t(i)] != kDistanceEmpty ? 1 : 0;
        }
        if (full >= 3) groups.emplace_back(l, uint32_t(x) | uint32_t(y) << 16);
      }
  }
  group_count_ = groups.size();
  if (vertexCount() > uint64_t(INT_MAX))
    throw Error(ExitCode::Failure,
                "The mesh raster of " + std::to_string(distance_layers_) + " map layers at " +
                    std::to_string(level_size_) + "^2 texels is " + std::to_string(vertexCount()) +
                    " vertices, more than one draw can count; use a coarser --lod.");
  if (groups.empty()) groups.emplace_back(0u);  // a zero-size buffer cannot be bound
  groups_ = GlBuffer::fromSpan(std::span<const glm::uvec2>(groups), GL_DYNAMIC_STORAGE_BIT,
                               "mesh raster groups");
}

size_t MeshRasterBackend::gpuBytes() const {
  const size_t pixels = size_t(framebuffer_size_.x) * size_t(framebuffer_size_.y);
  const glm::ivec3 n = normal_map_.size(), c = color_map_.size();
  return distance_.size() + normal_codes_.size() + layers_.size() + counter_.size() +
         groups_.size() + size_t(n.x) * size_t(n.y) * size_t(n.z) * 4 +
         size_t(c.x) * size_t(c.y) * size_t(c.z) * 4 +
         pixels * (3 * 16 + 4);  // three RGBA32F attachments and the 32F depth buffer
}

const char* MeshRasterBackend::lastPathName() const {
  return raster_last_ ? kMeshRasterPathName : primaryPathName(relief_.lastTiming().path);
}

void MeshRasterBackend::trace(std::span<const Ray> rays, std::span<Hit> hits,
                              const BatchHints& hints) {
  if (camera_ && hints.coherent && hints.image_width == camera_->width &&
      relief_.isCameraImage(*camera_, rays)) {
    rasterize(*camera_, hits);
    return;
  }
  relief_.trace(rays, hits, hints);
  raster_last_ = false;
}

double MeshRasterBackend::warmUp() {
  const Clock::time_point t0 = Clock::now();
  const ReliefGpuTiming timing = raster_timing_;
  const uint64_t triangles = last_triangles_;
  relief_.warmUp(false);
  // The grid seen along a diagonal, as the relief backend's warm-up looks at it.
  const glm::vec3 center = grid_lo_ + glm::vec3(0.5f * grid_side_);
  Camera camera;
  camera.target = center;
  camera.eye = center + glm::vec3(2.0f * grid_side_);
  camera.width = camera.height = kWarmUpImageSide;
  std::vector<Hit> hits(size_t(kWarmUpImageSide) * kWarmUpImageSide);
  const uint64_t groups = group_count_;
  group_count_ = std::min<uint64_t>(group_count_, kWarmUpGroups);
  rasterize(camera, hits);
  group_count_ = groups;
  if (camera_) ensureFramebuffer(camera_->width, camera_->height);
  raster_timing_ = timing;
  last_triangles_ = triangles;
  return secondsSince(t0);
}

void MeshRasterBackend::ensureFramebuffer(int width, int height) {
  if (framebuffer_ && framebuffer_size_ == glm::ivec2(width, height)) return;
  framebuffer_.reset();
  framebuffer_size_ = glm::ivec2(0);
  GlTexture* targets[3] = {&position_target_, &normal_target_, &color_target_};
  const int attachments[3] = {glsl::kMeshPositionAttachment, glsl::kMeshNormalAttachment,
                              glsl::kMeshColorAttachment};
  GLenum buffers[3];
  glCreateFramebuffers(1, framebuffer_.out());
  for (int i = 0; i < 3; ++i) {
    *targets[i] = GlTexture::create2D(GL_RGBA32F, width, height, GL_NEAREST, "mesh raster target");
    buffers[i] = GLenum(GL_COLOR_ATTACHMENT0 + attachments[i]);
    glNamedFramebufferTexture(framebuffer_.get(), buffers[i], targets[i]->id(), 0);
  }
  depth_target_ =
      GlTexture::create2D(GL_DEPTH_COMPONENT32F, width, height, GL_NEAREST, "mesh raster depth");
  glNamedFramebufferTexture(framebuffer_.get(), GL_DEPTH_ATTACHMENT, depth_target_.id(), 0);
  glNamedFramebufferDrawBuffers(framebuffer_.get(), 3, buffers);
  const GLenum status = glCheckNamedFramebufferStatus(framebuffer_.get(), GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    throw Error(ExitCode::Failure, "The mesh raster's framebuffer of " + std::to_string(width) +
                                       "x" + std::to_string(height) + " is incomplete (status " +
                                       std::to_string(status) + ").");
  framebuffer_size_ = glm::ivec2(width, height);
}

void MeshRasterBackend::rasterize(const Camera& camera, std::span<Hit> hits) {
  const int w = camera.width, h = camera.height;
  const size_t pixels = size_t(w) * size_t(h);
  if (hits.size() != pixels)
    throw Error(ExitCode::Failure, "The mesh raster needs one hit slot per pixel.");
  const Clock::time_point t0 = Clock::now();
  ReliefGpuTiming timing;
  timing.rays = pixels;
  timing.batches = 1;
  timing.path = PrimaryPath::Fragment;  // a raster; lastPathName() says which
  ensureFramebuffer(w, h);

  const ImageProjection view = imageProjection(camera, grid_lo_, grid_side_, grid_side_);
  counter_.clearToZero();
  beginHitPass(
      framebuffer_.get(), glm::ivec2(w, h),
      {glsl::kMeshPositionAttachment, glsl::kMeshNormalAttachment, glsl::kMeshColorAttachment});
  glDisable(GL_CULL_FACE);  // the triangles' winding is arbitrary: both sides are surface
  program_.use();
  program_.setUniform("uViewProjection", view.view_projection);
  program_.setUniform("uEye", camera.eye);
  program_.setUniform("uDepthScale", 1.0f / view.far);
  program_.setUniform("uBorder", border_ ? 1 : 0);
  program_.setUniform("uCountTriangles", count_triangles_ ? 1 : 0);
  relief_.bindRepresentation();  // the cell records (and the relief's own maps, rebound below)
  distance_texture_.bindUnit(GLuint(glsl::kReliefDistanceUnit));
  normal_code_texture_.bindUnit(GLuint(glsl::kReliefNormalUnit));
  layers_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kMeshLayerBinding));
  groups_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kMeshGroupBinding));
  counter_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kMeshCounterBinding));
  normal_map_.bindUnit(GLuint(glsl::kMeshNormalUnit));
  color_map_.bindUnit(GLuint(glsl::kMeshColorUnit));
  glBindVertexArray(vertex_array_.get());
  GlTimerQuery timer;
  const Clock::time_point drawn = Clock::now();
  timer.begin();
  if (vertexCount() > 0) glDrawArrays(GL_LINES_ADJACENCY, 0, GLsizei(vertexCount()));
  timer.end();
  ++timing.dispatches;
  glBindVertexArray(0);
  glDisable(GL_DEPTH_TEST);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT |
                  GL_FRAMEBUFFER_BARRIER_BIT);
  GlFence().wait("the mesh raster's " + std::to_string(w) + "x" + std::to_string(h) + " image");
  timing.device_seconds = secondsSince(drawn);

  read_positions_.resize(pixels);
  read_normals_.resize(pixels);
  read_colors_.resize(pixels);
  position_target_.download(GL_RGBA, GL_FLOAT, read_positions_.data(), pixels * sizeof(glm::vec4));
  normal_target_.download(GL_RGBA, GL_FLOAT, read_normals_.data(), pixels * sizeof(glm::vec4));
  color_target_.download(GL_RGBA, GL_FLOAT, read_colors_.data(), pixels * sizeof(glm::vec4));
  uint32_t triangles = 0;
  counter_.download(&triangles, sizeof triangles);
  last_triangles_ = triangles;
  timing.gpu_seconds = std::chrono::duration<double>(timer.result()).count();
  for (size_t i = 0; i < pixels; ++i) {
    Hit& hit = hits[i];
    hit = Hit{};
    if (!(read_colors_[i].w > 0.5f)) continue;
    hit.hit = true;
    hit.t = read_positions_[i].w;
    hit.p = glm::vec3(read_positions_[i]);
    hit.n = glm::vec3(read_normals_[i]);
    hit.ng = hit.n;
    hit.color = glm::vec3(read_colors_[i]);
  }
  timing.wall_seconds = secondsSince(t0);
  raster_timing_ = timing;
  raster_last_ = true;
}

}  // namespace cr
