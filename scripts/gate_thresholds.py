#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Re-derives the regression gate's thresholds from a measured run, by the rule its description
states, and rewrites the gate file (results/gate.json) keeping everything else:

    cuberelief gate results/gate.json -o OUT      # writes OUT/MODEL/report.json
    scripts/gate_thresholds.py results/gate.json OUT [--note TEXT]

Rule: positions and normals 25% above the measured value, rounded up to two significant digits;
hit agreement with 50% more disagreeing rays than measured, rounded down to five decimals
(0.9999 where all agreed); samples per ray 15% above, rounded up to two significant digits; the
model's bytes (report.json model.model_bytes.total, what a backend holds) 10% above, rounded up to
two significant digits. --only METRIC re-derives that metric alone (--samples-only and
--bytes-only: max_samples_per_ray and max_bytes_total)."""
import argparse
import json
import math
import os
import sys

KINDS = ["primary", "reflected_same_rays", "refracted_same_rays"]


def up2(v):
    if v <= 0:
        return 0.0
    e = math.floor(math.log10(v)) - 1
    return round(math.ceil(v / 10**e - 1e-9) * 10**e, 12)


def agreement(a):
    if a >= 1.0:
        return 0.9999
    return math.floor((1.0 - 1.5 * (1.0 - a)) * 1e5) / 1e5


def thresholds(summary, kind):
    b = summary[kind]
    t = {"min_hit_agreement": agreement(b["hit_agreement"]),
         "max_position_p99": up2(1.25 * b["position_error"]["p99"])}
    if kind == "primary":
        t["max_normal_p90_deg"] = up2(1.25 * b["normal_error_deg"]["p90"])
    t["max_samples_per_ray"] = up2(1.15 * b["samples_per_ray"]["mean"])
    return t


def bytes_threshold(model):
    return {"max_bytes_total": int(up2(1.1 * model["model_bytes"]["total"]))}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("gate")
    ap.add_argument("measured", help="the folder `cuberelief gate GATE -o FOLDER` wrote")
    ap.add_argument("--note", default="", help="appended to the description")
    ap.add_argument("--samples-only", action="store_true",
                    help="re-derive max_samples_per_ray alone, keeping the accuracy thresholds "
                         "(a change of the search's speed, not of what it finds)")
    ap.add_argument("--bytes-only", action="store_true",
                    help="re-derive the model's max_bytes_total alone, keeping the ray thresholds "
                         "(a change of the representation's size, not of what it finds)")
    ap.add_argument("--only", action="append", default=[], metavar="METRIC",
                    help="re-derive this metric alone (repeatable), e.g. max_normal_p90_deg")
    a = ap.parse_args()
    only = set(a.only) | ({"max_samples_per_ray"} if a.samples_only else set()) | \
        ({"max_bytes_total"} if a.bytes_only else set())
    with open(a.gate) as f:
        gate = json.load(f)
    for m in gate["models"]:
        path = os.path.join(a.measured, m["name"], "report.json")
        if not os.path.exists(path):
            sys.exit("gate_thresholds: %s: no measured report (run cuberelief gate -o %s first)" % (path, a.measured))
        with open(path) as f:
            report = json.load(f)
        new = {k: thresholds(report["summary"], k) for k in KINDS}
        new["model"] = bytes_threshold(report["model"])
        if not only:
            m["thresholds"] = new
            continue
        for kind, metrics in new.items():
            for metric, value in metrics.items():
                if metric in only:
                    m["thresholds"].setdefault(kind, {})[metric] = value
    if a.note:
        gate["description"] = gate["description"].rstrip() + " " + a.note
    # One model per line block, as the file is written by hand.
    lines = ["{"]
    for k in gate:
        if k != "models":
            lines.append("  %s: %s," % (json.dumps(k), json.dumps(gate[k])))
    lines.append('  "models": [')
    for i, m in enumerate(gate["models"]):
        head = {k: v for k, v in m.items() if k != "thresholds"}
        body = ",\n".join("       %s: %s" % (json.dumps(k), json.dumps(v)) for k, v in m["thresholds"].items())
        lines.append("    " + json.dumps(head)[:-1] + ',\n     "thresholds": {\n' + body + "}}" +
                     ("," if i + 1 < len(gate["models"]) else ""))
    lines += ["  ]", "}"]
    with open(a.gate, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
