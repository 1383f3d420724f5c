// SPDX-License-Identifier: MIT
#include <cuberelief/gpu/relief_gpu.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cstring>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include <cuberelief/gpu/relief_gpu_layout.h>
#include <cuberelief/representation/rules.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/stopwatch.h>

#include "timing_totals.h"

namespace cr {

namespace {

using Clock = std::chrono::steady_clock;

// Rays uploaded, traced and read back at once by the compute path (split into dispatches of
// kMaxRaysPerDispatch): 1Mi rays are 32 MiB of rays and 48 MiB of hits, within what every GL 4.5
// driver allows a storage block (GL_MAX_SHADER_STORAGE_BLOCK_SIZE, 128 MiB on llvmpipe, at least
// 16 MiB by the spec, hence the query), and large enough that a 1024^2 image is one round trip.
constexpr size_t kMaxRaysPerSegment = size_t(1) << 20;

// The fragment path's depth range: the far plane sits this far past the grid's farthest corner
// (float rounding of the corner distances must not clip a cell), the near plane at this fraction
// of the far one: with a 32-bit float depth buffer the depth is written from t (gl_FragDepth), so
// the near plane only bounds what is clipped before the eye, not the depth precision.
constexpr float kFarPlaneMargin = 1.01f;
constexpr float kNearPlaneFraction = 1e-6f;

// The warm-up's image: a few work groups and a few fragments per cell are enough to make the
// driver compile everything; 16 x 16 is 4 work groups.
constexpr int kWarmUpImageSide = 16;

// The compute shader's local size (relief_batch.comp), checked against the program.
constexpr GLuint kLocalSize = 64;

int log2Ceil(size_t v) {
  int k = 0;
  while ((size_t(1) << k) < v) ++k;
  return k;
}

Hit decodeHit(const glm::vec4& positionT, const glm::vec4& normal, const glm::vec4& colorHit,
              float samples) {
  Hit h;
  h.samples = samples;
  if (!(colorHit.w > 0.5f)) return h;
  h.hit = true;
  h.t = positionT.w;
  h.p = glm::vec3(positionT);
  h.n = glm::vec3(normal);
  h.ng = h.n;  // the maps store one normal; it serves as both (as in relief_cpu.cpp)
  h.color = glm::vec3(colorHit);
  h.prim = kNoPrim;
  return h;
}

}  // namespace

const std::vector<std::string>& reliefSearchShaderFiles() {
  static const std::vector<std::string> files = {
      "projection.glsl",     "octahedral.glsl",   "map_codes.glsl",      "relief_layout.glsl",
      "relief_storage.glsl", "relief_trace.glsl", "skip_constants.glsl", "relief_skip.glsl"};
  return files;
}

const char* primaryPathName(PrimaryPath p) {
  return p == PrimaryPath::Fragment ? "fragment" : "compute";
}

const char* mapStorageName(MapStorage m) {
  return m == MapStorage::Textures ? "textures" : "buffers";
}

void ReliefGpuTiming::add(const ReliefGpuTiming& t) {
  using T = ReliefGpuTiming;
  addMembers(*this, t, &T::gpu_seconds, &T::device_seconds, &T::wall_seconds, &T::rays, &T::batches,
             &T::dispatches);
}

ReliefGpuBackend::ReliefGpuBackend(GlContext& context, const Representation& rep,
                                   ReliefSearchOptions options, ReliefGpuOptions gpu_options)
    : context_(context), options_(options) {
  checkRepresentation(rep, "The relief GPU backend");
  checkSearchOptions(options);
  // Bound each dispatch by its worst case, the samples the search's loop bounds allow per ray
  // (reliefMaxLinearSamples in relief_trace.glsl, plus the refinement), not by typical rays: the
  // skip search samples a subset of the linear search's points, then refines by at most
  // kSkipMaxRefinements.
  const int refinement =
      options.search == ReliefSearch::Skip ? kSkipMaxRefinements : options.binary_steps;
  const size_t maxSamplesPerRay =
      size_t(2 * rep.grid_n * (options.linear_steps + 3) + 4 + refinement);
  rays_per_dispatch_ = std::clamp<size_t>(kMaxSamplesPerDispatch / maxSamplesPerRay, kLocalSize,
                                          kMaxRaysPerDispatch);
  grid_lo_ = rep.grid_lo;
  cell_size_ = rep.cell_size;
  grid_n_ = rep.grid_n;
  map_size_ = rep.texture_size;
  cell_count_ = rep.cells.size();

  const int n = rep.grid_n;
  const std::vector<int32_t> entries = buildCellEntryTable(rep);
  cell_entries_ = GlTexture::create3D(GL_R32I, n, n, n, GL_NEAREST, "relief cell entries");
  cell_entries_.upload(GL_RED_INTEGER, GL_INT, entries.data());
  representation_bytes_ += entries.size() * sizeof(int32_t);

  std::vector<glsl::ReliefGpuCell> records(rep.cells.size());
  for (size_t g = 0; g < rep.cells.size(); ++g) {
    const GreyCellRecord& c = rep.cells[g];
    records[g].origin = glm::vec4(c.projection.origin, 0.0f);
    records[g].axis = glm::vec4(c.projection.axis, 0.0f);
    records[g].meta =
        glm::uvec4(uint32_t(c.projection.kind), c.projection.domainMask, c.first_layer, c.cell);
  }
  if (records.empty()) records.emplace_back();  // a zero-size buffer cannot be bound
  cells_ = GlBuffer::fromSpan(std::span<const glsl::ReliefGpuCell>(records), GL_DYNAMIC_STORAGE_BIT,
                              "relief G cells");
  cell_records_ = GlTexture::createBuffer(GL_RGBA32UI, cells_, "relief G cell records");
  representation_bytes_ += cells_.size();

  // One word per domain face (a zero-size buffer cannot be bound, so never empty).
  std::vector<uint32_t> faceLayers = rep.face_layers;
  if (faceLayers.empty()) faceLayers.push_back(0);
  face_layers_ = GlBuffer::fromSpan(std::span<const uint32_t>(faceLayers), GL_DYNAMIC_STORAGE_BIT,
                                    "relief face layers");
  face_layer_texture_ = GlTexture::createBuffer(GL_R32UI, face_layers_, "relief face layers");
  representation_bytes_ += face_layers_.size();
  layer_count_ = int(rep.layer_count);
  // The face point status, a bit per first-layer texel, a buffer texture whatever the maps'
  // storage.
  status_ = makeCodeBuffer(rep.status, "relief face point status");
  status_texture_ = GlTexture::createBuffer(GL_R32UI, status_, "relief face point status");
  representation_bytes_ += status_.size();
  color_maps_ = rep.hasColorMaps();
  uniform_color_ = rep.uniform_color;
  if (options_.search == ReliefSearch::Skip) uploadSkipGrid(rep);
  two_sided_ = rep.surface == SurfaceRule::TwoSided;

  map_storage_ = gpu_options.map_storage;
  // The distance and normal maps are the largest in texels (every stored crossing), 2 bytes each.
  if (map_storage_ == MapStorage::Buffers &&
      !GlTexture::fitsBufferTexture(
          GL_R16UI, size_t(rep.distanceLayerCount()) * rep.texelsPerLayer() * sizeof(uint16_t)))
    map_storage_ = MapStorage::Textures;
  if (map_storage_ == MapStorage::Buffers)
    uploadMapBuffers(rep);
  else
    uploadMapTextures(rep);

  if (context_.maxComputeWorkGroupSize(0) < int(kLocalSize) ||
      context_.maxComputeWorkGroupInvocations() < int(kLocalSize))
    throw Error(ExitCode::Failure,
                "The GPU's compute work groups are smaller than the relief "
                "search's " +
                    std::to_string(kLocalSize) + " invocations.");
  std::vector<std::string> computeFiles = reliefSearchShaderFiles();
  computeFiles.push_back("relief_batch.comp");
  compute_ = buildComputeProgram(computeFiles, shaderDefines());
  if (compute_.computeLocalSize() != glm::uvec3(kLocalSize, 1, 1))
    throw Error(ExitCode::Failure, "relief_batch.comp's local size is not the backend's.");
  setSearchUniforms(compute_);
  if (options_.search == ReliefSearch::Skip && !two_sided_) {
    compute_outside_ = buildComputeProgram(computeFiles, shaderDefines(true));
    setSearchUniforms(compute_outside_);
  }
  glCreateVertexArrays(1, vertex_array_.out());
  checkGlError("uploading the relief representation");
}

void ReliefGpuBackend::uploadSkipGrid(const Representation& rep) {
  const SkipGrid grid = buildSkipGrid(rep, options_.subcells);
  skip_seconds_ = grid.seconds;
  skip_bytes_ = grid.bytes();
  skip_occupied_ = grid.occupiedFraction();
  skip_entries_ = GlBuffer::fromSpan(std::span<const int32_t>(grid.entries), GL_DYNAMIC_STORAGE_BIT,
                                     "relief skip entries");
  skip_entry_texture_ = GlTexture::createBuffer(GL_R32I, skip_entries_, "relief skip entries");
  std::vector<uint8_t> codes = grid.codes;
  if (codes.empty()) codes.push_back(0);  // a zero-size buffer cannot be bound
  subcells_ = GlBuffer::fromSpan(std::span<const uint8_t>(codes), GL_DYNAMIC_STORAGE_BIT,
                                 "relief sub-cell codes");
  subcell_texture_ = GlTexture::createBuffer(GL_R8UI, subcells_, "relief sub-cell codes");
  representation_bytes_ += skip_entries_.size() + subcells_.size();
}

MapTiling mapTiling(size_t layers, int mapSize, const std::string& what) {
  layers = std::max<size_t>(layers, 1);
  const size_t maxSlices = size_t(glInteger(GL_MAX_ARRAY_TEXTURE_LAYERS));
  MapTiling t;
  t.shift_slice = layers <= maxSlices ? 0 : log2Ceil((layers + maxSlices - 1) / maxSlices);
  t.shift_x = (t.shift_slice + 1) / 2;
  t.width = mapSize << t.shift_x;
  t.height = mapSize << (t.shift_slice - t.shift_x);
  const size_t tilesPerSlice = size_t(1) << t.shift_slice;
  t.slices = int((layers + tilesPerSlice - 1) / tilesPerSlice);
  if (t.width > glInteger(GL_MAX_TEXTURE_SIZE) || t.height > glInteger(GL_MAX_TEXTURE_SIZE))
    throw Error(ExitCode::Failure,
                "The " + what + "'s " + std::to_string(layers) + " map layers of " +
                    std::to_string(mapSize) + "^2 texels do not fit this GPU's array textures (" +
                    std::to_string(maxSlices) + " slices of at most " +
                    std::to_string(glInteger(GL_MAX_TEXTURE_SIZE)) + "^2 texels).");
  return t;
}

void ReliefGpuBackend::uploadMapTextures(const Representation& rep) {
  // Tiling (relief_storage.glsl): as few tiles per slice as make the layers fit.
  // The distance and normal maps hold the extra crossings' layers too (representation.h); the
  // color map has the same tiling over its first layer_count layers.
  const int T = rep.texture_size;
  const MapTiling tiling = mapTiling(rep.distanceLayerCount(), T, "representation");
  tile_shift_x_ = tiling.shift_x;
  tile_shift_slice_ = tiling.shift_slice;
  const int width = tiling.width, height = tiling.height, slices = tiling.slices;
  distance_ =
      GlTexture::create2DArray(GL_R16, width, height, slices, GL_NEAREST, "relief distance map");
  normal_ =
      GlTexture::create2DArray(GL_R16UI, width, height, slices, GL_NEAREST, "relief normal map");
  // Without color maps (every crossing uniform_color) a one-texel texture the search never reads.
  const bool colors = rep.hasColorMaps();
  color_ = colors ? GlTexture::create2DArray(GL_R32UI, width, height, slices, GL_NEAREST,
                                             "relief color map")
                  : GlTexture::create2DArray(GL_R32UI, 1, 1, 1, GL_NEAREST, "relief color map");
  const size_t slotTexels = size_t(width) * size_t(height) * size_t(slices);
  representation_bytes_ += slotTexels * (2 + 2) + (colors ? slotTexels * 4 : 4);
  const uint32_t stored = rep.distanceLayerCount();
  if (tile_shift_slice_ == 0) {
    if (stored > 0) {
      const glm::ivec3 extent(T, T, int(stored));
      distance_.upload(GL_RED, GL_UNSIGNED_SHORT, rep.distance.data(), glm::ivec3(0), extent);
      normal_.upload(GL_RED_INTEGER, GL_UNSIGNED_SHORT, rep.normal.data(), glm::ivec3(0), extent);
    }
    if (colors && rep.layer_count > 0)
      color_.upload(GL_RED_INTEGER, GL_UNSIGNED_INT, rep.color.data(), glm::ivec3(0),
                    glm::ivec3(T, T, int(rep.layer_count)));
  } else {
    const size_t per = rep.texelsPerLayer();
    for (uint32_t l = 0; l < stored; ++l) {
      const glm::ivec3 at = tiling.origin(l, T);
      const glm::ivec3 extent(T, T, 1);
      distance_.upload(GL_RED, GL_UNSIGNED_SHORT, rep.distance.data() + l * per, at, extent);
      normal_.upload(GL_RED_INTEGER, GL_UNSIGNED_SHORT, rep.normal.data() + l * per, at, extent);
      if (colors && l < rep.layer_count)
        color_.upload(GL_RED_INTEGER, GL_UNSIGNED_INT, rep.color.data() + l * per, at, extent);
    }
  }
}

ImageProjection imageProjection(const Camera& camera, glm::vec3 grid_lo, float grid_side,
                                float pad) {
  // Depth from t: the farthest grid corner bounds every t of a ray from the eye.
  float farthest = 0.0f;
  for (int c = 0; c < 8; ++c) {
    const glm::vec3 corner =
        grid_lo + grid_side * glm::vec3(float(c & 1), float((c >> 1) & 1), float((c >> 2) & 1));
    farthest = std::max(farthest, glm::length(corner - camera.eye));
  }
  ImageProjection p;
  p.far = kFarPlaneMargin * farthest + pad;
  glm::mat4 projection =
      glm::perspective(glm::radians(camera.fov_y_deg), float(camera.width) / float(camera.height),
                       kNearPlaneFraction * p.far, p.far);
  // Image rows run down (camera.h) and GL's window rows up: flipping clip-space y makes
  // framebuffer row r image row r, so the read-back needs no reordering.
  projection[1][1] = -projection[1][1];
  p.view_projection = projection * glm::lookAt(camera.eye, camera.target, camera.up);
  return p;
}

void beginHitPass(GLuint framebuffer, glm::ivec2 size,
                  std::initializer_list<int> color_attachments) {
  const GLfloat zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  const GLfloat one = 1.0f;
  for (int a : color_attachments) glClearNamedFramebufferfv(framebuffer, GL_COLOR, a, zero);
  glClearNamedFramebufferfv(framebuffer, GL_DEPTH, 0, &one);
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  glViewport(0, 0, size.x, size.y);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
}

GlBuffer makeCode16Buffer(std::span<const uint16_t> codes, std::string_view label) {
  // Read as GL_R16UI texels; an odd count (or none) gets a zero code of padding, so the buffer is
  // whole 32-bit words and never of zero size (which cannot be bound).
  std::vector<uint16_t> distance(codes.begin(), codes.end());
  distance.resize(std::max<size_t>(2, (distance.size() + 1) / 2 * 2), 0);
  return GlBuffer::fromSpan(std::span<const uint16_t>(distance), GL_DYNAMIC_STORAGE_BIT, label);
}

GlBuffer makeCodeBuffer(std::span<const uint32_t> codes, std::string_view label) {
  std::vector<uint32_t> words(codes.begin(), codes.end());
  if (words.empty()) words.push_back(0);  // a zero-size buffer cannot be bound
  return GlBuffer::fromSpan(std::span<const uint32_t>(words), GL_DYNAMIC_STORAGE_BIT, label);
}

void ReliefGpuBackend::uploadMapBuffers(const Representation& rep) {
  distance_buffer_ = makeCode16Buffer(rep.distance, "relief distance map");
  normal_buffer_ = makeCode16Buffer(rep.normal, "relief normal map");
  color_buffer_ = makeCodeBuffer(rep.color, "relief color map");  // one word without color maps
  distance_codes_ = GlTexture::createBuffer(GL_R16UI, distance_buffer_, "relief distance map");
  normal_codes_ = GlTexture::createBuffer(GL_R16UI, normal_buffer_, "relief normal map");
  color_codes_ = GlTexture::createBuffer(GL_R32UI, color_buffer_, "relief color map");
  representation_bytes_ += distance_buffer_.size() + normal_buffer_.size() + color_buffer_.size();
}

std::vector<ShaderDefine> ReliefGpuBackend::shaderDefines(bool raysFromOutside) const {
  std::vector<ShaderDefine> defines;
  if (raysFromOutside) defines.push_back({"RELIEF_RAYS_FROM_OUTSIDE", ""});
  if (map_storage_ == MapStorage::Buffers) defines.push_back({"RELIEF_MAPS_IN_BUFFERS", ""});
  // A constant, not a uniform: llvmpipe ran the solid search at half speed with the two-sided
  // branches present behind a uniform (bunny00 view 6, 512^2: 0.78 M against 1.54 M rays/s).
  if (two_sided_) defines.push_back({"RELIEF_TWO_SIDED", ""});
  if (options_.search == ReliefSearch::Linear) defines.push_back({"RELIEF_SEARCH_LINEAR", ""});
  return defines;
}

ReliefGpuBackend::~ReliefGpuBackend() = default;

size_t ReliefGpuBackend::batchBytes() const {
  const size_t pixels = size_t(framebuffer_size_.x) * size_t(framebuffer_size_.y);
  // Three RGBA32F attachments, the 32F depth buffer, the R32UI samples image.
  return rays_.size() + hits_.size() + pixels * (3 * 16 + 4 + 4);
}

void ReliefGpuBackend::setSearchUniforms(const GlProgram& p) const {
  p.setUniform("uGridLo", grid_lo_);
  p.setUniform("uCellSize", cell_size_);
  p.setUniform("uGridN", grid_n_);
  p.setUniform("uMapSize", map_size_);
  p.setUniform("uLinearSteps", options_.linear_steps);
  p.setUniform("uBinarySteps", options_.binary_steps);
  p.setUniform("uLayerCount", layer_count_);
  p.setUniform("uSubcells", options_.subcells);
  p.setUniform("uMapTileShiftX", tile_shift_x_);
  p.setUniform("uMapTileShiftSlice", tile_shift_slice_);
  p.setUniform("uColorMaps", color_maps_ ? 1 : 0);
  p.setUniform("uUniformColor", uniform_color_);
}

void ReliefGpuBackend::bindRepresentation() const {
  cells_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kReliefCellBinding));
  cell_records_.bindUnit(GLuint(glsl::kReliefCellRecordUnit));
  face_layer_texture_.bindUnit(GLuint(glsl::kReliefFaceLayersUnit));
  if (options_.search == ReliefSearch::Skip) {
    skip_entry_texture_.bindUnit(GLuint(glsl::kReliefSkipEntryUnit));
    subcell_texture_.bindUnit(GLuint(glsl::kReliefSubcellUnit));
  }
  cell_entries_.bindUnit(GLuint(glsl::kReliefCellEntryUnit));
  status_texture_.bindUnit(GLuint(glsl::kReliefStatusUnit));
  if (map_storage_ == MapStorage::Buffers) {
    distance_codes_.bindUnit(GLuint(glsl::kReliefDistanceUnit));
    normal_codes_.bindUnit(GLuint(glsl::kReliefNormalUnit));
    color_codes_.bindUnit(GLuint(glsl::kReliefColorUnit));
  } else {
    distance_.bindUnit(GLuint(glsl::kReliefDistanceUnit));
    normal_.bindUnit(GLuint(glsl::kReliefNormalUnit));
    color_.bindUnit(GLuint(glsl::kReliefColorUnit));
  }
}

