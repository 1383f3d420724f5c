#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The main job: installs, builds, fetches the data, then the full comparison on bunny00: builds the
# representation, renders it with the relief raycaster (GL; llvmpipe without a GPU) and with the
# Embree reference from the 14 standard views at 512x512, compares them ray by ray and writes the
# accuracy report into out/bunny00/.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_packages "${BUILD_PACKAGES[@]}"
"$ROOT/scripts/fetch-data.sh"
configure_and_build
OUT="$ROOT/out/bunny00"
mkdir -p "$ROOT/out"
"$BUILD/bin/cuberelief" build "$ROOT/data/meshes/bunny00.off" -o "$ROOT/out/bunny00.ccr"
"$BUILD/bin/cuberelief" compare "$ROOT/data/meshes/bunny00.off" --model "$ROOT/out/bunny00.ccr" \
  -o "$OUT" --views all --size 512x512
echo "accuracy report: $OUT/index.html"
