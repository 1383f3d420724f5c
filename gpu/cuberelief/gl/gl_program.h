// SPDX-License-Identifier: MIT
// Building GL programs from the embedded shaders/ files (Magnum's way): the driver sees
// "#version 450 core", then the variant's #defines, then each file after a #line directive, so one
// shader can be composed of several files ("projection.glsl" + "relief.comp") and the driver's
// info log, rewritten with the file names ("1:12(3): error" -> "projection.glsl:12(3): error"),
// points at the right file and line. A failed compile or link throws cr::Error(ExitCode::Failure)
// whose message holds that log.
#pragma once
#include <epoxy/gl.h>

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include <cuberelief/gl/gl_handle.h>
#include <cuberelief/gl/shader_sources.h>

namespace cr {

// "#define name value" in the prelude; value may be empty.
struct ShaderDefine {
  std::string name;
  std::string value;
};

// One piece of a composed shader: the name the info log shows, and the text.
struct ShaderFile {
  std::string name;
  std::string text;
};

// shaders/<name> as a ShaderFile; throws like shaderSource().
ShaderFile embeddedShaderFile(std::string_view name);

// File n of a composed shader (1-based; 0 is the prelude) starts with "#line <n * stride + 1> <n>".
// The source-string number n alone would do by the GLSL spec, but Mesa 22.3 reports source 0 for
// every error found after parsing ("0:3(10): error: `x' undeclared" for an error in file 2), so
// the line number carries the file too: the log's line L is line L - n * stride of file
// n = (L - 1) / stride. rewriteInfoLog undoes it; a raw log (e.g. a KHR_debug message) shows
// 200003 for line 3 of file 2.
inline constexpr std::size_t kShaderLineStride = 100000;

// A shader's source as handed to the driver, and the table that turns file numbers back into
// names: sourceNames[0] is the prelude ("<prelude>": #version and defines), sourceNames[n] the
// n-th file.
struct ComposedShader {
  std::string source;
  std::vector<std::string> sourceNames;
};

inline constexpr const char* kGlslVersionLine = "#version 450 core";

ComposedShader composeShader(const std::vector<ShaderFile>& files,
                             const std::vector<ShaderDefine>& defines = {});

// Replaces "<source>:<line>" at the start of each log line by "<file name>:<line in the file>",
// for the log formats of Mesa ("0:200012(3): error: ..."), NVIDIA ("2(200012) : error C1008: ...")
// and AMD / others ("ERROR: 0:200012: ..."); lines below kShaderLineStride are taken as plain
// "#line 1 <n>" numbering. Lines in any other form are kept. Trailing blank lines go.
std::string rewriteInfoLog(std::string_view log, const std::vector<std::string>& sourceNames);

struct ShaderStage {
  GLenum type;                    // GL_COMPUTE_SHADER, GL_VERTEX_SHADER, GL_FRAGMENT_SHADER, ...
  std::vector<ShaderFile> files;  // composed in this order
};

// A linked program object (owned; movable, not copyable). Needs a current context.
class GlProgram {
 public:
  GlProgram() = default;

  GLuint id() const { return id_.get(); }
  const std::string& label() const { return label_; }
  // Compile and link warnings (rewritten like errors); empty on a clean build.
  const std::string& buildLog() const { return buildLog_; }
  void use() const { glUseProgram(id()); }

  // -1 when the program has no such active uniform: compilers drop unused ones, which is not an
  // error, so the setters below ignore -1 like GL does.
  GLint uniformLocation(const char* name) const { return glGetUniformLocation(id(), name); }
  void setUniform(const char* name, int v) const;
  void setUniform(const char* name, unsigned v) const;
  void setUniform(const char* name, float v) const;
  void setUniform(const char* name, const glm::vec2& v) const;
  void setUniform(const char* name, const glm::vec3& v) const;
  void setUniform(const char* name, const glm::vec4& v) const;
  void setUniform(const char* name, const glm::ivec2& v) const;
  void setUniform(const char* name, const glm::ivec3& v) const;
  void setUniform(const char* name, const glm::uvec3& v) const;
  void setUniform(const char* name, const glm::mat4& v) const;

  // GL_COMPUTE_WORK_GROUP_SIZE of a compute program (the shader's local_size).
  glm::uvec3 computeLocalSize() const;

 private:
  friend GlProgram buildProgram(const std::string& label, const std::vector<ShaderStage>& stages,
                                const std::vector<ShaderDefine>& defines);
  GlProgramHandle id_;
  std::string label_;
  std::string buildLog_;
};

// Compiles every stage (each composed from its files with the same defines) and links them.
// Throws cr::Error(ExitCode::Failure) with the rewritten log on a failed compile or link.
GlProgram buildProgram(const std::string& label, const std::vector<ShaderStage>& stages,
                       const std::vector<ShaderDefine>& defines = {});

// A stage composed of embedded shaders/ files, in order.
struct EmbeddedStage {
  GLenum type;
  std::vector<std::string> files;
};

// A program of several stages from embedded shaders/ files (vertex + geometry + fragment, ...),
// labelled `label`, every stage with the same defines, e.g.
// buildEmbeddedProgram("sampler", {{GL_VERTEX_SHADER, {"layout.glsl", "sampler.vert"}}, ...}).
GlProgram buildEmbeddedProgram(const std::string& label, const std::vector<EmbeddedStage>& stages,
                               const std::vector<ShaderDefine>& defines = {});

// A compute program from embedded shaders/ files, composed in order, e.g.
// buildComputeProgram({"projection.glsl", "relief.comp"}, {{"MAX_STEPS", "512"}}).
GlProgram buildComputeProgram(const std::vector<std::string>& embeddedFiles,
                              const std::vector<ShaderDefine>& defines = {});

}  // namespace cr
