#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Real meshes from Debian's libcgal-demo package (data/meshes/*.off inside its data.tar.gz),
# unpacked to data/meshes/ (git-ignored). Idempotent: does nothing when they are there.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DEST="$ROOT/data/meshes"
# The five default models, then the corpus of scripts/corpus.sh: 22 closed, 9 open.
WANTED=(bunny00 armadillo refined_elephant knot1 fandisk
  bear bull cheese dino elephant elk femur hand man fandisk_large knot2 rotor_small anchor_dense
  couplingdown retinal blobby bones cow handle cactus eight sphere966
  mannequin-devil mushroom head elephant-with-holes lion holes cylinder_locally_refined
  oblong-shuffled blobby_3cc)

have_all() { for m in "${WANTED[@]}"; do [ -s "$DEST/$m.off" ] || return 1; done; }
if have_all; then exit 0; fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
echo "fetching meshes from Debian's libcgal-demo package"
(cd "$work" && apt-get download -qq libcgal-demo 2>/dev/null) || {
  [ "$(id -u)" -eq 0 ] && apt-get update -qq
  (cd "$work" && apt-get download -qq libcgal-demo)
}
dpkg-deb -x "$work"/libcgal-demo_*.deb "$work/x"
tarball="$(find "$work/x" -name data.tar.gz | head -n 1)"
[ -n "$tarball" ] || { echo "fetch-data: data.tar.gz not found in libcgal-demo" >&2; exit 1; }
mkdir -p "$DEST"
tar -xzf "$tarball" -C "$work" --wildcards 'data/meshes/*.off'
cp "$work"/data/meshes/*.off "$DEST/"
have_all || { echo "fetch-data: a default or corpus mesh is missing from libcgal-demo" >&2; exit 1; }
echo "meshes in $DEST: $(ls "$DEST" | wc -l) files"
