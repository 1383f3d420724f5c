#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Makes an open mesh from a closed OFF mesh: removes the faces whose centroid lies below a fraction
of the bounding box's extent along one axis (a cap), keeping every vertex. Used for the open-mesh
measurements of results/open_meshes/ (e.g. bunny00 with its bottom cut off:
`make_open_mesh.py data/meshes/bunny00.off bunny_open.off --axis 1 --fraction 0.04`)."""
import argparse
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("mesh", help="input OFF mesh (plain OFF, no colors)")
    ap.add_argument("out", help="output OFF mesh")
    ap.add_argument("--axis", type=int, choices=(0, 1, 2), default=1)
    ap.add_argument("--fraction", type=float, default=0.04,
                    help="cut height as a fraction of the extent along the axis (default 0.04)")
    a = ap.parse_args()
    try:
        toks = open(a.mesh).read().split()
        if not toks or toks[0] != "OFF":
            raise ValueError("not a plain OFF file")
        nv, nf = int(toks[1]), int(toks[2])
        i = 4
        verts = [[float(x) for x in toks[i + 3 * k:i + 3 * k + 3]] for k in range(nv)]
        i += 3 * nv
        faces = []
        for _ in range(nf):
            n = int(toks[i])
            faces.append([int(x) for x in toks[i + 1:i + 1 + n]])
            i += 1 + n
    except (OSError, ValueError, IndexError) as e:
        sys.exit(f"make_open_mesh.py: {a.mesh}: {e}")
    lo = min(v[a.axis] for v in verts)
    hi = max(v[a.axis] for v in verts)
    cut = lo + a.fraction * (hi - lo)
    keep = [f for f in faces if sum(verts[j][a.axis] for j in f) / len(f) > cut]
    with open(a.out, "w") as o:
        o.write(f"OFF\n{nv} {len(keep)} 0\n")
        for v in verts:
            o.write(f"{v[0]} {v[1]} {v[2]}\n")
        for f in keep:
            o.write(f"{len(f)} " + " ".join(map(str, f)) + "\n")
    print(f"{a.out}: removed {nf - len(keep)} of {nf} faces below {cut:.4f} on axis {a.axis}")


if __name__ == "__main__":
    main()
