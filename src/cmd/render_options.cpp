// SPDX-License-Identifier: MIT
#include "render_options.h"

#include <CLI/CLI.hpp>

#include <cuberelief/util/error.h>
#include "cli_util.h"

namespace cr {

void addRenderOptions(CLI::App& sub, std::string& out, RenderOptions& o) {
  cmd::addOutputFolder(sub, out);
  auto* view = sub.add_option("--view", o.view,
                              "Standard view 0..13: 0..5 along +x,-x,+y,-y,+z,-z; 6..13 along the "
                              "cube diagonals (README)")
                   ->default_val(0)
                   ->check(CLI::Range(0, kStandardViewCount - 1));
  sub.add_option("--camera", o.camera_file,
                 "JSON camera (eye, target, up, fov_y_deg, width, height)")
      ->excludes(view);
  sub.add_option("--size", o.size, "Image size WxH (ignored with --camera)")
      ->default_val("512x512");
  cmd::addIorOption(sub, o.ior);
}

Camera resolveCamera(const RenderOptions& o, const Bounds3& bounds) {
  if (!o.camera_file.empty()) return cameraFromJsonFile(o.camera_file);
  int w = 0, h = 0;
  parseImageSize(o.size, w, h);
  return standardView(o.view, bounds, w, h);
}

}  // namespace cr
