// SPDX-License-Identifier: MIT
#include <cuberelief/construction/sampling.h>

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <limits>

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <cuberelief/cells/octahedral.h>
#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/representation/codecs.h>
#include <cuberelief/representation/representation.h>

namespace cr {

namespace {

// Two hits along one line closer than the merge distance are one crossing seen twice: a line
// through a shared edge or vertex may hit every triangle there, at parameters that differ by the
// rounding of Embree's intersection test, which works on vertex - origin differences and so errs
// by ulps of the coordinates' magnitude. Measured with merging off (bunny00, its 1.2M-face
// subdivision and fandisk at N = 8): repeated hits of one crossing lie within 1 ulp (3 of 14K
// consecutive pairs on fandisk, none on the bunnies: the nextafter step already skips equal
// parameters), and distinct crossings are 16 ulps apart or more (7 pairs between 16 and 64 ulps,
// all in and out again, as a line that grazes an edge does). kCrossingMergeUlps = 8 sits between
// the two. Where the
// coordinates are small, kCrossingMergeCells keeps a floor under half the finest distance code (a
// line is at least kFitMargin = 1/4 cell long, so a code is at least 0.25 / 65534 = 3.8e-6 cell).
constexpr float kCrossingMergeCells = 1e-6f;
constexpr float kCrossingMergeUlps = 8.0f;

// Embree calls per line: each call finds the next hit or ends the line, and a hit is either a new
// crossing or merged into the previous one. Merges are few (one per extra triangle at a shared
// vertex), so four calls per kept crossing bound the loop without cutting real crossings short.
constexpr int kMaxCallsPerLine = 4 * kMaxCrossingsPerLine;

constexpr int kTile = 4;  // packets of 16 cover 4 x 4 texels
// Once a tile's packet has no more than this many lanes still going (lines with several
// crossings), the rest of their lines are traced one ray at a time: a packet call costs several
// single-ray calls. Measured on bunny00 and its 1.2M-face subdivision at N = 8: 2, 4 and 8 are
// within noise of each other and about 10% faster than packets to the end.
constexpr int kMinPacketLanes = 4;

struct LineRay {
  glm::vec3 org;  // world
  glm::vec3 dir;  // unit (the grid's scale is uniform, so a unit cell-local direction is unit)
  float tfar;     // world length of the segment
};

LineRay worldRay(const Grid& grid, glm::ivec3 cell, const glsl::ProjectionLine& line) {
  LineRay r;
  r.org = glsl::cellLocalToWorld(grid.lo, grid.cellSize, cell, line.start);
  r.dir = line.dir;
  r.tfar = line.length * grid.cellSize;
  return r;
}

// Embree's Ng points out of the front of a counter-clockwise triangle (RTC_GEOMETRY_TYPE_TRIANGLE),
// the mesh's outside (mesh.h), so a line against Ng enters the solid.
bool frontFacing(float nx, float ny, float nz, glm::vec3 dir) {
  return nx * dir.x + ny * dir.y + nz * dir.z < 0.0f;
}

glsl::ProjectionLine texelLine(const DomainFace& face, int mapSize, int i, int j) {
  return glsl::projectionLine(face.projection, face.face,
                              glsl::texelCenterUV(glm::ivec2(i, j), mapSize));
}

}  // namespace

const char* traceCallName(TraceCall c) {
  return c == TraceCall::Single ? "rtcIntersect1" : "rtcIntersect16";
}

std::vector<DomainFace> listDomainFaces(const CellComplex& cells,
                                        std::span<const glsl::CellProjection> projections) {
  std::vector<DomainFace> faces;
  uint32_t layer = 0;
  for (size_t g = 0; g < cells.greyCount(); ++g)
    for (int f = 0; f < 6; ++f)
      if (glsl::isDomainFace(projections[g], f)) {
        DomainFace d;
        d.grey = uint32_t(g);
        d.layer = layer++;
        d.cell = cells.greyCoords(g);
        d.face = f;
        d.projection = projections[g];
        d.across = cells.classOf(d.cell + kFaceNeighbor[f]);
        faces.push_back(d);
      }
  return faces;
}

LineTracer::LineTracer(const EmbreeScene& scene, const Grid& grid, TraceCall call)
    : scene_(scene), grid_(grid), call_(call) {
  const Bounds3 cube = grid.cubeBounds();
  const float magnitude = std::max(glm::length(glm::abs(cube.lo)), glm::length(glm::abs(cube.hi)));
  merge_world_ =
      std::max(kCrossingMergeCells * grid.cellSize, kCrossingMergeUlps * FLT_EPSILON * magnitude);
  // Most meshes have no colors (all white): then one color serves every crossing, and the
  // interpolation per texel is skipped.
  const std::vector<glm::vec3>& colors = scene.mesh().colors;
  uniform_color_ =
      !colors.empty() &&
      std::all_of(colors.begin(), colors.end(), [&](const glm::vec3& c) { return c == colors[0]; });
  if (uniform_color_) color_ = glm::clamp(colors[0], glm::vec3(0.0f), glm::vec3(1.0f));
}

int LineTracer::addHit(Crossing* list, int count, float t, uint32_t prim, float u, float v,
                       bool front) const {
  const float dist = t / grid_.cellSize;
  if (count > 0 && (dist - list[count - 1].dist) * grid_.cellSize <= merge_world_) {
    // The same crossing on a neighbouring triangle; or, with the opposite orientation, a line
    // that touches the surface (a silhouette edge) or crosses a sheet thinner than the merge
    // distance: it enters and leaves at one point, so the pair cancels and the line's inside /
    // outside status behind it stays right.
    return list[count - 1].front == front ? count : count - 1;
  }
  Crossing& c = list[count];
  c.dist = dist;
  c.prim = prim;
  c.u = u;
  c.v = v;
  c.front = front;
  return count + 1;
}

int LineTracer::continueLine(glm::vec3 org, glm::vec3 dir, float tnear, float tfar, Crossing* list,
                             int count, int calls, bool* cut) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  setRtcRay(rh, org, dir, tnear, tfar);
  for (; calls < kMaxCallsPerLine; ++calls) {
    rh.ray.tnear = tnear;
    rh.ray.tfar = tfar;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_.get(), &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return count;
    count = addHit(list, count, rh.ray.tfar, rh.hit.primID, rh.hit.u, rh.hit.v,
                   frontFacing(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z, dir));
    if (count > kMaxCrossingsPerLine) {
      *cut = true;
      return kMaxCrossingsPerLine;
    }
    // Strictly beyond this hit: the same triangle gives the same t for the same ray, so it cannot
    // be found again, and a neighbour at the same point is found next and merged.
    tnear = std::nextafter(rh.ray.tfar, FLT_MAX);
  }
  *cut = true;
  return count;
}

