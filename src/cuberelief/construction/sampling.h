// SPDX-License-Identifier: MIT
// Sampling the surface onto the domain faces of the G cells (paper section 3.3.2). The paper
// rasterizes each cell's triangles through the projection and keeps the closest fragment by depth
// test; here every texel center's projection line (projection.glsl) is traced with Embree instead,
// which gives the same closest point without tessellating the axial cases' curved patches, and
// gives every other crossing along the line too: the paper's stencil count of occluded fragments
// (section 3.3.3) is the number of crossings behind the first.
//
// Two layers of code: the tracer collects, for each texel, the ordered surface crossings with their
// orientation; the store keeps the first K of each line (distance and shading normal each, the
// first one's color; K = 1 is the paper's maps) and counts the rest as overlap.
#pragma once
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include <cuberelief/cells/cells.h>
#include <cuberelief/cells/projection.h>
#include <cuberelief/representation/representation.h>

namespace cr {

class EmbreeScene;

// One surface crossing along a texel's projection line.
struct Crossing {
  float dist = 0.0f;   // cell-local distance from the face point P' along the line
  uint32_t prim = 0;   // triangle index in the mesh
  float u = 0.0f;      // Embree's barycentric coordinates of the hit on that triangle:
  float v = 0.0f;      //   point = (1-u-v) p0 + u p1 + v p2
  bool front = false;  // dot(geometric normal, line direction) < 0: the line enters the solid here
};

// Crossings kept per texel line: a line that crosses the surface more often than this is cut
// short (and counted in SampledMaps::truncated_lines). 64 crossings along one cell-long segment
// is far beyond any mesh whose grid suits the method; the bound exists so a pathological mesh (a
// fan of coplanar sheets) cannot stall construction.
inline constexpr int kMaxCrossingsPerLine = 64;

// A domain face to sample: one map layer.
struct DomainFace {
  uint32_t grey = 0;   // G index (CellComplex order)
  uint32_t layer = 0;  // map layer (representation.h: a cell's faces in ascending face order)
  glm::ivec3 cell{0};
  int face = 0;  // projection.glsl numbering
  glsl::CellProjection projection{};
  // The class of the cell across the face (W beyond the grid's boundary).
  CellClass across = CellClass::White;

  // Shared with a W cell or on the grid's boundary (CellComplex::externalFaces): its face points
  // are outside the solid. Only IG cells (case 6) have domain faces that are not, whose face points
  // may be inside.
  bool external() const { return across == CellClass::White; }
};

// Every G cell's domain faces (the set bits of its projection's domainMask), in layer order.
std::vector<DomainFace> listDomainFaces(const CellComplex& cells,
                                        std::span<const glsl::CellProjection> projections);

// The crossings of every texel line of one face, ordered by distance, grouped by texel index
// j * T + i (CSR).
struct FaceCrossings {
  int map_size = 0;
  std::vector<uint32_t> offsets;  // T * T + 1
  std::vector<Crossing> crossings;
  std::vector<float> line_length;  // per texel: its line's length L (cell-local)
  uint32_t truncated_lines = 0;    // lines that reached kMaxCrossingsPerLine

  std::span<const Crossing> texel(size_t index) const {
    return {crossings.data() + offsets[index], crossings.data() + offsets[index + 1]};
  }
};

// How texel lines are handed to Embree: one ray per call, or 4 x 4 texel tiles as packets of 16
// (coherent: neighbouring origins, nearly parallel directions). The default is the measured faster
// one (bench/construction_bench.cpp).
enum class TraceCall { Single, Packet16 };
const char* traceCallName(TraceCall c);
inline constexpr TraceCall kDefaultTraceCall = TraceCall::Packet16;

// The surface attributes at a crossing, interpolated from the mesh's vertices.
struct SurfaceAttributes {
  glm::vec3 normal;  // unit shading normal (the geometric one where the vertex normals cancel)
  glm::vec3 color;   // linear RGB
};

// Traces projection lines of the cells of one grid through a mesh's Embree scene. A line runs from
// a face point P' into the cell for its length L; any hit on it is geometry inside the closed cell.
// All calls are const and thread-safe.
class LineTracer {
 public:
  LineTracer(const EmbreeScene& scene, const Grid& grid, TraceCall call = kDefaultTraceCall);

  // The crossings of the line (cell-local, in cell `cell`), ordered by distance; returns how many
  // were written to `out` (at most out.size()). Sets *truncated when the line had more.
  int traceLine(glm::ivec3 cell, const glsl::ProjectionLine& line, std::span<Crossing> out,
                bool* truncated = nullptr) const;
  // The crossings of all T x T texel lines of one face.
  void traceFace(const DomainFace& face, int mapSize, FaceCrossings& out) const;
  SurfaceAttributes attributesAt(const Crossing& c) const;
  // Whether the start of a line (its face point) is inside the solid, for a line with no crossing
  // in the cell: from the orientation of the first surface beyond, along the line and past the
  // cell (a back face first means inside; nothing at all means outside). src/DESIGN.md 3.3:
  // orientation is robust to holes where the parity of crossings is not.
  // *found (when given) says whether there was a surface at all.
  bool lineStartInside(glm::ivec3 cell, const glsl::ProjectionLine& line,
                       int* found = nullptr) const;

