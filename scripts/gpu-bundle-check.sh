#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Checks the GPU bundle as a bare machine will use it (scripts/test.sh runs this after ctest):
# unpacks it into an empty temporary folder; fails when ldd, with LD_LIBRARY_PATH set to the
# bundle's lib/ alone, resolves any library of the bundle's ELF files (the binaries, the image
# module and the libraries themselves) outside the bundle, other than the allow-list below, or
# does not find one; fails when one of them loads a library from outside the bundle at run time (dlopen,
# which ldd does not see), other than that allow-list; then runs its run.sh --short from there
# with a clean environment (the bundle's libraries alone) and fails when that fails.
# Usage: scripts/gpu-bundle-check.sh [BUNDLE.tar.xz [OUTDIR]] (default gpu-bundle.tar.xz at the
# repository root; OUTDIR, where run.sh writes its files, default a temporary folder, removed).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUNDLE="${1:-$ROOT/gpu-bundle.tar.xz}"
die() { echo "gpu-bundle-check.sh: $*" >&2; exit 1; }
[ -s "$BUNDLE" ] || die "$BUNDLE: missing (scripts/gpu-bundle.sh makes it)"

# Libraries the bundle may take from the machine, by soname.
ALLOWED=(
  # glibc: every Linux machine's own, tied to its kernel and to itself; the bundle records the
  # newest symbol version it needs (BUNDLE.txt) and run.sh refuses an older glibc.
  'ld-linux-x86-64\.so\.2' 'libc\.so\.6' 'libm\.so\.6' 'libmvec\.so\.1' 'libpthread\.so\.0'
  'libdl\.so\.2' 'librt\.so\.1' 'libresolv\.so\.2' 'libutil\.so\.1' 'libanl\.so\.1'
  # The GL vendor's driver, loaded by glvnd's libEGL: it must match the machine's GPU and kernel
  # module (NVIDIA's on a GPU machine, Mesa's llvmpipe here).
  'libEGL_[a-z]+\.so\.0' 'libGLX_[a-z]+\.so\.0' 'libnvidia-[a-z0-9-]+\.so\..*' 'libglapi\.so\.0'
  # DRM and GBM: the kernel's graphics interface, which Mesa's EGL uses.
  'libdrm(_[a-z0-9]+)?\.so\.2' 'libgbm\.so\.1'
)
allowed_re="^($(IFS='|'; echo "${ALLOWED[*]}"))$"

t0=$SECONDS
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
mkdir "$dir/bundle"
tar -xJf "$BUNDLE" -C "$dir/bundle" || die "$BUNDLE: cannot unpack"
b="$dir/bundle"
[ -x "$b/run.sh" ] || die "$BUNDLE: holds no run.sh"

