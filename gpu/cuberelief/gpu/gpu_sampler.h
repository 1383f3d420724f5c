// SPDX-License-Identifier: MIT
// The paper's GPU sampler (section 3.3.2; `cuberelief build --sampler gpu`): the maps of a
// classified grid drawn by the rasterizer instead of traced with Embree (sampling.h). Each domain
// face is an orthographic view of the face into its own T x T tile of a framebuffer atlas, many
// faces per draw. Each triangle of the face's cell is mapped through the cell's projection onto
// the face's plane (projection.glsl facePlaneImage): vertex by vertex for the perspective, planar
// and parallel kinds, whose maps take triangles to triangles (shaders/sampler.vert, one indirect
// draw per face); in a geometry shader for the axial kind, whose map bends straight edges, by
// cutting the triangle along the texel rows (sampler_axial.geom). The fragment shader
// (sampler.frag) intersects the texel's own projection line (projectionLine, the line the CPU
// sampler traces) with the triangle's plane, keeps the point when it lies on the line's segment in
// the cell, and writes d / L as depth, so the depth test keeps the closest surface point, with its
// normal, color and face point status in the same pass. The stencil buffer counts the fragments
// per texel, the paper's estimate of the overlap ratio that drives the grid-size choice (section
// 3.3.3).
//
// Where it can differ from the CPU sampler, whose output it reproduces (GpuSamplerGLTest,
// results/sampler/README.md): the rasterizer decides which triangle a texel center falls on,
// where Embree decides which triangle a line hits, so the two can differ on texels whose line
// passes within rounding of an edge. A texel's count is its fragments, one per triangle whose
// image covers the center (GL's fill rule gives a center on a shared edge to one side), where the
// CPU counts distinct crossings (merging hits on a shared edge or vertex, cancelling a graze); the
// two differ where lines graze the surface. Distances are computed in float from cell-local
// coordinates, Embree's in world coordinates: they agree to a code on almost every texel. An IG
// cell's empty texels get their face point status from a vote of the cell's lines (sample()),
// the CPU's from tracing past the cell: the same on closed meshes.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include <cuberelief/construction/construction.h>
#include <cuberelief/construction/sampling.h>
#include <cuberelief/gl/gl_context.h>
#include <cuberelief/gl/gl_program.h>
#include <cuberelief/gl/gl_util.h>
#include <cuberelief/mesh/mesh.h>

namespace cr {

// Framebuffer memory of one draw: the atlas's RGBA32UI samples and 32F depth + 8-bit stencil,
// about 24 bytes per texel (341 faces of 64 x 64 texels). On llvmpipe a draw's fixed cost is
// memory: the atlas's pages are fresh host memory, faulted in once (in this VM about 0.1 s per
// 32 MiB), then cleared and read back per draw. Measured on refined_elephant and bunny00 (warm,
// T = 64): 8 MiB and 32 MiB within noise of each other, 128 MiB slower.
inline constexpr size_t kDefaultSamplerBatchBytes = size_t(32) << 20;
// At most this many (face, triangle) pairs per draw: a bound on what one draw, and so one fence
// wait, holds (llvmpipe projects vertices and sets triangles up on one thread: 2M take about a
// second there), and on its list of triangles, a storage buffer (8 MiB, half of GL's minimum
// GL_MAX_SHADER_STORAGE_BLOCK_SIZE).
inline constexpr size_t kMaxSamplerTrianglesPerDraw = size_t(2) << 20;

struct GpuSamplerOptions {
  size_t batch_bytes = kDefaultSamplerBatchBytes;
  // Keep each texel's triangle (lastTriangles()), for tests and diagnostics.
  bool record_triangles = false;
  // Draw once with each program at construction, so the driver's shader compilation is set-up
  // time, not the first grid's sampling time.
  bool warm_up = true;
};

// Where the time of sample() went (wall clock, seconds).
struct GpuSamplerTiming {
  double prepare_seconds = 0.0;    // building and uploading each draw's faces and points
  double draw_seconds = 0.0;       // from the draw call to its fence (geometry, raster, shading)
  double read_back_seconds = 0.0;  // the atlas back to the CPU
  double decode_seconds = 0.0;     // tiles into the maps, counts
  double wall_seconds = 0.0;       // the whole call
  uint64_t draws = 0;
  uint64_t triangles = 0;  // (face, triangle) pairs drawn
  uint64_t culled = 0;     // pairs whose triangle's image misses the face (not drawn)
  uint64_t faces = 0;
  // IG cells' faces whose empty texels' status no line of their cell could tell (left outside).
  uint64_t unresolved_faces = 0;
  void add(const GpuSamplerTiming& t);
};

// Per texel of the last sample() (same layout as the maps): the triangle whose point the texel
// holds, or kNoSampledTriangle on an empty texel. For tests and diagnostics.
inline constexpr uint32_t kNoSampledTriangle = 0xffffffffu;

// One draw's faces, triangles and axial points (gpu_sampler.cpp).
struct SamplerBatch;

class GpuSampler {
 public:
  // Builds the programs, uploads the mesh (vertices, normals, colors, triangles) once and warms up
  // (options.warm_up); `context` must be current on this thread and outlive the sampler. Throws
  // cr::Error(ExitCode::Failure) when the GL lacks what the sampler needs (storage buffers in the
  // vertex, geometry and fragment stages, storage blocks as large as the mesh).
  GpuSampler(GlContext& context, const Mesh& mesh, const GpuSamplerOptions& options = {});
  ~GpuSampler();
  GpuSampler(const GpuSampler&) = delete;
  GpuSampler& operator=(const GpuSampler&) = delete;

