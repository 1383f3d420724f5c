// SPDX-License-Identifier: MIT
// Models and ray batches shared by the benchmarks, made lazily once per process.
#pragma once
#include <map>
#include <memory>
#include <string>

#include "embree_backend.h"
#include "integrator.h"
#include "mesh.h"
#include "representation.h"

namespace cr::bench {

// Primary rays of one standard view, and the secondary rays spawned from the reference's hits.
struct Batches {
  RayPass passes[kRayKindCount];
  const RayPass& pass(RayKind k) const { return passes[int(k)]; }
};

class Model {
 public:
  explicit Model(Mesh mesh);
  const Mesh& mesh() const { return mesh_; }
  EmbreeBackend& embree();
  const Batches& batches(int size);
  // Built at the default BuildOptions (grid auto) on embreeDevice(), once.
  const Representation& representation();

 private:
  Mesh mesh_;
  std::unique_ptr<EmbreeBackend> embree_;
  std::unique_ptr<Representation> representation_;
  std::map<int, Batches> batches_;
};

EmbreeDevice& embreeDevice();
// "bunny00" from data/meshes; "<name>_subK" is <name> Loop-subdivided K times (cached on disk).
Model& model(const std::string& name);

}  // namespace cr::bench
