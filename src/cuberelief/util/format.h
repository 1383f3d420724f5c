// SPDX-License-Identifier: MIT
// Numbers as the tools print them, one convention everywhere.
#pragma once
#include <string>

namespace cr {

// Bytes in binary units: "512 B", "336 KiB", "1.5 GiB" (one decimal under 100 units, none for a
// whole number). A double, so that a corrupt header's count times a record size still prints.
std::string formatBytes(double bytes);
// A fraction as a percentage with two decimals: 0.00051 -> "0.05%".
std::string percent(double fraction);

}  // namespace cr
