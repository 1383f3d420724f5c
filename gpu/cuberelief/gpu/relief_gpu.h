// SPDX-License-Identifier: MIT
// The relief backend on the GPU: a Representation in GL textures and buffers, searched by the same
// relief_trace.glsl the CPU oracle (relief_cpu.h) runs. Two paths:
// - compute (shaders/relief_batch.comp): any batch, one invocation per ray through the whole grid;
// - fragment (shaders/relief_cells.vert/.frag): the paper's, for a camera's primary rays: the G
//   cells' boxes are rasterized and each fragment searches its cell, the depth test keeping the
//   nearest hit.
//
// GPU data (binding points and records: shaders/relief_layout.glsl):
// - cell entries: 3D texture GL_R32I, N^3, texel (i, j, k) = G index, -1 (W) or -2 (B), as
//   buildCellEntryTable makes it;
// - G-cell records: SSBO of ReliefGpuCell (CellProjection, first map layer, linear cell index);
// - maps (MapStorage): three buffer textures over buffers in the Representation's order (distance
//   GL_R16UI, normal and color GL_R32UI), or three GL_TEXTURE_2D_ARRAYs, distance GL_R16
//   (unorm16 codes), normal and color GL_R32UI (the codes as stored), one T x T map layer per
//   slice, or 2^k layers tiled per slice when the layers outnumber GL_MAX_ARRAY_TEXTURE_LAYERS;
//   without color maps (Representation::uniform_color, a uniform) the color one is one texel;
// - face point status: a buffer texture GL_R32UI over Representation::status, either storage;
// - per batch: rays and hits as SSBOs (compute), or RGBA32F attachments, a 32F depth buffer and an
//   R32UI samples image (fragment), grown as needed and kept between batches.
#pragma once
#include <cstddef>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <cuberelief/gl/gl_context.h>
#include <cuberelief/gl/gl_program.h>
#include <cuberelief/gl/gl_util.h>
#include <cuberelief/gpu/relief_gpu_layout.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/render/ray.h>
#include <cuberelief/representation/representation.h>
#include <cuberelief/search/relief_cpu.h>

namespace cr {

enum class PrimaryPath { Compute, Fragment };
const char* primaryPathName(PrimaryPath p);
// The shader files of the search, in the order a program concatenates them (shaders/): the
// compute path appends relief_batch.comp, the fragment path relief_cells.frag.
const std::vector<std::string>& reliefSearchShaderFiles();

// Where the maps live on the GPU. Buffers (buffer textures): faster than array textures on
// llvmpipe (results/bench/README.md), so the default; array textures leave room for hardware
// filtering and address more than a buffer texture can (the backend falls back to them when a map
// exceeds GL_MAX_TEXTURE_BUFFER_SIZE texels).
enum class MapStorage { Buffers, Textures };
const char* mapStorageName(MapStorage m);

struct ReliefGpuOptions {
  MapStorage map_storage = MapStorage::Buffers;
};

// The camera of an image rendered by rasterizing a grid (the fragment path,
// gpu/cuberelief/gpu/mesh_raster.h): view and perspective, clip-space y flipped so framebuffer row
// r is image row r, the far plane `pad` past the grid's farthest corner and the near plane a small
// fraction of it (depth is written from t, so the near plane only bounds what is clipped before the
// eye).
struct ImageProjection {
  glm::mat4 view_projection{1.0f};
  float far = 1.0f;
};
ImageProjection imageProjection(const Camera& camera, glm::vec3 grid_lo, float grid_side,
                                float pad);
// Starts a pass that keeps the nearest hit per pixel: clears the hit attachments to zero (a miss)
// and depth to 1, binds the framebuffer with a viewport of `size`, depth test GL_LESS, no blending.
void beginHitPass(GLuint framebuffer, glm::ivec2 size,
                  std::initializer_list<int> color_attachments);

// 16-bit codes (distance and normal, in Representation::distance's layout, or a level's:
// distance_lod.h) as the buffer RELIEF_MAPS_IN_BUFFERS reads through a GL_R16UI buffer texture,
// padded to whole words; and 32-bit codes (color, status) for GL_R32UI ones. Never of zero size.
GlBuffer makeCode16Buffer(std::span<const uint16_t> codes, std::string_view label);
GlBuffer makeCodeBuffer(std::span<const uint32_t> codes, std::string_view label);

// Compute dispatches are kept short: llvmpipe runs a dispatch to its end inside glDispatchCompute
// (no watchdog, and no fence can stop it: gl_util.h), and a desktop GPU's watchdog resets the
// device after about 2 s. A dispatch covers at most kMaxRaysPerDispatch rays and at most
// kMaxSamplesPerDispatch samples in the worst case the search's loop bounds allow (2 N (linear
// steps + 3) + 4 + binary steps per ray): 2^26 samples take 1 to 3 s on llvmpipe's two cores at
// 20-40M full samples per second (the linear search's), though real rays take far fewer (8 to 19 on
// bunny00), so typical dispatches last milliseconds. At N = 8 and 16 steps the ray cap applies.
inline constexpr size_t kMaxRaysPerDispatch = size_t(1) << 16;
inline constexpr size_t kMaxSamplesPerDispatch = size_t(1) << 26;

// Time spent in trace() calls.
struct ReliefGpuTiming {
  // GL_TIME_ELAPSED over the dispatches or the draw. On llvmpipe (Mesa 22.3) this query only times
  // the rasterizer's work: a draw is timed, a compute dispatch (run by the calling thread inside
  // glDispatchCompute, gl_util.h) reads as about 0. device_seconds times both everywhere.
  double gpu_seconds = 0.0;
  // From the first dispatch or the draw until its fence signals: the search without the transfers.
  double device_seconds = 0.0;
  double wall_seconds = 0.0;  // the whole call: upload, dispatch or draw, wait, read-back, decode
  size_t rays = 0;
  size_t batches = 0;                       // trace() calls
  size_t dispatches = 0;                    // compute dispatches and fragment-path draws
  PrimaryPath path = PrimaryPath::Compute;  // which path ran (one call; totals leave it Compute)
  void add(const ReliefGpuTiming& t);
};

// How T x T map layers lie in a 2D array texture (relief_storage.glsl's tiling): layer l is tile
// l & (2^shift_slice - 1) of slice l >> shift_slice, tiles 2^shift_x across; both shifts are 0 (one
// layer per slice) whenever the layers fit GL_MAX_ARRAY_TEXTURE_LAYERS.
struct MapTiling {
  int shift_x = 0, shift_slice = 0;
  int width = 0, height = 0, slices = 0;  // the texture's extent for all the layers
  // The texel where layer l's tile starts (x, y, slice).
  glm::ivec3 origin(uint32_t layer, int mapSize) const {
    const uint32_t tile = layer & ((1u << shift_slice) - 1u);
    return {int(tile & ((1u << shift_x) - 1u)) * mapSize, int(tile >> shift_x) * mapSize,
            int(layer >> shift_slice)};
  }
};
// The fewest tiles per slice that fit `layers` layers (at least one) of mapSize^2 texels in this
// context's limits. Throws cr::Error(Failure) naming `what` when even the largest slices do not.
MapTiling mapTiling(size_t layers, int mapSize, const std::string& what);

class ReliefGpuBackend final : public RayBackend {
 public:
  // Uploads `rep` and builds the compute program (the fragment path's is built on first use).
  // `context` must be current on this thread and outlive the backend; `rep` is only read here.
  // Throws cr::Error(Failure) when the GPU cannot hold the representation (texture limits, memory)
  // or a shader does not build, cr::Error(Usage) for search options out of range.
  ReliefGpuBackend(GlContext& context, const Representation& rep, ReliefSearchOptions options = {},
                   ReliefGpuOptions gpu_options = {});
  ~ReliefGpuBackend() override;
  ReliefGpuBackend(const ReliefGpuBackend&) = delete;
  ReliefGpuBackend& operator=(const ReliefGpuBackend&) = delete;

