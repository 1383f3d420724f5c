// SPDX-License-Identifier: MIT
// The Embree reference on the bench batches (bench_models.h), on all cores through TBB, once per
// call: rtcIntersect1 per ray, rtcIntersect16 (4 x 4 pixel tiles for the primary image, groups of
// 16 otherwise) and rtcIntersect1M streams flagged incoherent. scripts/bench_report.py keeps the
// fastest call of each row as "Embree at its best".
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench_models.h"

namespace cr::bench {

namespace {

void embreeBench(benchmark::State& state, const std::string& model_name, RayKind kind,
                 EmbreeCall call, ImageSize size) {
  Model& m = model(model_name);
  const RayPass& pass = m.batches(size).pass(kind);
  EmbreeBackend& backend = m.embree();
  backend.setCall(call);
  std::vector<Hit> hits;
  const double cpu = timeTrace(state, backend, pass, kind, size, hits);
  addRayCounters(state, m, pass, hits, false, cpu);
}

// The best call of each kind in results/bench/README.md's per-call runs, for --quick.
EmbreeCall bestKnownCall(RayKind kind) {
  return kind == RayKind::Primary ? EmbreeCall::Packet16 : EmbreeBackend::kIncoherentDefault;
}

}  // namespace

void registerEmbree(const Matrix& matrix, const std::string& name, ImageSize size) {
  for (RayKind kind : {RayKind::Primary, RayKind::Reflected, RayKind::Refracted})
    for (EmbreeCall call : {EmbreeCall::Single, EmbreeCall::Packet16, EmbreeCall::Stream}) {
      if (!matrix.all_embree_calls && call != bestKnownCall(kind)) continue;
      const std::string bench_name = "embree/" + name + "/" + rayKindName(kind) + "/" +
                                     embreeCallName(call) + "/" + size.name();
      registerTimed(bench_name, matrix,
                    [=](benchmark::State& s) { embreeBench(s, name, kind, call, size); });
    }
}

}  // namespace cr::bench
