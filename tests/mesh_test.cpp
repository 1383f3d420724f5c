// SPDX-License-Identifier: MIT
// loadMesh, saveMesh, normals and Loop subdivision. Fixtures are written by the tests into a
// temporary folder; each bad-input class must give a one-line BadInput error that names the file
// and the cause.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <numbers>
#include <tuple>

#include <sys/stat.h>
#include <unistd.h>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/fileutil.h>
#include <random>
#include "test_util.h"

namespace cr {
namespace {

using test::TempDir;
using test::writeFile;

// Float positions written with 9 significant digits read back bit-exact; OpenMesh's OBJ writer
// uses 9 fixed decimals, so OBJ positions are exact to half a unit in the 9th decimal.
constexpr float kObjPositionTolerance = 1e-8f;
// Colors go through 8 bits in every writer.
constexpr float kColorTolerance = 0.5f / 255.0f + 1e-6f;
// File normals are floats written with 9 digits (or binary), renormalized on reading.
constexpr float kNormalTolerance = 1e-6f;

// A polygon soup to write in any format.
struct Soup {
  std::vector<glm::vec3> v;
  std::vector<std::vector<int>> f;
};

// Unit cube, CCW from outside. The bottom uses the diagonal 1-3, so corner 0 has one triangle
// (a right angle) on the bottom and two (45 degrees each) on each of the other two faces.
Soup cube() {
  return {{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}},
          {{0, 3, 1},
           {1, 3, 2},
           {4, 5, 6},
           {4, 6, 7},
           {0, 1, 5},
           {0, 5, 4},
           {3, 7, 6},
           {3, 6, 2},
           {0, 4, 7},
           {0, 7, 3},
           {1, 2, 6},
           {1, 6, 5}}};
}

Soup soupOf(const Mesh& m) {
  Soup s;
  s.v = m.positions;
  for (const glm::uvec3& t : m.triangles) s.f.push_back({int(t.x), int(t.y), int(t.z)});
  return s;
}

std::string num(float x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", double(x));
  return b;
}

// " i j k" for a face, indices offset by `base` (OBJ counts from 1). Built by appending: GCC 12
// warns falsely (-Wrestrict, GCC bug 105329) on `"literal" + std::string` here.
std::string indexList(const std::vector<int>& f, int base = 0) {
  std::string t;
  for (int i : f) {
    t += ' ';
    t += std::to_string(i + base);
  }
  return t;
}

std::string offText(const Soup& s, const std::string& extraVertexText = "") {
  std::string t = "OFF\n" + std::to_string(s.v.size()) + " " + std::to_string(s.f.size()) + " 0\n";
  for (const glm::vec3& p : s.v)
    t += num(p.x) + " " + num(p.y) + " " + num(p.z) + extraVertexText + "\n";
  for (const auto& f : s.f) {
    t += std::to_string(f.size()) + indexList(f) + "\n";
  }
  return t;
}

std::string objText(const Soup& s) {
  std::string t;
  for (const glm::vec3& p : s.v) t += "v " + num(p.x) + " " + num(p.y) + " " + num(p.z) + "\n";
  for (const auto& f : s.f) {
    t += 'f';
    t += indexList(f, 1) + "\n";
  }
  return t;
}

std::string plyAsciiText(const Soup& s) {
  std::string t = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(s.v.size()) +
                  "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                  std::to_string(s.f.size()) +
                  "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const glm::vec3& p : s.v) t += num(p.x) + " " + num(p.y) + " " + num(p.z) + "\n";
  for (const auto& f : s.f) {
    t += std::to_string(f.size()) + indexList(f) + "\n";
  }
  return t;
}

template <class T>
void appendBytes(std::string& out, T value) {
  char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));  // the machines here are little-endian, as the files are
  out.append(b, sizeof(T));
}

// Three little-endian float32 per vertex, as binary PLY and binary OFF store them.
void appendPositions(std::string& t, const Soup& s) {
  for (const glm::vec3& p : s.v) {
    appendBytes(t, p.x);
    appendBytes(t, p.y);
    appendBytes(t, p.z);
  }
}

std::string plyBinary(const Soup& s) {
  std::string t =
      "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(s.v.size()) +
      "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
      std::to_string(s.f.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  appendPositions(t, s);
  for (const auto& f : s.f) {
    appendBytes(t, uint8_t(f.size()));
    for (int i : f) appendBytes(t, int32_t(i));
  }
  return t;
}

// Binary OFF in OpenMesh's layout: int32 counts, float32 vertices, int32 count and indices per
// face.
std::string offBinary(const Soup& s) {
  std::string t = "OFF BINARY\n";
  for (int32_t c : {int32_t(s.v.size()), int32_t(s.f.size()), 0}) appendBytes(t, c);
  appendPositions(t, s);
  for (const auto& f : s.f) {
    appendBytes(t, int32_t(f.size()));
    for (int i : f) appendBytes(t, int32_t(i));
  }
  return t;
}

std::string stlBinary(const Soup& s, uint32_t claimedCount) {
  std::string t(80, ' ');
  appendBytes(t, claimedCount);
  for (const auto& f : s.f) {
    for (int k = 0; k < 3; ++k) appendBytes(t, 0.0f);  // facet normal, ignored
    for (int k = 0; k < 3; ++k) {
      appendBytes(t, s.v[size_t(f[size_t(k)])].x);
      appendBytes(t, s.v[size_t(f[size_t(k)])].y);
      appendBytes(t, s.v[size_t(f[size_t(k)])].z);
    }
    appendBytes(t, uint16_t(0));
  }
  return t;
}

// Runs loadMesh and checks the error: BadInput, one line, naming the file and every word given.
void expectLoadError(const std::string& path, std::initializer_list<const char*> words) {
  SCOPED_TRACE(path);
  try {
    const Mesh m = loadMesh(path);
    ADD_FAILURE() << "loaded " << m.faceCount() << " faces instead of failing";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.code(), ExitCode::BadInput) << msg;
    EXPECT_NE(msg.find(path), std::string::npos) << "message does not name the file: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "message is not one line: " << msg;
    for (const char* w : words)
      EXPECT_NE(msg.find(w), std::string::npos) << "no '" << w << "' in: " << msg;
  }
}

