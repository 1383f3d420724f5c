# SPDX-License-Identifier: MIT
# Shared by demo.sh and test.sh: install what is missing (quietly when nothing is), configure, build.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${CUBERELIEF_BUILD_DIR:-$ROOT/build}"

# Debian 12 packages the build and its tools need (src/DESIGN.md 4: what the code relies on).
# openimageio-tools and python3-imath: OpenImageIO's CMake package references their files.
BUILD_PACKAGES=(cmake g++ make pkg-config libembree-dev libtbb-dev libopenmesh-dev
  libopenimageio-dev openimageio-tools python3-imath libglm-dev libepoxy-dev libegl-dev
  libegl-mesa0 libgl1-mesa-dri libgtest-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev
  python3 python3-matplotlib python3-numpy chromium ca-certificates)

# The GPU bundle (scripts/gpu-bundle.sh): xz for its archive, which no package above brings without
# recommends (gcc and binutils, for its stubs and readelf, come with g++).
BUNDLE_PACKAGES=(xz-utils)

# The layout check (scripts/check_tree.sh): the formatter the C++ is held to (.clang-format).
LINT_PACKAGES=(clang-format git python3)

# The fuzz targets and the sanitizer build (scripts/fuzz.sh, scripts/test.sh): clang 14 with its
# libFuzzer and sanitizer runtimes, llvm-symbolizer for readable reports.
FUZZ_PACKAGES=(clang libclang-rt-14-dev llvm)

install_packages() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "installing: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

configure_and_build() {
  cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  cmake --build "$BUILD" -j"$(nproc)"
}
