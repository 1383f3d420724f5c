#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Where a model's bytes go (results/storage/README.md).

  summarize.py corpus [CORPUS_DIR]   the table of every mesh of results/corpus/*.json: the model's
                                     parts (info --json `bytes`), the maps split into distance,
                                     normal and color, and the total against the mesh
  summarize.py tiles MODEL.ccr ...   per model, how its first-layer maps would cut into 8 x 8 tiles:
                                     tiles with a crossing, tiles of one face point status, distinct
                                     colors, the distance codes' range in full tiles

The .ccr reader below follows src/cuberelief/representation/ccr_format.h (format 5).
"""
import glob
import json
import os
import struct
import sys

import numpy as np

def mib(b):
    return "%.1f" % (b / 2**20)


def corpus(directory):
    rows = []
    for path in sorted(glob.glob(os.path.join(directory, "*.json"))):
        r = json.load(open(path))
        if "bytes" not in r:
            continue
        b = r["bytes"]
        trial = [t for t in r["grid_trials"] if t["n"] == r["grid_n"]][-1]
        faces = trial["domain_faces"]
        texels = 64 * 64  # T: the corpus runs at the default (scripts/corpus.sh)
        status = 4 * ((faces * texels + 31) // 32)
        color = 4 * faces * texels if r.get("color_maps") else 0
        # maps = (2 + 2) (L + E) T^2 + status + color (ccr_format.h): the stored crossings from it.
        stored = (b["maps"] - status - color) // (4 * texels)
        rows.append(dict(name=r["mesh"], faces=r["faces"], n=r["grid_n"], domain=faces,
                         extra=stored - faces, distance=2 * stored * texels,
                         normal=2 * stored * texels, status=status, color=color, **b))
    head = ("| mesh | faces | N | domain faces | extra layers | distance | normal | status | color |"
            " tables | skip | total MiB | mesh MiB | total/mesh |")
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        out.append("| %s | %d | %d | %d | %d | %s | %s | %s | %s | %s | %s | %s | %s | %.0f |" % (
            r["name"], r["faces"], r["n"], r["domain"], r["extra"], mib(r["distance"]),
            mib(r["normal"]), mib(r["status"]), mib(r["color"]), mib(r["tables"]),
            mib(r["skip"]), mib(r["total"]), mib(r["mesh"]), r["total_over_mesh"]))
    ratios = sorted(r["total_over_mesh"] for r in rows)
    big = [r for r in rows if r["faces"] >= 20000]
    parts = ("distance", "normal", "status", "color", "tables", "skip")
    tot = {k: sum(r[k] for r in rows) for k in parts + ("total",)}
    out += ["", "%d meshes; total/mesh: median %.0f, min %.0f, max %.0f; meshes of 20K faces or more: "
            "%d, of which within 4x: %d; models over 16 MiB: %d." % (
                len(rows), ratios[len(ratios) // 2], ratios[0], ratios[-1], len(big),
                sum(r["total_over_mesh"] <= 4 for r in big), sum(r["total"] > 16 << 20 for r in rows)),
            "Shares of all the models' bytes: " + ", ".join(
                "%s %.1f%%" % (k, 100.0 * tot[k] / tot["total"]) for k in parts) + "."]
    return out


def read_ccr(path):
    b = open(path, "rb").read()
    if b[:8] != b"\x89CCR\r\n\x1a\n" or struct.unpack_from("<I", b, 8)[0] != 5:
        sys.exit("%s: not a format-5 .ccr file" % path)
    header = struct.unpack_from("<I", b, 12)[0]
    n, t, cells, layers, black = struct.unpack_from("<5I", b, 16 + 16)
    extra = struct.unpack_from("<I", b, 16 + 84)[0]
    color_maps, uniform = struct.unpack_from("<2I", b, 16 + 148)
    off = 16 + header + 4 + 48 * cells + 4 * black + 4 * layers
    stored = (layers + extra) * t * t
    distance = np.frombuffer(b, np.uint16, stored, off)
    off += 2 * stored
    normal = np.frombuffer(b, np.uint16, stored, off)
    off += 2 * stored
    texels = layers * t * t
    words = (texels + 31) // 32
    bits = np.unpackbits(np.frombuffer(b, np.uint32, words, off).view(np.uint8), bitorder="little")
    off += 4 * words
    color = (np.frombuffer(b, np.uint32, texels, off) if color_maps
             else np.full(texels, uniform, np.uint32))
    return dict(n=n, t=t, layers=layers, extra=extra, distance=distance, normal=normal,
                inside=bits[:texels].astype(bool), color=color)


def model_name(path):
    """The file's name, or its folder's for scripts/corpus.sh's out/corpus/MESH/model.ccr."""
    base = os.path.splitext(os.path.basename(path))[0]
    return os.path.basename(os.path.dirname(os.path.abspath(path))) if base == "model" else base


def tiles(paths):
    out = ["| model | N | domain faces | 8x8 tiles with a crossing | full tiles | one status |"
           " distinct colors | code range in full tiles p50 / p90 / p99 |",
           "|---|---|---|---|---|---|---|---|"]
    for path in paths:
        m = read_ccr(path)
        t, layers = m["t"], m["layers"]
        shape = (layers, t // 8, 8, t // 8, 8)
        d = m["distance"][:layers * t * t].reshape(shape)
        full = d != 0xFFFF
        any_, all_ = full.any(axis=(2, 4)), full.all(axis=(2, 4))
        inside = m["inside"].reshape(shape)
        uniform = inside.all(axis=(2, 4)) | (~inside).all(axis=(2, 4))
        codes = d.astype(np.int64)
        span = (np.where(full, codes, -1).max(axis=(2, 4)) -
                np.where(full, codes, 1 << 20).min(axis=(2, 4)))[all_]
        p = np.percentile(span, [50, 90, 99]).astype(int) if span.size else [0, 0, 0]
        out.append("| %s | %d | %d | %.1f%% | %.1f%% | %.1f%% | %d | %d / %d / %d |" % (
            model_name(path), m["n"], layers, 100 * any_.mean(), 100 * all_.mean(),
            100 * uniform.mean(), len(np.unique(m["color"] & 0xFFFFFF)), p[0], p[1], p[2]))
    return out


def main():
    if len(sys.argv) >= 2 and sys.argv[1] == "corpus":
        here = os.path.dirname(os.path.abspath(__file__))
        print("\n".join(corpus(sys.argv[2] if len(sys.argv) > 2 else
                               os.path.join(here, "..", "corpus"))))
    elif len(sys.argv) >= 3 and sys.argv[1] == "tiles":
        print("\n".join(tiles(sys.argv[2:])))
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main()
