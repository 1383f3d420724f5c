// SPDX-License-Identifier: MIT
// `cuberelief subdivide`: Loop subdivision of a mesh file, to make finely tessellated inputs
// (bunny00 at 2 levels is the 1.2M-face mesh of the bench, data/generated/).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/stopwatch.h>
#include "cli_util.h"
#include "commands.h"

namespace cr::cmd {

namespace {

constexpr int kMaxLevels = 4;
// The limit the project set. Peak memory measured at about 240 bytes per output face (bunny00 at
// 2 levels: 1.2M faces, 284 MB resident), so 100M faces needs ~24 GB, the most the machines here
// hold.
constexpr double kMaxOutputFaces = 100e6;

struct SubdivideArgs {
  std::string mesh;
  std::string out;
  int levels = 1;
};

void runSubdivide(const SubdivideArgs& a) {
  // Refuse an output we cannot write before the work, not after it.
  if (!hasMeshExtension(a.out))
    throw Error(ExitCode::OutputError,
                a.out + ": unknown output format (the extension must be .ply, .off, .obj or .stl)");

  auto start = std::chrono::steady_clock::now();
  const Mesh mesh = loadMesh(a.mesh);
  std::printf("%s\n", formatLoadReport(mesh.report).c_str());
  std::printf("loaded in %.3f s\n", secondsSince(start));

  const double outputFaces = double(mesh.faceCount()) * std::pow(4.0, a.levels);
  if (outputFaces > kMaxOutputFaces)
    throw Error(ExitCode::Usage,
                a.mesh + ": " + std::to_string(a.levels) + " levels would give " +
                    std::to_string(int64_t(outputFaces)) + " faces, over the limit of " +
                    std::to_string(int64_t(kMaxOutputFaces)) + "; use fewer levels");

  start = std::chrono::steady_clock::now();
  const Mesh fine = subdivideLoop(mesh, a.levels);
  const double subdivideSeconds = secondsSince(start);
  std::printf("input faces:  %zu\noutput faces: %zu (%d level%s of Loop subdivision, %.3f s)\n",
              mesh.faceCount(), fine.faceCount(), a.levels, a.levels == 1 ? "" : "s",
              subdivideSeconds);
  if (fine.report.boundary_edges > 0)
    std::printf("  warning: the result has %lld boundary edges (open mesh)\n",
                static_cast<long long>(fine.report.boundary_edges));

  start = std::chrono::steady_clock::now();
  saveMesh(fine, a.out);
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(a.out, ec);
  std::printf("wrote %s (%.1f MB) in %.3f s\n", a.out.c_str(), ec ? 0.0 : double(bytes) / 1e6,
              secondsSince(start));
}

void describeSubdivide(CLI::App& sub, SubdivideArgs& args) {
  sub.description(
      "Loop-subdivide a mesh (OpenMesh LoopT): each level splits every triangle in four.\n"
      "Vertices are welded by position first, so the result is smooth; colors are subdivided\n"
      "like positions, normals recomputed (angle-weighted).\n"
      "Example: cuberelief subdivide bunny00.off -o bunny2.ply --levels 2");
  sub.add_option("mesh", args.mesh, "Input mesh (PLY, OFF, OBJ or STL, by extension)")->required();
  sub.add_option("-o,--output", args.out,
                 "Output mesh; the extension picks the format: .ply (binary, normals, colors), "
                 ".off (normals, colors), .obj (normals), .stl (binary, geometry only)")
      ->required();
  sub.add_option("--levels", args.levels, "Subdivision levels, 0 to 4 (faces x 4 per level)")
      ->default_val(1)
      ->check(CLI::Range(0, kMaxLevels));
}

}  // namespace

constinit const Command kSubdivide{"subdivide", defineCommand<runSubdivide, describeSubdivide>};

}  // namespace cr::cmd