int LineTracer::traceLine(glm::ivec3 cell, const glsl::ProjectionLine& line,
                          std::span<Crossing> out, bool* truncated) const {
  const LineRay lr = worldRay(grid_, cell, line);
  // One slot beyond kMaxCrossingsPerLine tells a truncated line from a full one.
  Crossing scratch[kMaxCrossingsPerLine + 1];
  bool cut = false;
  int count = continueLine(lr.org, lr.dir, 0.0f, lr.tfar, scratch, 0, 0, &cut);
  if (size_t(count) > out.size()) {
    count = int(out.size());
    cut = true;
  }
  std::copy(scratch, scratch + count, out.begin());
  if (truncated) *truncated = cut;
  return count;
}

bool LineTracer::lineStartInside(glm::ivec3 cell, const glsl::ProjectionLine& line,
                                 int* found) const {
  const LineRay lr = worldRay(grid_, cell, line);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  setRtcRay(rh, lr.org, lr.dir, 0.0f, std::numeric_limits<float>::infinity());
  rtcIntersect1(scene_.get(), &ctx, &rh);
  if (found) *found = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  return !frontFacing(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z, lr.dir);
}

void LineTracer::traceFace(const DomainFace& face, int mapSize, FaceCrossings& out) const {
  out.map_size = mapSize;
  out.offsets.assign(size_t(mapSize) * size_t(mapSize) + 1, 0);
  out.line_length.resize(size_t(mapSize) * size_t(mapSize));
  out.crossings.clear();
  out.truncated_lines = 0;
  if (call_ == TraceCall::Single)
    traceFaceSingle(face, mapSize, out);
  else
    traceFacePackets(face, mapSize, out);
}

