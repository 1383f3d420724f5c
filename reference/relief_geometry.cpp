// SPDX-License-Identifier: MIT
#include <cuberelief/reference/relief_geometry.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/gtc/type_ptr.hpp>

#include <cuberelief/search/relief_cpu_env.h>

namespace cr {

namespace {

glm::ivec3 gridCell(const Representation& rep, uint32_t linear) {
  const uint32_t n = uint32_t(rep.grid_n);
  return glm::ivec3(int(linear % n), int(linear / n % n), int(linear / (n * n)));
}

// The corner of G cell g.
glm::vec3 cellLo(const Representation& rep, unsigned g) {
  return rep.grid_lo + rep.cell_size * glm::vec3(gridCell(rep, rep.cells[g].cell));
}

}  // namespace

ReliefGeometry::ReliefGeometry(const Representation& rep, ReliefSearchOptions options)
    : rep_(rep),
      options_(options),
      skip_(buildSkipGrid(rep, options.subcells)),
      env_(reliefCpuEnv(rep, nullptr, &skip_)),
      params_(reliefParams(rep, options, skip_.subcells)) {
  options_.search = ReliefSearch::Skip;
  regionsPerSide_ = std::min(kReliefRegionsPerSide, skip_.subcells);
  regions_ = buildRegions(regionOf_);
}

unsigned ReliefGeometry::attach(RTCDevice device, RTCScene scene) const {
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(geometry, unsigned(regions_.size()));
  // Embree only reads through the pointer; the callbacks take it back as const.
  rtcSetGeometryUserData(geometry, const_cast<ReliefGeometry*>(this));
  rtcSetGeometryBoundsFunction(geometry, boundsCallback, nullptr);
  rtcSetGeometryIntersectFunction(geometry, intersectCallback);
  rtcSetGeometryOccludedFunction(geometry, occludedCallback);
  rtcCommitGeometry(geometry);
  const unsigned id = rtcAttachGeometry(scene, geometry);
  rtcReleaseGeometry(geometry);
  return id;
}

bool ReliefGeometry::searched(unsigned g, const glm::ivec3& sub) const {
  const int b = skip_.subcells;
  const uint8_t code =
      skip_.codes[size_t(g) * size_t(b * b * b) + size_t(sub.x + b * (sub.y + b * sub.z))];
  if ((code & kSubcellReachMask) == 0) return true;  // occupied
  // An empty sub-cell on a face of its cell whose state differs from the W or B cell beyond that
  // face (outside the grid: outside): the whole-grid search finds a jump of state there, at the
  // face, so the search must reach it.
  const int n3 = rep_.grid_n;
  const glm::ivec3 cell = gridCell(rep_, rep_.cells[g].cell);
  const bool inside = (code & kSubcellInside) != 0;
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side) {
      if (sub[a] != (side ? b - 1 : 0)) continue;
      glm::ivec3 nb = cell;
      nb[a] += side ? 1 : -1;
      bool beyondInside = false;
      if (nb[a] >= 0 && nb[a] < n3) {
        const int32_t e = skip_.entries[size_t(nb.x + n3 * (nb.y + n3 * nb.z))];
        if (e >= 0) continue;  // a G cell: its own sub-cells hold any jump
        beyondInside = skipEntryBlack(e);
      }
      if (beyondInside != inside) return true;
    }
  return false;
}

std::vector<ReliefGeometry::Region> ReliefGeometry::buildRegions(
    std::vector<int32_t>& regionOf) const {
  const int b = skip_.subcells;
  const int r = regionsPerSide_;
  const int side = (b + r - 1) / r;  // sub-cells per region side (the last may be narrower)
  const float cell = rep_.cell_size;
  // The box of a region's occupied sub-cells, widened by a thousandth of a sub-cell so that
  // Embree's box test (a few ulps of its own) cannot cull a ray the search would sample there.
  const float pad = 1e-3f * cell / float(b);
  std::vector<Region> regions;
  regionOf.assign(rep_.cells.size() * size_t(r * r * r), -1);
  for (size_t g = 0; g < rep_.cells.size(); ++g) {
    const glm::vec3 clo = cellLo(rep_, unsigned(g));
    for (int rz = 0; rz < r; ++rz)
      for (int ry = 0; ry < r; ++ry)
        for (int rx = 0; rx < r; ++rx) {
          glm::ivec3 lo(b), hi(0);
          for (int z = rz * side; z < std::min(b, (rz + 1) * side); ++z)
            for (int y = ry * side; y < std::min(b, (ry + 1) * side); ++y)
              for (int x = rx * side; x < std::min(b, (rx + 1) * side); ++x) {
                if (!searched(unsigned(g), glm::ivec3(x, y, z))) continue;
                lo = glm::min(lo, glm::ivec3(x, y, z));
                hi = glm::max(hi, glm::ivec3(x + 1, y + 1, z + 1));
              }
          if (lo.x >= hi.x) continue;
          regionOf[g * size_t(r * r * r) + size_t(rx + r * (ry + r * rz))] =
              int32_t(regions.size());
          regions.push_back({uint32_t(g), clo + cell * glm::vec3(lo) / float(b) - pad,
                             clo + cell * glm::vec3(hi) / float(b) + pad});
        }
  }
  return regions;
}

