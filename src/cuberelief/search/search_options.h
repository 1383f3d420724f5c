// SPDX-License-Identifier: MIT
// The relief search's settings (paper section 3.5.2), shared by every relief backend (the CPU
// search, the compute and the fragment shaders, the Embree user geometry), and their checks.
#pragma once

#include <cuberelief/search/skip_grid.h>

namespace cr {

// Which search: the one that skips empty space (shaders/relief_skip.glsl, the default) or the
// linear search it replaced (shaders/relief_trace.glsl's traceRelief), kept to measure against.
enum class ReliefSearch { Skip, Linear };
const char* reliefSearchName(ReliefSearch s);  // "skip", "linear"

// Search settings shared by every relief backend (CPU oracle, compute shader, fragment shader).
struct ReliefSearchOptions {
  ReliefSearch search = ReliefSearch::Skip;
  // Samples per cell length in G cells: 4 lose thin parts, 8 nearly keep them, 16 more (99.96%
  // hit agreement against 99.99% at 32, at half the lookups: src/DESIGN.md, "The search").
  int linear_steps = 16;
  // Linear search only: bisections of the crossing's interval: 8 halve a 1/16-cell step to 1/4096
  // of a cell, below the 1/65534-of-a-line distance quantum times the T = 64 texel footprint's
  // slope error. (The skip search refines to kReliefRefineTexels, skip_constants.glsl.)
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

// The settings a backend accepts: 256 linear steps per cell is 16 times the default, far past
// where more stop paying; 24 bisections take a 1/256-cell step below float resolution at any grid
// size.
inline constexpr int kMaxLinearSteps = 256;
inline constexpr int kMaxBinarySteps = 24;
// The skip search's refinement steps at most (skip_constants.glsl).
inline constexpr int kSkipMaxRefinements = glsl::kReliefMaxRefinements;

// Throws cr::Error(ExitCode::Usage) naming the first setting outside its range.
void checkSearchOptions(const ReliefSearchOptions& options);

}  // namespace cr
