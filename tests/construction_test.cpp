// SPDX-License-Identifier: MIT
// The build pipeline (construction.h): auto grid selection against fixed grids, refusal of grids
// and maps too large before anything is allocated, determinism, the representation's invariants,
// fitted projections (--cop centroid) keeping every point of a cell on its domain faces, the source
// file's name and hash, and the `build` command.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cuberelief/construction/construction.h>
#include <cuberelief/construction/embree_scene.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/checksum.h>
#include <cuberelief/util/error.h>

namespace cr {
namespace {

namespace fs = std::filesystem;

EmbreeDevice& device() {
  static EmbreeDevice d;
  return d;
}

BuildOptions smallOptions(int grid, int tex = 16) {
  BuildOptions o;
  o.grid = grid;
  o.texture_size = tex;
  return o;
}

// Runs `f`, expecting cr::Error(Usage) whose message contains `needle`, within `seconds` (a refusal
// made before allocating is immediate).
template <class F>
void expectUsageError(F f, const std::string& needle, double seconds = 2.0) {
  const auto t0 = std::chrono::steady_clock::now();
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Usage) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), seconds);
}

TEST(GridSelection, StopsAtTheFirstPowerOfTwoMeetingTheBudget) {
  // A torus: one cell cannot hold its hole (error at N = 1 is a tenth of the diagonal), finer
  // grids store its surface to a texel, so the error falls with N and auto doubles a few times.
  const Mesh mesh = makeTorus(1.0f, 0.3f, 64, 32);
  for (float budget : {0.01f, 0.002f}) {
    BuildOptions o = smallOptions(0, 32);
    o.error_p99 = budget;
    o.error_disagreement = budget;
    BuildReport report;
    const Representation rep = buildRepresentation(mesh, o, device(), {}, &report);
    ASSERT_GE(report.trials.size(), 2u) << "budget " << budget;
    for (size_t k = 0; k < report.trials.size(); ++k) {
      EXPECT_EQ(report.trials[k].n, 1 << k);
      EXPECT_EQ(report.trials[k].error.rays, kProbeRayCount);
      if (k + 1 < report.trials.size()) {
        EXPECT_GT(report.trials[k].error.score(budget, budget), 1.0) << "N " << report.trials[k].n;
      }
    }
    EXPECT_LE(report.trials.back().error.score(budget, budget), 1.0);
    EXPECT_EQ(rep.grid_n, report.trials.back().n);
    EXPECT_NE(report.stop_reason.find("meets the error budget"), std::string::npos)
        << report.stop_reason;
    // The file keeps the trials and the reason.
    ASSERT_EQ(rep.grid_trials.size(), report.trials.size());
    EXPECT_EQ(rep.grid_trials.back().error.p99, report.trials.back().error.p99);
    EXPECT_EQ(rep.grid_reason, report.stop_reason);
    // The trial before the chosen one, built on its own, measures the same error: over budget.
    const int previous = rep.grid_n / 2;
    BuildReport fixed;
    buildRepresentation(mesh, smallOptions(previous, 32), device(), {}, &fixed);
    EXPECT_EQ(fixed.trials.back().error.p99, report.trials[report.trials.size() - 2].error.p99);
    EXPECT_GT(fixed.trials.back().error.score(budget, budget), 1.0) << "N " << previous;
    RecordProperty("chosen_n_at_" + std::to_string(budget), std::to_string(rep.grid_n));
  }
}

TEST(GridSelection, StopsAtMaxGrid) {
  const Mesh mesh = makeTorus(1.0f, 0.3f, 64, 32);
  BuildOptions o = smallOptions(0);
  o.error_p99 = 1e-7f;  // below the maps' 16-bit quantum: never met
  o.error_disagreement = 1e-7f;
  o.max_grid = 6;  // not a power of two: the last N tried is 4
  BuildReport report;
  const Representation rep = buildRepresentation(mesh, o, device(), {}, &report);
  ASSERT_EQ(report.trials.size(), 3u);
  EXPECT_EQ(rep.grid_n, 4);
  EXPECT_NE(report.stop_reason.find("--max-grid"), std::string::npos) << report.stop_reason;
}

