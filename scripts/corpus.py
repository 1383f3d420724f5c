#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Runs the corpus (scripts/corpus.sh): build, info --json and compare per mesh; writes
results/corpus/MESH.json and results/corpus/README.md. A mesh whose build or compare fails is
listed with its error and the run goes on; the exit status is 1 when any failed."""
import argparse
import json
import os
import subprocess
import sys
import time

CLOSED = ["bear", "bull", "cheese", "dino", "elephant", "elk", "femur", "hand", "man",
          "fandisk_large", "knot2", "rotor_small", "anchor_dense", "couplingdown", "retinal",
          "blobby", "bones", "cow", "handle", "cactus", "eight", "sphere966"]
OPEN = ["mannequin-devil", "mushroom", "head", "elephant-with-holes", "lion", "holes",
        "cylinder_locally_refined", "oblong-shuffled", "blobby_3cc"]
DEFAULTS = ["bunny00", "armadillo", "refined_elephant", "knot1", "fandisk"]
VIEWS, SIZE = "0,3,6,11", "256x256"
# The targets at the defaults (closed meshes and the default models).
TARGET = {"primary_agreement": 0.9995, "primary_p99": 0.001, "normal_p90": 3.0,
          "secondary_agreement": 0.995, "secondary_p99": 0.005}


def run(cmd, log):
    t0 = time.monotonic()
    with open(log, "w") as f:
        p = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
    return p.returncode, time.monotonic() - t0


def tail(path, n=3):
    with open(path) as f:
        return " ".join(line.strip() for line in f.readlines()[-n:])


def one(args, name):
    mesh = os.path.join(args.meshes, name + ".off")
    work = os.path.join(args.work, name)
    os.makedirs(work, exist_ok=True)
    model = os.path.join(work, "model.ccr")
    rc, build_s = run([args.cuberelief, "build", mesh, "-o", model], os.path.join(work, "build.log"))
    if rc != 0:
        return {"mesh": name, "error": "build exit %d: %s" % (rc, tail(os.path.join(work, "build.log")))}
    info = json.loads(subprocess.run([args.cuberelief, "info", model, "--json"], check=True,
                                     capture_output=True, text=True).stdout)
    cmp_dir = os.path.join(work, "compare")
    rc, compare_s = run([args.cuberelief, "compare", mesh, "--model", model, "--views", VIEWS,
                         "--size", SIZE, "--no-html", "-o", cmp_dir], os.path.join(work, "compare.log"))
    if rc != 0:
        return {"mesh": name, "error": "compare exit %d: %s" % (rc, tail(os.path.join(work, "compare.log")))}
    with open(os.path.join(cmp_dir, "report.json")) as f:
        report = json.load(f)
    s = report["summary"]

    def kind(k):
        b = s[k]
        return {"hit_agreement": b["hit_agreement"], "rays": b["rays"],
                "relief_only": b["relief_only"], "reference_only": b["reference_only"],
                "position_p99": b["position_error"]["p99"],
                "normal_p90_deg": b["normal_error_deg"]["p90"],
                "samples_per_ray": b["samples_per_ray"]["mean"]}

    return {
        "mesh": name,
        "kind": "open" if name in OPEN else "closed" if name in CLOSED else "default",
        "faces": report["mesh"]["faces"],
        "boundary_edges": report["mesh"]["boundary_edges"],
        "mesh_bytes": report["mesh"]["geometry_bytes"],
        "grid_n": report["model"]["grid_n"],
        "surface": info["surface_choice"]["rule"],
        "surface_reason": info["surface_choice"]["reason"],
        "grid_reason": info["grid_choice"]["reason"],
        "grid_trials": info["grid_choice"]["trials"],
        "map_bytes": report["model"]["bytes"],
        "bytes": info["bytes"],
        "extra_layers": info["extra_layers"],
        "color_maps": info["color_maps"],
        "model_file_bytes": os.path.getsize(model),
        "build_seconds": build_s,
        "compare_seconds": compare_s,
        "gl_renderer": report["gl_renderer"],
        "views": VIEWS, "size": SIZE,
        "primary": kind("primary"),
        "reflected_same_rays": kind("reflected_same_rays"),
        "refracted_same_rays": kind("refracted_same_rays"),
    }


def mib(b):
    return "%.1f" % (b / 2**20)


def pct(v, d=3):
    return "-" if v is None else ("%." + str(d) + "f%%") % (100.0 * v)


def meets(r):
    p, rf, rr = r["primary"], r["reflected_same_rays"], r["refracted_same_rays"]
    return {
        "primary": p["hit_agreement"] >= TARGET["primary_agreement"] and (p["position_p99"] or 0) <= TARGET["primary_p99"]
        and (p["normal_p90_deg"] or 0) <= TARGET["normal_p90"],
        "reflected": rf["hit_agreement"] >= TARGET["secondary_agreement"] and (rf["position_p99"] or 0) <= TARGET["secondary_p99"],
        "refracted": rr["hit_agreement"] >= TARGET["secondary_agreement"] and (rr["position_p99"] or 0) <= TARGET["secondary_p99"],
    }


def readme(rows, out):
    lines = ["# The corpus at the default build options", "",
             "`scripts/corpus.sh` (regenerates this file): each mesh built with `cuberelief build MESH` "
             "(defaults: `--grid auto` by the error budget p99 0.05%% of the diagonal and 0.05%% of probe rays "
             "disagreeing, `--surface auto`, T = 64, K = 3), then `cuberelief compare MESH --model` on views "
             "%s at %s. Primary: all rays; reflected and refracted: the reference's own secondary rays "
             "traced by the relief search (\"same rays\"). p99: position error, fraction of the bounding-box "
             "diagonal. Bytes: the model's total (`info --json` `bytes.total`: maps, tables and skip tables, what "
             "a backend holds) and its ratio to the mesh's vertex positions and indices (12 bytes each, "
             "`bytes.mesh`); `results/storage/README.md` has the parts. Build: wall time of the whole `build` command. A mark after a row's "
             "figures: `P`, `R`, `T` where primary, reflected or refracted miss the issue's targets "
             "(closed and default meshes: agreement 99.95%%, p99 0.1%%, normal p90 3 deg; secondary 99.5%%, p99 0.5%%)." % (VIEWS, SIZE),
             ""]
    if rows and "gl_renderer" in rows[0]:
        lines += ["GL: %s. Machine: the project's 2-core VM." % rows[0]["gl_renderer"], ""]
    lines += ["| mesh | kind | faces | boundary edges | N | surface | model MiB | mesh MiB | model/mesh | build s | "
              "primary agreement | p99 | normal p90 | reflected agreement | p99 | refracted agreement | p99 | misses |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "error" in r:
            lines.append("| %s | | | | | | | | | | failed: %s | | | | | | | |" % (r["mesh"], r["error"][:120]))
            continue
        m = meets(r)
        miss = "".join(c for c, k in (("P", "primary"), ("R", "reflected"), ("T", "refracted")) if not m[k])
        p, rf, rr = r["primary"], r["reflected_same_rays"], r["refracted_same_rays"]
        total = r["bytes"]["total"]
        lines.append("| %s | %s | %d | %d | %d | %s | %s | %s | %.0f | %.1f | %s | %s | %.2f | %s | %s | %s | %s | %s |" % (
            r["mesh"], r["kind"], r["faces"], r["boundary_edges"], r["grid_n"], r["surface"],
            mib(total), mib(r["mesh_bytes"]), total / r["mesh_bytes"], r["build_seconds"], pct(p["hit_agreement"]),
            pct(p["position_p99"]), p["normal_p90_deg"] or 0.0, pct(rf["hit_agreement"], 2),
            pct(rf["position_p99"]), pct(rr["hit_agreement"], 2), pct(rr["position_p99"]), miss))
    lines += ["", "Surface rules and grid choices, as `build` gave them:", ""]
    for r in rows:
        if "error" not in r:
            lines.append("- **%s**: %s; grid: %s" % (r["mesh"], r["surface_reason"], r["grid_reason"]))
    with open(os.path.join(out, "README.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cuberelief", required=True)
    ap.add_argument("--meshes", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--table-only", action="store_true", help="rewrite README.md from the JSONs, run nothing")
    ap.add_argument("names", nargs="*", help="meshes to run (default: all)")
    a = ap.parse_args()
    names = [] if a.table_only else a.names or DEFAULTS + CLOSED + OPEN
    os.makedirs(a.out, exist_ok=True)
    failed = False
    for i, name in enumerate(names):
        print("[%d/%d] %s" % (i + 1, len(names), name), flush=True)
        r = one(a, name)
        failed |= "error" in r
        with open(os.path.join(a.out, name + ".json"), "w") as f:
            json.dump(r, f, indent=1)
            f.write("\n")
        if "error" in r:
            print("  failed: " + r["error"], flush=True)
        else:
            print("  N = %d %s, build %.1f s, primary %s p99 %s, reflected %s p99 %s" % (
                r["grid_n"], r["surface"], r["build_seconds"], pct(r["primary"]["hit_agreement"]),
                pct(r["primary"]["position_p99"]), pct(r["reflected_same_rays"]["hit_agreement"], 2),
                pct(r["reflected_same_rays"]["position_p99"])), flush=True)
    # The table covers every mesh with a JSON in the folder, in the corpus order.
    order = DEFAULTS + CLOSED + OPEN
    rows = []
    for name in order:
        path = os.path.join(a.out, name + ".json")
        if os.path.exists(path):
            with open(path) as f:
                rows.append(json.load(f))
    readme(rows, a.out)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
