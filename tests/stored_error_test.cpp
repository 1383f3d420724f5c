// SPDX-License-Identifier: MIT
// The stored-error measure (src/cuberelief/eval/stored_error.h; paper 3.3.2, 3.4) on the sphere
// model (tests/sphere_model.h): exact to the distance quantum at the texel centers, classes that
// partition the samples, first-order growth between the centers as the texels grow, large error
// against another mesh; and `cuberelief errors` end to end.
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cuberelief/eval/stored_error.h>
#include <cuberelief/mesh/procedural.h>
#include <cuberelief/representation/ccr_format.h>
#include <cuberelief/util/error.h>
#include "sphere_model.h"
#include "test_util.h"

namespace cr {
namespace {

constexpr int kGrid = 4;
constexpr int kSubdivisions = 4;  // 5120 triangles: facets a few texels wide at T = 16

StoredErrorOptions samplesPerSide(int k) {
  StoredErrorOptions o;
  o.samples_per_texel_side = k;
  return o;
}

TEST(StoredError, TexelCentersAreExactToTheDistanceQuantum) {
  const test::MeshModel m = test::buildSphereModel(kGrid, 16, kSubdivisions);
  const StoredErrorReport r = measureStoredError(m.rep, m.mesh, samplesPerSide(1));
  // The centers are the lines construction traced: every stored crossing is there, and nothing
  // else (the face's layers hold all of a sphere's crossings).
  EXPECT_GT(r.all.samples, 10000u);
  EXPECT_EQ(r.all.missing, 0u);
  EXPECT_EQ(r.beyond_layers, 0u);
  // A code is d / L rounded to 1 / kDistanceMaxCode, L at most the cell's diagonal: half a
  // quantum off at most, times |cos| <= 1. One whole quantum allows for the float rounding of
  // Embree's hit distance and of the bilinear weights, which are 1e-7 off 0 or 1 at a center.
  const float quantum = std::sqrt(3.0f) * m.rep.cell_size / float(kDistanceMaxCode) / r.diagonal;
  EXPECT_LE(r.all.err.max, quantum) << "quantum " << quantum;
  EXPECT_EQ(r.all.bad, 0u);
}

TEST(StoredError, EveryPropertyPartitionsTheSamples) {
  const test::MeshModel m = test::buildSphereModel(kGrid, 16, kSubdivisions);
  const StoredErrorReport r = measureStoredError(m.rep, m.mesh, samplesPerSide(3));
  EXPECT_EQ(r.by.size(), 9u);
  EXPECT_EQ(r.lines, r.faces * 16u * 16u * 9u);
  for (const auto& [property, classes] : r.by) {
    SCOPED_TRACE(property);
    uint64_t samples = 0, missing = 0, bad = 0, histogram = 0;
    for (const auto& [name, c] : classes) {
      samples += c.samples;
      missing += c.missing;
      bad += c.bad;
      histogram += c.err.total;
      EXPECT_LE(c.err.quantile(0.5), c.err.quantile(0.99));
      EXPECT_LE(c.err.quantile(0.99), c.err.max);
    }
    EXPECT_EQ(samples, r.all.samples);
    EXPECT_EQ(missing, r.all.missing);
    EXPECT_EQ(bad, r.all.bad);
    EXPECT_EQ(histogram, r.all.samples);
  }
  // 16 x 16 texels per face in tiles of 8: four per face.
  EXPECT_EQ(r.tile_texels, 8);
  EXPECT_EQ(r.tiles, r.faces * 4u);
  EXPECT_LE(r.tiles_bad_continuous, r.tiles_bad);
  // One smooth sheet per cell: no texel patch spans two sheets or a crease.
  EXPECT_EQ(r.by.at("jump").count("jump"), 0u);
  EXPECT_EQ(r.by.at("crease").count("crease"), 0u);
  EXPECT_EQ(r.tiles_discontinuous, 0u);
  const nlohmann::json j = storedErrorJson(r);
  EXPECT_EQ(j["all"]["samples"].get<uint64_t>(), r.all.samples);
  double shares = 0.0;
  for (const auto& [name, c] : j["by"]["rank"].items()) shares += c["share_samples"].get<double>();
  EXPECT_NEAR(shares, 1.0, 1e-9);
}

TEST(StoredError, CoarserTexelsRaiseTheError) {
  const StoredErrorOptions o = samplesPerSide(2);
  const test::MeshModel fine = test::buildSphereModel(kGrid, 32, kSubdivisions);
  const test::MeshModel coarse = test::buildSphereModel(kGrid, 16, kSubdivisions);
  const StoredErrorReport f = measureStoredError(fine.rep, fine.mesh, o);
  const StoredErrorReport c = measureStoredError(coarse.rep, coarse.mesh, o);
  // Halving T doubles the error of a first-order reconstruction, quadruples that of a second-
  // order one; 1.5 leaves room for the histogram's 6% bins and for the quantum's floor.
  EXPECT_GT(c.all.err.quantile(0.99), 1.5f * f.all.err.quantile(0.99))
      << "T = 16: " << c.all.err.quantile(0.99) << ", T = 32: " << f.all.err.quantile(0.99);
  EXPECT_GT(c.all.err.quantile(0.5), f.all.err.quantile(0.5));
}

TEST(StoredError, AnotherMeshMeasuresAsLargeError) {
  const test::MeshModel m = test::buildSphereModel(kGrid, 16, kSubdivisions);
  // The same sphere 5% larger: its surface is 0.05 from the stored one, about 1.4% of its
  // diagonal (3.6) along the normal, 28 times the budget; only lines within 2 degrees of
  // tangent (|cos| < 1/28) could stay under it.
  const Mesh larger = makeIcosphere(kSubdivisions, 1.05f * test::kSphereRadius);
  const StoredErrorReport r = measureStoredError(m.rep, larger, samplesPerSide(2));
  ASSERT_GT(r.all.samples, 0u);
  EXPECT_GT(double(r.all.bad), 0.95 * double(r.all.samples));
  EXPECT_GT(r.all.err.quantile(0.5), 0.005f);
}

TEST(StoredError, RefusesBadInput) {
  const test::MeshModel m = test::buildSphereModel(2, 8, 2);
  EXPECT_THROW(measureStoredError(m.rep, m.mesh, samplesPerSide(0)), Error);
  EXPECT_THROW(measureStoredError(m.rep, m.mesh, samplesPerSide(65)), Error);
  EXPECT_THROW(measureStoredError(m.rep, Mesh{}, samplesPerSide(1)), Error);
}

TEST(StoredError, HistogramQuantiles) {
  ErrorHistogram h;
  EXPECT_EQ(h.quantile(0.5), 0.0f);
  for (int i = 1; i <= 100; ++i) h.add(float(i) * 1e-4f);
  // Bins are 10^(1/40) = 1.059 wide: a quantile is its bin's upper edge, within 6% above.
  EXPECT_GE(h.quantile(0.5), 50e-4f);
  EXPECT_LE(h.quantile(0.5), 50e-4f * 1.06f);
  EXPECT_GE(h.quantile(0.99), 99e-4f);
  EXPECT_LE(h.quantile(0.99), 100e-4f);  // never past the max
  EXPECT_EQ(h.max, 100e-4f);
  h.add(0.0f);
  EXPECT_EQ(h.total, 101u);
}

using test::runCommand;
using test::shellQuote;
using test::TempDir;

TEST(StoredErrorCli, MeasuresAndRefusesAnotherMesh) {
  TempDir dir;
  const std::string cli = shellQuote(CUBERELIEF_CLI);
  const std::string mesh = dir.file("sphere.off"), other = dir.file("other.off"),
                    model = dir.file("sphere.ccr"), json = dir.file("errors.json");
  saveMesh(makeIcosphere(3, 1.0f), mesh);
  saveMesh(makeIcosphere(3, 1.1f), other);
  test::CommandResult r = runCommand(
      cli + " build " + shellQuote(mesh) + " -o " + shellQuote(model) + " --grid 2 --tex 16", dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  r = runCommand(
      cli + " errors " + shellQuote(model) + " " + shellQuote(mesh) + " --json " + shellQuote(json),
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("border_texels"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(test::readFile(json));
  EXPECT_GT(j["all"]["samples"].get<uint64_t>(), 0u);
  EXPECT_TRUE(j["by"].contains("crease"));
  // Another mesh than the model's source: refused (exit 3, bad input), naming the model.
  r = runCommand(cli + " errors " + shellQuote(model) + " " + shellQuote(other), dir);
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.err.find("sphere.ccr"), std::string::npos) << r.err;
  r = runCommand(cli + " errors " + shellQuote(dir.file("none.ccr")) + " " + shellQuote(mesh), dir);
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.err.find("none.ccr"), std::string::npos) << r.err;
  r = runCommand(cli + " errors --help", dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--samples"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace cr
