// SPDX-License-Identifier: MIT
#include "bench_models.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "camera.h"
#include "construction.h"
#include "error.h"

namespace cr::bench {

namespace fs = std::filesystem;

namespace {

fs::path dataDir() {
  if (const char* d = std::getenv("CUBERELIEF_DATA")) return d;
  return fs::path(CUBERELIEF_SOURCE_DIR) / "data";
}

// Keeps only the rays that exist, as tracePass hands them to a backend.
RayPass compacted(const std::vector<Ray>& rays) {
  RayPass p;
  for (const Ray& r : rays)
    if (r.tmax > r.tmin) p.rays.push_back(r);
  p.active = p.rays.size();
  return p;
}

}  // namespace

EmbreeDevice& embreeDevice() {
  static EmbreeDevice device;
  return device;
}

Model::Model(Mesh mesh) : mesh_(std::move(mesh)) {}

EmbreeBackend& Model::embree() {
  if (!embree_) embree_ = std::make_unique<EmbreeBackend>(embreeDevice(), mesh_);
  return *embree_;
}

const Representation& Model::representation() {
  if (!representation_)
    representation_ = std::make_unique<Representation>(
        buildRepresentation(mesh_, BuildOptions{}, embreeDevice()));
  return *representation_;
}

const Batches& Model::batches(int size) {
  auto it = batches_.find(size);
  if (it != batches_.end()) return it->second;
  Batches& b = batches_[size];
  const Camera cam = standardView(6, mesh_.bounds, size, size);
  const RenderResult ref = renderAll(embree(), cam, IntegratorOptions{});
  b.passes[int(RayKind::Primary)] = compacted(ref.pass(RayKind::Primary).rays);
  b.passes[int(RayKind::Reflected)] = compacted(ref.pass(RayKind::Reflected).rays);
  b.passes[int(RayKind::RefractedInside)] = compacted(ref.pass(RayKind::RefractedInside).rays);
  b.passes[int(RayKind::Refracted)] = compacted(ref.pass(RayKind::Refracted).rays);
  return b;
}

Model& model(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Model>> models;
  auto it = models.find(name);
  if (it != models.end()) return *it->second;
  const auto sub = name.rfind("_sub");
  Mesh mesh;
  if (sub == std::string::npos) {
    mesh = loadMesh((dataDir() / "meshes" / (name + ".off")).string());
  } else {
    const std::string base = name.substr(0, sub);
    const int levels = std::atoi(name.c_str() + sub + 4);
    const fs::path cached = dataDir() / "generated" / (name + ".ply");
    if (fs::exists(cached)) {
      mesh = loadMesh(cached.string());
    } else {
      std::fprintf(stderr, "bench: generating %s (Loop subdivision of %s, %d levels)\n",
                   cached.c_str(), base.c_str(), levels);
      mesh = subdivideLoop(model(base).mesh(), levels);
      fs::create_directories(cached.parent_path());
      saveMesh(mesh, cached.string());
    }
  }
  auto& slot = models[name];
  slot = std::make_unique<Model>(std::move(mesh));
  return *slot;
}

}  // namespace cr::bench
