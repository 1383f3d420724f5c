#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Tables and plots of a cuberelief_bench run (--benchmark_format=json).

    /usr/bin/python3 scripts/bench_report.py results/bench/bench.json -o results/bench

Writes OUT/rays_vs_faces.png and OUT/rays_per_kind.png (matplotlib), and the tables (rays/s per
backend, ray kind, model and size with the relief/Embree ratio per row; the issue's aims as
measured figures; the linear search against the skip search; ns per sample per projection kind;
relief time three ways; construction; memory; the relief geometry inside Embree and the
instanced scene) between the markers
<!-- bench_report:begin --> and <!-- bench_report:end --> of OUT/README.md, leaving the text around
them as it is (the markers are appended when missing). --stdout prints the tables instead.

A run of the GPU bundle (scripts/gpu-bundle.sh, README "On a GPU") into results/gpu:

    /usr/bin/python3 scripts/bench_report.py OUT/bench.json -o results/gpu \
        --baseline results/bench/bench.json --compare OUT/compare.json \
        --gl-tests OUT/gl_tests.json --summary OUT/summary.json

--baseline puts another run's figures (results/bench/bench.json: llvmpipe on this project's 2-core
machine) beside each row both runs have, with the ratios; --compare adds the compare's agreement
with Embree per ray kind (--compare-baseline: another compare's beside it); --gl-tests the GL
tests that passed, failed and were skipped; --summary the bundle run's steps and the GL tests it
left out. A bench.json cut short (a run stopped by its time limit) is read up to its last whole
benchmark, and the report says so.
"""
import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

BEGIN = "<!-- bench_report:begin -->"
END = "<!-- bench_report:end -->"
KINDS = ["primary", "reflected", "refracted"]
MODEL_ORDER = ["bunny00", "bunny00_sub1", "bunny00_sub2", "bunny00_sub3"]
# The search's speed aims, as figures of one run.
AIM_OUTPUT_SENSITIVITY = 0.9  # relief rays/s on the largest model / on bunny00
AIM_SAMPLES_PER_HIT = {"primary": 8.0, "reflected": 10.0, "refracted": 10.0}
# Relief GPU compute / Embree's best call: (models, sizes, kinds, aim).
AIM_RATIOS = [(["bunny00"], ["512", "1024"], ["primary"], 0.25),
              (["bunny00"], ["512", "1024"], ["reflected", "refracted"], 0.5),
              (["bunny00_sub2", "bunny00_sub3"], ["512", "1024"], ["reflected", "refracted"], 1.0)]
AIM_SAMPLES_PER_SECOND = 3.0  # the search's samples/s, after / before
AIM_BUILD_SECONDS = 1.5  # the whole build command of the 1.2M-face model (results/construction)
# The relief geometry's aims: relief inside Embree (its best call) / Embree's best call on the triangles, by
# (models, kinds, aim), every size; and the instanced scene's relief bytes / triangle bytes.
AIM_RELIEF_EMBREE = [(["bunny00_sub3"], ["reflected", "refracted"], 1.0)]
AIM_SCENE_MEMORY = 0.1
CALLS = ["rtcIntersect1", "rtcIntersect16", "rtcIntersect1M"]
PARITY_MODEL = "bunny00_sub2"
BEFORE_SIZE = "512"  # the linear search's rows (-linear) run at this size
PROJECTIONS = ["perspective", "axial", "planar", "parallel"]
# Rates: rays per second of wall time (the headline), and per second of the process's CPU time
# (all its threads), which the other work on a shared machine slows far less.
WALL = "rays_per_second"
CPU = "rays_per_cpu_second"


def parse_bench_json(text):
    """Google Benchmark's JSON, or the part of it before the benchmark a stopped run was writing:
    (data, whether it was cut)."""
    try:
        return json.loads(text), False
    except ValueError:
        cut = text.rfind("\n    }")
        while cut > 0:
            try:
                return json.loads(text[:cut + 6] + "\n  ]\n}"), True
            except ValueError:
                cut = text.rfind("\n    }", 0, cut)
        raise


def load(path):
    with open(path) as f:
        data, cut = parse_bench_json(f.read())
    if cut:
        print(f"bench_report.py: {path} was cut short; read up to its last whole benchmark",
              file=sys.stderr)
        data.setdefault("context", {})["cut_short"] = True
    rows, spread = {}, {}
    for b in data.get("benchmarks", []):
        if b.get("run_type", "iteration") != "iteration":
            continue
        # Drop Google Benchmark's suffixes (min_time:..., real_time, manual_time, iterations:...).
        parts = [p for p in b["name"].split("/") if ":" not in p and p not in ("real_time", "manual_time")]
        name = "/".join(parts)
        # With --benchmark_repetitions, the fastest repetition: on a machine shared with other
        # work, interference only ever slows a run down.
        if ok(b):
            times = spread.setdefault(name, [])
            times.append(b["real_time"])
        if name not in rows or (ok(b) and (not ok(rows[name]) or
                                           b["real_time"] < rows[name]["real_time"])):
            rows[name] = b
    for name, times in spread.items():
        rows[name]["repetitions"] = len(times)
        rows[name]["slowest_over_fastest"] = max(times) / min(times)
    return data.get("context", {}), rows


def seconds(b):
    scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b.get("time_unit", "ns")]
    return b["real_time"] * scale


def ok(b):
    return b is not None and not b.get("error_occurred", False)


def models_in(rows):
    found = {k.split("/")[1] for k in rows if k.startswith(("relief/", "embree/"))}
    ordered = [m for m in MODEL_ORDER if m in found]
    return ordered + sorted(found - set(ordered))


def pixels(size):
    w, _, h = size.partition("x")
    return int(w) * int(h or w)


def sizes_in(rows):
    """The image sizes of the ray rows, as their names give them ("512", "1920x1080")."""
    return sorted({k.split("/")[-1] for k in rows if k.startswith(("relief/", "embree/"))},
                  key=lambda s: (pixels(s), s))


def faces_of(rows, model):
    for k, b in rows.items():
        if f"/{model}/" in k + "/" and "faces" in b:
            return int(b["faces"])
    return 0


def embree_best(rows, model, kind, size, key=WALL):
    """The fastest Embree call of the row by `key`: (rate, call, benchmark)."""
    best = (0.0, "-", None)
    for call in ["rtcIntersect1", "rtcIntersect16", "rtcIntersect1M"]:
        b = rows.get(f"embree/{model}/{kind}/{call}/{size}")
        if ok(b) and b.get(key, 0.0) > best[0]:
            best = (b[key], call, b)
    return best


def relief_embree_best(rows, model, kind, size, key=WALL):
    """The fastest call of the relief geometry inside Embree by `key`: (rate, call, benchmark)."""
    best = (0.0, "-", None)
    for call in CALLS:
        b = rows.get(f"relief/{model}/{kind}/embree-{call}/{size}")
        if ok(b) and b.get(key, 0.0) > best[0]:
            best = (b[key], call, b)
    return best


def relief(rows, model, kind, path, size):
    b = rows.get(f"relief/{model}/{kind}/{path}/{size}")
    return b if ok(b) else None


def rate(b, key=WALL):
    return b.get(key, 0.0) if b else 0.0


def fmt_rate(v):
    if not v:
        return "-"
    return f"{v / 1e6:.2f} M" if v >= 1e5 else f"{v / 1e3:.1f} K"


def fmt_ratio(a, b):
    return f"{a / b:.2f}" if a and b else "-"


def fmt_bytes(v):
    for unit in ["B", "KiB", "MiB", "GiB"]:
        if abs(v) < 1024 or unit == "GiB":
            return f"{v:.0f} {unit}" if unit == "B" else f"{v:.1f} {unit}"
        v /= 1024.0
    return ""


def fmt_faces(n):
    return f"{n / 1e6:.2f}M" if n >= 1e6 else f"{n / 1e3:.1f}K"


def pass_fail(value, aim, above=True):
    if value is None:
        return "not measured"
    met = value >= aim if above else value <= aim
    return "met" if met else "**not met**"


def throughput_table(rows):
    out = [
        "| model | faces | ray kind | size | rays | relief GPU compute | samples/ray | relief hits |"
        " relief GPU fragment | relief CPU | Embree best (call) | Embree hits | relief/Embree |"
        " relief GPU per CPU-s | Embree best per CPU-s | relief/Embree per CPU-s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for model in models_in(rows):
        faces = fmt_faces(faces_of(rows, model))
        for kind in KINDS:
            for size in sizes_in(rows):
                gpu = relief(rows, model, kind, "gpu-compute", size)
                frag = relief(rows, model, kind, "gpu-fragment", size)
                cpu = relief(rows, model, kind, "cpu", size)
                e_rate, e_call, e = embree_best(rows, model, kind, size)
                if not gpu and not e:
                    continue
                rays = int((gpu or e)["rays"])
                spr = f"{gpu['samples_per_ray']:.1f}" if gpu else "-"
                if frag:
                    spr += f" (fragment {frag['samples_per_ray']:.1f})"
                cells = [model, faces, kind, str(size), f"{rays:,}", fmt_rate(rate(gpu)), spr,
                         f"{100 * gpu['hit_fraction']:.2f}%" if gpu else "-",
                         fmt_rate(rate(frag)), fmt_rate(rate(cpu)),
                         f"{fmt_rate(e_rate)} ({e_call})" if e else "-",
                         f"{100 * e['hit_fraction']:.2f}%" if e else "-",
                         fmt_ratio(rate(gpu), e_rate), fmt_rate(rate(gpu, CPU)),
                         fmt_rate(embree_best(rows, model, kind, size, CPU)[0]),
                         fmt_ratio(rate(gpu, CPU), embree_best(rows, model, kind, size, CPU)[0])]
                out.append("| " + " | ".join(cells) + " |")
    return out


def calls_table(rows, name, best_of):
    """Rays/s of each Embree call per model, kind and size: `name(model, kind, call, size)` is the
    row's name, `best_of(model, kind, size)` the best call's (rate, call)."""
    out = ["| model | ray kind | size | rtcIntersect1 | rtcIntersect16 | rtcIntersect1M | best |",
           "|---|---|---|---|---|---|---|"]
    for model in models_in(rows):
        for kind in KINDS:
            for size in sizes_in(rows):
                cells = [fmt_rate(rate(rows.get(name(model, kind, call, size))))
                         if ok(rows.get(name(model, kind, call, size))) else "-" for call in CALLS]
                if cells == ["-"] * 3:
                    continue
                best = best_of(model, kind, size)[1]
                out.append(f"| {model} | {kind} | {size} | " + " | ".join(cells) + f" | {best} |")
    return out


def embree_calls_table(rows):
    return calls_table(rows, lambda m, k, c, s: f"embree/{m}/{k}/{c}/{s}",
                       lambda m, k, s: embree_best(rows, m, k, s))


def aims(rows, key):
    """The search's speed aims as measured figures, one line per aim, model and size."""
    models = models_in(rows)
    out = []
    if not models:
        return out
    small, large = models[0], models[-1]
    out += [f"Relief GPU compute / Embree's best call; aims: " + "; ".join(
        f"{', '.join(m)} {', '.join(k)} >= {aim}" for m, _, k, aim in AIM_RATIOS) + ".", "",
        "| model | ray kind | size | relief | Embree best | relief/Embree | aim |",
        "|---|---|---|---|---|---|---|"]
    for model in models:
        for kind in KINDS:
            for size in sizes_in(rows):
                r = rate(relief(rows, model, kind, "gpu-compute", size), key)
                e, call, _ = embree_best(rows, model, kind, size, key)
                if not r and not e:
                    continue
                aim = next((a for ms, ss, ks, a in AIM_RATIOS
                            if model in ms and size in ss and kind in ks), None)
                verdict = pass_fail(r / e if r and e else None, aim) if aim else "-"
                out.append(f"| {model} | {kind} | {size} | {fmt_rate(r)} | {fmt_rate(e)} ({call}) |"
                           f" {fmt_ratio(r, e)} | {verdict} |")
    out += ["", f"Output-sensitivity: rays/s on {large} ({fmt_faces(faces_of(rows, large))} faces) /"
            f" on {small} ({fmt_faces(faces_of(rows, small))} faces); aim: relief >="
            f" {AIM_OUTPUT_SENSITIVITY}.", "",
            "| ray kind | size | relief | Embree best | relief aim |", "|---|---|---|---|---|"]
    for kind in KINDS:
        for size in sizes_in(rows):
            r = (rate(relief(rows, large, kind, "gpu-compute", size), key),
                 rate(relief(rows, small, kind, "gpu-compute", size), key))
            e = (embree_best(rows, large, kind, size, key)[0],
                 embree_best(rows, small, kind, size, key)[0])
            rr = r[0] / r[1] if all(r) else None
            out.append(f"| {kind} | {size} | {fmt_ratio(*r)} | {fmt_ratio(*e)} |"
                       f" {pass_fail(rr, AIM_OUTPUT_SENSITIVITY)} |")
    return out


def samples_aims(rows):
    """Samples per hitting ray against the aims, per model, kind and size (the relief GPU compute
    path; the same search on the CPU takes the same samples)."""
    out = ["| model | ray kind | size | samples per ray | per hitting ray | per missing ray | aim |",
           "|---|---|---|---|---|---|---|"]
    for model in models_in(rows):
        for kind in KINDS:
            for size in sizes_in(rows):
                b = relief(rows, model, kind, "gpu-compute", size)
                if not b:
                    continue
                aim = AIM_SAMPLES_PER_HIT[kind]
                out.append(f"| {model} | {kind} | {size} | {b['samples_per_ray']:.2f} |"
                           f" {b['samples_per_hit']:.2f} | {b['samples_per_miss']:.2f} |"
                           f" <= {aim:g}: {pass_fail(b['samples_per_hit'], aim, above=False)} |")
    return out


def before_after_table(rows):
    """The linear search (before) and the skip search (after) on the same rays, same run."""
    out = ["| model | ray kind | backend | before: rays/s | after: rays/s | after / before |"
           " samples per ray | samples per hitting ray | search samples/s, before -> after |",
           "|---|---|---|---|---|---|---|---|---|"]
    for model in models_in(rows):
        for kind in KINDS:
            for path in ["gpu-compute", "gpu-fragment", "cpu"]:
                old = relief(rows, model, kind, path + "-linear", BEFORE_SIZE)
                new = relief(rows, model, kind, path, BEFORE_SIZE)
                if not old or not new:
                    continue
                sps = [rate(b) * b["samples_per_ray"] for b in (old, new)]
                out.append(
                    f"| {model} | {kind} | {path} | {fmt_rate(rate(old))} | {fmt_rate(rate(new))} |"
                    f" {fmt_ratio(rate(new), rate(old))} |"
                    f" {old['samples_per_ray']:.1f} -> {new['samples_per_ray']:.2f} |"
                    f" {old['samples_per_hit']:.1f} -> {new['samples_per_hit']:.2f} |"
                    f" {fmt_rate(sps[0])} -> {fmt_rate(sps[1])} |")
    return out


def sample_table(rows):
    """ns per sample of the skip search's sample alone, per projection kind."""
    out = ["| model | projection | G cells of the kind | CPU, one core | GPU |"
           " samples/s, CPU core | samples/s, GPU |", "|---|---|---|---|---|---|---|"]
    for model in models_in(rows):
        for kind in PROJECTIONS:
            cpu = rows.get(f"sample/{model}/{kind}/cpu")
            gpu = rows.get(f"sample/{model}/{kind}/gpu")
            if not ok(cpu) and not ok(gpu):
                continue
            ns = [b["ns_per_sample"] if ok(b) else None for b in (cpu, gpu)]
            cells = int((cpu if ok(cpu) else gpu)["cells_of_kind"])
            out.append(f"| {model} | {kind} | {cells} |" +
                       "".join(f" {v:.1f} ns |" if v else " - |" for v in ns) +
                       "".join(f" {fmt_rate(1e9 / v)} |" if v else " - |" for v in ns))
    return out


def construction_aim(rows):
    b = rows.get(f"construction/total/{PARITY_MODEL}/cpu")
    if not ok(b):
        return []
    return [f"Construction of {PARITY_MODEL} (whole --grid auto build, CPU sampler, fastest"
            f" repetition, the mesh in memory): {seconds(b):.2f} s. The whole `cuberelief build`"
            f" command, reading and checking the file included: results/construction/README.md"
            f" (aim {AIM_BUILD_SECONDS} s)."]


def timing_table(rows):
    out = ["| model | ray kind | path | size | wall (trace call) | device (dispatch/draw to fence) |"
           " GL timer query | wall rays/s | device rays/s | transfers share of wall |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for model in models_in(rows):
        for kind in KINDS:
            for path in ["gpu-compute", "gpu-fragment"]:
                for size in sizes_in(rows):
                    b = relief(rows, model, kind, path, size)
                    if not b:
                        continue
                    wall, dev, timer = b["trace_wall_ms"], b["device_ms"], b["gpu_timer_ms"]
                    out.append(
                        f"| {model} | {kind} | {path} | {size} | {wall:.1f} ms | {dev:.1f} ms |"
                        f" {timer:.3f} ms | {fmt_rate(rate(b))} |"
                        f" {fmt_rate(b['device_rays_per_second'])} |"
                        f" {100 * (1 - dev / wall):.1f}% |")
    return out


def construction_table(rows):
    out = ["| model | faces | N | G cells | domain faces | cells | sampling, CPU (K = 3) |"
           " sampling, GPU (K = 1) | Embree BVH | total, CPU sampler | total, GPU sampler |"
           " skip tables (at load) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    names = sorted({k.split("/")[2] for k in rows if k.startswith("construction/cells/")},
                   key=lambda m: (MODEL_ORDER.index(m) if m in MODEL_ORDER else 99, m))
    for m in names:
        def t(key):
            b = rows.get(f"construction/{key}")
            return f"{seconds(b):.3f} s" if ok(b) else "-"
        c = rows[f"construction/cells/{m}"]
        out.append(f"| {m} | {fmt_faces(c['faces'])} | {int(c['N'])} | {int(c['G_cells'])} |"
                   f" {int(c['domain_faces'])} | {t(f'cells/{m}')} | {t(f'sampling/{m}/cpu')} |"
                   f" {t(f'sampling/{m}/gpu')} | {t(f'embree_scene/{m}')} | {t(f'total/{m}/cpu')} |"
                   f" {t(f'total/{m}/gpu')} | {t(f'skip_tables/{m}')} |")
    return out


def memory_table(rows):
    out = ["| model | faces | N | mesh (vertices + indices) | maps | tables | skip tables |"
           " model total | total/mesh | relief on the GPU | Embree (buffers + BVH) | Embree BVH |"
           " BVH/mesh |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    names = [k.split("/")[1] for k in rows if k.startswith("memory/")]
    names.sort(key=lambda m: (MODEL_ORDER.index(m) if m in MODEL_ORDER else 99, m))
    for m in names:
        b = rows[f"memory/{m}"]
        if not ok(b):
            continue
        if "bytes_total" in b:  # model_bytes.h's parts
            parts = (f" {fmt_bytes(b['bytes_maps'])} | {fmt_bytes(b['bytes_tables'])} |"
                     f" {fmt_bytes(b['bytes_skip'])} | {fmt_bytes(b['bytes_total'])} |"
                     f" {b['total_over_mesh']:.2f} |")
        else:  # a run before them: the representation without the skip tables, as one figure
            parts = (f" {fmt_bytes(b['map_bytes'])} | - | {fmt_bytes(b.get('skip_table_bytes', 0))}"
                     f" | {fmt_bytes(b['representation_bytes'])} (no skip) |"
                     f" {b['representation_over_mesh']:.2f} (no skip) |")
        out.append(f"| {m} | {fmt_faces(b['faces'])} | {int(b['N'])} | {fmt_bytes(b['mesh_bytes'])} |"
                   + parts +
                   f" {fmt_bytes(b['relief_gpu_bytes'])} |"
                   f" {fmt_bytes(b['embree_bytes'])} |"
                   f" {fmt_bytes(b['embree_bvh_bytes'])} | {b['embree_bvh_over_mesh']:.2f} |")
    return out


def context_lines(context, rows):
    keys = ["date", "host_name", "cpu", "cpu_isa", "threads", "embree", "gl_renderer", "gl_version",
            "gl_device", "llvmpipe_threads", "view", "relief_time", "matrix"]
    lines = [f"- `{k}`: {context[k]}" for k in keys if k in context]
    if context.get("cut_short"):
        lines.append("- **the run was cut short** (stopped by its time limit): the rows are those"
                     " it finished")
    if "load_avg" in context:
        lines.append("- `load_avg` at the start (1, 5, 15 min): " +
                     ", ".join(f"{v:.2f}" for v in context["load_avg"]))
    reps = sorted(b["repetitions"] for b in rows.values() if "repetitions" in b)
    if reps and reps[-1] > 1:
        ratios = sorted(b["slowest_over_fastest"] for b in rows.values() if "repetitions" in b)
        lines.append(f"- repetitions: {reps[-1]}, the fastest of each benchmark kept; slowest /"
                     f" fastest repetition: median {ratios[len(ratios) // 2]:.2f}, max"
                     f" {ratios[-1]:.2f}")
    return lines


def relief_embree_table(rows, key):
    """The relief geometry inside Embree (best call) beside Embree on the triangles and
    the relief GPU backend, on the same rays, with the aims."""
    out = [f"Relief inside Embree (its best call) / Embree on the triangles (its best call); aim: " +
           "; ".join(f"{', '.join(m)} {', '.join(k)} >= {a}" for m, k, a in AIM_RELIEF_EMBREE) + ".",
           "", "| model | faces | ray kind | size | rays | relief in Embree (call) | hits |"
           " Embree best (call) | hits | relief-embree/Embree | relief GPU compute |"
           " relief-embree/relief GPU | aim |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for model in models_in(rows):
        for kind in KINDS:
            for size in sizes_in(rows):
                r, r_call, rb = relief_embree_best(rows, model, kind, size, key)
                if not rb:
                    continue
                e, e_call, eb = embree_best(rows, model, kind, size, key)
                g = rate(relief(rows, model, kind, "gpu-compute", size), key)
                aim = next((a for ms, ks, a in AIM_RELIEF_EMBREE if model in ms and kind in ks), None)
                verdict = f">= {aim:g}: {pass_fail(r / e if e else None, aim)}" if aim else "-"
                out.append(
                    f"| {model} | {fmt_faces(faces_of(rows, model))} | {kind} | {size} |"
                    f" {int(rb['rays']):,} | {fmt_rate(r)} ({r_call}) |"
                    f" {100 * rb['hit_fraction']:.2f}% |"
                    f" {fmt_rate(e)} ({e_call}) |" +
                    (f" {100 * eb['hit_fraction']:.2f}% |" if eb else " - |") +
                    f" {fmt_ratio(r, e)} | {fmt_rate(g)} | {fmt_ratio(r, g)} | {verdict} |")
    return out


def relief_embree_calls_table(rows):
    return calls_table(rows, lambda m, k, c, s: f"relief/{m}/{k}/embree-{c}/{s}",
                       lambda m, k, s: relief_embree_best(rows, m, k, s))


def scene_rows(rows):
    """{(scene, kind, size): {side: {call: benchmark}}} of the scene/ rows."""
    found = {}
    for k, b in rows.items():
        parts = k.split("/")
        if parts[0] != "scene" or len(parts) != 6 or not ok(b):
            continue
        _, scene, side, kind, call, size = parts
        found.setdefault((scene, kind, size), {}).setdefault(side, {})[call] = b
    return found


def best_of(calls, key):
    best = (0.0, "-", None)
    for call, b in calls.items():
        if b.get(key, 0.0) > best[0]:
            best = (b[key], call, b)
    return best


def scene_table(rows):
    """The instanced scene: instances of one model as relief user geometry against the same instances
    of its triangles: rays/s of each (best call) and memory of each."""
    found = scene_rows(rows)
    if not found:
        return []
    out = ["| scene | instances | faces in the scene | ray kind | size | rays | relief in Embree"
           " (call) | hits | Embree triangles (call) | hits | relief/triangles |"
           " per CPU-s: relief | triangles | relief/triangles |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    memory = None
    for (scene, kind, size) in sorted(found, key=lambda k: (k[0], KINDS.index(k[1]) if k[1] in KINDS else 9, k[2])):
        sides = found[(scene, kind, size)]
        r, r_call, rb = best_of(sides.get("relief-embree", {}), WALL)
        e, e_call, eb = best_of(sides.get("embree", {}), WALL)
        rc = best_of(sides.get("relief-embree", {}), CPU)[0]
        ec = best_of(sides.get("embree", {}), CPU)[0]
        any_b = rb or eb
        memory = memory or any_b
        out.append(f"| {scene} | {int(any_b['instances'])} | {fmt_faces(any_b['scene_faces'])} |"
                   f" {kind} | {size} | {int(any_b['rays']):,} | {fmt_rate(r)} ({r_call}) |" +
                   (f" {100 * rb['hit_fraction']:.2f}% |" if rb else " - |") +
                   f" {fmt_rate(e)} ({e_call}) |" +
                   (f" {100 * eb['hit_fraction']:.2f}% |" if eb else " - |") +
                   f" {fmt_ratio(r, e)} | {fmt_rate(rc)} | {fmt_rate(ec)} | {fmt_ratio(rc, ec)} |")
    m = memory
    ratio = m["relief_over_triangle_bytes"]
    out += ["", f"Memory of the scene (every instance shares its side's one object scene); aim: relief"
            f" <= {AIM_SCENE_MEMORY:g} of the triangles: {pass_fail(ratio, AIM_SCENE_MEMORY, above=False)}"
            f" ({ratio:.2f}).", "",
            "| side | held by the host | Embree (object BVH + buffers, top-level instances) | total |",
            "|---|---|---|---|",
            f"| triangles | mesh vertices + indices {fmt_bytes(m['triangle_mesh_bytes'])} |"
            f" {fmt_bytes(m['triangle_embree_bytes'])} (of which instances"
            f" {fmt_bytes(m['triangle_top_bytes'])}) | {fmt_bytes(m['triangle_bytes'])} |",
            f"| relief (N = {int(m['N'])}) | representation {fmt_bytes(m['relief_representation_bytes'])}"
            f" (maps {fmt_bytes(m['relief_map_bytes'])}) + skip tables"
            f" {fmt_bytes(m['relief_skip_bytes'])} | {fmt_bytes(m['relief_embree_bytes'])} (of which"
            f" instances {fmt_bytes(m['relief_top_bytes'])}) | {fmt_bytes(m['relief_bytes'])} |"]
    return out


def ray_rows(rows):
    return [k for k in rows if k.startswith(("relief/", "embree/")) and ok(rows[k])]


def baseline_tables(rows, context, base, base_context, base_source):
    """This run beside another one (--baseline) on the rows both have."""
    def who(c):
        return (f"{c.get('gl_renderer', '?')}; {c.get('cpu', '?')}, {c.get('threads', '?')} threads"
                f" ({c.get('embree', 'Embree ?')})")
    out = [f"This run: {who(context)}.", f"Baseline (`{base_source}`): {who(base_context)}.", "",
           "Relief GPU compute and Embree's best call per row; \"x\" is this run's rays/s over the"
           " baseline's; relief/Embree within each run (Embree on each machine's own cores).", "",
           "| model | ray kind | size | relief: this run | baseline | x | Embree best: this run |"
           " baseline | x | relief/Embree: this run | baseline |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for model in models_in(rows):
        for kind in KINDS:
            for size in sizes_in(rows):
                r = rate(relief(rows, model, kind, "gpu-compute", size))
                rb = rate(relief(base, model, kind, "gpu-compute", size))
                e = embree_best(rows, model, kind, size)[0]
                eb = embree_best(base, model, kind, size)[0]
                if not (r or e) or not (rb or eb):
                    continue
                out.append(f"| {model} | {kind} | {size} | {fmt_rate(r)} | {fmt_rate(rb)} |"
                           f" {fmt_ratio(r, rb)} | {fmt_rate(e)} | {fmt_rate(eb)} |"
                           f" {fmt_ratio(e, eb)} | {fmt_ratio(r, e)} | {fmt_ratio(rb, eb)} |")
    both = [k for k in ray_rows(rows) if ok(base.get(k))]
    out += ["", f"Every ray row both runs have ({len(both)}), rays/s:", "",
            "| row | this run | baseline | x | samples/ray, this run | baseline |",
            "|---|---|---|---|---|---|"]
    for k in both:
        a, b = rows[k], base[k]
        spr = [f"{x['samples_per_ray']:.2f}" if "samples_per_ray" in x else "-" for x in (a, b)]
        out.append(f"| `{k}` | {fmt_rate(rate(a))} | {fmt_rate(rate(b))} |"
                   f" {fmt_ratio(rate(a), rate(b))} | {spr[0]} | {spr[1]} |")
    samples = [k for k in rows if k.startswith("sample/") and ok(rows[k]) and ok(base.get(k))]
    if samples:
        out += ["", "ns per sample (`sample/`), and the baseline's over this run's:", "",
                "| row | this run | baseline | baseline / this run |", "|---|---|---|---|"]
        for k in samples:
            a, b = rows[k]["ns_per_sample"], base[k]["ns_per_sample"]
            out.append(f"| `{k}` | {a:.2f} ns | {b:.2f} ns | {fmt_ratio(b, a)} |")
    only = sorted(set(ray_rows(rows)) - set(both))
    if only:
        out += ["", f"Rows of this run the baseline lacks: {len(only)}."]
    return out


def fmt_pct(v, digits=3):
    return "-" if v is None else f"{100 * v:.{digits}f}%"


def fmt_num(v, fmt):
    return "-" if v is None else format(v, fmt)


def compare_tables(report, base=None, base_source=None):
    """A compare's report.json (README "report.json"): agreement with Embree per ray kind."""
    m = report.get("model", {})
    size = report.get("size", ["?", "?"])
    out = [f"`cuberelief compare` of {os.path.basename(str(report.get('mesh', {}).get('path', '?')))}"
           f" ({report.get('mesh', {}).get('faces', '?')} faces), {len(report.get('views', []))}"
           f" views at {size[0]} x {size[1]}, relief backend {report.get('relief_backend', '?')} on"
           f" {report.get('gl_renderer', '?')} ({report.get('gl_version', '?')}); model N ="
           f" {m.get('grid_n', '?')} ({m.get('grid_reason', '?')}), T = {m.get('texture_size', '?')},"
           f" {m.get('g_cells', '?')} G cells. Position errors are fractions of the bounding-box"
           f" diagonal, over the rays both backends hit.", "",
           "| ray kind | rays | hit agreement | relief only | Embree only | position p50 | p99 |"
           " normal p90 | samples/ray | relief rays/s | Embree rays/s |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for kind in report.get("kinds", []):
        b = report["summary"][kind]
        out.append(f"| {kind} | {b['rays']:,} | {fmt_pct(b['hit_agreement'])} | {b['relief_only']:,} |"
                   f" {b['reference_only']:,} | {fmt_pct(b['position_error']['p50'], 4)} |"
                   f" {fmt_pct(b['position_error']['p99'], 4)} |"
                   f" {fmt_num(b['normal_error_deg']['p90'], '.2f')} |"
                   f" {fmt_num(b['samples_per_ray']['mean'], '.2f')} |"
                   f" {fmt_rate(b['relief_rays_per_second'] or 0)} |"
                   f" {fmt_rate(b['reference_rays_per_second'] or 0)} |")
    psnr = report.get("summary", {}).get("shaded_psnr_db")
    out += ["", f"Shaded PSNR over the views: {fmt_num(psnr, '.2f')} dB."]
    if base:
        size = base.get("size", ["?", "?"])
        out += ["", f"Beside `{base_source}` ({base.get('gl_renderer', '?')}, {len(base.get('views', []))}"
                f" views at {size[0]} x {size[1]}, N = {base.get('model', {}).get('grid_n', '?')}):", "",
                "| ray kind | hit agreement: this run | baseline | position p99: this run | baseline |"
                " relief rays/s: this run | baseline | x |",
                "|---|---|---|---|---|---|---|---|"]
        for kind in report.get("kinds", []):
            a, b = report["summary"][kind], base.get("summary", {}).get(kind)
            if not b:
                continue
            ra, rb = a["relief_rays_per_second"] or 0, b["relief_rays_per_second"] or 0
            out.append(f"| {kind} | {fmt_pct(a['hit_agreement'])} | {fmt_pct(b['hit_agreement'])} |"
                       f" {fmt_pct(a['position_error']['p99'], 4)} |"
                       f" {fmt_pct(b['position_error']['p99'], 4)} | {fmt_rate(ra)} | {fmt_rate(rb)} |"
                       f" {fmt_ratio(ra, rb)} |")
    return out


def gl_test_lines(results, summary=None):
    """gtest's JSON (--gtest_output=json): which tests passed, failed, were skipped."""
    passed, failed, skipped = [], [], []
    for suite in results.get("testsuites", []):
        for t in suite.get("testsuite", []):
            name = f"{suite['name']}.{t['name']}"
            if t.get("result") == "SKIPPED" or t.get("status") == "NOTRUN":
                skipped.append(name)
            elif t.get("failures"):
                first = t["failures"][0].get("failure", "").strip().splitlines()
                failed.append((name, first[0] if first else ""))
            else:
                passed.append(name)
    nfailed = f"**{len(failed)} failed**" if failed else "0 failed"
    out = [f"{len(passed) + len(failed) + len(skipped)} tests ran: {len(passed)} passed,"
           f" {nfailed}, {len(skipped)} skipped"
           f" ({results.get('timestamp', '?')}, {results.get('time', '?')})."]
    if failed:
        out += ["", "| failed | first message |", "|---|---|"]
        out += [f"| `{n}` | {m.replace('|', '/')[:200]} |" for n, m in failed]
    if skipped:
        out += ["", "Skipped: " + ", ".join(f"`{n}`" for n in skipped) + "."]
    excluded = (summary or {}).get("gl_tests_excluded", [])
    if excluded:
        out += ["", "Left out by run.sh (they need the source or build tree):", "",
                "| filter | why |", "|---|---|"]
        out += [f"| `{e['filter']}` | {e['reason']} |" for e in excluded]
    if passed:
        out += ["", "Passed: " + ", ".join(f"`{n}`" for n in passed) + "."]
    return out


def summary_lines(summary):
    """run.sh's summary.json: the machine, the bundle, each step's outcome."""
    b = summary.get("bundle", {})
    out = [f"run.sh {summary.get('mode', '?')} mode, {summary.get('seconds', '?')} s of a"
           f" {summary.get('budget_seconds', '?')} s budget, on `{summary.get('machine', '?')}`"
           f" (glibc {summary.get('glibc', '?')}); bundle of commit {b.get('commit', '?')}, made"
           f" {b.get('made', '?')}; EGL vendor files:"
           f" `{summary.get('egl_vendor_library_filenames') or 'the standard folders'}`.", "",
           "| step | status | seconds |", "|---|---|---|"]
    out += [f"| {st['name']} | {st['status']} | {st['seconds']} |" for st in summary.get("steps", [])]
    return out


def save_figure(fig, title, path):
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# The plots' rows: rays per second of wall time, then per second of the process's CPU time.
RATE_LABELS = [(WALL, "rays/s (wall)"), (CPU, "rays per CPU-second")]


def plot_vs_faces(rows, out_dir):
    sizes = sizes_in(rows)
    models = models_in(rows)
    fig, axes = plt.subplots(len(RATE_LABELS), len(sizes),
                             figsize=(max(7, 5 * len(sizes)), 4.2 * len(RATE_LABELS)),
                             squeeze=False)
    colors = {"primary": "tab:blue", "reflected": "tab:orange", "refracted": "tab:green"}
    faces = [faces_of(rows, m) for m in models]
    for axes_row, (key, label) in zip(axes, RATE_LABELS):
        for ax, size in zip(axes_row, sizes):
            for kind in KINDS:
                r = [rate(relief(rows, m, kind, "gpu-compute", size), key) or math.nan
                     for m in models]
                e = [embree_best(rows, m, kind, size, key)[0] or math.nan for m in models]
                ax.plot(faces, r, "o-", color=colors[kind], label=f"relief GPU, {kind}")
                ax.plot(faces, e, "s--", color=colors[kind], label=f"Embree best, {kind}")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("faces")
            ax.set_ylabel(label)
            ax.set_title(f"{size}, {label}")
            ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    return save_figure(fig, "Rays/s against mesh size (bunny00 and its Loop subdivisions)",
                       os.path.join(out_dir, "rays_vs_faces.png"))


def plot_per_kind(rows, out_dir, size):
    models = models_in(rows)
    fig, axes = plt.subplots(len(RATE_LABELS), len(models),
                             figsize=(max(7, 4 * len(models)), 4 * len(RATE_LABELS)),
                             squeeze=False, sharey="row")
    x = range(len(KINDS))
    for axes_row, (key, label) in zip(axes, RATE_LABELS):
        # Log-scale bars grow from the axis' bottom: the row's limits around its bars.
        values = [v for m in models for k in KINDS
                  for v in (rate(relief(rows, m, k, "gpu-compute", size), key),
                            embree_best(rows, m, k, size, key)[0]) if v > 0]
        for ax, m in zip(axes_row, models):
            r = [rate(relief(rows, m, k, "gpu-compute", size), key) for k in KINDS]
            e = [embree_best(rows, m, k, size, key)[0] for k in KINDS]
            ax.bar([i - 0.2 for i in x], r, width=0.4, label="relief GPU compute")
            ax.bar([i + 0.2 for i in x], e, width=0.4, label="Embree best call")
            ax.set_xticks(list(x))
            ax.set_xticklabels(KINDS)
            ax.set_yscale("log")
            ax.set_title(f"{m} ({fmt_faces(faces_of(rows, m))} faces)")
            ax.grid(True, axis="y", which="both", alpha=0.3)
            if values:
                ax.set_ylim(min(values) / 2, max(values) * 2)
        axes_row[0].set_ylabel(label)
    axes[0][0].legend(fontsize=8)
    return save_figure(fig, f"Rays/s per ray kind, {size}",
                       os.path.join(out_dir, "rays_per_kind.png"))


def report(context, rows, source, extra=()):
    lines = [BEGIN, "", f"Generated by `scripts/bench_report.py` from `{source}`; rays/s of the relief"
             " GPU backend are wall time of the trace call (ray upload, search, hit read-back and"
             " decode), the headline; Embree's are its fastest call of the row.", "",
             "Context of the run:", ""]
    lines += context_lines(context, rows)
    lines += list(extra)
    lines += ["", "### Measured against the issue's aims, by wall time (the headline)", ""]
    lines += aims(rows, WALL)
    lines += ["", "Samples per hitting ray (the search's aim) and per ray:", ""] + samples_aims(rows)
    lines += ["", "### The same ratios by CPU time of the process (rays per CPU-second)", ""]
    lines += aims(rows, CPU)
    lines += [""] + construction_aim(rows)
    lines += ["", f"### Before and after: the linear search against the skip search, {BEFORE_SIZE}"
              f" (same run, same rays)", ""] + before_after_table(rows)
    lines += ["", "### One sample (skipSampleCell), per projection kind", ""] + sample_table(rows)
    lines += ["", "### Rays/s per backend, ray kind, model and size", ""] + throughput_table(rows)
    lines += ["", "![rays/s against faces](rays_vs_faces.png)",
              "![rays/s per ray kind](rays_per_kind.png)"]
    lines += ["", "### Relief time three ways", ""] + timing_table(rows)
    lines += ["", "### Embree per call", ""] + embree_calls_table(rows)
    if any("/embree-" in k for k in rows) or scene_rows(rows):
        lines += ["", "### Relief inside Embree, by wall time", ""]
        lines += relief_embree_table(rows, WALL)
        lines += ["", "By CPU time of the process (rays per CPU-second):", ""]
        lines += relief_embree_table(rows, CPU)
        lines += ["", "Relief inside Embree per call:", ""] + relief_embree_calls_table(rows)
        lines += ["", "### Instances of one model, relief user geometry against triangles",
                  ""] + scene_table(rows)
    lines += ["", "### Construction", ""] + construction_table(rows)
    lines += ["", "### Memory", ""] + memory_table(rows)
    lines += ["", END]
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("json", help="cuberelief_bench --benchmark_format=json output")
    ap.add_argument("-o", "--out", default="results/bench", help="folder of README.md and plots")
    ap.add_argument("--stdout", action="store_true", help="print the tables, write nothing")
    ap.add_argument("--baseline", help="another run's bench.json, beside this one row by row")
    ap.add_argument("--compare", help="a compare's report.json (run.sh's compare.json)")
    ap.add_argument("--compare-baseline", help="another compare's report.json, beside --compare")
    ap.add_argument("--gl-tests", help="gtest JSON of cuberelief_gl_tests (run.sh's gl_tests.json)")
    ap.add_argument("--summary", help="run.sh's summary.json")
    args = ap.parse_args()
    try:
        context, rows = load(args.json)
    except (OSError, ValueError, KeyError) as e:
        print(f"bench_report.py: cannot read {args.json}: {e}", file=sys.stderr)
        return 3
    if not rows:
        print(f"bench_report.py: {args.json} holds no benchmarks", file=sys.stderr)
        return 3

    def read_json(path):
        with open(path) as f:
            return json.load(f)

    def missing(path):
        # run.sh writes no file for a step that failed early or ran out of time.
        return ["", f"`{rel(path)}` was not written: that step of the run did not finish"
                f" (run.log beside it says why)."]

    def rel(path):
        return os.path.relpath(path, args.out)

    extra = []
    try:
        summary = read_json(args.summary) if args.summary and os.path.exists(args.summary) else None
        if args.summary and not summary:
            extra += missing(args.summary)
        if summary:
            extra += ["", "### The bundle run", ""] + summary_lines(summary)
        if args.baseline:
            base_context, base = load(args.baseline)
            extra += ["", "### Beside the baseline, row by row", ""]
            extra += baseline_tables(rows, context, base, base_context, rel(args.baseline))
        if args.compare and not os.path.exists(args.compare):
            extra += ["", "### The compare: relief against Embree"] + missing(args.compare)
        elif args.compare:
            cb = read_json(args.compare_baseline) if args.compare_baseline else None
            extra += ["", "### The compare: relief against Embree", ""]
            extra += compare_tables(read_json(args.compare), cb,
                                    rel(args.compare_baseline) if cb else None)
        if args.gl_tests and not os.path.exists(args.gl_tests):
            extra += ["", "### GL tests"] + missing(args.gl_tests)
        elif args.gl_tests:
            extra += ["", "### GL tests", ""] + gl_test_lines(read_json(args.gl_tests), summary)
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"bench_report.py: cannot read an input ({e.__class__.__name__}: {e})", file=sys.stderr)
        return 3
    text = report(context, rows, rel(args.json), extra)
    if args.stdout:
        sys.stdout.write(text)
        return 0
    os.makedirs(args.out, exist_ok=True)
    plot_vs_faces(rows, args.out)
    sizes = sizes_in(rows)
    plot_per_kind(rows, args.out, "512" if "512" in sizes else sizes[0])
    readme = os.path.join(args.out, "README.md")
    old = open(readme).read() if os.path.exists(readme) else "# Bench results\n"
    if BEGIN in old and END in old:
        new = old[:old.index(BEGIN)] + text + old[old.index(END) + len(END) + 1:]
    else:
        new = old.rstrip("\n") + "\n\n" + text
    tmp = readme + ".tmp"
    with open(tmp, "w") as f:
        f.write(new)
    os.replace(tmp, readme)
    print(f"wrote {readme}, {args.out}/rays_vs_faces.png, {args.out}/rays_per_kind.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
