// SPDX-License-Identifier: MIT
// Shader embedding and program building: the embedded text is the files' text, composition puts
// #version, defines and #line in front, info logs name files, and a broken shader is an error that
// says which file and line.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <cuberelief/gl/gl_program.h>
#include <cuberelief/gl/gl_smoke.h>
#include <cuberelief/gl/gl_util.h>
#include "gl_test_support.h"

namespace cr {
namespace {

namespace fs = std::filesystem;

class ProgramGLTest : public test::GlTest {};

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// The build step embeds every shader file of the source tree, byte for byte.
TEST(ShaderEmbeddingGLTest, EmbeddedTextIsTheFilesText) {
  const fs::path dir = fs::path(CUBERELIEF_SOURCE_DIR) / "shaders";
  const std::set<std::string> extensions = {".glsl", ".comp", ".vert", ".frag", ".geom"};
  std::set<std::string> onDisk;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || !extensions.count(e.path().extension().string())) continue;
    std::string name = e.path().lexically_relative(dir).generic_string();
    onDisk.insert(name);
    ASSERT_TRUE(hasShaderSource(name)) << name << " is not embedded (re-run CMake?)";
    EXPECT_EQ(shaderSource(name), readFile(e.path())) << name;
    // The generated literal's NUL: text.data() is also a C string.
    EXPECT_EQ(shaderSource(name).data()[shaderSource(name).size()], '\0') << name;
  }
  std::set<std::string> embedded;
  for (const EmbeddedShader& s : embeddedShaders()) embedded.insert(std::string(s.name));
  EXPECT_EQ(embedded, onDisk);
  EXPECT_TRUE(embedded.count("projection.glsl"));
}

TEST(ShaderEmbeddingGLTest, UnknownNameIsAnErrorListingTheKnownOnes) {
  EXPECT_FALSE(hasShaderSource("no-such.comp"));
  try {
    shaderSource("no-such.comp");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Failure);
    EXPECT_TRUE(contains(e.what(), "no-such.comp")) << e.what();
    EXPECT_TRUE(contains(e.what(), "projection.glsl")) << e.what();
  }
}

TEST(ShaderCompositionGLTest, PreludeThenLineDirectivePerFile) {
  ComposedShader c = composeShader({{"a.glsl", "float a;\n"}, {"b.comp", "void main() {}"}},
                                   {{"MAX_STEPS", "512"}, {"USE_NORMALS", ""}});
  EXPECT_EQ(c.source,
            "#version 450 core\n"
            "#define MAX_STEPS 512\n"
            "#define USE_NORMALS\n"
            "#line 100001 1\n"
            "float a;\n"
            "#line 200001 2\n"
            "void main() {}\n");
  EXPECT_EQ(c.sourceNames, (std::vector<std::string>{"<prelude>", "a.glsl", "b.comp"}));
  EXPECT_THROW(composeShader({}, {{"1BAD", ""}}), Error);
  EXPECT_THROW(composeShader({}, {{"OK", "two\nlines"}}), Error);
}

TEST(ShaderCompositionGLTest, InfoLogsNameTheFiles) {
  const std::vector<std::string> names = {"<prelude>", "projection.glsl", "relief.comp"};
  // Mesa: a parse error keeps the source number, a later error says 0; the line decides.
  EXPECT_EQ(
      rewriteInfoLog("2:200012(3): error: syntax error\n0:100004(10): error: `foo' "
                     "undeclared\n\n",
                     names),
      "relief.comp:12(3): error: syntax error\nprojection.glsl:4(10): error: `foo' undeclared");
  // NVIDIA
  EXPECT_EQ(rewriteInfoLog("2(200007) : error C1008: undefined variable \"x\"", names),
            "relief.comp(7) : error C1008: undefined variable \"x\"");
  // AMD and others
  EXPECT_EQ(rewriteInfoLog("ERROR: 0:100005: 'y' : undeclared identifier", names),
            "ERROR: projection.glsl:5: 'y' : undeclared identifier");
  // Plain "#line 1 <n>" numbering, and the prelude.
  EXPECT_EQ(rewriteInfoLog("1:12(3): error: x\n0:2(1): error: bad define", names),
            "projection.glsl:12(3): error: x\n<prelude>:2(1): error: bad define");
  // Unknown files and other lines stay as they are.
  EXPECT_EQ(rewriteInfoLog("7:1(1): error: x\n0:900001(1): error: y\nlinker error: z", names),
            "7:1(1): error: x\n0:900001(1): error: y\nlinker error: z");
}

