// SPDX-License-Identifier: MIT
#include <cuberelief/construction/construction.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/representation/codecs.h>
#include <cuberelief/util/checksum.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/format.h>
#include <cuberelief/util/stopwatch.h>

namespace cr {

namespace {

using Clock = std::chrono::steady_clock;

// Refuses n when the classification's per-cell tables alone would exceed kMaxCellTableBytes.
void checkCellTableMemory(int n, const std::string& what) {
  if (n < 1 || n > kMaxGridSize)
    throw Error(ExitCode::Usage, what + ": grid size " + std::to_string(n) + " is outside [1, " +
                                     std::to_string(kMaxGridSize) + "].");
  const uint64_t need = estimateCellTableBytes(n);
  if (need > kMaxCellTableBytes)
    throw Error(ExitCode::Usage,
                what + ": a grid of " + std::to_string(n) + "^3 cells needs " + formatBytes(need) +
                    " for its cell tables (" + std::to_string(kCellTableBytesPerCell) +
                    " bytes per cell), over the limit of " + formatBytes(kMaxCellTableBytes) +
                    "; choose a smaller --grid or --max-grid.");
}

struct GridResult {
  Representation rep;
  GridTrial trial;
};

// One grid size, start to end. `soft` makes the memory checks return nullopt (with the reason in
// *refusal) instead of throwing, so auto selection can keep the previous grid.
std::optional<GridResult> buildOneGrid(const Mesh& mesh, const EmbreeScene* scene, int n,
                                       const BuildOptions& options, const BuildHooks& hooks,
                                       const ProbeReference& probes, bool soft,
                                       std::string* refusal) {
  const std::string what = mesh.report.path.empty() ? std::string("mesh") : mesh.report.path;
  try {
    checkCellTableMemory(n, what);
  } catch (const Error& e) {
    if (!soft) throw;
    *refusal = e.what();
    return std::nullopt;
  }
  if (hooks.onGridStart) hooks.onGridStart(n);
  GridTrial trial;
  trial.n = n;
  const auto t0 = Clock::now();
  ClassifiedGrid grid = classifyGrid(mesh, n, projectionFitFromName(options.cop));
  trial.cells_seconds = secondsSince(t0);
  trial.grey_cells = uint32_t(grid.cells.greyCount());
  trial.interior_grey_cells = uint32_t(grid.cells.interiorGreyCount());
  trial.domain_faces = uint32_t(grid.faces.size());
  trial.map_bytes = estimateMapBytes(grid.faces.size(), options.texture_size);
  try {
    checkMapMemory(grid, options.texture_size, what);
  } catch (const Error& e) {
    if (!soft) throw;
    *refusal = e.what();
    return std::nullopt;
  }
  if (soft && trial.map_bytes > options.auto_max_map_bytes) {
    *refusal = "N = " + std::to_string(n) + " needs " + formatBytes(trial.map_bytes) +
               " of maps, over --max-map-mib " + std::to_string(options.auto_max_map_bytes >> 20);
    return std::nullopt;
  }
  const auto t1 = Clock::now();
  SampledMaps maps;
  if (hooks.sampler) {
    maps = hooks.sampler(grid, options.texture_size, hooks.onSampling);
  } else {
    LineTracer tracer(*scene, grid.cells.grid, hooks.call);
    maps = sampleMaps(tracer, grid.faces, grid.cells.greyCount(), options.texture_size,
                      options.max_layers, hooks.onSampling, options.surface);
  }
  const size_t texels =
      grid.faces.size() * size_t(options.texture_size) * size_t(options.texture_size);
  const size_t layerTexels = size_t(options.texture_size) * size_t(options.texture_size);
  const size_t stored = texels + size_t(maps.extra_layers) * layerTexels;
  if (maps.distance.size() != stored || maps.normal.size() != stored ||
      maps.color.size() != texels ||
      (!maps.face_layers.empty() && maps.face_layers.size() != grid.faces.size()) ||
      maps.cell_crossings.size() != grid.cells.greyCount() ||
      maps.cell_hidden.size() != grid.cells.greyCount())
    throw Error(ExitCode::Failure, "The map sampler returned maps of the wrong size for grid N = " +
                                       std::to_string(n) + ".");
  trial.overlap_ratio = float(maps.overlapRatio());
  trial.truncated_lines = maps.truncated_lines;
  GridResult r;
  r.rep = assembleRepresentation(grid, std::move(maps), options.texture_size);
  trial.sampling_seconds = secondsSince(t1);
  r.rep.stats.cells_seconds = trial.cells_seconds;
  r.rep.stats.sampling_seconds = trial.sampling_seconds;
  r.rep.surface = options.surface;
  trial.surface = options.surface;
  const auto t2 = Clock::now();
  trial.error = measureError(r.rep, probes);
  trial.probe_seconds = secondsSince(t2);
  r.trial = trial;
  if (hooks.onGridDone) hooks.onGridDone(trial);
  return r;
}

std::string surfaceReason(const BuildOptions& options, const Mesh& mesh, const GridTrial& chosen,
                          bool mapSampler) {
  if (options.surface != SurfaceRule::Auto)
    return std::string("requested (--surface ") + surfaceRuleName(options.surface) + ")";
  if (mesh.report.boundary_edges == 0) return "closed mesh (no boundary edges)";
  const std::string open =
      "open mesh (" + std::to_string(mesh.report.boundary_edges) + " boundary edges)";
  if (mapSampler) return open + ", built solid: the map sampler has no two-sided rule";
  if (!chosen.has_other_rule) return open;
  const SurfaceRule other =
      chosen.surface == SurfaceRule::Solid ? SurfaceRule::TwoSided : SurfaceRule::Solid;
  const char* why = chosen.surface == SurfaceRule::TwoSided ? " measured better at N = "
                    : chosen.error.score(options.error_p99, options.error_disagreement) <= 1.0
                        ? " meets the budget at N = "
                        : " measured no worse at N = ";
  return open + ": " + surfaceRuleName(chosen.surface) + why + std::to_string(chosen.n) + " (" +
         chosen.error.describe() + "; " + surfaceRuleName(other) + ": " +
         chosen.other_rule_error.describe() + ")";
}

}  // namespace

uint64_t estimateMapBytes(uint64_t domainFaces, int textureSize) {
  return domainFaces * uint64_t(textureSize) * uint64_t(textureSize) * kMapBytesPerTexel;
}

uint64_t estimateCellTableBytes(int gridSize) {
  const uint64_t n = uint64_t(gridSize);
  return n * n * n * kCellTableBytesPerCell;
}

ProjectionFit projectionFitFromName(const std::string& cop) {
  if (cop == "center") return ProjectionFit::Paper;
  if (cop == "centroid") return ProjectionFit::Centroid;
  throw Error(ExitCode::Usage, "--cop '" + cop + "' must be center or centroid.");
}

void checkBuildOptions(const BuildOptions& o) {
  if (o.texture_size < kMinTextureSize || o.texture_size > kMaxTextureSize)
    throw Error(ExitCode::Usage, "--tex " + std::to_string(o.texture_size) + " is outside [" +
                                     std::to_string(kMinTextureSize) + ", " +
                                     std::to_string(kMaxTextureSize) + "].");
  if (o.grid < 0 || o.grid > kMaxGridSize)
    throw Error(ExitCode::Usage, "--grid " + std::to_string(o.grid) + " is outside [1, " +
                                     std::to_string(kMaxGridSize) + "] (or auto).");
  if (o.auto_max_map_bytes < (uint64_t(1) << 20) || o.auto_max_map_bytes > kMaxMapBytes)
    throw Error(ExitCode::Usage, "--max-map-mib " + std::to_string(o.auto_max_map_bytes >> 20) +
                                     " is outside [1, " + std::to_string(kMaxMapBytes >> 20) +
                                     "].");
  if (o.max_grid < 1 || o.max_grid > kMaxGridSize)
    throw Error(ExitCode::Usage, "--max-grid " + std::to_string(o.max_grid) + " is outside [1, " +
                                     std::to_string(kMaxGridSize) + "].");
  if (!(o.error_p99 > 0.0f && o.error_p99 <= 1.0f) ||
      !(o.error_disagreement > 0.0f && o.error_disagreement <= 1.0f))
    throw Error(ExitCode::Usage, "--error-budget " + std::to_string(o.error_p99) + "," +
                                     std::to_string(o.error_disagreement) +
                                     ": each figure must be in (0, 1].");
  if (o.max_layers < 1 || o.max_layers > kMaxCrossingLayers)
    throw Error(ExitCode::Usage, "--max-layers " + std::to_string(o.max_layers) +
                                     " is outside [1, " + std::to_string(kMaxCrossingLayers) +
                                     "].");
  projectionFitFromName(o.cop);
  // A fixed grid's cell tables are known from N alone: refuse before the mesh is even loaded.
  if (o.grid > 0) checkCellTableMemory(o.grid, "--grid " + std::to_string(o.grid));
}

ClassifiedGrid classifyGrid(const Mesh& mesh, int n, ProjectionFit fit) {
  checkCellTableMemory(n, mesh.report.path.empty() ? std::string("mesh") : mesh.report.path);
  ClassifiedGrid g;
  g.cells = buildCellComplex(mesh, n);
  g.projections = buildCellProjections(g.cells, mesh, fit);
  g.faces = listDomainFaces(g.cells, g.projections);
  return g;
}

void checkMapMemory(const ClassifiedGrid& grid, int textureSize, const std::string& what) {
  const uint64_t need = estimateMapBytes(grid.faces.size(), textureSize);
  if (need > kMaxMapBytes)
    throw Error(ExitCode::Usage,
                what + ": grid N = " + std::to_string(grid.cells.grid.n) + " with " +
                    std::to_string(textureSize) + "x" + std::to_string(textureSize) +
                    " maps needs " + formatBytes(need) + " of maps (" +
                    std::to_string(grid.cells.greyCount()) + " G cells, " +
                    std::to_string(grid.faces.size()) + " domain faces x " +
                    std::to_string(textureSize) + "^2 texels x " +
                    std::to_string(kMapBytesPerTexel) + " bytes), over the limit of " +
                    formatBytes(kMaxMapBytes) + "; choose a smaller --grid, --max-grid or --tex.");
}

Representation assembleRepresentation(const ClassifiedGrid& grid, SampledMaps&& maps,
                                      int textureSize) {
  Representation rep;
  const CellComplex& cx = grid.cells;
  rep.grid_lo = cx.grid.lo;
  rep.cell_size = cx.grid.cellSize;
  rep.grid_n = cx.grid.n;
  rep.texture_size = textureSize;
  rep.cells.resize(cx.greyCount());
  uint32_t layer = 0;
  for (size_t g = 0; g < cx.greyCount(); ++g) {
    GreyCellRecord& r = rep.cells[g];
    const uint8_t ext = cx.externalFaces[g];
    const FaceConfiguration& fc = classifyFaces(ext);
    r.cell = cx.greyCells[g];
    r.external_faces = ext;
    r.base_case = uint8_t(fc.baseCase);
    r.rotation = fc.rotation;
    r.projection = grid.projections[g];
    r.first_layer = layer;
    for (int f = 0; f < 6; ++f) layer += glsl::isDomainFace(r.projection, f) ? 1u : 0u;
    r.crossings = maps.cell_crossings[g];
    r.hidden_crossings = maps.cell_hidden[g];
  }
  rep.layer_count = layer;
  for (uint32_t c = 0; c < uint32_t(cx.classes.size()); ++c)
    if (cx.classes[c] == CellClass::Black) rep.black_cells.push_back(c);
  // A sampler that keeps one crossing per line may leave face_layers empty: one layer each.
  rep.face_layers = maps.face_layers;
  if (rep.face_layers.empty()) rep.face_layers.assign(rep.layer_count, packFaceLayers(0, 1));
  rep.extra_layers = maps.extra_layers;
  rep.stats.crossings_beyond_layers = maps.crossings_beyond_layers;
  rep.stats.orientation_breaks = maps.orientation_breaks;
  rep.distance = std::move(maps.distance);
  rep.normal = std::move(maps.normal);
  storeFirstLayer(rep, maps.color);
  rep.stats.crossings = maps.crossings;
  rep.stats.hidden_crossings = maps.hidden_crossings;
  return rep;
}

Representation buildRepresentation(const Mesh& mesh, const BuildOptions& options,
                                   EmbreeDevice& device, const BuildHooks& hooks,
                                   BuildReport* report) {
  checkBuildOptions(options);
  // The rules to try: the one asked for; for auto on an open mesh, both (a MapSampler, the GPU
  // sampler, has no two-sided rule: it decides an external face's empty lines as a solid's).
  std::vector<SurfaceRule> rules;
  if (options.surface != SurfaceRule::Auto)
    rules = {options.surface};
  else if (mesh.report.boundary_edges > 0 && !hooks.sampler)
    rules = {SurfaceRule::Solid, SurfaceRule::TwoSided};
  else
    rules = {SurfaceRule::Solid};
  if (hooks.sampler && rules.front() == SurfaceRule::TwoSided)
    throw Error(ExitCode::Usage,
                "The map sampler has no two-sided rule: build this open mesh with the Embree "
                "sampler, or as a solid (surface rule solid).");
  const auto t0 = Clock::now();
  BuildReport local;
  BuildReport& rp = report ? *report : local;
  rp = BuildReport{};
  // The scene serves the Embree sampler and the probe rays the error is measured on.
  const EmbreeScene scene(device, mesh);
  rp.scene_seconds = scene.buildSeconds();
  const EmbreeScene* tracedScene = hooks.sampler ? nullptr : &scene;
  const auto tp = Clock::now();
  const ProbeReference probes = traceProbeReference(scene);
  rp.probe_seconds = secondsSince(tp);

  // One grid size under every rule tried. Of the two, solid (the paper's model, the one that
  // holds inside and outside along a whole ray, as refracted rays need) is kept when it meets the
  // budget or measures no worse; two-sided only when it measures better and solid is over budget.
  auto score = [&](const GridTrial& t) {
    return t.error.score(options.error_p99, options.error_disagreement);
  };
  auto buildAt = [&](int n, bool soft, std::string* refusal) -> std::optional<GridResult> {
    std::vector<GridResult> built;
    for (SurfaceRule rule : rules) {
      BuildOptions o = options;
      o.surface = rule;
      std::optional<GridResult> r =
          buildOneGrid(mesh, tracedScene, n, o, hooks, probes, soft, refusal);
      if (!r) return std::nullopt;
      built.push_back(std::move(*r));
    }
    if (built.size() == 1) return std::move(built.front());
    const double solid = score(built[0].trial);
    const double twoSided = score(built[1].trial);
    const size_t keep = solid <= 1.0 || solid <= twoSided ? 0 : 1;
    GridResult won = std::move(built[keep]);
    won.trial.rules_tried = 2;
    won.trial.has_other_rule = true;
    won.trial.other_rule_error = built[1 - keep].trial.error;
    return won;
  };

  std::optional<GridResult> best;
  if (options.grid > 0) {
    best = buildAt(options.grid, false, nullptr);
    rp.trials.push_back(best->trial);
    rp.stop_reason = "fixed grid";
  } else {
    // Doubling N from 1 until the measured error meets the budget. Where it never does (an open
    // mesh, a budget below the maps' quantisation), every N up to --max-grid or the map limit is
    // tried and the one that measured best is kept: the error need not fall with N there (head,
    // two-sided: p99 0.38%, 1.1%, 0.88% at N = 2, 4, 8), so no trend is trusted to stop early.
    const std::string budget = "p99 " + percent(options.error_p99) + ", " +
                               percent(options.error_disagreement) + " of rays";
    auto keptBest = [&] {
      return "kept N = " + std::to_string(best->trial.n) + ", the best measured (" +
             best->trial.error.describe() + ")";
    };
    for (int n = 1;; n *= 2) {
      std::string refusal;
      std::optional<GridResult> r = buildAt(n, best.has_value(), &refusal);
      if (!r) {
        rp.stop_reason = keptBest() + ", over the budget: " + refusal;
        break;
      }
      rp.trials.push_back(r->trial);
      const double s = score(r->trial);
      if (!best || s < score(best->trial)) best = std::move(r);
      if (s <= 1.0) {
        rp.stop_reason = "N = " + std::to_string(n) + " meets the error budget (" +
                         best->trial.error.describe() + "; budget " + budget + ")";
        break;
      }
      if (2 * n > options.max_grid) {
        rp.stop_reason = "reached --max-grid " + std::to_string(options.max_grid) +
                         " without meeting the budget (" + budget + "); " + keptBest();
        break;
      }
    }
  }
  Representation rep = std::move(best->rep);
  rep.options = options;
  rep.stats.source_faces = mesh.faceCount();
  rep.stats.source_vertices = mesh.positions.size();
  rep.source_bounds = mesh.bounds;
  for (const GridTrial& t : rp.trials) rep.grid_trials.push_back(t);
  rep.grid_reason = rp.stop_reason;
  rep.surface_reason = surfaceReason(options, mesh, best->trial, hooks.sampler != nullptr);
  rp.chosen = best->trial;
  rp.total_seconds = secondsSince(t0);
  return rep;
}

void recordSourceFile(Representation& rep, const std::string& meshPath) {
  recordSourceFile(rep, meshPath, fnv1a64File(meshPath));
}

void recordSourceFile(Representation& rep, const std::string& meshPath, uint64_t hash) {
  rep.source_name = std::filesystem::path(meshPath).filename().string();
  rep.source_hash = hash;
}

Representation buildRepresentationFromFile(const std::string& meshPath, const BuildOptions& options,
                                           EmbreeDevice& device, const BuildHooks& hooks,
                                           BuildReport* report) {
  checkBuildOptions(options);  // before the (possibly long) load
  const Mesh mesh = loadMesh(meshPath);
  Representation rep = buildRepresentation(mesh, options, device, hooks, report);
  recordSourceFile(rep, meshPath);
  return rep;
}

}  // namespace cr