void LineTracer::traceFaceSingle(const DomainFace& face, int mapSize, FaceCrossings& out) const {
  Crossing buffer[kMaxCrossingsPerLine];
  for (int j = 0; j < mapSize; ++j)
    for (int i = 0; i < mapSize; ++i) {
      bool cut = false;
      const glsl::ProjectionLine line = texelLine(face, mapSize, i, j);
      out.line_length[size_t(j) * size_t(mapSize) + size_t(i)] = line.length;
      const int n = traceLine(face.cell, line, buffer, &cut);
      out.crossings.insert(out.crossings.end(), buffer, buffer + n);
      out.offsets[size_t(j) * size_t(mapSize) + size_t(i) + 1] = uint32_t(out.crossings.size());
      out.truncated_lines += cut ? 1u : 0u;
    }
}

void LineTracer::traceFacePackets(const DomainFace& face, int mapSize, FaceCrossings& out) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  const size_t T = size_t(mapSize);
  // One band of kTile rows at a time: tiles append their lanes' crossings to `band` in tile order,
  // then the band's texels are copied out in texel order.
  std::vector<Crossing> band;
  std::vector<uint32_t> bandStart(kTile * T), bandCount(kTile * T);
  Crossing lane[16][kMaxCrossingsPerLine + 1];
  for (int j0 = 0; j0 < mapSize; j0 += kTile) {
    band.clear();
    for (int i0 = 0; i0 < mapSize; i0 += kTile) {
      // Not zero-initialized: the lanes below set every field Embree reads (1.3 KB per tile).
      alignas(64) RTCRayHit16 rh;
      alignas(64) int valid[16];
      float end[16];
      glm::vec3 dir[16];
      int count[16] = {};
      bool cut[16] = {};
      int active = 0;
      for (int k = 0; k < 16; ++k) {
        const int i = i0 + (k & 3), j = j0 + (k >> 2);
        if (i >= mapSize || j >= mapSize) {
          // Off the map (T not a multiple of 4): an inactive lane, with harmless values anyway.
          valid[k] = 0;
          setRtcRay16(rh, k, glm::vec3(0.0f), glm::vec3(0.0f, 0.0f, 1.0f), 0.0f, -1.0f, 0u);
          continue;
        }
        const glsl::ProjectionLine line = texelLine(face, mapSize, i, j);
        out.line_length[size_t(j) * T + size_t(i)] = line.length;
        const LineRay lr = worldRay(grid_, face.cell, line);
        valid[k] = -1;
        ++active;
        setRtcRay16(rh, k, lr.org, lr.dir, 0.0f, lr.tfar);
        end[k] = lr.tfar;
        dir[k] = lr.dir;
      }
      int call = 0;
      for (; call < kMaxCallsPerLine && active > kMinPacketLanes; ++call) {
        rtcIntersect16(valid, scene_.get(), &ctx, &rh);
        for (int k = 0; k < 16; ++k) {
          if (!valid[k]) continue;
          if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
            valid[k] = 0;
            --active;
            continue;
          }
          const float t = rh.ray.tfar[k];
          count[k] = addHit(lane[k], count[k], t, rh.hit.primID[k], rh.hit.u[k], rh.hit.v[k],
                            frontFacing(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k], dir[k]));
          if (count[k] > kMaxCrossingsPerLine || call + 1 == kMaxCallsPerLine) {
            count[k] = std::min(count[k], kMaxCrossingsPerLine);
            cut[k] = true;
            valid[k] = 0;
            --active;
            continue;
          }
          rh.ray.tnear[k] = std::nextafter(t, FLT_MAX);  // see continueLine
          rh.ray.tfar[k] = end[k];
          rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        }
      }
      // The few lanes still going (lines with several crossings) finish one ray at a time.
      for (int k = 0; k < 16 && active > 0; ++k)
        if (valid[k]) {
          const glm::vec3 org(rh.ray.org_x[k], rh.ray.org_y[k], rh.ray.org_z[k]);
          count[k] =
              continueLine(org, dir[k], rh.ray.tnear[k], end[k], lane[k], count[k], call, &cut[k]);
        }
      for (int k = 0; k < 16; ++k) {
        const int i = i0 + (k & 3), j = j0 + (k >> 2);
        if (i >= mapSize || j >= mapSize) continue;
        const size_t b = size_t(j - j0) * T + size_t(i);
        bandStart[b] = uint32_t(band.size());
        bandCount[b] = uint32_t(count[k]);
        band.insert(band.end(), lane[k], lane[k] + count[k]);
        out.truncated_lines += cut[k] ? 1u : 0u;
      }
    }
    for (int j = j0; j < std::min(j0 + kTile, mapSize); ++j)
      for (int i = 0; i < mapSize; ++i) {
        const size_t b = size_t(j - j0) * T + size_t(i);
        out.crossings.insert(out.crossings.end(), band.begin() + bandStart[b],
                             band.begin() + bandStart[b] + bandCount[b]);
        out.offsets[size_t(j) * T + size_t(i) + 1] = uint32_t(out.crossings.size());
      }
  }
}