// --- bad input -------------------------------------------------------------------------------

TEST(MeshLoad, MissingFile) {
  TempDir dir;
  expectLoadError(dir.file("nothing-here.off"), {"does not exist"});
}

TEST(MeshLoad, DirectoryInsteadOfFile) {
  TempDir dir;
  std::filesystem::create_directory(dir.file("folder.off"));
  expectLoadError(dir.file("folder.off"), {"directory"});
}

TEST(MeshLoad, UnreadableFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "running as root: permissions do not stop reading";
  TempDir dir;
  const std::string path = writeFile(dir.file("locked.off"), offText(cube()));
  ::chmod(path.c_str(), 0);
  expectLoadError(path, {"cannot be opened"});
}

TEST(MeshLoad, UnknownExtension) {
  TempDir dir;
  expectLoadError(writeFile(dir.file("cube.xyz"), offText(cube())), {"unknown format", ".xyz"});
  expectLoadError(writeFile(dir.file("cube"), offText(cube())), {"no extension"});
}

TEST(MeshLoad, EmptyFileAndNoFaces) {
  TempDir dir;
  expectLoadError(writeFile(dir.file("empty.ply"), ""), {"empty"});
  Soup noFaces = cube();
  noFaces.f.clear();
  expectLoadError(writeFile(dir.file("points.off"), offText(noFaces)), {"no faces"});
  expectLoadError(writeFile(dir.file("points.obj"), objText(noFaces)), {"no faces"});
}

TEST(MeshLoad, NotANumberInText) {
  TempDir dir;
  for (const char* bad : {"nan", "NaN", "-nan"}) {
    Soup s = cube();
    std::string text = offText(s);
    text.replace(text.find("\n1 1 1\n") + 1, 1, bad);  // vertex 6, "1 1 1" -> "nan 1 1"
    expectLoadError(writeFile(dir.file("nan.off"), text), {"vertex 6", "NaN"});
  }
  std::string obj = objText(cube());
  obj.replace(obj.find("v 1 1 1"), 7, "v 1 nan 1");
  expectLoadError(writeFile(dir.file("nan.obj"), obj), {"vertex 6", "NaN"});
}

TEST(MeshLoad, InfinityInTextAndBinary) {
  TempDir dir;
  std::string text = offText(cube());
  text.replace(text.find("\n1 1 1\n") + 1, 1, "inf");
  expectLoadError(writeFile(dir.file("inf.off"), text), {"vertex 6", "infinite"});
  // 1e39 overflows float: the reader would make it infinite.
  text = offText(cube());
  text.replace(text.find("\n1 1 1\n") + 1, 1, "1e39");
  expectLoadError(writeFile(dir.file("overflow.off"), text), {"vertex 6", "1e18"});

  // Binary files carry the bits: the check after reading catches them.
  Soup s = cube();
  s.v[6].y = std::numeric_limits<float>::infinity();
  expectLoadError(writeFile(dir.file("inf.ply"), plyBinary(s)), {"vertex 6", "infinite"});
  s.v[6].y = std::numeric_limits<float>::quiet_NaN();
  expectLoadError(writeFile(dir.file("nan.ply"), plyBinary(s)), {"vertex 6", "NaN"});
  expectLoadError(writeFile(dir.file("nan.stl"), stlBinary(s, uint32_t(s.f.size()))),
                  {"corner", "NaN"});
}

TEST(MeshLoad, CoordinateBeyondEmbreeLimit) {
  TempDir dir;
  std::string text = offText(cube());
  text.replace(text.find("\n1 1 1\n") + 1, 1, "1e19");
  expectLoadError(writeFile(dir.file("huge.off"), text), {"vertex 6", "1e19", "1e18"});
  Soup s = cube();
  s.v[6].z = -1e19f;
  expectLoadError(writeFile(dir.file("huge.ply"), plyBinary(s)), {"vertex 6", "1e18"});
  // Just inside the limit is fine.
  Soup large = cube();
  for (glm::vec3& p : large.v) p = p * 1.8e18f - 0.9e18f;
  const Mesh m = loadMesh(writeFile(dir.file("large.ply"), plyBinary(large)));
  EXPECT_EQ(m.faceCount(), 12u);
  EXPECT_EQ(m.bounds.hi.x, 0.9e18f);
}

TEST(MeshLoad, OnlyDegenerateFaces) {
  TempDir dir;
  // Collinear corners, and a corner repeated at another index.
  const Soup s{{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 0, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 3, 4}}};
  expectLoadError(writeFile(dir.file("flat.off"), offText(s)), {"no non-degenerate face"});
}

