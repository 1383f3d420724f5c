// SPDX-License-Identifier: MIT
// Sampling (sampling.h) against closed forms: a sphere in one cell (case 0, perspective), the
// planes of a flat box (case 5, parallel), a cylinder along a column of cells (case 2b, axial);
// crossings and their orientation along lines through vertices; the encodings (octahedral normals,
// distances, sRGB colors); packets against single rays.
#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <regex>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

#include <cuberelief/cells/cases.h>
#include <cuberelief/cells/cells.h>
#include <cuberelief/cells/octahedral.h>
#include <cuberelief/construction/construction.h>
#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/construction/sampling.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/representation/codecs.h>
#include <cuberelief/representation/representation.h>

namespace cr {
namespace {

std::string show(const glm::vec3& v) {
  return "(" + std::to_string(v.x) + ", " + std::to_string(v.y) + ", " + std::to_string(v.z) + ")";
}

double angleBetween(glm::dvec3 a, glm::dvec3 b) {
  // atan2 of |a x b| and a.b: accurate for tiny angles, where acos(dot) loses half the digits.
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

// Float arithmetic on cell-local coordinates in [0,1] (world-to-local, the line's start and
// direction, Embree's t) is good to a few 1e-7; 1e-5 of a cell covers it with room to spare.
constexpr double kFloatSlackCells = 1e-5;
// Half a distance code, of a line of length L (the encoder rounds to nearest).
double halfCode(double lineLength) { return 0.5 * lineLength / double(kDistanceMaxCode); }

// ---------------------------------------------------------------------------------------------
// Encodings

TEST(Octahedral, RoundTripWithinBound) {
  double worstPrecise = 0.0, worstNearest = 0.0;
  std::vector<glm::vec3> dirs = {{1, 0, 0},       {-1, 0, 0},        {0, 1, 0}, {0, -1, 0},
                                 {0, 0, 1},       {0, 0, -1},        {1, 1, 1}, {-1, 1, -1},
                                 {1, -1e-7f, -1}, {0.f, 1.f, -1e-9f}};
  for (uint32_t seed = 0; seed < 100000; ++seed) {
    std::minstd_rand rng(seed + 1);  // reseeded per sample (cheaply), so a failure names its input
    std::normal_distribution<float> g;
    dirs.push_back({g(rng), g(rng), g(rng)});
  }
  for (const glm::vec3& d : dirs) {
    const glm::dvec3 n = glm::normalize(glm::dvec3(d));
    const double ep =
        angleBetween(glm::dvec3(glsl::octUnpack(glsl::octPackPrecise(glm::vec3(n)))), n);
    const double en =
        angleBetween(glm::dvec3(glsl::octUnpack(glsl::octPackNearest(glm::vec3(n)))), n);
    ASSERT_LE(ep, kOctahedralMaxAngle) << "direction " << show(d);
    ASSERT_LE(en, kOctahedralMaxAngle) << "direction " << show(d);
    worstPrecise = std::max(worstPrecise, ep);
    worstNearest = std::max(worstNearest, en);
  }
  // The precise encoder picks the best of four codes, the nearest one among them.
  EXPECT_LE(worstPrecise, worstNearest);
  RecordProperty("max_angle_precise_rad", std::to_string(worstPrecise));
  RecordProperty("max_angle_nearest_rad", std::to_string(worstNearest));
}

// The stored normals' 16-bit codes: within their bound everywhere (1.05 degrees, that of the
// nearest code); measured at most 0.64 degrees.
TEST(Octahedral, SixteenBitCodesWithinBound) {
  double worst = 0.0;
  for (uint32_t seed = 0; seed < 100000; ++seed) {
    std::minstd_rand rng(seed + 1);
    std::normal_distribution<float> g;
    const glm::dvec3 n = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
    const uint32_t code = glsl::oct16PackPrecise(glm::vec3(n));
    ASSERT_LE(code, 0xffffu);
    const double e = angleBetween(glm::dvec3(glsl::oct16Unpack(code)), n);
    ASSERT_LE(e, kOctahedral16MaxAngle) << "seed " << seed;
    worst = std::max(worst, e);
  }
  EXPECT_LE(worst, 0.0115) << "0.66 degrees";  // measured 0.64
  RecordProperty("max_angle_16bit_rad", std::to_string(worst));
}

TEST(Octahedral, AxesAreExact) {
  for (int f = 0; f < 6; ++f) {
    const glm::vec3 n = glsl::faceOutwardNormal(f);
    EXPECT_EQ(glsl::octUnpack(glsl::octPackPrecise(n)), n) << "face " << f;
    EXPECT_EQ(glsl::oct16Unpack(glsl::oct16PackPrecise(n)), n) << "face " << f << ", 16 bits";
  }
}

TEST(Octahedral, EveryCodeDecodesToAUnitVector) {
  std::mt19937 rng(7);
  for (int k = 0; k < 100000; ++k) {
    const uint32_t code = rng();
    const glm::vec3 n = glsl::octUnpack(code);
    ASSERT_NEAR(glm::length(n), 1.0f, 1e-6f) << "code " << std::hex << code;
  }
}

// The rules of glsl_compat.h's common subset, as projection_test checks them for projection.glsl
// (the GL test OctahedralGLTest compiles the same file as GLSL).
TEST(OctahedralGlsl, StaysInTheCommonSubset) {
  std::ifstream in(std::string(CUBERELIEF_SOURCE_DIR) + "/" + kOctahedralGlslPath);
  ASSERT_TRUE(in) << "cannot read " << kOctahedralGlslPath;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string code = std::regex_replace(ss.str(), std::regex("//[^\n]*"), "");
  const std::pair<const char*, const char*> forbidden[] = {
      {R"(\bstd::|::)", "scope operator"},
      {R"(\b(auto|template|typename|constexpr|static|nullptr|namespace|class|using)\b)",
       "C++ keyword"},
      {R"(#\s*include)", "#include"},
      {R"(\b(inout|out|in|uniform|layout|buffer|centroid|sample)\b)", "GLSL-only qualifier"},
      {R"(\b(vec[234]|ivec[234]|uvec[234]|float|int|uint|bool)\s*&)", "reference parameter"},
      {R"(\w\s*\{[^}\n]*,[^}\n]*\}|=\s*\{)", "brace initialization"},
      {R"((^|[^\w.])(\d+\.\d*|\.\d+)([eE][-+]?\d+)?(?![\dfFeE]))", "float literal without f"},
      {R"(\bdouble\b|\d(lf|LF)\b)", "double precision"},
      {R"(\.(xy|yx|xyz|zyx|xz|yz)\b)", "swizzle (glm has none without GLM_FORCE_SWIZZLE)"},
  };
  for (const auto& [pattern, what] : forbidden) {
    std::smatch match;
    EXPECT_FALSE(std::regex_search(code, match, std::regex(pattern)))
        << what << ": \"" << match.str() << "\"";
  }
}

TEST(DistanceCode, RoundTripWithinHalfACode) {
  for (float L : {0.25f, 0.5f, 1.0f, 1.7320508f}) {
    for (int k = 0; k <= 1000; ++k) {
      const float d = L * float(k) / 1000.0f;
      const uint16_t c = encodeDistance(d, L);
      ASSERT_LE(c, kDistanceMaxCode);
      EXPECT_LE(std::abs(decodeDistance(c, L) - d), halfCode(L) + 1e-7) << "L " << L << " d " << d;
    }
    EXPECT_EQ(encodeDistance(0.0f, L), 0);
    EXPECT_EQ(encodeDistance(L, L), kDistanceMaxCode);
    EXPECT_EQ(encodeDistance(2.0f * L, L), kDistanceMaxCode);  // clamped, never the empty code
  }
}

TEST(ColorCode, SrgbRoundTripAndKnownValues) {
  for (uint32_t c = 0; c < 256; ++c) {
    const float lin = srgbDecode(float(c) / 255.0f);
    EXPECT_EQ(encodeColorSrgb8(glm::vec3(lin)) & 0xffu, c);
  }
  EXPECT_EQ(encodeColorSrgb8(glm::vec3(1.0f, 0.0f, 0.5f)), 0xffbc00ffu);  // 0.5 linear = 188 sRGB
  const glm::vec4 c = decodeColorSrgb8(0xff00ff00u);
  EXPECT_EQ(c, glm::vec4(0.0f, 1.0f, 0.0f, 1.0f));
}

// ---------------------------------------------------------------------------------------------
// Analytic shapes

// Distance along a line (cell-local start s, unit dir) to a sphere (center c, radius r): the
// first root of |s + t dir - c| = r, or -1 when the line misses.
double lineSphere(glm::dvec3 s, glm::dvec3 dir, glm::dvec3 c, double r) {
  const glm::dvec3 m = s - c;
  const double b = glm::dot(m, dir), q = glm::dot(m, m) - r * r;
  const double disc = b * b - q;
  if (disc < 0.0) return -1.0;
  return -b - std::sqrt(disc);
}

struct SampledGrid {
  ClassifiedGrid grid;
  SampledMaps maps;
};

SampledGrid sample(const Mesh& mesh, int n, TraceCall call = kDefaultTraceCall, int mapSize = 32) {
  static EmbreeDevice device;
  EmbreeScene scene(device, mesh);
  SampledGrid s;
  s.grid = classifyGrid(mesh, n, ProjectionFit::Paper);
  LineTracer tracer(scene, s.grid.cells.grid, call);
  s.maps = sampleSingleLayer(tracer, s.grid.faces, s.grid.cells.greyCount(), mapSize);
  return s;
}

TEST(SampleSphere, SingleCellPerspectiveMatchesClosedForm) {
  const float radius = 1.0f;
  const glm::vec3 center(0.25f, -0.5f, 2.0f);
  const Mesh mesh = makeIcosphere(4, radius, center);
  // Tessellation: every vertex is on the sphere and every triangle is a chord plane, so along any
  // line the polytope lies between the sphere and the sphere of the smallest plane distance.
  // Normals: the interpolated vertex normal and the radial direction of the hit both lie in the
  // spherical triangle of the three vertex directions, so they differ by at most its longest edge.
  double minPlane = radius, maxEdgeAngle = 0.0;
  for (const glm::uvec3& t : mesh.triangles) {
    const glm::dvec3 a = glm::dvec3(mesh.positions[t.x]) - glm::dvec3(center);
    const glm::dvec3 b = glm::dvec3(mesh.positions[t.y]) - glm::dvec3(center);
    const glm::dvec3 c = glm::dvec3(mesh.positions[t.z]) - glm::dvec3(center);
    minPlane = std::min(minPlane, std::abs(glm::dot(glm::normalize(glm::cross(b - a, c - a)), a)));
    maxEdgeAngle =
        std::max({maxEdgeAngle, angleBetween(a, b), angleBetween(b, c), angleBetween(c, a)});
  }
  const double tessellationWorld = radius - minPlane;

  const int T = 32;
  const SampledGrid s = sample(mesh, 1, kDefaultTraceCall, T);
  const Grid& grid = s.grid.cells.grid;
  ASSERT_EQ(s.grid.cells.greyCount(), 1u);
  ASSERT_EQ(classifyFaces(s.grid.cells.externalFaces[0]).baseCase, BaseCase::Case0);
  ASSERT_EQ(s.grid.faces.size(), 6u);
  // One crossing per texel line, none hidden: a sphere seen from its center.
  EXPECT_EQ(s.maps.crossings, uint64_t(6 * T * T));
  EXPECT_EQ(s.maps.hidden_crossings, 0u);

  const glm::dvec3 c =
      glm::dvec3(glsl::worldToCellLocal(grid.lo, grid.cellSize, glm::ivec3(0), center));
  const double r = radius / grid.cellSize;
  const double tessellation = tessellationWorld / grid.cellSize;
  double worstDist = 0.0, worstAngle = 0.0;
  for (const DomainFace& f : s.grid.faces)
    for (int j = 0; j < T; ++j)
      for (int i = 0; i < T; ++i) {
        const size_t texel = (size_t(f.layer) * T + size_t(j)) * T + size_t(i);
        const glsl::ProjectionLine line =
            glsl::projectionLine(f.projection, f.face, glsl::texelCenterUV({i, j}, T));
        const double expected = lineSphere(line.start, line.dir, c, r);
        ASSERT_GT(expected, 0.0);
        ASSERT_NE(s.maps.distance[texel], kDistanceEmpty)
            << "face " << f.face << " texel " << i << "," << j;
        const double got = decodeDistance(s.maps.distance[texel], line.length);
        const double tol = halfCode(line.length) + tessellation + kFloatSlackCells;
        EXPECT_NEAR(got, expected, tol) << "face " << f.face << " texel " << i << "," << j;
        worstDist = std::max(worstDist, std::abs(got - expected));
        // The analytic normal where the line meets the sphere, against the stored one.
        const glm::dvec3 hit = glm::dvec3(line.start) + expected * glm::dvec3(line.dir);
        const double angle =
            angleBetween(glm::dvec3(glsl::oct16Unpack(s.maps.normal[texel])), hit - c);
        EXPECT_LE(angle, maxEdgeAngle + kOctahedral16MaxAngle)
            << "face " << f.face << " texel " << i << "," << j;
        worstAngle = std::max(worstAngle, angle);
        // White mesh; the face point outside, decided by the first crossing (a front face).
        EXPECT_EQ(s.maps.color[texel],
                  withFacePointStatus(0xffffffffu, false, StatusRule::FirstCrossing));
      }
  RecordProperty("worst_distance_cells", std::to_string(worstDist));
  RecordProperty("tessellation_bound_cells", std::to_string(tessellation));
  RecordProperty("worst_normal_angle_rad", std::to_string(worstAngle));
}

// Two boxes stacked with a gap: every line of the single cell's perspective projection runs from
// outside the bounds to the cell's center, which lies in the gap, so it crosses each box it meets
// twice, entering and leaving, at distances the slab method gives exactly. With K = 4 layers every
// crossing must be stored, in order, each within half a distance code; K = 1 must keep the first.
TEST(SampleMultiLayer, StackedBoxesMatchClosedForm) {
  const std::array<std::pair<glm::vec3, glm::vec3>, 2> boxes = {
      std::pair{glm::vec3(0.0f, 0.0f, 0.0f), glm::vec3(1.0f, 1.0f, 0.3f)},
      std::pair{glm::vec3(0.0f, 0.0f, 0.6f), glm::vec3(1.0f, 1.0f, 1.0f)}};
  const Mesh mesh = makeBoxes(boxes, 1);

  static EmbreeDevice device;
  EmbreeScene scene(device, mesh);
  const ClassifiedGrid grid = classifyGrid(mesh, 1, ProjectionFit::Paper);
  ASSERT_EQ(grid.cells.greyCount(), 1u);
  ASSERT_EQ(grid.faces.size(), 6u);
  const Grid& g = grid.cells.grid;
  const glm::dvec3 center = glm::dvec3(g.lo) + 0.5 * double(g.cellSize);
  ASSERT_GT(center.z, 0.3);
  ASSERT_LT(center.z, 0.6);  // the projection's center is in the gap, outside the solid
  LineTracer tracer(scene, g, kDefaultTraceCall);
  const int T = 16;
  for (int K : {1, 4}) {
    SCOPED_TRACE("K = " + std::to_string(K));
    const SampledMaps m = sampleMaps(tracer, grid.faces, 1, T, K, {}, SurfaceRule::Solid);
    const size_t faces = grid.faces.size(), texels = size_t(T) * size_t(T);
    EXPECT_EQ(m.crossings_beyond_layers > 0, K == 1);
    EXPECT_EQ(m.orientation_breaks, 0u);
    size_t lines = 0, second = 0;  // second: crossings of rank >= 1 checked
    for (const DomainFace& f : grid.faces) {
      const uint32_t packed = m.face_layers.empty() ? 1u : m.face_layers[f.layer];
      const uint32_t extraFirst = packed >> 4, stored = packed & 0xfu;
      for (int j = 0; j < T; ++j)
        for (int i = 0; i < T; ++i) {
          const glsl::ProjectionLine line =
              glsl::projectionLine(f.projection, f.face, glsl::texelCenterUV({i, j}, T));
          // The line in world units: cell-local coordinates are in cells from the cell's corner.
          const glm::dvec3 o = glm::dvec3(g.lo) + double(g.cellSize) * glm::dvec3(line.start);
          const glm::dvec3 d = double(g.cellSize) * glm::dvec3(line.dir);
          std::vector<double> expected;  // crossing distances along the line, in cells
          for (const auto& [lo, hi] : boxes) {
            double t0 = -1e30, t1 = 1e30;
            for (int a = 0; a < 3; ++a) {
              double u = (double(lo[a]) - o[a]) / d[a], v = (double(hi[a]) - o[a]) / d[a];
              if (u > v) std::swap(u, v);
              t0 = std::max(t0, u);
              t1 = std::min(t1, v);
            }
            if (t0 < t1 && t0 > 0.0 && t1 < double(line.length)) {
              expected.push_back(t0);
              expected.push_back(t1);
            }
          }
          std::sort(expected.begin(), expected.end());
          ++lines;
          const size_t t = size_t(j) * size_t(T) + size_t(i);
          for (size_t k = 0; k < std::max<size_t>(stored, 1); ++k) {
            const size_t layer = k == 0 ? f.layer : faces + extraFirst + k - 1;
            const uint16_t code = m.distance[layer * texels + t];
            if (k >= expected.size()) {
              EXPECT_EQ(code, kDistanceEmpty)
                  << "face " << f.face << " texel " << i << "," << j << " rank " << k;
              continue;
            }
            ASSERT_NE(code, kDistanceEmpty)
                << "face " << f.face << " texel " << i << "," << j << " rank " << k;
            EXPECT_NEAR(decodeDistance(code, line.length), expected[k],
                        halfCode(line.length) + kFloatSlackCells)
                << "face " << f.face << " texel " << i << "," << j << " rank " << k;
            second += k >= 1 ? 1 : 0;
          }
          if (K == 4) {
            EXPECT_GE(stored, std::min<uint32_t>(uint32_t(expected.size()), 4u))
                << "face " << f.face;
          }
        }
    }
    EXPECT_EQ(lines, faces * texels);
    // The top and bottom faces' lines all leave a box behind their first crossing.
    EXPECT_GE(second, K == 4 ? 2 * texels : 0u);
    EXPECT_LE(second, K == 4 ? faces * texels : 0u);
  }
}

TEST(SampleBox, PlanesOfCaseFiveCellsMatchClosedForm) {
  // A flat box over a 4^3 grid: its top plane z = 0.3 runs through the middle of the third layer of
  // cells and its bottom z = 0 through the second, so the cells of the inner columns there have
  // one external face (+z or -z) and get the parallel projection of case 5.
  const float top = 0.3f;
  const Mesh mesh = makeBox({0.0f, 0.0f, 0.0f}, {1.0f, 1.0f, top}, 8);
  const int T = 16;
  const SampledGrid s = sample(mesh, 4, kDefaultTraceCall, T);
  const Grid& grid = s.grid.cells.grid;
  int checked = 0;
  for (const DomainFace& f : s.grid.faces) {
    const uint8_t ext = s.grid.cells.externalFaces[f.grey];
    if (classifyFaces(ext).baseCase != BaseCase::Case5) continue;
    ASSERT_EQ(f.projection.kind, glsl::kProjectionParallel);
    ASSERT_TRUE(f.face == 4 || f.face == 5) << "case 5 on face " << f.face;
    ++checked;
    const float plane = f.face == 5 ? top : 0.0f;
    const float faceZ = grid.lo.z + grid.cellSize * float(f.cell.z + (f.face % 2));
    const double expected = std::abs(double(faceZ) - double(plane)) / grid.cellSize;
    const glm::vec3 normal(0.0f, 0.0f, f.face == 5 ? 1.0f : -1.0f);
    for (int t = 0; t < T * T; ++t) {
      const size_t texel = size_t(f.layer) * T * T + size_t(t);
      ASSERT_NE(s.maps.distance[texel], kDistanceEmpty) << "cell " << f.cell.x << "," << f.cell.y;
      // Parallel lines run to the opposite face: L = 1.
      EXPECT_NEAR(decodeDistance(s.maps.distance[texel], 1.0f), expected,
                  halfCode(1.0) + kFloatSlackCells);
      EXPECT_EQ(glsl::oct16Unpack(s.maps.normal[texel]), normal);  // axes are exact codes
    }
    EXPECT_EQ(s.maps.cell_hidden[f.grey], 0u);
    EXPECT_EQ(s.maps.cell_crossings[f.grey], uint32_t(T * T));
  }
  EXPECT_EQ(checked, 8) << "the inner 2 x 2 columns of the two layers holding a plane";
}

// A closed cylinder along z: `sides` side quads with radial vertex normals, flat caps.
Mesh makeCylinderZ(float radius, float halfLength, int sides) {
  Mesh m;
  auto add = [&](glm::vec3 p, glm::vec3 n) {
    m.positions.push_back(p);
    m.normals.push_back(n);
    return uint32_t(m.positions.size() - 1);
  };
  std::vector<uint32_t> lo, hi, capLo, capHi;
  for (int k = 0; k < sides; ++k) {
    const double a = 2.0 * std::numbers::pi * k / sides;
    const glm::vec3 n(float(std::cos(a)), float(std::sin(a)), 0.0f);
    lo.push_back(add({radius * n.x, radius * n.y, -halfLength}, n));
    hi.push_back(add({radius * n.x, radius * n.y, halfLength}, n));
    capLo.push_back(add({radius * n.x, radius * n.y, -halfLength}, {0, 0, -1}));
    capHi.push_back(add({radius * n.x, radius * n.y, halfLength}, {0, 0, 1}));
  }
  const uint32_t cLo = add({0, 0, -halfLength}, {0, 0, -1}),
                 cHi = add({0, 0, halfLength}, {0, 0, 1});
  for (int k = 0; k < sides; ++k) {
    const int l = (k + 1) % sides;
    m.triangles.push_back({lo[k], lo[l], hi[l]});
    m.triangles.push_back({lo[k], hi[l], hi[k]});
    m.triangles.push_back({cHi, capHi[k], capHi[l]});
    m.triangles.push_back({cLo, capLo[l], capLo[k]});
  }
  m.colors.assign(m.positions.size(), glm::vec3(1.0f));
  for (const glm::vec3& p : m.positions) m.bounds.extend(p);
  m.report.path = "cylinder";
  return m;
}

TEST(SampleCylinder, AxialCaseMatchesClosedForm) {
  // Three cells along the cylinder, which fits inside the middle column: the middle cell has its
  // two z faces internal and the four side faces external, case 2b, axial along the cell's axis,
  // which is the cylinder's (both are the bounding cube's center line).
  const int sides = 96;
  const float halfLength = 1.5f;
  const int n = 3;
  const float cell = 2.0f * halfLength * (1.0f + 2.0f * kCubePadding) / float(n);
  const float radius = 0.3f * cell;
  const Mesh mesh = makeCylinderZ(radius, halfLength, sides);
  const int T = 32;
  const SampledGrid s = sample(mesh, n, kDefaultTraceCall, T);
  const Grid& grid = s.grid.cells.grid;
  const double r = radius / grid.cellSize;
  // The polygon lies between its inscribed circle, r cos(pi / sides), and the circle; the side
  // quads' interpolated normals span 2 pi / sides.
  const double tessellation = r * (1.0 - std::cos(std::numbers::pi / sides));
  const double normalBound = 2.0 * std::numbers::pi / sides + kOctahedral16MaxAngle;
  int checked = 0;
  for (const DomainFace& f : s.grid.faces) {
    if (classifyFaces(s.grid.cells.externalFaces[f.grey]).baseCase != BaseCase::Case2b) continue;
    ASSERT_EQ(f.cell, glm::ivec3(1, 1, 1));
    ASSERT_EQ(f.projection.kind, glsl::kProjectionAxial);
    ++checked;
    for (int j = 0; j < T; ++j)
      for (int i = 0; i < T; ++i) {
        const size_t texel = (size_t(f.layer) * T + size_t(j)) * T + size_t(i);
        const glsl::ProjectionLine line =
            glsl::projectionLine(f.projection, f.face, glsl::texelCenterUV({i, j}, T));
        // The line runs perpendicular to the axis, towards it: a circle in the line's plane.
        const glm::dvec3 s0(line.start), d(line.dir);
        const glm::dvec3 axisPoint(0.5, 0.5, s0.z);
        const double expected = lineSphere(s0, d, axisPoint, r);
        ASSERT_GT(expected, 0.0);
        ASSERT_NE(s.maps.distance[texel], kDistanceEmpty);
        EXPECT_NEAR(decodeDistance(s.maps.distance[texel], line.length), expected,
                    halfCode(line.length) + tessellation + kFloatSlackCells)
            << "face " << f.face << " texel " << i << "," << j;
        glm::dvec3 radial = s0 + expected * d - axisPoint;
        radial.z = 0.0;
        EXPECT_LE(angleBetween(glm::dvec3(glsl::oct16Unpack(s.maps.normal[texel])), radial),
                  normalBound);
      }
    EXPECT_EQ(s.maps.cell_hidden[f.grey], 0u);
  }
  EXPECT_EQ(checked, 4) << "the four side faces of the middle cell";
}

// ---------------------------------------------------------------------------------------------
// Crossings

TEST(LineTracer, OrderedCrossingsWithOrientationThroughVertices) {
  // Lines along the axes through the center of an icosphere pass exactly through vertices
  // (the axis directions are edge midpoints of the icosahedron, so vertices from level 1 on):
  // every triangle around the vertex is hit, and all of them must make one crossing.
  const Mesh mesh = makeIcosphere(3, 1.0f);
  static EmbreeDevice device;
  EmbreeScene scene(device, mesh);
  const Grid grid = Grid::aroundBounds(mesh.bounds, 1);
  const double r = 1.0 / grid.cellSize;
  for (TraceCall call : {TraceCall::Single, TraceCall::Packet16}) {
    LineTracer tracer(scene, grid, call);
    for (int axis = 0; axis < 3; ++axis) {
      glsl::ProjectionLine line;
      line.start = glm::vec3(0.5f);
      line.start[axis] = 0.0f;
      line.dir = glm::vec3(0.0f);
      line.dir[axis] = 1.0f;
      line.length = 1.0f;
      Crossing out[kMaxCrossingsPerLine];
      bool truncated = true;
      const int count = tracer.traceLine(glm::ivec3(0), line, out, &truncated);
      ASSERT_EQ(count, 2) << "axis " << axis << " " << traceCallName(call);
      EXPECT_FALSE(truncated);
      EXPECT_TRUE(out[0].front) << "enters the sphere first";
      EXPECT_FALSE(out[1].front) << "then leaves it";
      EXPECT_NEAR(out[0].dist, 0.5 - r, 1e-5);
      EXPECT_NEAR(out[1].dist, 0.5 + r, 1e-5);
    }
  }
}

TEST(LineTracer, TorusLinesCountEveryCrossing) {
  // A torus around z in one cell; the +x face's central texel line runs from the cube's side
  // along -x to the center, through the tube on the +x side: in at x = R + r, out at x = R - r.
  const float R = 1.0f, r = 0.3f;
  const int nu = 96, nv = 48;
  const Mesh mesh = makeTorus(R, r, nu, nv);
  static EmbreeDevice device;
  EmbreeScene scene(device, mesh);
  const Grid grid = Grid::aroundBounds(mesh.bounds, 1);
  LineTracer tracer(scene, grid);
  const glsl::CellProjection p = paperProjection(kAllFaces);
  const glsl::ProjectionLine line = glsl::projectionLine(p, 1, glm::vec2(0.5f));
  Crossing out[kMaxCrossingsPerLine];
  const int count = tracer.traceLine(glm::ivec3(0), line, out);
  ASSERT_EQ(count, 2);
  EXPECT_TRUE(out[0].front);
  EXPECT_FALSE(out[1].front);
  // The facets lie inside the smooth torus by at most the two circles' sagittas.
  const double sagitta = (R + r) * (1.0 - std::cos(std::numbers::pi / nu)) +
                         r * (1.0 - std::cos(std::numbers::pi / nv));
  const double startX = grid.lo.x + grid.cellSize;  // the +x face of the only cell
  EXPECT_NEAR(out[0].dist, (startX - (R + r)) / grid.cellSize, sagitta / grid.cellSize + 1e-5);
  EXPECT_NEAR(out[1].dist, (startX - (R - r)) / grid.cellSize, sagitta / grid.cellSize + 1e-5);
}

TEST(Sampling, PacketsAgreeWithSingleRays) {
  const Mesh mesh = makeBumpySphere(4, 1.0f, 0.15f, 9.0f);
  const SampledGrid a = sample(mesh, 4, TraceCall::Single, 20);  // 20: partial 4 x 4 tiles too
  const SampledGrid b = sample(mesh, 4, TraceCall::Packet16, 20);
  EXPECT_EQ(a.maps.crossings, b.maps.crossings);
  EXPECT_EQ(a.maps.hidden_crossings, b.maps.hidden_crossings);
  ASSERT_EQ(a.maps.distance.size(), b.maps.distance.size());
  size_t differ = 0;
  for (size_t t = 0; t < a.maps.distance.size(); ++t) {
    // Embree's packet and single-ray kernels may round differently; one code apart at most.
    const int da = a.maps.distance[t], db = b.maps.distance[t];
    ASSERT_EQ(da == kDistanceEmpty, db == kDistanceEmpty) << "texel " << t;
    EXPECT_LE(std::abs(da - db), 1) << "texel " << t;
    differ += da != db;
  }
  RecordProperty("texels_differing_by_one_code", std::to_string(differ));
}

TEST(Sampling, DeterministicAcrossRuns) {
  const Mesh mesh = makeTorus(1.0f, 0.35f, 64, 32);
  const SampledGrid a = sample(mesh, 2);
  const SampledGrid b = sample(mesh, 2);
  EXPECT_EQ(a.maps.distance, b.maps.distance);
  EXPECT_EQ(a.maps.normal, b.maps.normal);
  EXPECT_EQ(a.maps.color, b.maps.color);
  EXPECT_EQ(a.maps.cell_crossings, b.maps.cell_crossings);
  EXPECT_EQ(a.maps.cell_hidden, b.maps.cell_hidden);
  EXPECT_GT(a.maps.hidden_crossings, 0u) << "a torus at N = 2 overlaps";
}

// A face point on a face shared with a B cell is inside the closed surface without a ray: the B
// cell holds no surface and is inside. The rule sampling takes for such empty lines must agree with
// the ray it saves (LineTracer::lineStartInside), on every such line.
TEST(Sampling, FacePointsNextToBlackCellsAreInsideAsTheirRaysSay) {
  static EmbreeDevice device;
  const Mesh mesh = makeBumpySphere(4, 1.0f, 0.15f, 9.0f);
  EmbreeScene scene(device, mesh);
  const int T = 16;
  const ClassifiedGrid grid = classifyGrid(mesh, 12, ProjectionFit::Paper);
  LineTracer tracer(scene, grid.cells.grid);
  const SampledMaps maps = sampleMaps(tracer, grid.faces, grid.cells.greyCount(), T, 4);
  size_t lines = 0;
  for (const DomainFace& face : grid.faces) {
    if (face.across != CellClass::Black) continue;
    // Internal in the cell complex's own mask too (externalFaces, from which the cell's case and
    // projection come, cases.cpp): the sampler's record of the neighbour and the classification's
    // must agree that this face lies inside the solid.
    EXPECT_EQ(grid.cells.externalFaces[face.grey] & (1u << face.face), 0u)
        << "layer " << face.layer << " of cell " << face.cell.x << "," << face.cell.y << ","
        << face.cell.z << " face " << face.face;
    for (int j = 0; j < T; ++j)
      for (int i = 0; i < T; ++i) {
        const size_t t = size_t(face.layer) * T * T + size_t(j) * T + size_t(i);
        if (maps.distance[t] != kDistanceEmpty) continue;
        ++lines;
        EXPECT_TRUE(facePointInside(maps.color[t]))
            << "layer " << face.layer << " texel " << i << "," << j;
        EXPECT_EQ(statusRule(maps.color[t]), StatusRule::BeyondCell);
        int found = 0;
        const glsl::ProjectionLine line =
            glsl::projectionLine(face.projection, face.face, glsl::texelCenterUV({i, j}, T));
        EXPECT_TRUE(tracer.lineStartInside(face.cell, line, &found))
            << "layer " << face.layer << " texel " << i << "," << j;
        EXPECT_EQ(found, 1);
      }
  }
  ASSERT_GT(lines, 100u) << "the sphere at N = 12 must have empty lines on faces next to B cells";
}

}  // namespace
}  // namespace cr
