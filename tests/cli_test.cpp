// SPDX-License-Identifier: MIT
// The cuberelief binary end to end: exit codes and messages of `subdivide` for bad inputs, and
// one real run. Runs the binary CMake built (CUBERELIEF_CLI).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/mesh/procedural.h>
#include "test_util.h"

namespace cr {
namespace {

using test::runCommand;
using test::shellQuote;
using test::TempDir;
using test::writeFile;

constexpr int kExitUsage = 2;
constexpr int kExitBadInput = 3;
constexpr int kExitOutputError = 5;

std::string cli() { return shellQuote(CUBERELIEF_CLI); }

std::string subdivideCommand(const std::string& in, const std::string& out,
                             const std::string& levels = "1") {
  return cli() + " subdivide " + shellQuote(in) + " -o " + shellQuote(out) + " --levels " + levels;
}

const std::string kCubeOff =
    "OFF\n8 12 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
    "3 0 3 1\n3 1 3 2\n3 4 5 6\n3 4 6 7\n3 0 1 5\n3 0 5 4\n3 3 7 6\n3 3 6 2\n3 0 4 7\n3 0 7 3\n"
    "3 1 2 6\n3 1 6 5\n";

std::string cubeWith(const std::string& from, const std::string& to) {
  std::string s = kCubeOff;
  s.replace(s.find(from), from.size(), to);
  return s;
}

// Each run costs about 0.3 s of start-up (loading the shared libraries), so the cases are a
// sample of the classes; mesh_test.cpp checks every class through loadMesh.
TEST(CliSubdivide, BadInputsExitWithCode3AndNameTheFile) {
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {dir.file("missing.off"), ""},
      {writeFile(dir.file("cube.xyz"), kCubeOff), "unknown format"},
      {writeFile(dir.file("nofaces.off"), "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n"), "no faces"},
      {writeFile(dir.file("nan.off"), cubeWith("\n1 1 1\n", "\nnan 1 1\n")), "NaN"},
      {writeFile(dir.file("absurd.off"), cubeWith("8 12 0", "8000000000000 12 0")), "header says"},
      {writeFile(dir.file("truncated.off"), kCubeOff.substr(0, kCubeOff.find("1 0 1\n"))),
       "truncated"},
  };
  for (const auto& [path, word] : cases) {
    SCOPED_TRACE(path);
    const std::string out = dir.file("out.ply");
    const test::CommandResult r = runCommand(subdivideCommand(path, out), dir);
    EXPECT_EQ(r.exit_code, kExitBadInput) << r.err;
    EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(word), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("error"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
}

TEST(CliSubdivide, SubdividesAndReports) {
  TempDir dir;
  const std::string in = dir.file("sphere.off"), out = dir.file("fine.ply");
  saveMesh(makeIcosphere(1), in);
  const test::CommandResult r = runCommand(subdivideCommand(in, out, "2"), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("input faces:  80"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("output faces: 1280"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" s)"), std::string::npos) << r.out;  // the time
  const Mesh fine = loadMesh(out);
  EXPECT_EQ(fine.faceCount(), 1280u);
  EXPECT_EQ(fine.report.boundary_edges, 0);
  // Level 1 is the default.
  ASSERT_EQ(
      runCommand(cli() + " subdivide " + shellQuote(in) + " -o " + shellQuote(out), dir).exit_code,
      0);
  EXPECT_EQ(loadMesh(out).faceCount(), 320u);
}

TEST(CliSubdivide, RefusesBadLevelsAndOutputs) {
  TempDir dir;
  const std::string in = writeFile(dir.file("cube.off"), kCubeOff);
  test::CommandResult r = runCommand(subdivideCommand(in, dir.file("out.ply"), "5"), dir);
  EXPECT_EQ(r.exit_code, kExitUsage) << r.err;
  EXPECT_NE(r.err.find("levels"), std::string::npos) << r.err;
  const std::string badOut = dir.file("out.xyz");
  r = runCommand(subdivideCommand(in, badOut), dir);
  EXPECT_EQ(r.exit_code, kExitOutputError) << r.err;
  EXPECT_NE(r.err.find(badOut), std::string::npos) << r.err;
  const std::string noFolder = dir.file("no/such/folder/out.ply");
  r = runCommand(subdivideCommand(in, noFolder), dir);
  EXPECT_EQ(r.exit_code, kExitOutputError) << r.err;
  EXPECT_NE(r.err.find(noFolder), std::string::npos) << r.err;
}

TEST(CliSubdivide, Help) {
  TempDir dir;
  const test::CommandResult r = runCommand(cli() + " subdivide --help", dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--levels"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Loop"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace cr
