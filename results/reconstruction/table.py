#!/usr/bin/python3
# SPDX-License-Identifier: MIT
# The Markdown table of README.md from the JSON files beside it (`cuberelief extract --all-levels`).
import json
import pathlib
import sys

# table.py [--dir SUBDIR] [MODEL...]: SUBDIR holds another run's JSON files (no_border_groups/: the
# figures from before the border groups, `extract --no-border-groups`).
here = pathlib.Path(__file__).parent
args = sys.argv[1:]
if args[:1] == ["--dir"]:
    here, args = here / args[1], args[2:]
models = args or ["bunny00", "armadillo", "refined_elephant", "knot1", "fandisk"]


def fmt(v):
    return "—" if v is None else f"{v:.1e}"


print("| model | LOD | size | vertices | faces | fold quads | cracks (of boundary edges) | max crack (texels) "
      "| vertices → original mean / p99 / max | surface → original p99 / max "
      "| original → reconstruction mean / p99 / max | time (s) |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for m in models:
    j = json.loads((here / f"{m}.json").read_text())
    for lv in j["levels"]:
        t, s, f, c = lv["to_original"], lv["surface_to_original"], lv["from_original"], lv["cracks"]
        print(f"| {m} | {lv['level']} | {lv['size']} | {lv['vertices']:,} | {lv['faces']:,} | {lv['fold_quads']:,} "
              f"| {c['cracks']:,} ({c['boundary_edges']:,}) | {c['max_texels']:.1f} "
              f"| {fmt(t['mean'])} / {fmt(t['p99'])} / {fmt(t['max'])} | {fmt(s['p99'])} / {fmt(s['max'])} "
              f"| {fmt(f['mean'])} / {fmt(f['p99'])} / {fmt(f['max'])} "
              f"| {lv['seconds']:.2f} + {lv['measure_seconds']:.2f} |")
