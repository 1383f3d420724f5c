// SPDX-License-Identifier: MIT
#include <cuberelief/gpu/gpu_sampler.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <span>
#include <string>

#include <cuberelief/cells/cases.h>
#include <cuberelief/gpu/gpu_sampler_layout.h>
#include <cuberelief/representation/codecs.h>
#include <cuberelief/representation/representation.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/stopwatch.h>

#include "timing_totals.h"

namespace cr {

namespace {

using Clock = std::chrono::steady_clock;

// Framebuffer bytes per atlas texel: RGBA32UI samples (16) and GL_DEPTH32F_STENCIL8, which
// drivers store as 64 bits (32F depth, 8 stencil, 24 unused).
constexpr size_t kAtlasBytesPerTexel = 16 + 8;

// The warm-up draw's map size: the smallest the command line accepts.
constexpr int kWarmUpMapSize = kMinTextureSize;

// One indirect draw (glMultiDrawElementsIndirect's record).
struct DrawElementsCommand {
  GLuint count;
  GLuint instanceCount;
  GLuint firstIndex;
  GLint baseVertex;
  GLuint baseInstance;
};

const std::vector<std::string> kCommonFiles = {"projection.glsl", "sampler_layout.glsl",
                                               "sampler_common.glsl"};

std::vector<std::string> withCommon(std::vector<std::string> files, const char* last) {
  files.push_back(last);
  return files;
}

// The perspective, planar and parallel cells' program (sampler.vert, sampler.frag) or the axial
// cells' (sampler_axial.vert, sampler_axial.geom, sampler.frag).
GlProgram buildSamplerProgram(bool axial) {
  std::vector<std::string> fragment = {"projection.glsl",     "octahedral.glsl",
                                       "map_codes.glsl",      "sampler_layout.glsl",
                                       "sampler_common.glsl", "sampler.frag"};
  if (!axial)
    return buildEmbeddedProgram("GPU sampler (perspective, planar, parallel cells)",
                                {{GL_VERTEX_SHADER, withCommon(kCommonFiles, "sampler.vert")},
                                 {GL_FRAGMENT_SHADER, fragment}});
  return buildEmbeddedProgram("GPU sampler (axial cells)",
                              {{GL_VERTEX_SHADER, {"sampler_layout.glsl", "sampler_axial.vert"}},
                               {GL_GEOMETRY_SHADER, withCommon(kCommonFiles, "sampler_axial.geom")},
                               {GL_FRAGMENT_SHADER, fragment}},
                              {{"SAMPLER_AXIAL", ""}});
}

// The cell-local coordinate `b` of a world point in `cell`, as sampler_common.glsl computes it.
float cellLocal(const Grid& grid, const glm::ivec3& cell, const glm::vec3& p, int b) {
  return glsl::worldToCellLocal(grid.lo, grid.cellSize, cell, p)[b];
}

// The axis of an axial projection: the coordinate it runs along (sampler_axial.geom's choice).
int axisCoordinate(const glsl::CellProjection& c) {
  const glm::vec3 m = glm::abs(c.axis);
  return m.x >= m.y && m.x >= m.z ? 0 : (m.y >= m.z ? 1 : 2);
}

// Whether the triangle (p0, p1, p2), world, may put a surface point on a texel line of the linear
// projection's face f: false when its image on the face's plane (facePlaneImage, projective) lies
// off the face, or it lies wholly behind the CoP or beyond the face's plane. Only for culling:
// a triangle kept for nothing is discarded by the clip distances and the fragment shader.
bool imageMayCoverFace(const DomainFace& f, const Grid& grid, const glm::vec3& p0,
                       const glm::vec3& p1, const glm::vec3& p2) {
  // Vertices within rounding of the face's plane (w = 1) stay in.
  constexpr float kBeyondFace = 1.0f + 1e-5f;
  glm::vec3 h[3];
  int behind = 0, beyond = 0;
  const glm::vec3 p[3] = {p0, p1, p2};
  for (int i = 0; i < 3; ++i) {
    h[i] = glsl::facePlaneImage(f.projection, f.face,
                                glsl::worldToCellLocal(grid.lo, grid.cellSize, f.cell, p[i]));
    behind += h[i].z <= 0.0f ? 1 : 0;
    beyond += h[i].z > kBeyondFace ? 1 : 0;
  }
  if (behind == 3 || (beyond == 3 && f.projection.kind == glsl::kProjectionPerspective))
    return false;
  if (behind > 0) return true;  // the image runs through infinity
  glm::vec2 lo(1e30f), hi(-1e30f);
  for (const glm::vec3& v : h) {
    lo = glm::min(lo, glm::vec2(v) / v.z);
    hi = glm::max(hi, glm::vec2(v) / v.z);
  }
  return hi.x >= 0.0f && lo.x <= 1.0f && hi.y >= 0.0f && lo.y <= 1.0f;
}

glsl::SamplerGpuFace faceRecord(const CellComplex& cells, const DomainFace& f) {
  glsl::SamplerGpuFace r;
  r.origin = glm::vec4(f.projection.origin, 0.0f);
  r.axis = glm::vec4(f.projection.axis, 0.0f);
  r.cell = glm::ivec4(f.cell, f.face);
  r.meta = glm::uvec4(uint32_t(f.projection.kind), f.projection.domainMask,
                      cells.triangleOffsets[f.grey], 0u);
  return r;
}

// An empty texel of an external face: outside, decided by the face (representation.h).
constexpr uint32_t kOutsideExternal = withFacePointStatus(0u, false, StatusRule::ExternalFace);
// sampler.frag's mark on a sample's triangle: the line meets it from its back.
constexpr uint32_t kBackFaceBit = 0x80000000u;

}  // namespace

// What one draw holds: faces [first, end) of the grid at slots 0.., the indexed draws of the
// perspective, planar and parallel faces, the points of the axial ones.
struct SamplerBatch {
  size_t end = 0;
  std::vector<glsl::SamplerGpuFace> records;  // by slot
  std::vector<DrawElementsCommand> commands;
  // The indexed draws' triangles (for the fragment shader, which picks its triangle from these
  // by gl_PrimitiveID) and their vertex indices.
  std::vector<uint32_t> triangles, indices;
  std::vector<glm::uvec4> points;
  size_t pairs = 0;   // (face, triangle of its cell) pairs
  size_t culled = 0;  // of those, left out by imageMayCoverFace

