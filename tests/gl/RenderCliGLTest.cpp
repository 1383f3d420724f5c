// SPDX-License-Identifier: MIT
// `cuberelief render` end to end on a small model: the files trace-ref writes (with the samples
// channel), GL_RENDERER and GL_VERSION in stats.json, the same hits from the GPU and the CPU
// oracle, and exit code 4 (NoGL) with a message when there is no GL.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/render/aov.h>
#include <cuberelief/util/error.h>
#include "test_util.h"

namespace cr {
namespace {

using test::runCommand;
using test::shellQuote;
using test::TempDir;

std::string cli() { return shellQuote(CUBERELIEF_CLI); }

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// A sphere at N = 2 with 16 x 16 maps, 8 G cells: built once for all the tests here (each run of
// the binary costs a second of start-up on a busy two-core machine).
std::string buildModel() {
  static TempDir dir;
  static const std::string model = [] {
    saveMesh(makeIcosphere(4, 1.0f), dir.file("sphere.off"));
    const test::CommandResult r =
        runCommand(cli() + " build " + shellQuote(dir.file("sphere.off")) + " -o " +
                       shellQuote(dir.file("sphere.ccr")) + " --grid 2 --tex 16",
                   dir);
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    return dir.file("sphere.ccr");
  }();
  return model;
}

// GPU and CPU run the same search but not the same float arithmetic (GLSL's divisions and fused
// multiply-adds), so a bisection may end one final interval apart: step / 2^8 of a cell.
constexpr float kBisectionIntervals = 2.0f;
constexpr float kCellSize = 2.004f / 2.0f;  // the sphere's padded cube over N = 2

std::string renderCommand(const std::string& model, const std::string& out,
                          const std::string& extra) {
  return cli() + " render " + shellQuote(model) + " -o " + shellQuote(out) + " --size 40x30 " +
         extra;
}

TEST(RenderCliGLTest, WritesTraceRefsFilesWithSamples) {
  TempDir dir;
  const std::string model = buildModel();
  for (const std::string primary : {"compute", "fragment"}) {
    const std::string out = dir.file("gpu-" + primary);
    const test::CommandResult r =
        runCommand(renderCommand(model, out, "--view 6 --gl-debug --primary " + primary), dir);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_TRUE(contains(r.out, "GL: ")) << r.out;
    EXPECT_TRUE(contains(r.out, "primary")) << r.out;
    EXPECT_FALSE(contains(r.err, "GL reported")) << r.err;
    for (const char* f : {"camera.json", "primary.exr", "reflected.exr", "refracted.exr",
                          "shaded.png", "stats.json"})
      EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(out) / f)) << primary << ": " << f;
    const nlohmann::json stats =
        nlohmann::json::parse(test::readFile((std::filesystem::path(out) / "stats.json").string()));
    EXPECT_EQ(stats["backend"], "relief-gpu");
    EXPECT_EQ(stats["primary_path"], primary);
    EXPECT_FALSE(stats["gl_renderer"].get<std::string>().empty());
    EXPECT_FALSE(stats["gl_version"].get<std::string>().empty());
    EXPECT_GT(stats["gpu_bytes"].get<double>(), 0.0);
    EXPECT_EQ(stats["kinds"]["primary"]["path"], primary);
    EXPECT_GT(stats["kinds"]["primary"]["samples_per_ray"].get<double>(), 0.0);
  }
  // The CPU oracle traces the same search: the same primary hits as the compute path.
  const std::string cpuOut = dir.file("cpu");
  const test::CommandResult r =
      runCommand(renderCommand(model, cpuOut, "--view 6 --backend cpu"), dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  int w = 0, h = 0;
  const RayPass gpu = readRayPassExr(dir.file("gpu-compute/primary.exr"), w, h);
  const RayPass cpu = readRayPassExr(cpuOut + "/primary.exr", w, h);
  ASSERT_EQ(w * h, 40 * 30);
  size_t hits = 0;
  for (size_t i = 0; i < gpu.hits.size(); ++i) {
    ASSERT_EQ(gpu.hits[i].hit, cpu.hits[i].hit) << "pixel " << i;
    hits += gpu.hits[i].hit;
    if (gpu.hits[i].hit) {
      EXPECT_NEAR(gpu.hits[i].t, cpu.hits[i].t, kBisectionIntervals * kCellSize / 16.0f / 256.0f)
          << "pixel " << i;
    }
  }
  EXPECT_GT(hits, 100u);
}

TEST(RenderCliGLTest, NoGlIsExitCode4AndSaysWhatToDo) {
  TempDir dir;
  const std::string model = buildModel();
  const test::CommandResult r = runCommand(
      "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent " + renderCommand(model, dir.file("out"), ""),
      dir);
  EXPECT_EQ(r.exit_code, int(ExitCode::NoGL)) << r.out << r.err;
  EXPECT_TRUE(contains(r.err, "No OpenGL")) << r.err;
  EXPECT_TRUE(contains(r.err, "--backend cpu")) << r.err;
}

TEST(RenderCliGLTest, BadArgumentsAreUsageOrInputErrors) {
  TempDir dir;
  test::CommandResult r =
      runCommand(renderCommand(dir.file("missing.ccr"), dir.file("out"), ""), dir);
  EXPECT_EQ(r.exit_code, int(ExitCode::BadInput)) << r.out << r.err;
  EXPECT_TRUE(contains(r.err, "missing.ccr")) << r.err;
  const std::string model = buildModel();
  for (const std::string bad :
       {"--backend vulkan", "--primary raster", "--gl-device gpu0", "--linear-steps 0"}) {
    r = runCommand(renderCommand(model, dir.file("out"), bad), dir);
    EXPECT_EQ(r.exit_code, int(ExitCode::Usage)) << bad << ": " << r.out << r.err;
  }
}

TEST(RenderCliGLTest, AStandardViewFramesTheSourceBoundsAsTraceRefDoes) {
  // An elongated box: its grid's cube, and the G cells' boxes, reach far past its bounds in y and
  // z, so framing anything but the mesh's own bounds gives another camera.
  TempDir dir;
  saveMesh(makeBox(glm::vec3(-1.0f, -0.2f, -0.1f), glm::vec3(1.0f, 0.2f, 0.1f), 4),
           dir.file("bar.off"));
  const std::string mesh = shellQuote(dir.file("bar.off"));
  const std::string model = shellQuote(dir.file("bar.ccr"));
  test::CommandResult r =
      runCommand(cli() + " build " + mesh + " -o " + model + " --grid 2 --tex 16", dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  auto camera = [&](const std::string& out) {
    return nlohmann::json::parse(
        test::readFile((std::filesystem::path(dir.file(out)) / "camera.json").string()));
  };
  for (int view : {3, 11}) {
    const std::string v = " --view " + std::to_string(view) + " --size 16x12";
    r = runCommand(cli() + " trace-ref " + mesh + " -o " + shellQuote(dir.file("ref")) + v, dir);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    r = runCommand(cli() + " render " + model + " -o " + shellQuote(dir.file("relief")) + v, dir);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_EQ(camera("ref"), camera("relief")) << "view " << view;
  }
}

}  // namespace
}  // namespace cr