TEST(MeshLoad, AbsurdHeaderCountsAreRefusedBeforeReading) {
  TempDir dir;
  const auto start = std::chrono::steady_clock::now();
  std::string off = offText(cube());
  off.replace(off.find("8 12 0"), 6, "1000000000000 12 0");
  expectLoadError(writeFile(dir.file("absurd.off"), off),
                  {"header says", "1000000000000 vertices", "5.5 TiB", "holds only"});
  std::string ply = plyAsciiText(cube());
  ply.replace(ply.find("element face 12"), 15, "element face 99999999999");
  expectLoadError(writeFile(dir.file("absurd.ply"), ply), {"header says", "99999999999 face"});
  std::string bin = plyBinary(cube());
  bin.replace(bin.find("element vertex 8"), 16, "element vertex 4000000000");
  expectLoadError(writeFile(dir.file("absurd-binary.ply"), bin),
                  {"header says", "4000000000 vertex"});
  expectLoadError(writeFile(dir.file("absurd.stl"), stlBinary(cube(), 1'000'000'000)),
                  {"header says", "1000000000 triangles"});
  // Nothing was reserved for those counts: this takes milliseconds, not the seconds (or the
  // bad_alloc) of reserving 10^12 vertices.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0);
}

TEST(MeshLoad, BinaryOff) {
  TempDir dir;
  const Soup s = soupOf(makeIcosphere(2));
  const std::string bin = offBinary(s);
  const Mesh m = loadMesh(writeFile(dir.file("ico.off"), bin));
  EXPECT_EQ(m.faceCount(), 320u);
  EXPECT_EQ(m.positions.size(), 162u);
  EXPECT_EQ(m.report.boundary_edges, 0);
  EXPECT_EQ(m.positions[5], s.v[5]);

  // Cut in its last face record: that face is missing, the rest kept.
  const Mesh cut = loadMesh(writeFile(dir.file("cut.off"), bin.substr(0, bin.size() - 6)));
  EXPECT_EQ(cut.report.truncated_faces, 1);
  EXPECT_EQ(cut.faceCount(), 319u);
  // A face claiming two billion corners (a fuzzer's find: OpenMesh's reader grew a vector to
  // 2 GiB for it) is a record the file does not hold: truncated, not read.
  std::string huge = bin;
  const size_t lastFace = bin.size() - 16;
  std::memcpy(huge.data() + lastFace, "\xf8\xff\xff\x75", 4);
  const Mesh h = loadMesh(writeFile(dir.file("huge.off"), huge));
  EXPECT_EQ(h.report.truncated_faces, 1);
  EXPECT_EQ(h.faceCount(), 319u);
  std::string negative = bin;
  std::memcpy(negative.data() + lastFace, "\xff\xff\xff\xff", 4);
  expectLoadError(writeFile(dir.file("negative.off"), negative),
                  {"face 319", "negative number of corners"});
  // An index past the vertices refuses that face, counted.
  std::string bad = bin;
  const int32_t past = 162;
  std::memcpy(bad.data() + lastFace + 4, &past, 4);
  const Mesh b = loadMesh(writeFile(dir.file("bad.off"), bad));
  EXPECT_EQ(b.report.dropped_invalid, 1);
  EXPECT_EQ(b.faceCount(), 319u);
  expectLoadError(writeFile(dir.file("c.off"), "C" + bin), {"binary OFF with colors"});
  expectLoadError(writeFile(dir.file("short.off"), bin.substr(0, 11 + 12 + 100)),
                  {"truncated", "162 vertices"});
}

// OBJ corners are checked before OpenMesh reads the file: its reader asserts on a corner without
// a vertex index (a fuzzer's find) and does not check texture coordinate and normal indices.
TEST(MeshLoad, ObjCornersAreChecked) {
  TempDir dir;
  const std::string v = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\n";
  const Mesh ok = loadMesh(writeFile(dir.file("ok.obj"), v + "f 1//1 2//1 3//1\nf -4 -3 -1\n"));
  EXPECT_EQ(ok.faceCount(), 2u);
  expectLoadError(writeFile(dir.file("a.obj"), v + "f /1/1 2 3\n"),
                  {"line 6", "'/1/1'", "no vertex index"});
  // A vertex index out of range is OpenMesh's to refuse with its face
  // (CountsFacesWithInvalidIndices).
  EXPECT_EQ(loadMesh(writeFile(dir.file("b.obj"), v + "f 1 2 5\nf 1 2 4\n")).report.dropped_invalid,
            1);
  expectLoadError(writeFile(dir.file("d.obj"), v + "f 1 0 2\n"), {"'0'", "non-zero"});
  expectLoadError(writeFile(dir.file("e.obj"), v + "f 1//2 2//1 3//1\n"),
                  {"normal 2", "1 are defined"});
  expectLoadError(writeFile(dir.file("f.obj"), v + "f 1/1 2 3\n"),
                  {"texture coordinate 1", "0 are defined"});
  expectLoadError(writeFile(dir.file("g.obj"), v + "f 1 2\n"), {"fewer than 3 corners"});
  expectLoadError(writeFile(dir.file("h.obj"), v + "f 1/1/1/1 2 3\n"), {"more than three indices"});
  expectLoadError(writeFile(dir.file("i.obj"), v + "vn 0 up 1\nf 1 2 3\n"),
                  {"normal 1 (line 6)", "'up'", "not a number"});
}

TEST(MeshLoad, TruncatedVerticesAreAnError) {
  TempDir dir;
  const Soup s = soupOf(makeIcosphere(2));  // 162 vertices, 320 faces: enough bytes for the bound
  std::string off = offText(s);
  size_t cut = 0;
  for (int line = 0; line < 2 + 150; ++line) cut = off.find('\n', cut) + 1;
  expectLoadError(writeFile(dir.file("cut.off"), off.substr(0, cut + 4)),
                  {"truncated", "162 vertices"});
  const std::string obj = objText(s);
  expectLoadError(writeFile(dir.file("cut.obj"), obj.substr(0, obj.find("\nv ", 200) + 4)),
                  {"truncated"});
  std::string ply = plyAsciiText(s);
  cut = ply.find("end_header\n") + 11;
  for (int line = 0; line < 150; ++line) cut = ply.find('\n', cut) + 1;
  expectLoadError(writeFile(dir.file("cut.ply"), ply.substr(0, cut)),
                  {"truncated", "162 vertices"});
}

TEST(MeshLoad, TruncatedFacesAreReportedAsMissing) {
  TempDir dir;
  const Soup s = soupOf(makeIcosphere(2));
  const std::string off = offText(s);
  size_t cut = 0;
  for (int line = 0; line < 2 + 162 + 300; ++line) cut = off.find('\n', cut) + 1;
  // In the middle of face record 300: OpenMesh alone would invent faces from the last one.
  const Mesh m = loadMesh(writeFile(dir.file("cut.off"), off.substr(0, cut + 3)));
  EXPECT_EQ(m.report.header_faces, 320);
  EXPECT_EQ(m.report.truncated_faces, 20);
  EXPECT_EQ(m.report.dropped_duplicate, 0);
  EXPECT_EQ(m.report.duplicated_vertices, 0);
  EXPECT_EQ(m.faceCount(), 300u);
  EXPECT_GT(m.report.boundary_edges, 0);
  EXPECT_NE(formatLoadReport(m.report).find("truncated"), std::string::npos);

  const std::string bin = plyBinary(s);
  const Mesh b = loadMesh(writeFile(dir.file("cut.ply"), bin.substr(0, bin.size() - 13 * 20 - 5)));
  EXPECT_EQ(b.report.truncated_faces, 21);
  EXPECT_EQ(b.faceCount(), 299u);

  const std::string ascii = plyAsciiText(s);
  const Mesh a = loadMesh(writeFile(dir.file("cut-ascii.ply"), ascii.substr(0, ascii.size() - 40)));
  EXPECT_GT(a.report.truncated_faces, 0);
  EXPECT_EQ(a.faceCount() + size_t(a.report.truncated_faces), 320u);

  // Binary STL has no records to count but its size: a short file is refused.
  const std::string stl = stlBinary(s, uint32_t(s.f.size()));
  expectLoadError(writeFile(dir.file("cut.stl"), stl.substr(0, stl.size() - 70)),
                  {"header says", "320 triangles"});
}

// --- what is dropped and counted --------------------------------------------------------------

TEST(MeshLoad, CleanCubeHasNothingToReport) {
  TempDir dir;
  for (const auto& [name, text] : {std::pair{"cube.off", offText(cube())},
                                   {"cube.obj", objText(cube())},
                                   {"cube.ply", plyAsciiText(cube())},
                                   {"cube-bin.ply", plyBinary(cube())},
                                   {"cube.stl", stlBinary(cube(), 12)}}) {
    SCOPED_TRACE(name);
    const Mesh m = loadMesh(writeFile(dir.file(name), text));
    EXPECT_EQ(m.faceCount(), 12u);
    EXPECT_EQ(m.positions.size(), 8u);
    EXPECT_EQ(m.report.dropped_invalid + m.report.dropped_degenerate + m.report.dropped_duplicate,
              0);
    EXPECT_EQ(m.report.boundary_edges + m.report.inconsistent_edges + m.report.nonmanifold_edges,
              0);
    EXPECT_EQ(m.report.truncated_faces, 0);
    EXPECT_NEAR(signedVolume(m), 1.0, 1e-6);
    EXPECT_EQ(m.bounds.lo, glm::vec3(0.0f));
    EXPECT_EQ(m.bounds.hi, glm::vec3(1.0f));
    EXPECT_EQ(formatLoadReport(m.report).find("warning"), std::string::npos)
        << formatLoadReport(m.report);
  }
}

TEST(MeshLoad, CountsFacesWithInvalidIndices) {
  TempDir dir;
  Soup s = cube();
  s.f.push_back({0, 1, 99});
  s.f.push_back({2, 3, 8});
  for (const auto& [name, text] : {std::pair{"bad-index.off", offText(s)},
                                   {"bad-index.ply", plyBinary(s)},
                                   {"bad-index.obj", objText(s)}}) {
    SCOPED_TRACE(name);
    const Mesh m = loadMesh(writeFile(dir.file(name), text));
    EXPECT_EQ(m.report.dropped_invalid, 2);
    EXPECT_EQ(m.faceCount(), 12u);
    EXPECT_NE(formatLoadReport(m.report).find("refused"), std::string::npos);
  }
}

TEST(MeshLoad, CountsDegenerateAndDuplicateTriangles) {
  TempDir dir;
  Soup s = cube();
  s.v.push_back({0, 0, 0});     // 8: same point as 0
  s.v.push_back({0.5f, 0, 0});  // 9: on the edge 0-1
  s.f.push_back({8, 0, 1});     // the same point twice (two indices, one position)
  s.f.push_back({0, 9, 1});     // zero area
  s.f.push_back({1, 2, 6});     // repeats a face exactly
  s.f.push_back({6, 2, 1});     // the same face, other orientation
  s.f.push_back({8, 3, 1});     // the first bottom face, through the copy of vertex 0
  const Mesh m = loadMesh(writeFile(dir.file("messy.off"), offText(s)));
  EXPECT_EQ(m.report.dropped_degenerate, 2);
  EXPECT_EQ(m.report.dropped_duplicate, 3);
  EXPECT_EQ(m.faceCount(), 12u);
  EXPECT_EQ(m.report.unreferenced_vertices, 2);  // 8 and 9: only dropped faces use them
  EXPECT_EQ(m.positions.size(), 8u);
  EXPECT_EQ(m.report.boundary_edges, 0);
  const std::string summary = formatLoadReport(m.report);
  EXPECT_NE(summary.find("degenerate"), std::string::npos) << summary;
  EXPECT_NE(summary.find("duplicate"), std::string::npos) << summary;
}

TEST(MeshLoad, NonManifoldFacesKeepTheFileVertices) {
  TempDir dir;
  // Three triangles on the edge 0-1. The readers keep the file's indices as they are (OpenMesh's
  // re-added the third with copied vertices, which were mapped back).
  const Soup s{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, -1, 0}},
               {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}}};
  for (const auto& [name, text, copies] : {std::tuple{"fin.off", offText(s), false},
                                           {"fin.ply", plyBinary(s), false},
                                           {"fin.obj", objText(s), false}}) {
    SCOPED_TRACE(name);
    const Mesh m = loadMesh(writeFile(dir.file(name), text));
    EXPECT_EQ(m.faceCount(), 3u);
    EXPECT_EQ(m.positions.size(), 5u);
    EXPECT_EQ(m.report.duplicated_vertices > 0, copies);
    EXPECT_EQ(m.report.unreferenced_vertices, 0);
    EXPECT_EQ(m.triangles[2], glm::uvec3(0, 1, 4));
    EXPECT_EQ(m.report.nonmanifold_edges, 1);
    EXPECT_NE(formatLoadReport(m.report).find("non-manifold"), std::string::npos);
  }
}

