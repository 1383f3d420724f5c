// SPDX-License-Identifier: MIT
#include "relief_cpu.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "relief_cpu_env.h"

namespace cr {

std::vector<int32_t> buildCellEntryTable(const Representation& rep) {
  const size_t n = size_t(rep.grid_n);
  std::vector<int32_t> entries(n * n * n, -1);
  for (uint32_t b : rep.black_cells) entries[b] = -2;
  for (size_t g = 0; g < rep.cells.size(); ++g) entries[rep.cells[g].cell] = int32_t(g);
  return entries;
}

ReliefCpuBackend::ReliefCpuBackend(const Representation& rep, ReliefSearchOptions options)
    : rep_(rep), options_(options), entries_(buildCellEntryTable(rep)) {}

void ReliefCpuBackend::trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints&) {
  glsl::ReliefCpuEnv env{entries_.data(),      rep_.cells.data(),       rep_.distance.data(),
                         rep_.normal.data(),    rep_.color.data(),       rep_.face_layers.data(),
                         rep_.grid_n,           rep_.texture_size};
  glsl::ReliefCpuEnv::ReliefParams params;
  params.gridLo = rep_.grid_lo;
  params.cellSize = rep_.cell_size;
  params.gridN = rep_.grid_n;
  params.mapSize = rep_.texture_size;
  params.linearSteps = options_.linear_steps;
  params.binarySteps = options_.binary_steps;
  params.layerCount = int(rep_.layer_count);
  params.twoSided = rep_.surface == SurfaceRule::TwoSided;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 256), [&](const auto& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const Ray& r = rays[i];
      Hit& out = hits[i];
      out = Hit{};
      if (!(r.tmax > r.tmin)) continue;
      const auto h = env.traceRelief(params, r.o, r.d, r.tmin, r.tmax);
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