// The test hook: a source string given directly, broken on purpose, in the second of two files.
TEST_F(ProgramGLTest, BrokenShaderNamesFileAndLine) {
  ShaderStage stage{
      GL_COMPUTE_SHADER,
      {{"first.glsl", "const int kA = 1;\nconst int kB = 2;\n"},
       {"broken.comp",
        "layout(local_size_x = 1) in;\nvoid main() {\n  int x = undefinedName;\n}\n"}}};
  try {
    buildProgram("broken", {stage});
    ADD_FAILURE() << "a broken shader compiled";
  } catch (const Error& e) {
    std::string m = e.what();
    std::cout << m << "\n";
    EXPECT_EQ(e.code(), ExitCode::Failure);
    EXPECT_TRUE(contains(m, "Cannot compile the compute shader of program 'broken'")) << m;
    EXPECT_TRUE(contains(m, "first.glsl + broken.comp")) << m;
    // Mesa writes "broken.comp:3(11): error", NVIDIA "broken.comp(3) : error".
    EXPECT_TRUE(contains(m, "broken.comp:3(") || contains(m, "broken.comp(3)")) << m;
    EXPECT_TRUE(contains(m, "undefinedName")) << m;
  }
  takeDeliberateErrors();
}

// Line numbers restart per file: an error on line 2 of the first file says so.
TEST_F(ProgramGLTest, ErrorInTheFirstFileNamesThatFile) {
  ShaderStage stage{GL_COMPUTE_SHADER,
                    {{"first.glsl", "const int kA = 1;\nconst int kB = kA +;\n"},
                     {"main.comp", "layout(local_size_x = 1) in;\nvoid main() {}\n"}}};
  try {
    buildProgram("broken-first", {stage});
    ADD_FAILURE() << "a broken shader compiled";
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_TRUE(contains(m, "first.glsl:2") || contains(m, "first.glsl(2)")) << m;
  }
  takeDeliberateErrors();
}

TEST_F(ProgramGLTest, LinkErrorIsAnError) {
  // Declared, called, never defined: compiles, cannot link.
  ShaderStage stage{GL_COMPUTE_SHADER,
                    {{"unresolved.comp",
                      "layout(local_size_x = 1) in;\n"
                      "layout(std430, binding = 0) buffer B { float b[]; };\n"
                      "float missing(float x);\n"
                      "void main() { b[0] = missing(b[1]); }\n"}}};
  try {
    buildProgram("unresolved", {stage});
    ADD_FAILURE() << "a program with an undefined function linked";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Failure);
    EXPECT_TRUE(contains(e.what(), "Cannot link program 'unresolved'")) << e.what();
    EXPECT_TRUE(contains(e.what(), "missing")) << e.what();
  }
  takeDeliberateErrors();
}

TEST_F(ProgramGLTest, DefinesReachTheShader) {
  GlProgram program = buildComputeProgram({"smoke.comp"}, {{"SMOKE_LOCAL_SIZE", "32"}});
  EXPECT_EQ(program.computeLocalSize(), glm::uvec3(32, 1, 1));
  EXPECT_EQ(buildComputeProgram({"smoke.comp"}).computeLocalSize(), glm::uvec3(64, 1, 1));
  EXPECT_EQ(program.label(), "smoke.comp");
  EXPECT_NE(program.id(), 0u);
  GlProgram moved = std::move(program);
  EXPECT_EQ(program.id(), 0u);
  EXPECT_NE(moved.id(), 0u);
}

}  // namespace
}  // namespace cr
