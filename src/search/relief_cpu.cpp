// SPDX-License-Identifier: MIT
#include <cuberelief/search/relief_cpu.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cuberelief/representation/rules.h>
#include <cuberelief/search/relief_cpu_env.h>

namespace cr {

ReliefCpuBackend::ReliefCpuBackend(const Representation& rep, ReliefSearchOptions options)
    : rep_(rep), options_(options), entries_(buildCellEntryTable(rep)) {
  checkRepresentation(rep, "The relief CPU backend");
  checkSearchOptions(options_);
  if (options_.search == ReliefSearch::Skip) skip_ = buildSkipGrid(rep, options_.subcells);
}

void ReliefCpuBackend::trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints&) {
  const bool skip = options_.search == ReliefSearch::Skip;
  glsl::ReliefCpuEnv env = reliefCpuEnv(rep_, entries_.data(), skip ? &skip_ : nullptr);
  const glsl::ReliefCpuEnv::ReliefParams params =
      reliefParams(rep_, options_, skip ? skip_.subcells : 1);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 256), [&](const auto& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const Ray& r = rays[i];
      Hit& out = hits[i];
      out = Hit{};
      if (!(r.tmax > r.tmin)) continue;
      const auto h = skip ? env.traceReliefSkip(params, r.o, r.d, r.tmin, r.tmax)
                          : env.traceRelief(params, r.o, r.d, r.tmin, r.tmax);
      out.samples = h.samples;
      if (!h.hit) continue;
      out.hit = true;
      out.t = h.t;
      out.p = h.p;
      out.n = h.n;
      out.ng = h.n;  // the maps store one normal; it serves as both
      out.color = h.color;
      out.prim = kNoPrim;
    }
  });
}

}  // namespace cr