void ReliefGpuBackend::ensureRayBuffer(size_t rays) {
  if (rays <= ray_capacity_) return;
  rays_ =
      GlBuffer(rays * sizeof(glsl::ReliefGpuRay), nullptr, GL_DYNAMIC_STORAGE_BIT, "relief rays");
  ray_capacity_ = rays;
}

void ReliefGpuBackend::ensureHitBuffer(size_t rays) {
  if (rays <= hit_capacity_) return;
  hits_ =
      GlBuffer(rays * sizeof(glsl::ReliefGpuHit), nullptr, GL_DYNAMIC_STORAGE_BIT, "relief hits");
  hit_capacity_ = rays;
  read_back_.resize(rays);
}

void ReliefGpuBackend::trace(std::span<const Ray> rays, std::span<Hit> hits,
                             const BatchHints& hints) {
  if (primary_path_ == PrimaryPath::Fragment && camera_ && hints.coherent &&
      hints.image_width == camera_->width && isCameraImage(*camera_, rays))
    traceFragment(*camera_, rays, hits);
  else
    traceCompute(rays, hits);
}

void ReliefGpuBackend::traceCompute(std::span<const Ray> rays, std::span<Hit> hits) {
  if (hits.size() != rays.size())
    throw Error(ExitCode::Failure, "trace() needs one hit slot per ray.");
  const Clock::time_point t0 = Clock::now();
  ReliefGpuTiming timing;
  timing.rays = rays.size();
  timing.batches = 1;
  const size_t maxBlock = size_t(glInteger(GL_MAX_SHADER_STORAGE_BLOCK_SIZE));
  const size_t segment =
      std::min({kMaxRaysPerSegment, rays.size(), maxBlock / sizeof(glsl::ReliefGpuHit)});
  if (!rays.empty()) {
    ensureRayBuffer(segment);
    ensureHitBuffer(segment);
  }
  const GlProgram& program =
      compute_outside_.id() != 0 && startsOutsideGrid(rays) ? compute_outside_ : compute_;
  program.use();
  bindRepresentation();
  rays_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kReliefRayBinding));
  hits_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kReliefHitBinding));
  for (size_t base = 0; base < rays.size(); base += segment) {
    const size_t count = std::min(segment, rays.size() - base);
    rays_.upload(rays.data() + base, count * sizeof(Ray));
    GlTimerQuery timer;
    const Clock::time_point dispatched = Clock::now();
    timer.begin();
    for (size_t d = 0; d < count; d += rays_per_dispatch_) {
      const size_t chunk = std::min(rays_per_dispatch_, count - d);
      program.setUniform("uRayBase", unsigned(d));
      program.setUniform("uRayCount", unsigned(chunk));
      dispatchCompute(
          workGroupsFor(glm::uvec3(unsigned(chunk), 1, 1), glm::uvec3(kLocalSize, 1, 1)));
      ++timing.dispatches;
    }
    timer.end();
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    GlFence().wait("the relief search of " + std::to_string(count) + " rays");
    timing.device_seconds += secondsSince(dispatched);
    hits_.download(read_back_.data(), count * sizeof(glsl::ReliefGpuHit));
    timing.gpu_seconds += std::chrono::duration<double>(timer.result()).count();
    for (size_t i = 0; i < count; ++i) {
      const glsl::ReliefGpuHit& g = read_back_[i];
      hits[base + i] = decodeHit(g.positionT, g.normalSamples, g.colorHit, g.normalSamples.w);
    }
  }
  timing.wall_seconds = secondsSince(t0);
  last_ = timing;
  total_.add(timing);
}

