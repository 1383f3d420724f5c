// SPDX-License-Identifier: MIT
// The relief search on the CPU, from the same code as the GPU (shaders/relief_trace.glsl): the
// oracle the GPU backend is tested against, and a backend in its own right.
#pragma once
#include <cstdint>
#include <vector>

#include "ray.h"
#include "representation.h"

namespace cr {

// Search settings shared by every relief backend (CPU oracle, compute shader, fragment shader).
struct ReliefSearchOptions {
  // Samples per cell length in G cells. FINDINGS.md section 6: 4 loses thin parts, 8 nearly
  // keeps them, 16 more (99.96% against 99.99% at 32, at half the lookups).
  int linear_steps = 16;
  // Bisections of the crossing's interval: 8 halve a 1/16-cell step to 1/4096 of a cell, below
  // the 1/65534-of-a-line distance quantum times the T = 64 texel footprint's slope error.
  int binary_steps = 8;
};

// Per cell of the N^3 grid: its G index, or -1 (W) / -2 (B), as relief_trace.glsl's
// reliefCellEntry returns it. The GPU uploads the same table.
std::vector<int32_t> buildCellEntryTable(const Representation& rep);

class ReliefCpuBackend final : public RayBackend {
 public:
  explicit ReliefCpuBackend(const Representation& rep, ReliefSearchOptions options = {});
  std::string name() const override { return "relief-cpu"; }
  void trace(std::span<const Ray> rays, std::span<Hit> hits, const BatchHints& hints) override;
  const ReliefSearchOptions& options() const { return options_; }

 private:
  const Representation& rep_;
  ReliefSearchOptions options_;
  std::vector<int32_t> entries_;
};

}  // namespace cr
