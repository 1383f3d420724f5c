// SPDX-License-Identifier: MIT
// `cuberelief info` and `cuberelief export-maps` through the real binary, on a synthetic .ccr:
// the JSON keys and values scripts rely on, the exit code on a corrupt file, and the exported
// atlases as OpenImageIO reads them back (through the module, src/cuberelief/util/image_io.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <cuberelief/cells/cases.h>
#include <cuberelief/cells/cells.h>
#include <cuberelief/cells/projection.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/representation/codecs.h>
#include <cuberelief/util/error.h>
#include <cuberelief/util/image_io.h>
#include "synthetic_representation.h"

namespace cr {
namespace {

namespace fs = std::filesystem;

// The export and this test evaluate the same float expression for the world distance; the
// tolerance covers only different contraction (FMA) choices between the two binaries, a few
// ulps of distances under one cell.
constexpr float kDistanceTol = 1e-5f;

struct CliResult {
  int exit_code = -1;
  std::string output;
};

// Runs the cuberelief binary, after `env` assignments where given; stderr joins stdout only when
// asked, so JSON stays parseable.
CliResult runCli(const std::string& args, bool with_stderr = false, const std::string& env = "") {
  const std::string command = (env.empty() ? "" : "env " + env + " ") +
                              std::string(CUBERELIEF_CLI) + " " + args +
                              (with_stderr ? " 2>&1" : " 2>/dev/null");
  CliResult r;
  std::FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

class CliOnCcr : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("cuberelief-cli-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    rep_ = testing::makeSyntheticRepresentation(3, 5, 6, 17);
    model_ = dir_ / "model.ccr";
    saveRepresentation(rep_, model_.string());
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_, model_;
  Representation rep_;
};

TEST_F(CliOnCcr, InfoJsonHasTheTable1Keys) {
  const CliResult r = runCli("info " + quoted(model_) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j.at("grid_n"), rep_.grid_n);
  EXPECT_EQ(j.at("texture_size"), rep_.texture_size);
  EXPECT_EQ(j.at("g_cells"), rep_.cells.size());
  EXPECT_EQ(j.at("b_cells"), rep_.black_cells.size());
  EXPECT_EQ(j.at("w_cells").get<size_t>() + rep_.cells.size() + rep_.black_cells.size(),
            size_t(rep_.grid_n * rep_.grid_n * rep_.grid_n));
  EXPECT_EQ(j.at("domain_faces"), rep_.layer_count);
  // The model's bytes, counted here from the representation's arrays: every map code (16-bit
  // distances and normals, 32-bit status words and colors), the lookup
  // tables (a word per grid cell, 48 bytes per G-cell record, a word per domain face), the skip
  // tables at the default B = 24 (a word per grid cell, a byte per sub-cell), the mesh's float32
  // positions and uint32 indices.
  const nlohmann::json& bytes = j.at("bytes");
  const uint64_t n3 = uint64_t(rep_.grid_n) * rep_.grid_n * rep_.grid_n;
  const uint64_t maps = (rep_.distance.size() + rep_.normal.size()) * 2 +
                        (rep_.status.size() + rep_.color.size()) * 4;
  const uint64_t tables = n3 * 4 + rep_.cells.size() * 48 + uint64_t(rep_.layer_count) * 4;
  const uint64_t skip = n3 * 4 + rep_.cells.size() * 24 * 24 * 24;
  const uint64_t mesh = (rep_.stats.source_vertices + rep_.stats.source_faces) * 12;
  EXPECT_EQ(bytes.at("file"), fs::file_size(model_));
  EXPECT_EQ(bytes.at("maps"), maps);
  EXPECT_EQ(bytes.at("tables"), tables);
  EXPECT_EQ(bytes.at("skip"), skip);
  EXPECT_EQ(bytes.at("total"), maps + tables + skip);
  EXPECT_EQ(bytes.at("mesh"), mesh);
  EXPECT_DOUBLE_EQ(bytes.at("total_over_mesh").get<double>(), double(maps + tables + skip) / mesh);
  EXPECT_EQ(j.at("vertices"), rep_.stats.source_vertices);
  EXPECT_EQ(j.at("distance_bytes"), rep_.distanceBytes());
  EXPECT_EQ(j.at("faces"), rep_.stats.source_faces);
  EXPECT_DOUBLE_EQ(j.at("overlap_ratio").get<double>(), rep_.stats.overlapRatio());
  const glm::vec3 hi = rep_.grid_lo + rep_.cell_size * float(rep_.grid_n);
  for (int k = 0; k < 3; ++k) {
    EXPECT_FLOAT_EQ(j.at("bbox_min").at(size_t(k)).get<float>(), rep_.grid_lo[k]);
    EXPECT_FLOAT_EQ(j.at("bbox_max").at(size_t(k)).get<float>(), hi[k]);
  }
  std::map<std::string, uint64_t> expected;
  for (int c = 0; c < kBaseCaseCount; ++c) expected[baseCaseName(BaseCase(c))] = 0;
  for (const GreyCellRecord& c : rep_.cells) ++expected[baseCaseName(BaseCase(c.base_case))];
  EXPECT_EQ(j.at("cases").get<decltype(expected)>(), expected);
  EXPECT_EQ(j.at("source").at("name"), rep_.source_name);
  EXPECT_EQ(j.at("options").at("cop"), rep_.options.cop);
  EXPECT_EQ(j.at("options").at("surface"), "solid");
  EXPECT_FALSE(j.contains("cells")) << "the cell table is only there with --cells";
}

TEST_F(CliOnCcr, InfoCellsListsEveryGCell) {
  const CliResult r = runCli("info " + quoted(model_) + " --json --cells");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  const nlohmann::json& cells = j.at("cells");
  ASSERT_EQ(cells.size(), rep_.cells.size());
  Grid grid;
  grid.n = rep_.grid_n;
  for (size_t g = 0; g < rep_.cells.size(); ++g) {
    const GreyCellRecord& c = rep_.cells[g];
    SCOPED_TRACE("G cell #" + std::to_string(g));
    const glm::ivec3 ijk = grid.coords(c.cell);
    EXPECT_EQ(cells[g].at("ijk"), nlohmann::json::array({ijk.x, ijk.y, ijk.z}));
    EXPECT_EQ(cells[g].at("case"), baseCaseName(BaseCase(c.base_case)));
    const nlohmann::json& ext = cells[g].at("external_faces");
    ASSERT_EQ(ext.size(), 6u);
    for (int f = 0; f < 6; ++f)
      EXPECT_EQ(ext[size_t(f)].get<bool>(), ((c.external_faces >> f) & 1) != 0) << f;
    EXPECT_EQ(cells[g].at("crossings"), c.crossings);
    EXPECT_EQ(cells[g].at("hidden_crossings"), c.hidden_crossings);
    EXPECT_DOUBLE_EQ(cells[g].at("overlap_ratio").get<double>(), c.overlapRatio());
  }
}

TEST_F(CliOnCcr, InfoTextShowsTheTable) {
  const CliResult r = runCli("info " + quoted(model_) + " --cells");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("# domain"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("16.5K"), std::string::npos) << "faces as the paper writes them:\n"
                                                       << r.output;
  EXPECT_NE(r.output.find(rep_.source_name), std::string::npos) << r.output;
}

TEST_F(CliOnCcr, InfoOnACorruptFileExitsWithBadInput) {
  const fs::path bad = dir_ / "bad.ccr";
  {
    std::ofstream out(bad, std::ios::binary);
    out << "not a representation";
  }
  const CliResult r = runCli("info " + quoted(bad) + " --json", true);
  EXPECT_EQ(r.exit_code, int(ExitCode::BadInput)) << r.output;
  EXPECT_NE(r.output.find("bad.ccr"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("magic"), std::string::npos) << r.output;
}

struct ImageRead {
  int width = 0, height = 0, channels = 0;
  std::vector<std::string> names;
  std::vector<float> pixels;
};

ImageRead readImageFile(const fs::path& p) {
  ImageRead r;
  try {
    FloatImage image = readImage(p.string());
    r.width = image.width;
    r.height = image.height;
    r.channels = int(image.channels.size());
    r.names = image.channels;
    r.pixels = std::move(image.pixels);
  } catch (const Error& e) {
    ADD_FAILURE() << e.what();
  }
  return r;
}

TEST_F(CliOnCcr, ExportMapsWritesAtlasesThatOpen) {
  const fs::path out = dir_ / "maps";
  const CliResult r = runCli("export-maps " + quoted(model_) + " -o " + quoted(out), true);
  ASSERT_EQ(r.exit_code, 0) << r.output;

  // 17 G cells of this synthetic model hold L layers; the atlas is ceil(sqrt(L)) tiles wide.
  const int T = rep_.texture_size;
  const int columns = int(std::ceil(std::sqrt(double(rep_.layer_count))));
  const int rows = int((rep_.layer_count + uint32_t(columns) - 1) / uint32_t(columns));
  for (const char* name :
       {"distance.exr", "normal.exr", "distance.png", "normal.png", "color.png"}) {
    SCOPED_TRACE(name);
    const ImageRead img = readImageFile(out / name);
    EXPECT_EQ(img.width, columns * T);
    EXPECT_EQ(img.height, rows * T);
  }
  size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(out)) ++files;
  EXPECT_EQ(files, 6u) << "five images and maps.json, no temporary files";

  const nlohmann::json index = nlohmann::json::parse(std::ifstream(out / "maps.json"));
  ASSERT_EQ(index.at("tiles").size(), rep_.layer_count);
  EXPECT_EQ(index.at("columns"), columns);

  // Texel values: every texel of every layer against the representation.
  const ImageRead d = readImageFile(out / "distance.exr");
  ASSERT_EQ(d.channels, 3);
  // OpenEXR keeps channels sorted by name, so they are looked up by name, not by position.
  auto channel = [&](const char* name) {
    const auto it = std::find(d.names.begin(), d.names.end(), name);
    EXPECT_NE(it, d.names.end()) << "distance.exr lacks channel " << name;
    return size_t(it - d.names.begin());
  };
  const size_t kd = channel("distance"), kn = channel("normalized"), ka = channel("A");
  ASSERT_TRUE(kd < 3 && kn < 3 && ka < 3);
  const ImageRead c = readImageFile(out / "color.png");
  ASSERT_EQ(c.channels, 4);
  size_t empty = 0, full = 0;
  for (const GreyCellRecord& cell : rep_.cells) {
    uint32_t layer = cell.first_layer;
    for (int f = 0; f < 6; ++f) {
      if (!glsl::isDomainFace(cell.projection, f)) continue;
      const nlohmann::json& tile = index.at("tiles").at(layer);
      ASSERT_EQ(tile.at("cell"), cell.cell);
      ASSERT_EQ(tile.at("face"), f);
      const int x0 = tile.at("x"), y0 = tile.at("y");
      for (int j = 0; j < T; ++j)
        for (int i = 0; i < T; ++i) {
          const size_t t = (size_t(layer) * size_t(T) + size_t(j)) * size_t(T) + size_t(i);
          const size_t px = size_t(y0 + j) * size_t(d.width) + size_t(x0 + i);
          const float* v = &d.pixels[px * 3];
          const float alpha = c.pixels[px * 4 + 3];
          if (rep_.distance[t] == kDistanceEmpty) {
            ++empty;
            EXPECT_TRUE(std::isnan(v[kd]) && std::isnan(v[kn]))
                << "layer " << layer << " texel " << i << "," << j;
            EXPECT_EQ(v[ka], 0.0f);
            EXPECT_EQ(alpha, 0.0f);
            continue;
          }
          ++full;
          const float line =
              glsl::projectionLine(cell.projection, f, glsl::texelCenterUV(glm::ivec2(i, j), T))
                  .length;
          EXPECT_FLOAT_EQ(v[kn], float(rep_.distance[t]) / float(kDistanceMaxCode));
          EXPECT_NEAR(v[kd], decodeDistance(rep_.distance[t], line) * rep_.cell_size, kDistanceTol);
          EXPECT_EQ(v[ka], 1.0f);
          EXPECT_EQ(alpha, 1.0f);
          const uint32_t red = rep_.colorCode(t) & 0xffu;
          EXPECT_NEAR(c.pixels[px * 4], float(red) / 255.0f, 1e-6f);
        }
      ++layer;
    }
  }
  EXPECT_GT(empty, 0u);
  EXPECT_GT(full, 0u);
}

TEST_F(CliOnCcr, ExportMapsOfAMissingModelFails) {
  const CliResult r =
      runCli("export-maps " + quoted(dir_ / "missing.ccr") + " -o " + quoted(dir_ / "x"), true);
  EXPECT_EQ(r.exit_code, int(ExitCode::BadInput)) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "x")) << "nothing is written for a model that does not load";
}

// Images go through a module loaded at run time (src/cuberelief/util/image_io.h); where it cannot
// be loaded, the command says where it looked and stops before it writes anything.
TEST_F(CliOnCcr, ExportMapsWithoutTheImageModuleFailsBeforeWriting) {
  const fs::path module = dir_ / "no-such-module.so";
  const fs::path out = dir_ / "maps";
  const CliResult r = runCli("export-maps " + quoted(model_) + " -o " + quoted(out), true,
                             "CUBERELIEF_OIIO_MODULE=" + quoted(module));
  EXPECT_EQ(r.exit_code, int(ExitCode::Failure)) << r.output;
  EXPECT_NE(r.output.find(module.string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no such file"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out)) << "nothing is written where images cannot be";
}

// A file that is not the module (here the model itself) is refused with dlopen's reason.
TEST_F(CliOnCcr, ExportMapsRefusesAFileThatIsNotTheModule) {
  const CliResult r = runCli("export-maps " + quoted(model_) + " -o " + quoted(dir_ / "maps"), true,
                             "CUBERELIEF_OIIO_MODULE=" + quoted(model_));
  EXPECT_EQ(r.exit_code, int(ExitCode::Failure)) << r.output;
  EXPECT_NE(r.output.find(model_.string() + " ("), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "maps"));
}

}  // namespace
}  // namespace cr
