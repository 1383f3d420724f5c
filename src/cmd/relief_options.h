// SPDX-License-Identifier: MIT
// The relief backend's options on the command line, shared by render, compare, sweep and gate:
// --backend, --primary, --search, --linear-steps, --binary-steps, --subcells, --gl-device,
// --gl-debug, --mode, --lod.
#pragma once
#include <string>

#include <cuberelief/gl/gl_context.h>
#include <cuberelief/gpu/relief_gpu.h>
#include <cuberelief/search/relief_cpu.h>
#include "cli_util.h"

namespace CLI {
class App;
}

namespace cr::cmd {

// Which primary path `--primary auto` takes: the faster one on llvmpipe (two cores), bunny00 at
// N = 8, 512x512, views 0 and 6, maps in buffers: compute 0.9-1.2 Mrays/s, fragment 0.55-0.75
// (wall, every run of three). The compute path searches the grid once per pixel and stops at the
// first hit; the fragment path searches every G-cell box on the pixel (15.6 against 8.1 samples
// per ray on view 0) and then sorts them out with the depth test.
inline constexpr PrimaryPath kDefaultPrimaryPath = PrimaryPath::Compute;

struct ReliefCliOptions {
  std::string backend = "gpu";
  std::string primary = "auto";
  std::string search_kind = "skip";
  GlCliOptions gl;
  ReliefSearchOptions search;
  std::string mode =
      "raycast";  // or "mesh": rasterize the reconstruction (gpu/cuberelief/gpu/mesh_raster.h)
  int lod = 0;    // mesh mode: level of the distance maps (distance_lod.h)
};

// The options, checked.
struct ReliefChoice {
  bool on_cpu = false;  // the CPU oracle instead of the GPU backend (no GL needed)
  PrimaryPath primary = kDefaultPrimaryPath;
  ReliefSearchOptions search;
  GlOptions gl;
  bool mesh = false;  // primary rays by the mesh raster, secondary rays by the compute search
  int lod = 0;
};

void addReliefCliOptions(CLI::App& sub, ReliefCliOptions& o);
// Throws cr::Error(Usage) on a bad value.
ReliefChoice resolveReliefCliOptions(const ReliefCliOptions& o);

}  // namespace cr::cmd
