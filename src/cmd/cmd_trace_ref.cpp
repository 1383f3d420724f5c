// SPDX-License-Identifier: MIT
// cuberelief trace-ref: the Embree reference render of a mesh.
#include <cstdio>
#include <filesystem>
#include <memory>

#include <nlohmann/json.hpp>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/reference/embree_backend.h>
#include <cuberelief/render/aov.h>
#include <cuberelief/render/camera.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <cuberelief/util/image_io.h>
#include "cli_util.h"
#include "commands.h"
#include "render_options.h"

namespace cr::cmd {

namespace {

struct TraceRefArgs {
  std::string mesh;
  std::string out;
  RenderOptions render;
  std::string embree_config;
  std::string embree_call = "auto";
};

EmbreeCall parseEmbreeCall(const std::string& s) {
  if (s == "auto") return EmbreeCall::Auto;
  if (s == "single") return EmbreeCall::Single;
  if (s == "packet16") return EmbreeCall::Packet16;
  if (s == "stream") return EmbreeCall::Stream;
  throw Error(ExitCode::Usage,
              "--embree-call '" + s + "' must be auto, single, packet16 or stream");
}

void runTraceRef(const TraceRefArgs& a) {
  requireImageModule();  // its outputs include images
  Mesh mesh = loadMesh(a.mesh);
  std::printf("%s\n", formatLoadReport(mesh.report).c_str());
  const Camera camera = resolveCamera(a.render, mesh.bounds);
  ensureDirectory(a.out);

  EmbreeDevice device(a.embree_config);
  EmbreeBackend backend(device, mesh, parseEmbreeCall(a.embree_call));
  std::printf("Embree scene: %zu triangles, built in %.3f s, %.1f MB (%s)\n", mesh.faceCount(),
              backend.scene().buildSeconds(), double(backend.scene().bytes()) / 1e6,
              device.describe().c_str());

  IntegratorOptions integ;
  integ.ior = a.render.ior;
  const RenderResult result = renderAll(backend, camera, integ);

  namespace fs = std::filesystem;
  writeRenderPasses(result, a.out, false, "cuberelief trace-ref (" + device.describe() + ")");
  writeShadedPng(result, a.render.ior, (fs::path(a.out) / "shaded.png").string());
  nlohmann::json stats = {{"backend", "embree"},
                          {"embree", device.describe()},
                          {"embree_call", a.embree_call},
                          {"mesh", a.mesh},
                          {"faces", mesh.faceCount()},
                          {"ior", a.render.ior},
                          {"camera", cameraToJson(camera)},
                          {"kinds", passStatsJson(result)}};
  writeJsonFile(fs::path(a.out) / "stats.json", stats);

  std::printf("%s", passTable(result).c_str());
  printWroteRenderOutputs(a.out);
}

void describeTraceRef(CLI::App& sub, TraceRefArgs& args) {
  sub.description("Render a mesh with the Embree reference: primary, reflected and refracted rays");
  sub.add_option("mesh", args.mesh, "Mesh file (PLY, OFF, OBJ, STL)")->required();
  addRenderOptions(sub, args.out, args.render);
  addEmbreeConfigOption(sub, args.embree_config);
  sub.add_option("--embree-call", args.embree_call,
                 "Embree call: auto (packets for primary rays, the measured fastest otherwise), "
                 "single, packet16, stream")
      ->default_val("auto");
}

}  // namespace

constinit const Command kTraceRef{"trace-ref", defineCommand<runTraceRef, describeTraceRef>};

}  // namespace cr::cmd