bool ReliefGeometry::intersectPrimitive(unsigned prim, const glm::vec3& o, const glm::vec3& d,
                                        float tnear, float tfar, float& t, glm::vec3& n,
                                        float* samples) const {
  const float len = glm::length(d);
  if (!(len > 0.0f) || !(tfar > tnear)) return false;
  // The search measures t along the unit direction (its bands and tolerances are lengths).
  const glm::vec3 u = d / len;
  const float tn = std::max(tnear, 0.0f) * len;
  const float tf = tfar * len;
  const float cell = rep_.cell_size;
  const Region& region = regions_[prim];
  glsl::ReliefCpuEnv env = env_;
  const glsl::ReliefCpuEnv::ReliefParams& params = params_;
  const glm::vec2 tr = env.reliefBoxInterval(region.lo, region.hi, o, u);
  const float ta = tr.x, tb = tr.y;
  if (!(std::max(ta, tn) < std::min(tb, tf))) return false;
  const glm::vec3 clo = cellLo(rep_, region.g);
  const glm::vec2 tc = env.reliefBoxInterval(clo, clo + glm::vec3(cell), o, u);  // the ray in the
  const float tc0 = tc.x, tc1 = tc.y;                                            // region's G cell

  // The whole-grid search's linear steps run on through consecutive G cells from where they
  // started: the ray's start in the grid, or a nudge past the W or B box it left before them
  // (relief_skip.glsl's skipNextPoint; two-sided, a nudge into each cell). Walking back over the
  // G cells before this one finds that start, so that this search takes the same points, and
  // brackets a crossing between the same two.
  const float nudge = glsl::ReliefCpuEnv{}.kReliefCellNudge * cell;
  const float step = cell / float(options_.linear_steps);
  const int n3 = rep_.grid_n;
  const float rayStart = env.reliefGridSpan(params, o, u, tn, glsl::kNoExit).x;
  float anchor = rayStart;
  if (params.twoSided) {
    anchor = std::max(rayStart, tc0 + nudge);
  } else {
    float tCell = tc0;
    for (int k = 0; k < 3 * n3 && tCell > rayStart; ++k) {
      const glm::ivec3 c = glsl::cellContaining(rep_.grid_lo, cell, n3, o + (tCell - nudge) * u);
      if (env.reliefSkipEntry(c) < 0) {
        anchor = tCell + nudge;
        break;
      }
      const glm::vec3 plo = rep_.grid_lo + cell * glm::vec3(c);
      const glm::vec2 e = env.reliefBoxInterval(plo, plo + glm::vec3(cell), o, u);
      if (!(e.x <= e.y) || !(e.x < tCell)) break;
      tCell = e.x;
    }
  }

  // The range: to the first of those points past the region's exit (the whole-grid search's
  // next point after it); two-sided at most to the cell's exit, where the state starts afresh.
  float to = anchor + std::ceil((tb - anchor) / step) * step;
  if (!(to > tb)) to += step;
  if (params.twoSided) to = std::min(to, tc1);
  // Not cut at tfar: the search's answer is then the same whichever primitive Embree visited
  // first (and shrank tfar to its hit), so the closest of two answers for one crossing (on the
  // face between two boxes) is the same in any order.
  // The start. The origin in the region, or the ray leaving the surface just before it: from the
  // origin, with the start rule there (the start band may go on into the region). Else from the
  // last of the points before the region, with its point test as the state the whole-grid search
  // carries there; before the first of them, from a nudge before the cell (the W or B box's
  // state; two-sided, a nudge past the entry with the cell's own).
  bool entered = ta > tn + kReliefStartReachCells * cell;
  float start = tn;
  if (entered) {
    start = anchor + std::floor((ta - anchor) / step) * step;
    if (!(start < ta)) start -= step;
    if (start < anchor) {
      if (params.twoSided) {
        start = anchor;
      } else if (anchor > rayStart) {
        start = tc0 - nudge;
      } else {
        entered = false;  // at the ray's start in the grid: the search from there
        start = tn;
      }
    }
  }
  if (!(start < to)) return false;
  const auto h = env.traceReliefSkipFrom(params, o, u, start, to, entered);
  if (samples) *samples += h.samples;
  if (!h.hit || h.t < start || h.t > to || h.t > tf) return false;
  // A hit in another primitive's box is that primitive's: its own query brackets it between the
  // same points and reports it, so a hit has one owner whatever order Embree visits them in.
  // One in no primitive's box (an empty sub-cell or a W or B cell: a jump of state at a cell
  // face, a refined point a tolerance off the occupied sub-cells) is kept.
  const glm::vec3 ph = o + h.t * u;
  const glm::ivec3 hc = glsl::cellContaining(rep_.grid_lo, cell, n3, ph);
  const int32_t g = env.reliefSkipEntry(hc);
  if (g >= 0) {
    const int r = regionsPerSide_;
    const glm::vec3 q = (ph - rep_.grid_lo) / cell - glm::vec3(hc);
    const glm::ivec3 rc =
        glm::clamp(glm::ivec3(glm::floor(q * float(r))), glm::ivec3(0), glm::ivec3(r - 1));
    const int32_t owner =
        regionOf_[size_t(g) * size_t(r * r * r) + size_t(rc.x + r * (rc.y + r * rc.z))];
    const auto inBox = [&](const Region& r) {
      return glm::all(glm::greaterThanEqual(ph, r.lo)) && glm::all(glm::lessThanEqual(ph, r.hi));
    };
    // (On the face between two boxes, each query's rounding may put the point in the other's:
    // one in its own box keeps it.)
    if (owner >= 0 && owner != int32_t(prim) && inBox(regions_[size_t(owner)]) && !inBox(region))
      return false;
  }
  t = h.t / len;
  n = h.n;
  return true;
}

