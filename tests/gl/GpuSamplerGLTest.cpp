// SPDX-License-Identifier: MIT
// The GPU sampler (gpu/cuberelief/gpu/gpu_sampler.h) against the CPU sampler (sampling.h), texel by
// texel on the same grids: distance codes, empty texels, normals and colors; the overlap counts
// behind
// --grid auto; the layout shared with the shaders; and `cuberelief build --sampler gpu`.
//
// CUBERELIEF_SAMPLER_SURVEY=path[,path...] (relative to the source folder) also runs
// GpuSamplerGLTest.Survey on those meshes at their auto grid and prints the table of
// results/sampler/README.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <cuberelief/cells/octahedral.h>
#include <cuberelief/construction/construction.h>
#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/gpu/gpu_sampler.h>
#include <cuberelief/gpu/gpu_sampler_layout.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/representation/codecs.h>
#include "gl_test_support.h"
#include "test_util.h"

namespace cr {
namespace {

class GpuSamplerGLTest : public test::GlTest {};

EmbreeDevice& embreeDevice() {
  static EmbreeDevice device;
  return device;
}

// What "away from triangle edges" means here: neither sampler's surface point lies within
// kEdgeBandTexels texel widths (1 / T of a cell, measured on the surface) of an edge of the
// triangle it was found on. Near an edge the two samplers may legitimately differ: the rasterizer
// gives a texel center on an edge's image to one side by GL's fill rule after snapping the image
// to its subpixel grid (1/256 of a texel on llvmpipe; GL allows 1/16), where Embree tests the line
// against each triangle in floating point. Where the two sides of the edge continue the same
// surface this changes nothing; at a silhouette or a crease one sampler may see the surface (or
// the one behind it) and the other not. 1/32 texel is 8 times llvmpipe's snapping; it leaves out
// about 2/32 texel x perimeter / area of the surface's texels (9% of the sphere's at N = 2, whose
// triangles are 2.5 texels across). The tests also hold all texels, edges included, to
// kMinAgreementAll.
constexpr double kEdgeBandTexels = 1.0 / 32.0;
// The fraction of the texels away from edges that must agree (both empty, or distance codes within
// one quantization step). Measured on llvmpipe (2026-12-18): 100% on every mesh here, edges
// included (16K to 806K texels each); the bound leaves one texel in 10^4 for another rasterizer's
// rounding, where the issue asked 99%.
constexpr double kMinAgreement = 0.9999;
// All texels, edges included (a texel center on an edge gets one triangle or the other, continuing
// the same surface): measured 100% too, the same margin.
constexpr double kMinAgreementAll = 0.9999;
// Normals where distances agree: the CPU's and GPU's interpolations of the same vertex normals at
// points a distance code apart (measured 0.048 degrees apart with 32-bit codes), each encoded as a
// 16-bit octahedral code within 0.64 degrees of its normal (octahedral.h): two such codes lie
// within 0.048 + 2 x 0.64 = 1.33 degrees; 1.5 degrees, still far below what a wrong triangle gives
// on these meshes.
constexpr double kMaxNormalDegrees = 1.5;
// Fraction of the compared normals allowed over kMaxNormalDegrees: those of texels whose two
// points, a code apart, lie on either side of a crease at the edge band's border.
constexpr double kMaxNormalOutliers = 0.002;

struct Agreement {
  size_t texels = 0;
  size_t near_edge = 0;  // left out of the counts below
  size_t away = 0;       // texels away from edges
  size_t agree = 0;      // of those: both empty, or both hit within one code
  size_t both_empty = 0, cpu_only = 0, gpu_only = 0, both_hit = 0;
  size_t within_code = 0;               // both hit, codes within one step
  size_t same_code = 0;                 // both hit, the same code
  size_t normals = 0, normals_off = 0;  // compared where codes agree; over kMaxNormalDegrees
  double worst_normal_deg = 0.0;
  size_t colors = 0, colors_off = 0;  // RGB channels more than one code apart
  size_t status_off = 0;              // face point status (inside or not) differs
  size_t rule_off = 0;                // the same status, decided by another rule
  size_t inside = 0;                  // away texels whose face point the CPU says is inside
  // Both hit but more than a code apart, away from edges: by how far (2..16 codes, more), and
  // whether the two samplers found the same triangle.
  size_t off_near = 0, off_far = 0, off_same_triangle = 0;
  double off_max_cos = 0.0;  // of those: the largest |cos| between the line and the CPU's triangle
  size_t all_agree = 0;      // agreement over every texel, edges included
  size_t kind_away[4] = {}, kind_agree[4] = {};