TEST(MeshLoad, OpenAndInconsistentMeshesAreCounted) {
  TempDir dir;
  Soup open = cube();
  open.f.pop_back();
  const Mesh o = loadMesh(writeFile(dir.file("open.off"), offText(open)));
  EXPECT_EQ(o.report.boundary_edges, 3);
  EXPECT_NE(formatLoadReport(o.report).find("open"), std::string::npos);

  Soup flipped = cube();
  std::swap(flipped.f[2][1], flipped.f[2][2]);
  const Mesh f = loadMesh(writeFile(dir.file("flipped.off"), offText(flipped)));
  // The one triangle wound against its three neighbours is re-wound, and said so.
  EXPECT_EQ(f.report.rewound_triangles, 1);
  EXPECT_EQ(f.report.inconsistent_edges, 0);
  EXPECT_GT(signedVolume(f), 0.0);
  EXPECT_NE(formatLoadReport(f.report).find("1 triangles re-wound"), std::string::npos);
}

TEST(MeshLoad, ShuffledWindingsAreMadeConsistentAndOutward) {
  // A sphere with a third of its triangles wound the other way, and a second, smaller sphere
  // beside it wound entirely inside out but for one triangle: each closed piece ends consistent
  // and outward, an open piece the way most of it was.
  TempDir dir;
  Mesh a = makeIcosphere(2, 1.0f);
  Mesh b = makeIcosphere(1, 0.5f, glm::vec3(3.0f, 0.0f, 0.0f));
  std::mt19937 rng(7);
  Soup soup;
  for (const glm::vec3& p : a.positions) soup.v.push_back(p);
  for (const glm::vec3& p : b.positions) soup.v.push_back(p);
  int wrong = 0;
  for (const glm::uvec3& t : a.triangles) {
    const bool flip = rng() % 3 == 0;
    wrong += flip ? 1 : 0;
    soup.f.push_back(flip ? std::vector<int>{int(t.x), int(t.z), int(t.y)}
                          : std::vector<int>{int(t.x), int(t.y), int(t.z)});
  }
  const int base = int(a.positions.size());
  for (size_t k = 0; k < b.triangles.size(); ++k) {
    const glm::uvec3 t = b.triangles[k] + glm::uvec3(uint32_t(base));
    soup.f.push_back(k == 0 ? std::vector<int>{int(t.x), int(t.y), int(t.z)}
                            : std::vector<int>{int(t.x), int(t.z), int(t.y)});
  }
  const Mesh m = loadMesh(writeFile(dir.file("shuffled.off"), offText(soup)));
  EXPECT_EQ(m.report.inconsistent_edges, 0);
  EXPECT_EQ(m.report.rewound_triangles, int64_t(wrong) + int64_t(b.triangles.size()) - 1);
  const double expected = 4.0 / 3.0 * M_PI * (1.0 + 0.125);
  EXPECT_NEAR(signedVolume(m), expected, 0.1 * expected);  // the icospheres are a little smaller
  for (size_t k = 0; k < m.triangles.size(); ++k) {
    // Every normal points away from its sphere's center.
    const glm::uvec3 t = m.triangles[k];
    const glm::vec3 p0 = m.positions[t.x], p1 = m.positions[t.y], p2 = m.positions[t.z];
    const glm::vec3 c = p0.x > 2.0f ? glm::vec3(3.0f, 0.0f, 0.0f) : glm::vec3(0.0f);
    EXPECT_GT(glm::dot(glm::cross(p1 - p0, p2 - p0), (p0 + p1 + p2) / 3.0f - c), 0.0f) << k;
  }
  // An open piece (the first sphere's top cap) keeps the winding most of it had.
  Soup cap;
  cap.v = soup.v;
  int capWrong = 0, capFaces = 0;
  for (size_t k = 0; k < a.triangles.size(); ++k) {
    const glm::uvec3 t = a.triangles[k];
    if ((a.positions[t.x].z + a.positions[t.y].z + a.positions[t.z].z) / 3.0f < 0.3f) continue;
    const bool flip = capFaces % 4 == 1;
    capWrong += flip ? 1 : 0;
    ++capFaces;
    cap.f.push_back(flip ? std::vector<int>{int(t.x), int(t.z), int(t.y)}
                         : std::vector<int>{int(t.x), int(t.y), int(t.z)});
  }
  const Mesh c = loadMesh(writeFile(dir.file("cap.off"), offText(cap)));
  EXPECT_GT(c.report.boundary_edges, 0);
  EXPECT_EQ(c.report.inconsistent_edges, 0);
  EXPECT_EQ(c.report.rewound_triangles, capWrong);
}

