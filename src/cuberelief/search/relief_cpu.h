// SPDX-License-Identifier: MIT
// The relief search on the CPU, from the same code as the GPU (shaders/relief_trace.glsl): the
// oracle the GPU backend is tested against, and a backend in its own right.
#pragma once
#include <cstdint>
#include <vector>

#include <cuberelief/render/ray.h>
#include <cuberelief/representation/representation.h>
#include <cuberelief/search/search_options.h>
#include <cuberelief/search/skip_grid.h>

namespace cr {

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
