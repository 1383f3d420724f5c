// SPDX-License-Identifier: MIT
#include <cuberelief/relief_geometry.h>

#include <algorithm>
#include <limits>

#include <glm/gtc/type_ptr.hpp>

#include <cuberelief/relief_cpu_env.h>

namespace cr {

namespace {

glm::ivec3 gridCell(const Representation& rep, uint32_t linear) {
  const uint32_t n = uint32_t(rep.grid_n);
  return glm::ivec3(int(linear % n), int(linear / n % n), int(linear / (n * n)));
}

glm::vec3 cellLo(const Representation& rep, unsigned prim) {
  return rep.grid_lo + rep.cell_size * glm::vec3(gridCell(rep, rep.cells[prim].cell));
}

}  // namespace

ReliefGeometry::ReliefGeometry(const Representation& rep, ReliefSearchOptions options)
    : rep_(rep), options_(options), skip_(buildSkipGrid(rep, options.subcells)) {
  options_.search = ReliefSearch::Skip;
}

unsigned ReliefGeometry::attach(RTCDevice device, RTCScene scene) const {
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(geometry, unsigned(rep_.cells.size()));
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

bool ReliefGeometry::intersectCell(unsigned prim, const glm::vec3& o, const glm::vec3& d,
                                   float tnear, float tfar, float& t, glm::vec3& n,
                                   float* samples) const {
  const float len = glm::length(d);
  if (!(len > 0.0f) || !(tfar > tnear)) return false;
  // The search measures t along the unit direction (its bands and tolerances are lengths).
  const glm::vec3 u = d / len;
  const float tn = std::max(tnear, 0.0f) * len;
  const float tf = tfar * len;
  const glm::vec3 lo = cellLo(rep_, prim);
  const glm::vec3 hi = lo + glm::vec3(rep_.cell_size);
  float ta = -std::numeric_limits<float>::infinity();
  float tb = std::numeric_limits<float>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (u[a] == 0.0f) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    const float t0 = (lo[a] - o[a]) / u[a];
    const float t1 = (hi[a] - o[a]) / u[a];
    ta = std::max(ta, std::min(t0, t1));
    tb = std::min(tb, std::max(t0, t1));
  }
  // The search of the grid takes its first point past a cell's exit a nudge beyond it; so does
  // this one (the range ends a nudge further, so that the point is the search's own, not moved by
  // this slab test's rounding), and a crossing near the exit is bracketed by the same two points.
  const float nudge = glsl::ReliefCpuEnv{}.kReliefCellNudge * rep_.cell_size;
  const float from = std::max(ta, tn);
  const float to = std::min(tb + 2.0f * nudge, tf);
  if (!(from < to)) return false;

  glsl::ReliefCpuEnv env = reliefCpuEnv(rep_, nullptr, &skip_);
  const glsl::ReliefCpuEnv::ReliefParams params = reliefParams(rep_, options_, skip_.subcells);
  // The origin in this cell: the start rule there. Entering it: the state the whole-grid search
  // would carry in, the point test a nudge before the entry (in the cell the ray comes from; the
  // search compares the cell's first sample with it, so a jump of state at the face is a hit as it
  // is there), two-sided the cell's own state (the whole-grid search starts afresh in each cell).
  // Unless the ray left the surface just before: then from its origin (the start band goes on).
  const bool entered = ta > tn + kReliefStartReachCells * rep_.cell_size;
  const float start = !entered ? tn : (params.twoSided ? from : from - nudge);
  const auto h = env.traceReliefSkipFrom(params, o, u, start, to, entered);
  if (samples) *samples += h.samples;
  // From the origin, a hit before the entry is another cell's (its own query finds it).
  if (!h.hit || h.t < (entered ? start : from) || h.t > to) return false;
  t = h.t / len;
  n = h.n;
  return true;
}

ReliefSurfacePoint ReliefGeometry::surfaceAt(unsigned prim, const glm::vec3& p,
                                             const glm::vec3& d) const {
  glsl::ReliefCpuEnv env = reliefCpuEnv(rep_, nullptr, &skip_);
  const glsl::ReliefCpuEnv::ReliefParams params = reliefParams(rep_, options_, skip_.subcells);
  const float len = glm::length(d);
  const glm::vec3 u = len > 0.0f ? d / len : glm::vec3(0.0f);
  const auto cell = env.skipCellSetup(params, int(prim), gridCell(rep_, rep_.cells[prim].cell));
  const auto s = env.skipSampleCell(params, cell, p, u);
  return {env.reliefStoredNormal(s.crossingLayer, s.uv, rep_.texture_size),
          env.reliefStoredColor(s.layer, s.uv, rep_.texture_size)};
}

void ReliefGeometry::boundsCallback(const RTCBoundsFunctionArguments* args) {
  const auto* self = static_cast<const ReliefGeometry*>(args->geometryUserPtr);
  const glm::vec3 lo = cellLo(self->rep_, args->primID);
  const glm::vec3 hi = lo + glm::vec3(self->rep_.cell_size);
  RTCBounds* b = args->bounds_o;
  b->lower_x = lo.x;
  b->lower_y = lo.y;
  b->lower_z = lo.z;
  b->upper_x = hi.x;
  b->upper_y = hi.y;
  b->upper_z = hi.z;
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
    if (!self->intersectCell(args->primID, o, d, RTCRayN_tnear(rays, n, i),
                             RTCRayN_tfar(rays, n, i), t, normal))
      continue;
    RTCRayN_tfar(rays, n, i) = t;
    RTCHitN_Ng_x(hits, n, i) = normal.x;
    RTCHitN_Ng_y(hits, n, i) = normal.y;
    RTCHitN_Ng_z(hits, n, i) = normal.z;
    RTCHitN_u(hits, n, i) = 0.0f;
    RTCHitN_v(hits, n, i) = 0.0f;
    RTCHitN_primID(hits, n, i) = args->primID;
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
    if (self->intersectCell(args->primID, o, d, RTCRayN_tnear(args->ray, n, i),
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
    : device_(device),
      geometry_(geometry),
      call_(call),
      toWorld_(objectToWorld),
      toObject_(glm::inverse(objectToWorld)),
      normalToWorld_(glm::transpose(glm::inverse(glm::mat3(objectToWorld)))) {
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
  hit.hit = true;
  hit.t = rec.t;
  hit.prim = rec.prim;
  hit.p = ray.o + rec.t * ray.d;
  const glm::vec3 n = glm::normalize(normalToWorld_ * rec.ng);
  hit.n = n;
  hit.ng = n;  // the maps store one normal; it serves as both
  const glm::vec3 po = glm::vec3(toObject_ * glm::vec4(hit.p, 1.0f));
  const glm::vec3 dobj = glm::mat3(toObject_) * ray.d;
  hit.color = geometry_.surfaceAt(rec.prim, po, dobj).color;
  hit.samples = 0.0f;
}

}  // namespace cr