ReliefSurfacePoint ReliefGeometry::surfaceAt(unsigned g, const glm::vec3& p,
                                             const glm::vec3& d) const {
  glsl::ReliefCpuEnv env = env_;
  const float len = glm::length(d);
  const glm::vec3 u = len > 0.0f ? d / len : glm::vec3(0.0f);
  const auto cell = env.skipCellSetup(params_, int(g), gridCell(rep_, rep_.cells[g].cell));
  const auto s = env.skipSampleCell(params_, cell, p, u);
  return {env.reliefStoredNormal(s.crossingLayer, s.uv, rep_.texture_size),
          env.reliefStoredColor(s.layer, s.uv, rep_.texture_size)};
}

void ReliefGeometry::boundsCallback(const RTCBoundsFunctionArguments* args) {
  const auto* self = static_cast<const ReliefGeometry*>(args->geometryUserPtr);
  const Region& r = self->regions_[args->primID];
  RTCBounds* b = args->bounds_o;
  b->lower_x = r.lo.x;
  b->lower_y = r.lo.y;
  b->lower_z = r.lo.z;
  b->upper_x = r.hi.x;
  b->upper_y = r.hi.y;
  b->upper_z = r.hi.z;
}

void ReliefGeometry::intersectCallback(const RTCIntersectFunctionNArguments* args) {
  const auto* self = static_cast<const ReliefGeometry*>(args->geometryUserPtr);
  const unsigned n = args->N;
  RTCRayN* rays = RTCRayHitN_RayN(args->rayhit, n);
  RTCHitN* hits = RTCRayHitN_HitN(args->rayhit, n);
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    const glm::vec3 o(RTCRayN_org_x(rays, n, i), RTCRayN_org_y(rays, n, i),
                      RTCRayN_org_z(rays, n, i));
    const glm::vec3 d(RTCRayN_dir_x(rays, n, i), RTCRayN_dir_y(rays, n, i),
                      RTCRayN_dir_z(rays, n, i));
    float t = 0.0f;
    glm::vec3 normal(0.0f);
    const float tfar = RTCRayN_tfar(rays, n, i);
    if (!self->intersectPrimitive(args->primID, o, d, RTCRayN_tnear(rays, n, i), tfar, t, normal))
      continue;
    // Two primitives may answer one crossing with the same t (on the face between their boxes):
    // the lower G cell keeps it, so the hit does not depend on the order Embree visits them in.
    const unsigned cell = self->regions_[args->primID].g;
    if (t == tfar && RTCHitN_geomID(hits, n, i) == args->geomID &&
        RTCHitN_instID(hits, n, i, 0) == args->context->instID[0] &&
        RTCHitN_primID(hits, n, i) <= cell)
      continue;
    RTCRayN_tfar(rays, n, i) = t;
    RTCHitN_Ng_x(hits, n, i) = normal.x;
    RTCHitN_Ng_y(hits, n, i) = normal.y;
    RTCHitN_Ng_z(hits, n, i) = normal.z;
    RTCHitN_u(hits, n, i) = 0.0f;
    RTCHitN_v(hits, n, i) = 0.0f;
    RTCHitN_primID(hits, n, i) = cell;
    RTCHitN_geomID(hits, n, i) = args->geomID;
    for (unsigned l = 0; l < RTC_MAX_INSTANCE_LEVEL_COUNT; ++l)
      RTCHitN_instID(hits, n, i, l) = args->context->instID[l];
  }
}

