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

void runRender(const RenderArgs& a) {
  requireImageModule();  // its outputs include images
  const ReliefChoice relief = resolveReliefCliOptions(a.relief);
  const PrimaryPath primary = relief.primary;

  ReliefGpuOptions gpuOptions;
  if (a.maps == "textures")
    gpuOptions.map_storage = MapStorage::Textures;
  else if (a.maps != "buffers")
    throw Error(ExitCode::Usage, "--gpu-maps '" + a.maps + "' must be buffers or textures.");

  const Representation rep = loadRepresentation(a.model);
  const Camera camera = resolveCamera(a.render, viewBounds(a, rep));
  std::printf("model %s: N = %d, T = %d, %zu G cells, %u map layers\n", a.model.c_str(), rep.grid_n,
              rep.texture_size, rep.cells.size(), rep.layer_count);
  ensureDirectory(a.out);

  IntegratorOptions integ;
  integ.ior = a.render.ior;
  nlohmann::json stats = {{"model", a.model},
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
  std::string note;
  RenderResult result;
  std::vector<ReliefGpuTiming> gpuCalls;
  std::vector<std::string> gpuPaths;
  if (relief.on_cpu) {
    ReliefCpuBackend backend(rep, relief.search);
    printSkipGrid(relief.search, backend.skipGrid().seconds, backend.skipGrid().bytes(),
                  backend.skipGrid().occupiedFraction(), stats);
    result = renderAll(backend, camera, integ);
    note = "cuberelief render (relief-cpu oracle)";
    stats["backend"] = "relief-cpu";
  } else {
    std::optional<GlContext> context;
    try {
      context.emplace(relief.gl);
    } catch (const Error& e) {
      if (e.code() != ExitCode::NoGL) throw;
      throw Error(ExitCode::NoGL,
                  std::string(e.what()) + " (--backend cpu renders the same search without GL)");
    }
    std::printf("GL: %s, %s (%s)\n", context->renderer().c_str(), context->version().c_str(),
                context->eglDescription().c_str());
    ReliefGpuBackend gpu(*context, rep, relief.search, gpuOptions);
    printSkipGrid(relief.search, gpu.skipGridSeconds(), gpu.skipGridBytes(), gpu.skipGridOccupied(),
                  stats);
    gpu.setPrimaryPath(primary);
    gpu.setCamera(camera);
    std::optional<MeshRasterBackend> mesh;
    if (relief.mesh) {
      mesh.emplace(*context, rep, gpu, relief.lod);
      mesh->setCamera(camera);
      std::printf("mesh raster: level %d (%dx%d maps), %llu groups of 2 x 2 texels per draw\n",
                  mesh->level(), mesh->levelSize(), mesh->levelSize(),
                  static_cast<unsigned long long>(mesh->groupCount()));
    }
    // First-use shader compilation is not ray tracing; trace-ref likewise leaves out its BVH build.
    const double warmUp = mesh ? mesh->warmUp() : gpu.warmUp(primary == PrimaryPath::Fragment);
    constexpr double kMiB = 1024.0 * 1024.0;
    std::printf(
        "relief GPU backend: maps in %s; %.1f MiB on the GPU (representation %.1f, batch %.1f); "
        "warm-up %.3f s\n",
        mapStorageName(gpu.mapStorage()), double(gpu.gpuBytes()) / kMiB,
        double(gpu.representationBytes()) / kMiB, double(gpu.batchBytes()) / kMiB, warmUp);
    stats["warm_up_seconds"] = warmUp;
    TimedGpuBackend timed(gpu, mesh ? &*mesh : nullptr);
    result = renderAll(timed, camera, integ);
    gpuCalls = timed.calls();
    gpuPaths = timed.paths();
    if (context->debug() && context->hasSevereDebugMessages())
      std::fprintf(stderr, "cuberelief: GL reported:\n%s\n",
                   context->describeSevereDebugMessages().c_str());
    note =
        "cuberelief render (relief-gpu, " + context->renderer() + ", " + context->version() + ")";
    stats["backend"] = "relief-gpu";
    stats["primary_path"] = mesh ? kMeshRasterPathName : primaryPathName(primary);
    stats["mode"] = mesh ? "mesh" : "raycast";
    if (mesh) {
      // The raster gives primary hits; the integrator spawns the secondary rays from them and the
      // relief compute search traces those (gpu/cuberelief/gpu/mesh_raster.h).
      note = "cuberelief render (relief-mesh, " + context->renderer() + ", " + context->version() +
             ")";
      stats["backend"] = "relief-mesh";
      stats["mesh"] = {{"lod", mesh->level()},
                       {"level_size", mesh->levelSize()},
                       {"groups", mesh->groupCount()},
                       {"vertices", mesh->vertexCount()},
                       {"gpu_bytes", mesh->gpuBytes()},
                       {"secondary_rays", "relief compute search from the raster's primary hits"}};
    }
    stats["gpu_maps"] = mapStorageName(gpu.mapStorage());
    stats["gl_renderer"] = context->renderer();
    stats["gl_version"] = context->version();
    stats["gl_vendor"] = context->vendor();
    stats["egl"] = context->eglDescription();
    stats["gpu_bytes"] = gpu.gpuBytes();
    stats["gpu_batch_bytes"] = gpu.batchBytes();
    stats["gpu_representation_bytes"] = gpu.representationBytes();
  }

  namespace fs = std::filesystem;
  writeRenderPasses(result, a.out, true, note);
  writeShadedPng(result, a.render.ior, (fs::path(a.out) / "shaded.png").string());

  nlohmann::json kinds = passStatsJson(result);
  // GPU timings per kind: the calls are in kind order, one per kind with live rays.
  size_t call = 0;
  std::vector<std::optional<ReliefGpuTiming>> perKind(kRayKindCount);
  std::vector<std::string> perKindPath(kRayKindCount, relief.on_cpu ? "cpu" : "-");
  for (int k = 0; k < kRayKindCount; ++k)
    if (result.passes[k].active > 0 && call < gpuCalls.size()) {
      perKindPath[k] = gpuPaths[call];
      perKind[k] = gpuCalls[call++];
    }
  for (int k = 0; k < kRayKindCount; ++k) {
    const RayPass& p = result.passes[k];
    nlohmann::json& j = kinds[rayKindName(RayKind(k))];
    j["samples_per_ray"] = samplesPerRay(p);
    if (perKind[k]) {
      // gpu_seconds: GL timer queries (which time only draws on llvmpipe: relief_gpu.h);
      // device_seconds: dispatch or draw until its fence, without transfers.
      j["gpu_seconds"] = perKind[k]->gpu_seconds;
      j["device_seconds"] = perKind[k]->device_seconds;
      j["wall_seconds_backend"] = perKind[k]->wall_seconds;
      j["device_rays_per_second"] =
          perKind[k]->device_seconds > 0.0 ? double(p.active) / perKind[k]->device_seconds : 0.0;
      j["dispatches"] = perKind[k]->dispatches;
      j["path"] = perKindPath[k];
    }
  }
  stats["kinds"] = kinds;
  writeFileAtomic((fs::path(a.out) / "stats.json").string(), stats.dump(2) + "\n");

  // Mrays/s: the whole trace call (as trace-ref reports Embree's); device Mrays/s: the search
  // alone (dispatch or draw until its fence); GPU ms: GL_TIME_ELAPSED, about 0 for compute on
  // llvmpipe, whose timer queries time only the rasterizer (relief_gpu.h).
  std::printf("%-18s %10s %10s %10s %10s %10s %12s %8s\n", "ray kind", "rays", "hits", "Mrays/s",
              "device", "GPU ms", "samples/ray", "path");
  for (int k = 0; k < kRayKindCount; ++k) {
    const RayPass& p = result.passes[k];
    auto rate = [&](double seconds) {
      return seconds > 0.0 ? double(p.active) / seconds / 1e6 : 0.0;
    };
    const double device = perKind[k] ? rate(perKind[k]->device_seconds) : 0.0;
    const double timerMs = perKind[k] ? 1e3 * perKind[k]->gpu_seconds : 0.0;
    std::printf("%-18s %10zu %10zu %10.2f %10.2f %10.2f %12.2f %8s\n", rayKindName(RayKind(k)),
                p.active, p.hit_count, p.raysPerSecond() / 1e6, device, timerMs, samplesPerRay(p),
                perKindPath[k].c_str());
  }
  std::printf(
      "wrote %s/{camera.json, primary.exr, reflected.exr, refracted.exr, shaded.png, stats.json}\n",
      a.out.c_str());
}

}  // namespace

void registerRender(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* sub = app.add_subcommand(
      "render",
      "Render a .ccr model with the relief backend: primary, reflected and refracted rays");
  sub->add_option("model", args->model, "Representation file (.ccr, from `cuberelief build`)")
      ->required();
  sub->add_option("-o,--output", args->out, "Output folder")->required();
  addRenderOptions(*sub, args->render);
  sub->add_option("--mesh", args->mesh,
                  "Frame --view on this mesh's bounds instead of the source bounds the model "
                  "stores (for a model built from another file)");
  addReliefCliOptions(*sub, args->relief);
  sub->add_option("--gpu-maps", args->maps,
                  "Where the GPU keeps the maps: buffers (faster on llvmpipe) or textures")
      ->default_val("buffers");
  sub->callback([args] { runRender(*args); });
}

}  // namespace cr::cmd
