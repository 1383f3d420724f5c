// SPDX-License-Identifier: MIT
// cuberelief trace-scene and compare-scene: scenes of several meshes and relief models
// (reference/cuberelief/reference/scene.h), traced through one Embree scene; compare-scene traces
// the scene with every object's mesh (the reference) and with every object's model (the candidate)
// and compares them ray by ray as `compare` does. No GL: the relief side is the Embree user
// geometry.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cuberelief/eval/compare.h>
#include <cuberelief/reference/scene.h>
#include <cuberelief/render/aov.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/image_io.h>
#include <cuberelief/util/stopwatch.h>
#include "commands.h"
#include "comparison.h"

namespace cr::cmd {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct SceneArgs {
  std::string scene;
  std::string out;
  std::string as = "auto";
  std::string size;  // empty: the scene file's
  int view = -1;     // -1: the scene file's camera
  std::string embree_config;
  bool no_html = false;
};

// The scene file with the command line's overrides applied.
SceneDesc loadScene(const SceneArgs& a) {
  SceneDesc d = loadSceneFile(a.scene);
  if (!a.size.empty()) parseImageSize(a.size, d.width, d.height);
  if (a.view >= 0) {
    d.view = a.view;
    d.camera.reset();
  }
  return d;
}

void printScene(const SceneBackend& b) {
  std::printf(
      "scene %s (%s): %zu objects%s, %zu mesh files, %zu models, %zu triangles traced, "
      "built in %.2f s\n",
      b.desc().path.c_str(), sceneModeName(b.mode()), b.desc().objects.size(),
      b.desc().ground ? " and a ground plane" : "", b.meshFiles(), b.modelFiles(), b.triangles(),
      b.buildSeconds());
  std::fflush(stdout);
}

void runTraceScene(const SceneArgs& a) {
  requireImageModule();  // its outputs include images
  const SceneDesc desc = loadScene(a);
  ensureDirectory(a.out);
  EmbreeDevice device(a.embree_config);
  SceneBackend backend(device, desc, parseSceneMode(a.as));
  printScene(backend);
  const Camera camera = sceneCamera(desc, backend.bounds());
  std::printf("tracing %dx%d\n", camera.width, camera.height);
  std::fflush(stdout);
  const RenderResult result = renderAll(backend, camera, backend.integrator());

  const fs::path out(a.out);
  writeRenderPasses(result, out.string(), false,
                    "cuberelief trace-scene (" + backend.name() + ", " + device.describe() + ")");
  writeRgb8Image(shadeScene(result, backend), (out / "shaded.png").string());
  json stats = {{"backend", backend.name()},
                {"embree", device.describe()},
                {"scene", sceneJson(backend)},
                {"camera", cameraToJson(camera)},
                {"kinds", passStatsJson(result)}};
  writeFileAtomic((out / "stats.json").string(), stats.dump(2) + "\n");
  std::printf("%s", passTable(result).c_str());
  std::printf(
      "wrote %s/{camera.json, primary.exr, reflected.exr, refracted.exr, shaded.png, stats.json}\n",
      a.out.c_str());
}

std::string pct(const json& v) {
  if (v.is_null()) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f%%", 100.0 * v.get<double>());
  return b;
}

// The report's "model" block (make_report.py reads one model): the scene's models together.
json modelsJson(const SceneBackend& relief, const std::string& scene_path) {
  int grid = 0, texture = 0, layers = 1;
  uint64_t cells = 0, faces = 0, bytes = 0, single = 0;
  for (const Representation* rep : relief.models()) {
    const uint64_t table = uint64_t(rep->cells.size()) * kCcrCellRecordBytes;
    grid = std::max(grid, rep->grid_n);
    texture = std::max(texture, rep->texture_size);
    layers = std::max(layers, rep->options.max_layers);
    cells += rep->cells.size();
    faces += rep->layer_count;
    bytes += uint64_t(rep->mapBytes()) + table;
    single += uint64_t(rep->singleLayerMapBytes()) + table;
  }
  return {{"path", scene_path},  {"models", relief.modelFiles()},
          {"grid_n", grid},      {"texture_size", texture},
          {"g_cells", cells},    {"domain_faces", faces},
          {"bytes", bytes},      {"single_layer_bytes", single},
          {"max_layers", layers}};
}

float firstGlassIor(const SceneDesc& d) {
  for (const SceneObject& o : d.objects)
    if (o.material.type == MaterialType::Glass) return o.material.ior;
  return 1.5f;
}

void runCompareScene(const SceneArgs& a) {
  requireImageModule();
  const SceneDesc desc = loadScene(a);
  ensureDirectory(a.out);
  EmbreeDevice device(a.embree_config);
  std::printf("building the reference (every object's mesh)\n");
  std::fflush(stdout);
  SceneBackend reference(device, desc, SceneMode::Mesh);
  printScene(reference);
  std::printf("building the candidate (every object's relief model)\n");
  std::fflush(stdout);
  SceneBackend relief(device, desc, SceneMode::Relief);
  printScene(relief);

  // One camera for both, from the reference's bounds (the models' source bounds are the same
  // meshes' bounds, but the cameras must not differ by a rounding).
  const Camera camera = sceneCamera(desc, reference.bounds());
  const double diagonal = reference.bounds().diagonal();
  std::printf("tracing %dx%d, reference\n", camera.width, camera.height);
  std::fflush(stdout);
  const RenderResult ref = renderAll(reference, camera, reference.integrator());
  std::printf("tracing %dx%d, relief\n", camera.width, camera.height);
  std::fflush(stdout);
  const RenderResult rel = renderAll(relief, camera, relief.integrator());
  RayPass sameReflected, sameRefracted;
  sameReflected.rays = ref.pass(RayKind::Reflected).rays;
  tracePass(relief, sameReflected, BatchHints{});
  sameRefracted.rays = ref.pass(RayKind::RefractedInside).rays;
  tracePass(relief, sameRefracted, BatchHints{});

  const RayPass* pairs[kCompareKindCount][2] = {
      {&ref.pass(RayKind::Primary), &rel.pass(RayKind::Primary)},
      {&ref.pass(RayKind::Reflected), &rel.pass(RayKind::Reflected)},
      {&ref.pass(RayKind::RefractedInside), &rel.pass(RayKind::RefractedInside)},
      {&ref.pass(RayKind::Reflected), &sameReflected},
      {&ref.pass(RayKind::RefractedInside), &sameRefracted}};
  const std::string name =
      desc.camera && a.view < 0 ? "camera" : "view_" + std::to_string(desc.view);
  const fs::path out(a.out);
  const fs::path dir = out / name;
  ensureDirectory(dir.string());
  json v = {{"name", name}, {"dir", name}, {"camera", cameraToJson(camera)}};
  v["view"] = name == "camera" ? json("camera") : json(desc.view);
  json errorImages = json::object();
  json summary = json::object();
  json byObject = json::object();
  Rgb8Image primaryHeatmap;
  for (int k = 0; k < kCompareKindCount; ++k) {
    std::vector<SlotOutcome> outcome;
    std::vector<float> error;
    KindComparison c = compareKind(*pairs[k][0], *pairs[k][1], diagonal, &outcome, &error);
    // Disagreements by the object, so the report shows which model they come from: the slots where
    // either side hit, put with the object the reference hit (else the relief's); bad as in
    // compare.h (one side alone, or the position above kBadPositionError).
    std::map<std::string, ClassCounts> objects;
    for (size_t i = 0; i < outcome.size(); ++i) {
      const Hit& hr = pairs[k][0]->hits[i];
      const Hit& hc = pairs[k][1]->hits[i];
      if (outcome[i] == SlotOutcome::NoRay || outcome[i] == SlotOutcome::BothMiss) continue;
      const uint32_t o = hr.hit ? hr.object : hc.object;
      const std::string label = o < desc.objects.size() ? desc.objects[o].name : "ground";
      ClassCounts& cc = objects[label];
      ++cc.hits;
      if (outcome[i] != SlotOutcome::BothHit || !(error[i] <= kBadPositionError)) ++cc.bad;
    }
    c.by_cell_class = objects;
    const char* kind = compareKindName(CompareKind(k));
    json block = c.toJson();
    v[kind] = block;
    summary[kind] = block;
    const Rgb8Image heat = errorHeatmap(outcome, error, camera.width, camera.height);
    const std::string file = std::string("error_") + kind + ".png";
    writeRgb8Image(heat, (dir / file).string());
    errorImages[kind] = name + "/" + file;
    if (k == 0) primaryHeatmap = heat;
  }
  const Rgb8Image refShaded = shadeScene(ref, reference), relShaded = shadeScene(rel, relief);
  const double p = psnr(refShaded, relShaded);
  v["shaded_psnr_db"] = std::isfinite(p) ? json(p) : json(nullptr);
  summary["shaded_psnr_db"] = v["shaded_psnr_db"];
  writeRenderPasses(ref, (dir / "reference").string(), false,
                    "cuberelief compare-scene (reference, " + reference.name() + ")");
  writeRenderPasses(rel, (dir / "relief").string(), false,
                    "cuberelief compare-scene (" + relief.name() + ")");
  v["images"] = writeShadedImages(dir, name, refShaded, relShaded, primaryHeatmap, errorImages);
  json kinds = json::array();
  for (int k = 0; k < kCompareKindCount; ++k) kinds.push_back(compareKindName(CompareKind(k)));
  // The layout of `compare`'s report.json (README "report.json"), so make_report.py reads it:
  // "mesh" is the scene (faces: the triangles the reference traced, the diagonal the objects'
  // world bounds'), "model" its models together; "by_cell_class" holds the objects.
  json report = {
      {"tool", "cuberelief compare-scene"},
      {"version", CUBERELIEF_VERSION},
      {"scene", sceneJson(relief)},
      {"mesh",
       {{"path", desc.path}, {"faces", reference.triangles()}, {"bbox_diagonal", diagonal}}},
      {"model", modelsJson(relief, desc.path)},
      {"relief_backend", relief.name()},
      {"reference_backend", reference.name()},
      {"embree", device.describe()},
      {"gl_renderer", "none (relief-embree)"},
      {"gl_version", "none"},
      {"size", {camera.width, camera.height}},
      {"ior", firstGlassIor(desc)},  // the glass objects' own are in "scene"
      {"heatmap", heatmapJson()},
      {"kinds", kinds},
      {"views", json::array({v})},
      {"summary", summary}};
  writeFileAtomic((out / "report.json").string(), report.dump(2) + "\n");

  std::printf("\n%-20s %9s %10s %9s %9s %9s %9s\n", "ray kind", "rays", "agreement", "rel-only",
              "ref-only", "pos p50", "pos p99");
  for (const auto& kind : kinds) {
    const json& b = summary[kind.get<std::string>()];
    std::printf("%-20s %9llu %10s %9llu %9llu %9s %9s\n", kind.get<std::string>().c_str(),
                b["rays"].get<unsigned long long>(), pct(b["hit_agreement"]).c_str(),
                b["relief_only"].get<unsigned long long>(),
                b["reference_only"].get<unsigned long long>(),
                pct(b["position_error"]["p50"]).c_str(), pct(b["position_error"]["p99"]).c_str());
  }
  std::printf(
      "(position errors as a fraction of the objects' world bounding-box diagonal %.4g; "
      "shaded PSNR %s dB)\n",
      diagonal, std::isfinite(p) ? std::to_string(p).c_str() : "inf");
  std::printf("wrote %s/report.json\n", a.out.c_str());
  if (!a.no_html && writeHtmlReport({a.out}, a.out))
    std::printf("report: %s\n", (fs::absolute(out) / "index.html").string().c_str());
}

void addSceneOptions(CLI::App& sub, SceneArgs& a) {
  sub.add_option("scene", a.scene, "Scene file (JSON; README \"Scenes\")")->required();
  sub.add_option("-o,--output", a.out, "Output folder")->required();
  sub.add_option("--size", a.size, "Image size WxH, instead of the scene file's");
  sub.add_option("--view", a.view,
                 "Standard view 0..13 framing the objects, instead of the scene file's camera")
      ->check(CLI::Range(0, kStandardViewCount - 1));
  sub.add_option(
      "--embree-config", a.embree_config,
      "Embree device configuration, e.g. isa=avx2 to pin the ISA for reproducible images");
}

}  // namespace

void registerTraceScene(CLI::App& app) {
  auto args = std::make_shared<SceneArgs>();
  CLI::App* sub = app.add_subcommand(
      "trace-scene",
      "Render a scene of meshes and relief models (instances with transforms and materials, a "
      "ground plane) through one Embree scene: the outputs of trace-ref");
  addSceneOptions(*sub, *args);
  sub->add_option("--as", args->as,
                  "Trace the objects as: auto (the model where an object has one, else its mesh), "
                  "mesh (every object's mesh), relief (every object's model)")
      ->default_val("auto")
      ->check(CLI::IsMember({"auto", "mesh", "relief"}));
  sub->callback([args] { runTraceScene(*args); });
}

void registerCompareScene(CLI::App& app) {
  auto args = std::make_shared<SceneArgs>();
  CLI::App* sub = app.add_subcommand(
      "compare-scene",
      "Trace a scene with every object's mesh (reference) and with every object's relief model, "
      "and compare them ray by ray: report.json, heatmaps and index.html as compare writes");
  addSceneOptions(*sub, *args);
  sub->add_flag("--no-html", args->no_html, "Write report.json and images, not index.html");
  sub->callback([args] { runCompareScene(*args); });
}

}  // namespace cr::cmd
