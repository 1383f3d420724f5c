// SPDX-License-Identifier: MIT
// cuberelief render: the relief render of a .ccr model, the product. Writes what trace-ref writes
// (camera.json, primary/reflected/refracted.exr, shaded.png, stats.json), with the `samples`
// channel added, so `compare` diffs the two channel by channel.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <cuberelief/gl/gl_context.h>
#include <cuberelief/gpu/mesh_raster.h>
#include <cuberelief/gpu/relief_gpu.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/render/aov.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/search/relief_cpu.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/image_io.h>
#include "cli_util.h"
#include "commands.h"
#include "relief_options.h"
#include "render_options.h"

namespace cr::cmd {

namespace {

// The skip search's tables are built when the backend loads the model: say what that cost.
void printSkipGrid(const ReliefSearchOptions& search, double seconds, size_t bytes, double occupied,
                   nlohmann::json& stats) {
  if (search.search != ReliefSearch::Skip) return;
  std::printf("skip tables: B = %d, %.1f KiB, %.1f%% of the sub-cells occupied, built in %.3f s\n",
              search.subcells, double(bytes) / 1024.0, 100.0 * occupied, seconds);
  stats["skip_grid"] = {{"subcells", search.subcells},
                        {"bytes", bytes},
                        {"occupied_fraction", occupied},
                        {"seconds", seconds}};
}

struct RenderArgs {
  std::string model;
  std::string out;
  RenderOptions render;
  std::string mesh;
  ReliefCliOptions relief;
  std::string maps = "buffers";
};

// Frames standard views exactly as trace-ref does: on the source mesh's bounds, which the model
// stores (format 4); --mesh gives them for a model built from another file. A representation
// made in memory without them (tests) falls back to its G cells' boxes.
Bounds3 viewBounds(const RenderArgs& a, const Representation& rep) {
  if (!a.mesh.empty()) return loadMesh(a.mesh).bounds;
  if (!rep.source_bounds.empty()) return rep.source_bounds;
  Bounds3 b;
  const uint32_t n = uint32_t(rep.grid_n);
  for (const GreyCellRecord& c : rep.cells) {
    const glm::vec3 ijk(float(c.cell % n), float(c.cell / n % n), float(c.cell / (n * n)));
    b.extend(rep.grid_lo + rep.cell_size * ijk);
    b.extend(rep.grid_lo + rep.cell_size * (ijk + glm::vec3(1.0f)));
  }
  if (b.empty()) {
    b.extend(rep.grid_lo);
    b.extend(rep.grid_lo + glm::vec3(rep.cell_size * float(rep.grid_n)));
  }
  return b;
}

// Forwards to the backend (the mesh raster, when given, in front of it) and keeps each trace()
// call's GPU timing and path, so the report can give GPU time per ray kind (renderAll makes one
// call per ray kind that has live rays, in kind order).
class TimedGpuBackend final : public RayBackend {
 public:
  explicit TimedGpuBackend(ReliefGpuBackend& gpu, MeshRasterBackend* mesh = nullptr)
      : gpu_(gpu), mesh_(mesh) {}
  std::string name() const override { return mesh_ ? mesh_->name() : gpu_.name(); }
  void trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints& hints) override {
    if (mesh_) {
      mesh_->trace(rays, hits, hints);
      calls_.push_back(mesh_->lastTiming());
      paths_.push_back(mesh_->lastPathName());
      return;
    }
    gpu_.trace(rays, hits, hints);
    calls_.push_back(gpu_.lastTiming());
    paths_.push_back(primaryPathName(gpu_.lastTiming().path));
  }
  const std::vector<ReliefGpuTiming>& calls() const { return calls_; }
  const std::vector<std::string>& paths() const { return paths_; }

