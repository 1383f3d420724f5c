#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The GPU bundle's run on this machine's own GL device (a GPU where there is one), in one command,
# for a Debian 12 machine with a package registry: installs what it needs, builds, fetches the
# meshes, makes gpu-bundle.tar.xz (scripts/gpu-bundle.sh), unpacks it into an empty folder, runs
# its run.sh there (the very run a bare GPU machine makes: README "On a GPU") into OUTDIR, and
# writes OUTDIR/README.md by scripts/bench_report.py, each row beside results/bench/bench.json
# (llvmpipe on this project's 2-core machine). A bare machine, which has no registry, takes the
# archive made elsewhere instead. Usage: scripts/gpu-bench.sh [--short] [OUTDIR] (default
# results/gpu). Exit: run.sh's (0 when every step passed), or bench_report.py's when that fails.
#
# CUBERELIEF_GL_DEVICE picks the EGL device (auto, surfaceless or an index: cuberelief_gl_probe
# --list); auto takes the first hardware device before llvmpipe.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
short=()
if [ "${1:-}" = --short ]; then short=(--short); shift; fi
OUT="${1:-$ROOT/results/gpu}"
install_packages "${BUILD_PACKAGES[@]}" "${BUNDLE_PACKAGES[@]}"
"$ROOT/scripts/fetch-data.sh"
configure_and_build
CUBERELIEF_BUILD_DIR="$BUILD" "$ROOT/scripts/gpu-bundle.sh"

dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
tar -xJf "$ROOT/gpu-bundle.tar.xz" -C "$dir"
rc=0
"$dir/run.sh" "${short[@]}" "$OUT" || rc=$?
[ -s "$OUT/bench.json" ] || { echo "gpu-bench.sh: $OUT/bench.json: not written (run.log there)" >&2; exit 1; }
extra=()
for f in compare.json:--compare gl_tests.json:--gl-tests summary.json:--summary; do
  [ -s "$OUT/${f%%:*}" ] && extra+=("${f#*:}" "$OUT/${f%%:*}")
done
/usr/bin/python3 "$ROOT/scripts/bench_report.py" "$OUT/bench.json" -o "$OUT" \
  --baseline "$ROOT/results/bench/bench.json" "${extra[@]}"
echo "gpu-bench.sh: wrote $OUT (run.sh exit $rc)"
exit "$rc"
