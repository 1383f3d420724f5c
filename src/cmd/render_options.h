// SPDX-License-Identifier: MIT
// The output, camera and integrator options the rendering commands share (trace-ref, render).
#pragma once
#include <string>

#include <cuberelief/render/camera.h>
#include <cuberelief/util/bounds.h>

namespace CLI {
class App;
}

namespace cr {

struct RenderOptions {
  int view = 0;             // standard view index (camera.h)
  std::string camera_file;  // a JSON camera, overrides view and size
  std::string size = "512x512";
  float ior = 1.5f;
};

// Adds -o,--output (the folder a render's files go into), then --view, --camera, --size and --ior,
// to a subcommand.
void addRenderOptions(CLI::App& sub, std::string& out, RenderOptions& options);
// The camera the options name, framing `bounds` for a standard view.
Camera resolveCamera(const RenderOptions& options, const Bounds3& bounds);

}  // namespace cr
