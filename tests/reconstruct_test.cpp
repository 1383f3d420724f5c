// SPDX-License-Identifier: MIT
// The reconstruction of a triangle mesh from the maps (reconstruct.h), its levels of detail
// (distance_lod.h) and its accuracy against the original (point_distance.h), and `extract`.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <cuberelief/construction/construction.h>
#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/lod/distance_lod.h>
#include <cuberelief/lod/reconstruct.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/reference/point_distance.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/error.h>
#include "test_util.h"

namespace cr {
namespace {

EmbreeDevice& device() {
  static EmbreeDevice d;
  return d;
}

Representation build(const Mesh& mesh, int grid, int tex) {
  BuildOptions o;
  o.grid = grid;
  o.texture_size = tex;
  return buildRepresentation(mesh, o, device());
}

// A quantized distance is off by at most half a code step of its line, and a line is at most the
// cell's diagonal, sqrt(3) cells long; float arithmetic on coordinates of order 1 adds a few ulps.
double quantizationBound(const Representation& rep) {
  return 0.5 * std::sqrt(3.0) / double(kDistanceMaxCode) * rep.cell_size + 1e-6;
}

TEST(ClosestPoint, MatchesBruteForceOnTheTrianglesPlaneAndEdges) {
  const glm::vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  test::SplitMix64 rng(7);
  auto uniform = [&] { return float(double(rng() >> 11) / double(1ull << 53)) * 4.0f - 2.0f; };
  for (int k = 0; k < 2000; ++k) {
    const glm::vec3 p(uniform(), uniform(), uniform());
    // Brute force over a fine barycentric grid: its spacing 1/400 bounds the error of the minimum.
    float best = 1e30f;
    for (int i = 0; i <= 400; ++i)
      for (int j = 0; i + j <= 400; ++j)
        best = std::min(best, glm::length(a + (float(i) / 400.0f) * (b - a) +
                                          (float(j) / 400.0f) * (c - a) - p));
    const float d = glm::length(closestPointOnTriangle(p, a, b, c) - p);
    ASSERT_LE(d, best + 1e-5f) << "p = " << p.x << " " << p.y << " " << p.z;
    ASSERT_GE(d, best - 2.0f / 400.0f) << "p = " << p.x << " " << p.y << " " << p.z;
  }
}

TEST(PointDistance, SphereSamplesAndDistances) {
  const Mesh sphere = makeIcosphere(3, 1.0f);
  const PointDistance bvh(device(), sphere.positions, sphere.triangles);
  // Samples lie on the mesh: distance 0 up to float rounding.
  const std::vector<glm::vec3> on = samplePointsOnMesh(sphere, 500, 3);
  ASSERT_EQ(on.size(), 500u);
  for (float d : bvh.distances(on)) EXPECT_LT(d, 1e-5f);
  EXPECT_EQ(samplePointsOnMesh(sphere, 10, 3), samplePointsOnMesh(sphere, 10, 3));
  // A point at radius 3 is 2 from the sphere, less the icosphere's inset (its faces' centers lie
  // at 0.99 of the radius at level 3, vertices on it): between 2 and 2.01.
  const float d = bvh.distance(glm::vec3(0.0f, 3.0f, 0.0f));
  EXPECT_GE(d, 2.0f - 1e-5f);
  EXPECT_LE(d, 2.01f);
  EXPECT_TRUE(std::isinf(bvh.distance(glm::vec3(0.0f, 3.0f, 0.0f), 1.0f)));  // nothing within 1
}

ReconstructOptions withoutBorderGroups() {
  ReconstructOptions o;
  o.border_groups = false;
  return o;
}

TEST(Reconstruct, SphereInOneCellLiesWithinTheQuantizationError) {
  const Mesh sphere = makeIcosphere(4, 0.8f);
  const Representation rep = build(sphere, 1, 32);
  // Every texel of the six faces sees the sphere once: with the border groups, (T + 1)^2 quads and
  // (T + 2)^2 vertices per face (a row and a column more on every side, on the face's border).
  const ReconstructedMesh bordered = reconstructMesh(rep, 0);
  EXPECT_EQ(bordered.quads, 6u * 33u * 33u);
  EXPECT_EQ(bordered.mesh.positions.size(), 6u * 34u * 34u);
  // Without them, (T - 1)^2 quads and T^2 vertices, all at texel centers: those are the stored
  // crossings, checked against the quantization bound (the border vertices are extrapolated).
  const ReconstructedMesh rec = reconstructMesh(rep, 0, withoutBorderGroups());
  EXPECT_EQ(rec.quads, 6u * 31u * 31u);
  EXPECT_EQ(rec.mesh.positions.size(), 6u * 32u * 32u);
  EXPECT_EQ(rec.mesh.triangles.size(), 2u * rec.quads);
  const PointDistance original(device(), sphere.positions, sphere.triangles);
  const double bound = quantizationBound(rep);
  float worst = 0.0f;
  for (float d : original.distances(rec.mesh.positions)) worst = std::max(worst, d);
  EXPECT_LE(worst, bound) << "bound " << bound;
  // Normals are the stored ones, outward; triangles wound counter-clockwise seen from outside.
  const glm::vec3 center = sphere.bounds.center();
  for (size_t v = 0; v < rec.mesh.positions.size(); v += 97)
    EXPECT_GT(glm::dot(rec.mesh.normals[v], glm::normalize(rec.mesh.positions[v] - center)), 0.99f);
  EXPECT_GT(signedVolume(rec.mesh), 0.0);
  // The border vertices lie on the border's projection lines at the ray-cast's extrapolated
  // distance: off the sphere by the linear extrapolation's error over half a texel, second order
  // in the pitch (measured 0.011 texels here); a tenth of a texel leaves a ninefold margin.
  float worstBorder = 0.0f;
  for (float d : original.distances(bordered.mesh.positions))
    worstBorder = std::max(worstBorder, d);
  EXPECT_LE(worstBorder, 0.1f * bordered.texel_world);
}

TEST(Reconstruct, ClosedMeshAtLevelZeroHasNoCrackAboveOneTexel) {
  // The border groups take every patch out to its face's border, where the next face's (same cell)
  // or the next cell's patch starts on the same extrapolated surface: measured at most 0.07 texels
  // apart on these meshes at N = 1 to 4 (16 to 64 texels per face). Without them each patch stops
  // half a texel inside its face, and two neighbours end up to one texel apart, over one where the
  // seam is not at right angles to both faces' texel rows (N = 3: 816 and 864 cracks of 1.02
  // texels). Contours seen along the lines are another matter (a torus' inner equator seen from the
  // faces above and below it: results/reconstruction/README.md); these spheres have none inside a
  // face.
  for (const auto& [name, mesh] : {std::pair<const char*, Mesh>{"sphere", makeIcosphere(4, 0.8f)},
                                   {"bumpy sphere", makeBumpySphere(4, 0.8f, 0.05f, 3.0f)}}) {
    for (int grid : {1, 2, 3, 4}) {
      const Representation rep = build(mesh, grid, 32);
      const CrackStats cracks = measureCracks(device(), reconstructMesh(rep, 0));
      EXPECT_GT(cracks.boundary_edges, 0u)
          << name;  // the patches are not welded: their borders are seams
      EXPECT_LE(cracks.max_texels, 1.0) << name << " N = " << grid << ": " << cracks.cracks
                                        << " cracks of " << cracks.boundary_edges;
      EXPECT_EQ(cracks.cracks, 0u) << name << " N = " << grid;
      if (grid == 3) {  // the cracks the border groups close
        const CrackStats before =
            measureCracks(device(), reconstructMesh(rep, 0, withoutBorderGroups()));
        EXPECT_GT(before.cracks, 0u) << name;
        EXPECT_GT(before.max_texels, 1.0) << name;
      }
    }
  }
}

TEST(Reconstruct, FoldsBetweenCrossingLayersAreStitched) {
  // A torus at N = 3: lines towards the CoP graze its tube, whose two sides are crossings 0 and 1
  // of the same texels up to the contour; the stitched folds join them there, and their edges are
  // then no longer boundary edges.
  const Representation rep = build(makeTorus(1.0f, 0.45f, 96, 48), 3, 32);
  ReconstructOptions stitch;
  stitch.stitch_folds = true;
  const ReconstructedMesh rec = reconstructMesh(rep, 0, stitch);
  EXPECT_EQ(reconstructMesh(rep, 0).fold_quads, 0u);  // off by default
  EXPECT_GT(rec.fold_quads, 0u);
  const std::vector<BoundaryEdge> boundary = boundaryEdges(rec.mesh, rec.triangle_layer);
  size_t foldTriangles = 0;
  const size_t firstFold = rec.mesh.triangles.size() - 2 * rec.fold_quads;
  for (const BoundaryEdge& e : boundary) {
    for (size_t t = firstFold; t < rec.mesh.triangles.size(); ++t) {
      const glm::uvec3 tri = rec.mesh.triangles[t];
      // The edge each fold quad was built on (its first triangle's first edge) is closed now.
      if ((t - firstFold) % 2 == 0 && edgeKey(tri.x, tri.y) == edgeKey(e.a, e.b)) ++foldTriangles;
    }
  }
  EXPECT_EQ(foldTriangles, 0u);
}

TEST(DistanceLevels, SizesAndLevelZeroCopy) {
  const Representation rep = build(makeIcosphere(3, 0.8f), 1, 32);
  EXPECT_EQ(maxDistanceLevels(rep), 5);  // 32, 16, 8, 4, 2
  const std::vector<DistanceLevel> levels = buildDistanceLevels(rep, 99);
  ASSERT_EQ(levels.size(), 5u);
  EXPECT_EQ(levels[0].distance, rep.distance);
  for (size_t l = 0; l < levels.size(); ++l) {
    EXPECT_EQ(levels[l].size, 32 >> l);
    EXPECT_EQ(levels[l].distance.size(), rep.distanceLayerCount() * levels[l].texelsPerLayer());
    EXPECT_EQ(levels[l].color.size(), rep.layer_count * levels[l].texelsPerLayer());
  }
}

TEST(DistanceLevels, NeverAveragesAcrossAJump) {
  // Two parallel sheets seen along one line direction: a coarse texel over children of both holds
  // one of their distances, not the mean (a surface half-way between, where there is none).
  const Mesh slab = makeBox(glm::vec3(-1.0f, -1.0f, -0.3f), glm::vec3(1.0f, 1.0f, 0.3f), 8);
  const Representation rep = build(slab, 2, 16);
  const std::vector<DistanceLevel> levels = buildDistanceLevels(rep, 3);
  const std::vector<DistanceLayerInfo> info = distanceLayerInfo(rep);
  const PointDistance original(device(), slab.positions, slab.triangles);
  // Every coarse texel's point lies on the slab's surface within a coarse texel (the chosen sheet's
  // mean is off its own children's plane by at most their spread), never in the gap between.
  for (size_t l = 1; l < levels.size(); ++l) {
    const DistanceLevel& lv = levels[l];
    for (size_t layer = 0; layer < info.size(); ++layer) {
      const GreyCellRecord& cell = rep.cells[info[layer].grey];
      Grid g;
      g.n = rep.grid_n;
      for (int j = 0; j < lv.size; ++j)
        for (int i = 0; i < lv.size; ++i) {
          const uint16_t code = lv.distance[lv.index(uint32_t(layer), i, j)];
          if (code == kDistanceEmpty) continue;
          const glm::vec3 q =
              texelSurfacePoint(cell.projection, info[layer].face, {i, j}, lv.size, code);
          const glm::vec3 p =
              glsl::cellLocalToWorld(rep.grid_lo, rep.cell_size, g.coords(cell.cell), q);
          ASSERT_LE(original.distance(p), rep.cell_size / float(lv.size))
              << "level " << l << " layer " << layer;
        }
    }
  }
}

TEST(DistanceLevels, FacesFallFourfoldAndErrorGrowsWithTheLevel) {
  const Mesh mesh = makeBumpySphere(4, 1.0f, 0.08f, 3.0f);
  const Representation rep = build(mesh, 2, 64);
  const PointDistance original(device(), mesh.positions, mesh.triangles);
  const std::vector<DistanceLevel> levels = buildDistanceLevels(rep, maxDistanceLevels(rep));
  size_t previousFaces = 0;
  double previousError = 0.0;
  for (size_t l = 0; l < levels.size(); ++l) {
    const ReconstructedMesh rec = reconstructMesh(rep, levels[l], int(l));
    const SurfaceDistance d = measureSurfaceDistance(device(), mesh, original, rec.mesh, 20000, 1);
    if (l > 0) {
      // A level of size s has (s + 1)^2 groups per full face with the border groups against
      // (2s + 1)^2 one level finer: 4x at large s, (2s + 1)^2 / (s + 1)^2 = 2.8x at s = 2; jumps
      // and the surface's outline on the faces move it a little.
      const double s = double(rec.size), expected = (2 * s + 1) * (2 * s + 1) / ((s + 1) * (s + 1));
      const double ratio = double(previousFaces) / double(rec.mesh.triangles.size());
      EXPECT_NEAR(ratio, expected, 0.2 * expected) << "level " << l;
      // The distance error grows with the level, never shrinks (mean, both directions).
      EXPECT_GE(d.to_original.mean + d.from_original.mean, previousError) << "level " << l;
    }
    previousFaces = rec.mesh.triangles.size();
    previousError = d.to_original.mean + d.from_original.mean;
  }
}

TEST(ExtractCli, WritesAMeshAndRefusesBadInput) {
  test::TempDir dir;
  const Mesh sphere = makeIcosphere(3, 0.8f);
  const std::string meshPath = dir.file("sphere.ply");
  saveMesh(sphere, meshPath);
  Representation rep = build(sphere, 1, 16);
  recordSourceFile(rep, meshPath);
  const std::string model = dir.file("sphere.ccr");
  saveRepresentation(rep, model);
  const std::string cli = test::shellQuote(CUBERELIEF_CLI);
  const test::CommandResult ok = test::runCommand(
      cli + " extract " + test::shellQuote(model) + " --lod 1 -o " +
          test::shellQuote(dir.file("out.off")) + " --measure " + test::shellQuote(meshPath) +
          " --json " + test::shellQuote(dir.file("m.json")),
      dir);
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const Mesh out = loadMesh(dir.file("out.off"));
  // Level 1: 8 x 8 texels per face, all on the sphere: 9 x 9 quads with the border groups, 7 x 7
  // without.
  EXPECT_EQ(out.faceCount(), size_t(2 * 6 * 9 * 9));
  const test::CommandResult inner = test::runCommand(cli + " extract " + test::shellQuote(model) +
                                                         " --lod 1 --no-border-groups -o " +
                                                         test::shellQuote(dir.file("inner.off")),
                                                     dir);
  ASSERT_EQ(inner.exit_code, 0) << inner.err;
  EXPECT_EQ(loadMesh(dir.file("inner.off")).faceCount(), size_t(2 * 6 * 7 * 7));
  EXPECT_NE(ok.out.find("cracks"), std::string::npos);
  EXPECT_NE(test::readFile(dir.file("m.json")).find("from_original"), std::string::npos);
  const test::CommandResult badLod =
      test::runCommand(cli + " extract " + test::shellQuote(model) + " --lod 4 -o " +
                           test::shellQuote(dir.file("x.ply")),
                       dir);
  EXPECT_EQ(badLod.exit_code, int(ExitCode::Usage));
  EXPECT_NE(badLod.err.find("--lod 4"), std::string::npos) << badLod.err;
  const test::CommandResult badFile = test::runCommand(
      cli + " extract " + test::shellQuote(meshPath) + " -o " + test::shellQuote(dir.file("x.ply")),
      dir);
  EXPECT_EQ(badFile.exit_code, int(ExitCode::BadInput));
  saveMesh(makeIcosphere(2, 0.8f), dir.file("other.ply"));
  const test::CommandResult otherMesh =
      test::runCommand(cli + " extract " + test::shellQuote(model) + " --measure " +
                           test::shellQuote(dir.file("other.ply")),
                       dir);
  EXPECT_EQ(otherMesh.exit_code, int(ExitCode::BadInput));
  EXPECT_NE(otherMesh.err.find("built from another mesh"), std::string::npos) << otherMesh.err;
}

}  // namespace
}  // namespace cr
