// SPDX-License-Identifier: MIT
// The relief search on the CPU, from the same code as the GPU (shaders/relief_trace.glsl): the
// oracle the GPU backend is tested against, and a backend in its own right.
#pragma once
#include <cstdint>
#include <vector>

#include <cuberelief/render/ray.h>
#include <cuberelief/representation/representation.h>
#include <cuberelief/search/skip_grid.h>

namespace cr {

// Which search: the one that skips empty space (shaders/relief_skip.glsl, the default) or the
// linear search it replaced (shaders/relief_trace.glsl's traceRelief), kept to measure against.
enum class ReliefSearch { Skip, Linear };
const char* reliefSearchName(ReliefSearch s);  // "skip", "linear"

// Search settings shared by every relief backend (CPU oracle, compute shader, fragment shader).
struct ReliefSearchOptions {
  ReliefSearch search = ReliefSearch::Skip;
  // Samples per cell length in G cells. FINDINGS.md section 6: 4 loses thin parts, 8 nearly
  // keeps them, 16 more (99.96% against 99.99% at 32, at half the lookups).
  int linear_steps = 16;
  // Linear search only: bisections of the crossing's interval: 8 halve a 1/16-cell step to 1/4096
  // of a cell, below the 1/65534-of-a-line distance quantum times the T = 64 texel footprint's
  // slope error. (The skip search refines by regula falsi to kReliefRefineTexels.)
  int binary_steps = 8;
  // Skip search only: B, sub-cells per G cell side of its tables (skip_grid.h).
  int subcells = kDefaultSubcells;
};

// How far along the ray from the crossing it brackets a search places its hit, at most: the linear
// search's final bisection interval (a linear step / 2^binary_steps), the skip search's settled
// bracket (twice kReliefRefineTexels texels, where the secant or Newton's step places the
// crossing inside it) or its Newton settle (a sample within kReliefNewtonTexels texels of the
// crossing, by Newton's step). World units, for a grid of `cellSize` cells with `mapSize` texel
// maps.
float reliefRefinementInterval(const ReliefSearchOptions& options, float cellSize, int mapSize);

// Per cell of the N^3 grid: its G index, or -1 (W) / -2 (B), as relief_trace.glsl's
// reliefCellEntry returns it. The GPU uploads the same table.
std::vector<int32_t> buildCellEntryTable(const Representation& rep);

// Builds the skip tables of `rep` (skip_grid.h) for the skip search; the linear one needs none.
class ReliefCpuBackend final : public RayBackend {
 public:
  explicit ReliefCpuBackend(const Representation& rep, ReliefSearchOptions options = {});
  std::string name() const override { return "relief-cpu"; }
  void trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints& hints) override;
  const ReliefSearchOptions& options() const { return options_; }
  const SkipGrid& skipGrid() const { return skip_; }

 private:
  const Representation& rep_;
  ReliefSearchOptions options_;
  std::vector<int32_t> entries_;
  SkipGrid skip_;
};

}  // namespace cr