  void clear() {
    records.clear();
    commands.clear();
    triangles.clear();
    indices.clear();
    points.clear();
    pairs = culled = 0;
  }
};

namespace {

// Fills `b` with the faces from `first` on: at most `perDraw` of them, and no more triangles than
// kMaxSamplerTrianglesPerDraw unless one face alone has more.
void collectBatch(const ClassifiedGrid& grid, const std::vector<glm::vec3>& positions,
                  const std::vector<glm::uvec3>& triangles, size_t first, size_t perDraw, int T,
                  SamplerBatch& b) {
  const CellComplex& cells = grid.cells;
  b.clear();
  size_t end = first;
  for (; end < grid.faces.size() && end - first < perDraw; ++end) {
    const DomainFace& f = grid.faces[end];
    const uint32_t offset = cells.triangleOffsets[f.grey];
    const uint32_t count = cells.triangleOffsets[f.grey + 1] - offset;
    if (end > first && b.pairs + count > kMaxSamplerTrianglesPerDraw) break;
    b.pairs += count;
    const uint32_t slot = uint32_t(end - first);
    b.records.push_back(faceRecord(cells, f));
    if (f.projection.kind != glsl::kProjectionAxial) {
      const uint32_t start = uint32_t(b.triangles.size());
      b.records.back().meta.z = start;
      for (uint32_t e = offset; e < offset + count; ++e) {
        const uint32_t t = cells.triangleIndices[e];
        const glm::uvec3 tri = triangles[t];
        if (!imageMayCoverFace(f, cells.grid, positions[tri.x], positions[tri.y], positions[tri.z]))
          continue;
        b.triangles.push_back(t);
        b.indices.insert(b.indices.end(), {tri.x, tri.y, tri.z});
      }
      const uint32_t kept = uint32_t(b.triangles.size()) - start;
      if (kept > 0) b.commands.push_back({3 * kept, 1, 3 * start, 0, slot});
      b.culled += count - kept;
      continue;
    }
    // The texel rows along the axis whose centers (j + 1/2) / T the triangle may reach, a row
    // wider on either side than its extent (the shader skips rows it does not reach).
    const int axis = axisCoordinate(f.projection);
    for (uint32_t e = offset; e < offset + count; ++e) {
      const uint32_t t = cells.triangleIndices[e];
      const glm::uvec3 tri = triangles[t];
      float lo = 1e30f, hi = -1e30f;
      for (uint32_t v : {tri.x, tri.y, tri.z}) {
        const float x = cellLocal(cells.grid, f.cell, positions[v], axis);
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      }
      const int j0 = std::max(0, int(std::floor(lo * float(T) - 0.5f)));
      const int j1 = std::min(T - 1, int(std::ceil(hi * float(T) - 0.5f)));
      for (int j = j0; j <= j1; j += glsl::kSamplerRowsPerPoint)
        b.points.emplace_back(slot, t, uint32_t(j),
                              uint32_t(std::min(glsl::kSamplerRowsPerPoint, j1 - j + 1)));
    }
  }
  b.end = end;
}

// The largest atlas side in texels this GL can render to and read back.
int maxAtlasSide() {
  GLint viewport[2] = {0, 0};
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, viewport);
  return std::min({glInteger(GL_MAX_TEXTURE_SIZE), glInteger(GL_MAX_FRAMEBUFFER_WIDTH),
                   glInteger(GL_MAX_FRAMEBUFFER_HEIGHT), viewport[0], viewport[1]});
}

}  // namespace

