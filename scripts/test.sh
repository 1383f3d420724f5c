#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs what the tests need, builds with warnings as errors, fetches the data, runs ctest (the
# accuracy regression gate on the default models among its tests: AccuracyGateGL).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_packages "${BUILD_PACKAGES[@]}"
"$ROOT/scripts/fetch-data.sh"
configure_and_build -DCUBERELIEF_WERROR=ON
cd "$BUILD"
ctest --output-on-failure -j"$(nproc)" --timeout 900