  std::string name() const override { return "relief-gpu"; }
  // The fragment path when it is selected and the batch is the set camera's whole image of primary
  // rays (coherent, its width, all rays from its eye); the compute path otherwise.
  void trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints& hints) override;

  // Runs the compute program (and the fragment one with `fragment`) once on a few rays, and sizes
  // the batch buffers for the camera set with setCamera, so that first-use costs (a driver may
  // compile machine code at the first dispatch or draw; fresh buffer memory faults in on first
  // write) do not land in the first measured batch. Returns its wall time; timings are unchanged.
  double warmUp(bool fragment);

  // The compute path, whatever the batch.
  void traceCompute(std::span<const Ray> rays, std::span<Hit> hits);

  // For the bench (shaders/relief_sample_bench.comp): the skip search's sample alone. Each probe
  // is a point of G cell `g` (inside its box), a unit direction and a spacing; the GPU takes
  // `samples_per_probe` samples along it, after one cell set-up. Returns the fenced device
  // seconds of the dispatches. Throws cr::Error(Usage) for the linear search.
  struct SampleProbe {
    glm::vec3 point{0.0f};
    int32_t g = 0;
    glm::vec3 direction{1.0f, 0.0f, 0.0f};
    float spacing = 0.0f;
  };
  double timeSamples(std::span<const SampleProbe> probes, int samples_per_probe);
  // The fragment path: `rays` are camera.generateRays() (row-major, camera.width x camera.height);
  // the camera rasterizes the cells, the rays are what each fragment searches. `samples` of a hit
  // is the sum over every cell searched on its pixel. Throws cr::Error(Failure) when the batch is
  // not that camera's image.
  void traceFragment(const Camera& camera, std::span<const Ray> rays, std::span<Hit> hits);

  void setPrimaryPath(PrimaryPath p) { primary_path_ = p; }
  PrimaryPath primaryPath() const { return primary_path_; }
  // The camera whose primary rays trace() sends to the fragment path.
  void setCamera(const Camera& camera) { camera_ = camera; }

