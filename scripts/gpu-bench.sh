#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The bench on whatever EGL device this machine has (a GPU where there is one), in one command:
# installs what it needs, builds, fetches the meshes, says which GL device the relief backend gets,
# then runs the relief and Embree rows of cuberelief_bench (bunny00 and bunny00_sub2 at 512 x 512,
# 1024 x 1024 and 1920 x 1080, both searches at 512, ns per sample per projection kind) and writes
# results/gpu/: bench.json (Google Benchmark's JSON, with the GL renderer in its context),
# probe.txt (cuberelief_gl_probe), nvidia-smi.txt where there is one, and README.md (the tables,
# by scripts/bench_report.py). Usage: scripts/gpu-bench.sh [OUTDIR] (default results/gpu).
#
# CUBERELIEF_GL_DEVICE picks the EGL device (auto, surfaceless or an index: cuberelief_gl_probe
# --list); auto takes the first hardware device before llvmpipe.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
OUT="${1:-$ROOT/results/gpu}"
install_packages "${BUILD_PACKAGES[@]}"
"$ROOT/scripts/fetch-data.sh"
configure_and_build
mkdir -p "$OUT"

{
  date -u +"%Y-%m-%dT%H:%M:%SZ"
  uname -a
  "$BUILD/bin/cuberelief_gl_probe" --list || true
  "$BUILD/bin/cuberelief_gl_probe" || true
} > "$OUT/probe.txt" 2>&1
cat "$OUT/probe.txt"
if command -v nvidia-smi > /dev/null; then nvidia-smi > "$OUT/nvidia-smi.txt" 2>&1 || true; fi

# The relief rows (every path and search) and Embree's on the same batches; sample/ for the cost of
# one sample; memory/ for the bytes on the device.
FILTER='^(relief|embree)/bunny00(_sub2)?/[a-z]+/[^/]+/(512|1024|1920x1080)/|^sample/|^memory/bunny00(_sub2)?(/|$)'
cat /proc/loadavg > "$OUT/loadavg.txt"
"$BUILD/bin/cuberelief_bench" --benchmark_filter="$FILTER" --benchmark_format=json \
  --benchmark_out="$OUT/bench.json" --benchmark_out_format=json | tail -n 40
cat /proc/loadavg >> "$OUT/loadavg.txt"
/usr/bin/python3 "$ROOT/scripts/bench_report.py" "$OUT/bench.json" -o "$OUT"
echo "wrote $OUT (bench.json, README.md, probe.txt)"
