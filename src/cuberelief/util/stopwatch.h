// SPDX-License-Identifier: MIT
// Wall-clock seconds since a steady_clock time point, for the timings the tools report.
#pragma once
#include <chrono>

namespace cr {

inline double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace cr
