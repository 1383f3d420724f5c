// SPDX-License-Identifier: MIT
// The relief model inside Embree: the representation as an RTC_GEOMETRY_TYPE_USER
// geometry whose primitives are the occupied regions of its G cells (relief_geometry.h), traced
// by ReliefEmbreeBackend on all cores through TBB, on the same batches as the Embree rows on the
// triangles and the relief GPU backend (bench_models.h). Every call runs, as for the Embree rows:
// for a user geometry Embree hands the packet's or stream's active lanes to one callback, which
// runs the CPU relief search lane by lane, so which call is fastest is not Embree's own answer for
// triangles; the report keeps the fastest per row. Hits carry the stored color (surfaceAt), as the
// triangles' carry the interpolated one: both backends fill every field of Hit.
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench_models.h"

namespace cr::bench {

namespace {

void reliefEmbreeBench(benchmark::State& state, const std::string& model_name, RayKind kind,
                       EmbreeCall call, ImageSize size) {
  Model& m = model(model_name);
  const RayPass& pass = m.batches(size).pass(kind);
  // The backend's own scene (one user geometry, its BVH over the primitives' boxes) is built here,
  // outside the timed loop; the skip tables once per model.
  ReliefEmbreeBackend backend(embreeDevice(), m.reliefGeometry(), call);
  std::vector<Hit> hits;
  const double cpu = timeTrace(state, backend, pass, kind, size, hits);
  // The search's samples are not counted through Embree's callbacks (Hit::samples stays 0).
  addRayCounters(state, m, pass, hits, false, cpu);
  state.counters["N"] = double(m.representation().grid_n);
}

}  // namespace

void registerReliefEmbree(const Matrix& matrix, const std::string& name, ImageSize size) {
  bool wanted = false;
  for (ImageSize s : matrix.relief_embree_sizes) wanted |= s == size;
  if (!wanted) return;
  for (RayKind kind : {RayKind::Primary, RayKind::Reflected, RayKind::Refracted})
    for (EmbreeCall call : {EmbreeCall::Single, EmbreeCall::Packet16, EmbreeCall::Stream}) {
      const std::string bench_name = "relief/" + name + "/" + rayKindName(kind) + "/embree-" +
                                     embreeCallName(call) + "/" + size.name();
      registerTimed(bench_name, matrix,
                    [=](benchmark::State& s) { reliefEmbreeBench(s, name, kind, call, size); });
    }
}

}  // namespace cr::bench
