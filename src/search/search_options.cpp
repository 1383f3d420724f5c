// SPDX-License-Identifier: MIT
#include <cuberelief/search/search_options.h>

#include <algorithm>
#include <string>

#include <cuberelief/util/error.h>

namespace cr {

const char* reliefSearchName(ReliefSearch s) { return s == ReliefSearch::Skip ? "skip" : "linear"; }

float reliefRefinementInterval(const ReliefSearchOptions& options, float cellSize, int mapSize) {
  if (options.search == ReliefSearch::Linear)
    return cellSize / float(options.linear_steps) / float(1 << options.binary_steps);
  return std::max(2.0f * glsl::kReliefRefineTexels, glsl::kReliefNewtonTexels) * cellSize /
         float(mapSize);
}

void checkSearchOptions(const ReliefSearchOptions& o) {
  if (o.linear_steps < 1 || o.linear_steps > kMaxLinearSteps)
    throw Error(ExitCode::Usage, "Linear steps must be in 1.." + std::to_string(kMaxLinearSteps) +
                                     ", not " + std::to_string(o.linear_steps) + ".");
  if (o.subcells < 1 || o.subcells > kMaxSubcells)
    throw Error(ExitCode::Usage, "Sub-cells per G cell side must be in 1.." +
                                     std::to_string(kMaxSubcells) + ", not " +
                                     std::to_string(o.subcells) + ".");
  if (o.binary_steps < 0 || o.binary_steps > kMaxBinarySteps)
    throw Error(ExitCode::Usage, "Binary steps must be in 0.." + std::to_string(kMaxBinarySteps) +
                                     ", not " + std::to_string(o.binary_steps) + ".");
}

}  // namespace cr