void GpuSamplerTiming::add(const GpuSamplerTiming& t) {
  using T = GpuSamplerTiming;
  addMembers(*this, t, &T::prepare_seconds, &T::draw_seconds, &T::read_back_seconds,
             &T::decode_seconds, &T::wall_seconds, &T::draws, &T::triangles, &T::culled, &T::faces,
             &T::unresolved_faces);
}

GpuSampler::GpuSampler(GlContext& context, const Mesh& mesh, const GpuSamplerOptions& options)
    : context_(context), options_(options) {
  const Clock::time_point t0 = Clock::now();
  // Storage buffers in every stage: GL 4.5 requires them only in fragment and compute shaders.
  for (const auto& [name, limit] :
       {std::pair<const char*, GLenum>{"vertex", GL_MAX_VERTEX_SHADER_STORAGE_BLOCKS},
        {"geometry", GL_MAX_GEOMETRY_SHADER_STORAGE_BLOCKS},
        {"fragment", GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS}})
    if (glInteger(limit) < 4)
      throw Error(ExitCode::Failure,
                  std::string("The GPU sampler reads the mesh from storage buffers in its ") +
                      name + " shaders, which this GL (" + context_.renderer() + ") allows " +
                      std::to_string(glInteger(limit)) + " of, not 4; use --sampler cpu.");

  std::vector<glsl::SamplerGpuVertex> vertices(mesh.positions.size());
  for (size_t v = 0; v < vertices.size(); ++v) {
    vertices[v].position = glm::vec4(mesh.positions[v], 1.0f);
    const glm::vec3 normal = v < mesh.normals.size() ? mesh.normals[v] : glm::vec3(0.0f);
    const glm::vec3 color = v < mesh.colors.size() ? mesh.colors[v] : glm::vec3(1.0f);
    vertices[v].normal = glm::vec4(normal, 0.0f);
    vertices[v].color = glm::vec4(color, 1.0f);
  }
  std::vector<uint32_t> indices;
  indices.reserve(3 * mesh.triangles.size());
  for (const glm::uvec3& t : mesh.triangles) indices.insert(indices.end(), {t.x, t.y, t.z});
  triangle_count_ = mesh.triangles.size();
  mesh_positions_ = mesh.positions;
  mesh_triangles_ = mesh.triangles;
  const size_t maxBlock = size_t(glInteger(GL_MAX_SHADER_STORAGE_BLOCK_SIZE));
  const size_t vertexBytes = vertices.size() * sizeof(glsl::SamplerGpuVertex);
  const size_t indexBytes = indices.size() * sizeof(uint32_t);
  if (vertexBytes > maxBlock || indexBytes > maxBlock)
    throw Error(ExitCode::Failure, "The mesh (" + std::to_string(vertices.size()) + " vertices, " +
                                       std::to_string(mesh.triangles.size()) +
                                       " triangles) is larger than this "
                                       "GL's storage blocks (GL_MAX_SHADER_STORAGE_BLOCK_SIZE " +
                                       std::to_string(maxBlock) + " bytes); use --sampler cpu.");
  if (vertices.empty() || indices.empty())
    throw Error(ExitCode::Failure, "The GPU sampler was given a mesh without triangles.");
  vertices_ = GlBuffer::fromSpan(std::span<const glsl::SamplerGpuVertex>(vertices),
                                 GL_DYNAMIC_STORAGE_BIT, "sampler vertices");
  triangles_buffer_ = GlBuffer::fromSpan(std::span<const uint32_t>(indices), GL_DYNAMIC_STORAGE_BIT,
                                         "sampler triangles");

  // As LineTracer: a mesh whose vertices all have one color (most: white) gets that color's code
  // on every texel, without interpolation.
  const std::vector<glm::vec3>& colors = mesh.colors;
  uniform_color_ =
      !colors.empty() &&
      std::all_of(colors.begin(), colors.end(), [&](const glm::vec3& c) { return c == colors[0]; });
  if (uniform_color_)
    uniform_color_code_ = encodeColorSrgb8(glm::clamp(colors[0], glm::vec3(0.0f), glm::vec3(1.0f)));

  linear_ = buildSamplerProgram(false);
  axial_ = buildSamplerProgram(true);
  for (const GlProgram* p : {&linear_, &axial_}) {
    p->setUniform("uUniformColor", uniform_color_ ? 1 : 0);
    p->setUniform("uUniformColorCode", unsigned(uniform_color_code_));
  }
  // The indexed draws: the mesh's positions (binding 0) and the slot per instance (binding 1).
  glCreateVertexArrays(1, triangle_array_.out());
  glEnableVertexArrayAttrib(triangle_array_.get(), GLuint(glsl::kSamplerPositionLocation));
  glVertexArrayAttribFormat(triangle_array_.get(), GLuint(glsl::kSamplerPositionLocation), 3,
                            GL_FLOAT, GL_FALSE, GLuint(offsetof(glsl::SamplerGpuVertex, position)));
  glVertexArrayAttribBinding(triangle_array_.get(), GLuint(glsl::kSamplerPositionLocation), 0);
  glVertexArrayVertexBuffer(triangle_array_.get(), 0, vertices_.id(), 0,
                            sizeof(glsl::SamplerGpuVertex));
  glEnableVertexArrayAttrib(triangle_array_.get(), GLuint(glsl::kSamplerSlotLocation));
  glVertexArrayAttribIFormat(triangle_array_.get(), GLuint(glsl::kSamplerSlotLocation), 1,
                             GL_UNSIGNED_INT, 0);
  glVertexArrayAttribBinding(triangle_array_.get(), GLuint(glsl::kSamplerSlotLocation), 1);
  glVertexArrayBindingDivisor(triangle_array_.get(), 1, 1);
  // The axial cells' points (binding 0).
  glCreateVertexArrays(1, point_array_.out());
  glEnableVertexArrayAttrib(point_array_.get(), GLuint(glsl::kSamplerPointLocation));
  glVertexArrayAttribIFormat(point_array_.get(), GLuint(glsl::kSamplerPointLocation), 4,
                             GL_UNSIGNED_INT, 0);
  glVertexArrayAttribBinding(point_array_.get(), GLuint(glsl::kSamplerPointLocation), 0);
  glCreateFramebuffers(1, framebuffer_.out());
  checkGlError("setting up the GPU sampler");
  if (options_.warm_up) warmUp(mesh);
  setup_seconds_ = secondsSince(t0);
}