TEST(GridSelection, StopsBeforeMapsOverTheAutoLimit) {
  // An unreachable budget and a 1 MiB limit: at T = 32 a domain face is 10 KiB, so the doubling
  // stops at the last N whose faces fit, before sampling the next one.
  const Mesh mesh = makeTorus(1.0f, 0.3f, 64, 32);
  BuildOptions o = smallOptions(0, 32);
  o.error_p99 = 1e-7f;
  o.error_disagreement = 1e-7f;
  o.auto_max_map_bytes = uint64_t(1) << 20;
  BuildReport report;
  const Representation rep = buildRepresentation(mesh, o, device(), {}, &report);
  ASSERT_GE(report.trials.size(), 2u);
  EXPECT_LE(report.trials.back().map_bytes, o.auto_max_map_bytes);
  EXPECT_EQ(rep.grid_n, report.trials.back().n);
  EXPECT_NE(report.stop_reason.find("--max-map-mib 1"), std::string::npos) << report.stop_reason;
  // The next N, classified alone, is over the limit.
  const ClassifiedGrid next = classifyGrid(mesh, 2 * rep.grid_n, ProjectionFit::Paper);
  EXPECT_GT(estimateMapBytes(next.faces.size(), 32), o.auto_max_map_bytes);
}

// Removes the triangles whose centroid lies within `radius` of `at`: a hole in a closed mesh.
Mesh withHole(Mesh mesh, glm::vec3 at, float radius) {
  std::vector<glm::uvec3> kept;
  for (const glm::uvec3& t : mesh.triangles) {
    const glm::vec3 c = (mesh.positions[t.x] + mesh.positions[t.y] + mesh.positions[t.z]) / 3.0f;
    if (glm::length(c - at) > radius) kept.push_back(t);
  }
  mesh.triangles = std::move(kept);
  mesh.report.boundary_edges = countEdges(mesh).boundary;
  return mesh;
}

TEST(SurfaceRule, AutoKeepsASmallHoleSolidAndASheetTwoSided) {
  // A sphere with a hole of a few triangles is still a solid to every ray but the few through
  // the hole; half a sphere (a bowl) is a sheet, seen from inside through its opening.
  const Mesh sphere = makeIcosphere(4);
  const Mesh holed = withHole(sphere, glm::vec3(0.0f, 0.0f, 1.0f), 0.08f);
  const Mesh bowl = withHole(sphere, glm::vec3(0.0f, 0.0f, 1.0f), 1.0f);
  ASSERT_GT(holed.report.boundary_edges, 0);
  ASSERT_LT(holed.report.boundary_edges, 30);
  ASSERT_GT(bowl.report.boundary_edges, 60);
  BuildOptions o = smallOptions(4, 32);
  BuildReport a, b;
  const Representation solid = buildRepresentation(holed, o, device(), {}, &a);
  const Representation sheet = buildRepresentation(bowl, o, device(), {}, &b);
  EXPECT_EQ(solid.surface, SurfaceRule::Solid) << solid.surface_reason;
  EXPECT_EQ(sheet.surface, SurfaceRule::TwoSided) << sheet.surface_reason;
  for (const BuildReport* r : {&a, &b}) {
    EXPECT_EQ(r->chosen.rules_tried, 2);
    ASSERT_TRUE(r->chosen.has_other_rule);
  }
  // The holed sphere meets the budget solid (two-sided measures about the same there). The bowl
  // built solid is filled in where its inside is seen (p99 22% of the diagonal at N = 4, T = 32);
  // two-sided it is ten times closer (2.2%: the sheet's rim, results/open_meshes).
  EXPECT_LE(a.chosen.error.score(o.error_p99, o.error_disagreement), 1.0) << solid.surface_reason;
  EXPECT_GT(b.chosen.other_rule_error.p99, 5.0f * b.chosen.error.p99) << sheet.surface_reason;
  EXPECT_NE(solid.surface_reason.find("solid meets the budget"), std::string::npos)
      << solid.surface_reason;
  EXPECT_NE(sheet.surface_reason.find("two-sided measured better"), std::string::npos)
      << sheet.surface_reason;
  // Forced, the rule is the one asked for, one rule tried.
  o.surface = SurfaceRule::TwoSided;
  BuildReport c;
  EXPECT_EQ(buildRepresentation(holed, o, device(), {}, &c).surface, SurfaceRule::TwoSided);
  EXPECT_EQ(c.chosen.rules_tried, 1);
  // A closed mesh is built solid without trying the other rule.
  o.surface = SurfaceRule::Auto;
  BuildReport d;
  const Representation closed = buildRepresentation(sphere, o, device(), {}, &d);
  EXPECT_EQ(closed.surface, SurfaceRule::Solid);
  EXPECT_EQ(d.chosen.rules_tried, 1);
  EXPECT_EQ(closed.surface_reason, "closed mesh (no boundary edges)");
}