TEST(MeshLoad, PolygonsAreFanTriangulated) {
  TempDir dir;
  const Soup quads{
      {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}},
      {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {3, 7, 6, 2}, {0, 4, 7, 3}, {1, 2, 6, 5}}};
  for (const auto& [name, text] : {std::pair{"quads.off", offText(quads)},
                                   {"quads.obj", objText(quads)},
                                   {"quads.ply", plyAsciiText(quads)}}) {
    SCOPED_TRACE(name);
    const Mesh m = loadMesh(writeFile(dir.file(name), text));
    EXPECT_EQ(m.report.loaded_polygons, 6);
    EXPECT_EQ(m.faceCount(), 12u);
    EXPECT_EQ(m.report.boundary_edges + m.report.inconsistent_edges, 0);
    EXPECT_NEAR(signedVolume(m), 1.0, 1e-6);
  }
}

TEST(MeshLoad, OffWithCommentsCountsOnTheHeaderLineAndFaceColors) {
  TempDir dir;
  // OpenMesh's OFF reader knows neither; CGAL's data files have both kinds of comment.
  std::string text = "# made by hand\nOFF 8 12 0\n# vertices\n";
  const Soup s = cube();
  for (const glm::vec3& p : s.v)
    text += num(p.x) + "  " + num(p.y) + "\t" + num(p.z) + "   # a corner\n";
  text += "\n";
  // A face color, which OFF allows without a C header; OpenMesh would read it as the next face.
  for (const auto& f : s.f) text += std::to_string(f.size()) + indexList(f) + " 0.7 0 0\r\n";
  const Mesh m = loadMesh(writeFile(dir.file("comments.off"), text));
  EXPECT_EQ(m.faceCount(), 12u);
  EXPECT_NEAR(signedVolume(m), 1.0, 1e-6);
}

