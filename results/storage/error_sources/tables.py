#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
# The tables of results/storage/error_sources.md from the `cuberelief errors --json` files in this
# folder: per property, one row per class, per model the share of samples, the share of bad
# samples and the class's p99 surface error (fraction of the bounding-box diagonal).
import json
import pathlib
import sys

MODELS = ["bunny00", "armadillo", "refined_elephant", "knot1", "fandisk"]
PROPERTIES = [
    "case", "projection", "cos", "border_texels", "lookup", "crease", "slope", "jump", "rank"
]
# The classes compared at T = 32 and T = 64 (same N): (property, class).
HALVING = [("jump", "jump"), ("jump", "no"), ("crease", "crease"), ("lookup", "nearest"),
           ("case", "6"), ("slope", "00-01"), ("slope", "01-03"), ("slope", "03-10")]


def pct(x):
    return f"{100 * x:.2f}"


def main():
    here = pathlib.Path(__file__).parent
    data = {m: json.loads((here / f"{m}.json").read_text()) for m in MODELS}
    out = ["| model | N, T | samples | bad (share) | missing | p50 | p90 | p99 | max | seconds |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for m in MODELS:
        d = data[m]
        a = d["all"]
        out.append(
            f"| {m} | {d['grid_n']}, {d['map_size']} | {a['samples'] / 1e6:.1f}M | "
            f"{a['bad']} ({100 * a['bad'] / max(a['samples'], 1):.3f}%) | {a['missing']} | "
            f"{a['p50']:.1e} | {a['p90']:.1e} | {a['p99']:.1e} | {a['max']:.1e} | "
            f"{d['seconds']:.0f} |")
    for p in PROPERTIES:
        classes = sorted({c for m in MODELS for c in data[m]["by"][p]})
        out += ["", f"**{p}**: samples % / bad % / p99", "",
                "| class | " + " | ".join(MODELS) + " |", "|---" * (len(MODELS) + 1) + "|"]
        for c in classes:
            cells = []
            for m in MODELS:
                k = data[m]["by"][p].get(c)
                cells.append("-" if k is None else
                             f"{pct(k['share_samples'])} / {pct(k['share_bad'])} / {k['p99']:.1e}")
            out.append(f"| {c} | " + " | ".join(cells) + " |")
    out += ["", "**tiles** of 8 x 8 texels: % holding a bad sample / a jump or crease / a bad sample "
            "but no jump or crease (T = 64; T = 32 in brackets)", "",
            "| model | tiles | bad | jump or crease | bad, neither |", "|---|---|---|---|---|"]
    for m in MODELS:
        d, c = data[m], json.loads((here / f"{m}_t32.json").read_text())

        def t(x, k):
            return 100 * x[k] / max(x["tiles"], 1)
        out.append(f"| {m} | {d['tiles']} | {t(d, 'tiles_bad'):.2f} ({t(c, 'tiles_bad'):.2f}) | "
                   f"{t(d, 'tiles_discontinuous'):.2f} ({t(c, 'tiles_discontinuous'):.2f}) | "
                   f"{t(d, 'tiles_bad_continuous'):.2f} ({t(c, 'tiles_bad_continuous'):.2f}) |")
    out += halving(here, data)
    sys.stdout.write("\n".join(out) + "\n")


def halving(here, data):
    """Bad samples as a share of all samples (the bad share of the surface), T = 32 -> T = 64."""
    coarse = {m: json.loads((here / f"{m}_t32.json").read_text()) for m in MODELS}
    out = ["", "**T = 32 -> T = 64, same N**: bad samples as % of all samples (of the surface), "
           "and the overall p99", "", "| class | " + " | ".join(MODELS) + " |",
           "|---" * (len(MODELS) + 1) + "|"]

    def cell(d, p, c):
        k = d["all"] if p is None else d["by"][p].get(c)
        return 0.0 if k is None else 100 * k["bad"] / max(d["all"]["samples"], 1)

    for p, c in [(None, None)] + HALVING:
        row = []
        for m in MODELS:
            a, b = cell(coarse[m], p, c), cell(data[m], p, c)
            row.append(f"{a:.4f} -> {b:.4f}" + (f" ({a / b:.1f}x)" if b > 0 else ""))
        out.append(f"| {'all' if p is None else p + ' = ' + c} | " + " | ".join(row) + " |")
    row = [f"{coarse[m]['all']['p99']:.1e} -> {data[m]['all']['p99']:.1e}" for m in MODELS]
    out.append("| p99, all | " + " | ".join(row) + " |")
    return out


if __name__ == "__main__":
    main()
