#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# run.sh of the GPU bundle (scripts/gpu-bundle.sh copies this file into it): runs the bundle's
# binaries on this machine's GL device with the bundle's libraries alone (LD_LIBRARY_PATH), no
# install, no network, every step under `timeout` within one budget (default 480 s), and writes
# at most 7 files into OUTDIR:
#   run.log       every step's command, output, exit code and seconds
#   summary.json  the same as data: mode, machine, steps, the GL tests left out and why
#   probe.txt     cuberelief_gl_probe --list, then the probe (the GL device the runs get)
#   nvidia-smi.txt  where nvidia-smi is present
#   gl_tests.json cuberelief_gl_tests' results (gtest --gtest_output=json)
#   bench.json    cuberelief_bench --benchmark_format=json: the relief and Embree rows of
#                 bunny00 and bunny00_sub2 at 512, 1024 and 1920x1080, both searches at 512,
#                 sample/ and memory/ (scripts/bench_report.py makes the tables of it)
#   compare.json  report.json of `cuberelief compare` on bunny00 at its defaults (14 views at
#                 512 x 512, the relief on the GL device against Embree; images in a temporary
#                 folder, removed)
# --short (or CUBERELIEF_BUNDLE_SHORT=1): the probe, the image module's loading, one GL test, one
# bench row and a compare of one 64 x 64 view (EXR and PNG written through the bundle's
# OpenImageIO), default budget 300 s; what CI runs (scripts/test.sh).
# Usage: run.sh [--short] OUTDIR. Exit 0 when every step passed, 1 when one failed or ran out of
# time (all steps still run), 2 on a bad command line, 3 when this machine cannot run the bundle.
# CUBERELIEF_BUNDLE_SECONDS sets the budget (each step's limit scales with it);
# CUBERELIEF_GL_DEVICE picks the EGL device as for every binary (default: hardware first).
set -uo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ME="run.sh"
short="${CUBERELIEF_BUNDLE_SHORT:-0}"
OUT=""
for a in "$@"; do
  case "$a" in
    --short) short=1 ;;
    -h | --help) awk 'NR > 2 && /^#/ { sub(/^# ?/, ""); print; next } NR > 2 { exit }' "${BASH_SOURCE[0]}"; exit 0 ;;
    -*) echo "$ME: unknown option $a (usage: run.sh [--short] OUTDIR)" >&2; exit 2 ;;
    *) [ -z "$OUT" ] || { echo "$ME: one OUTDIR only (usage: run.sh [--short] OUTDIR)" >&2; exit 2; }
       OUT="$a" ;;
  esac
done
[ -n "$OUT" ] || { echo "$ME: no OUTDIR (usage: run.sh [--short] OUTDIR)" >&2; exit 2; }
mkdir -p "$OUT" || { echo "$ME: $OUT: cannot create the output folder" >&2; exit 3; }
OUT="$(cd "$OUT" && pwd)"
LOG="$OUT/run.log"
: > "$LOG" || { echo "$ME: $LOG: cannot write" >&2; exit 3; }
if [ "$short" = 1 ]; then mode=short; default_budget=300; else mode=full; default_budget=480; fi
BUDGET="${CUBERELIEF_BUNDLE_SECONDS:-$default_budget}"
case "$BUDGET" in '' | *[!0-9]*) echo "$ME: CUBERELIEF_BUNDLE_SECONDS=$BUDGET is not a number of seconds" >&2; exit 2 ;; esac
START=$SECONDS
log() { echo "$*" | tee -a "$LOG"; }
fatal() { log "$ME: $*"; exit 3; }

for f in BUNDLE.txt bin/cuberelief bin/cuberelief_bench bin/cuberelief_gl_probe \
  bin/cuberelief_gl_tests lib/cuberelief/libcuberelief_oiio.so data/meshes/bunny00.off \
  data/generated/bunny00_sub2.ply; do
  [ -e "$HERE/$f" ] || fatal "$HERE/$f: missing from the bundle (scripts/gpu-bundle.sh makes it)"
done
[ "$(uname -m)" = x86_64 ] || fatal "this machine is $(uname -m); the bundle's binaries are x86-64"
need_glibc="$(sed -n 's/^glibc_needed=//p' "$HERE/BUNDLE.txt")"
have_glibc="$(getconf GNU_LIBC_VERSION 2> /dev/null | sed 's/^glibc //')"
if [ -n "$need_glibc" ] && [ -n "$have_glibc" ] &&
  [ "$(printf '%s\n%s\n' "$need_glibc" "$have_glibc" | sort -V | head -n 1)" != "$need_glibc" ]; then
  fatal "this machine's glibc is $have_glibc; the bundle needs $need_glibc or later (BUNDLE.txt)"
fi

