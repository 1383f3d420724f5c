// SPDX-License-Identifier: MIT
// Adding one call's timing into a running total, for the GPU backends' timing records
// (ReliefGpuTiming in relief_gpu.h, GpuSamplerTiming in gpu_sampler.h). Private to gpu/.
#pragma once

namespace cr {

// total.*m += one.*m for each listed member: the seconds and counts that add up across calls.
// Members left out (which path ran, say) keep the total's value.
template <class T, class... Members>
void addMembers(T& total, const T& one, Members T::*... members) {
  ((total.*members += one.*members), ...);
}

}  // namespace cr
