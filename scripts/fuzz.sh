#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# scripts/fuzz.sh [SECONDS] [TARGET...]: builds the libFuzzer targets of tests/fuzz/ (clang,
# AddressSanitizer, UndefinedBehaviorSanitizer) in build-fuzz/ and runs each for SECONDS (default
# 60), as many at once as there are cores, on its seeds: tests/fuzz/corpus/TARGET, the regression
# inputs tests/fuzz/regressions/TARGET, and the files of data/meshes under 64 KiB of its format.
# Prints executions per second, coverage (edges, features) and corpus size per target. A crash,
# leak, timeout or out-of-memory input is minimized into tests/fuzz/regressions/TARGET/, which
# ctest replays in every build (FuzzReplay.TARGET), and the script fails; so does a target that
# ends without a finding but abnormally (a non-zero exit, or no "Done N runs" line: it never ran).
#
# Limits: -rss_limit_mb=2048 (and so a 2 GiB cap on any one allocation: a header count that the
# reader reserves memory for before checking it against the file's size is a finding), -max_len
# 65536 (a few thousand records, enough for every header and record kind), -timeout=10 s per input.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
SECONDS_EACH="${1:-60}"
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(off ply obj stl ccr camera gate scene)
FUZZ_BUILD="${CUBERELIEF_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
WORK="$FUZZ_BUILD/fuzz-work"
JOBS="${CUBERELIEF_FUZZ_JOBS:-$(nproc)}"

install_packages "${BUILD_PACKAGES[@]}" "${FUZZ_PACKAGES[@]}"
cmake -S "$ROOT" -B "$FUZZ_BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCUBERELIEF_FUZZ=ON -DCUBERELIEF_BUILD_BENCH=OFF >/dev/null
cmake --build "$FUZZ_BUILD" -j"$(nproc)" --target "${TARGETS[@]/#/fuzz_}" cuberelief_fuzz_replay

extension() { case "$1" in camera|gate|scene) echo json ;; *) echo "$1" ;; esac; }

run_target() {
  local t="$1" dir="$WORK/$1"
  rm -rf "$dir/artifacts" "$dir/exit_status" "$dir/log" && mkdir -p "$dir/corpus" "$dir/artifacts"
  local seeds=("$ROOT/tests/fuzz/corpus/$t")
  [ -d "$ROOT/tests/fuzz/regressions/$t" ] && seeds+=("$ROOT/tests/fuzz/regressions/$t")
  if [ -d "$ROOT/data/meshes" ] && [[ "$t" =~ ^(off|ply|obj|stl)$ ]]; then
    mkdir -p "$dir/data-seeds"
    find "$ROOT/data/meshes" -maxdepth 1 -name "*.$(extension "$t")" -size -64k -exec cp {} "$dir/data-seeds/" \;
    seeds+=("$dir/data-seeds")
  fi
  # The run's working folder holds libFuzzer's crash files; TMPDIR the targets' input files. Its
  # exit status is kept for the summary: a finding ends it non-zero with an artifact, a run that
  # could not start (a missing runtime, a bad flag) non-zero without one.
  local status=0
  (cd "$dir" && TMPDIR="$dir" LSAN_OPTIONS="suppressions=$ROOT/tests/lsan.supp" "$FUZZ_BUILD/bin/fuzz_$t" \
    -max_total_time="$SECONDS_EACH" -rss_limit_mb=2048 -max_len=65536 -timeout=10 \
    -print_final_stats=1 -artifact_prefix="$dir/artifacts/" "$dir/corpus" "${seeds[@]}" \
    >"$dir/log" 2>&1) || status=$?
  echo "$status" >"$dir/exit_status"
}
export -f run_target extension
export ROOT FUZZ_BUILD WORK SECONDS_EACH

echo "fuzzing ${TARGETS[*]} for ${SECONDS_EACH} s each, ${JOBS} at a time (logs in $WORK/TARGET/log)"
printf '%s\n' "${TARGETS[@]}" | xargs -P "$JOBS" -I{} bash -c 'run_target {}'

failed=0
printf '%-8s %12s %8s %8s %8s %8s %s\n' target execs exec/s edges features corpus findings
for t in "${TARGETS[@]}"; do
  dir="$WORK/$t"
  final_stat() { grep -o "stat::$1: *[0-9]*" "$dir/log" | tail -1 | grep -o "[0-9]*$" || echo "?"; }
  last=$(grep -E '^#[0-9]+' "$dir/log" | tail -1 || true)
  cov=$(grep -o 'cov: [0-9]*' <<<"$last" | grep -o '[0-9]*' || echo "?")
  ft=$(grep -o 'ft: [0-9]*' <<<"$last" | grep -o '[0-9]*' || echo "?")
  corp=$(find "$dir/corpus" -type f 2>/dev/null | wc -l)
  findings=$(find "$dir/artifacts" -type f 2>/dev/null | wc -l)
  printf '%-8s %12s %8s %8s %8s %8s %s\n' "$t" "$(final_stat number_of_executed_units)" \
    "$(final_stat average_exec_per_sec)" "$cov" "$ft" "$corp" "$findings"
  # Without a finding, the run must have ended as libFuzzer ends a full run: exit status 0 and
  # its "Done N runs in S second(s)" line, N > 0. Anything else did not fuzz (a target that dies
  # at start-up, before any input, writes no artifact).
  status=$(cat "$dir/exit_status" 2>/dev/null || echo "none")
  runs=$(grep -oE '^Done [0-9]+ runs' "$dir/log" | tail -1 | grep -oE '[0-9]+' || true)
  if [ "$findings" -eq 0 ] && { [ "$status" != 0 ] || [ -z "$runs" ] || [ "$runs" -eq 0 ]; }; then
    failed=1
    echo "  $t did not run: exit status $status, ${runs:-no} runs done; the end of $dir/log:"
    tail -n 5 "$dir/log" 2>/dev/null | sed 's/^/    /' || true
  fi
  for a in "$dir"/artifacts/*; do
    [ -f "$a" ] || continue
    failed=1
    mkdir -p "$ROOT/tests/fuzz/regressions/$t"
    out="$ROOT/tests/fuzz/regressions/$t/$(basename "$a")"
    (cd "$dir" && TMPDIR="$dir" LSAN_OPTIONS="suppressions=$ROOT/tests/lsan.supp" "$FUZZ_BUILD/bin/fuzz_$t" -minimize_crash=1 -runs=20000 \
      -exact_artifact_path="$out" "$a" >"$dir/minimize.log" 2>&1) || true
    [ -f "$out" ] || cp "$a" "$out"
    echo "  finding: $a -> $out (re-run cmake so ctest replays it; record its outcome in"
    echo "    tests/fuzz/regressions/outcomes.txt once it is fixed)"
    grep -m1 -E "ERROR|fuzz target|runtime error" "$dir/log" | sed 's/^/    /' || true
  done
done
exit "$failed"
