// SPDX-License-Identifier: MIT
#include "comparison.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include <CLI/CLI.hpp>

#include <cuberelief/cells/cases.h>
#include <cuberelief/eval/compare.h>
#include <cuberelief/render/aov.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/checksum.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/format.h>
#include "cli_util.h"

#ifndef CUBERELIEF_SOURCE_DIR
#define CUBERELIEF_SOURCE_DIR ""
#endif

namespace cr::cmd {

namespace fs = std::filesystem;

void applyReliefCliOptions(const ReliefCliOptions& o, CompareSettings& s, GlOptions& gl) {
  const ReliefChoice c = resolveReliefCliOptions(o);
  s.relief_on_cpu = c.on_cpu;
  s.primary = c.primary;
  s.search = c.search;
  s.mesh = c.mesh;
  s.mesh_lod = c.lod;
  gl = c.gl;
}

std::vector<int> parseIntList(const std::string& s, const std::string& what) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      const int v = std::stoi(item, &used);
      if (used == item.size() && v >= 1) {
        out.push_back(v);
        continue;
      }
    } catch (const std::exception&) {
    }
    throw Error(ExitCode::Usage, what + " '" + s + "': '" + item + "' is not a positive integer.");
  }
  if (out.empty()) throw Error(ExitCode::Usage, what + " is empty.");
  return out;
}

Comparison::Comparison(const std::string& mesh_path, const GlOptions& gl, bool need_gl)
    : mesh_path_(mesh_path), mesh_(loadMesh(mesh_path)) {
  diagonal_ = double(mesh_.bounds.diagonal());
  reference_ = std::make_unique<EmbreeBackend>(device_, mesh_);
  if (need_gl) gl_ = std::make_unique<GlContext>(gl);
}

Comparison::~Comparison() = default;

std::string Comparison::glRenderer() const { return gl_ ? gl_->renderer() : "none (relief-cpu)"; }
std::string Comparison::glVersion() const { return gl_ ? gl_->version() : "none"; }

void Comparison::checkModelSource(const Representation& rep, const std::string& model_path) const {
  const uint64_t hash = fnv1a64File(mesh_path_);
  if (rep.source_hash != hash) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(rep.source_hash));
    throw Error(ExitCode::BadInput, model_path + ": built from another mesh ('" + rep.source_name +
                                        "', hash " + buf + "), not from " + mesh_path_ +
                                        "; rebuild it with `cuberelief build " + mesh_path_ +
                                        "` or leave out --model");
  }
}

std::vector<std::pair<std::string, Camera>> Comparison::cameras(const CompareSettings& s) const {
  std::vector<std::pair<std::string, Camera>> out;
  if (!s.camera_file.empty()) {
    out.emplace_back("camera", cameraFromJsonFile(s.camera_file));
    return out;
  }
  for (int v : s.views) {
    char name[16];
    std::snprintf(name, sizeof name, "view_%02d", v);
    out.emplace_back(name, standardView(v, mesh_.bounds, s.width, s.height));
  }
  return out;
}

nlohmann::json meshJson(const Comparison& c) {
  // An open or inconsistently oriented mesh breaks the solid the representation models
  // (src/DESIGN.md 3.4): the counts go with every report, so its errors are read with them.
  return {{"path", c.meshPath()},
          {"faces", c.mesh().faceCount()},
          {"bbox_diagonal", c.diagonal()},
          {"boundary_edges", c.mesh().report.boundary_edges},
          {"geometry_bytes", c.mesh().geometryBytes()},
          {"inconsistent_edges", c.mesh().report.inconsistent_edges},
          {"rewound_triangles", c.mesh().report.rewound_triangles}};
}