void GpuSampler::warmUp(const Mesh& mesh) {
  // Drivers compile shaders for real at their first draw (llvmpipe: LLVM, a tenth of a second per
  // program), which would land in the first grid's sampling time. A one-cell grid over the mesh
  // holding its first triangle, with a perspective face (case 0) and an axial one (case 2b),
  // draws with both programs in the sampler's state at the smallest map size.
  ClassifiedGrid grid;
  grid.cells.grid = Grid::aroundBounds(mesh.bounds, 1);
  grid.cells.classes = {CellClass::Grey};
  grid.cells.greyIndex = {0};
  grid.cells.greyCells = {0};
  grid.cells.triangleOffsets = {0, 1};
  grid.cells.triangleIndices = {0};
  grid.cells.externalFaces = {kAllFaces};
  for (BaseCase c : {BaseCase::Case0, BaseCase::Case2b}) {
    DomainFace f;
    f.projection = paperProjection(canonicalExternalMask(c));
    f.face = std::countr_zero(f.projection.domainMask);
    f.layer = uint32_t(grid.faces.size());
    grid.projections.push_back(f.projection);
    grid.faces.push_back(f);
  }
  const GpuSamplerTiming total = total_;
  sample(grid, kWarmUpMapSize);
  total_ = total;
  last_ = GpuSamplerTiming{};
}

GpuSampler::~GpuSampler() = default;

size_t GpuSampler::facesPerDraw(int mapSize) const {
  const size_t tileBytes = size_t(mapSize) * size_t(mapSize) * kAtlasBytesPerTexel;
  const size_t perSide = size_t(std::max(maxAtlasSide() / std::max(mapSize, 1), 1));
  return std::clamp<size_t>(options_.batch_bytes / tileBytes, 1, perSide * perSide);
}

