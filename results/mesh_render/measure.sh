#!/bin/bash
# SPDX-License-Identifier: MIT
# Re-measures results/mesh_render/ (README.md there): `render --mode mesh` per level of detail
# against the ray-cast render on the five default models, and `compare --mode mesh` per level on
# bunny00 at 256x256 (views 0, 6, 13). Run from the repository root:
#   bash results/mesh_render/measure.sh [path/to/cuberelief] [scratch folder]
set -euo pipefail
BIN=${1:-build/bin/cuberelief}
SCRATCH=${2:-/tmp/cuberelief_mesh_render}
HERE=results/mesh_render
mkdir -p "$SCRATCH"
for m in bunny00 armadillo refined_elephant knot1 fandisk; do
  [ -f "$SCRATCH/$m.ccr" ] || "$BIN" build "data/meshes/$m.off" -o "$SCRATCH/$m.ccr" > /dev/null
  for mode in raycast 0 1 2 3; do
    args=(--mode mesh --lod "$mode")
    [ "$mode" = raycast ] && args=()
    # Twice: the table keeps the faster run (other work on the machine only slows a run down).
    for run in 1 2; do
      "$BIN" render "$SCRATCH/$m.ccr" -o "$SCRATCH/render_${m}_${mode}_$run" \
        --mesh "data/meshes/$m.off" --view 6 --size 512x512 "${args[@]}" > /dev/null
    done
  done
done
for mode in raycast 0 1 2 3; do
  args=(--mode mesh --lod "$mode")
  [ "$mode" = raycast ] && args=()
  "$BIN" compare data/meshes/bunny00.off --model "$SCRATCH/bunny00.ccr" -o "$SCRATCH/compare_$mode" \
    --views 0,6,13 --size 256x256 --no-html "${args[@]}" > /dev/null
  mkdir -p "$HERE/bunny00_$mode"
  cp "$SCRATCH/compare_$mode/report.json" "$HERE/bunny00_$mode/report.json"
done
/usr/bin/python3 "$HERE/summarize.py" "$SCRATCH" "$HERE"
