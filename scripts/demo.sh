#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The main job: installs, builds, fetches the data, then renders the default model with the
# Embree reference (primary, reflected and refracted rays) into out/bunny00/.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_packages "${BUILD_PACKAGES[@]}"
"$ROOT/scripts/fetch-data.sh"
configure_and_build
OUT="$ROOT/out/bunny00"
"$BUILD/bin/cuberelief" trace-ref "$ROOT/data/meshes/bunny00.off" -o "$OUT" --view 6 --size 512x512
echo "open $OUT/shaded.png"