SurfaceAttributes LineTracer::attributesAt(const Crossing& c) const {
  SurfaceAttributes a;
  a.normal = scene_.interpolate(scene_.mesh().normals, c.prim, c.u, c.v);
  a.color = uniform_color_ ? color_ : scene_.interpolate(scene_.mesh().colors, c.prim, c.u, c.v);
  const float len = glm::length(a.normal);
  if (len > 0.0f && std::isfinite(len)) {
    a.normal /= len;
  } else {
    const Mesh& mesh = scene_.mesh();
    const glm::uvec3 tri = mesh.triangles[c.prim];
    const glm::vec3 p0 = mesh.positions[tri.x];
    a.normal = glm::normalize(glm::cross(mesh.positions[tri.y] - p0, mesh.positions[tri.z] - p0));
  }
  a.color = glm::clamp(a.color, glm::vec3(0.0f), glm::vec3(1.0f));
  return a;
}

void traceDomainFaces(const LineTracer& tracer, std::span<const DomainFace> faces, int mapSize,
                      const FaceVisitor& visit, const ProgressCallback& progress) {
  tbb::enumerable_thread_specific<FaceCrossings> scratch;
  std::atomic<size_t> done{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, faces.size(), 1),
                    [&](const tbb::blocked_range<size_t>& r) {
                      FaceCrossings& fc = scratch.local();
                      for (size_t f = r.begin(); f < r.end(); ++f) {
                        tracer.traceFace(faces[f], mapSize, fc);
                        visit(faces[f], fc);
                        const size_t d = ++done;
                        if (progress) progress(d, faces.size());
                      }
                    });
}

