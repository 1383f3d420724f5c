// SPDX-License-Identifier: MIT
// A scene of many copies of one model: kLatticeSide^3 instances (a lattice of
// translated, rotated copies) of the model as relief user geometry, ONE ReliefGeometry (one
// representation, one skip grid, one user-geometry BVH over its G cells) under every instance,
// against the same instances of the model's one triangle scene (EmbreeScene: one BVH under every
// instance). What a host ray tracer would build either way: a top-level scene of instances of a
// shared object scene.
//
// Rays: the primary rays of standard view 6 of the lattice's bounds, and the reflected rays
// spawned from the triangles' primary hits (spawnReflected, as the integrator makes them); both
// sides trace the same rays, with every call, and fill hits through the same sink (t, point, world
// normal), so the figures compare intersection alone.
//
// Memory, on every row: the triangle side holds the mesh's vertex and index arrays and Embree's
// bytes (its copy of the buffers and the BVH, EmbreeScene::bytes, plus the top-level scene of
// instances, from the device's memory monitor); the relief side holds the representation
// (representationBytes: maps, G-cell records, B-cell list, face layers), the skip tables
// (ReliefGeometry::bytes) and Embree's bytes for the user geometry's BVH and its top-level scene.
// The aim: relief at most a tenth of the triangles.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <glm/gtc/matrix_transform.hpp>

#include <cuberelief/search/model_bytes.h>
#include "bench_models.h"

namespace cr::bench {

namespace {

constexpr int kLatticeSide = 4;
constexpr int kLatticeCount = kLatticeSide * kLatticeSide * kLatticeSide;
constexpr ImageSize kSceneSize{512, 512};
// Distance between the copies' centres in bounding-box diagonals: each copy, rotated about its
// box's centre, stays inside the sphere of half the diagonal, so 1.1 leaves a gap between any two
// and the lattice's inner copies are seen through the gaps as well as occluded.
constexpr float kLatticeSpacing = 1.1f;

enum class Side { Relief, Triangles };
const char* sideName(Side s) { return s == Side::Relief ? "relief-embree" : "embree"; }

struct Lattice {
  // By instance ID (instID[0] of a hit): the inverse transpose of each instance's transform.
  std::vector<glm::mat3> normal_to_world;
  RTCScene relief_object = nullptr;
  RTCScene relief_top = nullptr;
  RTCScene triangle_top = nullptr;
  int64_t relief_object_bytes = 0;
  int64_t relief_top_bytes = 0;
  int64_t triangle_top_bytes = 0;
  RayPass primary;
  RayPass reflected;

  Lattice() = default;
  Lattice(const Lattice&) = delete;
  Lattice& operator=(const Lattice&) = delete;
  ~Lattice() {
    for (RTCScene s : {triangle_top, relief_top, relief_object})
      if (s) rtcReleaseScene(s);
  }
};

// Fills what both sides report of a hit, in world space.
class LatticeSink final : public EmbreeHitSink {
 public:
  explicit LatticeSink(const std::vector<glm::mat3>& normal_to_world)
      : normal_to_world_(normal_to_world) {}
  void fill(const Ray& ray, const EmbreeHitRecord& rec, Hit& hit) const override {
    hit.hit = true;
    hit.t = rec.t;
    hit.prim = rec.prim;
    hit.p = ray.o + rec.t * ray.d;
    hit.ng = hit.n = glm::normalize(normal_to_world_[rec.inst] * rec.ng);
    hit.color = glm::vec3(1.0f);
    hit.samples = 0.0f;
  }

