// SPDX-License-Identifier: MIT
// Construction of the representation (paper section 3.3): mesh -> N^3 cells (W/G/B) -> base cases
// and projections -> domain faces -> sampled distance, normal and color maps -> Representation,
// with the grid size fixed or chosen as in section 3.3.3 (start at N = 1, double while the overlap
// ratio is above a threshold).
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <cuberelief/cells/cases.h>
#include <cuberelief/cells/cells.h>
#include <cuberelief/construction/probe_error.h>
#include <cuberelief/construction/sampling.h>
#include <cuberelief/mesh/mesh.h>
#include <cuberelief/representation/representation.h>

namespace cr {

class EmbreeDevice;
class EmbreeScene;

// Map sizes T the command line accepts. 8 keeps the 4 x 4 packet tiles whole and is the coarsest
// map still worth a texture fetch; 1024 already makes one domain face 10 MiB.
inline constexpr int kMinTextureSize = 8;
inline constexpr int kMaxTextureSize = 1024;

// Refusal limits, checked before the memory is allocated. The maps: 4 GiB is far past any
// sensible model (the paper's largest has 384 KB of distances; bunny00 at N = 16 has 99 MiB of
// maps) and keeps every map's texel index, layer * T^2 + texel, within the 32-bit integers the
// shaders index with. The cell tables: classification
// holds about kCellTableBytesPerCell bytes per cell of the N^3 grid (class, G index, triangle
// count, flood-fill mark), before anything is known about the G cells; 2 GiB allows N = 812.
inline constexpr uint64_t kMaxMapBytes = uint64_t(4) << 30;
inline constexpr uint64_t kMaxCellTableBytes = uint64_t(2) << 30;
inline constexpr uint64_t kCellTableBytesPerCell = 10;
// Bytes per texel the sampler fills (SampledMaps: 2 distance, 4 normal, 4 color and status): what
// the construction holds per texel of a single-layer face, and a bound of what the model stores
// (representation.h: the status is a bit, and colors only where the mesh has them).
inline constexpr uint64_t kMapBytesPerTexel = 10;

// --grid auto (src/DESIGN.md 3.7): the smallest power of two N whose stored surface meets the error
// budget on the probe rays (probe_error.h: 2^17 random lines through the bounding sphere, traced
// through the mesh by Embree and through the maps by the CPU relief search). The budget's defaults
// (kDefaultErrorP99, kDefaultErrorDisagreement: p99 0.05% of the diagonal, 0.05% of the rays hit by
// one surface only) are the aims for `compare`, whose hit agreement is over the pixels of
// views that frame the same sphere; the probe p99 follows compare's (fandisk at N = 4: 0.300%
// on probes, 0.316% on views 0, 3, 6, 11). Measured on the default T = 64, K = 3 (p99 and
// disagreement per N; the N chosen in brackets):
//
//   N                  4               8               16              32
//   bunny00         0.227% 0.105%   0.063% 0.023%   0.029% 0.008% [16]
//   armadillo       1.688% 0.296%   0.165% 0.102%   0.049% 0.041% [16]
//   refined_elephant 0.579% 0.159%  0.139% 0.043%   0.043% 0.014% [16]
//   knot1           0.213% 0.123%   0.133% 0.059%   0.025% 0.025% [16]
//   fandisk         0.300% 0.423%   0.095% 0.195%   0.029% 0.101%   0.009% 0.053% [32, over]
//   bull            1.036% 0.399%   0.258% 0.175%   0.054% 0.072%   0.018% 0.034% [32]
//
// The overlap ratio of the paper's rule (section 3.3.3; the former default stopped at 7%) is still
// measured and reported, but it does not predict the error: fandisk's is 1.7% at N = 4, where 0.42%
// of the rays disagree. The p99 falls about 3x per doubling (the maps' texels shrink), the
// disagreement about 2x (it is mostly silhouettes and sharp edges, a band about a texel wide), so
// a mesh with long creases needs the finest grid. Past the budget's reach every N is tried up to
// --max-grid (default 32: N = 64 takes GiB of maps, 1.9 GB resident for fandisk, and a minute) or
// --max-map-mib, and the N with the lowest MeasuredError::score is kept.
//
// kDefaultMaxLayers (representation.h), the default of BuildOptions::max_layers (K), from a sweep
// of K on the five real meshes at their auto grid, T = 64, views 0, 3, 6, 11 at 128x128 (primary
// position error p99 as a fraction of the diagonal; map bytes against the single-layer maps of the
// same faces):
//
//   K                     1                2                3                4                6
//   bunny00       1.77%  1.00x   0.061% 1.08x   0.055% 1.13x   0.055% 1.15x   0.055% 1.16x
//   armadillo     5.67%  1.00x   0.414% 1.23x   0.209% 1.42x   0.160% 1.53x   0.166% 1.63x
//   refined_el.   0.451% 1.00x   0.042% 1.07x   0.042% 1.09x   0.042% 1.10x   0.042% 1.10x
//   knot1         0.553% 1.00x   0.135% 1.18x   0.136% 1.26x   0.135% 1.30x   0.135% 1.31x
//   fandisk       0.823% 1.00x   0.329% 1.10x   0.316% 1.13x   0.316% 1.14x   0.316% 1.14x
//
// The second crossing does most of the work everywhere; the third still halves armadillo's error
// (its fingers and ears cross a line four times); the fourth buys armadillo 0.05 points for bytes
// past 1.5x the single-layer maps. 3 is the largest K within 1.5x on all five.

uint64_t estimateMapBytes(uint64_t domainFaces, int textureSize);
uint64_t estimateCellTableBytes(int gridSize);

// Throws cr::Error(Usage) for options outside their ranges: texture size outside
// [kMinTextureSize, kMaxTextureSize], grid or max grid outside [1, kMaxGridSize] (grid 0 = auto),
// a threshold outside [0, 1], a cop other than "center" or "centroid".
void checkBuildOptions(const BuildOptions& options);
ProjectionFit projectionFitFromName(const std::string& cop);

// One grid size tried: what the file keeps (representation.h), and its timings.
struct GridTrial : GridTrialRecord {
  double cells_seconds = 0.0;     // classification and projections
  double sampling_seconds = 0.0;  // tracing and encoding the maps
  double probe_seconds = 0.0;     // the probe rays through the maps (measureError)
};

// What a build did beyond the Representation it returns.
struct BuildReport {
  std::vector<GridTrial> trials;  // in the order tried; the last one is the representation's
  std::string stop_reason;        // why auto selection stopped where it did
  GridTrial chosen;               // the trial whose representation was returned
  double scene_seconds = 0.0;     // Embree BVH of the mesh (once, shared by all trials)
  double probe_seconds = 0.0;     // the probe rays traced through the mesh (once)
  double total_seconds = 0.0;     // wall time of the whole build
};

struct ClassifiedGrid;

// A sampler of the maps of a classified grid at map size T, in place of the Embree line tracer
// (sampleSingleLayer): the GPU's rasterizer (gpu/cuberelief/gpu/gpu_sampler.h) is one. It must
// return what sampleSingleLayer returns for grid.faces (maps, per-cell counts of crossings and
// hidden ones, from which the overlap ratio of --grid auto comes), and call the progress callback
// as it goes.
using MapSampler = std::function<SampledMaps(const ClassifiedGrid& grid, int mapSize,
                                             const ProgressCallback& progress)>;

// Hooks for progress display and the sampler; all optional. onSampling is called from worker
// threads (from the sampler's own thread with `sampler`).
struct BuildHooks {
  std::function<void(int n)> onGridStart;
  ProgressCallback onSampling;
  std::function<void(const GridTrial&)> onGridDone;
  TraceCall call = kDefaultTraceCall;
  // When set, samples the maps instead of Embree, and no Embree scene is built.
  MapSampler sampler;
};

// The whole pipeline. Builds the mesh's Embree scene on `device` (unless hooks.sampler replaces the
// Embree sampler, which has no two-sided rule: an options.surface that resolves to TwoSided is then
// refused), then one grid (options.grid > 0) or the auto selection. The Representation's
// source_name and source_hash are left empty: they describe a file, which the caller knows (see
// buildRepresentationFromFile). Throws cr::Error (Usage) for bad options and for a grid or texture
// size whose memory would exceed kMaxMapBytes or kMaxCellTableBytes, before allocating it (in auto
// mode the selection then stops at the previous N and says so in BuildReport::stop_reason, unless
// there is none).
Representation buildRepresentation(const Mesh& mesh, const BuildOptions& options,
                                   EmbreeDevice& device, const BuildHooks& hooks = {},
                                   BuildReport* report = nullptr);

// Records the source file's name (without folder) and FNV-1a 64 hash of its bytes in `rep`.
// Throws cr::Error(BadInput) naming the file when it cannot be read.
void recordSourceFile(Representation& rep, const std::string& meshPath);
// The same with the hash already computed (a caller may hash the file while it builds).
void recordSourceFile(Representation& rep, const std::string& meshPath, uint64_t hash);

// The same from a mesh file: loads it, builds, and records the file (recordSourceFile).
Representation buildRepresentationFromFile(const std::string& meshPath, const BuildOptions& options,
                                           EmbreeDevice& device, const BuildHooks& hooks = {},
                                           BuildReport* report = nullptr);

// The pieces, for tests and benchmarks.
// Classification and projections for grid size n, after the cell-table check.
struct ClassifiedGrid {
  CellComplex cells;
  std::vector<glsl::CellProjection> projections;  // per G cell
  std::vector<DomainFace> faces;                  // in layer order
};
ClassifiedGrid classifyGrid(const Mesh& mesh, int n, ProjectionFit fit);
// Throws cr::Error(Usage) naming `what` when the grid's maps at texture size T exceed kMaxMapBytes.
void checkMapMemory(const ClassifiedGrid& grid, int textureSize, const std::string& what);
// The representation of a classified grid from its sampled maps (moved in).
Representation assembleRepresentation(const ClassifiedGrid& grid, SampledMaps&& maps,
                                      int textureSize);

}  // namespace cr
