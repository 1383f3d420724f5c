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
#include "cli_util.h"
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
  writeJsonFile(out / "stats.json", stats);
  std::printf("%s", passTable(result).c_str());
  printWroteRenderOutputs(a.out);
}

// The report's "model" block (make_report.py reads one model): the scene's models together.
json modelsJson(const SceneBackend& relief, const std::string& scene_path) {
  int grid = 0, texture = 0, layers = 1;
  uint64_t cells = 0, faces = 0, bytes = 0, single = 0;
  ModelBytes model;
  for (const Representation* rep : relief.models()) {
    model += modelBytes(*rep);
    const uint64_t table = uint64_t(rep->cells.size()) * kCcrCellRecordBytes;
    grid = std::max(grid, rep->grid_n);
    texture = std::max(texture, rep->texture_size);
    layers = std::max(layers, rep->options.max_layers);
    cells += rep->cells.size();
    faces += rep->layer_count;
    bytes += uint64_t(rep->mapBytes()) + table;
    single += uint64_t(rep->singleLayerMapBytes()) + table;
  }
  return {{"path", scene_path},   {"models", relief.modelFiles()},
          {"grid_n", grid},       {"texture_size", texture},
          {"g_cells", cells},     {"domain_faces", faces},
          {"bytes", bytes},       {"single_layer_bytes", single},
          {"max_layers", layers}, {"model_bytes", modelBytesJson(model)}};
}

float firstGlassIor(const SceneDesc& d) {
  for (const SceneObject& o : d.objects)
    if (o.material.type == MaterialType::Glass) return o.material.ior;
  return 1.5f;
}

RenderResult traceScene(SceneBackend& backend, const Camera& camera, const char* which) {
  std::printf("tracing %dx%d, %s\n", camera.width, camera.height, which);
  std::fflush(stdout);
  return renderAll(backend, camera, backend.integrator());
}

// Disagreements by the object, so the report shows which model they come from: the slots where
// either side hit, put with the object the reference hit (else the relief's); bad as in
// compare.h (one side alone, or the position above kBadPositionError).
std::map<std::string, ClassCounts> countsByObject(const std::vector<SlotOutcome>& outcome,
                                                  const std::vector<float>& error,
                                                  const RayPass& reference, const RayPass& relief,
                                                  const SceneDesc& desc) {
  std::map<std::string, ClassCounts> objects;
  for (size_t i = 0; i < outcome.size(); ++i) {
    const Hit& hr = reference.hits[i];
    const Hit& hc = relief.hits[i];
    if (outcome[i] == SlotOutcome::NoRay || outcome[i] == SlotOutcome::BothMiss) continue;
    const uint32_t o = hr.hit ? hr.object : hc.object;
    const std::string label = o < desc.objects.size() ? desc.objects[o].name : "ground";
    ClassCounts& cc = objects[label];
    ++cc.hits;
    if (outcome[i] != SlotOutcome::BothHit || !(error[i] <= kBadPositionError)) ++cc.bad;
  }
  return objects;
}

// The view's kinds compared into v and summary, with their heatmaps written under dir; returns
// the primary kind's heatmap.
Rgb8Image compareSceneKinds(const KindPasses& pairs, const SceneDesc& desc, double diagonal,
                            const Camera& camera, const fs::path& dir, const std::string& name,
                            json& v, json& summary, json& errorImages) {
  Rgb8Image primaryHeatmap;
  for (int k = 0; k < kCompareKindCount; ++k) {
    std::vector<SlotOutcome> outcome;
    std::vector<float> error;
    KindComparison c = compareKind(*pairs[k][0], *pairs[k][1], diagonal, &outcome, &error);
    c.by_cell_class = countsByObject(outcome, error, *pairs[k][0], *pairs[k][1], desc);
    const char* kind = compareKindName(CompareKind(k));
    json block = c.toJson();
    v[kind] = block;
    summary[kind] = block;
    const Rgb8Image heat = writeErrorHeatmap(outcome, error, camera, dir, name, kind, errorImages);
    if (k == 0) primaryHeatmap = heat;
  }
  return primaryHeatmap;
}

// The layout of `compare`'s report.json (README "report.json"), so make_report.py reads it:
// "mesh" is the scene (faces: the triangles the reference traced, the diagonal the objects'
// world bounds'), "model" its models together; "by_cell_class" holds the objects.
json sceneReportJson(const SceneDesc& desc, const SceneBackend& reference,
                     const SceneBackend& relief, const EmbreeDevice& device, double diagonal,
                     const Camera& camera, json view, json summary) {
  return {{"tool", "cuberelief compare-scene"},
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
          {"kinds", compareKindsJson()},
          {"views", json::array({std::move(view)})},
          {"summary", std::move(summary)}};
}