nlohmann::json modelJson(const Representation& rep, const std::string& model_path) {
  const uint64_t table = uint64_t(rep.cells.size()) * kCcrCellRecordBytes;
  return {{"path", model_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(model_path)},
          {"source", rep.source_name},
          {"grid_n", rep.grid_n},
          {"texture_size", rep.texture_size},
          {"g_cells", rep.cells.size()},
          {"domain_faces", rep.layer_count},
          // The maps and the G-cell table as the file stores them (the report's K sweep compares
          // them with single_layer_bytes); model_bytes: what a backend holds, against the mesh.
          {"bytes", uint64_t(rep.mapBytes()) + table},
          {"model_bytes", modelBytesJson(modelBytes(rep))},
          {"single_layer_bytes", uint64_t(rep.singleLayerMapBytes()) + table},
          {"distance_bytes", rep.distanceBytes()},
          {"max_layers", rep.options.max_layers},
          {"surface", surfaceRuleName(rep.surface)},
          {"surface_reason", rep.surface_reason},
          {"grid_reason", rep.grid_reason},
          {"extra_layers", rep.extra_layers},
          {"crossings_beyond_layers", rep.stats.crossings_beyond_layers},
          {"orientation_breaks", rep.stats.orientation_breaks},
          {"overlap_ratio", rep.stats.overlapRatio()}};
}

SameRayPasses traceSameRays(RayBackend& relief, const RenderResult& reference) {
  SameRayPasses same;
  same.reflected.rays = reference.pass(RayKind::Reflected).rays;
  tracePass(relief, same.reflected, BatchHints{});
  same.refracted.rays = reference.pass(RayKind::RefractedInside).rays;
  tracePass(relief, same.refracted, BatchHints{});
  return same;
}

KindPasses kindPasses(const RenderResult& reference, const RenderResult& relief,
                      const SameRayPasses& same) {
  return {{{&reference.pass(RayKind::Primary), &relief.pass(RayKind::Primary)},
           {&reference.pass(RayKind::Reflected), &relief.pass(RayKind::Reflected)},
           {&reference.pass(RayKind::RefractedInside), &relief.pass(RayKind::RefractedInside)},
           {&reference.pass(RayKind::Reflected), &same.reflected},
           {&reference.pass(RayKind::RefractedInside), &same.refracted}}};
}

Rgb8Image writeErrorHeatmap(const std::vector<SlotOutcome>& outcome,
                            const std::vector<float>& error, const Camera& camera,
                            const fs::path& dir, const std::string& name, const char* kind,
                            nlohmann::json& errorImages) {
  const Rgb8Image heat = errorHeatmap(outcome, error, camera.width, camera.height);
  const std::string file = std::string("error_") + kind + ".png";
  writeRgb8Image(heat, (dir / file).string());
  errorImages[kind] = name + "/" + file;
  return heat;
}

nlohmann::json compareKindsJson() {
  nlohmann::json kinds = nlohmann::json::array();
  for (int k = 0; k < kCompareKindCount; ++k) kinds.push_back(compareKindName(CompareKind(k)));
  return kinds;
}