  // True when every vertex has the same color (most meshes have none: white); attributesAt then
  // returns uniformColor() without interpolating.
  bool hasUniformColor() const { return uniform_color_; }
  glm::vec3 uniformColor() const { return color_; }
  const Grid& grid() const { return grid_; }
  TraceCall call() const { return call_; }
  // World distance under which two hits along a line are one crossing (see sampling.cpp).
  float mergeDistance() const { return merge_world_; }

 private:
  void traceFaceSingle(const DomainFace& face, int mapSize, FaceCrossings& out) const;
  void traceFacePackets(const DomainFace& face, int mapSize, FaceCrossings& out) const;
  // Traces the rest of a line from world parameter tnear, appending to list[0, count), `calls`
  // Embree calls already spent on it. Returns the new count (at most kMaxCrossingsPerLine; list has
  // room for one more) and sets *cut when the line had more crossings or calls than allowed.
  int continueLine(glm::vec3 org, glm::vec3 dir, float tnear, float tfar, Crossing* list, int count,
                   int calls, bool* cut) const;
  // Adds the hit at world parameter t on triangle prim to the ordered list, merging it with the
  // previous crossing when they are the same crossing (see sampling.cpp). Returns the new count.
  int addHit(Crossing* list, int count, float t, uint32_t prim, float u, float v, bool front) const;

  const EmbreeScene& scene_;
  Grid grid_;
  TraceCall call_;
  float merge_world_ = 0.0f;
  bool uniform_color_ = false;  // every vertex has the same color, color_
  glm::vec3 color_{1.0f};
};

using FaceVisitor = std::function<void(const DomainFace&, const FaceCrossings&)>;
// Called after each face, from worker threads, with the number of faces done so far.
using ProgressCallback = std::function<void(size_t done, size_t total)>;

// Traces all faces in parallel (TBB, one face per task) and hands each face's crossings to `visit`,
// concurrently for different faces, exactly once per face. What `visit` writes per face (its own
// layer) is therefore independent of the thread count.
void traceDomainFaces(const LineTracer& tracer, std::span<const DomainFace> faces, int mapSize,
                      const FaceVisitor& visit, const ProgressCallback& progress = {});

// The sampled maps: each texel line's first K crossings, encoded as representation.h says.
struct SampledMaps {
  // distance and normal: (faces + extra_layers) * T^2, laid out as Representation's (face_layers);
  // color: faces * T^2. kDistanceEmpty where a line has no crossing of that rank; normal 0 there.
  std::vector<uint16_t> distance;
  std::vector<uint16_t> normal;       // oct16PackPrecise of the shading normal (octahedral.h)
  std::vector<uint32_t> color;        // encodeColorSrgb8 of the first crossing, alpha = face point
                                      // status (representation.h)
  std::vector<uint32_t> face_layers;  // per face, packFaceLayers; empty = one layer each
  uint32_t extra_layers = 0;
  std::vector<uint32_t> cell_crossings;  // per G cell
  std::vector<uint32_t> cell_hidden;     // per G cell: crossings behind their line's first one
  uint64_t crossings = 0;
  uint64_t hidden_crossings = 0;
  uint64_t crossings_beyond_layers = 0;  // crossings past the stored ones
  uint64_t orientation_breaks = 0;       // lines whose crossings do not alternate (BuildStats)
  uint64_t truncated_lines = 0;
  double overlapRatio() const {
    return crossings ? double(hidden_crossings) / double(crossings) : 0.0;
  }
};
// One face's counts, as a sampler gathers them (SampledMaps' fields of the same names).
struct FaceCounts {
  uint32_t crossings = 0, hidden = 0, beyond_layers = 0, orientation_breaks = 0, truncated = 0;
};
// Sums per-face counts (indexed by layer) into the maps' per-cell and total counts.
void addFaceCounts(SampledMaps& m, std::span<const DomainFace> faces,
                   std::span<const FaceCounts> counts, size_t greyCount);
// Samples the faces' maps keeping up to maxLayers crossings per texel line (1..kMaxCrossingLayers);
// each face gets as many layers as its own most crossed line needs, up to maxLayers. `surface`
// (resolved, not Auto) decides the status of an external face's empty lines: outside for a solid;
// two-sided, the side of the first sheet beyond, as on IG cells' faces (representation.h).
SampledMaps sampleMaps(const LineTracer& tracer, std::span<const DomainFace> faces,
                       size_t greyCount, int mapSize, int maxLayers,
                       const ProgressCallback& progress = {},
                       SurfaceRule surface = SurfaceRule::Solid);
// The paper's maps: the first crossing of each line only.
SampledMaps sampleSingleLayer(const LineTracer& tracer, std::span<const DomainFace> faces,
                              size_t greyCount, int mapSize, const ProgressCallback& progress = {});

}  // namespace cr