void GpuSampler::ensureAtlas(int mapSize, size_t faces) {
  const int perSide = std::max(maxAtlasSide() / mapSize, 1);
  if (maxAtlasSide() < mapSize)
    throw Error(ExitCode::Failure, "This GL cannot render " + std::to_string(mapSize) + "x" +
                                       std::to_string(mapSize) + " maps (largest framebuffer " +
                                       std::to_string(maxAtlasSide()) + ").");
  int x = int(std::ceil(std::sqrt(double(faces))));
  x = std::clamp(x, 1, perSide);
  const int y = std::clamp(int((faces + size_t(x) - 1) / size_t(x)), 1, perSide);
  const glm::ivec2 tiles(x, y);
  if (atlas_map_size_ == mapSize && size_t(atlas_tiles_.x) * size_t(atlas_tiles_.y) >= faces)
    return;
  atlas_map_size_ = 0;
  const glm::ivec2 size = tiles * mapSize;
  samples_ = GlTexture::create2D(GL_RGBA32UI, size.x, size.y, GL_NEAREST, "sampler samples");
  depth_stencil_ =
      GlTexture::create2D(GL_DEPTH32F_STENCIL8, size.x, size.y, GL_NEAREST, "sampler depth");
  glNamedFramebufferTexture(
      framebuffer_.get(), GL_COLOR_ATTACHMENT0 + glsl::kSamplerSampleAttachment, samples_.id(), 0);
  glNamedFramebufferTexture(framebuffer_.get(), GL_DEPTH_STENCIL_ATTACHMENT, depth_stencil_.id(),
                            0);
  const GLenum buffer = GL_COLOR_ATTACHMENT0 + glsl::kSamplerSampleAttachment;
  glNamedFramebufferDrawBuffers(framebuffer_.get(), 1, &buffer);
  glNamedFramebufferReadBuffer(framebuffer_.get(), buffer);
  const GLenum status = glCheckNamedFramebufferStatus(framebuffer_.get(), GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    throw Error(ExitCode::Failure,
                "The GPU sampler's " + std::to_string(size.x) + "x" + std::to_string(size.y) +
                    " framebuffer is incomplete (status " + std::to_string(status) + ").");
  atlas_map_size_ = mapSize;
  atlas_tiles_ = tiles;
}

void GpuSampler::ensurePointBuffer(size_t points) {
  if (points <= points_capacity_ && points_.id() != 0) return;
  const size_t capacity = std::max<size_t>(points, 1024);
  points_ =
      GlBuffer(capacity * sizeof(glm::uvec4), nullptr, GL_DYNAMIC_STORAGE_BIT, "sampler points");
  points_capacity_ = capacity;
}

namespace {

// The maps of `faces` faces of `texels` texels each before the draws: every texel empty, and
// outside as an external face's empty texel is (an IG cell's get theirs after the draws).
SampledMaps emptyMaps(size_t faces, size_t texels) {
  SampledMaps m;
  m.distance.assign(faces * texels, kDistanceEmpty);
  m.normal.assign(faces * texels, 0u);
  m.color.assign(faces * texels, kOutsideExternal);
  return m;
}

// Throws unless every triangle the cells hold is one of the sampler's mesh, which the draws read.
void checkGridMesh(const CellComplex& cells, size_t triangleCount) {
  for (uint32_t t : cells.triangleIndices)
    if (t >= triangleCount)
      throw Error(ExitCode::Failure, "The GPU sampler was given a grid of another mesh (triangle " +
                                         std::to_string(t) + " of " +
                                         std::to_string(triangleCount) + ").");
}

// The fixed-function state of the draws: the depth test keeps each texel's closest surface point,
// the stencil counts them all, the clip distances bound each face's tile.
void enableSamplerRaster() {
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glDisable(GL_SCISSOR_TEST);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);  // d = L (the line's end: CoP, axis or plane) is the cleared depth 1
  glDepthMask(GL_TRUE);
  // Every fragment that survives the fragment shader is one surface point on its texel's line:
  // the stencil counts them whether or not the depth test keeps it (paper section 3.3.3).
  glEnable(GL_STENCIL_TEST);
  glStencilFunc(GL_ALWAYS, 0, 0xff);
  glStencilOp(GL_INCR, GL_INCR, GL_INCR);
  glStencilMask(0xff);
  for (int d = 0; d < 4; ++d) glEnable(GLenum(GL_CLIP_DISTANCE0 + d));
}

// Undoes enableSamplerRaster and the draws' bindings, for whoever uses the context next.
void disableSamplerRaster() {
  glBindVertexArray(0);
  for (int d = 0; d < 4; ++d) glDisable(GLenum(GL_CLIP_DISTANCE0 + d));
  glDisable(GL_STENCIL_TEST);
  glDisable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glUseProgram(0);
  checkGlError("the GPU sampler");
}

// Decodes face f's tile, at (x0, y0) in the read-back atlas rows `width` texels wide, into the
// maps (and the texels' triangles, when kept): each texel's closest sample, and its fragment
// count capped at kMaxCrossingsPerLine. Returns the face's counts; an IG cell's lines add their
// votes on its CoP to copInside (resolveInteriorStatus).
FaceCounts decodeTile(const DomainFace& f, size_t x0, size_t y0, size_t width, size_t T,
                      std::span<const glm::uvec4> samples, std::span<const uint8_t> counts,
                      SampledMaps& m, std::vector<uint32_t>* triangles,
                      std::vector<int64_t>& copInside) {
  const size_t base = size_t(f.layer) * T * T;
  const bool external = f.external();
  uint32_t total = 0, hidden = 0, truncated = 0;
  for (size_t j = 0; j < T; ++j) {
    const size_t row = (y0 + j) * width + x0;
    for (size_t i = 0; i < T; ++i) {
      const uint32_t n = counts[row + i];
      if (n == 0) continue;
      const uint32_t kept = std::min<uint32_t>(n, kMaxCrossingsPerLine);
      total += kept;
      hidden += kept - 1;
      truncated += n > uint32_t(kMaxCrossingsPerLine) ? 1u : 0u;
      const glm::uvec4& v = samples[row + i];
      const size_t t = base + j * T + i;
      m.distance[t] = uint16_t(std::min<uint32_t>(v.x, kDistanceMaxCode));
      m.normal[t] = uint16_t(v.y);
      m.color[t] = v.z;
      if (triangles) (*triangles)[t] = v.w & ~kBackFaceBit;
      // One crossing per line decides the face point's status (sampling.cpp's rule), so no
      // line can break the alternation: orientation_breaks stays 0, as the CPU's at K = 1.
      // Along the line from the face point to the CoP each crossing flips inside and
      // outside: the CoP's status is the face point's, flipped once per crossing.
      if (!external) copInside[f.grey] += facePointInside(v.z) != (n % 2 == 1) ? 1 : -1;
    }
  }
  FaceCounts c;
  c.crossings = total;
  c.hidden = hidden;
  // One crossing stored per line: every hidden one is beyond the stored layers.
  c.beyond_layers = hidden;
  c.truncated = truncated;
  return c;
}

// The face point status of the empty texels of IG cells' faces (representation.h), which
// the CPU sampler takes from the first surface along the line beyond the cell. Such a line
// has no crossing up to its end, the cell's CoP (all of case 6's lines end there), so its face
// point has the CoP's status, which every line of the cell with crossings tells: the status
// of its face point (from the first crossing's orientation) flipped at each crossing. The
// cell's lines vote; the rule recorded is BeyondCell (decided by surfaces off the line). A
// cell without any crossing on its lines is outside by NoSurface (counted in `unresolved`), as
// the CPU's is when nothing lies beyond.
void resolveInteriorStatus(const std::vector<DomainFace>& faces,
                           const std::vector<int64_t>& copInside, size_t texels, SampledMaps& m,
                           uint64_t& unresolved) {
  for (const DomainFace& f : faces) {
    if (f.external()) continue;
    const int64_t vote = copInside[f.grey];
    if (vote == 0) ++unresolved;
    const uint32_t status = withFacePointStatus(
        0u, vote > 0, vote == 0 ? StatusRule::NoSurface : StatusRule::BeyondCell);
    const size_t base = size_t(f.layer) * texels;
    for (size_t t = base; t < base + texels; ++t)
      if (m.distance[t] == kDistanceEmpty) m.color[t] = status;
  }
}

}  // namespace