SampledMaps sampleMaps(const LineTracer& tracer, std::span<const DomainFace> faces,
                       size_t greyCount, int mapSize, int maxLayers,
                       const ProgressCallback& progress, SurfaceRule surface) {
  const bool twoSided = surface == SurfaceRule::TwoSided;
  const int K = std::clamp(maxLayers, 1, kMaxCrossingLayers);
  SampledMaps m;
  const size_t texels = size_t(mapSize) * size_t(mapSize);
  m.distance.assign(faces.size() * texels, kDistanceEmpty);
  m.normal.assign(faces.size() * texels, 0u);
  m.color.assign(faces.size() * texels, 0u);
  // Per face: its crossing layers and the extra ones (crossings 1..K-1), packed after all faces.
  std::vector<uint32_t> layerCount(faces.size(), 1);
  std::vector<std::vector<uint16_t>> extraDistance(faces.size());
  std::vector<std::vector<uint16_t>> extraNormal(faces.size());
  std::vector<FaceCounts> counts(faces.size());
  const bool uniform = tracer.hasUniformColor();
  const uint32_t uniformCode = encodeColorSrgb8(tracer.uniformColor());
  traceDomainFaces(
      tracer, faces, mapSize,
      [&](const DomainFace& face, const FaceCrossings& fc) {
        const size_t base = size_t(face.layer) * texels;
        uint32_t total = 0, hidden = 0, beyond = 0, breaks = 0;
        size_t most = 0;
        for (size_t t = 0; t < texels; ++t) most = std::max(most, fc.texel(t).size());
        const uint32_t layers = uint32_t(std::clamp<size_t>(most, 1, size_t(K)));
        layerCount[face.layer] = layers;
        extraDistance[face.layer].assign((layers - 1) * texels, kDistanceEmpty);
        extraNormal[face.layer].assign((layers - 1) * texels, 0u);
        for (int j = 0; j < mapSize; ++j)
          for (int i = 0; i < mapSize; ++i) {
            const size_t t = size_t(j) * size_t(mapSize) + size_t(i);
            const std::span<const Crossing> cs = fc.texel(t);
            total += uint32_t(cs.size());
            // The face point's status (representation.h): inside when the line's first crossing
            // leaves the solid (on an external face too: there the orientation overrides the
            // face's "outside", which only an open or self-crossing surface contradicts); on a
            // line without one, outside on a solid's external face, elsewhere inside when the
            // first surface beyond the cell is seen from its back. (Two-sided, a face next to a W
            // cell may still lie behind a sheet: a W cell is only "not cut".)
            bool inside = false;
            StatusRule rule = StatusRule::ExternalFace;
            if (!cs.empty()) {
              inside = !cs.front().front;
              rule = StatusRule::FirstCrossing;
            } else if (!twoSided && face.across == CellClass::Black) {
              // The face point lies on a B cell's face, inside the closed surface: no ray needed
              // (bunny00_sub2 at N = 16: 1.5M of the 4.7M lines without a crossing, about 0.18 s
              // of the sampling's 1.86 s).
              inside = true;
              rule = StatusRule::BeyondCell;
            } else if (!face.external() || twoSided) {
              const glsl::ProjectionLine line = glsl::projectionLine(
                  face.projection, face.face, glsl::texelCenterUV({i, j}, mapSize));
              int found = 0;
              inside = tracer.lineStartInside(face.cell, line, &found);
              rule = found ? StatusRule::BeyondCell : StatusRule::NoSurface;
            }
            if (cs.empty()) {
              m.color[base + t] = withFacePointStatus(0u, inside, rule);
              continue;
            }
            hidden += uint32_t(cs.size() - 1);
            beyond += uint32_t(cs.size() > layers ? cs.size() - layers : 0);
            // A closed, consistently oriented surface alternates: entering where the line is
            // outside, leaving where it is inside.
            bool state = inside, alternates = true;
            for (size_t k = 0; k < std::min<size_t>(cs.size(), layers); ++k) {
              if (cs[k].front == state) alternates = false;
              state = !state;
            }
            if (!alternates) ++breaks;
            const float length = fc.line_length[t];
            for (size_t k = 0; k < std::min<size_t>(cs.size(), layers); ++k) {
              const SurfaceAttributes a = tracer.attributesAt(cs[k]);
              const uint16_t code = encodeDistance(cs[k].dist, length);
              const uint16_t normal = uint16_t(glsl::oct16PackPrecise(a.normal));
              if (k == 0) {
                m.distance[base + t] = code;
                m.normal[base + t] = normal;
                m.color[base + t] = withFacePointStatus(
                    uniform ? uniformCode : encodeColorSrgb8(a.color), inside, rule);
              } else {
                extraDistance[face.layer][(k - 1) * texels + t] = code;
                extraNormal[face.layer][(k - 1) * texels + t] = normal;
              }
            }
          }
        counts[face.layer] = {total, hidden, beyond, breaks, fc.truncated_lines};
      },
      progress);
  m.face_layers.resize(faces.size());
  for (size_t l = 0; l < faces.size(); ++l) {
    m.face_layers[l] = packFaceLayers(m.extra_layers, layerCount[l]);
    m.extra_layers += layerCount[l] - 1;
    m.distance.insert(m.distance.end(), extraDistance[l].begin(), extraDistance[l].end());
    m.normal.insert(m.normal.end(), extraNormal[l].begin(), extraNormal[l].end());
  }
  addFaceCounts(m, faces, counts, greyCount);
  return m;
}

void addFaceCounts(SampledMaps& m, std::span<const DomainFace> faces,
                   std::span<const FaceCounts> counts, size_t greyCount) {
  m.cell_crossings.assign(greyCount, 0);
  m.cell_hidden.assign(greyCount, 0);
  for (const DomainFace& face : faces) {
    const FaceCounts& c = counts[face.layer];
    m.cell_crossings[face.grey] += c.crossings;
    m.cell_hidden[face.grey] += c.hidden;
    m.crossings += c.crossings;
    m.hidden_crossings += c.hidden;
    m.crossings_beyond_layers += c.beyond_layers;
    m.orientation_breaks += c.orientation_breaks;
    m.truncated_lines += c.truncated;
  }
}

SampledMaps sampleSingleLayer(const LineTracer& tracer, std::span<const DomainFace> faces,
                              size_t greyCount, int mapSize, const ProgressCallback& progress) {
  return sampleMaps(tracer, faces, greyCount, mapSize, 1, progress);
}

}  // namespace cr