void printSceneSummary(const json& summary, double diagonal, double psnr) {
  std::printf("\n%-20s %9s %10s %9s %9s %9s %9s\n", "ray kind", "rays", "agreement", "rel-only",
              "ref-only", "pos p50", "pos p99");
  for (const auto& kind : compareKindsJson()) {
    const json& b = summary[kind.get<std::string>()];
    std::printf("%-20s %9llu %10s %9llu %9llu %9s %9s\n", kind.get<std::string>().c_str(),
                b["rays"].get<unsigned long long>(), percentOrDash(b["hit_agreement"]).c_str(),
                b["relief_only"].get<unsigned long long>(),
                b["reference_only"].get<unsigned long long>(),
                percentOrDash(b["position_error"]["p50"]).c_str(),
                percentOrDash(b["position_error"]["p99"]).c_str());
  }
  std::printf(
      "(position errors as a fraction of the objects' world bounding-box diagonal %.4g; "
      "shaded PSNR %s dB)\n",
      diagonal, std::isfinite(psnr) ? std::to_string(psnr).c_str() : "inf");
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
  const RenderResult ref = traceScene(reference, camera, "reference");
  const RenderResult rel = traceScene(relief, camera, "relief");
  const SameRayPasses same = traceSameRays(relief, ref);
  const KindPasses pairs = kindPasses(ref, rel, same);

  const std::string name =
      desc.camera && a.view < 0 ? "camera" : "view_" + std::to_string(desc.view);
  const fs::path out(a.out);
  const fs::path dir = out / name;
  ensureDirectory(dir.string());
  json v = {{"name", name}, {"dir", name}, {"camera", cameraToJson(camera)}};
  v["view"] = name == "camera" ? json("camera") : json(desc.view);
  json errorImages = json::object();
  json summary = json::object();
  const Rgb8Image primaryHeatmap =
      compareSceneKinds(pairs, desc, diagonal, camera, dir, name, v, summary, errorImages);
  const Rgb8Image refShaded = shadeScene(ref, reference), relShaded = shadeScene(rel, relief);
  const double p = psnr(refShaded, relShaded);
  v["shaded_psnr_db"] = std::isfinite(p) ? json(p) : json(nullptr);
  summary["shaded_psnr_db"] = v["shaded_psnr_db"];
  writeRenderPasses(ref, (dir / "reference").string(), false,
                    "cuberelief compare-scene (reference, " + reference.name() + ")");
  writeRenderPasses(rel, (dir / "relief").string(), false,
                    "cuberelief compare-scene (" + relief.name() + ")");
  v["images"] = writeShadedImages(dir, name, refShaded, relShaded, primaryHeatmap, errorImages);
  const json report =
      sceneReportJson(desc, reference, relief, device, diagonal, camera, v, summary);
  writeJsonFile(out / "report.json", report);
  printSceneSummary(summary, diagonal, p);
  finishReport(a.out, "report.json", a.no_html);
}

void addSceneOptions(CLI::App& sub, SceneArgs& a) {
  sub.add_option("scene", a.scene, "Scene file (JSON; README \"Scenes\")")->required();
  addOutputFolder(sub, a.out);
  sub.add_option("--size", a.size, "Image size WxH, instead of the scene file's");
  sub.add_option("--view", a.view,
                 "Standard view 0..13 framing the objects, instead of the scene file's camera")
      ->check(CLI::Range(0, kStandardViewCount - 1));
  addEmbreeConfigOption(sub, a.embree_config);
}

void describeTraceScene(CLI::App& sub, SceneArgs& args) {
  sub.description(
      "Render a scene of meshes and relief models (instances with transforms and materials, a "
      "ground plane) through one Embree scene: the outputs of trace-ref");
  addSceneOptions(sub, args);
  sub.add_option("--as", args.as,
                 "Trace the objects as: auto (the model where an object has one, else its mesh), "
                 "mesh (every object's mesh), relief (every object's model)")
      ->default_val("auto")
      ->check(CLI::IsMember({"auto", "mesh", "relief"}));
}

void describeCompareScene(CLI::App& sub, SceneArgs& args) {
  sub.description(
      "Trace a scene with every object's mesh (reference) and with every object's relief model, "
      "and compare them ray by ray: report.json, heatmaps and index.html as compare writes");
  addSceneOptions(sub, args);
  addNoHtmlFlag(sub, args.no_html);
}

}  // namespace

constinit const Command kTraceScene{"trace-scene",
                                    defineCommand<runTraceScene, describeTraceScene>};

constinit const Command kCompareScene{"compare-scene",
                                      defineCommand<runCompareScene, describeCompareScene>};

}  // namespace cr::cmd