size_t GpuSampler::beginDraws(const Grid& grid, int mapSize, size_t faces,
                              GpuSamplerTiming& timing) {
  // The atlas only grows (per map size): allocating one costs about as much as clearing it
  // (llvmpipe: 0.1 s for 32 MiB of fresh memory), and a draw clears and reads only the rows
  // it uses.
  ensureAtlas(mapSize, std::min(faces, facesPerDraw(mapSize)));
  const size_t perDraw =
      std::min({faces, facesPerDraw(mapSize), size_t(atlas_tiles_.x) * size_t(atlas_tiles_.y)});
  const glm::ivec2 atlasSize = atlas_tiles_ * mapSize;
  for (const GlProgram* p : {&linear_, &axial_}) {
    p->setUniform("uGridLo", grid.lo);
    p->setUniform("uCellSize", grid.cellSize);
    p->setUniform("uMapSize", mapSize);
    p->setUniform("uAtlasTiles", atlas_tiles_);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_.get());
  glViewport(0, 0, atlasSize.x, atlasSize.y);
  enableSamplerRaster();
  vertices_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kSamplerVertexBinding));
  triangles_buffer_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kSamplerTriangleBinding));

  const Clock::time_point tg = Clock::now();
  if (slots_.size() < perDraw * sizeof(uint32_t)) {
    std::vector<uint32_t> slots(perDraw);
    for (size_t k = 0; k < perDraw; ++k) slots[k] = uint32_t(k);
    slots_ = GlBuffer::fromSpan(std::span<const uint32_t>(slots), GL_DYNAMIC_STORAGE_BIT,
                                "sampler slots");
  }
  glVertexArrayVertexBuffer(triangle_array_.get(), 1, slots_.id(), 0, sizeof(uint32_t));
  timing.prepare_seconds += secondsSince(tg);
  return perDraw;
}