double ReliefGpuBackend::timeSamples(std::span<const SampleProbe> probes, int samples_per_probe) {
  static_assert(sizeof(SampleProbe) == sizeof(glsl::ReliefGpuRay));
  if (options_.search != ReliefSearch::Skip)
    throw Error(ExitCode::Usage, "The sample benchmark times the skip search's sample.");
  if (sample_bench_.id() == 0) {
    std::vector<std::string> files = reliefSearchShaderFiles();
    files.push_back("relief_sample_bench.comp");
    sample_bench_ = buildComputeProgram(files, shaderDefines());
    setSearchUniforms(sample_bench_);
  }
  if (probes.empty()) return 0.0;
  ensureRayBuffer(probes.size());
  ensureHitBuffer(probes.size());
  rays_.upload(probes.data(), probes.size_bytes());
  sample_bench_.use();
  sample_bench_.setUniform("uProbeCount", unsigned(probes.size()));
  sample_bench_.setUniform("uSamplesPerProbe", samples_per_probe);
  bindRepresentation();
  rays_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kReliefRayBinding));
  hits_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kReliefHitBinding));
  const Clock::time_point t0 = Clock::now();
  dispatchCompute(
      workGroupsFor(glm::uvec3(unsigned(probes.size()), 1, 1), glm::uvec3(kLocalSize, 1, 1)));
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  GlFence().wait("the sample benchmark's dispatch");
  return secondsSince(t0);
}

