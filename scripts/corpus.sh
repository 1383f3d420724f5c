#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The corpus: every mesh below built at the default options and compared with Embree
# (`compare`, views 0, 3, 6 and 11 at 256 x 256), one JSON per mesh and a README table in
# results/corpus/. Usage: scripts/corpus.sh [MESH...] (default: all 31). Needs a build (build/)
# and the meshes (scripts/fetch-data.sh); the models and compare folders go to out/corpus/.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
"$ROOT/scripts/fetch-data.sh"
[ -x "$BUILD/bin/cuberelief" ] || configure_and_build
exec python3 "$ROOT/scripts/corpus.py" --cuberelief "$BUILD/bin/cuberelief" \
  --meshes "$ROOT/data/meshes" --work "$ROOT/out/corpus" --out "$ROOT/results/corpus" "$@"
