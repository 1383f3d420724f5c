// SPDX-License-Identifier: MIT
#include <cuberelief/gl/gl_program.h>

#include <cctype>
#include <cstdio>
#include <type_traits>
#include <utility>

#include <glm/gtc/type_ptr.hpp>

#include <cuberelief/util/error.h>

namespace cr {

namespace {

const char* stageName(GLenum type) {
  switch (type) {
    case GL_COMPUTE_SHADER: return "compute";
    case GL_VERTEX_SHADER: return "vertex";
    case GL_FRAGMENT_SHADER: return "fragment";
    case GL_GEOMETRY_SHADER: return "geometry";
    case GL_TESS_CONTROL_SHADER: return "tessellation control";
    case GL_TESS_EVALUATION_SHADER: return "tessellation evaluation";
    default: return "unknown-stage";
  }
}

bool isIdentifier(std::string_view s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  return true;
}

std::string joinNames(const std::vector<ShaderFile>& files) {
  std::string s;
  for (const ShaderFile& f : files) s += (s.empty() ? "" : " + ") + f.name;
  return s;
}

std::string trimmed(std::string s) {
  while (!s.empty() && (std::isspace(static_cast<unsigned char>(s.back())) || s.back() == '\0'))
    s.pop_back();
  return s;
}

// The info log of a shader (glGetShaderiv, glGetShaderInfoLog) or a program (glGetProgramiv,
// glGetProgramInfoLog), trimmed.
template <class GetParameter, class GetLog>
std::string infoLog(GLuint object, GetParameter getParameter, GetLog getLog) {
  GLint length = 0;
  getParameter(object, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(length > 0 ? length : 0), '\0');
  if (length > 0) getLog(object, length, nullptr, log.data());
  return trimmed(std::move(log));
}

// The end of a compile or link of `what`: a failure throws cr::Error(ExitCode::Failure) with the
// driver's log; warnings go to stderr and into `buildLog` (src/DESIGN.md 4.11: logs are always
// shown; a warning today is often tomorrow's error elsewhere).
void checkBuildStep(bool ok, const std::string& log, const char* verb, const char* doing,
                    const std::string& what, std::string& buildLog) {
  if (!ok)
    throw Error(ExitCode::Failure, std::string("Cannot ") + verb + " " + what + ":\n" +
                                       (log.empty() ? "(the driver gave no log)" : log));
  if (log.empty()) return;
  std::fprintf(stderr, "cuberelief: warnings %s %s:\n%s\n", doing, what.c_str(), log.c_str());
  buildLog += log + "\n";
}

// Reads a decimal number at s[pos...]; returns the position after it, or npos when there is none.
std::size_t readNumber(std::string_view s, std::size_t pos, std::size_t& value) {
  std::size_t end = pos;
  value = 0;
  while (end < s.size() && std::isdigit(static_cast<unsigned char>(s[end])) && end - pos < 9)
    value = value * 10 + static_cast<std::size_t>(s[end++] - '0');
  return end == pos ? std::string_view::npos : end;
}

std::string rewriteLogLine(std::string_view line, const std::vector<std::string>& names) {
  // An optional "ERROR: " / "WARNING: " (AMD, Intel on Windows, GLSL ES compilers).
  std::size_t pos = 0;
  for (std::string_view prefix : {"ERROR: ", "WARNING: ", "error: ", "warning: "})
    if (line.substr(0, prefix.size()) == prefix) {
      pos = prefix.size();
      break;
    }
  std::size_t source = 0;
  std::size_t end = readNumber(line, pos, source);
  if (end == std::string_view::npos || end >= line.size()) return std::string(line);
  // Mesa, AMD: "<source>:<line>"; NVIDIA: "<source>(<line>)".
  char separator = line[end];
  std::size_t lineNumber = 0;
  std::size_t lineEnd = std::string_view::npos;
  if (separator == ':' || separator == '(') lineEnd = readNumber(line, end + 1, lineNumber);
  if (lineEnd == std::string_view::npos) return std::string(line);
  // The line number says which file (see kShaderLineStride); the source number is the fallback
  // for sources composed elsewhere with plain "#line 1 <n>".
  std::size_t file = source;
  if (lineNumber > kShaderLineStride) {
    file = (lineNumber - 1) / kShaderLineStride;
    lineNumber -= file * kShaderLineStride;
  }
  if (file >= names.size()) return std::string(line);
  return std::string(line.substr(0, pos)) + names[file] + separator + std::to_string(lineNumber) +
         std::string(line.substr(lineEnd));
}

}  // namespace

ShaderFile embeddedShaderFile(std::string_view name) {
  return ShaderFile{std::string(name), std::string(shaderSource(name))};
}

ComposedShader composeShader(const std::vector<ShaderFile>& files,
                             const std::vector<ShaderDefine>& defines) {
  ComposedShader c;
  c.sourceNames.push_back("<prelude>");
  c.source = std::string(kGlslVersionLine) + "\n";
  for (const ShaderDefine& d : defines) {
    if (!isIdentifier(d.name))
      throw Error(ExitCode::Failure, "Shader define '" + d.name + "' is not a GLSL identifier.");
    if (d.value.find('\n') != std::string::npos)
      throw Error(ExitCode::Failure, "Shader define '" + d.name + "' has a newline in its value.");
    c.source += "#define " + d.name + (d.value.empty() ? "" : " " + d.value) + "\n";
  }
  for (const ShaderFile& f : files) {
    // GLSL 4.50 (section 3.3): after "#line L S" the next line is line L of source string S.
    // The file's number is in L too (kShaderLineStride), not only in S.
    std::size_t n = c.sourceNames.size();
    c.source +=
        "#line " + std::to_string(n * kShaderLineStride + 1) + " " + std::to_string(n) + "\n";
    c.sourceNames.push_back(f.name);
    c.source += f.text;
    if (f.text.empty() || f.text.back() != '\n') c.source += "\n";
  }
  return c;
}

std::string rewriteInfoLog(std::string_view log, const std::vector<std::string>& sourceNames) {
  std::string out;
  while (!log.empty()) {
    std::size_t nl = log.find('\n');
    std::string_view line = log.substr(0, nl);
    out += rewriteLogLine(line, sourceNames);
    if (nl == std::string_view::npos) break;
    out += '\n';
    log.remove_prefix(nl + 1);
  }
  return trimmed(std::move(out));
}

static_assert(GlOwner<GlProgram>);

namespace {

// The glProgramUniform*v entry point of each type setUniform takes. All take (program, location,
// count, values), a scalar being a count of one; glm's mat4 is column-major, as GL reads it
// without a transpose.
auto uniformSetter(int) { return glProgramUniform1iv; }
auto uniformSetter(unsigned) { return glProgramUniform1uiv; }
auto uniformSetter(float) { return glProgramUniform1fv; }
auto uniformSetter(const glm::vec2&) { return glProgramUniform2fv; }
auto uniformSetter(const glm::vec3&) { return glProgramUniform3fv; }
auto uniformSetter(const glm::vec4&) { return glProgramUniform4fv; }
auto uniformSetter(const glm::ivec2&) { return glProgramUniform2iv; }
auto uniformSetter(const glm::ivec3&) { return glProgramUniform3iv; }
auto uniformSetter(const glm::uvec3&) { return glProgramUniform3uiv; }
auto uniformSetter(const glm::mat4&) {
  return [](GLuint program, GLint location, GLsizei count, const GLfloat* values) {
    glProgramUniformMatrix4fv(program, location, count, GL_FALSE, values);
  };
}

// `v` into the uniform `name` of `program`: setUniform's one body for every type.
template <class T>
void upload(const GlProgram& program, const char* name, const T& v) {
  const GLint location = program.uniformLocation(name);
  if constexpr (std::is_arithmetic_v<T>)
    uniformSetter(v)(program.id(), location, 1, &v);
  else
    uniformSetter(v)(program.id(), location, 1, glm::value_ptr(v));
}

}  // namespace

void GlProgram::setUniform(const char* name, int v) const { upload(*this, name, v); }
void GlProgram::setUniform(const char* name, unsigned v) const { upload(*this, name, v); }
void GlProgram::setUniform(const char* name, float v) const { upload(*this, name, v); }
void GlProgram::setUniform(const char* name, const glm::vec2& v) const { upload(*this, name, v); }
void GlProgram::setUniform(const char* name, const glm::vec3& v) const { upload(*this, name, v); }
void GlProgram::setUniform(const char* name, const glm::vec4& v) const { upload(*this, name, v); }
void GlProgram::setUniform(const char* name, const glm::ivec2& v) const { upload(*this, name, v); }
void GlProgram::setUniform(const char* name, const glm::ivec3& v) const { upload(*this, name, v); }
void GlProgram::setUniform(const char* name, const glm::uvec3& v) const { upload(*this, name, v); }
void GlProgram::setUniform(const char* name, const glm::mat4& v) const { upload(*this, name, v); }

glm::uvec3 GlProgram::computeLocalSize() const {
  GLint size[3] = {0, 0, 0};
  glGetProgramiv(id(), GL_COMPUTE_WORK_GROUP_SIZE, size);
  return glm::uvec3(size[0], size[1], size[2]);
}

GlProgram buildProgram(const std::string& label, const std::vector<ShaderStage>& stages,
                       const std::vector<ShaderDefine>& defines) {
  GlProgram program;
  program.label_ = label;
  // Owned, as the program is: a throw below deletes every shader created so far.
  std::vector<GlShaderHandle> shaders;
  for (const ShaderStage& stage : stages) {
    ComposedShader composed = composeShader(stage.files, defines);
    const GLuint shader = shaders.emplace_back(glCreateShader(stage.type)).get();
    if (shader == 0)
      throw Error(ExitCode::Failure, "Cannot create a " + std::string(stageName(stage.type)) +
                                         " shader for program '" + label + "'.");
    const char* text = composed.source.c_str();
    glShaderSource(shader, 1, &text, nullptr);
    glCompileShader(shader);
    GLint ok = GL_FALSE;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    std::string log =
        rewriteInfoLog(infoLog(shader, glGetShaderiv, glGetShaderInfoLog), composed.sourceNames);
    std::string what = "the " + std::string(stageName(stage.type)) + " shader of program '" +
                       label + "' (" + joinNames(stage.files) + ")";
    checkBuildStep(ok == GL_TRUE, log, "compile", "compiling", what, program.buildLog_);
  }
  program.id_.reset(glCreateProgram());
  const GLuint id = program.id();
  for (const GlShaderHandle& s : shaders) glAttachShader(id, s.get());
  glLinkProgram(id);
  for (const GlShaderHandle& s : shaders) glDetachShader(id, s.get());
  shaders.clear();
  GLint ok = GL_FALSE;
  glGetProgramiv(id, GL_LINK_STATUS, &ok);
  std::string log = infoLog(id, glGetProgramiv, glGetProgramInfoLog);
  // A throw here leaves `program` to delete the program object.
  checkBuildStep(ok == GL_TRUE, log, "link", "linking", "program '" + label + "'",
                 program.buildLog_);
  // Names the program in debug messages and in tools such as apitrace / RenderDoc.
  glObjectLabel(GL_PROGRAM, id, static_cast<GLsizei>(label.size()), label.data());
  return program;
}

GlProgram buildEmbeddedProgram(const std::string& label, const std::vector<EmbeddedStage>& stages,
                               const std::vector<ShaderDefine>& defines) {
  std::vector<ShaderStage> composed;
  for (const EmbeddedStage& e : stages) {
    ShaderStage stage{e.type, {}};
    for (const std::string& name : e.files) stage.files.push_back(embeddedShaderFile(name));
    composed.push_back(std::move(stage));
  }
  return buildProgram(label, composed, defines);
}

GlProgram buildComputeProgram(const std::vector<std::string>& embeddedFiles,
                              const std::vector<ShaderDefine>& defines) {
  ShaderStage stage{GL_COMPUTE_SHADER, {}};
  std::string label;
  for (const std::string& name : embeddedFiles) {
    stage.files.push_back(embeddedShaderFile(name));
    label += (label.empty() ? "" : "+") + name;
  }
  return buildProgram(label, {stage}, defines);
}

}  // namespace cr