void GpuSampler::uploadBatch(const SamplerBatch& batch, size_t perDraw) {
  const std::vector<glsl::SamplerGpuFace>& records = batch.records;
  const std::vector<DrawElementsCommand>& commands = batch.commands;
  const std::vector<glm::uvec4>& points = batch.points;
  if (records.size() > faces_capacity_ || faces_buffer_.id() == 0) {
    faces_capacity_ = std::max(records.size(), perDraw);
    faces_buffer_ = GlBuffer(faces_capacity_ * sizeof(glsl::SamplerGpuFace), nullptr,
                             GL_DYNAMIC_STORAGE_BIT, "sampler faces");
    commands_ = GlBuffer(faces_capacity_ * sizeof(DrawElementsCommand), nullptr,
                         GL_DYNAMIC_STORAGE_BIT, "sampler draws");
  }
  faces_buffer_.upload(std::span<const glsl::SamplerGpuFace>(records));
  faces_buffer_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kSamplerFaceBinding));
  if (!commands.empty()) {
    commands_.upload(std::span<const DrawElementsCommand>(commands));
    if (draw_triangles_.size() < batch.triangles.size() * sizeof(uint32_t)) {
      const size_t capacity = std::max<size_t>(batch.triangles.size(), 1 << 16);
      draw_triangles_ = GlBuffer(capacity * sizeof(uint32_t), nullptr, GL_DYNAMIC_STORAGE_BIT,
                                 "sampler draw triangles");
      draw_indices_ = GlBuffer(3 * capacity * sizeof(uint32_t), nullptr, GL_DYNAMIC_STORAGE_BIT,
                               "sampler draw indices");
    }
    draw_triangles_.upload(std::span<const uint32_t>(batch.triangles));
    draw_indices_.upload(std::span<const uint32_t>(batch.indices));
    draw_triangles_.bindBase(GL_SHADER_STORAGE_BUFFER, GLuint(glsl::kSamplerDrawTriangleBinding));
    glVertexArrayElementBuffer(triangle_array_.get(), draw_indices_.id());
  }
  if (!points.empty()) {
    ensurePointBuffer(points.size());
    points_.upload(std::span<const glm::uvec4>(points));
    glVertexArrayVertexBuffer(point_array_.get(), 0, points_.id(), 0, sizeof(glm::uvec4));
  }
}