  const ReliefSearchOptions& options() const { return options_; }
  // The storage in use: the one asked for, or textures where the maps outgrow a storage buffer.
  MapStorage mapStorage() const { return map_storage_; }
  // Bytes of the representation on the GPU (textures and the cell buffer as allocated, tiling's
  // unused tiles included), and of the per-batch buffers and attachments currently allocated.
  size_t representationBytes() const { return representation_bytes_; }
  size_t batchBytes() const;
  size_t gpuBytes() const { return representationBytes() + batchBytes(); }
  // The skip search's tables (skip_grid.h), built when the backend is made: seconds to build,
  // bytes on the GPU, occupied fraction of the G cells' sub-cells (0 for the linear search).
  double skipGridSeconds() const { return skip_seconds_; }
  size_t skipGridBytes() const { return skip_bytes_; }
  double skipGridOccupied() const { return skip_occupied_; }
  // Rays per compute dispatch for this grid and search (kMaxSamplesPerDispatch).
  size_t raysPerDispatch() const { return rays_per_dispatch_; }
  // Map layers per array slice with textures (1 unless the layers outnumber
  // GL_MAX_ARRAY_TEXTURE_LAYERS); 1 with buffers.
  int mapTilesPerSlice() const { return 1 << tile_shift_slice_; }

  const ReliefGpuTiming& lastTiming() const { return last_; }
  const ReliefGpuTiming& totalTiming() const { return total_; }
  void resetTimings() { last_ = total_ = ReliefGpuTiming{}; }

  // For another program over the same GPU copy (gpu/cuberelief/gpu/mesh_raster.h): binds the cell
  // records, face layers, cell entries and maps at relief_layout.glsl's binding points.
  void bindRepresentation() const;
  // Whether `rays` are camera.generateRays() (the batch the fragment path takes).
  bool isCameraImage(const Camera& camera, std::span<const Ray> rays) const;

 private:
  void uploadMapBuffers(const Representation& rep);
  void uploadSkipGrid(const Representation& rep);
  void uploadMapTextures(const Representation& rep);
  std::vector<ShaderDefine> shaderDefines(bool raysFromOutside = false) const;
  void setSearchUniforms(const GlProgram& program) const;
  void ensureRayBuffer(size_t rays);
  void ensureHitBuffer(size_t rays);
  void ensureFramebuffer(int width, int height);

  GlContext& context_;
  ReliefSearchOptions options_;
  PrimaryPath primary_path_ = PrimaryPath::Compute;
  std::optional<Camera> camera_;

  // The representation's constants the shaders need.
  glm::vec3 grid_lo_{0.0f};
  float cell_size_ = 1.0f;
  int grid_n_ = 1;
  int layer_count_ = 0;
  bool two_sided_ = false;  // SurfaceRule::TwoSided (representation.h)
  int map_size_ = 1;
  size_t cell_count_ = 0;
  size_t rays_per_dispatch_ = kMaxRaysPerDispatch;
  int tile_shift_x_ = 0, tile_shift_slice_ = 0;
  size_t representation_bytes_ = 0;

  MapStorage map_storage_ = MapStorage::Buffers;
  GlTexture cell_entries_;
  GlTexture distance_, normal_, color_;                      // MapStorage::Textures
  GlBuffer distance_buffer_, normal_buffer_, color_buffer_;  // MapStorage::Buffers
  GlBuffer cells_;
  GlBuffer face_layers_;              // per domain face: packFaceLayers (representation.h)
  GlBuffer skip_entries_, subcells_;  // the skip search's tables (skip_grid.h)
  // Buffer textures over the buffers above (relief_layout.glsl's units).
  GlTexture cell_records_, face_layer_texture_, skip_entry_texture_, subcell_texture_;
  GlTexture distance_codes_, normal_codes_, color_codes_;  // MapStorage::Buffers
  GlBuffer status_;                                        // Representation::status, either storage
  GlTexture status_texture_;
  bool color_maps_ = false;
  uint32_t uniform_color_ = 0;
  double skip_seconds_ = 0.0, skip_occupied_ = 0.0;
  size_t skip_bytes_ = 0;
  GlProgram compute_, fragment_;
  // The skip search's program for batches whose rays all start outside the grid (a camera's from
  // outside it): no start rule (relief_skip.glsl, raysFromOutside). Solid models only.
  GlProgram compute_outside_, fragment_outside_;
  GlProgram sample_bench_;  // relief_sample_bench.comp, built on first use
  bool startsOutsideGrid(std::span<const Ray> rays) const;

  GlBuffer rays_, hits_;
  size_t ray_capacity_ = 0, hit_capacity_ = 0;
  std::vector<glsl::ReliefGpuHit> read_back_;  // hit_capacity_ records, reused between batches
  GlFramebufferHandle framebuffer_;
  GlVertexArrayHandle vertex_array_;
  glm::ivec2 framebuffer_size_{0};
  GlTexture position_target_, normal_target_, color_target_, depth_target_, samples_image_;
  struct FragmentReadBack {
    std::vector<glm::vec4> positions, normals, colors;
    std::vector<uint32_t> samples;
  } fragment_read_back_;  // the attachments' contents, reused between images

  ReliefGpuTiming last_, total_;
};

}  // namespace cr