bool ReliefGpuBackend::startsOutsideGrid(std::span<const Ray> rays) const {
  // Outside the grid's box by a margin, from t = 0 or before: the search's own test
  // (reliefBoxInterval's entry after tmin) then holds whatever its rounding.
  const float margin = 1e-3f * cell_size_;
  const glm::vec3 lo = grid_lo_ - margin, hi = grid_lo_ + cell_size_ * float(grid_n_) + margin;
  for (const Ray& r : rays)
    if (r.tmax > r.tmin && !(r.tmin <= 0.0f && (glm::any(glm::lessThan(r.o, lo)) ||
                                                glm::any(glm::greaterThan(r.o, hi)))))
      return false;
  return true;
}

double ReliefGpuBackend::warmUp(bool fragment) {
  const Clock::time_point t0 = Clock::now();
  const ReliefGpuTiming last = last_, total = total_;
  // A small camera looking at the grid's center from outside it, along a diagonal so the rays
  // cross G cells, W cells and the grid's boundary: every branch of the search gets compiled.
  const glm::vec3 center = grid_lo_ + glm::vec3(0.5f * cell_size_ * float(grid_n_));
  Camera camera;
  camera.target = center;
  camera.eye = center + glm::vec3(2.0f * cell_size_ * float(grid_n_));
  camera.width = camera.height = kWarmUpImageSide;
  const std::vector<Ray> rays = camera.generateRays();
  std::vector<Hit> hits(rays.size());
  traceCompute(rays, hits);
  // The same rays from the grid's center: the program for rays that start inside it.
  std::vector<Ray> inside = rays;
  for (Ray& r : inside) r.o = center;
  traceCompute(inside, hits);
  if (fragment) traceFragment(camera, rays, hits);
  if (camera_) {
    // The set camera's batch sizes the buffers now, and clearing them touches their pages: on
    // llvmpipe buffer storage is fresh host memory whose first writes fault page by page, about
    // 0.1 s for a 512^2 batch that would otherwise land in the first traced pass.
    const size_t pixels = size_t(camera_->width) * size_t(camera_->height);
    const size_t maxBlock = size_t(glInteger(GL_MAX_SHADER_STORAGE_BLOCK_SIZE));
    const size_t segment =
        std::min({kMaxRaysPerSegment, pixels, maxBlock / sizeof(glsl::ReliefGpuHit)});
    ensureRayBuffer(fragment ? std::max(segment, pixels) : segment);
    ensureHitBuffer(segment);
    rays_.clearToZero();
    hits_.clearToZero();
    std::fill(read_back_.begin(), read_back_.end(), glsl::ReliefGpuHit{});
    if (fragment) ensureFramebuffer(camera_->width, camera_->height);
    finishGpuWork("the relief backend's warm-up");
  }
  last_ = last;
  total_ = total;
  return secondsSince(t0);
}