TEST(Refusal, BadOptions) {
  const Mesh mesh = makeIcosphere(1);
  expectUsageError([&] { buildRepresentation(mesh, smallOptions(1, 4), device()); }, "--tex 4");
  expectUsageError([&] { buildRepresentation(mesh, smallOptions(1, 2048), device()); },
                   "--tex 2048");
  expectUsageError([&] { buildRepresentation(mesh, smallOptions(-1), device()); }, "--grid -1");
  BuildOptions o = smallOptions(1);
  o.error_p99 = 1.5f;
  expectUsageError([&] { buildRepresentation(mesh, o, device()); }, "--error-budget");
  o = smallOptions(1);
  o.error_disagreement = 0.0f;
  expectUsageError([&] { buildRepresentation(mesh, o, device()); }, "--error-budget");
  o = smallOptions(1);
  o.auto_max_map_bytes = 0;
  expectUsageError([&] { buildRepresentation(mesh, o, device()); }, "--max-map-mib 0");
  o = smallOptions(1);
  o.cop = "median";
  expectUsageError([&] { buildRepresentation(mesh, o, device()); }, "--cop 'median'");
  o = smallOptions(0);
  o.max_grid = 0;
  expectUsageError([&] { buildRepresentation(mesh, o, device()); }, "--max-grid 0");
}

TEST(Refusal, GridTooLargeBeforeClassification) {
  // 1000^3 cells would be 10 GB of cell tables; refused at once, naming what it needs.
  const Mesh mesh = makeIcosphere(1);
  expectUsageError([&] { buildRepresentation(mesh, smallOptions(1000), device()); },
                   "1000^3 cells needs 9.3 GiB");
}

TEST(Refusal, MapsTooLargeBeforeSampling) {
  // A sphere at N = 48 has thousands of G cells; at T = 1024 each domain face is 10 MiB, so the
  // maps would be far above 4 GiB. The refusal comes after classification (which knows the G
  // cells) and before any map memory or tracing.
  const Mesh mesh = makeIcosphere(3);
  BuildOptions o = smallOptions(48, 1024);
  expectUsageError([&] { buildRepresentation(mesh, o, device()); }, "of maps (");
}

TEST(Construction, DeterministicAndConsistent) {
  const Mesh mesh = makeBumpySphere(4, 1.0f, 0.15f, 9.0f);
  const BuildOptions o = smallOptions(4, 16);
  const Representation a = buildRepresentation(mesh, o, device());
  const Representation b = buildRepresentation(mesh, o, device());
  EXPECT_EQ(a.distance, b.distance);
  EXPECT_EQ(a.normal, b.normal);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.color, b.color);
  EXPECT_EQ(a.uniform_color, b.uniform_color);
  ASSERT_EQ(a.cells.size(), b.cells.size());
  for (size_t g = 0; g < a.cells.size(); ++g) {
    EXPECT_EQ(a.cells[g].cell, b.cells[g].cell);
    EXPECT_EQ(a.cells[g].first_layer, b.cells[g].first_layer);
    EXPECT_EQ(a.cells[g].crossings, b.cells[g].crossings);
  }
  // The file format's own checker agrees with what construction produced, and the per-cell
  // counts add up to the model's.
  EXPECT_EQ(findRepresentationProblem(a), "");
  uint64_t crossings = 0, hidden = 0;
  for (const GreyCellRecord& c : a.cells) {
    crossings += c.crossings;
    hidden += c.hidden_crossings;
    EXPECT_LE(c.hidden_crossings, c.crossings);
  }
  EXPECT_EQ(crossings, a.stats.crossings);
  EXPECT_EQ(hidden, a.stats.hidden_crossings);
  EXPECT_EQ(a.stats.source_faces, mesh.faceCount());
  EXPECT_EQ(a.stats.source_vertices, mesh.positions.size());
  EXPECT_EQ(encodeRepresentation(a), encodeRepresentation(b));
}

TEST(Construction, IndependentOfThreadCount) {
  // Faces are sampled in parallel, each into its own layer, and counts are summed in layer order,
  // so one worker thread must give the same bytes as all of them.
  const Mesh mesh = makeTorus(1.0f, 0.35f, 64, 32);
  const BuildOptions o = smallOptions(4, 16);
  const Representation all = buildRepresentation(mesh, o, device());
  Representation one;
  tbb::task_arena(1).execute([&] { one = buildRepresentation(mesh, o, device()); });
  EXPECT_EQ(encodeRepresentation(all), encodeRepresentation(one));
}