# The bundle's libraries alone, the image module named, the bench's data in the bundle.
export LD_LIBRARY_PATH="$HERE/lib"
export CUBERELIEF_OIIO_MODULE="$HERE/lib/cuberelief/libcuberelief_oiio.so"
export CUBERELIEF_DATA="$HERE/data"
# The GL vendor: the bundle's glvnd libEGL reads the vendor files of /etc/glvnd/egl_vendor.d and
# /usr/share/glvnd/egl_vendor.d; a machine whose NVIDIA driver is mounted elsewhere (the device
# machines' /usr/local/nvidia) has its file there, which is then named, beside the standard ones.
if [ -z "${__EGL_VENDOR_LIBRARY_FILENAMES:-}${__EGL_VENDOR_LIBRARY_DIRS:-}" ]; then
  standard="$(ls /etc/glvnd/egl_vendor.d/*.json /usr/share/glvnd/egl_vendor.d/*.json 2> /dev/null | tr '\n' ':')"
  if ! grep -qs -i nvidia /etc/glvnd/egl_vendor.d/*.json /usr/share/glvnd/egl_vendor.d/*.json; then
    for f in /usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json \
      /usr/local/share/glvnd/egl_vendor.d/10_nvidia.json; do
      if [ -f "$f" ]; then
        export __EGL_VENDOR_LIBRARY_FILENAMES="$f${standard:+:${standard%:}}"
        break
      fi
    done
  fi
fi
# The vendor library (libEGL_nvidia.so.0) where the dynamic linker's cache does not know it.
if ! ldconfig -p 2> /dev/null | grep -q 'libEGL_nvidia\.so\.0'; then
  for d in /usr/local/nvidia/lib64 /usr/local/nvidia/lib; do
    [ -e "$d/libEGL_nvidia.so.0" ] && { LD_LIBRARY_PATH="$LD_LIBRARY_PATH:$d"; break; }
  done
fi

log "== cuberelief GPU bundle, $mode mode, budget $BUDGET s, $(date -u +%Y-%m-%dT%H:%M:%SZ)"
log "machine: $(uname -a)"
log "glibc: ${have_glibc:-unknown} (the bundle needs ${need_glibc:-?}); cpus: $(nproc 2> /dev/null || echo ?)"
sed 's/^/bundle: /' "$HERE/BUNDLE.txt" | tee -a "$LOG"
log "LD_LIBRARY_PATH=$LD_LIBRARY_PATH"
log "__EGL_VENDOR_LIBRARY_FILENAMES=${__EGL_VENDOR_LIBRARY_FILENAMES:-(unset)}"
log "CUBERELIEF_GL_DEVICE=${CUBERELIEF_GL_DEVICE:-(unset: hardware first)}"
if command -v ldd > /dev/null; then
  for f in "$HERE"/bin/* "$CUBERELIEF_OIIO_MODULE"; do
    ldd "$f" 2>&1 | grep -q 'not found' && log "ldd: $f: $(ldd "$f" 2>&1 | grep 'not found' | tr -s ' \t\n' ' ')"
  done
fi

json_str() { printf '"%s"' "$(printf '%s' "$1" | sed 's/\\/\\\\/g; s/"/\\"/g' | tr '\t\n' '  ')"; }
steps_json=""
failed=0
# step NAME LIMIT_SECONDS OUTFILE CMD...: runs CMD under timeout (LIMIT scaled to the budget,
# and no more than what is left of it), its output to OUTFILE (- for the log alone) and the log.
step() {
  local name="$1" limit="$2" out="$3"
  shift 3
  limit=$((limit * BUDGET / default_budget))
  [ "$limit" -lt 5 ] && limit=5
  local left=$((BUDGET - (SECONDS - START)))
  [ "$limit" -gt "$left" ] && limit=$left
  local rc status t0=$SECONDS
  echo >> "$LOG"
  log "== $name (limit ${limit} s): $*"
  if [ "$left" -lt 5 ]; then
    rc=-1; status="skipped: the budget of $BUDGET s is spent"
  else
    if [ "$out" = - ]; then
      timeout -k 10 "$limit" "$@" >> "$LOG" 2>&1 < /dev/null
    else
      timeout -k 10 "$limit" "$@" 2>&1 < /dev/null | tee -a "$LOG" > "$out"
    fi
    rc=${PIPESTATUS[0]}
    case $rc in
      0) status=ok ;;
      124 | 137) status="timed out after $limit s" ;;
      *) status="failed (exit $rc)" ;;
    esac
  fi
  [ "$rc" -eq 0 ] || failed=$((failed + 1))
  log "== $name: $status, $((SECONDS - t0)) s"
  steps_json+="${steps_json:+,}
    {\"name\": $(json_str "$name"), \"command\": $(json_str "$*"), \"exit\": $rc, \"seconds\": $((SECONDS - t0)), \"status\": $(json_str "$status")}"
}

BIN="$HERE/bin"
MESH="$HERE/data/meshes/bunny00.off"
work="$(mktemp -d "${TMPDIR:-/tmp}/cuberelief-bundle.XXXXXX")" || fatal "cannot make a temporary folder"
trap 'rm -rf "$work"' EXIT

# The GL tests that need the source or build tree: the paths are compiled into the test binary
# (tests/gl/CMakeLists.txt: CUBERELIEF_CLI, CUBERELIEF_GL_PROBE, CUBERELIEF_SOURCE_DIR), which do
# not exist where the bundle runs. The probe and a compare run here instead.
EXCLUDED=(
  "CompareCliGLTest.*|runs the build tree's cuberelief; the gate tests read results/gate.json and data/meshes/ of the source tree"
  "RenderCliGLTest.*|runs the build tree's cuberelief"
  "GpuSamplerCliGLTest.*|runs the build tree's cuberelief"
  "MeshRasterCliGLTest.*|runs the build tree's cuberelief"
  "GateModels/MeshRasterGateModelGLTest.*|runs the build tree's cuberelief on results/gate.json's meshes in data/meshes/ of the source tree"
  "ProbeGLTest.*|runs the build tree's cuberelief_gl_probe (run.sh runs the bundle's)"
  "ShaderEmbeddingGLTest.EmbeddedTextIsTheFilesText|reads shaders/ of the source tree"
  "GpuSamplerGLTest.AgreesWithTheCpuSamplerOnFandisk|reads data/meshes/fandisk.off of the source tree"
)
excluded_json=""
filter=""
for e in "${EXCLUDED[@]}"; do
  filter+="${filter:+:}${e%%|*}"
  excluded_json+="${excluded_json:+,}
    {\"filter\": $(json_str "${e%%|*}"), \"reason\": $(json_str "${e#*|}")}"
done

{ echo "== cuberelief_gl_probe --list"; } > "$OUT/probe.txt"
step "probe --list" 60 "$work/list.txt" "$BIN/cuberelief_gl_probe" --list
cat "$work/list.txt" >> "$OUT/probe.txt" 2> /dev/null
step "probe" 60 "$work/probe.txt" "$BIN/cuberelief_gl_probe"
{ echo "== cuberelief_gl_probe"; cat "$work/probe.txt"; } >> "$OUT/probe.txt" 2> /dev/null
if command -v nvidia-smi > /dev/null; then
  step "nvidia-smi" 30 "$OUT/nvidia-smi.txt" nvidia-smi
else
  log "nvidia-smi: not present"
fi

BENCH_FILTER='^(relief|embree)/bunny00(_sub2)?/[a-z]+/[^/]+/(512|1024|1920x1080)/|^sample/|^memory/bunny00(_sub2)?(/|$)'
if [ "$mode" = short ]; then
  step "image module" 30 - "$BIN/cuberelief" --version
  step "GL test" 60 - "$BIN/cuberelief_gl_tests" --gtest_filter=ComputeGLTest.DispatchWritesABuffer \
    --gtest_output="json:$OUT/gl_tests.json"
  step "bench" 120 - "$BIN/cuberelief_bench" --benchmark_filter='^relief/bunny00/primary/gpu-compute/512/' \
    --benchmark_out="$OUT/bench.json" --benchmark_out_format=json
  step "compare" 60 - "$BIN/cuberelief" compare "$MESH" -o "$work/compare" --views 0 --size 64x64 \
    --grid 4 --tex 16 --no-html
else
  step "GL tests" 150 - "$BIN/cuberelief_gl_tests" --gtest_filter="-$filter" \
    --gtest_output="json:$OUT/gl_tests.json"
  log "load average before the bench: $(cat /proc/loadavg 2> /dev/null)"
  step "bench" 240 - "$BIN/cuberelief_bench" --benchmark_filter="$BENCH_FILTER" \
    --benchmark_out="$OUT/bench.json" --benchmark_out_format=json
  log "load average after the bench: $(cat /proc/loadavg 2> /dev/null)"
  step "compare" 150 - "$BIN/cuberelief" compare "$MESH" -o "$work/compare" --no-html
fi
if [ -s "$work/compare/report.json" ]; then
  cp "$work/compare/report.json" "$OUT/compare.json"
fi

bundle_json=""
while IFS='=' read -r k v; do
  [ -n "$k" ] && bundle_json+="${bundle_json:+, }$(json_str "$k"): $(json_str "$v")"
done < "$HERE/BUNDLE.txt"
cat > "$OUT/summary.json" << EOF
{
  "mode": "$mode",
  "ok": $([ "$failed" -eq 0 ] && echo true || echo false),
  "failed_steps": $failed,
  "budget_seconds": $BUDGET,
  "seconds": $((SECONDS - START)),
  "machine": $(json_str "$(uname -a)"),
  "glibc": $(json_str "${have_glibc:-unknown}"),
  "ld_library_path": $(json_str "$LD_LIBRARY_PATH"),
  "egl_vendor_library_filenames": $(json_str "${__EGL_VENDOR_LIBRARY_FILENAMES:-}"),
  "bundle": {$bundle_json},
  "steps": [$steps_json
  ],
  "gl_tests_excluded": [$([ "$mode" = full ] && echo "$excluded_json")
  ]
}
EOF
echo >> "$LOG"
log "== $mode run: $([ "$failed" -eq 0 ] && echo "every step passed" || echo "$failed step(s) failed"), $((SECONDS - START)) s; files in $OUT: $(cd "$OUT" && ls | tr '\n' ' ')"
[ "$failed" -eq 0 ]
