# SPDX-License-Identifier: MIT
"""Tables of results/mesh_render/README.md from measure.sh's outputs: summarize.py SCRATCH HERE."""
import json
import os
import sys

scratch, here = sys.argv[1], sys.argv[2]
modes = ["raycast", "0", "1", "2", "3"]
print("render, view 6, 512x512: primary seconds (wall of the trace call, best of 2) / groups drawn")
print("| model | " + " | ".join("ray-cast" if m == "raycast" else f"mesh L{m}" for m in modes) + " |")
print("|---" * (len(modes) + 1) + "|")
for model in ["bunny00", "armadillo", "refined_elephant", "knot1", "fandisk"]:
    cells = []
    for m in modes:
        runs = []
        for run in (1, 2):
            path = os.path.join(scratch, f"render_{model}_{m}_{run}", "stats.json")
            if os.path.exists(path):
                runs.append(json.load(open(path)))
        if not runs:
            cells.append("-")
            continue
        best = min(runs, key=lambda s: s["kinds"]["primary"]["seconds"])
        cell = "%.3f s" % best["kinds"]["primary"]["seconds"]
        if "mesh" in best:
            cell += " / %dk" % round(best["mesh"]["groups"] / 1000)
        cells.append(cell)
    print(f"| {model} | " + " | ".join(cells) + " |")
print()
print("compare bunny00, views 0, 6, 13, 256x256")
kinds = ["primary", "reflected", "refracted"]
print("| relief side | " + " | ".join(f"{k} agreement | {k} pos p99" for k in kinds) + " | primary relief rays/s |")
print("|---" * (2 * len(kinds) + 2) + "|")
for m in modes:
    path = os.path.join(here, f"bunny00_{m}", "report.json")
    if not os.path.exists(path):
        continue
    r = json.load(open(path))
    s = r["summary"]
    name = "ray-cast" if r.get("relief_mode") == "raycast" else f"mesh L{r['mesh_lod']} ({r['mesh_level_size']}^2)"
    cells = []
    for k in kinds:
        p99 = s[k]["position_error"]["p99"]
        cells += ["%.3f%%" % (100 * s[k]["hit_agreement"]), "-" if p99 is None else "%.4f%%" % (100 * p99)]
    rate = s["primary"]["relief_rays_per_second"]
    print(f"| {name} | " + " | ".join(cells) + " | %.3g |" % rate)
