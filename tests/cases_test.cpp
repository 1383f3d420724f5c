// SPDX-License-Identifier: MIT
// The 64 face configurations against the ten base cases: rotations, orbit sizes, and an independent
// classification from the counts and arrangement of the faces.
#include <array>
#include <bitset>
#include <set>

#include <gtest/gtest.h>

#include <cuberelief/cells/cases.h>

namespace cr {
namespace {

glm::vec3 outwardNormal(int f) { return glsl::faceOutwardNormal(f); }

bool opposite(int f, int g) { return f / 2 == g / 2 && f != g; }

// Classification straight from the paper's wording, by the number of external faces and how the
// internal (or external) ones sit, with no rotations involved.
BaseCase classifyByCounting(uint8_t ext) {
  std::vector<int> in, ex;
  for (int f = 0; f < 6; ++f) ((ext >> f) & 1 ? ex : in).push_back(f);
  switch (ex.size()) {
    case 6: return BaseCase::Case0;
    case 5: return BaseCase::Case1;
    case 4: return opposite(in[0], in[1]) ? BaseCase::Case2b : BaseCase::Case2a;
    case 3: {  // 3a: two opposite internal faces and one between; 3b: three meeting at a vertex
      bool pair = opposite(in[0], in[1]) || opposite(in[0], in[2]) || opposite(in[1], in[2]);
      return pair ? BaseCase::Case3a : BaseCase::Case3b;
    }
    case 2: return opposite(ex[0], ex[1]) ? BaseCase::Case4a : BaseCase::Case4b;
    case 1: return BaseCase::Case5;
    default: return BaseCase::Case6;
  }
}

std::string maskString(uint8_t m) { return std::bitset<6>(m).to_string() + " (bit f = face f)"; }

TEST(CubeRotations, AreTheTwentyFourProperRotations) {
  const auto& rots = cubeRotations();
  std::set<std::array<uint8_t, 6>> distinct;
  for (size_t r = 0; r < rots.size(); ++r) {
    const glm::mat3& m = rots[r].matrix;
    EXPECT_EQ(glm::determinant(m), 1.0f) << "rotation " << r;
    EXPECT_EQ(glm::transpose(m) * m, glm::mat3(1.0f)) << "rotation " << r;
    // The face map agrees with the matrix: the image of face f has normal matrix * n_f.
    for (int f = 0; f < 6; ++f)
      EXPECT_EQ(m * outwardNormal(f), outwardNormal(rots[r].face[size_t(f)]))
          << "rotation " << r << " face " << f;
    distinct.insert(rots[r].face);
  }
  EXPECT_EQ(distinct.size(), 24u);
  EXPECT_EQ(rots[0].matrix, glm::mat3(1.0f)) << "rotation 0 is the identity";
  // Closed under composition: a group.
  std::set<std::array<uint8_t, 6>> faces(distinct);
  for (const auto& a : rots)
    for (const auto& b : rots) {
      std::array<uint8_t, 6> ab;
      for (int f = 0; f < 6; ++f) ab[size_t(f)] = a.face[b.face[size_t(f)]];
      EXPECT_TRUE(faces.count(ab));
    }
}

TEST(BaseCases, EveryConfigurationIsItsCanonicalFormRotated) {
  for (int m = 0; m < 64; ++m) {
    const FaceConfiguration& fc = classifyFaces(uint8_t(m));
    uint8_t rotated =
        rotateFaceMask(cubeRotations()[fc.rotation], canonicalExternalMask(fc.baseCase));
    EXPECT_EQ(rotated, m) << "configuration " << maskString(uint8_t(m)) << " case "
                          << baseCaseName(fc.baseCase) << " rotation " << int(fc.rotation);
    EXPECT_EQ(fc.baseCase, classifyByCounting(uint8_t(m)))
        << "configuration " << maskString(uint8_t(m)) << ": table says "
        << baseCaseName(fc.baseCase) << ", counting says "
        << baseCaseName(classifyByCounting(uint8_t(m)));
  }
}

TEST(BaseCases, OrbitSizesMatchTheCombinatorics) {
  // 0: 1; 1: one internal face of 6; 2a: an edge (12); 2b: an axis (3); 3a: an axis' pair of faces
  // and one of the 4 faces between (3 * 4); 3b: a vertex (8); 4a, 4b: as 2b, 2a with internal and
  // external swapped; 5: one face (6); 6: 1. They add up to 2^6.
  const int expected[kBaseCaseCount] = {1, 6, 12, 3, 12, 8, 3, 12, 6, 1};
  int counts[kBaseCaseCount] = {};
  for (int m = 0; m < 64; ++m) ++counts[int(classifyFaces(uint8_t(m)).baseCase)];
  int total = 0;
  for (int c = 0; c < kBaseCaseCount; ++c) {
    EXPECT_EQ(counts[c], expected[c]) << "case " << baseCaseName(BaseCase(c));
    total += expected[c];
  }
  EXPECT_EQ(total, 64);
}

TEST(BaseCases, CanonicalFormsAreTheirOwnRepresentatives) {
  for (int c = 0; c < kBaseCaseCount; ++c) {
    const FaceConfiguration& fc = classifyFaces(canonicalExternalMask(BaseCase(c)));
    EXPECT_EQ(fc.baseCase, BaseCase(c));
    EXPECT_EQ(fc.rotation, 0) << "case " << baseCaseName(BaseCase(c));
  }
}

TEST(BaseCases, ProjectionKindsFollowThePaper) {
  using B = BaseCase;
  for (B c : {B::Case0, B::Case1, B::Case2a, B::Case3b, B::Case6})
    EXPECT_EQ(projectionKind(c), glsl::kProjectionPerspective) << baseCaseName(c);
  for (B c : {B::Case2b, B::Case3a, B::Case4b})
    EXPECT_EQ(projectionKind(c), glsl::kProjectionAxial) << baseCaseName(c);
  EXPECT_EQ(projectionKind(B::Case4a), glsl::kProjectionPlanar);
  EXPECT_EQ(projectionKind(B::Case5), glsl::kProjectionParallel);
}

TEST(BaseCases, DomainFacesAreExternalFacesOrAllForInteriorCells) {
  for (int m = 0; m < 64; ++m) {
    glsl::CellProjection p = paperProjection(uint8_t(m));
    EXPECT_EQ(p.domainMask, m == 0 ? 0x3fu : unsigned(m)) << maskString(uint8_t(m));
    EXPECT_EQ(p.kind, projectionKind(classifyFaces(uint8_t(m)).baseCase));
  }
}

// The paper's parameters, stated per case in the cell's own terms, for every rotation: a check of
// the rotation of the canonical parameters that does not go through the rotation code.
TEST(BaseCases, PaperParametersInTheCellsOwnTerms) {
  auto faceCenter = [](int f) { return glm::vec3(0.5f) + 0.5f * outwardNormal(f); };
  for (int m = 0; m < 64; ++m) {
    uint8_t ext = uint8_t(m);
    std::vector<int> in, ex;
    for (int f = 0; f < 6; ++f) ((ext >> f) & 1 ? ex : in).push_back(f);
    glsl::CellProjection p = paperProjection(ext);
    glm::vec3 expectOrigin(0.5f);
    switch (classifyFaces(ext).baseCase) {
      case BaseCase::Case1: expectOrigin = faceCenter(in[0]); break;
      case BaseCase::Case2a:  // middle of the shared edge
        expectOrigin = faceCenter(in[0]) + faceCenter(in[1]) - glm::vec3(0.5f);
        break;
      case BaseCase::Case3b:
        expectOrigin = faceCenter(in[0]) + faceCenter(in[1]) + faceCenter(in[2]) - glm::vec3(1.0f);
        break;
      case BaseCase::Case2b:
        EXPECT_EQ(glm::abs(p.axis), glm::abs(outwardNormal(in[0]))) << maskString(ext);
        break;
      case BaseCase::Case3a: {  // axis on the face between the two opposite internal faces
        int between = opposite(in[0], in[1]) ? in[2] : opposite(in[0], in[2]) ? in[1] : in[0];
        expectOrigin = faceCenter(between);
        EXPECT_EQ(glm::dot(p.axis, outwardNormal(between)), 0.0f);
        break;
      }
      case BaseCase::Case4a:
        EXPECT_EQ(glm::abs(p.axis), glm::abs(outwardNormal(ex[0]))) << maskString(ext);
        break;
      case BaseCase::Case4b:  // the edge opposite the external edge
        expectOrigin = glm::vec3(1.5f) - faceCenter(ex[0]) - faceCenter(ex[1]);
        break;
      case BaseCase::Case5:
        EXPECT_EQ(p.axis, outwardNormal(ex[0])) << maskString(ext);
        expectOrigin = faceCenter(ex[0] ^ 1);
        break;
      default: break;
    }
    // Only the axis' position across it matters, and only the plane's position along its normal.
    glm::vec3 diff = p.origin - expectOrigin;
    if (p.kind == glsl::kProjectionAxial) diff -= glm::dot(diff, p.axis) * p.axis;
    if (p.kind == glsl::kProjectionPlanar) diff = glm::dot(diff, p.axis) * p.axis;
    EXPECT_EQ(diff, glm::vec3(0.0f))
        << maskString(ext) << " case " << baseCaseName(classifyFaces(ext).baseCase);
  }
}

}  // namespace
}  // namespace cr
