// SPDX-License-Identifier: MIT
// `cuberelief compare` and `cuberelief gate` end to end: the documented report.json keys and
// OUTDIR layout, agreement on a sphere, refusal of a model built from another mesh, and the gate
// passing, failing with every failing metric named, and failing on a degraded build of the real
// default models (results/gate.json).
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/util/error.h>
#include "test_util.h"

namespace cr {
namespace {

using test::runCommand;
using test::shellQuote;
using test::TempDir;
namespace fs = std::filesystem;

std::string cli() { return shellQuote(CUBERELIEF_CLI); }

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// A sphere and a torus as mesh files, written once for all the tests here.
const TempDir& meshes() {
  static TempDir dir;
  static const bool written = [] {
    saveMesh(makeIcosphere(4, 1.0f), dir.file("sphere.off"));
    saveMesh(makeTorus(1.0f, 0.4f, 48, 24), dir.file("torus.off"));
    return true;
  }();
  (void)written;
  return dir;
}

constexpr const char* kSmall = " --views 0,6 --size 32x32 --grid 2 --tex 16 --no-html";

TEST(CompareCliGLTest, WritesTheDocumentedReportAndLayout) {
  TempDir dir;
  const std::string out = dir.file("cmp");
  const test::CommandResult r =
      runCommand(cli() + " compare " + shellQuote(meshes().file("sphere.off")) + " -o " +
                     shellQuote(out) + kSmall,
                 dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const nlohmann::json j =
      nlohmann::json::parse(test::readFile((fs::path(out) / "report.json").string()));
  for (const char* key : {"mesh", "model", "gl_renderer", "views", "summary", "heatmap"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["mesh"]["faces"].get<int>(), int(makeIcosphere(4, 1.0f).faceCount()));
  EXPECT_GT(j["mesh"]["bbox_diagonal"].get<double>(), 3.4);  // 2 sqrt(3) for the unit sphere
  EXPECT_EQ(j["mesh"]["boundary_edges"].get<int>(), 0);
  EXPECT_EQ(j["mesh"]["inconsistent_edges"].get<int>(), 0);
  for (const char* key : {"grid_n", "texture_size", "g_cells", "domain_faces", "bytes"})
    EXPECT_TRUE(j["model"].contains(key)) << key;
  EXPECT_EQ(j["model"]["grid_n"], 2);
  // The model's bytes against the mesh it replaces: the mesh part is the mesh block's geometry.
  const nlohmann::json& bytes = j["model"]["model_bytes"];
  EXPECT_EQ(bytes["mesh"], j["mesh"]["geometry_bytes"]);
  EXPECT_EQ(bytes["total"].get<uint64_t>(), bytes["maps"].get<uint64_t>() +
                                                bytes["tables"].get<uint64_t>() +
                                                bytes["skip"].get<uint64_t>());
  EXPECT_GE(bytes["maps"].get<uint64_t>(), j["model"]["distance_bytes"].get<uint64_t>());
  EXPECT_FALSE(j["gl_renderer"].get<std::string>().empty());
  ASSERT_EQ(j["views"].size(), 2u);
  for (const char* kind :
       {"primary", "reflected", "refracted", "reflected_same_rays", "refracted_same_rays"}) {
    const nlohmann::json& b = j["summary"][kind];
    for (const char* key : {"rays", "hit_agreement", "relief_only", "reference_only",
                            "position_error", "normal_error_deg", "relief_rays_per_second",
                            "reference_rays_per_second", "samples_per_ray"})
      EXPECT_TRUE(b.contains(key)) << kind << "." << key;
    for (const char* p : {"p50", "p90", "p99", "max", "mean"})
      EXPECT_TRUE(b["position_error"].contains(p)) << kind << " " << p;
    EXPECT_GT(b["rays"].get<int>(), 0) << kind;
    EXPECT_TRUE(fs::exists(fs::path(out) / "view_06" / (std::string("error_") + kind + ".png")))
        << kind;
  }
  // A sphere has no overlap and no thin parts: the relief search must find it where Embree does
  // on all but the silhouette's few pixels (32 x 32 x 2 rays; 1% is 20 rays).
  EXPECT_GE(j["summary"]["primary"]["hit_agreement"].get<double>(), 0.99);
  EXPECT_LT(j["summary"]["primary"]["position_error"]["p90"].get<double>(), 1e-3);
  EXPECT_GE(j["summary"]["refracted_same_rays"]["hit_agreement"].get<double>(), 0.99);
  for (const char* f : {"reference/primary.exr", "relief/primary.exr", "reference/shaded.png",
                        "relief/shaded.png", "side_by_side.png", "reference/camera.json"})
    EXPECT_TRUE(fs::exists(fs::path(out) / "view_00" / f)) << f;
}

TEST(CompareCliGLTest, RefusesAModelBuiltFromAnotherMesh) {
  TempDir dir;
  const std::string model = dir.file("torus.ccr");
  test::CommandResult r = runCommand(cli() + " build " + shellQuote(meshes().file("torus.off")) +
                                         " -o " + shellQuote(model) + " --grid 2 --tex 16",
                                     dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  r = runCommand(cli() + " compare " + shellQuote(meshes().file("sphere.off")) + " -o " +
                     shellQuote(dir.file("cmp")) + " --model " + shellQuote(model) + kSmall,
                 dir);
  EXPECT_EQ(r.exit_code, int(ExitCode::BadInput)) << r.out << r.err;
  EXPECT_TRUE(contains(r.err, "torus.ccr")) << r.err;
  EXPECT_TRUE(contains(r.err, "another mesh")) << r.err;
  EXPECT_FALSE(fs::exists(fs::path(dir.file("cmp")) / "report.json"));
}

// An open mesh breaks the solid the representation models (src/DESIGN.md 3.4): compare
// still runs, warns with the number of boundary edges, records it in the report, so the errors
// that follow are read with it, and builds the model two-sided (`--surface auto`); `--surface
// solid` is still there to measure against, and the GPU sampler, which has no two-sided rule,
// refuses `--surface two-sided`.
TEST(CompareCliGLTest, AnOpenMeshIsComparedWithAWarningAndItsBoundaryEdgesInTheReport) {
  TempDir dir;
  Mesh open = makeIcosphere(4, 1.0f);
  std::vector<glm::uvec3> kept;
  for (const glm::uvec3& t : open.triangles)
    if (open.positions[t.x].z + open.positions[t.y].z + open.positions[t.z].z < 2.4f)
      kept.push_back(t);  // a cap of the sphere above z = 0.8 removed
  ASSERT_LT(kept.size(), open.triangles.size());
  open.triangles = kept;
  saveMesh(open, dir.file("open.off"));
  const std::string out = dir.file("cmp");
  const test::CommandResult r = runCommand(
      cli() + " compare " + shellQuote(dir.file("open.off")) + " -o " + shellQuote(out) + kSmall,
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(contains(r.out + r.err, "boundary edges")) << r.out << r.err;
  const nlohmann::json j =
      nlohmann::json::parse(test::readFile((fs::path(out) / "report.json").string()));
  EXPECT_GT(j["mesh"]["boundary_edges"].get<int>(), 0);
  EXPECT_EQ(j["model"]["surface"], "two-sided");
  const test::CommandResult solid =
      runCommand(cli() + " compare " + shellQuote(dir.file("open.off")) + " -o " +
                     shellQuote(dir.file("cmp_solid")) + " --surface solid" + kSmall,
                 dir);
  ASSERT_EQ(solid.exit_code, 0) << solid.out << solid.err;
  const nlohmann::json js = nlohmann::json::parse(
      test::readFile((fs::path(dir.file("cmp_solid")) / "report.json").string()));
  EXPECT_EQ(js["model"]["surface"], "solid");
  const test::CommandResult gpu =
      runCommand(cli() + " build " + shellQuote(dir.file("open.off")) + " -o " +
                     shellQuote(dir.file("open.ccr")) + " --sampler gpu --surface two-sided",
                 dir);
  EXPECT_EQ(gpu.exit_code, 2) << gpu.out << gpu.err;
  EXPECT_TRUE(contains(gpu.err, "no two-sided rule")) << gpu.err;
  EXPECT_FALSE(fs::exists(dir.file("open.ccr")));
}

std::string writeGate(const TempDir& dir, const std::string& name, const nlohmann::json& t) {
  const nlohmann::json gate = {{"views", "0,6"},
                               {"size", "32x32"},
                               {"models",
                                {{{"name", "sphere"},
                                  {"mesh", meshes().file("sphere.off")},
                                  {"grid", "2"},
                                  {"tex", 16},
                                  {"thresholds", t}}}}};
  std::ofstream(dir.file(name)) << gate.dump(2);
  return dir.file(name);
}

TEST(CompareCliGLTest, GatePassesWithinItsThresholdsAndNamesEveryFailure) {
  TempDir dir;
  const std::string pass = writeGate(
      dir, "pass.json", {{"primary", {{"min_hit_agreement", 0.95}, {"max_position_p99", 0.05}}}});
  test::CommandResult r = runCommand(cli() + " gate " + shellQuote(pass), dir);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(contains(r.out, "gate passed")) << r.out;

  // Impossible thresholds: every one of them must be named with its value.
  const std::string fail =
      writeGate(dir, "fail.json",
                {{"primary", {{"min_hit_agreement", 1.5}, {"max_samples_per_ray", 0.5}}},
                 {"reflected_same_rays", {{"max_normal_p90_deg", -1.0}}}});
  r = runCommand(cli() + " gate " + shellQuote(fail), dir);
  EXPECT_EQ(r.exit_code, int(ExitCode::GateFailed)) << r.out << r.err;
  EXPECT_TRUE(contains(r.err, "3 of 3 gate checks failed")) << r.err;
  for (const char* m : {"primary min_hit_agreement", "primary max_samples_per_ray",
                        "reflected_same_rays max_normal_p90_deg"})
    EXPECT_TRUE(contains(r.err, m)) << m << "\n" << r.err;

  const std::string bad = writeGate(dir, "bad.json", {{"primary", {{"min_agreement", 0.9}}}});
  r = runCommand(cli() + " gate " + shellQuote(bad), dir);
  EXPECT_EQ(r.exit_code, int(ExitCode::BadInput)) << r.out << r.err;
  EXPECT_TRUE(contains(r.err, "min_agreement")) << r.err;
}

// `cuberelief gate results/gate.json OPTIONS`, the project's own gate on the fetched meshes.
test::CommandResult runProjectGate(const std::string& options) {
  const std::string gate = std::string(CUBERELIEF_SOURCE_DIR) + "/results/gate.json";
  EXPECT_TRUE(fs::exists(std::string(CUBERELIEF_SOURCE_DIR) + "/data/meshes/bunny00.off"))
      << "run scripts/fetch-data.sh first";
  TempDir dir;
  return runCommand(cli() + " gate " + shellQuote(gate) + " " + options, dir);
}

// The real gate file on a deliberately degraded build (the coarsest maps, T = 8, on a 2^3 grid)
// must fail, naming the failing metrics: a gate that cannot fail would guard nothing.
TEST(CompareCliGLTest, TheProjectGateFailsOnADegradedBuild) {
  const test::CommandResult r = runProjectGate("--tex 8 --grid 2");
  EXPECT_EQ(r.exit_code, int(ExitCode::GateFailed)) << r.out << r.err;
  EXPECT_TRUE(contains(r.err, "gate checks failed")) << r.err;
  EXPECT_TRUE(contains(r.err, "primary min_hit_agreement")) << r.err;
  EXPECT_TRUE(contains(r.err, "max_position_p99")) << r.err;
}

// A mild degradation fails too: maps of 56^2 texels instead of 64^2. Measured (llvmpipe,
// 2026-12-24, 16-bit normals): 7 of 66 checks fail, among them bunny00's reflected p99 (0.00050
// against 0.00039, 29% over), hand's reflected p99 (0.0063 against 0.0051, 24% over), and the bytes
// of armadillo (160 MB against 54 MB: at T = 56 the error budget takes N = 32) and
// refined_elephant; the others by 1% to 3%, or by one ray (bunny00's primary agreement). The test
// asserts those that fail by a wide margin, not the count, which one ray changes.
TEST(CompareCliGLTest, TheProjectGateFailsOnAMildDegradation) {
  const test::CommandResult r = runProjectGate("--tex 56");
  EXPECT_EQ(r.exit_code, int(ExitCode::GateFailed)) << r.out << r.err;
  EXPECT_TRUE(contains(r.err, "of 66 gate checks failed")) << r.err;
  for (const char* check :
       {"bunny00 reflected_same_rays max_position_p99", "hand reflected_same_rays max_position_p99",
        "armadillo model max_bytes_total"})
    EXPECT_TRUE(contains(r.err, std::string(check) + ":")) << check << "\n" << r.err;
}

// The gate guards the search's speed too: the linear search (the one the skip search replaced)
// finds the same surface, so it passes the accuracy checks (all but bunny00's reflected p99, 27%
// over: its refinement ends elsewhere on a few rays), and fails every samples-per-ray one, of
// every model and ray kind (the models' bytes are the same: they count the skip search's tables).
TEST(CompareCliGLTest, TheProjectGateFailsOnTheLinearSearchsSamplesAlone) {
  const test::CommandResult r = runProjectGate("--search linear");
  EXPECT_EQ(r.exit_code, int(ExitCode::GateFailed)) << r.out << r.err;
  EXPECT_TRUE(contains(r.err, "19 of 66 gate checks failed")) << r.err;
  for (const char* model : {"bunny00", "armadillo", "refined_elephant", "hand", "bones", "holes"})
    for (const char* kind : {"primary", "reflected_same_rays", "refracted_same_rays"})
      EXPECT_TRUE(contains(r.err, std::string(model) + " " + kind + " max_samples_per_ray"))
          << model << " " << kind << "\n"
          << r.err;
}

}  // namespace
}  // namespace cr
