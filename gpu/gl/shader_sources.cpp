// SPDX-License-Identifier: MIT
#include <cuberelief/gl/shader_sources.h>

#include <cuberelief/util/error.h>

namespace cr {

bool hasShaderSource(std::string_view name) {
  for (const EmbeddedShader& s : embeddedShaders())
    if (s.name == name) return true;
  return false;
}

std::string_view shaderSource(std::string_view name) {
  std::string known;
  for (const EmbeddedShader& s : embeddedShaders()) {
    if (s.name == name) return s.text;
    known += (known.empty() ? "" : ", ") + std::string(s.name);
  }
  throw Error(ExitCode::Failure, "No embedded shader '" + std::string(name) +
                                     "' (embedded from shaders/: " + known + ").");
}

}  // namespace cr
