// SPDX-License-Identifier: MIT
#include <cuberelief/search/relief_cpu.h>

#include <algorithm>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cuberelief/search/relief_cpu_env.h>

namespace cr {

std::vector<int32_t> buildCellEntryTable(const Representation& rep) {
  const size_t n = size_t(rep.grid_n);
  std::vector<int32_t> entries(n * n * n, -1);
  for (uint32_t b : rep.black_cells) entries[b] = -2;
  for (size_t g = 0; g < rep.cells.size(); ++g) entries[rep.cells[g].cell] = int32_t(g);
  return entries;
}

const char* reliefSearchName(ReliefSearch s) { return s == ReliefSearch::Skip ? "skip" : "linear"; }

float reliefRefinementInterval(const ReliefSearchOptions& options, float cellSize, int mapSize) {
  if (options.search == ReliefSearch::Linear)
    return cellSize / float(options.linear_steps) / float(1 << options.binary_steps);
  const glsl::ReliefCpuEnv env;
  return std::max(2.0f * env.kReliefRefineTexels, env.kReliefNewtonTexels) * cellSize /
         float(mapSize);
}

glsl::ReliefCpuEnv reliefCpuEnv(const Representation& rep, const int32_t* entries,
                                const SkipGrid* skip) {
  glsl::ReliefCpuEnv env;
  env.entries = entries;
  env.cells = rep.cells.data();
  env.distance = rep.distance.data();
  env.normal = rep.normal.data();
  env.color = rep.color.data();
  env.face_layers = rep.face_layers.data();
  env.n = rep.grid_n;
  env.map_size = rep.texture_size;
  if (skip) {
    env.skip_entries = skip->entries.data();
    env.subcell_codes = skip->codes.data();
    env.subcells = skip->subcells;
  }
  return env;
}

glsl::ReliefCpuEnv::ReliefParams reliefParams(const Representation& rep,
                                              const ReliefSearchOptions& options, int subcells) {
  glsl::ReliefCpuEnv::ReliefParams params;
  params.gridLo = rep.grid_lo;
  params.cellSize = rep.cell_size;
  params.gridN = rep.grid_n;
  params.mapSize = rep.texture_size;
  params.linearSteps = options.linear_steps;
  params.binarySteps = options.binary_steps;
  params.layerCount = int(rep.layer_count);
  params.twoSided = rep.surface == SurfaceRule::TwoSided;
  params.subcells = subcells;
  params.raysFromOutside = false;
  return params;
}

ReliefCpuBackend::ReliefCpuBackend(const Representation& rep, ReliefSearchOptions options)
    : rep_(rep), options_(options), entries_(buildCellEntryTable(rep)) {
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
