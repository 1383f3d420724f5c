#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Writes synthetic, schema-complete `cuberelief compare` and `cuberelief sweep` output folders
for developing and testing scripts/make_report.py (layout: /tmp/report_schema.md, mirrored in
the lead's docs).

    make_fixture.py OUTDIR

OUTDIR/bunny/            compare folder, 2 views, every target met; K = 4 layers
OUTDIR/armadillo/        compare folder, 2 views; misses targets, has empty distributions (null
                         statistics) and a null throughput, so "-" rendering and highlighting show;
                         K = 1, with crossings beyond K and orientation breaks
OUTDIR/sweep/            sweep.json: K in {1, 4} x grid N in {4, 8} x texture size in
                         {16, 32, 64, 128}; the K=1, N=4 error is not monotone in T and one run has
                         no both-hit primary rays
OUTDIR/old/              bunny as written before multi-layer maps: no max_layers,
                         single_layer_bytes and the other layer counts, no by_cell_class
OUTDIR/old_sweep/        the K = 1 half of sweep, likewise without those keys
OUTDIR/broken/           like bunny, but view_06/relief/shaded.png is missing (a broken <img>)
OUTDIR/bad_malformed/    report.json cut off mid-file (not JSON)
OUTDIR/bad_missing_key/  report.json without views[1].primary.position_error
OUTDIR/bad_no_report/    an empty folder

The numbers are made up but shaped like real ones (log-normal errors, rays/s of llvmpipe and
Embree); the images are 64x64 PNGs drawn with numpy and written by matplotlib.
"""
import argparse
import copy
import json
import os
import shutil
import sys
import zlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LinearSegmentedColormap  # noqa: E402

KINDS = ["primary", "reflected", "refracted", "reflected_same_rays", "refracted_same_rays"]
IMAGE_SIZE = 64

HEATMAP = {
    "quantity": "position error / mesh bounding-box diagonal",
    "scale": "log10",
    "min": 1e-5,
    "max": 1e-1,
    # viridis at 9 evenly spaced stops, 0..255
    "stops": [[int(round(255 * c)) for c in plt.get_cmap("viridis")(i / 8)[:3]] for i in range(9)],
    "both_miss": [24, 24, 24],
    "relief_only": [255, 0, 255],
    "reference_only": [0, 230, 255],
    "no_ray": [128, 128, 128],
}


def stats(samples):
    if samples.size == 0:
        return {"p50": None, "p90": None, "p99": None, "max": None, "mean": None}
    p = np.percentile(samples, [50, 90, 99])
    return {"p50": float(p[0]), "p90": float(p[1]), "p99": float(p[2]),
            "max": float(samples.max()), "mean": float(samples.mean())}


# Where hits land (share of hits per cell class) and where the bad ones do: the rare base cases
# and the W cells (a relief hit in an empty cell is always wrong) take more than their share.
CLASS_HITS = {"0": 0.30, "1": 0.25, "2a": 0.15, "2b": 0.08, "3a": 0.07, "3b": 0.05, "4a": 0.04,
              "4b": 0.02, "5": 0.02, "6": 0.012, "W": 0.006, "B": 0.002}
CLASS_BAD = {"0": 0.06, "1": 0.08, "2a": 0.10, "2b": 0.09, "3a": 0.10, "3b": 0.10, "4a": 0.10,
             "4b": 0.08, "5": 0.09, "6": 0.12, "W": 0.06, "B": 0.02}
BAD_POSITION_ERROR = 0.01  # src/cuberelief/eval/compare.h kBadPositionError


def cell_classes(rng, hits, bad):
    """by_cell_class: `hits` hit slots and `bad` bad ones spread over the cell classes."""
    def shares(weights):
        w = np.array(list(weights.values()))
        return w / w.sum()

    names = list(CLASS_HITS)
    per_class = rng.multinomial(hits, shares(CLASS_HITS))
    bad_per_class = rng.multinomial(bad, shares(CLASS_BAD))
    out = {}
    for name, h, b in zip(names, per_class, bad_per_class):
        if h == 0:
            continue  # the comparison only lists classes that some hit fell in
        b = int(min(b, h))
        out[name] = {"hits": int(h), "bad": b, "bad_fraction": b / int(h)}
    return out


def block(rng, rays, agreement, error_scale, rps_relief, rps_reference, *, empty=False,
          reference_rps_null=False):
    """One BLOCK of the schema; `empty` means no both-hit rays, so every distribution is null."""
    disagree = int(round(rays * (1.0 - agreement)))
    relief_only = disagree // 3
    reference_only = disagree - relief_only
    agreeing = rays - disagree
    both_hit = 0 if empty else int(agreeing * 0.6)
    both_miss = agreeing - both_hit
    n = min(both_hit, 20000)
    position = rng.lognormal(np.log(error_scale), 1.0, n) if n else np.empty(0)
    t_error = position * rng.uniform(0.8, 1.2, n) if n else np.empty(0)
    normal = rng.gamma(1.5, 0.8, n) if n else np.empty(0)
    quantiles = [i / 100 for i in range(101)]
    cdf_values = ([float(v) for v in np.quantile(position, quantiles)] if n
                  else [None] * len(quantiles))
    samples = rng.poisson(8.0, 2000)
    return {
        "rays": rays, "both_hit": both_hit, "both_miss": both_miss,
        "relief_only": relief_only, "reference_only": reference_only,
        "hit_agreement": (both_hit + both_miss) / rays,
        "position_error": stats(position), "t_error": stats(t_error),
        "normal_error_deg": stats(normal),
        "relief_rays_per_second": rps_relief,
        "reference_rays_per_second": None if reference_rps_null else rps_reference,
        "samples_per_ray": {"mean": float(samples.mean()),
                            "p99": float(np.percentile(samples, 99))},
        "position_error_cdf": {"quantiles": quantiles, "values": cdf_values},
        "by_cell_class": cell_classes(
            rng, both_hit + disagree,
            disagree + (int(round(np.mean(position > BAD_POSITION_ERROR) * both_hit)) if n else 0)),
    }


def shaded_image(rng, shift):
    """A lit sphere with a little noise: something recognisable in the page."""
    y, x = np.mgrid[-1:1:IMAGE_SIZE * 1j, -1:1:IMAGE_SIZE * 1j]
    r2 = x * x + y * y
    z = np.sqrt(np.clip(1.0 - r2, 0.0, 1.0))
    light = np.array([0.4 + shift, 0.5, 0.75])
    light /= np.linalg.norm(light)
    lambert = np.clip(x * light[0] + y * light[1] + z * light[2], 0.0, 1.0)
    image = np.zeros((IMAGE_SIZE, IMAGE_SIZE, 3))
    image[...] = [0.15, 0.17, 0.22]
    inside = r2 < 1.0
    for c, tint in enumerate([0.9, 0.75, 0.55]):
        image[..., c][inside] = (0.1 + 0.9 * lambert[inside]) * tint
    image += rng.normal(0.0, 0.01, image.shape)
    return np.clip(image, 0.0, 1.0)


def heatmap_image(rng, error_scale):
    cmap = LinearSegmentedColormap.from_list("h", np.array(HEATMAP["stops"]) / 255.0)
    y, x = np.mgrid[-1:1:IMAGE_SIZE * 1j, -1:1:IMAGE_SIZE * 1j]
    inside = x * x + y * y < 1.0
    error = rng.lognormal(np.log(error_scale), 1.0, (IMAGE_SIZE, IMAGE_SIZE))
    lo, hi = np.log10(HEATMAP["min"]), np.log10(HEATMAP["max"])
    u = np.clip((np.log10(error) - lo) / (hi - lo), 0.0, 1.0)
    image = cmap(u)[..., :3]
    image[~inside] = np.array(HEATMAP["both_miss"]) / 255.0
    rim = np.abs(np.sqrt(x * x + y * y) - 1.0) < 0.03
    image[rim & (x > 0)] = np.array(HEATMAP["relief_only"]) / 255.0
    image[rim & (x <= 0)] = np.array(HEATMAP["reference_only"]) / 255.0
    return image


CELL_RECORD_BYTES = 64  # kCcrCellRecordBytes in src/cuberelief/representation/ccr_format.h


def model_keys(grid_n, texture_size, g_cells, *, max_layers):
    """The model block's sizes as modelJson writes them: per texel 2 bytes of distance and 4 of
    normal per stored layer and 4 of colour per face; extra layers only where K > 1."""
    domain_faces = g_cells * 3
    # A share of the faces has a second (and rarer, a third) crossing along some texel lines.
    extra = 0 if max_layers == 1 else int(domain_faces * (0.18 + 0.02 * max_layers) * 8 / grid_n)
    texels = texture_size * texture_size
    table = g_cells * CELL_RECORD_BYTES
    return {"grid_n": grid_n, "texture_size": texture_size, "g_cells": g_cells,
            "domain_faces": domain_faces,
            "bytes": ((domain_faces + extra) * 6 + domain_faces * 4) * texels + table,
            "single_layer_bytes": domain_faces * 10 * texels + table,
            "distance_bytes": (domain_faces + extra) * 2 * texels,
            "max_layers": max_layers, "extra_layers": extra,
            "crossings_beyond_layers": (3 if max_layers > 1 else 900) * texture_size * 8 // grid_n,
            "orientation_breaks": 0, "overlap_ratio": 0.072,
            # What a backend holds (model_bytes.h), for the report's "bytes" line.
            "model_bytes": {"maps": ((domain_faces + extra) * 6 + domain_faces // 8) * texels,
                            "tables": grid_n**3 * 4 + g_cells * 48 + domain_faces * 4,
                            "skip": grid_n**3 * 4 + g_cells * 24**3,
                            "total": ((domain_faces + extra) * 6 + domain_faces // 8) * texels
                            + grid_n**3 * 8 + g_cells * (48 + 24**3) + domain_faces * 4,
                            "mesh": 1357368, "file": None, "total_over_mesh": None}}


# The keys files written before multi-layer maps lack (an older report.json or sweep.json).
NEW_MODEL_KEYS = ("model_bytes", "single_layer_bytes", "distance_bytes", "max_layers", "extra_layers",
                  "crossings_beyond_layers", "orientation_breaks", "overlap_ratio")


def strip_new_keys(model, blocks):
    """What the same files looked like before the keys above and by_cell_class existed."""
    model["bytes"] = model["single_layer_bytes"]
    for k in NEW_MODEL_KEYS:
        model.pop(k, None)
    for b in blocks:
        if isinstance(b, dict):  # a summary also holds shaded_psnr_db, and a block can be null
            b.pop("by_cell_class", None)


def write_compare(root, mesh, faces, diagonal, view_ids, *, failing):
    rng = np.random.default_rng(zlib.crc32(mesh.encode()))
    os.makedirs(root, exist_ok=True)
    views = []
    for vi, view in enumerate(view_ids):
        vdir = f"view_{view:02d}"
        for backend in ("reference", "relief"):
            d = os.path.join(root, vdir, backend)
            os.makedirs(d, exist_ok=True)
            with open(os.path.join(d, "camera.json"), "w") as f:
                json.dump({"eye": [0, 0, 1], "target": [0, 0, 0], "fov_deg": 40}, f)
            for kind in ("primary", "reflected", "refracted"):
                # Real EXRs are OpenEXR; the report never reads them, so a placeholder will do.
                with open(os.path.join(d, f"{kind}.exr"), "wb") as f:
                    f.write(b"v/1\x01 placeholder, not an EXR")
            plt.imsave(os.path.join(d, "shaded.png"),
                       shaded_image(rng, 0.0 if backend == "reference" else 0.02))
        scale = 3e-4 if not failing else 2e-3
        error = {}
        for kind in KINDS:
            path = os.path.join(vdir, f"error_{kind}.png")
            plt.imsave(os.path.join(root, path),
                       heatmap_image(rng, scale * (1 if kind == "primary" else 4)))
            error[kind] = path
        side = np.concatenate([
            plt.imread(os.path.join(root, vdir, "reference", "shaded.png"))[..., :3],
            plt.imread(os.path.join(root, vdir, "relief", "shaded.png"))[..., :3],
            plt.imread(os.path.join(root, error["primary"]))[..., :3]], axis=1)
        plt.imsave(os.path.join(root, vdir, "side_by_side.png"), side)
        rays = IMAGE_SIZE * IMAGE_SIZE
        entry = {"view": view, "dir": vdir,
                 "images": {"reference_shaded": f"{vdir}/reference/shaded.png",
                            "relief_shaded": f"{vdir}/relief/shaded.png",
                            "side_by_side": f"{vdir}/side_by_side.png",
                            "error": error},
                 "shaded_psnr_db": None if (failing and vi == 1) else 31.2 + vi}
        for kind in KINDS:
            agreement = {"primary": 0.9991, "reflected": 0.985, "refracted": 0.97,
                         "reflected_same_rays": 0.996, "refracted_same_rays": 0.993}[kind]
            if failing:
                agreement -= 0.012
            entry[kind] = block(rng, rays, agreement, scale * (1 if kind == "primary" else 4),
                                4.0e5, 2.2e7,
                                empty=failing and vi == 1 and kind == "refracted",
                                reference_rps_null=failing and kind == "reflected")
        views.append(entry)
    summary = {}
    for kind in KINDS:
        agreement = views[0][kind]["hit_agreement"]
        summary[kind] = block(rng, rays * len(views), agreement,
                              (3e-4 if not failing else 2e-3) * (1 if kind == "primary" else 4),
                              4.1e5, 2.3e7, reference_rps_null=failing and kind == "reflected")
    summary["shaded_psnr_db"] = 31.7 if not failing else None
    g_cells = 194 if not failing else 412
    model = {"path": None if failing else f"results/models/{mesh}.ccr",
             **model_keys(8, 64, g_cells, max_layers=1 if failing else 4)}
    if failing:  # an open mesh: crossings that do not alternate and more than K along some lines
        model.update({"crossings_beyond_layers": 48213, "orientation_breaks": 1379})
    report = {
        "tool": "cuberelief compare", "version": "0.1.0",
        "mesh": {"path": f"data/meshes/{mesh}.off", "faces": faces, "bbox_diagonal": diagonal},
        "model": model,
        "gl_renderer": "llvmpipe (LLVM 15.0.6, 256 bits)",
        "gl_version": "4.5 (Core Profile) Mesa 22.3.6",
        "size": [IMAGE_SIZE, IMAGE_SIZE], "ior": 1.5,
        "heatmap": HEATMAP, "kinds": KINDS, "views": views, "summary": summary,
    }
    if not failing:  # compare --reconstruction: the maps' mesh per level of detail
        report["reconstruction"] = {"levels": [
            {"level": lv, "size": 64 >> lv, "vertices": 1400000 >> (2 * lv),
             "faces": 2700000 >> (2 * lv),
             "cracks": {"cracks": 32000 >> lv, "max_texels": 19.7 / (lv + 1)},
             "to_original": {"mean": 2.5e-7 * 8 ** lv, "p99": 7.1e-7 * 8 ** lv, "max": 1e-6 * 8 ** lv},
             "from_original": {"mean": 5.6e-5 * 3 ** lv, "p99": 1.4e-3 * 3 ** lv,
                               "max": 1.1e-2 * 2 ** lv}} for lv in range(3)]}
    with open(os.path.join(root, "report.json"), "w") as f:
        json.dump(report, f, indent=1)
    return report


def write_sweep(root, layer_counts=(1, 4), *, legacy=False):
    """A sweep over K x N x T; `legacy`: as written before K existed (K = 1 only, no new keys)."""
    rng = np.random.default_rng(7)
    os.makedirs(root, exist_ok=True)
    runs = []
    kinds = ("primary", "reflected_same_rays", "refracted_same_rays")
    for max_layers in layer_counts:
        for grid_n, g_cells in ((4, 58), (8, 194)):
            for texture_size in (16, 32, 64, 128):
                # Error roughly halves per doubling of T; N=4 gets worse at T=128 with K = 1 (made
                # up, so the report has a trend that is not monotone to describe). K = 4 removes
                # most of the hidden-surface errors: a far lower p99 and fewer misses.
                p99_error = (0.02 if grid_n == 4 else 0.012) * 16 / texture_size
                if grid_n == 4 and texture_size == 128:
                    p99_error = 0.0065
                miss = 0.05 * 16 / texture_size / (grid_n / 4)
                if max_layers > 1:
                    p99_error /= 30
                    miss /= 12
                summary = {}
                for kind in kinds:
                    summary[kind] = block(rng, 2 * 64 * 64, 1.0 - miss, p99_error / 10, 4e5,
                                          2.2e7, empty=(max_layers == 1 and grid_n == 4
                                                        and texture_size == 16
                                                        and kind == "primary"))
                model = model_keys(grid_n, texture_size, g_cells, max_layers=max_layers)
                if legacy:
                    strip_new_keys(model, summary.values())
                texels = texture_size ** 2
                runs.append({**model, "grid_option": grid_n,
                             "build_seconds": 0.02 * model["domain_faces"] * texels / 1e4
                             * (1 + 0.3 * (max_layers > 1)),
                             "summary": summary})
    sweep = {"tool": "cuberelief sweep",
             "mesh": {"path": "data/meshes/bunny00.off", "faces": 72027, "bbox_diagonal": 0.29},
             "gl_renderer": "llvmpipe (LLVM 15.0.6, 256 bits)", "views": [0, 6],
             "size": [IMAGE_SIZE, IMAGE_SIZE], "runs": runs}
    with open(os.path.join(root, "sweep.json"), "w") as f:
        json.dump(sweep, f, indent=1)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("outdir")
    out = parser.parse_args().outdir
    if os.path.exists(out):
        shutil.rmtree(out)
    report = write_compare(os.path.join(out, "bunny"), "bunny00", 72027, 0.29, [0, 6],
                           failing=False)
    write_compare(os.path.join(out, "armadillo"), "armadillo", 345944, 2.27, [3, 11],
                  failing=True)
    write_sweep(os.path.join(out, "sweep"))
    write_sweep(os.path.join(out, "old_sweep"), (1,), legacy=True)

    shutil.copytree(os.path.join(out, "bunny"), os.path.join(out, "old"))
    old = copy.deepcopy(report)
    del old["reconstruction"]
    strip_new_keys(old["model"], [*old["summary"].values(),
                                  *(v[k] for v in old["views"] for k in KINDS)])
    with open(os.path.join(out, "old", "report.json"), "w") as f:
        json.dump(old, f, indent=1)

    shutil.copytree(os.path.join(out, "bunny"), os.path.join(out, "broken"))
    os.remove(os.path.join(out, "broken", "view_06", "relief", "shaded.png"))

    os.makedirs(os.path.join(out, "bad_malformed"))
    text = json.dumps(report, indent=1)
    with open(os.path.join(out, "bad_malformed", "report.json"), "w") as f:
        f.write(text[: len(text) // 2])
    os.makedirs(os.path.join(out, "bad_missing_key"))
    bad = copy.deepcopy(report)
    del bad["views"][1]["primary"]["position_error"]
    with open(os.path.join(out, "bad_missing_key", "report.json"), "w") as f:
        json.dump(bad, f, indent=1)
    os.makedirs(os.path.join(out, "bad_no_report"))
    print(f"fixture written to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