namespace {

// The relief backend for one representation.
struct ReliefSide {
  std::unique_ptr<ReliefCpuBackend> cpu;
  std::unique_ptr<ReliefGpuBackend> gpu;
  std::unique_ptr<MeshRasterBackend> mesh;  // in front of gpu with --mode mesh
  RayBackend& backend() {
    if (mesh) return *mesh;
    return gpu ? static_cast<RayBackend&>(*gpu) : *cpu;
  }
};

// The relief backend the settings choose, warmed up (GPU); `gl` may be null for the CPU's.
ReliefSide openReliefSide(GlContext* gl, const Representation& rep, const CompareSettings& s) {
  ReliefSide relief;
  if (s.relief_on_cpu) {
    relief.cpu = std::make_unique<ReliefCpuBackend>(rep, s.search);
    return relief;
  }
  if (!gl) throw Error(ExitCode::Failure, "Comparison: the GPU relief backend needs GL");
  relief.gpu = std::make_unique<ReliefGpuBackend>(*gl, rep, s.search);
  relief.gpu->setPrimaryPath(s.primary);
  if (s.mesh) {
    relief.mesh = std::make_unique<MeshRasterBackend>(*gl, rep, *relief.gpu, s.mesh_lod);
    relief.mesh->warmUp();
  } else {
    relief.gpu->warmUp(s.primary == PrimaryPath::Fragment);
  }
  return relief;
}

// Disagreements by the class of the cell holding the hit: W, B or the G cell's base case (or
// "outside" the grid), so the report shows which projections the errors come from.
CellClassifier cellClassifier(const Representation& rep) {
  return [&rep, entries = buildCellEntryTable(rep)](const glm::vec3& p) -> const char* {
    const glm::vec3 c = (p - rep.grid_lo) / rep.cell_size;
    const int n = rep.grid_n;
    const int i = int(std::floor(c.x)), j = int(std::floor(c.y)), k = int(std::floor(c.z));
    if (i < 0 || j < 0 || k < 0 || i >= n || j >= n || k >= n) return "outside";
    const int32_t e = entries[size_t(i) + size_t(n) * (size_t(j) + size_t(n) * size_t(k))];
    if (e == -1) return "W";
    if (e == -2) return "B";
    return baseCaseName(BaseCase(rep.cells[size_t(e)].base_case));
  };
}

// What every view of one Comparison::run shares.
struct RunSetup {
  ReliefSide& relief;
  const CompareSettings& s;
  const CellClassifier& classify;
  const IntegratorOptions& integ;
  double diagonal;
  bool images;  // write EXRs, shaded images and heatmaps under out_dir
  fs::path out_dir;
  std::string gl_renderer;
};

// The view's kinds compared into v (and merged into pooled), with their heatmaps written when
// run.images; returns the primary kind's heatmap (empty without images).
Rgb8Image compareViewKinds(const RunSetup& run, const KindPasses& pairs, const std::string& name,
                           const Camera& camera, KindComparison* pooled, nlohmann::json& v,
                           nlohmann::json& errorImages) {
  const fs::path dir = run.out_dir / name;
  Rgb8Image primaryHeatmap;
  for (int k = 0; k < kCompareKindCount; ++k) {
    std::vector<SlotOutcome> outcome;
    std::vector<float> error;
    KindComparison c =
        compareKind(*pairs[k][0], *pairs[k][1], run.diagonal, run.images ? &outcome : nullptr,
                    run.images ? &error : nullptr, &run.classify);
    pooled[k].merge(c);
    const char* kind = compareKindName(CompareKind(k));
    v[kind] = c.toJson();
    if (run.images) {
      ensureDirectory(dir.string());
      const Rgb8Image heat =
          writeErrorHeatmap(outcome, error, camera, dir, name, kind, errorImages);
      if (k == 0) primaryHeatmap = heat;
    }
  }
  return primaryHeatmap;
}

void printViewLine(const std::string& name, const nlohmann::json& v, double shadedPsnr) {
  const nlohmann::json& pj = v["primary"];
  const auto pos = pj["position_error"]["p99"];
  std::printf("  %s: primary agree %s, p99 %s, refl same %s, refr same %s, PSNR %.1f dB\n",
              name.c_str(), percent(pj["hit_agreement"].get<double>()).c_str(),
              pos.is_null() ? "-" : percent(pos.get<double>()).c_str(),
              percent(v["reflected_same_rays"]["hit_agreement"].get<double>()).c_str(),
              percent(v["refracted_same_rays"]["hit_agreement"].get<double>()).c_str(), shadedPsnr);
  std::fflush(stdout);
}

// One view: the relief render on `camera` against the reference's `ref`, kind by kind. Returns
// the view's entry of report.json's "views"; its shaded PSNR goes to `shadedPsnr`.
nlohmann::json compareView(const RunSetup& run, const std::string& name, const Camera& camera,
                           const RenderResult& ref, KindComparison* pooled, double& shadedPsnr) {
  ReliefSide& relief = run.relief;
  if (relief.gpu) relief.gpu->setCamera(camera);
  if (relief.mesh) relief.mesh->setCamera(camera);
  const RenderResult rel = renderAll(relief.backend(), camera, run.integ);
  const SameRayPasses same = traceSameRays(relief.backend(), ref);
  const KindPasses pairs = kindPasses(ref, rel, same);

  const fs::path dir = run.out_dir / name;
  nlohmann::json v = {{"name", name}, {"dir", name}, {"camera", cameraToJson(camera)}};
  if (name.rfind("view_", 0) == 0) v["view"] = std::stoi(name.substr(5));
  nlohmann::json errorImages = nlohmann::json::object();
  const Rgb8Image primaryHeatmap =
      compareViewKinds(run, pairs, name, camera, pooled, v, errorImages);
  const Rgb8Image refShaded = shadeImage(ref, run.s.ior), relShaded = shadeImage(rel, run.s.ior);
  shadedPsnr = psnr(refShaded, relShaded);
  v["shaded_psnr_db"] = shadedPsnr;
  if (run.images) {
    writeRenderPasses(ref, (dir / "reference").string(), false,
                      "cuberelief compare (reference, Embree)");
    writeRenderPasses(
        rel, (dir / "relief").string(), true,
        "cuberelief compare (" + relief.backend().name() + ", " + run.gl_renderer + ")");
    v["images"] = writeShadedImages(dir, name, refShaded, relShaded, primaryHeatmap, errorImages);
  }
  if (!run.s.quiet) printViewLine(name, v, shadedPsnr);
  return v;
}

// report.json (README "report.json") from the views and the kinds pooled over them.
nlohmann::json runReport(const Comparison& cmp, const Representation& rep,
                         const std::string& model_path, const CompareSettings& s,
                         ReliefSide& relief, nlohmann::json views, nlohmann::json summary) {
  return {{"tool", "cuberelief compare"},
          {"version", CUBERELIEF_VERSION},
          {"mesh", meshJson(cmp)},
          {"model", modelJson(rep, model_path)},
          {"relief_backend", relief.backend().name()},
          {"gl_renderer", cmp.glRenderer()},
          {"gl_version", cmp.glVersion()},
          {"size", {s.width, s.height}},
          {"ior", s.ior},
          {"search",
           {{"search", reliefSearchName(s.search.search)},
            {"linear_steps", s.search.linear_steps},
            {"binary_steps", s.search.binary_steps},
            {"subcells", s.search.subcells}}},
          {"primary_path", relief.mesh  ? kMeshRasterPathName
                           : relief.gpu ? primaryPathName(s.primary)
                                        : "cpu"},
          // Which render made the relief side: the ray-cast search, or the mesh raster for primary
          // rays with the search tracing the reflected and refracted rays spawned from its hits
          // (and the *_same_rays kinds, which are the search's alone).
          {"relief_mode", relief.mesh ? "mesh" : "raycast"},
          {"mesh_lod", relief.mesh ? nlohmann::json(relief.mesh->level()) : nlohmann::json()},
          {"mesh_level_size",
           relief.mesh ? nlohmann::json(relief.mesh->levelSize()) : nlohmann::json()},
          {"heatmap", heatmapJson()},
          {"kinds", compareKindsJson()},
          {"views", std::move(views)},
          {"summary", std::move(summary)}};
}

}  // namespace