void GpuSampler::drawBatch(const SamplerBatch& batch, size_t faces, size_t width, size_t rows,
                           GpuSamplerTiming& timing) {
  const Clock::time_point td = Clock::now();
  const size_t drawn = batch.pairs - batch.culled;
  const GLuint zero[4] = {0, 0, 0, 0};
  glEnable(GL_SCISSOR_TEST);
  glScissor(0, 0, GLsizei(width), GLsizei(rows));
  glClearNamedFramebufferuiv(framebuffer_.get(), GL_COLOR, glsl::kSamplerSampleAttachment, zero);
  glClearNamedFramebufferfi(framebuffer_.get(), GL_DEPTH_STENCIL, 0, 1.0f, 0);
  glDisable(GL_SCISSOR_TEST);
  if (!batch.commands.empty()) {
    linear_.use();
    glBindVertexArray(triangle_array_.get());
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, commands_.id());
    glMultiDrawElementsIndirect(GL_TRIANGLES, GL_UNSIGNED_INT, nullptr,
                                GLsizei(batch.commands.size()), sizeof(DrawElementsCommand));
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, 0);
    ++timing.draws;
  }
  if (!batch.points.empty()) {
    axial_.use();
    glBindVertexArray(point_array_.get());
    glDrawArrays(GL_POINTS, 0, GLsizei(batch.points.size()));
    ++timing.draws;
  }
  GlFence().wait("the GPU sampler's draw of " + std::to_string(faces) + " domain faces (" +
                 std::to_string(drawn) + " triangles)");
  timing.draw_seconds += secondsSince(td);
  timing.triangles += drawn;
  timing.culled += batch.culled;
}

void GpuSampler::readBack(size_t width, size_t rows, GpuSamplerTiming& timing) {
  // Only the atlas rows this draw used.
  const Clock::time_point tr = Clock::now();
  read_samples_.resize(rows * width);
  read_counts_.resize(rows * width);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadnPixels(0, 0, GLsizei(width), GLsizei(rows), GL_RGBA_INTEGER, GL_UNSIGNED_INT,
                GLsizei(read_samples_.size() * sizeof(glm::uvec4)), read_samples_.data());
  glReadnPixels(0, 0, GLsizei(width), GLsizei(rows), GL_STENCIL_INDEX, GL_UNSIGNED_BYTE,
                GLsizei(read_counts_.size()), read_counts_.data());
  checkGlError("reading back the GPU sampler's atlas");
  timing.read_back_seconds += secondsSince(tr);
}

SampledMaps GpuSampler::sample(const ClassifiedGrid& grid, int mapSize,
                               const ProgressCallback& progress) {
  const Clock::time_point t0 = Clock::now();
  if (mapSize < 1) throw Error(ExitCode::Usage, "The GPU sampler needs a map size of at least 1.");
  GpuSamplerTiming timing;
  const std::vector<DomainFace>& faces = grid.faces;
  const CellComplex& cells = grid.cells;
  const size_t T = size_t(mapSize);
  const size_t texels = T * T;
  SampledMaps m = emptyMaps(faces.size(), texels);
  if (options_.record_triangles)
    triangles_.assign(faces.size() * texels, kNoSampledTriangle);
  else
    triangles_.clear();
  std::vector<FaceCounts> faceCounts(faces.size());
  // Votes of an IG cell's texels on whether its CoP is inside (resolveInteriorStatus).
  std::vector<int64_t> copInside(cells.greyCount(), 0);
  checkGridMesh(cells, triangle_count_);

  if (!faces.empty()) {
    const size_t perDraw = beginDraws(cells.grid, mapSize, faces.size(), timing);
    const size_t tilesX = size_t(atlas_tiles_.x);
    const size_t width = tilesX * T;
    SamplerBatch batch;
    for (size_t first = 0; first < faces.size();) {
      const Clock::time_point tp = Clock::now();
      collectBatch(grid, mesh_positions_, mesh_triangles_, first, perDraw, mapSize, batch);
      uploadBatch(batch, perDraw);
      timing.prepare_seconds += secondsSince(tp);
      const size_t count = batch.end - first;
      const size_t rows = (count + tilesX - 1) / tilesX * T;
      drawBatch(batch, count, width, rows, timing);
      readBack(width, rows, timing);

      const Clock::time_point tc = Clock::now();
      for (size_t s = 0; s < count; ++s) {
        const DomainFace& f = faces[first + s];
        faceCounts[f.layer] =
            decodeTile(f, (s % tilesX) * T, (s / tilesX) * T, width, T, read_samples_, read_counts_,
                       m, options_.record_triangles ? &triangles_ : nullptr, copInside);
      }
      timing.decode_seconds += secondsSince(tc);
      timing.faces += count;
      first = batch.end;
      if (progress) progress(first, faces.size());
    }
    disableSamplerRaster();
    resolveInteriorStatus(faces, copInside, texels, m, timing.unresolved_faces);
  }

  addFaceCounts(m, faces, faceCounts, cells.greyCount());
  timing.wall_seconds = secondsSince(t0);
  last_ = timing;
  total_.add(timing);
  return m;
}

}  // namespace cr