 private:
  ReliefGpuBackend& gpu_;
  MeshRasterBackend* mesh_;
  std::vector<ReliefGpuTiming> calls_;
  std::vector<std::string> paths_;
};

double samplesPerRay(const RayPass& p) {
  double sum = 0.0;
  for (const Hit& h : p.hits) sum += double(h.samples);
  return p.active ? sum / double(p.active) : 0.0;
}

ReliefGpuOptions gpuMapOptions(const std::string& maps) {
  ReliefGpuOptions gpuOptions;
  if (maps == "textures")
    gpuOptions.map_storage = MapStorage::Textures;
  else if (maps != "buffers")
    throw Error(ExitCode::Usage, "--gpu-maps '" + maps + "' must be buffers or textures.");
  return gpuOptions;
}

// stats.json before the render: the model, the search and the camera.
nlohmann::json modelStatsJson(const RenderArgs& a, const Representation& rep,
                              const ReliefChoice& relief, const Camera& camera) {
  return {{"model", a.model},
          {"grid_n", rep.grid_n},
          {"texture_size", rep.texture_size},
          {"grey_cells", rep.cells.size()},
          {"map_layers", rep.layer_count},
          {"search", reliefSearchName(relief.search.search)},
          {"linear_steps", relief.search.linear_steps},
          {"binary_steps", relief.search.binary_steps},
          {"subcells", relief.search.subcells},
          {"ior", a.render.ior},
          {"camera", cameraToJson(camera)}};
}

// One render with the backend the options chose, and what the GPU backend reported per trace()
// call (in kind order, one per kind with live rays; none on the CPU).
struct RenderRun {
  RenderResult result;
  std::string note;  // the EXRs' note: who rendered them
  std::vector<ReliefGpuTiming> gpuCalls;
  std::vector<std::string> gpuPaths;
};

RenderRun renderOnCpu(const Representation& rep, const ReliefChoice& relief, const Camera& camera,
                      const IntegratorOptions& integ, nlohmann::json& stats) {
  ReliefCpuBackend backend(rep, relief.search);
  printSkipGrid(relief.search, backend.skipGrid().seconds, backend.skipGrid().bytes(),
                backend.skipGrid().occupiedFraction(), stats);
  RenderRun run;
  run.result = renderAll(backend, camera, integ);
  run.note = "cuberelief render (relief-cpu oracle)";
  stats["backend"] = "relief-cpu";
  return run;
}

void printMeshRaster(const MeshRasterBackend& mesh) {
  std::printf("mesh raster: level %d (%dx%d maps), %llu groups of 2 x 2 texels per draw\n",
              mesh.level(), mesh.levelSize(), mesh.levelSize(),
              static_cast<unsigned long long>(mesh.groupCount()));
}

void printGpuBackend(const ReliefGpuBackend& gpu, double warmUp) {
  constexpr double kMiB = 1024.0 * 1024.0;
  std::printf(
      "relief GPU backend: maps in %s; %.1f MiB on the GPU (representation %.1f, batch %.1f); "
      "warm-up %.3f s\n",
      mapStorageName(gpu.mapStorage()), double(gpu.gpuBytes()) / kMiB,
      double(gpu.representationBytes()) / kMiB, double(gpu.batchBytes()) / kMiB, warmUp);
}

// The raster gives primary hits; the integrator spawns the secondary rays from them and the
// relief compute search traces those (gpu/cuberelief/gpu/mesh_raster.h).
nlohmann::json meshRasterJson(const MeshRasterBackend& mesh) {
  return {{"lod", mesh.level()},
          {"level_size", mesh.levelSize()},
          {"groups", mesh.groupCount()},
          {"vertices", mesh.vertexCount()},
          {"gpu_bytes", mesh.gpuBytes()},
          {"secondary_rays", "relief compute search from the raster's primary hits"}};
}

void addGpuStats(nlohmann::json& stats, const GlContext& context, const ReliefGpuBackend& gpu) {
  stats["gpu_maps"] = mapStorageName(gpu.mapStorage());
  stats["gl_renderer"] = context.renderer();
  stats["gl_version"] = context.version();
  stats["gl_vendor"] = context.vendor();
  stats["egl"] = context.eglDescription();
  stats["gpu_bytes"] = gpu.gpuBytes();
  stats["gpu_batch_bytes"] = gpu.batchBytes();
  stats["gpu_representation_bytes"] = gpu.representationBytes();
}

RenderRun renderOnGpu(const Representation& rep, const ReliefChoice& relief,
                      const ReliefGpuOptions& gpuOptions, const Camera& camera,
                      const IntegratorOptions& integ, nlohmann::json& stats) {
  const PrimaryPath primary = relief.primary;
  std::optional<GlContext> context;
  openGlContext(context, relief.gl, "--backend cpu renders the same search without GL");
  ReliefGpuBackend gpu(*context, rep, relief.search, gpuOptions);
  printSkipGrid(relief.search, gpu.skipGridSeconds(), gpu.skipGridBytes(), gpu.skipGridOccupied(),
                stats);
  gpu.setPrimaryPath(primary);
  gpu.setCamera(camera);
  std::optional<MeshRasterBackend> mesh;
  if (relief.mesh) {
    mesh.emplace(*context, rep, gpu, relief.lod);
    mesh->setCamera(camera);
    printMeshRaster(*mesh);
  }
  // First-use shader compilation is not ray tracing; trace-ref likewise leaves out its BVH build.
  const double warmUp = mesh ? mesh->warmUp() : gpu.warmUp(primary == PrimaryPath::Fragment);
  printGpuBackend(gpu, warmUp);
  stats["warm_up_seconds"] = warmUp;
  TimedGpuBackend timed(gpu, mesh ? &*mesh : nullptr);
  RenderRun run;
  run.result = renderAll(timed, camera, integ);
  run.gpuCalls = timed.calls();
  run.gpuPaths = timed.paths();
  printSevereGlMessages(*context);
  const std::string gl = context->renderer() + ", " + context->version();
  run.note = "cuberelief render (relief-gpu, " + gl + ")";
  stats["backend"] = "relief-gpu";
  stats["primary_path"] = mesh ? kMeshRasterPathName : primaryPathName(primary);
  stats["mode"] = mesh ? "mesh" : "raycast";
  if (mesh) {
    run.note = "cuberelief render (relief-mesh, " + gl + ")";
    stats["backend"] = "relief-mesh";
    stats["mesh"] = meshRasterJson(*mesh);
  }
  addGpuStats(stats, *context, gpu);
  return run;
}

// Each ray kind's GPU timing (none on the CPU or for a kind without live rays) and path.
struct KindTimings {
  std::vector<std::optional<ReliefGpuTiming>> timing;
  std::vector<std::string> path;
};

KindTimings timingsByKind(const RenderRun& run, bool onCpu) {
  // The calls are in kind order, one per kind with live rays.
  size_t call = 0;
  KindTimings k{std::vector<std::optional<ReliefGpuTiming>>(kRayKindCount),
                std::vector<std::string>(kRayKindCount, onCpu ? "cpu" : "-")};
  for (int kind = 0; kind < kRayKindCount; ++kind)
    if (run.result.passes[kind].active > 0 && call < run.gpuCalls.size()) {
      k.path[kind] = run.gpuPaths[call];
      k.timing[kind] = run.gpuCalls[call++];
    }
  return k;
}

void addKindStats(nlohmann::json& kinds, const RenderResult& result, const KindTimings& byKind) {
  for (int k = 0; k < kRayKindCount; ++k) {
    const RayPass& p = result.passes[k];
    nlohmann::json& j = kinds[rayKindName(RayKind(k))];
    j["samples_per_ray"] = samplesPerRay(p);
    if (const std::optional<ReliefGpuTiming>& t = byKind.timing[k]) {
      // gpu_seconds: GL timer queries (which time only draws on llvmpipe: relief_gpu.h);
      // device_seconds: dispatch or draw until its fence, without transfers.
      j["gpu_seconds"] = t->gpu_seconds;
      j["device_seconds"] = t->device_seconds;
      j["wall_seconds_backend"] = t->wall_seconds;
      j["device_rays_per_second"] =
          t->device_seconds > 0.0 ? double(p.active) / t->device_seconds : 0.0;
      j["dispatches"] = t->dispatches;
      j["path"] = byKind.path[k];
    }
  }
}

// Mrays/s: the whole trace call (as trace-ref reports Embree's); device Mrays/s: the search
// alone (dispatch or draw until its fence); GPU ms: GL_TIME_ELAPSED, about 0 for compute on
// llvmpipe, whose timer queries time only the rasterizer (relief_gpu.h).
void printKindTable(const RenderResult& result, const KindTimings& byKind) {
  std::printf("%-18s %10s %10s %10s %10s %10s %12s %8s\n", "ray kind", "rays", "hits", "Mrays/s",
              "device", "GPU ms", "samples/ray", "path");
  for (int k = 0; k < kRayKindCount; ++k) {
    const RayPass& p = result.passes[k];
    const std::optional<ReliefGpuTiming>& t = byKind.timing[k];
    auto rate = [&](double seconds) {
      return seconds > 0.0 ? double(p.active) / seconds / 1e6 : 0.0;
    };
    const double device = t ? rate(t->device_seconds) : 0.0;
    const double timerMs = t ? 1e3 * t->gpu_seconds : 0.0;
    std::printf("%-18s %10zu %10zu %10.2f %10.2f %10.2f %12.2f %8s\n", rayKindName(RayKind(k)),
                p.active, p.hit_count, p.raysPerSecond() / 1e6, device, timerMs, samplesPerRay(p),
                byKind.path[k].c_str());
  }
}

void runRender(const RenderArgs& a) {
  requireImageModule();  // its outputs include images
  const ReliefChoice relief = resolveReliefCliOptions(a.relief);
  const ReliefGpuOptions gpuOptions = gpuMapOptions(a.maps);
  const Representation rep = loadRepresentation(a.model);
  const Camera camera = resolveCamera(a.render, viewBounds(a, rep));
  std::printf("model %s: N = %d, T = %d, %zu G cells, %u map layers\n", a.model.c_str(), rep.grid_n,
              rep.texture_size, rep.cells.size(), rep.layer_count);
  ensureDirectory(a.out);

  IntegratorOptions integ;
  integ.ior = a.render.ior;
  nlohmann::json stats = modelStatsJson(a, rep, relief, camera);
  const RenderRun run = relief.on_cpu ? renderOnCpu(rep, relief, camera, integ, stats)
                                      : renderOnGpu(rep, relief, gpuOptions, camera, integ, stats);

  namespace fs = std::filesystem;
  writeRenderPasses(run.result, a.out, true, run.note);
  writeShadedPng(run.result, a.render.ior, (fs::path(a.out) / "shaded.png").string());
  const KindTimings byKind = timingsByKind(run, relief.on_cpu);
  nlohmann::json kinds = passStatsJson(run.result);
  addKindStats(kinds, run.result, byKind);
  stats["kinds"] = kinds;
  writeJsonFile(fs::path(a.out) / "stats.json", stats);
  printKindTable(run.result, byKind);
  printWroteRenderOutputs(a.out);
}

void describeRender(CLI::App& sub, RenderArgs& args) {
  sub.description(
      "Render a .ccr model with the relief backend: primary, reflected and refracted rays");
  sub.add_option("model", args.model, "Representation file (.ccr, from `cuberelief build`)")
      ->required();
  addRenderOptions(sub, args.out, args.render);
  sub.add_option("--mesh", args.mesh,
                 "Frame --view on this mesh's bounds instead of the source bounds the model "
                 "stores (for a model built from another file)");
  addReliefCliOptions(sub, args.relief);
  sub.add_option("--gpu-maps", args.maps,
                 "Where the GPU keeps the maps: buffers (faster on llvmpipe) or textures")
      ->default_val("buffers");
}

}  // namespace

constinit const Command kRender{"render", defineCommand<runRender, describeRender>};

}  // namespace cr::cmd