const RenderResult& Comparison::referenceRender(const std::string& name, const Camera& camera,
                                                const IntegratorOptions& integ,
                                                bool cache_reference, RenderResult& local) {
  const std::string key = name + "@" + cameraToJson(camera).dump();
  if (auto it = reference_cache_.find(key); it != reference_cache_.end()) return it->second;
  local = renderAll(*reference_, camera, integ);
  if (cache_reference) return reference_cache_.emplace(key, std::move(local)).first->second;
  return local;
}

nlohmann::json Comparison::run(const Representation& rep, const std::string& model_path,
                               const CompareSettings& s, const std::string& out_dir,
                               bool cache_reference) {
  ReliefSide relief = openReliefSide(gl_.get(), rep, s);
  const CellClassifier classify = cellClassifier(rep);
  IntegratorOptions integ;
  integ.ior = s.ior;
  const RunSetup setup{relief,  s,           classify,
                       integ,   diagonal_,   s.write_images && !out_dir.empty(),
                       out_dir, glRenderer()};

  KindComparison pooled[kCompareKindCount];
  nlohmann::json views = nlohmann::json::array();
  double psnrSum = 0.0;
  int psnrCount = 0;
  for (const auto& [name, camera] : cameras(s)) {
    RenderResult refLocal;
    const RenderResult& ref = referenceRender(name, camera, integ, cache_reference, refLocal);
    double p = 0.0;
    views.push_back(compareView(setup, name, camera, ref, pooled, p));
    if (std::isfinite(p)) {
      psnrSum += p;
      ++psnrCount;
    }
  }

  nlohmann::json summary = nlohmann::json::object();
  for (int k = 0; k < kCompareKindCount; ++k)
    summary[compareKindName(CompareKind(k))] = pooled[k].toJson();
  summary["shaded_psnr_db"] = psnrCount ? nlohmann::json(psnrSum / psnrCount) : nlohmann::json();
  return runReport(*this, rep, model_path, s, relief, std::move(views), std::move(summary));
}

