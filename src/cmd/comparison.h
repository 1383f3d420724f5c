// SPDX-License-Identifier: MIT
// The comparison run behind `compare`, `sweep` and `gate`: one mesh traced by Embree, one or more
// representations of it traced by the relief backend on the same cameras, compared ray by ray
// (src/cuberelief/eval/compare.h). The report.json layout is documented in README ("report.json").
#pragma once
#include <array>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/eval/compare.h>
#include <cuberelief/gl/gl_context.h>
#include <cuberelief/gpu/mesh_raster.h>
#include <cuberelief/gpu/relief_gpu.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/reference/embree_backend.h>
#include <cuberelief/render/aov.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/render/integrator.h>
#include <cuberelief/representation/representation.h>
#include <cuberelief/search/relief_cpu.h>
#include "relief_options.h"

namespace CLI {
class App;
}

namespace cr::cmd {

struct CompareSettings {
  std::vector<int> views;   // standard views (ignored when camera_file is set)
  std::string camera_file;  // one JSON camera instead of the views
  int width = 512, height = 512;
  float ior = 1.5f;
  ReliefSearchOptions search;
  bool relief_on_cpu = false;  // the CPU oracle instead of the GPU backend (no GL needed)
  PrimaryPath primary = kDefaultPrimaryPath;
  bool mesh =
      false;  // --mode mesh: primary rays by the mesh raster (gpu/cuberelief/gpu/mesh_raster.h)
  int mesh_lod = 0;          // its level of the distance maps
  bool write_images = true;  // EXRs, shaded images, heatmaps per view (needs an output folder)
  bool quiet = false;        // no per-view lines on stdout
};

// The relief options (relief_options.h) applied to settings and GL options; throws
// cr::Error(Usage) on a bad value.
void applyReliefCliOptions(const ReliefCliOptions& o, CompareSettings& s, GlOptions& gl);

// "16,32,64" -> ints >= 1; `what` names the option in errors.
std::vector<int> parseIntList(const std::string& s, const std::string& what);

class Comparison {
 public:
  // Loads the mesh and builds its Embree scene; creates the GL context unless `need_gl` is false.
  Comparison(const std::string& mesh_path, const GlOptions& gl, bool need_gl);
  ~Comparison();

  const Mesh& mesh() const { return mesh_; }
  const std::string& meshPath() const { return mesh_path_; }
  double diagonal() const { return diagonal_; }
  EmbreeDevice& device() { return device_; }
  GlContext* gl() { return gl_ ? gl_.get() : nullptr; }
  std::string glRenderer() const;
  std::string glVersion() const;

  // Throws cr::Error(BadInput) unless `rep` was built from this mesh file (by its hash).
  void checkModelSource(const Representation& rep, const std::string& model_path) const;

  // Compares `rep` with the reference under `s`; writes images into out_dir (unless empty or
  // s.write_images is false). Returns the report (README "report.json"). With
  // `cache_reference`, the reference renders are kept for the next run with the same cameras.
  nlohmann::json run(const Representation& rep, const std::string& model_path,
                     const CompareSettings& s, const std::string& out_dir, bool cache_reference);

  // The cameras the settings name.
  std::vector<std::pair<std::string, Camera>> cameras(const CompareSettings& s) const;

 private:
  // Embree's render of the view: from the cache when a run kept it, else rendered into `local`
  // (and kept, with `cache_reference`).
  const RenderResult& referenceRender(const std::string& name, const Camera& camera,
                                      const IntegratorOptions& integ, bool cache_reference,
                                      RenderResult& local);

  std::string mesh_path_;
  Mesh mesh_;
  double diagonal_ = 0.0;
  EmbreeDevice device_;
  std::unique_ptr<EmbreeBackend> reference_;
  std::unique_ptr<GlContext> gl_;
  std::map<std::string, RenderResult> reference_cache_;
};

// The "mesh" and "model" blocks of report.json.
nlohmann::json meshJson(const Comparison& c);
nlohmann::json modelJson(const Representation& rep, const std::string& model_path);

// The relief side's trace of the reference's own reflected and refracted rays: the *_same_rays
// kinds, which measure the search alone on the same rays.
struct SameRayPasses {
  RayPass reflected, refracted;
};
SameRayPasses traceSameRays(RayBackend& relief, const RenderResult& reference);

// The (reference, relief) passes of each compare kind, in CompareKind order.
using KindPasses = std::array<std::array<const RayPass*, 2>, kCompareKindCount>;
KindPasses kindPasses(const RenderResult& reference, const RenderResult& relief,
                      const SameRayPasses& same);

// Writes a kind's error heatmap to dir/error_KIND.png and enters it in errorImages as
// name/error_KIND.png (the view's folder); returns it.
Rgb8Image writeErrorHeatmap(const std::vector<SlotOutcome>& outcome,
                            const std::vector<float>& error, const Camera& camera,
                            const std::filesystem::path& dir, const std::string& name,
                            const char* kind, nlohmann::json& errorImages);

// report.json's "kinds": the compare kinds' names in order.
nlohmann::json compareKindsJson();

// The shaded images of a comparison's view `name` under dir: reference/shaded.png,
// relief/shaded.png and side_by_side.png (both and the primary heatmap); returns the view's
// "images" entry of report.json, with `errorImages` (the heatmaps) under "error".
nlohmann::json writeShadedImages(const std::filesystem::path& dir, const std::string& name,
                                 const Rgb8Image& refShaded, const Rgb8Image& relShaded,
                                 const Rgb8Image& primaryHeatmap,
                                 const nlohmann::json& errorImages);

// Writes OUTDIR/index.html from OUTDIR's report.json or sweep.json with scripts/make_report.py
// (found next to the installed binary, or in the source tree); returns false, with a message on
// stderr saying how to run it, when Python or matplotlib is missing.
bool writeHtmlReport(const std::vector<std::string>& dirs, const std::string& out_dir);

}  // namespace cr::cmd