  double rate() const { return away ? double(agree) / double(away) : 1.0; }
  double rateAll() const { return texels ? double(all_agree) / double(texels) : 1.0; }
  std::string describe() const {
    std::ostringstream os;
    os.precision(5);
    os << agree << " of " << away << " texels away from edges agree (" << 100.0 * rate()
       << "%; all texels " << 100.0 * rateAll() << "%, " << near_edge
       << " near edges); away: both empty " << both_empty << ", CPU only " << cpu_only
       << ", GPU only " << gpu_only << ", both " << both_hit << " (" << within_code
       << " within a code, " << same_code << " equal); normals over " << kMaxNormalDegrees
       << " deg: " << normals_off << " of " << normals << " (worst " << worst_normal_deg
       << "); colors off: " << colors_off << " of " << colors << "; status off: " << status_off
       << " (inside " << inside << "; same status, other rule: " << rule_off
       << "); both hit, over a code apart: " << off_near << " by 2..16 codes, " << off_far
       << " by more (" << off_same_triangle
       << " on the same triangle, |cos| to its normal <= " << off_max_cos << ")";
    const char* kinds[4] = {"perspective", "axial", "planar", "parallel"};
    for (int k = 0; k < 4; ++k)
      if (kind_away[k] > 0)
        os << "; " << kinds[k] << " " << 100.0 * double(kind_agree[k]) / double(kind_away[k])
           << "% of " << kind_away[k];
    return os.str();
  }
};

double distanceToSegment(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 ab = b - a;
  const double len2 = glm::dot(ab, ab);
  const double s = len2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  return glm::length(p - (a + s * ab));
}

// World distance from p to the boundary of triangle `prim`.
double distanceToEdges(const Mesh& mesh, uint32_t prim, const glm::dvec3& p) {
  const glm::uvec3 t = mesh.triangles[prim];
  const glm::dvec3 a(mesh.positions[t.x]), b(mesh.positions[t.y]), c(mesh.positions[t.z]);
  return std::min(
      {distanceToSegment(p, a, b), distanceToSegment(p, b, c), distanceToSegment(p, c, a)});
}

int channelDifference(uint32_t a, uint32_t b) {
  int worst = 0;
  for (int k = 0; k < 3; ++k)
    worst = std::max(worst, std::abs(int((a >> (8 * k)) & 0xffu) - int((b >> (8 * k)) & 0xffu)));
  return worst;
}

Agreement compareSamplers(const Mesh& mesh, const LineTracer& tracer, const ClassifiedGrid& grid,
                          int T, const SampledMaps& cpu, const SampledMaps& gpu,
                          const std::vector<uint32_t>& gpuTriangles) {
  Agreement a;
  const Grid& g = grid.cells.grid;
  const double band = kEdgeBandTexels / double(T) * double(g.cellSize);
  Crossing first[1];
  for (const DomainFace& f : grid.faces)
    for (int j = 0; j < T; ++j)
      for (int i = 0; i < T; ++i) {
        const size_t t = (size_t(f.layer) * size_t(T) + size_t(j)) * size_t(T) + size_t(i);
        ++a.texels;
        const glsl::ProjectionLine line =
            glsl::projectionLine(f.projection, f.face, glsl::texelCenterUV(glm::ivec2(i, j), T));
        const uint16_t cc = cpu.distance[t], gc = gpu.distance[t];
        const bool cpuHit = cc != kDistanceEmpty, gpuHit = gc != kDistanceEmpty;
        const bool agree = cpuHit == gpuHit && (!cpuHit || std::abs(int(cc) - int(gc)) <= 1);
        a.all_agree += agree ? 1 : 0;
        double edge = 1e30;
        uint32_t cpuTriangle = kNoSampledTriangle;
        if (tracer.traceLine(f.cell, line, first) > 0) {
          cpuTriangle = first[0].prim;
          const glm::uvec3 tri = mesh.triangles[first[0].prim];
          const double u = first[0].u, v = first[0].v;
          const glm::dvec3 p = (1.0 - u - v) * glm::dvec3(mesh.positions[tri.x]) +
                               u * glm::dvec3(mesh.positions[tri.y]) +
                               v * glm::dvec3(mesh.positions[tri.z]);
          edge = distanceToEdges(mesh, first[0].prim, p);
        }
        if (gpuHit && gpuTriangles[t] != kNoSampledTriangle) {
          const glm::vec3 q = line.start + decodeDistance(gc, line.length) * line.dir;
          const glm::dvec3 p(glsl::cellLocalToWorld(g.lo, g.cellSize, f.cell, q));
          edge = std::min(edge, distanceToEdges(mesh, gpuTriangles[t], p));
        }
        if (edge < band) {
          ++a.near_edge;
          continue;
        }
        ++a.away;
        a.agree += agree ? 1 : 0;
        a.kind_away[f.projection.kind]++;
        a.kind_agree[f.projection.kind] += agree ? 1 : 0;
        // The alpha byte: the status, and the rule that decided it (representation.h). For an
        // IG cell's empty texel the CPU says NoSurface where nothing lies along the line beyond
        // the cell, which the GPU's vote over the cell's lines cannot tell from BeyondCell.
        const bool statusAgrees = facePointInside(cpu.color[t]) == facePointInside(gpu.color[t]);
        a.status_off += statusAgrees ? 0 : 1;
        a.rule_off += statusAgrees && (cpu.color[t] >> 24) != (gpu.color[t] >> 24) ? 1 : 0;
        a.inside += facePointInside(cpu.color[t]) ? 1 : 0;
        if (!cpuHit && !gpuHit) ++a.both_empty;
        if (cpuHit && !gpuHit) ++a.cpu_only;
        if (!cpuHit && gpuHit) ++a.gpu_only;
        if (!cpuHit || !gpuHit) continue;
        ++a.both_hit;
        if (!agree) {
          (std::abs(int(cc) - int(gc)) <= 16 ? a.off_near : a.off_far)++;
          a.off_same_triangle += cpuTriangle == gpuTriangles[t] ? 1 : 0;
          if (cpuTriangle != kNoSampledTriangle) {
            const glm::uvec3 tri = mesh.triangles[cpuTriangle];
            const glm::vec3 n =
                glm::normalize(glm::cross(mesh.positions[tri.y] - mesh.positions[tri.x],
                                          mesh.positions[tri.z] - mesh.positions[tri.x]));
            a.off_max_cos = std::max(a.off_max_cos, double(std::abs(glm::dot(n, line.dir))));
          }
          continue;
        }
        ++a.within_code;
        a.same_code += cc == gc ? 1 : 0;
        const double angle = glm::degrees(std::acos(std::clamp(
            double(glm::dot(glsl::oct16Unpack(cpu.normal[t]), glsl::oct16Unpack(gpu.normal[t]))),
            -1.0, 1.0)));
        ++a.normals;
        a.worst_normal_deg = std::max(a.worst_normal_deg, angle);
        a.normals_off += angle > kMaxNormalDegrees ? 1 : 0;
        ++a.colors;
        a.colors_off += channelDifference(cpu.color[t], gpu.color[t]) > 1 ? 1 : 0;
      }
  return a;
}

struct Comparison {
  SampledMaps cpu, gpu;
  Agreement agreement;
  size_t kind_faces[4] = {};
};

Comparison compareOnGrid(GlContext& context, const Mesh& mesh, int n, int T) {
  const ClassifiedGrid grid = classifyGrid(mesh, n, ProjectionFit::Paper);
  EmbreeScene scene(embreeDevice(), mesh);
  const LineTracer tracer(scene, grid.cells.grid);
  Comparison c;
  c.cpu = sampleSingleLayer(tracer, grid.faces, grid.cells.greyCount(), T);
  GpuSamplerOptions options;
  options.record_triangles = true;
  GpuSampler sampler(context, mesh, options);
  c.gpu = sampler.sample(grid, T);
  c.agreement = compareSamplers(mesh, tracer, grid, T, c.cpu, c.gpu, sampler.lastTriangles());
  for (const DomainFace& f : grid.faces) c.kind_faces[f.projection.kind]++;
  return c;
}

void expectAgreement(const Comparison& c, const std::string& what) {
  const Agreement& a = c.agreement;
  std::printf("%s: %s\n", what.c_str(), a.describe().c_str());
  SCOPED_TRACE(what + ": " + a.describe());
  EXPECT_GE(a.rate(), kMinAgreement);
  EXPECT_GE(a.rateAll(), kMinAgreementAll);
  ASSERT_GT(a.away, a.texels / 2) << "the edge band leaves out most texels";
  // Empty texels: a texel one sampler leaves empty and the other not, away from edges, is a
  // surface one of them lost (or made up), not rounding.
  EXPECT_LE(double(a.cpu_only + a.gpu_only), (1.0 - kMinAgreement) * double(a.away));
  EXPECT_GT(a.both_hit, 0u);
  EXPECT_LE(double(a.normals_off), kMaxNormalOutliers * double(a.normals) + 1.0)
      << "worst " << a.worst_normal_deg << " degrees";
  EXPECT_LE(double(a.colors_off), kMaxNormalOutliers * double(a.colors) + 1.0);
  EXPECT_LE(double(a.status_off), (1.0 - kMinAgreement) * double(a.away));
  // Every kind the grid has is held to the same bar: a kind's few texels must not hide behind
  // the others'.
  for (int k = 0; k < 4; ++k) {
    if (a.kind_away[k] >= 1000) {
      EXPECT_GE(double(a.kind_agree[k]) / double(a.kind_away[k]), kMinAgreement) << "kind " << k;
    }
  }
  EXPECT_EQ(c.gpu.truncated_lines, 0u);
}

// Vertex colors from the position, so the interpolation and the sRGB encoding are compared too
// (procedural meshes are white).
Mesh colored(Mesh mesh) {
  for (size_t v = 0; v < mesh.positions.size(); ++v)
    mesh.colors[v] = glm::clamp(0.5f + 0.4f * glm::sin(3.0f * mesh.positions[v]), 0.0f, 1.0f);
  return mesh;
}

TEST_F(GpuSamplerGLTest, LayoutMatchesTheDriver) {
  GpuSampler sampler(context(), makeIcosphere(1));
  for (const GlProgram* program : {&sampler.linearProgram(), &sampler.axialProgram()}) {
    auto query = [&](const char* name, GLenum property) {
      const GLuint index = glGetProgramResourceIndex(program->id(), GL_BUFFER_VARIABLE, name);
      EXPECT_NE(index, GL_INVALID_INDEX) << program->label() << ": " << name;
      GLint value = -1;
      glGetProgramResourceiv(program->id(), GL_BUFFER_VARIABLE, index, 1, &property, 1, nullptr,
                             &value);
      return value;
    };
    using glsl::SamplerGpuFace;
    using glsl::SamplerGpuVertex;
    EXPECT_EQ(query("samplerVertices[0].position", GL_OFFSET),
              GLint(offsetof(SamplerGpuVertex, position)));
    EXPECT_EQ(query("samplerVertices[0].normal", GL_OFFSET),
              GLint(offsetof(SamplerGpuVertex, normal)));
    EXPECT_EQ(query("samplerVertices[0].color", GL_OFFSET),
              GLint(offsetof(SamplerGpuVertex, color)));
    EXPECT_EQ(query("samplerVertices[0].position", GL_TOP_LEVEL_ARRAY_STRIDE),
              GLint(sizeof(SamplerGpuVertex)));
    EXPECT_EQ(query("samplerFaces[0].origin", GL_OFFSET), GLint(offsetof(SamplerGpuFace, origin)));
    EXPECT_EQ(query("samplerFaces[0].axis", GL_OFFSET), GLint(offsetof(SamplerGpuFace, axis)));
    EXPECT_EQ(query("samplerFaces[0].cell", GL_OFFSET), GLint(offsetof(SamplerGpuFace, cell)));
    EXPECT_EQ(query("samplerFaces[0].meta", GL_OFFSET), GLint(offsetof(SamplerGpuFace, meta)));
    EXPECT_EQ(query("samplerFaces[0].origin", GL_TOP_LEVEL_ARRAY_STRIDE),
              GLint(sizeof(SamplerGpuFace)));
    EXPECT_EQ(query("samplerTriangles[0]", GL_ARRAY_STRIDE), GLint(sizeof(uint32_t)));
  }
}

// A sphere: perspective cells (cases 0, 1, 2a, 3b) at N = 2; axial and parallel ones too at N = 4.
TEST_F(GpuSamplerGLTest, AgreesWithTheCpuSamplerOnASphere) {
  const Mesh mesh = colored(makeIcosphere(4, 1.0f));
  for (int n : {2, 4}) {
    const Comparison c = compareOnGrid(context(), mesh, n, 32);
    expectAgreement(c, "icosphere N = " + std::to_string(n));
    if (n == 4) {
      for (int k :
           {glsl::kProjectionPerspective, glsl::kProjectionAxial, glsl::kProjectionParallel})
        EXPECT_GT(c.kind_faces[k], 0u) << "no faces of kind " << k;
    }
  }
}

// A torus: thin walls, cells with two sheets, the axial cases around the tube, IG cells.
TEST_F(GpuSamplerGLTest, AgreesWithTheCpuSamplerOnATorus) {
  const Comparison c = compareOnGrid(context(), makeTorus(1.0f, 0.35f, 96, 48), 8, 32);
  expectAgreement(c, "torus N = 8");
  EXPECT_GT(c.kind_faces[glsl::kProjectionAxial], 0u);
  // IG cells whose face points are inside the tube: the status the fragment shader and the vote
  // over each cell's lines decide (gpu_sampler.cpp).
  EXPECT_GT(c.agreement.inside, 0u);
}

// Many small slopes, and triangles larger than the texels at N = 2 (long edges in axial cells).
TEST_F(GpuSamplerGLTest, AgreesWithTheCpuSamplerOnABumpySphere) {
  const Mesh mesh = makeBumpySphere(3, 1.0f, 0.08f, 5.0f);
  for (int n : {2, 8})
    expectAgreement(compareOnGrid(context(), mesh, n, 32), "bumpy N = " + std::to_string(n));
}

// Boxes: axis-aligned faces, texel lines along triangle edges (the edge rule's stress case), and
// a plate thinner than a cell, whose cells have two opposite external faces (case 4a, planar).
TEST_F(GpuSamplerGLTest, AgreesWithTheCpuSamplerOnBoxes) {
  const Mesh box = makeBox(glm::vec3(-1.0f, -0.6f, -0.3f), glm::vec3(1.0f, 0.7f, 0.4f), 3);
  expectAgreement(compareOnGrid(context(), box, 4, 16), "box N = 4");
  // N = 7 puts the plate inside one layer of cells (the cube's planes at z = -0.043 and 0.243).
  const Mesh plate = makeBox(glm::vec3(-1.0f, -1.0f, 0.05f), glm::vec3(1.0f, 1.0f, 0.15f), 4);
  const Comparison c = compareOnGrid(context(), plate, 7, 16);
  expectAgreement(c, "plate N = 7");
  EXPECT_GT(c.kind_faces[glsl::kProjectionPlanar], 0u);
}

// A real mesh, small enough to stay fast on llvmpipe: fandisk (12.9K faces) at its auto grid.
TEST_F(GpuSamplerGLTest, AgreesWithTheCpuSamplerOnFandisk) {
  const Mesh mesh = loadMesh(std::string(CUBERELIEF_SOURCE_DIR) + "/data/meshes/fandisk.off");
  expectAgreement(compareOnGrid(context(), mesh, 4, 64), "fandisk N = 4");
}

// The error measured on probe rays drives --grid auto (Embree traces the probes through the mesh
// whoever samples the maps); the GPU sampler's maps measure as the CPU sampler's, so auto stops at
// the same N. The overlap ratio, still reported, comes from the stencil counts.
TEST_F(GpuSamplerGLTest, AutoGridChoosesTheSameSize) {
  const Mesh mesh = makeTorus(1.0f, 0.2f, 64, 32);
  BuildOptions o;
  o.texture_size = 16;
  o.max_layers = 1;  // the GPU sampler's single layer (the paper's maps)
  BuildReport cpuReport, gpuReport;
  const Representation cpu = buildRepresentation(mesh, o, embreeDevice(), {}, &cpuReport);
  GpuSampler sampler(context(), mesh);
  BuildHooks hooks;
  hooks.sampler = [&](const ClassifiedGrid& g, int T, const ProgressCallback& p) {
    return sampler.sample(g, T, p);
  };
  const Representation gpu = buildRepresentation(mesh, o, embreeDevice(), hooks, &gpuReport);
  EXPECT_EQ(gpu.grid_n, cpu.grid_n);
  ASSERT_EQ(gpuReport.trials.size(), cpuReport.trials.size());
  for (size_t i = 0; i < cpuReport.trials.size(); ++i) {
    EXPECT_NEAR(gpuReport.trials[i].overlap_ratio, cpuReport.trials[i].overlap_ratio, 0.01)
        << "N = " << cpuReport.trials[i].n;
    // The two samplers' maps differ on about 0.01% of the texels (results/sampler/): the p99
    // within a quarter, the disagreeing rays within a tenth of a point.
    EXPECT_NEAR(gpuReport.trials[i].error.p99, cpuReport.trials[i].error.p99,
                0.25 * cpuReport.trials[i].error.p99)
        << "N = " << cpuReport.trials[i].n;
    EXPECT_NEAR(gpuReport.trials[i].error.disagreement(), cpuReport.trials[i].error.disagreement(),
                1e-3)
        << "N = " << cpuReport.trials[i].n;
  }
  EXPECT_EQ(gpu.layer_count, cpu.layer_count);
  ASSERT_EQ(gpu.cells.size(), cpu.cells.size());
  uint64_t crossings = 0;
  for (const GreyCellRecord& c : gpu.cells) crossings += c.crossings;
  EXPECT_EQ(crossings, gpu.stats.crossings);
  // The GPU sampler has no two-sided rule: an open mesh is built solid by auto (and says why),
  // refused when two-sided is asked for.
  Mesh open = mesh;
  open.report.boundary_edges = 4;
  const Representation autoOpen = buildRepresentation(open, o, embreeDevice(), hooks);
  EXPECT_EQ(autoOpen.surface, SurfaceRule::Solid);
  EXPECT_NE(autoOpen.surface_reason.find("no two-sided rule"), std::string::npos)
      << autoOpen.surface_reason;
  o.surface = SurfaceRule::TwoSided;
  EXPECT_THROW(buildRepresentation(open, o, embreeDevice(), hooks), Error);
}

// Several draws (a small framebuffer budget) give the same maps as one.
TEST_F(GpuSamplerGLTest, BatchesDoNotChangeTheMaps) {
  const Mesh mesh = makeIcosphere(3, 1.0f);
  const ClassifiedGrid grid = classifyGrid(mesh, 4, ProjectionFit::Paper);
  GpuSampler one(context(), mesh);
  GpuSamplerOptions small;
  small.batch_bytes = 5 * 16 * 16 * 24;  // five 16 x 16 tiles per draw
  GpuSampler many(context(), mesh, small);
  const SampledMaps a = one.sample(grid, 16);
  size_t progressCalls = 0;
  const SampledMaps b = many.sample(grid, 16, [&](size_t, size_t) { ++progressCalls; });
  EXPECT_EQ(one.lastTiming().faces, grid.faces.size());
  EXPECT_GE(many.lastTiming().draws, grid.faces.size() / 5);
  EXPECT_EQ(progressCalls, (grid.faces.size() + 4) / 5);
  EXPECT_TRUE(a.distance == b.distance);
  EXPECT_TRUE(a.normal == b.normal);
  EXPECT_TRUE(a.color == b.color);
  EXPECT_EQ(a.crossings, b.crossings);
  EXPECT_EQ(a.hidden_crossings, b.hidden_crossings);
}

std::string cli() { return test::shellQuote(CUBERELIEF_CLI); }

TEST(GpuSamplerCliGLTest, BuildWritesALoadableModel) {
  test::TempDir dir;
  saveMesh(makeIcosphere(4, 1.0f), dir.file("sphere.off"));
  const std::string base =
      cli() + " build " + test::shellQuote(dir.file("sphere.off")) + " --grid 2 --tex 16 -o ";
  const test::CommandResult gpu = test::runCommand(
      base + test::shellQuote(dir.file("gpu.ccr")) + " --sampler gpu --gl-debug", dir);
  ASSERT_EQ(gpu.exit_code, 0) << gpu.out << gpu.err;
  EXPECT_NE(gpu.out.find("GL: "), std::string::npos) << gpu.out;
  EXPECT_NE(gpu.out.find("GPU sampler"), std::string::npos) << gpu.out;
  EXPECT_EQ(gpu.err.find("GL reported"), std::string::npos) << gpu.err;
  const test::CommandResult cpu =
      test::runCommand(base + test::shellQuote(dir.file("cpu.ccr")), dir);
  ASSERT_EQ(cpu.exit_code, 0) << cpu.out << cpu.err;
  const Representation g = loadRepresentation(dir.file("gpu.ccr"));
  const Representation c = loadRepresentation(dir.file("cpu.ccr"));
  EXPECT_EQ(g.grid_n, 2);
  EXPECT_EQ(g.layer_count, c.layer_count);
  EXPECT_EQ(g.source_hash, c.source_hash);
  // The first crossing of every line (the CPU's file may hold more crossings after them).
  const size_t firstLayers = size_t(g.layer_count) * g.texelsPerLayer();
  ASSERT_EQ(g.distance.size(), firstLayers);
  ASSERT_GE(c.distance.size(), firstLayers);
  size_t close = 0;
  for (size_t t = 0; t < firstLayers; ++t)
    close += (g.distance[t] == kDistanceEmpty) == (c.distance[t] == kDistanceEmpty) &&
                     std::abs(int(g.distance[t]) - int(c.distance[t])) <= 1
                 ? 1
                 : 0;
  EXPECT_GE(double(close) / double(firstLayers), kMinAgreement);
  EXPECT_EQ(g.options.max_layers, 1) << "the GPU sampler stores one crossing per line";
}

TEST(GpuSamplerCliGLTest, BadSamplerArgumentsAndNoGl) {
  test::TempDir dir;
  saveMesh(makeIcosphere(2, 1.0f), dir.file("sphere.off"));
  const std::string base = cli() + " build " + test::shellQuote(dir.file("sphere.off")) +
                           " --grid 1 --tex 8 -o " + test::shellQuote(dir.file("x.ccr")) + " ";
  for (const std::string bad : {"--sampler vulkan", "--sampler gpu --gl-device gpu0"}) {
    const test::CommandResult r = test::runCommand(base + bad, dir);
    EXPECT_EQ(r.exit_code, int(ExitCode::Usage)) << bad << ": " << r.out << r.err;
  }
  const test::CommandResult r = test::runCommand(
      "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent " + base + "--sampler gpu", dir);
  EXPECT_EQ(r.exit_code, int(ExitCode::NoGL)) << r.out << r.err;
  EXPECT_NE(r.err.find("--sampler cpu"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.ccr")));
}

// The survey behind results/sampler/README.md: each mesh at the grid --grid auto chooses with the
// CPU sampler (and the GPU's choice), T = 64, both samplers timed in this process.
TEST_F(GpuSamplerGLTest, Survey) {
  const char* list = std::getenv("CUBERELIEF_SAMPLER_SURVEY");
  if (list == nullptr || *list == '\0')
    GTEST_SKIP() << "set CUBERELIEF_SAMPLER_SURVEY=data/meshes/bunny00.off,... to run it";
  std::printf("GL_RENDERER: %s; GL_VERSION: %s\n", context().renderer().c_str(),
              context().version().c_str());
  std::stringstream ss(list);
  std::string path;
  while (std::getline(ss, path, ',')) {
    const Mesh mesh = loadMesh(std::string(CUBERELIEF_SOURCE_DIR) + "/" + path);
    BuildOptions o;
    BuildReport cpuReport, gpuReport;
    const Representation cpuRep = buildRepresentation(mesh, o, embreeDevice(), {}, &cpuReport);
    GpuSampler sampler(context(), mesh);
    BuildHooks hooks;
    hooks.sampler = [&](const ClassifiedGrid& g, int T, const ProgressCallback& p) {
      return sampler.sample(g, T, p);
    };
    const Representation gpuRep = buildRepresentation(mesh, o, embreeDevice(), hooks, &gpuReport);
    const Comparison c = compareOnGrid(context(), mesh, cpuRep.grid_n, o.texture_size);
    // Both samplers on the chosen grid, warm, best of three (the machine is shared).
    {
      const ClassifiedGrid grid = classifyGrid(mesh, cpuRep.grid_n, ProjectionFit::Paper);
      EmbreeScene scene(embreeDevice(), mesh);
      const LineTracer tracer(scene, grid.cells.grid);
      double bestCpu = 1e30, bestGpu = 1e30;
      GpuSamplerTiming best;
      best.wall_seconds = 1e30;
      for (int run = 0; run < 3; ++run) {
        const auto t0 = std::chrono::steady_clock::now();
        sampleSingleLayer(tracer, grid.faces, grid.cells.greyCount(), o.texture_size);
        bestCpu = std::min(
            bestCpu, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        sampler.sample(grid, o.texture_size);
        if (sampler.lastTiming().wall_seconds < best.wall_seconds) best = sampler.lastTiming();
        bestGpu = std::min(bestGpu, sampler.lastTiming().wall_seconds);
      }
      std::printf(
          "  warm best of 3 at N = %d: cpu %.3f s, gpu %.3f s (prepare %.3f, draw %.3f, "
          "read-back %.3f, decode %.3f; %llu draws, %llu triangles)\n",
          cpuRep.grid_n, bestCpu, bestGpu, best.prepare_seconds, best.draw_seconds,
          best.read_back_seconds, best.decode_seconds, static_cast<unsigned long long>(best.draws),
          static_cast<unsigned long long>(best.triangles));
    }
    std::printf(
        "%s: %zu faces; auto N cpu %d gpu %d; overlap at N: cpu %.2f%% gpu %.2f%%; sampling at N: "
        "cpu %.3f s, gpu %.3f s; build total cpu %.3f s, gpu %.3f s (+ set-up %.3f s)\n  %s\n",
        path.c_str(), mesh.faceCount(), cpuRep.grid_n, gpuRep.grid_n, 100.0 * c.cpu.overlapRatio(),
        100.0 * c.gpu.overlapRatio(), cpuReport.trials.back().sampling_seconds,
        gpuReport.trials.back().sampling_seconds, cpuReport.total_seconds, gpuReport.total_seconds,
        sampler.setupSeconds(), c.agreement.describe().c_str());
    std::fflush(stdout);
  }
}

}  // namespace
}  // namespace cr
