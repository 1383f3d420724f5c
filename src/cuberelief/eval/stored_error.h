// SPDX-License-Identifier: MIT
// Where the stored surface's error comes from (paper sections 3.3.2 and 3.4: the maps sampled
// along the texel lines): every domain face's texel lines are traced again through the mesh at
// points between the texel centers (the maps are exact at the centers, up to the distance quantum;
// between them the search reads the bilinear patch), and the stored distance of each crossing rank
// there is compared with the mesh's. Each sample is put in a class per property that may explain
// its error: the cell's base case and projection kind (paper 3.2), the line's angle to the surface,
// its distance to the face's border, whether the lookup is bilinear or the nearest-texel fallback
// (a sheet's edge), a crease between the texels' normals, the slope of the four texels' stored
// distances and whether it is a jump between sheets (far steeper than the mesh there), and the
// crossing's rank. The surface
// error is the distance along the line times the cosine between line and surface normal (the
// distance to the surface, to first order), a fraction of the mesh's bounding-box diagonal.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include <cuberelief/mesh/mesh.h>
#include <cuberelief/representation/representation.h>

namespace cr {

struct StoredErrorOptions {
  // K: K x K sample points per texel, at uv = (i + (a + 0.5) / K) / T; K = 1 reads the centers.
  int samples_per_texel_side = 2;
  float bad_fraction = kDefaultErrorP99;  // a sample is "bad" past this surface error (diagonal)
  float crease_degrees = 30.0f;
  // The side of the square tiles of texels a face is cut into for the tile counts (the unit a
  // variable-resolution map would give its own T), clamped to 1..T.
  int tile_texels = 8;  // "crease": two of the four texels' stored normals differ more
  // Called from worker threads after each face with the faces done so far.
  std::function<void(size_t done, size_t total)> progress;
};

// The surface errors of a set of samples, binned by their logarithm (kBinsPerDecade bins per
// decade from 10^kMinExponent to 1 of the diagonal, below and above in the first and last bin):
// quantiles to within 6% without keeping every sample (a model at N = 32 has 10^8 of them).
struct ErrorHistogram {
  static constexpr int kBinsPerDecade = 40;
  static constexpr int kMinExponent = -10;
  static constexpr int kBins = -kMinExponent * kBinsPerDecade + 2;
  std::array<uint64_t, kBins> counts{};
  uint64_t total = 0;
  float max = 0.0f;

  void add(float error);
  void merge(const ErrorHistogram& other);
  // The q-quantile's bin's upper edge (at most max), 0 without samples.
  float quantile(double q) const;
};

// The samples of one class of one property.
struct StoredErrorClass {
  uint64_t samples = 0;  // crossings both the mesh and the maps have at the sample's rank
  uint64_t missing = 0;  // crossings the mesh has and the maps do not (or the other way)
  uint64_t bad = 0;      // samples past StoredErrorOptions::bad_fraction
  ErrorHistogram err;    // surface error of each sample (fraction of the diagonal)

  void merge(const StoredErrorClass& other);
};

struct StoredErrorReport {
  int grid_n = 0;
  int map_size = 0;
  int samples_per_texel_side = 0;
  float diagonal = 0.0f;
  float bad_fraction = 0.0f;
  uint64_t faces = 0;
  uint64_t lines = 0;  // texel lines traced: faces * (T * K)^2
  // Every sample, as in each property's classes (which sum to these).
  StoredErrorClass all;
  // Mesh crossings past the face's stored layers (the overlap kept out by --max-layers, src/
  // DESIGN.md 3.1): not compared, not in `missing`.
  uint64_t beyond_layers = 0;
  // Tiles of tile_texels^2 texels of every face: those holding a bad sample, those holding a
  // sample of a jump or a crease (a discontinuity), and the bad ones without one.
  int tile_texels = 0;
  uint64_t tiles = 0, tiles_bad = 0, tiles_discontinuous = 0, tiles_bad_continuous = 0;
  double seconds = 0.0;
  // property -> class -> samples, e.g. "case" -> "5", "border_texels" -> "0"; every property's
  // classes partition the samples (a class without samples or missing crossings is left out).
  std::map<std::string, std::map<std::string, StoredErrorClass>> by;
};

// Measures `rep` against `mesh`, the mesh it was built from (checked by neither: a model of
// another mesh measures as large error). Runs on all cores (TBB, one face per task, as sampling
// does). Throws cr::Error(BadInput) on K outside 1..64 or an empty mesh.
StoredErrorReport measureStoredError(const Representation& rep, const Mesh& mesh,
                                     const StoredErrorOptions& options = {});

// The report as JSON: per property and class, samples, missing, bad, the class's share of all
// samples and of all bad samples, and the surface error's p50, p90, p99, max.
nlohmann::json storedErrorJson(const StoredErrorReport& report);

}  // namespace cr
