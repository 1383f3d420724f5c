// SPDX-License-Identifier: MIT
#include "construction.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "checksum.h"
#include "embree_scene.h"
#include "error.h"
#include "stopwatch.h"

namespace cr {

namespace {

using Clock = std::chrono::steady_clock;

std::string percent(double ratio) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f%%", 100.0 * ratio);
  return buf;
}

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
                                       bool soft, std::string* refusal) {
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
  trial.grey_cells = grid.cells.greyCount();
  trial.interior_grey_cells = grid.cells.interiorGreyCount();
  trial.domain_faces = grid.faces.size();
  trial.map_bytes = estimateMapBytes(grid.faces.size(), options.texture_size);
  try {
    checkMapMemory(grid, options.texture_size, what);
  } catch (const Error& e) {
    if (!soft) throw;
    *refusal = e.what();
    return std::nullopt;
  }
  const auto t1 = Clock::now();
  SingleLayerMaps maps;
  if (hooks.sampler) {
    maps = hooks.sampler(grid, options.texture_size, hooks.onSampling);
  } else {
    LineTracer tracer(*scene, grid.cells.grid, hooks.call);
    maps = sampleMaps(tracer, grid.faces, grid.cells.greyCount(), options.texture_size,
                      options.max_layers, hooks.onSampling, options.surface);
  }
  const size_t texels = grid.faces.size() * size_t(options.texture_size) *
                        size_t(options.texture_size);
  const size_t layerTexels = size_t(options.texture_size) * size_t(options.texture_size);
  const size_t stored = texels + size_t(maps.extra_layers) * layerTexels;
  if (maps.distance.size() != stored || maps.normal.size() != stored ||
      maps.color.size() != texels ||
      (!maps.face_layers.empty() && maps.face_layers.size() != grid.faces.size()) || maps.cell_crossings.size() != grid.cells.greyCount() ||
      maps.cell_hidden.size() != grid.cells.greyCount())
    throw Error(ExitCode::Failure, "The map sampler returned maps of the wrong size for grid N = " +
                                       std::to_string(n) + ".");
  trial.overlap_ratio = maps.overlapRatio();
  trial.truncated_lines = maps.truncated_lines;
  GridResult r;
  r.rep = assembleRepresentation(grid, std::move(maps), options.texture_size);
  trial.sampling_seconds = secondsSince(t1);
  r.rep.stats.cells_seconds = trial.cells_seconds;
  r.rep.stats.sampling_seconds = trial.sampling_seconds;
  r.trial = trial;
  if (hooks.onGridDone) hooks.onGridDone(trial);
  return r;
}

}  // namespace

uint64_t estimateMapBytes(uint64_t domainFaces, int textureSize) {
  return domainFaces * uint64_t(textureSize) * uint64_t(textureSize) * kMapBytesPerTexel;
}

uint64_t estimateCellTableBytes(int gridSize) {
  const uint64_t n = uint64_t(gridSize);
  return n * n * n * kCellTableBytesPerCell;
}

std::string formatBytes(uint64_t bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  double v = double(bytes);
  int u = 0;
  while (v >= 1024.0 && u < 4) {
    v /= 1024.0;
    ++u;
  }
  char buf[32];
  if (u == 0 || v >= 100.0 || v == std::floor(v))
    std::snprintf(buf, sizeof buf, "%.0f %s", v, units[u]);
  else
    std::snprintf(buf, sizeof buf, "%.1f %s", v, units[u]);
  return buf;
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
  if (o.max_grid < 1 || o.max_grid > kMaxGridSize)
    throw Error(ExitCode::Usage, "--max-grid " + std::to_string(o.max_grid) + " is outside [1, " +
                                     std::to_string(kMaxGridSize) + "].");
  if (!(o.overlap_threshold >= 0.0f && o.overlap_threshold <= 1.0f))
    throw Error(ExitCode::Usage, "--overlap-threshold " + std::to_string(o.overlap_threshold) +
                                     " is outside [0, 1].");
  if (o.max_layers < 1 || o.max_layers > kMaxCrossingLayers)
    throw Error(ExitCode::Usage, "--max-layers " + std::to_string(o.max_layers) +
                                     " is outside [1, " + std::to_string(kMaxCrossingLayers) + "].");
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

Representation assembleRepresentation(const ClassifiedGrid& grid, SingleLayerMaps&& maps,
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
  rep.color = std::move(maps.color);
  rep.stats.crossings = maps.crossings;
  rep.stats.hidden_crossings = maps.hidden_crossings;
  return rep;
}

Representation buildRepresentation(const Mesh& mesh, const BuildOptions& options,
                                   EmbreeDevice& device, const BuildHooks& hooks,
                                   BuildReport* report) {
  checkBuildOptions(options);
  // The grids are built with the surface rule resolved (never Auto); rep.options keeps the request.
  BuildOptions resolved = options;
  resolved.surface = resolveSurfaceRule(options.surface, mesh);
  // A MapSampler (the GPU sampler) decides an external face's empty lines as a solid's.
  if (hooks.sampler && resolved.surface == SurfaceRule::TwoSided)
    throw Error(ExitCode::Usage,
                "The map sampler has no two-sided rule: build this open mesh with the Embree "
                "sampler, or as a solid (surface rule solid).");
  const auto t0 = Clock::now();
  BuildReport local;
  BuildReport& rp = report ? *report : local;
  rp = BuildReport{};
  std::optional<EmbreeScene> scene;
  if (!hooks.sampler) {
    scene.emplace(device, mesh);
    rp.scene_seconds = scene->buildSeconds();
  }
  const EmbreeScene* tracedScene = scene ? &*scene : nullptr;

  std::optional<GridResult> best;
  if (options.grid > 0) {
    best = buildOneGrid(mesh, tracedScene, options.grid, resolved, hooks, false, nullptr);
    rp.trials.push_back(best->trial);
    rp.stop_reason = "fixed grid";
  } else {
    for (int n = 1;; n *= 2) {
      std::string refusal;
      std::optional<GridResult> r =
          buildOneGrid(mesh, tracedScene, n, resolved, hooks, best.has_value(), &refusal);
      if (!r) {
        rp.stop_reason = "stopped at N = " + std::to_string(best->trial.n) + ": " + refusal;
        break;
      }
      rp.trials.push_back(r->trial);
      best = std::move(r);
      const double ratio = best->trial.overlap_ratio;
      if (ratio <= double(options.overlap_threshold)) {
        rp.stop_reason =
            "overlap " + percent(ratio) + " <= threshold " + percent(options.overlap_threshold);
        break;
      }
      if (2 * n > options.max_grid) {
        rp.stop_reason = "reached --max-grid " + std::to_string(options.max_grid) +
                         " with overlap " + percent(ratio) + " still above " +
                         percent(options.overlap_threshold);
        break;
      }
    }
  }
  Representation rep = std::move(best->rep);
  rep.options = options;
  rep.surface = resolved.surface;
  rep.stats.source_faces = mesh.faceCount();
  rp.total_seconds = secondsSince(t0);
  return rep;
}

SurfaceRule resolveSurfaceRule(SurfaceRule requested, const Mesh& mesh) {
  if (requested != SurfaceRule::Auto) return requested;
  return mesh.report.boundary_edges > 0 ? SurfaceRule::TwoSided : SurfaceRule::Solid;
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