nlohmann::json writeShadedImages(const std::filesystem::path& dir, const std::string& name,
                                 const Rgb8Image& refShaded, const Rgb8Image& relShaded,
                                 const Rgb8Image& primaryHeatmap,
                                 const nlohmann::json& errorImages) {
  writeRgb8Image(refShaded, (dir / "reference" / "shaded.png").string());
  writeRgb8Image(relShaded, (dir / "relief" / "shaded.png").string());
  writeRgb8Image(sideBySide({&refShaded, &relShaded, &primaryHeatmap}),
                 (dir / "side_by_side.png").string());
  return {{"reference_shaded", name + "/reference/shaded.png"},
          {"relief_shaded", name + "/relief/shaded.png"},
          {"side_by_side", name + "/side_by_side.png"},
          {"error", errorImages}};
}

bool writeHtmlReport(const std::vector<std::string>& dirs, const std::string& out_dir) {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("CUBERELIEF_REPORT_SCRIPT")) candidates.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec)
    candidates.push_back(exe.parent_path().parent_path() / "share/cuberelief/make_report.py");
  if (*CUBERELIEF_SOURCE_DIR)
    candidates.push_back(fs::path(CUBERELIEF_SOURCE_DIR) / "scripts/make_report.py");
  fs::path script;
  for (const fs::path& c : candidates)
    if (fs::is_regular_file(c, ec)) {
      script = c;
      break;
    }
  if (script.empty()) {
    std::fprintf(stderr,
                 "cuberelief: make_report.py not found (set CUBERELIEF_REPORT_SCRIPT); "
                 "index.html not written\n");
    return false;
  }
  // Debian's python3 has python3-matplotlib; a python3 earlier on PATH (pyenv) may not.
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  auto quote = [](const std::string& s) {
    std::string q = "'";
    for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
    return q + "'";
  };
  std::string cmd = python + " " + quote(script.string());
  for (const std::string& d : dirs) cmd += " " + quote(d);
  cmd += " -o " + quote(out_dir);
  std::fflush(stdout);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    std::fprintf(stderr,
                 "cuberelief: the HTML report failed (%s exited with %d); run it again "
                 "with: %s\n",
                 script.string().c_str(), rc, cmd.c_str());
    return false;
  }
  return true;
}

}  // namespace cr::cmd
