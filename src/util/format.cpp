// SPDX-License-Identifier: MIT
#include <cuberelief/util/format.h>

#include <cmath>
#include <cstdio>

namespace cr {

std::string formatBytes(double bytes) {
  static const char* const units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  constexpr int kLast = int(sizeof units / sizeof units[0]) - 1;
  double v = bytes;
  int u = 0;
  while (v >= 1024.0 && u < kLast) {
    v /= 1024.0;
    ++u;
  }
  char buf[48];
  if (u == 0 || v >= 100.0 || v == std::floor(v))
    std::snprintf(buf, sizeof buf, "%.0f %s", v, units[u]);
  else
    std::snprintf(buf, sizeof buf, "%.1f %s", v, units[u]);
  return buf;
}

std::string percent(double fraction) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.2f%%", 100.0 * fraction);
  return buf;
}

}  // namespace cr
