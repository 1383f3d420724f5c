#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs what the tests need, checks the tree's layout and format (scripts/check_tree.sh), builds
# with warnings as errors, fetches the data, runs ctest (the
# accuracy regression gate on the default models among its tests: AccuracyGateGL), checks the GPU
# bundle, then the tests that need no GL again under the sanitizers and each fuzz target for a few
# seconds.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_packages "${LINT_PACKAGES[@]}"
"$ROOT/scripts/check_tree.sh"
install_packages "${BUILD_PACKAGES[@]}"
"$ROOT/scripts/fetch-data.sh"
configure_and_build -DCUBERELIEF_WERROR=ON
cd "$BUILD"
ctest --output-on-failure --no-tests=error -j"$(nproc)" --timeout 900

# The GPU bundle (README "On a GPU"): made from this build, unpacked into an empty folder, every
# library of its ELF files resolved by ldd inside it but for an allow-list, and its run.sh --short
# run there on llvmpipe with the bundle's libraries alone (scripts/gpu-bundle-check.sh).
install_packages "${BUNDLE_PACKAGES[@]}"
bundle_start=$SECONDS
CUBERELIEF_BUILD_DIR="$PWD" "$ROOT/scripts/gpu-bundle.sh"  # $PWD: the build, where ctest ran
"$ROOT/scripts/gpu-bundle-check.sh"
echo "GPU bundle made and checked in $((SECONDS - bundle_start)) s"

# The sanitizer pass (README "Robustness"): clang with AddressSanitizer, UndefinedBehaviorSanitizer
# and libFuzzer's coverage, in build-fuzz/: the tests that need no GL under the sanitizers, then
# each fuzz target for a few seconds on its corpus. (The GL tests pass under the sanitizers too,
# `ctest` in build-fuzz, but take minutes more on llvmpipe.)
install_packages "${FUZZ_PACKAGES[@]}"
SAN_BUILD="${CUBERELIEF_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
cmake -S "$ROOT" -B "$SAN_BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCUBERELIEF_FUZZ=ON -DCUBERELIEF_BUILD_BENCH=OFF >/dev/null
cmake --build "$SAN_BUILD" -j"$(nproc)" --target cuberelief_tests cuberelief_fuzz_replay
# The relief geometry's agreement with the CPU backend runs on bunny00 alone here: the other four
# default models take the same code paths and would add minutes under the sanitizers.
(cd "$SAN_BUILD" && ctest --output-on-failure --no-tests=error -j"$(nproc)" --timeout 900 \
  -E 'GL|gl_tests|^report_|AccuracyGate|ReliefGeometryAgrees.*(armadillo|refined_elephant|knot1|fandisk)')
"$ROOT/scripts/fuzz.sh" "${CUBERELIEF_CI_FUZZ_SECONDS:-10}"