// --- colors and normals -----------------------------------------------------------------------

TEST(MeshLoad, KeepsVertexColors) {
  TempDir dir;
  const Soup s = cube();
  std::string coff = offText(s, " 255 0 0");
  coff.replace(0, 3, "COFF");
  std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float "
      "z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 12\n"
      "property list uchar int vertex_indices\nend_header\n";
  std::string obj;
  for (const glm::vec3& p : s.v) {
    ply += num(p.x) + " " + num(p.y) + " " + num(p.z) + " 255 0 0\n";
    obj += "v " + num(p.x) + " " + num(p.y) + " " + num(p.z) + " 1 0 0\n";
  }
  for (const auto& f : s.f) {
    ply += std::to_string(f.size()) + indexList(f) + "\n";
    obj += 'f';
    obj += indexList(f, 1) + "\n";
  }
  for (const auto& [name, text] :
       {std::pair{"red.off", coff}, {"red.ply", ply}, {"red.obj", obj}}) {
    SCOPED_TRACE(name);
    const Mesh m = loadMesh(writeFile(dir.file(name), text));
    EXPECT_TRUE(m.report.file_colors);
    ASSERT_EQ(m.colors.size(), m.positions.size());
    for (const glm::vec3& c : m.colors) EXPECT_EQ(c, glm::vec3(1, 0, 0));
  }
  const Mesh plain = loadMesh(writeFile(dir.file("plain.off"), offText(s)));
  EXPECT_FALSE(plain.report.file_colors);
  ASSERT_EQ(plain.colors.size(), plain.positions.size());
  for (const glm::vec3& c : plain.colors) EXPECT_EQ(c, glm::vec3(1.0f));
}

TEST(MeshNormals, AngleWeightedAtACubeCorner) {
  TempDir dir;
  const Mesh m = loadMesh(writeFile(dir.file("cube.off"), offText(cube())));
  EXPECT_FALSE(m.report.file_normals);
  // Each of the three faces at a corner meets it with a right angle however it is split, so
  // the angle-weighted normal is the diagonal. Corner 0 is split unevenly (see cube()): an
  // unweighted or area-weighted sum would tilt towards the two faces split there.
  const glm::vec3 diagonal = glm::normalize(glm::vec3(-1, -1, -1));
  EXPECT_NEAR(glm::distance(m.normals[0], diagonal), 0.0f, 1e-6f)
      << m.normals[0].x << " " << m.normals[0].y << " " << m.normals[0].z;
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const glm::vec3 expected = glm::normalize(m.positions[i] - glm::vec3(0.5f));
    EXPECT_NEAR(glm::distance(m.normals[i], expected), 0.0f, 1e-6f) << "vertex " << i;
  }
  const glm::vec3 unweighted = glm::normalize(glm::vec3(-2, -2, -1));  // what the sum would give
  EXPECT_GT(glm::distance(unweighted, diagonal), 0.1f);
}

TEST(MeshNormals, SplitVerticesShareTheirNormal) {
  // Every face of makeBox has its own vertices; welded by position, a corner's copies all get
  // the same (diagonal) normal.
  Mesh box = makeBox(glm::vec3(0), glm::vec3(1), 1);
  computeAngleWeightedNormals(box);
  const glm::vec3 diagonal = glm::normalize(glm::vec3(1, 1, 1));
  int corners = 0;
  for (size_t i = 0; i < box.positions.size(); ++i)
    if (box.positions[i] == glm::vec3(1)) {
      ++corners;
      EXPECT_NEAR(glm::distance(box.normals[i], diagonal), 0.0f, 1e-6f);
    }
  EXPECT_EQ(corners, 3);
}