 private:
  const std::vector<glm::mat3>& normal_to_world_;
};

// Instance i of the lattice: its slot's centre, and a rotation about an axis and by an angle that
// differ from copy to copy (golden-angle steps), so that no two copies show the rays the same
// face of the model.
glm::mat4 latticeTransform(const Mesh& mesh, int i, float spacing) {
  const glm::ivec3 slot(i % kLatticeSide, i / kLatticeSide % kLatticeSide,
                        i / (kLatticeSide * kLatticeSide));
  const glm::vec3 centre = spacing * (glm::vec3(slot) - glm::vec3(0.5f * float(kLatticeSide - 1)));
  const float golden = 2.39996323f;
  const glm::vec3 axis =
      glm::normalize(glm::vec3(std::cos(golden * float(i)), 1.5f, std::sin(golden * float(i))));
  return glm::translate(glm::mat4(1.0f), centre) *
         glm::rotate(glm::mat4(1.0f), golden * float(i + 1), axis) *
         glm::translate(glm::mat4(1.0f), -mesh.bounds.center());
}

// A top-level scene of the lattice's instances of `object`; the device's bytes it added.
RTCScene instanceScene(EmbreeDevice& device, RTCScene object,
                       const std::vector<glm::mat4>& to_world, int64_t& bytes) {
  const int64_t before = device.bytesInUse();
  RTCScene top = rtcNewScene(device.get());
  for (const glm::mat4& m : to_world) attachInstance(device.get(), top, object, m);
  rtcCommitScene(top);
  bytes = device.bytesInUse() - before;
  return top;
}

Lattice& lattice(Model& m) {
  std::shared_ptr<void>& slot = m.attachment();
  if (slot) return *static_cast<Lattice*>(slot.get());
  auto l = std::make_shared<Lattice>();
  EmbreeDevice& device = embreeDevice();
  const Mesh& mesh = m.mesh();
  const ReliefGeometry& geometry = m.reliefGeometry();
  const EmbreeScene& triangles = m.embree().scene();

  const int64_t before = device.bytesInUse();
  l->relief_object = rtcNewScene(device.get());
  geometry.attach(device.get(), l->relief_object);
  rtcCommitScene(l->relief_object);
  l->relief_object_bytes = device.bytesInUse() - before;

  const float spacing = kLatticeSpacing * mesh.bounds.diagonal();
  std::vector<glm::mat4> to_world;
  Bounds3 bounds;
  for (int i = 0; i < kLatticeCount; ++i) {
    to_world.push_back(latticeTransform(mesh, i, spacing));
    l->normal_to_world.push_back(glm::transpose(glm::inverse(glm::mat3(to_world.back()))));
    const glm::vec3 centre(to_world.back() * glm::vec4(mesh.bounds.center(), 1.0f));
    bounds.extend(centre - glm::vec3(0.5f * mesh.bounds.diagonal()));
    bounds.extend(centre + glm::vec3(0.5f * mesh.bounds.diagonal()));
  }
  l->relief_top = instanceScene(device, l->relief_object, to_world, l->relief_top_bytes);
  l->triangle_top = instanceScene(device, triangles.get(), to_world, l->triangle_top_bytes);
  device.throwIfError("Embree could not build the lattice's scenes");

  const Camera camera = standardView(kView, bounds, kSceneSize.width, kSceneSize.height);
  RayPass full;
  full.rays = camera.generateRays();
  full.hits.assign(full.rays.size(), Hit{});
  LatticeSink sink(l->normal_to_world);
  traceEmbreeScene(l->triangle_top, EmbreeCall::Auto, full.rays, full.hits,
                   hintsFor(RayKind::Primary, kSceneSize), sink);
  device.throwIfError("Embree failed while tracing the lattice's primary rays");
  l->primary = compacted(full.rays);
  l->reflected = compacted(spawnReflected(full));
  slot = l;
  return *l;
}

void sceneBench(benchmark::State& state, const std::string& model_name, Side side, RayKind kind,
                EmbreeCall call) {
  Model& m = model(model_name);
  Lattice& l = lattice(m);
  const RayPass& pass = kind == RayKind::Primary ? l.primary : l.reflected;
  RTCScene scene = side == Side::Relief ? l.relief_top : l.triangle_top;
  const LatticeSink sink(l.normal_to_world);
  const BatchHints hints = hintsFor(kind, kSceneSize);
  std::vector<Hit> hits(pass.rays.size());
  const double cpu0 = processCpuSeconds();
  for (auto _ : state) {
    traceEmbreeScene(scene, call, pass.rays, hits, hints, sink);
    benchmark::DoNotOptimize(hits.data());
  }
  const double cpu = processCpuSeconds() - cpu0;
  embreeDevice().throwIfError("Embree failed while tracing the lattice");
  addRayCounters(state, m, pass, hits, false, cpu);

  const Representation& rep = m.representation();
  const double triangle_embree = double(m.embree().scene().bytes() + l.triangle_top_bytes);
  const double triangle_bytes = double(m.mesh().geometryBytes()) + triangle_embree;
  const double relief_embree = double(l.relief_object_bytes + l.relief_top_bytes);
  const double representation = double(modelBytes(rep, 0).total);
  const double relief_bytes = representation + double(m.reliefGeometry().bytes()) + relief_embree;
  state.counters["instances"] = kLatticeCount;
  state.counters["scene_faces"] = double(kLatticeCount) * double(m.mesh().faceCount());
  state.counters["N"] = double(rep.grid_n);
  state.counters["triangle_mesh_bytes"] = double(m.mesh().geometryBytes());
  state.counters["triangle_embree_bytes"] = triangle_embree;
  state.counters["triangle_top_bytes"] = double(l.triangle_top_bytes);
  state.counters["triangle_bytes"] = triangle_bytes;
  state.counters["relief_map_bytes"] = double(rep.mapBytes());
  state.counters["relief_representation_bytes"] = representation;
  state.counters["relief_skip_bytes"] = double(m.reliefGeometry().bytes());
  state.counters["relief_embree_bytes"] = relief_embree;
  state.counters["relief_top_bytes"] = double(l.relief_top_bytes);
  state.counters["relief_bytes"] = relief_bytes;
  state.counters["relief_over_triangle_bytes"] = relief_bytes / triangle_bytes;
}

}  // namespace

void registerScene(const Matrix& matrix, const std::string& name) {
  const std::string prefix = "scene/" + name + "x" + std::to_string(kLatticeCount) + "/";
  for (RayKind kind : {RayKind::Primary, RayKind::Reflected})
    for (Side side : {Side::Relief, Side::Triangles})
      for (EmbreeCall call : {EmbreeCall::Single, EmbreeCall::Packet16, EmbreeCall::Stream})
        registerTimed(prefix + sideName(side) + "/" + rayKindName(kind) + "/" +
                          embreeCallName(call) + "/" + kSceneSize.name(),
                      matrix, [=](benchmark::State& s) { sceneBench(s, name, side, kind, call); });
}

}  // namespace cr::bench
