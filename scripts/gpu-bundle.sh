#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Makes gpu-bundle.tar.xz: everything a bare x86-64 machine with a GPU driver needs to run the
# bench, the GL tests and a compare on its GPU, with nothing installed and no network (README "On a
# GPU"). It holds
#   bin/   cuberelief, cuberelief_bench, cuberelief_gl_probe, cuberelief_gl_tests (from the build)
#   lib/   every shared library they load but glibc's (scripts/gpu_bundle_libs.py), the glvnd
#          loaders from Debian's libegl1, libglvnd0, libopengl0, libgl1, libglx0 and libgles2 (the
#          machine's driver brings the vendor library, libEGL_nvidia), and lib/cuberelief/ the
#          image module, where src/util/image_io.cpp looks for it beside an installed executable
#   data/  meshes/bunny00.off and generated/bunny00_sub2.ply, the bench's subdivision, made by
#          the bench itself (bench/bench_models.cpp) so that the GPU machine does not repeat it
#   run.sh (scripts/gpu-bundle-run.sh) and BUNDLE.txt (commit, build, the glibc it needs)
# Usage: scripts/gpu-bundle.sh [OUT.tar.xz] (default: gpu-bundle.tar.xz at the repository root,
# git-ignored; the unpacked folder stays in build-gpu-bundle/stage). The build is
# CUBERELIEF_BUILD_DIR (default build/), made beforehand (scripts/test.sh or scripts/demo.sh), and
# only read; the meshes are data/meshes/ (scripts/fetch-data.sh). Fails, naming the file and the
# cause, when something is missing or the archive would pass 48 MiB.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${CUBERELIEF_BUILD_DIR:-$ROOT/build}"
OUT="${1:-$ROOT/gpu-bundle.tar.xz}"
LIMIT=$((48 * 1024 * 1024))
# xz preset, measured on this bundle (119 MiB unpacked) on the project's 2-core machine while
# another build ran: -3 40.0 MiB in 15 s, -6 36.5 MiB in 33 s, -9 36.0 MiB in 44 s. -T0 -6 cuts
# the input into 24 MiB blocks that both cores compress (-9's 192 MiB blocks leave one idle);
# it keeps 11 MiB under the limit and room for the working tree, which travels beside the archive
# in the device call (64 MiB in all). CUBERELIEF_BUNDLE_XZ=-9 and so on override it.
XZ_LEVEL="${CUBERELIEF_BUNDLE_XZ:--6}"
BINARIES=(cuberelief cuberelief_bench cuberelief_gl_probe cuberelief_gl_tests)
MODULE="$BUILD/lib/cuberelief/libcuberelief_oiio.so"
GLVND_PACKAGES=(libegl1 libglvnd0 libopengl0 libgl1 libglx0 libgles2)
# Debian's OpenImageIO links the library of every format it knows, 400 MB with their own
# dependencies (100 MB as xz): FFmpeg, OpenCV with GStreamer and GDAL, OpenVDB, DCMTK, libheif with
# its codecs. The image module writes and reads EXR and PNG alone, so these are replaced by stubs
# that let the dynamic linker load OpenImageIO and abort, naming the function, if one is ever
# called (scripts/gpu_bundle_libs.py); a short compare in run.sh --short writes EXR and PNG through
# the result. Kept although no EXR or PNG needs them: LibRaw (OpenImageIO asks its version when it
# lists its formats) and the small ones (TIFF, WebP, GIF, OpenJPEG, FreeType, OpenColorIO).
STUBS=(libavcodec. libavformat. libavutil. libswscale.  # FFmpeg: movie files
  libopencv_                                            # OpenCV: ImageBufAlgo's bridge, cameras
  libopenvdb.                                           # OpenVDB volumes
  libdcm liboflog. libofstd.                            # DCMTK: DICOM
  libheif.)                                             # HEIF and AVIF
# Loaded at run time with dlopen, which ldd does not show: TBB's scalable allocator (TBB falls back
# to malloc without it, and Embree's BVH builds would then measure another allocator than here).
# The GL loaders are dlopened too, by libepoxy (libEGL.so.1, and libGL.so.1 for GL itself, which
# brings libGLX and libX11): they come from the glvnd packages above, with their dependencies.
DLOPENED=(libtbbmalloc.so.2)

die() { echo "gpu-bundle.sh: $*" >&2; exit 1; }
t0=$SECONDS
for b in "${BINARIES[@]}"; do
  [ -x "$BUILD/bin/$b" ] || die "$BUILD/bin/$b: missing (build first: scripts/test.sh, or set CUBERELIEF_BUILD_DIR)"
done
[ -f "$MODULE" ] || die "$MODULE: missing (the image module; build first)"
MESH="$ROOT/data/meshes/bunny00.off"
[ -s "$MESH" ] || die "$MESH: missing (scripts/fetch-data.sh fetches the meshes)"
for tool in python3 gcc readelf c++filt ldd dpkg-deb apt-get xz tar; do
  command -v "$tool" > /dev/null || die "$tool: not found (scripts/common.sh BUILD_PACKAGES)"
done