bool ReliefGpuBackend::isCameraImage(const Camera& camera, std::span<const Ray> rays) const {
  if (rays.size() != size_t(camera.width) * size_t(camera.height) || rays.empty()) return false;
  for (const Ray& r : rays)
    if (r.o != camera.eye || !(r.tmax > r.tmin)) return false;
  // Directions: the corners and the center, bit for bit (generateRays and generateRay share the
  // arithmetic); a batch that passes is the camera's image.
  const int w = camera.width, h = camera.height;
  for (glm::ivec2 px : {glm::ivec2(0, 0), glm::ivec2(w - 1, 0), glm::ivec2(0, h - 1),
                        glm::ivec2(w - 1, h - 1), glm::ivec2(w / 2, h / 2)}) {
    const Ray expected = camera.generateRay(px.x, px.y);
    if (std::memcmp(&expected.d, &rays[size_t(px.y) * size_t(w) + size_t(px.x)].d,
                    sizeof(glm::vec3)) != 0)
      return false;
  }
  return true;
}

void ReliefGpuBackend::ensureFramebuffer(int width, int height) {
  if (framebuffer_ && framebuffer_size_ == glm::ivec2(width, height)) return;
  framebuffer_.reset();
  framebuffer_size_ = glm::ivec2(0);
  position_target_ = GlTexture::create2D(GL_RGBA32F, width, height, GL_NEAREST, "relief positions");
  normal_target_ = GlTexture::create2D(GL_RGBA32F, width, height, GL_NEAREST, "relief normals");
  color_target_ = GlTexture::create2D(GL_RGBA32F, width, height, GL_NEAREST, "relief colors");
  depth_target_ =
      GlTexture::create2D(GL_DEPTH_COMPONENT32F, width, height, GL_NEAREST, "relief depth");
  samples_image_ = GlTexture::create2D(GL_R32UI, width, height, GL_NEAREST, "relief samples");
  glCreateFramebuffers(1, framebuffer_.out());
  glNamedFramebufferTexture(framebuffer_.get(),
                            GL_COLOR_ATTACHMENT0 + glsl::kReliefPositionAttachment,
                            position_target_.id(), 0);
  glNamedFramebufferTexture(framebuffer_.get(),
                            GL_COLOR_ATTACHMENT0 + glsl::kReliefNormalAttachment,
                            normal_target_.id(), 0);
  glNamedFramebufferTexture(framebuffer_.get(), GL_COLOR_ATTACHMENT0 + glsl::kReliefColorAttachment,
                            color_target_.id(), 0);
  glNamedFramebufferTexture(framebuffer_.get(), GL_DEPTH_ATTACHMENT, depth_target_.id(), 0);
  const GLenum buffers[3] = {GL_COLOR_ATTACHMENT0 + glsl::kReliefPositionAttachment,
                             GL_COLOR_ATTACHMENT0 + glsl::kReliefNormalAttachment,
                             GL_COLOR_ATTACHMENT0 + glsl::kReliefColorAttachment};
  glNamedFramebufferDrawBuffers(framebuffer_.get(), 3, buffers);
  const GLenum status = glCheckNamedFramebufferStatus(framebuffer_.get(), GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    throw Error(ExitCode::Failure, "The relief fragment path's framebuffer of " +
                                       std::to_string(width) + "x" + std::to_string(height) +
                                       " is incomplete (status " + std::to_string(status) + ").");
  framebuffer_size_ = glm::ivec2(width, height);
}

void ReliefGpuBackend::traceFragment(const Camera& camera, std::span<const Ray> rays,
                                     std::span<Hit> hits) {
  if (hits.size() != rays.size())
    throw Error(ExitCode::Failure, "trace() needs one hit slot per ray.");
  if (!isCameraImage(camera, rays))
    throw Error(ExitCode::Failure,
                "The relief fragment path traces a camera's primary rays only; this batch of " +
                    std::to_string(rays.size()) + " rays is not the camera's " +
                    std::to_string(camera.width) + "x" + std::to_string(camera.height) + " image.");
  const size_t maxBlock = size_t(glInteger(GL_MAX_SHADER_STORAGE_BLOCK_SIZE));
  if (rays.size() * sizeof(glsl::ReliefGpuRay) > maxBlock)
    throw Error(ExitCode::Failure,
                "A " + std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                    " image is more rays than the fragment path can read in one storage block "
                    "on this GPU (GL_MAX_SHADER_STORAGE_BLOCK_SIZE " +
                    std::to_string(maxBlock) + " bytes); use the compute path.");
  // An eye outside the grid is outside every cell's box: the program without the start rule.
  const bool outside =
      options_.search == ReliefSearch::Skip && !two_sided_ && startsOutsideGrid(rays);
  GlProgram& program = outside ? fragment_outside_ : fragment_;
  if (program.id() == 0) {
    // Built on first use: a compute-only run (secondary rays, tests) never pays for it.
    std::vector<ShaderFile> vertex = {embeddedShaderFile("relief_layout.glsl"),
                                      embeddedShaderFile("relief_cells.vert")};
    std::vector<ShaderFile> fragment;
    for (const std::string& f : reliefSearchShaderFiles())
      fragment.push_back(embeddedShaderFile(f));
    fragment.push_back(embeddedShaderFile("relief_cells.frag"));
    program =
        buildProgram("relief cells", {{GL_VERTEX_SHADER, vertex}, {GL_FRAGMENT_SHADER, fragment}},
                     shaderDefines(outside));
    setSearchUniforms(program);
  }
  const Clock::time_point t0 = Clock::now();
  ReliefGpuTiming timing;
  timing.rays = rays.size();
  timing.batches = 1;
  timing.path = PrimaryPath::Fragment;
  const int w = camera.width, h = camera.height;
  ensureRayBuffer(rays.size());
  rays_.upload(rays.data(), rays.size() * sizeof(Ray));
  ensureFramebuffer(w, h);

  const ImageProjection view =
      imageProjection(camera, grid_lo_, cell_size_ * float(grid_n_), cell_size_);
  const float far = view.far;
  const glm::mat4& viewProjection = view.view_projection;
  const GLuint noSamples = 0;
  glClearTexImage(samples_image_.id(), 0, GL_RED_INTEGER, GL_UNSIGNED_INT, &noSamples);
  beginHitPass(framebuffer_.get(), glm::ivec2(w, h),
               {glsl::kReliefPositionAttachment, glsl::kReliefNormalAttachment,
                glsl::kReliefColorAttachment});
  // Each box's back faces: they cover the same pixels as its front faces when the eye is outside
  // the box, and still cover them when it is inside. imageProjection's flip mirrors the winding,
  // so GL's "front" (counter-clockwise on screen) is a clockwise triangle of relief_cells.vert.
  glEnable(GL_CULL_FACE);
  glFrontFace(GL_CW);
  glCullFace(GL_FRONT);
  program.use();
  program.setUniform("uViewProjection", viewProjection);
  program.setUniform("uImageWidth", w);
  program.setUniform("uDepthScale", 1.0f / far);
  bindRepresentation();
  rays_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kReliefRayBinding));
  samples_image_.bindImage(GLuint(glsl::kReliefSamplesImageUnit), GL_READ_WRITE);
  glBindVertexArray(vertex_array_.get());
  GlTimerQuery timer;
  const Clock::time_point drawn = Clock::now();
  timer.begin();
  glDrawArraysInstanced(GL_TRIANGLES, 0, 36, GLsizei(cell_count_));
  timer.end();
  ++timing.dispatches;
  glBindVertexArray(0);
  glDisable(GL_CULL_FACE);
  glFrontFace(GL_CCW);
  glCullFace(GL_BACK);
  glDisable(GL_DEPTH_TEST);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT |
                  GL_FRAMEBUFFER_BARRIER_BIT);
  GlFence().wait("the relief fragment path's " + std::to_string(w) + "x" + std::to_string(h) +
                 " image");
  timing.device_seconds = secondsSince(drawn);

  const size_t pixels = rays.size();
  FragmentReadBack& rb = fragment_read_back_;
  rb.positions.resize(pixels);
  rb.normals.resize(pixels);
  rb.colors.resize(pixels);
  rb.samples.resize(pixels);
  position_target_.download(GL_RGBA, GL_FLOAT, rb.positions.data(), pixels * sizeof(glm::vec4));
  normal_target_.download(GL_RGBA, GL_FLOAT, rb.normals.data(), pixels * sizeof(glm::vec4));
  color_target_.download(GL_RGBA, GL_FLOAT, rb.colors.data(), pixels * sizeof(glm::vec4));
  samples_image_.download(GL_RED_INTEGER, GL_UNSIGNED_INT, rb.samples.data(),
                          pixels * sizeof(uint32_t));
  timing.gpu_seconds = std::chrono::duration<double>(timer.result()).count();
  for (size_t i = 0; i < pixels; ++i)
    hits[i] = decodeHit(rb.positions[i], rb.normals[i], rb.colors[i], float(rb.samples[i]));
  timing.wall_seconds = secondsSince(t0);
  last_ = timing;
  total_.add(timing);
}

}  // namespace cr
