// SPDX-License-Identifier: MIT
// A libFuzzer binary for the target CUBERELIEF_FUZZ_TARGET names (tests/fuzz/CMakeLists.txt).
#include <cstdio>
#include <cstdlib>

#include "fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const cr::fuzz::FuzzTarget* target = [] {
    const cr::fuzz::FuzzTarget* t = cr::fuzz::findFuzzTarget(CUBERELIEF_FUZZ_TARGET);
    if (!t) {
      std::fprintf(stderr, "no fuzz target '%s'\n", CUBERELIEF_FUZZ_TARGET);
      std::abort();
    }
    return t;
  }();
  (void)cr::fuzz::runFuzzInput(*target, data, size);
  return 0;
}