# The bundle's folder before it is packed, and the downloaded packages (kept between runs), in
# build-gpu-bundle/ (git-ignored), apart from the build, which this script only reads.
WORK="$ROOT/build-gpu-bundle"
stage="$WORK/stage"
rm -rf "$stage"
mkdir -p "$stage/bin" "$stage/lib/cuberelief" "$stage/data/meshes" "$stage/data/generated"
for b in "${BINARIES[@]}"; do cp "$BUILD/bin/$b" "$stage/bin/"; done
cp "$MODULE" "$stage/lib/cuberelief/"
cp "$ROOT/scripts/gpu-bundle-run.sh" "$stage/run.sh"
chmod 755 "$stage/run.sh"

# The glvnd loaders, from Debian's packages as the GPU machine lacks them (kept between runs).
debs="$WORK/debs"
mkdir -p "$debs"
missing=()
for p in "${GLVND_PACKAGES[@]}"; do
  compgen -G "$debs/${p}_*.deb" > /dev/null || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  (cd "$debs" && apt-get download -qq "${missing[@]}" 2> /dev/null) || {
    [ "$(id -u)" -eq 0 ] && apt-get update -qq
    (cd "$debs" && apt-get download -qq "${missing[@]}") ||
      die "apt-get download ${missing[*]} failed (no network, or no package lists: apt-get update)"
  }
fi
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
for p in "${GLVND_PACKAGES[@]}"; do
  deb="$(compgen -G "$debs/${p}_*.deb" | sort -V | tail -n 1)"
  dpkg-deb -x "$deb" "$scratch" || die "$deb: cannot unpack"
done
glvnd=()
for f in "$scratch"/usr/lib/x86_64-linux-gnu/lib*.so.[0-9]; do
  cp -L "$f" "$stage/lib/"
  glvnd+=("$stage/lib/$(basename "$f")")
done
[ ${#glvnd[@]} -ge 6 ] || die "$debs: the glvnd packages hold ${#glvnd[@]} libraries, expected 6 or more"

# Every other library, the glvnd loaders' own (libX11 for libGLX) included.
stub_args=()
for s in "${STUBS[@]}"; do stub_args+=(--stub "$s"); done
for s in "${DLOPENED[@]}"; do stub_args+=(--dlopen "$s"); done
LD_LIBRARY_PATH="$stage/lib" python3 "$ROOT/scripts/gpu_bundle_libs.py" --dest "$stage/lib" \
  "${stub_args[@]}" --manifest "$stage/LIBRARIES.txt" "${BINARIES[@]/#/$stage/bin/}" \
  "$stage/lib/cuberelief/libcuberelief_oiio.so" "${glvnd[@]}" > /dev/null

# The meshes: bunny00 and the bench's bunny00_sub2, generated by the bench into data/generated/
# when it is not there yet (one Embree row of the model makes it; a few seconds).
cp "$MESH" "$stage/data/meshes/"
SUB2="$ROOT/data/generated/bunny00_sub2.ply"
if [ ! -s "$SUB2" ]; then
  CUBERELIEF_DATA="$ROOT/data" "$BUILD/bin/cuberelief_bench" \
    --benchmark_filter='^embree/bunny00_sub2/primary/rtcIntersect1M/512/' > "$scratch/bench.log" 2>&1 ||
    { cat "$scratch/bench.log" >&2; die "$BUILD/bin/cuberelief_bench failed to generate $SUB2"; }
  [ -s "$SUB2" ] || die "$SUB2: the bench did not generate it"
  echo "gpu-bundle.sh: generated $SUB2 (cuberelief_bench)"
fi
cp "$SUB2" "$stage/data/generated/"

# What the bundle is, and the newest glibc symbol version its binaries and libraries need.
need_glibc="$(find "$stage/bin" "$stage/lib" -type f \( -perm -u+x -o -name '*.so*' \) -print0 |
  xargs -0 readelf -V -W 2> /dev/null | grep -o 'Name: GLIBC_[0-9.]*' | sed 's/.*GLIBC_//' |
  sort -uV | tail -n 1)"
{
  echo "commit=$(git -C "$ROOT" rev-parse HEAD 2> /dev/null || echo unknown)$(
    git -C "$ROOT" diff --quiet HEAD -- 2> /dev/null || echo '+changes')"
  echo "made=$(date -u +%Y-%m-%dT%H:%M:%SZ) on $(uname -nm)"
  echo "build=$BUILD ($(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$BUILD/CMakeCache.txt" 2> /dev/null))"
  echo "glibc_needed=$need_glibc"
  echo "glibc_built_with=$(getconf GNU_LIBC_VERSION | sed 's/^glibc //')"
  echo "stubs=$(grep -c 'stub of' "$stage/LIBRARIES.txt") libraries (LIBRARIES.txt)"
} > "$stage/BUNDLE.txt"

t_pack=$SECONDS
tmp="$OUT.tmp.$$"
tar -C "$stage" --sort=name --owner=0 --group=0 --numeric-owner -cf - . |
  xz -T0 "$XZ_LEVEL" > "$tmp" || { rm -f "$tmp"; die "$OUT: tar or xz failed"; }
size=$(stat -c %s "$tmp")
if [ "$size" -gt "$LIMIT" ]; then
  rm -f "$tmp"
  die "$OUT: $size bytes, past the limit of $LIMIT (48 MiB); see $stage"
fi
mv "$tmp" "$OUT"
echo "gpu-bundle.sh: wrote $OUT: $size bytes ($((size / 1024 / 1024)) MiB, $(du -sm "$stage" | cut -f1) MiB unpacked, xz $XZ_LEVEL) in $((SECONDS - t0)) s, $((SECONDS - t_pack)) s of it tar and xz"