void ReliefGeometry::occludedCallback(const RTCOccludedFunctionNArguments* args) {
  const auto* self = static_cast<const ReliefGeometry*>(args->geometryUserPtr);
  const unsigned n = args->N;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    const glm::vec3 o(RTCRayN_org_x(args->ray, n, i), RTCRayN_org_y(args->ray, n, i),
                      RTCRayN_org_z(args->ray, n, i));
    const glm::vec3 d(RTCRayN_dir_x(args->ray, n, i), RTCRayN_dir_y(args->ray, n, i),
                      RTCRayN_dir_z(args->ray, n, i));
    float t = 0.0f;
    glm::vec3 normal(0.0f);
    if (self->intersectPrimitive(args->primID, o, d, RTCRayN_tnear(args->ray, n, i),
                                 RTCRayN_tfar(args->ray, n, i), t, normal))
      RTCRayN_tfar(args->ray, n, i) = -std::numeric_limits<float>::infinity();
  }
}

unsigned attachInstance(RTCDevice device, RTCScene scene, RTCScene object,
                        const glm::mat4& objectToWorld) {
  RTCGeometry instance = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(instance, object);
  rtcSetGeometryTimeStepCount(instance, 1);
  // glm is column-major: the 4x4 column-major layout Embree reads.
  rtcSetGeometryTransform(instance, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR,
                          glm::value_ptr(objectToWorld));
  rtcCommitGeometry(instance);
  const unsigned id = rtcAttachGeometry(scene, instance);
  rtcReleaseGeometry(instance);
  return id;
}

ReliefEmbreeBackend::ReliefEmbreeBackend(EmbreeDevice& device, const ReliefGeometry& geometry,
                                         EmbreeCall call)
    : device_(device), geometry_(geometry), call_(call) {
  scene_ = rtcNewScene(device.get());
  geometry.attach(device.get(), scene_);
  rtcCommitScene(scene_);
  device.throwIfError("Embree could not build the relief geometry's scene");
}

ReliefEmbreeBackend::ReliefEmbreeBackend(EmbreeDevice& device, const ReliefGeometry& geometry,
                                         const glm::mat4& objectToWorld, EmbreeCall call)
    : device_(device), geometry_(geometry), call_(call), xf_(objectToWorld) {
  object_ = rtcNewScene(device.get());
  geometry.attach(device.get(), object_);
  rtcCommitScene(object_);
  scene_ = rtcNewScene(device.get());
  attachInstance(device.get(), scene_, object_, objectToWorld);
  rtcCommitScene(scene_);
  device.throwIfError("Embree could not build the instanced relief geometry's scene");
}

ReliefEmbreeBackend::~ReliefEmbreeBackend() {
  rtcReleaseScene(scene_);
  if (object_) rtcReleaseScene(object_);
}

void ReliefEmbreeBackend::trace(std::span<const Ray> rays, std::span<Hit> hits,
                                const BatchHints& hints) {
  traceEmbreeScene(scene_, call_, rays, hits, hints, *this);
  device_.throwIfError("Embree failed while tracing " + std::to_string(rays.size()) +
                       " rays through the relief geometry");
}

void ReliefEmbreeBackend::fill(const Ray& ray, const EmbreeHitRecord& rec, Hit& hit) const {
  fillReliefHit(geometry_, xf_, ray, rec, hit);
}

InstanceTransform::InstanceTransform(const glm::mat4& objectToWorld)
    : toWorld(objectToWorld),
      toObject(glm::inverse(objectToWorld)),
      normalToWorld(glm::transpose(glm::inverse(glm::mat3(objectToWorld)))) {}

void fillReliefHit(const ReliefGeometry& geometry, const InstanceTransform& xf, const Ray& ray,
                   const EmbreeHitRecord& rec, Hit& hit) {
  hit.hit = true;
  hit.t = rec.t;
  hit.prim = rec.prim;
  hit.p = ray.o + rec.t * ray.d;
  const glm::vec3 n = glm::normalize(xf.normalToWorld * rec.ng);
  hit.n = n;
  hit.ng = n;  // the maps store one normal; it serves as both
  const glm::vec3 po = glm::vec3(xf.toObject * glm::vec4(hit.p, 1.0f));
  const glm::vec3 dobj = glm::mat3(xf.toObject) * ray.d;
  hit.color = geometry.surfaceAt(rec.prim, po, dobj).color;
  hit.samples = 0.0f;
}

}  // namespace cr
