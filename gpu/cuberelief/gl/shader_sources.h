// SPDX-License-Identifier: MIT
// The text of every file in shaders/, embedded in the binary at build time
// (cmake/EmbedShaders.cmake generates embedded_shaders.cpp), so an installed binary needs no source
// tree. Names are paths relative to shaders/, e.g. "projection.glsl". No GL here.
#pragma once
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace cr {

struct EmbeddedShader {
  std::string_view name;  // relative to shaders/
  std::string_view text;  // the file's bytes, unchanged
};

// Every embedded file, sorted by name (defined in the generated embedded_shaders.cpp).
std::span<const EmbeddedShader> embeddedShaders();

bool hasShaderSource(std::string_view name);
// The text of shaders/<name>. Throws cr::Error(ExitCode::Failure) naming the embedded files when
// there is no such file (a typo in code, or a shader added without re-running CMake).
std::string_view shaderSource(std::string_view name);

}  // namespace cr