TEST(MeshNormals, VertexWithoutFaceGetsAFixedUnitNormal) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {5, 5, 5}};
  m.triangles = {{0, 1, 2}};  // zero area
  computeAngleWeightedNormals(m);
  ASSERT_EQ(m.normals.size(), 4u);
  for (const glm::vec3& n : m.normals) EXPECT_NEAR(glm::length(n), 1.0f, 1e-6f);
  EXPECT_EQ(m.normals[3], m.normals[0]);
}

TEST(MeshLoad, UsesFileNormals) {
  TempDir dir;
  std::string noff = offText(cube(), " 0 0.6 0.8");
  noff.replace(0, 3, "NOFF");
  const Mesh m = loadMesh(writeFile(dir.file("normals.off"), noff));
  EXPECT_TRUE(m.report.file_normals);
  for (const glm::vec3& n : m.normals)
    EXPECT_NEAR(glm::distance(n, glm::vec3(0, 0.6f, 0.8f)), 0.0f, 1e-6f);
}

// --- saving -----------------------------------------------------------------------------------

Mesh coloredSphere() {
  Mesh m = makeIcosphere(2, 1.5f, glm::vec3(0.25f, -1.0f, 3.0f));
  for (size_t i = 0; i < m.colors.size(); ++i)
    m.colors[i] = glm::vec3(float(i % 7) / 6.0f, float(i % 3) / 2.0f, 0.25f);
  return m;
}

TEST(MeshSave, RoundTripEveryFormat) {
  TempDir dir;
  const Mesh original = coloredSphere();
  for (const char* ext : {"ply", "off", "obj", "stl", "PLY"}) {
    SCOPED_TRACE(ext);
    const std::string path = dir.file(std::string("sphere.") + ext);
    saveMesh(original, path);
    const Mesh back = loadMesh(path);
    ASSERT_EQ(back.faceCount(), original.faceCount());
    EXPECT_EQ(back.report.boundary_edges + back.report.inconsistent_edges, 0);
    EXPECT_NEAR(signedVolume(back), signedVolume(original), 1e-5 * signedVolume(original));
    const std::string e = lowerExtension(path);
    if (e == "stl") {
      // Geometry only; the reader merges corners, so the vertex order is its own.
      EXPECT_EQ(back.positions.size(), original.positions.size());
      EXPECT_FALSE(back.report.file_colors);
      continue;
    }
    ASSERT_EQ(back.positions.size(), original.positions.size());
    EXPECT_TRUE(back.report.file_normals);
    EXPECT_EQ(back.report.file_colors, e != "obj");  // OpenMesh's OBJ writer has no colors
    const float positionTolerance = e == "obj" ? kObjPositionTolerance : 0.0f;
    for (size_t i = 0; i < original.positions.size(); ++i) {
      ASSERT_LE(glm::distance(back.positions[i], original.positions[i]), positionTolerance)
          << "vertex " << i;
      ASSERT_LE(glm::distance(back.normals[i], original.normals[i]), kNormalTolerance)
          << "vertex " << i;
      if (e != "obj") {
        const glm::vec3 d = glm::abs(back.colors[i] - original.colors[i]);
        ASSERT_LE(std::max({d.x, d.y, d.z}), kColorTolerance) << "vertex " << i;
      }
    }
    for (size_t t = 0; t < original.triangles.size(); ++t) {
      // The same corners in the same cyclic order; OpenMesh may start a face at another corner.
      const glm::uvec3 a = original.triangles[t], b = back.triangles[t];
      ASSERT_TRUE(b == a || b == glm::uvec3(a.y, a.z, a.x) || b == glm::uvec3(a.z, a.x, a.y))
          << "triangle " << t;
    }
  }
  // Nothing but the outputs: no temporary file left behind.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path()))
    files += entry.is_regular_file();
  EXPECT_EQ(files, 5);
}

// Many faces on one edge: every face past the second gets its own three vertices in the writer's
// halfedge mesh, so its vertex arrays grow far past what was reserved while faces are added. The
// copies must carry their positions (they once read the point through a reference that the
// growth left dangling: a crash on refined_elephant's reconstruction). 20,000 faces make the
// arrays larger than the allocator's mmap threshold, so a dangling read faults at once.
TEST(MeshSave, ManyFacesOnOneEdgeKeepTheirPositions) {
  TempDir dir;
  Mesh fan;
  fan.positions = {{0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 1.0f}};
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const float a = 6.2831853f * float(i) / float(n);
    fan.positions.push_back({std::cos(a), std::sin(a), 0.5f});
    fan.triangles.push_back({0u, 1u, uint32_t(2 + i)});
  }
  fan.normals.assign(fan.positions.size(), glm::vec3(0.0f, 0.0f, 1.0f));
  fan.colors.assign(fan.positions.size(), glm::vec3(1.0f));
  const std::string path = dir.file("fan.ply");
  saveMesh(fan, path);
  const Mesh back = loadMesh(path);
  ASSERT_EQ(back.faceCount(), fan.faceCount());
  for (size_t t = 0; t < fan.triangles.size(); t += 997)
    for (int c = 0; c < 3; ++c)
      ASSERT_EQ(back.positions[back.triangles[t][c]], fan.positions[fan.triangles[t][c]])
          << "face " << t;
}