TEST(Construction, CentroidProjectionsKeepEveryPointOnADomainFace) {
  // The dense-points property for fitted parameters on a real build: random points of every G
  // cell project onto one of that cell's domain faces and unproject back to themselves.
  const Mesh mesh = makeBumpySphere(4, 1.0f, 0.2f, 7.0f);
  BuildOptions o = smallOptions(4, 16);
  o.cop = "centroid";
  const Representation fitted = buildRepresentation(mesh, o, device());
  const Representation paper = buildRepresentation(mesh, smallOptions(4, 16), device());
  ASSERT_EQ(fitted.cells.size(), paper.cells.size());
  size_t moved = 0, movable = 0;
  for (size_t g = 0; g < fitted.cells.size(); ++g) {
    const glsl::CellProjection& p = fitted.cells[g].projection;
    const glm::bvec3 free = freeOriginCoordinates(fitted.cells[g].external_faces);
    movable += glm::any(free);
    for (int a = 0; a < 3; ++a) {
      // Only the coordinates the case leaves free may move: that is what keeps the guarantee.
      if (!free[a]) {
        EXPECT_EQ(p.origin[a], paper.cells[g].projection.origin[a]) << "G cell " << g;
      }
    }
    moved += p.origin != paper.cells[g].projection.origin;
    std::mt19937 rng{uint32_t(g)};
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int k = 0; k < 2000; ++k) {
      const glm::vec3 q(u(rng), u(rng), u(rng));
      const glsl::CellPoint cp = glsl::projectInCell(p, q);
      ASSERT_TRUE(glsl::isDomainFace(p, cp.face))
          << "G cell " << g << " point " << q.x << "," << q.y << "," << q.z;
      const glm::vec3 back = glsl::unprojectInCell(p, cp.face, cp.uv, cp.dist);
      ASSERT_LT(glm::length(back - q), 1e-4f) << "G cell " << g;
    }
  }
  // Where a coordinate is free the centroid almost never sits exactly on the paper's middle.
  EXPECT_GT(moved, movable / 2) << movable << " G cells have a free coordinate";
  RecordProperty("overlap_center", std::to_string(paper.stats.overlapRatio()));
  RecordProperty("overlap_centroid", std::to_string(fitted.stats.overlapRatio()));
}

TEST(Construction, RecordsSourceFileNameAndHash) {
  const fs::path dir =
      fs::temp_directory_path() / ("cr_construction_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "small sphere.ply").string();
  saveMesh(makeIcosphere(2), path);
  const Representation rep = buildRepresentationFromFile(path, smallOptions(2), device());
  EXPECT_EQ(rep.source_name, "small sphere.ply");
  EXPECT_EQ(rep.source_hash, fnv1a64File(path));
  EXPECT_NE(rep.source_hash, 0u);
  fs::remove_all(dir);
}

int runCli(const std::string& args, std::string* output) {
  const std::string cmd = std::string(CUBERELIEF_CLI) + " " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) output->append(buf, n);
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(BuildCommand, WritesAModelAndTheSummary) {
  const fs::path dir = fs::temp_directory_path() / ("cr_build_cmd_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string mesh = (dir / "torus.off").string(), model = (dir / "torus.ccr").string();
  saveMesh(makeTorus(1.0f, 0.3f, 48, 24), mesh);
  std::string out;
  ASSERT_EQ(runCli("build '" + mesh + "' -o '" + model + "' --tex 16", &out), 0) << out;
  for (const char* field :
       {"faces", "G cells", "domain", "overlap", "N = 1 ", "wrote", "of rays disagree",
        "meets the error budget", "surface solid: closed mesh"})
    EXPECT_NE(out.find(field), std::string::npos) << "missing '" << field << "' in\n" << out;
  const Representation rep = loadRepresentation(model);
  EXPECT_EQ(rep.source_name, "torus.off");
  EXPECT_EQ(rep.texture_size, 16);
  EXPECT_EQ(rep.options.grid, 0);
  EXPECT_FLOAT_EQ(rep.options.error_p99, kDefaultErrorP99);
  EXPECT_FLOAT_EQ(rep.source_bounds.hi.x, 1.3f);

  // The budget as percentages or fractions, one figure for both; bad ones refused.
  out.clear();
  ASSERT_EQ(
      runCli("build '" + mesh + "' -o '" + model + "' --tex 16 --error-budget 0.5%,0.002", &out), 0)
      << out;
  const Representation loose = loadRepresentation(model);
  EXPECT_FLOAT_EQ(loose.options.error_p99, 0.005f);
  EXPECT_FLOAT_EQ(loose.options.error_disagreement, 0.002f);
  EXPECT_LE(loose.grid_n, rep.grid_n);
  for (const char* bad : {"0", "2", "abc", "0.1%,x", "-1%"}) {
    out.clear();
    EXPECT_EQ(runCli("build '" + mesh + "' -o '" + model + "' --error-budget '" + bad + "'", &out),
              2)
        << bad << out;
    EXPECT_NE(out.find("--error-budget"), std::string::npos) << out;
  }

  out.clear();
  EXPECT_EQ(runCli("build '" + mesh + "' -o '" + model + "' --grid 1000", &out), 2) << out;
  EXPECT_NE(out.find("needs"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(runCli("build '" + mesh + "' -o '" + model + "' --tex 5000", &out), 2) << out;
  out.clear();
  EXPECT_EQ(runCli("build '" + (dir / "missing.off").string() + "' -o '" + model + "'", &out), 3)
      << out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cr