bad=0
checked=0
while IFS= read -r -d '' f; do
  [ "$(head -c 4 "$f" | od -An -c | tr -d ' ')" = '177ELF' ] || continue
  checked=$((checked + 1))
  while IFS= read -r line; do
    if [[ "$line" =~ ^[[:space:]]*([^[:space:]]+)\ =\>\ not\ found ]]; then
      echo "gpu-bundle-check.sh: ${f#"$b"/}: ${BASH_REMATCH[1]} not found" >&2
      bad=$((bad + 1))
    elif [[ "$line" =~ ^[[:space:]]*([^[:space:]]+)\ =\>\ ([^[:space:]]+) ]]; then
      name="${BASH_REMATCH[1]}" path="${BASH_REMATCH[2]}"
      case "$(readlink -f "$path")" in "$b"/*) continue ;; esac
      [[ "$name" =~ $allowed_re ]] && continue
      echo "gpu-bundle-check.sh: ${f#"$b"/}: $name resolves outside the bundle, to $path" >&2
      bad=$((bad + 1))
    fi
  done < <(LD_LIBRARY_PATH="$b/lib" ldd "$f" 2>&1)
done < <(find "$b/bin" "$b/lib" -type f -print0)
[ "$checked" -ge 10 ] || die "$BUNDLE: only $checked ELF files found"
[ "$bad" -eq 0 ] || die "$BUNDLE: $bad libraries outside the bundle and its allow-list (above)"
echo "gpu-bundle-check.sh: ldd: $checked ELF files, every library in the bundle or allowed"

# What ldd cannot see: libraries loaded at run time with dlopen. The probe, a bench row (TBB,
# Embree, GL) and a small compare (the image module) run with LD_DEBUG; a library that an object
# of the bundle loads from outside it fails the check unless allowed. What the GL vendor's driver
# loads in turn (Mesa's LLVM, xcb, ...) is its own affair and only listed.
loads="$dir/loads.txt"
: > "$loads"
env_bundle=(env -i PATH="$PATH" LD_LIBRARY_PATH="$b/lib" CUBERELIEF_DATA="$b/data"
  CUBERELIEF_OIIO_MODULE="$b/lib/cuberelief/libcuberelief_oiio.so" LD_DEBUG=files,libs)
"${env_bundle[@]}" "$b/bin/cuberelief_gl_probe" > /dev/null 2>> "$loads" ||
  die "$b/bin/cuberelief_gl_probe failed"
"${env_bundle[@]}" "$b/bin/cuberelief_bench" \
  --benchmark_filter='^relief/bunny00/primary/(gpu-compute|embree-rtcIntersect16)/512/' \
  --benchmark_min_time=0.01 > /dev/null 2>> "$loads" || die "$b/bin/cuberelief_bench failed"
"${env_bundle[@]}" "$b/bin/cuberelief" compare "$b/data/meshes/bunny00.off" -o "$dir/compare" \
  --views 0 --size 16x16 --grid 2 --tex 16 --no-html > /dev/null 2>> "$loads" ||
  die "$b/bin/cuberelief compare failed"
python3 - "$loads" "$b" "$allowed_re" << 'PY' || die "$BUNDLE: a library loaded at run time from outside the bundle (above)"
import re, sys
log, bundle, allowed = sys.argv[1], sys.argv[2] + "/", re.compile(sys.argv[3])
parent, tried, bad, vendor = {}, None, [], set()
for line in open(log, errors="replace"):
    m = re.search(r"file=(\S+) \[0\];\s+(?:needed|dynamically loaded) by (\S+)", line)
    if m:
        parent[m.group(1)] = m.group(2)
        continue
    m = re.search(r"trying file=(\S+)", line)
    if m:
        tried = m.group(1)
        continue
    m = re.search(r"file=(\S+) \[0\];\s+generating link map", line)
    if m:
        name = m.group(1)
        path = name if "/" in name else tried
        by = parent.get(name, "")
        if path and not path.startswith(bundle):
            if by.startswith(bundle) and not allowed.match(name.rsplit("/", 1)[-1]):
                bad.append(f"{name} from {path}, loaded by {by}")
            else:
                vendor.add(path)
for b in sorted(set(bad)):
    print(f"gpu-bundle-check.sh: loaded at run time from outside the bundle: {b}", file=sys.stderr)
if not bad:
    print("gpu-bundle-check.sh: run time: nothing of the bundle loads from outside it but the"
          f" allow-list; the GL vendor's libraries and theirs: {len(vendor)}")
sys.exit(1 if bad else 0)
PY

out="${2:-$dir/out}"
env -i PATH="$PATH" HOME="${HOME:-/tmp}" TMPDIR="${TMPDIR:-/tmp}" \
  ${CUBERELIEF_GL_DEVICE:+CUBERELIEF_GL_DEVICE="$CUBERELIEF_GL_DEVICE"} \
  "$b/run.sh" --short "$out" > "$dir/run.txt" 2>&1 || {
  cat "$dir/run.txt" >&2
  die "$b/run.sh --short failed (its log above; files: $(ls "$out" 2> /dev/null | tr '\n' ' '))"
}
tail -n 1 "$dir/run.txt"
echo "gpu-bundle-check.sh: passed in $((SECONDS - t0)) s"
