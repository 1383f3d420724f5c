// SPDX-License-Identifier: MIT
// The cell projections (shaders/projection.glsl through projection.h) for all 64 face
// configurations: every point of the cell projects onto a domain face, unproject inverts project,
// and every point of a texel's projection line projects back onto that texel.
#include <fstream>
#include <iomanip>
#include <random>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <cuberelief/cells/cases.h>
#include <cuberelief/cells/projection.h>

#include "test_util.h"

namespace cr {
namespace {

using test::SplitMix64;

using glsl::CellPoint;
using glsl::CellProjection;

// Round trip bound from the requirements: 1e-5 of a cell. Float math in [0,1] is good to a few
// 1e-7, so this leaves two orders of magnitude for the division and normalization involved.
constexpr float kRoundTripTol = 1e-5f;
// The same bound for distances and (u,v) along a projection line.
constexpr float kLineTol = 1e-5f;
constexpr int kPointsPerConfiguration = 20000;
constexpr int kLineMapSize = 8;   // texels per side when walking projection lines
constexpr int kLineSamples = 16;  // points per projection line

std::string str(const glm::vec3& v) {
  std::ostringstream os;
  os << std::setprecision(9) << "(" << v.x << ", " << v.y << ", " << v.z << ")";
  return os.str();
}

std::string describe(const CellProjection& c) {
  std::ostringstream os;
  os.precision(9);
  os << "projection{kind " << c.kind << ", domain 0x" << std::hex << c.domainMask << std::dec
     << ", origin " << str(c.origin) << ", axis " << str(c.axis) << "}";
  return os.str();
}

// Everything project/unproject promise for one point q of the closed cell.
::testing::AssertionResult projectsOntoDomain(const CellProjection& c, glm::vec3 q) {
  CellPoint r = glsl::projectInCell(c, q);
  auto fail = [&]() {
    auto f = ::testing::AssertionFailure();
    f << std::setprecision(9) << describe(c) << " q " << str(q) << " -> face " << r.face << " uv ("
      << r.uv.x << ", " << r.uv.y << ") P' " << str(r.facePoint) << " dist " << r.dist << " L "
      << r.lineLength << ": ";
    return f;
  };
  if (r.face < 0 || r.face > 5 || !glsl::isDomainFace(c, r.face))
    return fail() << "not a domain face";
  if (r.facePoint[r.face / 2] != float(r.face % 2)) return fail() << "P' is not on its face";
  if (r.uv.x < 0.0f || r.uv.x > 1.0f || r.uv.y < 0.0f || r.uv.y > 1.0f)
    return fail() << "uv outside [0,1]^2";
  if (glsl::facePointFromUV(r.face, r.uv) != r.facePoint) return fail() << "uv do not give P'";
  if (std::abs(r.dist - glm::length(r.facePoint - q)) > kRoundTripTol)
    return fail() << "dist is not |P - P'|";
  if (r.dist > r.lineLength + kRoundTripTol) return fail() << "dist beyond the line's end";
  glm::vec3 back = glsl::unprojectInCell(c, r.face, r.uv, r.dist);
  if (glm::length(back - q) > kRoundTripTol)
    return fail() << "unproject gives " << str(back) << ", off by " << glm::length(back - q);
  return ::testing::AssertionSuccess();
}

// Random points of the cell, with some coordinates snapped to the cell's boundary, to the
// projection's origin, or to within a hair of it, where the direction is (nearly) undefined.
glm::vec3 randomCellPoint(SplitMix64& rng, const CellProjection& c) {
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::uniform_int_distribution<int> pick(0, 9);
  const float hairs[4] = {1e-7f, 1e-20f, 1e-30f, 1e-40f};  // the last one a denormal
  glm::vec3 q(u01(rng), u01(rng), u01(rng));
  for (int i = 0; i < 3; ++i) {
    int k = pick(rng);
    if (k == 0) q[i] = 0.0f;
    if (k == 1) q[i] = 1.0f;
    if (k == 2) q[i] = c.origin[i];
    if (k == 3) q[i] = glm::clamp(c.origin[i] + hairs[pick(rng) % 4], 0.0f, 1.0f);
  }
  return q;
}

// The points where every projection kind's direction is undefined or on a tie, and the lattice of
// corners, edge middles and face centers.
std::vector<glm::vec3> specialPoints(const CellProjection& c) {
  std::vector<glm::vec3> pts = {c.origin};
  for (int x = 0; x <= 2; ++x)
    for (int y = 0; y <= 2; ++y)
      for (int z = 0; z <= 2; ++z) pts.push_back(0.5f * glm::vec3(x, y, z));
  for (float s : {0.0f, 0.3f, 1.0f}) pts.push_back(glm::clamp(c.origin + s * c.axis, 0.0f, 1.0f));
  return pts;
}

void checkWholeCell(const CellProjection& c, uint32_t seed, int points) {
  for (const glm::vec3& q : specialPoints(c)) EXPECT_TRUE(projectsOntoDomain(c, q));
  int failures = 0;
  for (int i = 0; i < points && failures < 5; ++i) {
    SplitMix64 rng(uint64_t(seed) << 32 | uint32_t(i));
    glm::vec3 q = randomCellPoint(rng, c);
    ::testing::AssertionResult ok = projectsOntoDomain(c, q);
    if (!ok) ++failures;
    EXPECT_TRUE(ok) << "seed " << seed << " point " << i;
  }
}

TEST(Projection, EveryPointProjectsOntoADomainFaceAndBack) {
  for (int m = 0; m < 64; ++m) {
    SCOPED_TRACE("external faces 0x" + std::to_string(m) + ", case " +
                 baseCaseName(classifyFaces(uint8_t(m)).baseCase));
    checkWholeCell(paperProjection(uint8_t(m)), uint32_t(m), kPointsPerConfiguration);
  }
}

// Points slightly outside the cell (world-to-local rounding) are clamped, not extrapolated.
TEST(Projection, PointsJustOutsideTheCellAreClampedIn) {
  for (int m = 0; m < 64; ++m) {
    CellProjection c = paperProjection(uint8_t(m));
    for (float o : {-1e-6f, 1.0f + 1e-6f}) {
      glm::vec3 q(o, 0.5f, 0.25f);
      glsl::CellPoint r = glsl::projectInCell(c, q);
      EXPECT_TRUE(glsl::isDomainFace(c, r.face)) << describe(c) << " q " << str(q);
      EXPECT_TRUE(projectsOntoDomain(c, glm::clamp(q, 0.0f, 1.0f)));
    }
  }
}

void checkProjectionLines(const CellProjection& c, float minLength) {
  for (int f = 0; f < 6; ++f) {
    if (!glsl::isDomainFace(c, f)) continue;
    for (int j = 0; j < kLineMapSize; ++j)
      for (int i = 0; i < kLineMapSize; ++i) {
        glm::vec2 uv = glsl::texelCenterUV(glm::ivec2(i, j), kLineMapSize);
        glsl::ProjectionLine line = glsl::projectionLine(c, f, uv);
        ASSERT_GE(line.length, minLength)
            << describe(c) << " face " << f << " texel " << i << "," << j;
        EXPECT_NEAR(glm::length(line.dir), 1.0f, kLineTol);
        // Strictly inside the segment: its end is the CoP, the axis or the plane, where the
        // direction is undefined or the tie rule applies.
        for (int k = 0; k < kLineSamples; ++k) {
          float s = k == 0 ? 1e-3f * line.length : line.length * float(k) / float(kLineSamples);
          glm::vec3 q = line.start + s * line.dir;
          CellPoint r = glsl::projectInCell(c, q);
          EXPECT_TRUE(r.face == f && glm::length(r.uv - uv) <= kLineTol &&
                      std::abs(r.dist - s) <= kLineTol &&
                      std::abs(r.lineLength - line.length) <= kLineTol)
              << describe(c) << " face " << f << " texel " << i << "," << j << " s " << s << " q "
              << str(q) << " -> face " << r.face << " uv (" << r.uv.x << ", " << r.uv.y << ") dist "
              << r.dist << " L " << r.lineLength << " (line L " << line.length << ")";
        }
      }
  }
}

TEST(Projection, TexelLinesProjectBackOntoTheirTexel) {
  for (int m = 0; m < 64; ++m) {
    SCOPED_TRACE("external faces 0x" + std::to_string(m) + ", case " +
                 baseCaseName(classifyFaces(uint8_t(m)).baseCase));
    // The paper's parameters keep the CoP/axis/plane half a cell from every domain face.
    checkProjectionLines(paperProjection(uint8_t(m)), 0.5f - kLineTol);
  }
}

// facePlaneImage (what the GPU sampler rasterizes with) is projectInCell's (u,v) for the points
// that project onto the face, and for the perspective, planar and parallel kinds it is linear in q
// (homogeneous), so a rasterizer interpolating between the images of a triangle's vertices finds
// the images of the triangle's points.
TEST(Projection, FacePlaneImageIsTheProjection) {
  for (int m = 0; m < 64; ++m) {
    const CellProjection c = paperProjection(uint8_t(m));
    SCOPED_TRACE(describe(c));
    int checked = 0;
    for (int i = 0; i < 2000; ++i) {
      SplitMix64 rng(uint64_t(m) << 32 | uint32_t(i));
      std::uniform_real_distribution<float> u01(0.0f, 1.0f);
      const glm::vec3 q(u01(rng), u01(rng), u01(rng));
      const CellPoint r = glsl::projectInCell(c, q);
      const glm::vec3 h = glsl::facePlaneImage(c, r.face, q);
      ASSERT_GT(h.z, 0.0f) << "q " << str(q) << " face " << r.face;
      // (u,v) = h / w loses precision as w -> 0 (q at the CoP or the axis: it projects anywhere).
      if (h.z < 0.05f) continue;
      ++checked;
      EXPECT_NEAR(h.x / h.z, r.uv.x, kRoundTripTol / h.z) << "q " << str(q) << " face " << r.face;
      EXPECT_NEAR(h.y / h.z, r.uv.y, kRoundTripTol / h.z) << "q " << str(q) << " face " << r.face;
      if (c.kind == glsl::kProjectionAxial) continue;
      const glm::vec3 b(u01(rng), u01(rng), u01(rng));
      const glm::vec3 mid = glsl::facePlaneImage(c, r.face, 0.5f * (q + b));
      const glm::vec3 avg = 0.5f * (h + glsl::facePlaneImage(c, r.face, b));
      EXPECT_LE(glm::length(mid - avg), kRoundTripTol) << "q " << str(q) << " b " << str(b);
    }
    EXPECT_GT(checked, 1000);
  }
}

TEST(Projection, FittedParametersKeepTheGuarantee) {
  for (int m = 0; m < 64; ++m) {
    CellProjection paper = paperProjection(uint8_t(m));
    glm::bvec3 free = freeOriginCoordinates(uint8_t(m));
    for (uint32_t it = 0; it < 20; ++it) {
      uint32_t seed = uint32_t(m) * 101u + it;
      SplitMix64 rng(seed);
      std::uniform_real_distribution<float> u(-0.2f, 1.2f);  // also targets outside the cell
      glm::vec3 target(u(rng), u(rng), u(rng));
      CellProjection c = fittedProjection(uint8_t(m), target);
      SCOPED_TRACE("external faces 0x" + std::to_string(m) + ", seed " + std::to_string(seed));
      EXPECT_EQ(c.kind, paper.kind);
      EXPECT_EQ(c.domainMask, paper.domainMask);
      EXPECT_EQ(c.axis, paper.axis);
      for (int i = 0; i < 3; ++i) {
        if (free[i]) {
          EXPECT_EQ(c.origin[i], glm::clamp(target[i], kFitMargin, 1.0f - kFitMargin));
        } else {
          EXPECT_EQ(c.origin[i], paper.origin[i]) << "fixed coordinate " << i << " moved";
        }
      }
      checkWholeCell(c, seed, 500);
      checkProjectionLines(c, kFitMargin - kLineTol);
    }
  }
}

// The checks above must be able to fail: wrong parameters (case 1's CoP at the cell center instead
// of on the internal face) send points onto the internal face, and the check says so.
TEST(Projection, WrongParametersAreCaught) {
  CellProjection c = paperProjection(uint8_t(kAllFaces & ~(1u << 4)));  // case 1, internal -z
  c.origin = glm::vec3(0.5f);
  int caught = 0;
  for (int i = 0; i < 1000; ++i) {
    SplitMix64 rng{uint64_t(i)};
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    glm::vec3 q(u01(rng), u01(rng), u01(rng));
    if (!projectsOntoDomain(c, q)) ++caught;
  }
  // Points below the center whose ray leaves through -z: a pyramid of 1/6 of the cell.
  EXPECT_GT(caught, 100);
}

TEST(ProjectionConventions, FacesAndUV) {
  EXPECT_EQ(glsl::facePointFromUV(0, {0.25f, 0.75f}), glm::vec3(0.0f, 0.25f, 0.75f));
  EXPECT_EQ(glsl::facePointFromUV(1, {0.25f, 0.75f}), glm::vec3(1.0f, 0.25f, 0.75f));
  EXPECT_EQ(glsl::facePointFromUV(2, {0.25f, 0.75f}), glm::vec3(0.75f, 0.0f, 0.25f));
  EXPECT_EQ(glsl::facePointFromUV(3, {0.25f, 0.75f}), glm::vec3(0.75f, 1.0f, 0.25f));
  EXPECT_EQ(glsl::facePointFromUV(4, {0.25f, 0.75f}), glm::vec3(0.25f, 0.75f, 0.0f));
  EXPECT_EQ(glsl::facePointFromUV(5, {0.25f, 0.75f}), glm::vec3(0.25f, 0.75f, 1.0f));
  for (int f = 0; f < 6; ++f) {
    glm::vec3 q = glsl::facePointFromUV(f, {0.125f, 0.5f});
    EXPECT_EQ(glsl::uvOnFace(f, q), glm::vec2(0.125f, 0.5f));
    // The face lies on the side its outward normal points to.
    EXPECT_EQ(glm::dot(q - glm::vec3(0.5f), glsl::faceOutwardNormal(f)), 0.5f);
  }
  EXPECT_EQ(glsl::texelCenterUV({0, 3}, 4), glm::vec2(0.125f, 0.875f));
}

TEST(ProjectionConventions, WorldAndCellLocal) {
  const glm::vec3 lo(-1.0f, 2.0f, 0.5f);
  const float size = 0.25f;
  const glm::ivec3 cell(3, 0, 7);
  glm::vec3 q(0.1f, 0.9f, 0.5f);
  glm::vec3 w = glsl::cellLocalToWorld(lo, size, cell, q);
  EXPECT_NEAR(glm::length(w - (lo + size * (glm::vec3(cell) + q))), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::length(glsl::worldToCellLocal(lo, size, cell, w) - q), 0.0f, 1e-5f);
  EXPECT_EQ(glsl::cellContaining(lo, size, 8, w), cell);
  EXPECT_EQ(glsl::cellContaining(lo, size, 8, lo + glm::vec3(8.0f * size)), glm::ivec3(7));
  EXPECT_EQ(glsl::cellContaining(lo, size, 8, lo - glm::vec3(1.0f)), glm::ivec3(0));
}

// The GLSL file must stay in the common subset (glsl_compat.h); the GL test compiles it for real,
// this catches the usual slips without a GL context.
TEST(ProjectionGlsl, StaysInTheCommonSubset) {
  std::ifstream in(std::string(CUBERELIEF_SOURCE_DIR) + "/shaders/projection.glsl");
  ASSERT_TRUE(in) << "cannot read shaders/projection.glsl";
  std::stringstream ss;
  ss << in.rdbuf();
  std::string code = std::regex_replace(ss.str(), std::regex("//[^\n]*"), "");
  const std::pair<const char*, const char*> forbidden[] = {
      {R"(\bstd::|::)", "scope operator"},
      {R"(\b(auto|template|typename|constexpr|static|nullptr|namespace|class|using)\b)",
       "C++ keyword"},
      {R"(#\s*include)", "#include"},
      {R"(\b(inout|out|in|uniform|layout|buffer|centroid|sample)\b)", "GLSL-only qualifier"},
      {R"(\b(vec[234]|ivec[234]|uvec[234]|float|int|uint|bool|Cell\w+|Projection\w+)\s*&)",
       "reference parameter"},
      {R"(\w\s*\{[^}\n]*,[^}\n]*\}|=\s*\{)", "brace initialization"},
      {R"((^|[^\w.])(\d+\.\d*|\.\d+)([eE][-+]?\d+)?(?![\dfFeE]))", "float literal without f"},
      {R"(\b\d+[eE][-+]?\d+(?![\dfF]))", "float literal without f"},
      {R"(\bdouble\b|\d(lf|LF)\b)", "double precision"},
  };
  for (const auto& [pattern, what] : forbidden) {
    std::smatch match;
    EXPECT_FALSE(std::regex_search(code, match, std::regex(pattern)))
        << what << ": \"" << match.str() << "\"";
  }
}

}  // namespace
}  // namespace cr