  // The maps of `grid` (classified from this sampler's mesh) at T = mapSize, as
  // sampleSingleLayer returns them: codes as representation.h says, per-cell counts of the
  // fragments (crossings) and of those behind each texel's first (hidden), each texel's count
  // capped at kMaxCrossingsPerLine (truncated_lines counts the texels over it). `progress` is
  // called on this thread after each draw with the faces done so far.
  SampledMaps sample(const ClassifiedGrid& grid, int mapSize,
                     const ProgressCallback& progress = {});

  // Per texel of the last sample() with options.record_triangles (else empty): see
  // kNoSampledTriangle.
  const std::vector<uint32_t>& lastTriangles() const { return triangles_; }
  double setupSeconds() const { return setup_seconds_; }
  const GpuSamplerTiming& lastTiming() const { return last_; }
  const GpuSamplerTiming& totalTiming() const { return total_; }
  // Faces per draw at map size T under the options' batch_bytes and the GPU's limits.
  size_t facesPerDraw(int mapSize) const;
  // The two programs (for layout checks): each triangle as it is, and axial cells' sliced ones.
  const GlProgram& linearProgram() const { return linear_; }
  const GlProgram& axialProgram() const { return axial_; }

 private:
  void ensureAtlas(int mapSize, size_t faces);
  void warmUp(const Mesh& mesh);
  void ensurePointBuffer(size_t points);
  // The phases of sample(): the draws' state and the atlas for `faces` faces (returns how many
  // one draw takes), a batch's buffers, its draw, and the read-back of its atlas rows.
  size_t beginDraws(const Grid& grid, int mapSize, size_t faces, GpuSamplerTiming& timing);
  void uploadBatch(const SamplerBatch& batch, size_t perDraw);
  void drawBatch(const SamplerBatch& batch, size_t faces, size_t width, size_t rows,
                 GpuSamplerTiming& timing);
  void readBack(size_t width, size_t rows, GpuSamplerTiming& timing);

  GlContext& context_;
  GpuSamplerOptions options_;
  size_t triangle_count_ = 0;
  // The mesh as the CPU needs it: axial cells' points carry the triangle's rows along the axis.
  std::vector<glm::vec3> mesh_positions_;
  std::vector<glm::uvec3> mesh_triangles_;
  bool uniform_color_ = false;
  uint32_t uniform_color_code_ = 0;
  double setup_seconds_ = 0.0;

  GlProgram linear_;  // perspective, planar, parallel cells: each triangle as it is
  GlProgram axial_;   // axial cells: triangles cut along the texel rows
  GlBuffer vertices_, triangles_buffer_;
  // Per draw: the faces' records, the slots 0.. (instanced), the indirect draws and their
  // triangles and vertex indices, the axial points.
  GlBuffer faces_buffer_, slots_, commands_, draw_triangles_, draw_indices_, points_;
  size_t faces_capacity_ = 0, points_capacity_ = 0;
  GlVertexArrayHandle triangle_array_, point_array_;
  GlFramebufferHandle framebuffer_;
  GlTexture samples_, depth_stencil_;
  int atlas_map_size_ = 0;
  glm::ivec2 atlas_tiles_{0};

  std::vector<uint32_t> triangles_;
  // Read-back destinations, kept so their pages are faulted in once.
  std::vector<glm::uvec4> read_samples_;
  std::vector<uint8_t> read_counts_;
  GpuSamplerTiming last_, total_;
};

}  // namespace cr