TEST(MeshSave, ErrorsNameTheFile) {
  TempDir dir;
  const Mesh m = makeIcosphere(0);
  for (const std::string& path : {dir.file("sphere.xyz"), dir.file("no-such-folder/sphere.ply")}) {
    try {
      saveMesh(m, path);
      ADD_FAILURE() << "saved " << path;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::OutputError);
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

// --- subdivision ------------------------------------------------------------------------------

TEST(MeshSubdivide, FourTimesTheFacesPerLevelAndStaysClosed) {
  const Mesh sphere = makeIcosphere(1);
  for (int levels = 0; levels <= 3; ++levels) {
    SCOPED_TRACE(levels);
    const Mesh fine = subdivideLoop(sphere, levels);
    EXPECT_EQ(fine.faceCount(), sphere.faceCount() << (2 * levels));
    const EdgeCounts e = countEdges(fine);
    EXPECT_EQ(e.boundary + e.inconsistent + e.nonmanifold, 0);
    EXPECT_GT(signedVolume(fine), 0.0);
    ASSERT_EQ(fine.normals.size(), fine.positions.size());
    ASSERT_EQ(fine.colors.size(), fine.positions.size());
    for (const glm::vec3& n : fine.normals) ASSERT_NEAR(glm::length(n), 1.0f, 1e-5f);
    // Loop's limit surface lies inside the control mesh of a convex shape.
    EXPECT_LE(signedVolume(fine), signedVolume(sphere) * (1 + 1e-9));
  }
}

TEST(MeshSubdivide, WeldsSplitVerticesSoTheBoxStaysClosed) {
  const Mesh box = makeBox(glm::vec3(-1), glm::vec3(1), 2);
  const Mesh fine = subdivideLoop(box, 2);
  EXPECT_EQ(fine.faceCount(), box.faceCount() * 16);
  EXPECT_EQ(fine.report.boundary_edges, 0);
  EXPECT_EQ(countEdges(fine).boundary, 0);
  // Welded: one vertex per point of the surface, not one per face.
  EXPECT_LT(fine.positions.size(), fine.faceCount());
}

TEST(MeshSubdivide, OpenMeshKeepsItsBoundaryAndColorsAreSubdivided) {
  Mesh tri;
  tri.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tri.colors = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  tri.triangles = {{0, 1, 2}};
  computeAngleWeightedNormals(tri);
  const Mesh fine = subdivideLoop(tri, 2);
  EXPECT_EQ(fine.faceCount(), 16u);
  EXPECT_EQ(fine.report.boundary_edges, 12);
  ASSERT_EQ(fine.colors.size(), fine.positions.size());
  bool mixed = false;
  for (size_t i = 0; i < fine.colors.size(); ++i) {
    const glm::vec3 c = fine.colors[i];
    EXPECT_GE(std::min({c.r, c.g, c.b}), 0.0f);
    EXPECT_LE(std::max({c.r, c.g, c.b}), 1.0f);
    // Loop's boundary rules are the same masks for colors as for points: color and position
    // stay in the same barycentric relation to the corners.
    const glm::vec3 p = fine.positions[i];
    EXPECT_NEAR(c.g, p.x, 1e-5f);
    EXPECT_NEAR(c.b, p.y, 1e-5f);
    mixed = mixed || (c.r > 0.1f && c.g > 0.1f);
  }
  EXPECT_TRUE(mixed);
}

TEST(MeshSubdivide, HighValenceVertex) {
  // A cone whose apex has valence 64, more than LoopT's default weight table holds.
  Mesh cone;
  const int n = 64;
  cone.positions.push_back({0, 0, 1});
  cone.positions.push_back({0, 0, 0});
  for (int i = 0; i < n; ++i) {
    const float a = 2.0f * std::numbers::pi_v<float> * float(i) / float(n);
    cone.positions.push_back({std::cos(a), std::sin(a), 0});
  }
  for (int i = 0; i < n; ++i) {
    const uint32_t a = uint32_t(2 + i), b = uint32_t(2 + (i + 1) % n);
    cone.triangles.push_back({0, a, b});
    cone.triangles.push_back({1, b, a});
  }
  cone.colors.assign(cone.positions.size(), glm::vec3(1));
  const Mesh fine = subdivideLoop(cone, 1);
  EXPECT_EQ(fine.faceCount(), cone.faceCount() * 4);
  EXPECT_EQ(countEdges(fine).boundary, 0);
  for (const glm::vec3& p : fine.positions) ASSERT_LT(glm::length(p), 1.5f);
  EXPECT_GT(signedVolume(fine), 0.0);
}

TEST(MeshSubdivide, RejectsNegativeLevels) {
  EXPECT_THROW(subdivideLoop(makeIcosphere(0), -1), std::invalid_argument);
}

// --- real meshes ------------------------------------------------------------------------------

// The demo mesh as scripts/fetch-data.sh puts it in data/meshes (CUBERELIEF_DATA elsewhere); a
// missing file fails, as CI always fetches it.
TEST(MeshLoad, CgalBunny) {
  const char* data = std::getenv("CUBERELIEF_DATA");
  const std::string path =
      (data && *data ? std::string(data) : std::string(CUBERELIEF_SOURCE_DIR) + "/data") +
      "/meshes/bunny00.off";
  ASSERT_TRUE(std::filesystem::exists(path)) << path << " is missing: run scripts/fetch-data.sh";
  const Mesh m = loadMesh(path);
  EXPECT_EQ(m.faceCount(), 75408u);
  EXPECT_GT(signedVolume(m), 0.0);
}

}  // namespace
}  // namespace cr
