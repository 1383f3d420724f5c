#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Turns the output of `cuberelief compare` and `cuberelief sweep` into a self-contained HTML page.

    make_report.py DIR [DIR ...] [-o OUT] [--title T]

Each DIR holds a report.json (compare) or a sweep.json (sweep), as those commands write them.
With one DIR and no -o the page is DIR/index.html with its plots in DIR/plots/; with -o OUT it
is OUT/index.html with plots in OUT/plots/ and relative links to each DIR's images. The page
needs no network and no JavaScript.

The keys that came with multi-layer maps (model/run max_layers, single_layer_bytes,
extra_layers, crossings_beyond_layers, orientation_breaks, distance_bytes, overlap_ratio; a
block's by_cell_class) are optional: files written before them read as K = 1, with the
single-layer cost equal to the cost, and their parts of the page are left out or dashed.

Needs Debian's python3-matplotlib and python3-numpy: run it with /usr/bin/python3.
Exit status: 0 written, 1 the output cannot be written, 2 usage, 3 bad input (the message names
the file and the key; nothing is written), 4 a Python module is missing.
"""
import argparse
import datetime
import html
import json
import math
import os
import sys
import tempfile
import urllib.parse

# The acceptance targets: kind -> metric -> (comparison, threshold). Metrics are paths
# into a BLOCK of report.json; position errors are fractions of the bounding-box diagonal.
TARGETS = {
    "primary": {
        "hit_agreement": (">=", 0.995),
        "position_error.p99": ("<=", 0.005),
        "normal_error_deg.p90": ("<=", 5.0),
    },
    "reflected_same_rays": {"hit_agreement": (">=", 0.99)},
    "refracted_same_rays": {"hit_agreement": (">=", 0.99)},
}

KIND_LABELS = {
    "primary": "primary",
    "reflected": "reflected",
    "refracted": "refracted",
    "reflected_same_rays": "reflected, same rays",
    "refracted_same_rays": "refracted, same rays",
}
KIND_COLORS = {
    "primary": "#1f77b4", "reflected": "#ff7f0e", "refracted": "#2ca02c",
    "reflected_same_rays": "#d62728", "refracted_same_rays": "#9467bd",
}
DASH = "\u2013"  # what a missing or null value shows as

EXIT_CANNOT_WRITE, EXIT_BAD_INPUT, EXIT_NO_MODULE = 1, 3, 4  # argparse exits 2 on bad usage

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import LinearSegmentedColormap, LogNorm
    from matplotlib.patches import Patch
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
except ImportError as e:
    sys.stderr.write(f"make_report.py: {e}; install Debian's python3-matplotlib and "
                     "python3-numpy and run the script with /usr/bin/python3\n")
    sys.exit(EXIT_NO_MODULE)


class ReportError(Exception):
    """Bad input: the message names the file and, where there is one, the key."""


# ---------------------------------------------------------------------------------------------
# Reading and checking the JSON. Every key the page uses must exist, but for those of
# multi-layer maps (see the docstring); a value may be null (shown as a dash) unless the page
# cannot be laid out without it.

class Node:
    """A JSON value that knows where it came from, so errors can name the file and the key."""

    def __init__(self, value, file, path=""):
        self.value, self.file, self.path = value, file, path

    def fail(self, why, key=None):
        where = self.path if key is None else self.child_path(key)
        raise ReportError(f"{self.file}: key '{where or '(top level)'}': {why}")

    def child_path(self, key):
        if isinstance(key, int):
            return f"{self.path}[{key}]"
        return f"{self.path}.{key}" if self.path else key

    def __getitem__(self, key):
        """A required key (or list index)."""
        if isinstance(key, int):
            items = self.list()
            if key >= len(items):
                self.fail(f"expected at least {key + 1} entries")
            return items[key]
        if not isinstance(self.value, dict):
            self.fail(f"expected an object, found {json_type(self.value)}")
        if key not in self.value:
            self.fail("missing key", key)
        return Node(self.value[key], self.file, self.child_path(key))

    def get(self, key):
        """An optional key: a Node holding None when absent."""
        if not isinstance(self.value, dict):
            self.fail(f"expected an object, found {json_type(self.value)}")
        return Node(self.value.get(key), self.file, self.child_path(key))

    def has(self, key):
        return isinstance(self.value, dict) and key in self.value

    def list(self, nullable=False):
        if self.value is None and nullable:
            return []
        if not isinstance(self.value, list):
            self.fail(f"expected a list, found {json_type(self.value)}")
        return [Node(v, self.file, f"{self.path}[{i}]") for i, v in enumerate(self.value)]

    def num(self):
        """A number or None; NaN and infinities (which json.loads accepts) count as None."""
        v = self.value
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(f"expected a number or null, found {json_type(v)}")
        return None if isinstance(v, float) and not math.isfinite(v) else v

    def text(self):
        v = self.value
        if v is None:
            return None
        if not isinstance(v, str):
            self.fail(f"expected a string or null, found {json_type(v)}")
        return v

    def color(self):
        v = self.value
        if (not isinstance(v, list) or len(v) != 3
                or not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in v)):
            self.fail("expected a colour [r, g, b] with components 0..255")
        return tuple(min(max(float(c), 0.0), 255.0) / 255.0 for c in v)


def json_type(v):
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean",
            type(None): "null", int: "a number", float: "a number"}.get(type(v), type(v).__name__)


def load_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return Node(json.load(f), path)
    except FileNotFoundError:
        raise ReportError(f"{path}: no such file")
    except json.JSONDecodeError as e:
        raise ReportError(f"{path}: not valid JSON: {e.msg} at line {e.lineno}, column {e.colno}")
    except (OSError, UnicodeDecodeError) as e:
        raise ReportError(f"{path}: cannot be read: {e}")


STAT_KEYS = ("p50", "p90", "p99", "max", "mean")


BLOCK_NUMBERS = ("rays", "both_hit", "both_miss", "relief_only", "reference_only", "hit_agreement",
                 "relief_rays_per_second", "reference_rays_per_second")


def empty_block():
    b = {k: None for k in BLOCK_NUMBERS}
    b.update({f"{g}.{k}": None for g in ("position_error", "normal_error_deg") for k in STAT_KEYS})
    b.update({"samples_per_ray.mean": None, "samples_per_ray.p99": None, "cdf": ([], []),
              "by_cell_class": None})
    return b


def read_cell_classes(node):
    """by_cell_class {class: {hits, bad}} as {class: (hits, bad)}; None when the key is absent
    (files written before the key existed)."""
    if node.value is None:
        return None
    if not isinstance(node.value, dict):
        node.fail(f"expected an object, found {json_type(node.value)}")
    classes = {}
    for name in node.value:
        c = node[name]
        hits, bad = c["hits"].num(), c["bad"].num()
        if hits is None or bad is None or not 0 <= bad <= hits:
            c.fail(f"expected 0 <= bad <= hits, found hits {hits}, bad {bad}")
        classes[name] = (hits, bad)
    return classes


def read_block(node, *, need_cdf=True):
    """A BLOCK of the schema as a flat dict of numbers (None where null); a null BLOCK (a kind
    that was not traced) reads as all None."""
    if node.value is None:
        return empty_block()
    b = {k: node[k].num() for k in
         BLOCK_NUMBERS}
    for group in ("position_error", "normal_error_deg"):
        g = node[group]
        if g.value is None:
            b.update({f"{group}.{k}": None for k in STAT_KEYS})
        else:
            b.update({f"{group}.{k}": g[k].num() for k in STAT_KEYS})
    spr = node["samples_per_ray"]
    b["samples_per_ray.mean"] = None if spr.value is None else spr["mean"].num()
    b["samples_per_ray.p99"] = None if spr.value is None else spr["p99"].num()
    b["cdf"] = ([], [])
    if need_cdf or node.has("position_error_cdf"):
        cdf = node["position_error_cdf"]
        if cdf.value is not None:
            q = [n.num() for n in cdf["quantiles"].list(nullable=True)]
            v = [n.num() for n in cdf["values"].list(nullable=True)]
            if len(q) != len(v):
                cdf.fail(f"'quantiles' has {len(q)} entries but 'values' has {len(v)}")
            b["cdf"] = (q, v)
    b["by_cell_class"] = read_cell_classes(node.get("by_cell_class"))
    return b


def read_mesh(node):
    return {"path": node["path"].text(), "faces": node["faces"].num(),
            "bbox_diagonal": node["bbox_diagonal"].num()}


def read_size(node):
    if node.value is None:
        return None
    items = node.list()
    if len(items) != 2:
        node.fail("expected [width, height]")
    return [items[0].num(), items[1].num()]


# Keys that files written before multi-layer maps lack: read as what they meant then (one
# crossing per texel, so the single-layer cost is the cost) or, for the counts, as unknown.
LAYER_COUNTS = ("extra_layers", "crossings_beyond_layers", "orientation_breaks", "distance_bytes",
                "overlap_ratio")


def read_layers(node, record):
    """Adds max_layers, single_layer_bytes and LAYER_COUNTS to record (which holds 'bytes')."""
    record["layers_recorded"] = node.has("max_layers")
    k = node["max_layers"].num() if node.has("max_layers") else 1
    if k is None or k < 1 or not float(k).is_integer():
        node.fail(f"expected a whole number >= 1, found {json.dumps(node['max_layers'].value)}",
                  "max_layers")
    record["max_layers"] = int(k)
    single = node.get("single_layer_bytes").num()
    record["single_layer_bytes"] = record["bytes"] if single is None else single
    record.update({key: node.get(key).num() for key in LAYER_COUNTS})
    return record


def read_model(node):
    model = {"path": node["path"].text(),
             **{k: node[k].num() for k in
                ("grid_n", "texture_size", "g_cells", "domain_faces", "bytes")}}
    # What a backend holds against the mesh (model_bytes.h); reports before it lack the block.
    held = node.get("model_bytes")
    model["held"] = ({k: held[k].num() for k in ("total", "mesh", "maps", "skip")}
                     if held.value is not None else None)
    if model["held"] and None in (model["held"]["total"], model["held"]["maps"], model["held"]["skip"]):
        model["held"] = None
    return read_layers(node, model)


def held_html(held):
    """A model's bytes as a backend holds them (report.json model.model_bytes) against its mesh."""
    ratio = (f", {held['total'] / held['mesh']:.3g} times the mesh's {fmt_bytes(held['mesh'])}"
             if held["mesh"] else "")
    return (f"{fmt_bytes(held['total'])} held by a backend (maps {fmt_bytes(held['maps'])}, skip "
            f"tables {fmt_bytes(held['skip'])}){ratio}")


def read_reconstruction(node):
    """`compare --reconstruction`: the maps' triangle mesh per level against the original."""
    levels = []
    for lv in node["levels"].list():
        cracks = lv["cracks"]
        levels.append({
            "level": lv["level"].num(), "size": lv["size"].num(), "faces": lv["faces"].num(),
            "vertices": lv["vertices"].num(), "cracks": cracks["cracks"].num(),
            "max_crack_texels": cracks["max_texels"].num(),
            **{d: {q: lv[d][q].num() for q in ("mean", "p99", "max")}
               for d in ("to_original", "from_original")}})
    if not levels:
        node["levels"].fail("expected at least one level")
    return levels


def reconstruction_table(levels):
    head = ("<tr><th>level</th><th>map size</th><th>vertices</th><th>faces</th><th>cracks</th>"
            "<th>largest crack (texels)</th><th>vertices &rarr; mesh (% of diagonal): mean</th><th>p99</th>"
            "<th>max</th><th>mesh &rarr; reconstruction (%): mean</th><th>p99</th>"
            "<th>max (Hausdorff)</th></tr>")
    rows = [head]
    for lv in levels:
        dists = "".join(f"<td>{fmt_error_percent(lv[d][q])}</td>"
                        for d in ("to_original", "from_original") for q in ("mean", "p99", "max"))
        rows.append(f"<tr><td>{fmt_int(lv['level'])}</td><td>{fmt_int(lv['size'])}</td>"
                    f"<td>{fmt_int(lv['vertices'])}</td><td>{fmt_int(lv['faces'])}</td>"
                    f"<td>{fmt_int(lv['cracks'])}</td><td>{fmt(lv['max_crack_texels'], '{:.2f}')}"
                    f"</td>{dists}</tr>")
    return ('<div class="scroll"><table class="metrics">' + "\n".join(rows) + "</table></div>"
            '<p class="muted">The distance maps as a triangle mesh (<code>cuberelief extract'
            "</code>) at each level of detail, against the original: distances as a fraction of "
            "the bounding-box diagonal; a crack is a patch border farther than a texel from "
            "every other patch.</p>")


def read_compare(directory, report_path):
    root = load_json(report_path)
    model = root["model"]
    heatmap = root["heatmap"]
    kinds_node = root["kinds"]
    kinds = [k.text() for k in kinds_node.list()]
    if not kinds or any(k is None for k in kinds):
        kinds_node.fail("expected a non-empty list of ray kind names")
    rep = {
        "type": "compare", "dir": directory, "file": report_path,
        "mesh": read_mesh(root["mesh"]),
        "model": read_model(model),
        "gl_renderer": root["gl_renderer"].text(), "gl_version": root["gl_version"].text(),
        "size": read_size(root["size"]), "ior": root["ior"].num(),
        "version": root.get("version").text() if root.has("version") else None,
        "heatmap": {
            "quantity": heatmap["quantity"].text(), "scale": heatmap["scale"].text(),
            "min": heatmap["min"].num(), "max": heatmap["max"].num(),
            "stops": [s.color() for s in heatmap["stops"].list()],
            **{k: heatmap[k].color() for k in
               ("both_miss", "relief_only", "reference_only", "no_ray")}},
        "kinds": kinds,
        "summary": {k: read_block(root["summary"][k]) for k in kinds},
        "psnr": root["summary"].get("shaded_psnr_db").num(),
        "reconstruction": (read_reconstruction(root["reconstruction"])
                           if root.has("reconstruction") else None),
        "views": [],
    }
    hm = rep["heatmap"]
    if len(hm["stops"]) < 2:
        heatmap["stops"].fail("expected at least two colours")
    if hm["min"] is None or hm["max"] is None or not 0 < hm["min"] < hm["max"]:
        heatmap.fail(f"expected 0 < min < max, found min {hm['min']}, max {hm['max']}")
    for view in root["views"].list():
        images = view["images"]
        error = images["error"]
        rep["views"].append({
            "view": view_id(view["view"]), "dir": view["dir"].text(),
            "psnr": view.get("shaded_psnr_db").num(),
            "images": {"reference_shaded": images["reference_shaded"].text(),
                       "relief_shaded": images["relief_shaded"].text(),
                       "side_by_side": images.get("side_by_side").text(),
                       "error": {k: error[k].text() for k in kinds}},
            "blocks": {k: read_block(view[k]) for k in kinds},
        })
    return rep


def view_id(node):
    """A view index, or a name such as "camera" for a --camera view (or null)."""
    v = node.value
    if v is None or isinstance(v, str):
        return v
    return node.num()


def read_sweep(directory, sweep_path):
    root = load_json(sweep_path)
    runs = []
    for run in root["runs"].list():
        summary = run["summary"]
        blocks = {}
        for kind in ("primary", "reflected_same_rays", "refracted_same_rays"):
            # The sweep needs the primary statistics; the same-ray kinds may be left out.
            if kind == "primary" or summary.has(kind):
                blocks[kind] = read_block(summary[kind], need_cdf=False)
        for key in ("grid_n", "texture_size"):  # with max_layers, the plots' and table's keys
            if run[key].num() is None:
                run.fail("expected a number, found null", key)
        runs.append(read_layers(run, {
            **{k: run[k].num() for k in
               ("grid_n", "texture_size", "bytes", "g_cells", "domain_faces")},
            "build_seconds": run.get("build_seconds").num(), "blocks": blocks}))
    return {"type": "sweep", "dir": directory, "file": sweep_path,
            "mesh": read_mesh(root["mesh"]), "gl_renderer": root.get("gl_renderer").text(),
            "views": [view_id(v) for v in root.get("views").list(nullable=True)],
            "size": read_size(root.get("size")), "runs": runs}


def read_dir(directory):
    if os.path.isfile(directory):  # a report.json or sweep.json named directly
        directory = os.path.dirname(directory) or "."
    if not os.path.isdir(directory):
        raise ReportError(f"{directory}: no such directory")
    report, sweep = os.path.join(directory, "report.json"), os.path.join(directory, "sweep.json")
    if os.path.exists(report):
        return read_compare(directory, report)
    if os.path.exists(sweep):
        return read_sweep(directory, sweep)
    raise ReportError(f"{report}: no such file (and no sweep.json in {directory} either)")


# ---------------------------------------------------------------------------------------------
# Formatting. Position errors are shown as % of the bounding-box diagonal.

def sig3(v):
    """Three significant digits, trailing zeros kept so a column reads evenly (2.00, 0.0302)."""
    s = f"{v:#.3g}"
    return s[:-1] if s.endswith(".") else s


def sig2(v):
    """Two significant digits for sentences: 1.8, 0.055, 0.30."""
    s = f"{v:#.2g}"
    return s[:-1] if s.endswith(".") else s


def fmt(v, spec=None, scale=1.0, suffix=""):
    if v is None:
        return DASH
    return (sig3(v * scale) if spec is None else spec.format(v * scale)) + suffix


def fmt_int(v):
    return DASH if v is None else f"{int(round(v)):,}"


def fmt_percent(v):
    """Hit agreement: two decimals, but never round a disagreement up to 100%."""
    if v is None:
        return DASH
    p = 100.0 * v
    if p < 100.0 and round(p, 2) >= 100.0:
        return "&gt;99.99%"
    return f"{p:.2f}%"


def fmt_percent_plain(v):
    """fmt_percent for text that is escaped later."""
    return fmt_percent(v).replace("&gt;", ">")


def fmt_error_percent(v):
    return fmt(v, scale=100.0)


def fmt_rate(v):
    if v is None:
        return DASH
    for div, unit in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(v) >= div:
            return f"{sig3(v / div)}&#8239;{unit}"
    return sig3(v)


def fmt_bytes(v):
    if v is None:
        return DASH
    if v >= 1 << 20:
        return f"{sig3(v / (1 << 20))}&nbsp;MiB"
    if v >= 1 << 10:
        return f"{sig3(v / (1 << 10))}&nbsp;KiB"
    return f"{int(v)}&nbsp;B"


def fmt_bytes_plain(v):
    return fmt_bytes(v).replace("&nbsp;", " ")


def fmt_bytes_ratio(v, single):
    """Storage against the single-layer maps of the same faces: 1.14×."""
    return DASH if not v or not single else f"{v / single:.2f}×"


def esc(s):
    return DASH if s is None else html.escape(str(s))


def target_state(kind, metric, value):
    """'pass', 'fail', 'unknown' (a target with no value) or None (no target)."""
    target = TARGETS.get(kind, {}).get(metric)
    if target is None:
        return None
    if value is None:
        return "unknown"
    op, threshold = target
    ok = value >= threshold if op == ">=" else value <= threshold
    return "pass" if ok else "fail"


def target_text(kind, metric):
    op, threshold = TARGETS[kind][metric]
    sign = "\u2265" if op == ">=" else "\u2264"
    if metric == "hit_agreement":
        return f"{KIND_LABELS[kind]} hit agreement {sign} {100 * threshold:g}%"
    if metric.startswith("position_error"):
        return (f"{KIND_LABELS[kind]} position error {metric.split('.')[1]} {sign} "
                f"{100 * threshold:g}% of the diagonal")
    return f"{KIND_LABELS[kind]} normal error {metric.split('.')[1]} {sign} {threshold:g}\u00b0"


def cell(kind, metric, value, text):
    state = target_state(kind, metric, value)
    if state is None:
        return f"<td>{text}</td>"
    why = {"pass": "meets", "fail": "misses", "unknown": "cannot be checked against"}[state]
    title = f"{why} the target: {esc(target_text(kind, metric))}"
    return f'<td class="{state}" title="{title}">{text}</td>'


# (header, metric, formatter); the metric names a key of read_block's dict.
COLUMNS = [
    ("rays", "rays", fmt_int),
    ("hit agree&shy;ment", "hit_agreement", fmt_percent),
    ("relief only", "relief_only", fmt_int),
    ("refer&shy;ence only", "reference_only", fmt_int),
    ("pos p50", "position_error.p50", fmt_error_percent),
    ("pos p90", "position_error.p90", fmt_error_percent),
    ("pos p99", "position_error.p99", fmt_error_percent),
    ("pos max", "position_error.max", fmt_error_percent),
    ("normal p50", "normal_error_deg.p50", fmt),
    ("normal p90", "normal_error_deg.p90", fmt),
    ("normal p99", "normal_error_deg.p99", fmt),
    ("relief rays/s", "relief_rays_per_second", fmt_rate),
    ("refer&shy;ence rays/s", "reference_rays_per_second", fmt_rate),
    ("samples/ray mean", "samples_per_ray.mean", fmt),
    ("samples/ray p99", "samples_per_ray.p99", fmt),
]
COLUMN_GROUPS = ('<tr><th rowspan="2">ray kind</th><th colspan="4">hits</th>'
                 '<th colspan="4">position error, % of bbox diagonal</th>'
                 '<th colspan="3">normal error, degrees</th><th colspan="2">throughput</th>'
                 '<th colspan="2">relief samples</th></tr>')


def metric_table(kinds, blocks):
    rows = [COLUMN_GROUPS, "<tr>" + "".join(f"<th>{h}</th>" for h, _, _ in COLUMNS) + "</tr>"]
    for kind in kinds:
        b = blocks[kind]
        cells = "".join(cell(kind, m, b[m], f(b[m])) for _, m, f in COLUMNS)
        rows.append(f'<tr><th class="kind">{esc(KIND_LABELS.get(kind, kind))}</th>{cells}</tr>')
    return '<div class="scroll"><table class="metrics">' + "\n".join(rows) + "</table></div>"


def targets_verdict(blocks):
    """(number of targets met, failed, unknown) over the TARGETS present in blocks."""
    states = [target_state(kind, metric, blocks[kind][metric])
              for kind, metrics in TARGETS.items() if kind in blocks for metric in metrics]
    return states.count("pass"), states.count("fail"), states.count("unknown")


def verdict_html(blocks):
    met, failed, unknown = targets_verdict(blocks)
    total = met + failed + unknown
    if total == 0:
        return '<span class="unknown">no targets</span>'
    if failed:
        return f'<span class="fail">{failed} of {total} targets missed</span>'
    if unknown:
        return f'<span class="unknown">{unknown} of {total} targets without data</span>'
    return f'<span class="pass">all {total} targets met</span>'


# ---------------------------------------------------------------------------------------------
# Plots (matplotlib, Agg, PNG).

def save(fig, path):
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plain_number(v):
    """0.00001 rather than 1e-05: tick labels are read as percentages."""
    return np.format_float_positional(v, precision=3, unique=False, fractional=False, trim="-")


def log_axis(axis, suffix="", values=()):
    """Log scale labelled with plain numbers; the 2-3-5 ticks get labels too when the data span
    less than about a decade and a half, so short ranges are not left with one label."""
    label = FuncFormatter(lambda v, _: plain_number(v) + suffix)
    axis.set_major_formatter(label)
    values = [v for v in values if v is not None and v > 0]
    if values and max(values) / min(values) < 30:
        axis.set_minor_locator(LogLocator(base=10, subs=(2, 3, 5)))
        axis.set_minor_formatter(label)
    else:
        axis.set_minor_formatter(NullFormatter())


def no_data(ax, what):
    ax.text(0.5, 0.5, f"no data for {what}", ha="center", va="center", transform=ax.transAxes,
            color="#666")


def cdf_points(cdf):
    """A report's position_error_cdf (quantiles, values) as (percent of the diagonal, fraction)
    points, where the error is positive (a log axis)."""
    q, v = cdf
    return [(100.0 * x, y) for x, y in zip(v, q) if x is not None and y is not None and x > 0]


def plot_error_cdfs(curves, path, title, target_label, what):
    """Position error CDFs on one log axis, the primary p99 target dashed: curves are (label,
    color or None, points) and need two points to be drawn."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6), layout="constrained")
    xs_all = []
    for label, color, pts in curves:
        if len(pts) < 2:
            continue
        xs, ys = zip(*pts)
        xs_all += xs
        ax.plot(xs, ys, label=label, color=color)
    ax.axvline(100 * TARGETS["primary"]["position_error.p99"][1], color="#888", ls="--", lw=1,
               label=target_label)
    if xs_all:
        ax.set_xscale("log")
        log_axis(ax.xaxis, "%", xs_all)
        ax.legend(fontsize=8, loc="lower right")
    else:
        no_data(ax, what)
    ax.set_xlabel("position error, % of bounding-box diagonal (log)")
    ax.set_ylabel("fraction of both-hit rays")
    ax.set_ylim(0, 1.01)
    ax.grid(True, which="major", alpha=0.3)
    ax.set_title(title, fontsize=10)
    save(fig, path)


def plot_cdf(rep, path):
    curves = [(KIND_LABELS.get(kind, kind), KIND_COLORS.get(kind),
               cdf_points(rep["summary"][kind]["cdf"])) for kind in rep["kinds"]]
    plot_error_cdfs(curves, path, "Position error CDF, all views", "primary p99 target",
                    "the position error CDF")


def plot_rates(rep, path):
    fig, ax = plt.subplots(figsize=(6.4, 3.6), layout="constrained")
    kinds = rep["kinds"]
    x = np.arange(len(kinds))
    width = 0.38
    drawn = []
    for offset, key, label, color in ((-width / 2, "relief_rays_per_second", "relief", "#1f77b4"),
                                      (width / 2, "reference_rays_per_second", "Embree reference",
                                       "#ff7f0e")):
        values = [rep["summary"][k][key] for k in kinds]
        xs = [xi + offset for xi, v in zip(x, values) if v is not None and v > 0]
        vs = [v for v in values if v is not None and v > 0]
        if vs:
            ax.bar(xs, vs, width, label=label, color=color)
            drawn += vs
        for xi, v in zip(x, values):
            if v is None or v <= 0:  # say that the bar is missing, not zero
                ax.text(xi + offset, 0.01, DASH, transform=ax.get_xaxis_transform(),
                        ha="center", va="bottom", color="#666")
    ax.set_xticks(x, [KIND_LABELS.get(k, k).replace(", ", ",\n") for k in kinds], fontsize=8)
    if drawn:
        ax.set_yscale("log")
        # Room above the bars for the legend.
        ax.set_ylim(min(drawn) / 3, max(drawn) * 8)
        ax.legend(fontsize=8, loc="upper left", ncol=2)
    else:
        no_data(ax, "throughput")
    ax.set_ylabel("rays per second (log)")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.set_title("Throughput per ray kind, all views", fontsize=10)
    save(fig, path)


def plot_legend(heatmap, path):
    fig = plt.figure(figsize=(6.4, 1.25))
    bar = fig.add_axes([0.04, 0.56, 0.92, 0.2])
    cmap = LinearSegmentedColormap.from_list("heatmap", heatmap["stops"])
    norm = LogNorm(vmin=heatmap["min"], vmax=heatmap["max"])
    cb = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=bar,
                      orientation="horizontal")
    cb.ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{plain_number(100 * v)}%"))
    cb.ax.tick_params(labelsize=8)
    bar.set_title(f"{heatmap['quantity'] or 'position error'} ({heatmap['scale'] or 'log10'} "
                  "scale), in %", fontsize=9)
    swatches = [Patch(facecolor=heatmap[k], edgecolor="#444", label=label) for k, label in (
        ("both_miss", "both miss"), ("relief_only", "relief hits, reference misses"),
        ("reference_only", "reference hits, relief misses"), ("no_ray", "no ray"))]
    fig.legend(handles=swatches, loc="lower center", ncol=4, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.0), handlelength=1.2, columnspacing=1.2)
    save(fig, path)


def sweep_series(sweep, metric, kind="primary"):
    """(K, grid N) -> [(texture size, value, bytes)] sorted by texture size; values may be None."""
    series = {}
    for run in sweep["runs"]:
        block = run["blocks"].get(kind)
        value = None if block is None else block[metric]
        series.setdefault(line_key(run), []).append((run["texture_size"], value, run["bytes"]))
    return {key: sorted(s, key=lambda t: t[0]) for key, s in sorted(series.items())}


def line_key(run):
    """The sweep's lines: one per (K, grid N), along T."""
    return run["max_layers"], run["grid_n"]


def number_text(v):
    return f"{int(v)}" if float(v).is_integer() else f"{v:g}"


def grid_label(n):
    return f"N = {number_text(n)}"


def line_label(key):
    return f"K = {key[0]}, {grid_label(key[1])}"


def line_styles(sweep):
    """(K, N) -> matplotlib style: a colour per N, so a grid's K = 1 and K > 1 lines sit side by
    side in one colour, K = 1 dashed (when the sweep has other K too) and a marker per K."""
    ks = sorted({r["max_layers"] for r in sweep["runs"]})
    ns = sorted({r["grid_n"] for r in sweep["runs"]})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    markers = "osD^v<>"
    return {(k, n): {"color": colors[ns.index(n) % len(colors)],
                     "ls": "--" if k == 1 and len(ks) > 1 else "-",
                     "marker": markers[ks.index(k) % len(markers)],
                     "mfc": "white" if k == 1 and len(ks) > 1 else None}
            for k in ks for n in ns}


def sweep_legend(ax, n_lines):
    ax.legend(fontsize=8, ncol=2 if n_lines > 4 else 1)


def texture_axis(ax, sweep):
    sizes = sorted({r["texture_size"] for r in sweep["runs"]})
    ax.set_xscale("log", base=2)
    ax.set_xticks(sizes, [f"{s:g}" for s in sizes])
    ax.minorticks_off()
    ax.set_xlabel("texture size T (texels per side)")


def plot_sweep_error(sweep, path):
    fig, (ax_err, ax_hit) = plt.subplots(1, 2, figsize=(10, 4.0), layout="constrained")
    styles = line_styles(sweep)
    drawn_err, drawn_hit = [], False
    for key, s in sweep_series(sweep, "position_error.p99").items():
        pts = [(t, 100 * v) for t, v, _ in s if v is not None and v > 0]
        if pts:
            ax_err.plot(*zip(*pts), label=line_label(key), **styles[key])
            drawn_err += [p[1] for p in pts]
    for key, s in sweep_series(sweep, "hit_agreement").items():
        pts = [(t, 100 * v) for t, v, _ in s if v is not None]
        if pts:
            ax_hit.plot(*zip(*pts), label=line_label(key), **styles[key])
            drawn_hit = True
    ax_err.axhline(100 * TARGETS["primary"]["position_error.p99"][1], color="#888", ls=":", lw=1,
                   label="target")
    ax_hit.axhline(100 * TARGETS["primary"]["hit_agreement"][1], color="#888", ls=":", lw=1,
                   label="target")
    for ax, drawn, title, ylabel in (
            (ax_err, drawn_err, "Primary position error p99", "% of bbox diagonal (log)"),
            (ax_hit, drawn_hit, "Primary hit agreement", "% of rays")):
        texture_axis(ax, sweep)
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
        if drawn:
            sweep_legend(ax, len(styles))
        else:
            no_data(ax, title.lower())
    if drawn_err:
        ax_err.set_yscale("log")
        log_axis(ax_err.yaxis, "%",
                 drawn_err + [100 * TARGETS["primary"]["position_error.p99"][1]])
    save(fig, path)


def plot_sweep_bytes(sweep, path):
    fig, (ax_bytes, ax_pareto) = plt.subplots(1, 2, figsize=(10, 4.0), layout="constrained")
    styles = line_styles(sweep)
    mib, errors = [], []
    for key, s in sweep_series(sweep, "position_error.p99").items():
        pts = [(t, b / (1 << 20)) for t, _, b in s if b is not None and b > 0]
        if pts:
            ax_bytes.plot(*zip(*pts), label=line_label(key), **styles[key])
            mib += [p[1] for p in pts]
        pts = [(b / (1 << 20), 100 * v) for _, v, b in s
               if v is not None and v > 0 and b is not None and b > 0]
        if pts:
            ax_pareto.plot(*zip(*pts), label=line_label(key), **styles[key])
            errors += [p[1] for p in pts]
    texture_axis(ax_bytes, sweep)
    ax_bytes.set_ylabel("MiB (log)")
    ax_bytes.set_title("Storage against texture size", fontsize=10)
    if mib:
        ax_bytes.set_yscale("log")
        log_axis(ax_bytes.yaxis, "", mib)
    if errors:
        ax_pareto.set_xscale("log")
        ax_pareto.set_yscale("log")
        log_axis(ax_pareto.xaxis, "", mib)
        log_axis(ax_pareto.yaxis, "%", errors)
    ax_pareto.set_xlabel("storage, MiB (log)")
    ax_pareto.set_ylabel("% of bbox diagonal (log)")
    ax_pareto.set_title("Primary position error p99 against storage", fontsize=10)
    for ax in (ax_bytes, ax_pareto):
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_lines():
            sweep_legend(ax, len(styles))
        else:
            no_data(ax, "storage")
    save(fig, path)


def plot_models_cdf(reps, names, path):
    """Primary position error CDF of every compare DIR on one plot (multi-DIR pages)."""
    curves = [(name, None, cdf_points(rep["summary"]["primary"]["cdf"])
               if "primary" in rep["summary"] else []) for rep, name in zip(reps, names)]
    plot_error_cdfs(curves, path, "Primary position error CDF, all models", "p99 target",
                    "the primary position error")


# ---------------------------------------------------------------------------------------------
# The sweep's verdict: does the error fall as the maps get finer, and at what storage cost?

def ratio_text(a, b):
    return f"{a / b:.3g}\u00d7" if a and b else DASH


def layer_sentences(sweep):
    """Single-layer against multi-layer maps: per (N, T) with a K = 1 run and a K > 1 one, what
    the K > 1 with the lowest primary p99 buys over K = 1, and for how many bytes."""
    by_cell = {}
    for run in sweep["runs"]:
        by_cell.setdefault((run["grid_n"], run["texture_size"]), []).append(run)

    def p99(run):
        return run["blocks"]["primary"]["position_error.p99"]

    sentences = []
    for (n, t), runs in sorted(by_cell.items()):
        single = next((r for r in runs if r["max_layers"] == 1), None)
        multi = [r for r in runs if r["max_layers"] > 1]
        if single is None or not multi:
            continue
        at = f"At {grid_label(n)}, T = {t:g}"
        measured = [r for r in multi if p99(r) is not None]
        if p99(single) is None or not measured:
            empty = sorted(r["max_layers"] for r in [single, *multi] if p99(r) is None)
            runs = "runs have" if len(empty) > 1 else "run has"
            sentences.append(f"{at}, K = 1 and K > 1 cannot be compared: the K = "
                             f"{', '.join(map(str, empty))} {runs} no both-hit primary rays.")
            continue
        best = min(measured, key=lambda r: (p99(r), r["bytes"] is None, r["bytes"] or 0))
        v0, v1 = p99(single), p99(best)
        verb = ("cuts primary p99 from" if v1 < v0 else "raises primary p99 from" if v1 > v0
                else "leaves primary p99 unchanged at")
        values = (f"{sig2(100 * v0)}% to {sig2(100 * v1)}%" if v1 != v0 else f"{sig2(100 * v0)}%")
        bytes_text = (f"for {fmt_bytes_ratio(best['bytes'], single['bytes'])} the bytes"
                      if best["bytes"] and single["bytes"] else "at a storage cost not recorded")
        h0 = single["blocks"]["primary"]["hit_agreement"]
        h1 = best["blocks"]["primary"]["hit_agreement"]
        hit_text = (f"; primary hit agreement goes from {fmt_percent_plain(h0)} to "
                    f"{fmt_percent_plain(h1)}"
                    if h0 is not None and h1 is not None else "")
        among = (" (the lowest of K = " + ", ".join(str(r["max_layers"]) for r in
                                                   sorted(measured, key=lambda r: r["max_layers"]))
                 + ")" if len(measured) > 1 else "")
        sentences.append(f"{at}, K = {best['max_layers']}{among} {verb} {values} {bytes_text}"
                         f"{hit_text}.")
    return sentences


def convergence_sentences(sweep):
    """One sentence per (K, grid N) line, from the data, and one on the cheapest run that meets
    the targets."""
    sentences = []
    target = TARGETS["primary"]["position_error.p99"][1]
    hit = sweep_series(sweep, "hit_agreement")
    for key, s in sweep_series(sweep, "position_error.p99").items():
        known = [(t, v, b) for t, v, b in s if v is not None]
        missing = [t for t, v, _ in s if v is None]
        label = line_label(key)
        note = (f" T = {', '.join(f'{t:g}' for t in missing)} had no both-hit primary rays and "
                f"{'is' if len(missing) == 1 else 'are'} left out." if missing else "")
        if len(known) < 2:
            sentences.append(f"{label}: too few runs with a primary position error to tell a "
                             f"trend.{note}")
            continue
        rises = [(a, b) for a, b in zip(known, known[1:]) if b[1] > a[1]]
        (t0, v0, b0), (t1, v1, b1) = known[0], known[-1]
        if not rises:
            trend = "falls monotonically as the maps get finer"
        else:
            steps = "; ".join(f"from {100 * a[1]:.3g}% at T = {a[0]:g} to {100 * b[1]:.3g}% at "
                              f"T = {b[0]:g}" for a, b in rises)
            trend = f"does not fall monotonically as the maps get finer: it rises {steps}"
        change = (f"{ratio_text(v0, v1)} lower" if v1 < v0 else
                  f"{ratio_text(v1, v0)} higher" if v1 > v0 else "unchanged")
        cost = (f"for {ratio_text(b1, b0)} the storage ({fmt_bytes_plain(b0)} to "
                f"{fmt_bytes_plain(b1)})" if b0 and b1 else "at a storage cost not recorded")
        hits = [v for t, v, _ in hit.get(key, []) if v is not None]
        hit_text = (f"; primary hit agreement goes from {fmt_percent_plain(hits[0])} to "
                    f"{fmt_percent_plain(hits[-1])}" if len(hits) >= 2 else "")
        sentences.append(
            f"{label}: the primary p99 position error {trend}. From T = {t0:g} to T = {t1:g} it "
            f"goes from {100 * v0:.3g}% to {100 * v1:.3g}% of the diagonal ({change}) {cost}"
            f"{hit_text}.{note}")

    def cheapest(runs):
        return min(runs, key=lambda r: (r["bytes"] is None, r["bytes"] or 0), default=None)

    def run_text(r):
        return (f"{line_label(line_key(r))}, T = {r['texture_size']:g} "
                f"({fmt_bytes_plain(r['bytes'])})")

    all_met = cheapest([r for r in sweep["runs"] if targets_verdict(r["blocks"])[1:] == (0, 0)])
    p99_met = cheapest([r for r in sweep["runs"]
                        if target_state("primary", "position_error.p99",
                                        r["blocks"]["primary"]["position_error.p99"]) == "pass"])
    p99_text = f"the primary p99 target ({100 * target:g}% of the diagonal)"
    if all_met:
        sentences.append(f"The cheapest run that meets every target is {run_text(all_met)}.")
    elif p99_met:
        sentences.append(f"No run meets every target; the cheapest that meets {p99_text} is "
                         f"{run_text(p99_met)}.")
    elif sweep["runs"]:
        sentences.append(f"No run meets {p99_text}.")
    return sentences


# ---------------------------------------------------------------------------------------------
# The page.

CSS = """
:root { --fg: #1d1f23; --muted: #5b6270; --line: #d5d9e0; --bg: #fbfbfc; --head: #eef1f5;
        --fail: #fbd4d4; --fail-fg: #8a1111; --pass: #e2f4e4; --unknown: #fff1c9;
        --worst: #e4e0f7; }
* { box-sizing: border-box; }
body { font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif;
       color: var(--fg); background: var(--bg); margin: 0 auto; padding: 16px 24px 48px;
       max-width: 1500px; }
h1 { font-size: 22px; margin: 0 0 4px; }
h2 { font-size: 19px; margin: 32px 0 8px; padding-top: 12px; border-top: 2px solid var(--line); }
h3 { font-size: 15px; margin: 20px 0 6px; }
p.meta, .muted { color: var(--muted); }
code { font-size: 12.5px; }
nav ul { margin: 4px 0; padding-left: 20px; }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: 2px 14px; margin: 8px 0; }
dl.facts dt { color: var(--muted); }
dl.facts dd { margin: 0; }
.scroll { overflow-x: auto; }
table { border-collapse: collapse; font-variant-numeric: tabular-nums; margin: 6px 0; }
th, td { border: 1px solid var(--line); padding: 3px 7px; text-align: right; }
th { background: var(--head); font-weight: 600; text-align: center; }
th.kind, td.left { text-align: left; white-space: nowrap; }
table.metrics td, table.metrics th { font-size: 12.5px; }
td.fail, span.fail { background: var(--fail); color: var(--fail-fg); font-weight: 600; }
td.pass, span.pass { background: var(--pass); }
td.unknown, span.unknown { background: var(--unknown); }
span.fail, span.pass, span.unknown { padding: 1px 6px; border-radius: 3px; }
td.worst { background: var(--worst); font-weight: 600; }
tr.total th, tr.total td { border-top: 2px solid var(--muted); }
tr.group th, tr.group td { border-top: 2px solid var(--muted); }
.plots { display: flex; flex-wrap: wrap; gap: 12px; align-items: flex-start; }
.plots img { max-width: 100%; height: auto; border: 1px solid var(--line); background: #fff; }
.images { display: grid; grid-template-columns: repeat(7, minmax(0, 1fr)); gap: 8px; }
.images figure { margin: 0; }
.images img { width: 100%; height: auto; display: block; border: 1px solid var(--line);
              background: #000; }
.images.small img { image-rendering: pixelated; }
.images .noimage { aspect-ratio: 1; display: flex; align-items: center; justify-content: center;
                  border: 1px dashed var(--line); color: var(--muted); font-size: 24px; }
figcaption { font-size: 12px; color: var(--muted); text-align: center; margin-top: 2px; }
details { margin: 6px 0 14px; }
summary { cursor: pointer; color: var(--muted); }
ul.sentences li { margin: 4px 0; }
@media (max-width: 1000px) { .images { grid-template-columns: repeat(3, minmax(0, 1fr)); } }
"""
# The style as the page carries it: one line, so every page does not repeat the script's text.
STYLE = " ".join(CSS.split())


def link_path(target, out_dir):
    """A relative, URL-quoted path from the page to target."""
    rel = os.path.relpath(os.path.abspath(target), os.path.abspath(out_dir))
    return urllib.parse.quote(rel.replace(os.sep, "/"))


class Page:
    def __init__(self, out_dir):
        self.out_dir = out_dir
        self.plot_dir = os.path.join(out_dir, "plots")
        self.missing = []

    def plot(self, name):
        return os.path.join(self.plot_dir, name)

    def img(self, path, alt, *, css_class=None, link=True):
        if not os.path.isfile(path):
            self.missing.append(path)
        src = link_path(path, self.out_dir)
        cls = f' class="{css_class}"' if css_class else ""
        tag = f'<img src="{src}" alt="{esc(alt)}"{cls}>'
        return f'<a href="{src}">{tag}</a>' if link else tag


def facts(items):
    return ('<dl class="facts">' + "".join(f"<dt>{k}</dt><dd>{v}</dd>" for k, v in items)
            + "</dl>")


def size_text(size):
    if size is None:
        return DASH
    return f"{fmt_int(size[0])} \u00d7 {fmt_int(size[1])}"


def view_text(view, fallback=None):
    if isinstance(view, (int, float)):
        return f"{int(view):02d}" if float(view).is_integer() else f"{view:g}"
    return esc(view if view is not None else fallback)


def plural(n, one, many):
    return f"{fmt_int(n)} {one if n == 1 else many}"


def layers_html(model):
    """The model's K and what the layers beyond the first cost and left over."""
    k = model["max_layers"]
    head = f"K = {k} {'crossing' if k == 1 else 'crossings'} per texel line"
    if not model["layers_recorded"]:
        return head + ' <span class="muted">(report.json records no layers; read as K = 1)</span>'
    cost = []
    if k == 1 and not model["extra_layers"]:
        cost.append("single-layer maps, as in the paper")
    elif model["extra_layers"] is not None:
        cost.append(plural(model["extra_layers"], "extra layer", "extra layers"))
    if k > 1 and model["single_layer_bytes"] and model["bytes"]:
        cost.append(f"{fmt_bytes_ratio(model['bytes'], model['single_layer_bytes'])} the "
                    f"{fmt_bytes(model['single_layer_bytes'])} of single-layer maps")
    left = []
    if model["crossings_beyond_layers"] is not None:
        left.append(f"{plural(model['crossings_beyond_layers'], 'crossing', 'crossings')} "
                    "beyond K (not stored)")
    if model["orientation_breaks"] is not None:
        breaks = plural(model["orientation_breaks"], "orientation break", "orientation breaks")
        left.append(f"{breaks} (texel lines whose crossings do not alternate front/back)")
    if model["overlap_ratio"] is not None:
        left.append(f"overlap ratio {fmt(model['overlap_ratio'], scale=100.0, suffix='%')}")
    return (head + (f" ({'; '.join(cost)})" if cost else "")
            + (f"; {', '.join(left)}" if left else ""))


# by_cell_class's kinds on the page: the hits of the camera rays and of Embree's mirror rays,
# which the relief traces as they are, so the cell is where the relief itself went wrong.
CELL_CLASS_KINDS = ("primary", "reflected_same_rays")
BAD_POSITION_ERROR = 0.01  # kBadPositionError in src/cuberelief/eval/compare.h: a hit this far off is elsewhere


def cell_class_label(name):
    if name == "W":
        return "W <span class=\"muted\">(empty, outside)</span>"
    if name == "B":
        return "B <span class=\"muted\">(enclosed)</span>"
    if name == "outside":
        return "outside the grid"
    return f"G, base case {esc(name)}"


def cell_class_table(summary):
    """Hits and bad hits per cell class for CELL_CLASS_KINDS, most bad hits first; None when no
    kind has by_cell_class (files written before it)."""
    kinds = [k for k in CELL_CLASS_KINDS
             if k in summary and summary[k]["by_cell_class"] is not None]
    if not kinds:
        return None
    classes = {k: summary[k]["by_cell_class"] for k in kinds}
    names = sorted({n for c in classes.values() for n in c},
                   key=lambda n: ([-classes[k].get(n, (0, 0))[1] for k in kinds], n))
    rows = ['<tr><th rowspan="2">cell class</th>' + "".join(
        f'<th colspan="3">{esc(KIND_LABELS.get(k, k))}</th>' for k in kinds) + "</tr>",
        "<tr>" + "<th>hits</th><th>bad</th><th>bad %</th>" * len(kinds) + "</tr>"]
    # The class with the largest share of bad hits, per kind: a class of few hits can have it.
    worst = {k: max((b / h for h, b in classes[k].values() if h and b), default=None)
             for k in kinds}

    def cells(hits, bad, mark):
        share = bad / hits if hits else None
        css = ' class="worst"' if mark and share is not None and share == mark else ""
        return (f"<td>{fmt_int(hits)}</td><td>{fmt_int(bad)}</td>"
                f"<td{css}>{fmt(share, scale=100.0, suffix='%')}</td>")

    for n in names:
        rows.append(f'<tr><th class="kind">{cell_class_label(n)}</th>'
                    + "".join(cells(*classes[k].get(n, (0, 0)), worst[k]) for k in kinds)
                    + "</tr>")
    rows.append('<tr class="total"><th class="kind">all classes</th>' + "".join(
        cells(sum(h for h, _ in classes[k].values()), sum(b for _, b in classes[k].values()),
              None) for k in kinds) + "</tr>")
    return ('<div class="scroll"><table class="metrics">' + "\n".join(rows) + "</table></div>"
            f'<p class="muted">Every ray that either backend hit, by the cell holding the hit '
            f"(the reference's, or the relief's where the reference missed). Bad: one backend "
            f"alone hit, or the two hits are more than {100 * BAD_POSITION_ERROR:g}% of the "
            "bounding-box diagonal apart. Rows by bad primary hits, most first; per kind the "
            "largest bad % is marked.</p>")


def compare_section(page, rep, name, anchor):
    mesh, model = rep["mesh"], rep["model"]
    out = [f'<section id="{anchor}"><h2>{esc(name)}</h2>']
    out.append(facts([
        ("mesh", f"<code>{esc(mesh['path'])}</code>, {fmt_int(mesh['faces'])} faces, "
                 f"bounding-box diagonal {fmt(mesh['bbox_diagonal'], '{:.4g}')}"),
        ("model", f"grid N = {fmt_int(model['grid_n'])}, texture size T = "
                  f"{fmt_int(model['texture_size'])}, {fmt_int(model['g_cells'])} G cells, "
                  f"{fmt_int(model['domain_faces'])} domain faces, {fmt_bytes(model['bytes'])}"
                  + (f" ({fmt_bytes(model['distance_bytes'])} of distances)"
                     if model["distance_bytes"] is not None else "")
                  + (f", <code>{esc(model['path'])}</code>" if model["path"] else
                     " (built in memory)")),
        *([("bytes", held_html(model["held"]))] if model.get("held") else []),
        ("layers", layers_html(model)),
        ("GL", f"{esc(rep['gl_renderer'])}; {esc(rep['gl_version'])}"),
        ("image", f"{size_text(rep['size'])} pixels per view, {len(rep['views'])} views, "
                  f"index of refraction {fmt(rep['ior'], '{:g}')}"),
        ("shaded PSNR", f"{fmt(rep['psnr'], '{:.1f}', suffix=' dB')} (mean over views)"),
        ("targets", verdict_html(rep["summary"])),
        ("input", f'<a href="{link_path(rep["file"], page.out_dir)}"><code>'
                  f'{esc(rep["file"])}</code></a>'),
    ]))
    out.append("<h3>All views</h3>")
    out.append(metric_table(rep["kinds"], rep["summary"]))
    classes = cell_class_table(rep["summary"])
    if classes is not None:
        out.append("<h3>Where the errors are</h3>" + classes)
    if rep["reconstruction"] is not None:
        out.append("<h3>Reconstruction per level of detail</h3>"
                   + reconstruction_table(rep["reconstruction"]))
    cdf, rates, legend = (f"{anchor}_cdf.png", f"{anchor}_rays_per_second.png",
                          f"{anchor}_heatmap_legend.png")
    plot_cdf(rep, page.plot(cdf))
    plot_rates(rep, page.plot(rates))
    plot_legend(rep["heatmap"], page.plot(legend))
    out.append('<div class="plots">'
               + page.img(page.plot(cdf), "position error CDF per ray kind", link=False)
               + page.img(page.plot(rates), "rays per second per backend and ray kind",
                          link=False) + "</div>")
    out.append("<h3>Views</h3>")
    out.append('<p class="muted">Heatmap colours (click an image for full size):</p>'
               + page.img(page.plot(legend), "heatmap legend", link=False))
    # Images smaller than their slot are magnified; show their pixels rather than a blur.
    small = rep["size"] is not None and rep["size"][0] is not None and rep["size"][0] < 256
    images_class = "images small" if small else "images"
    for view in rep["views"]:
        images, base = view["images"], rep["dir"]
        title = f"View {view_text(view['view'], view['dir'])}"
        out.append(f"<h3>{title} <span class=\"muted\">&middot; shaded PSNR "
                   f"{fmt(view['psnr'], '{:.1f}', suffix=' dB')} &middot; "
                   f"{verdict_html(view['blocks'])}</span></h3>")
        figures = [("reference (Embree), shaded", images["reference_shaded"]),
                   ("relief, shaded", images["relief_shaded"])]
        figures += [(f"error: {KIND_LABELS.get(k, k)}", images["error"][k]) for k in rep["kinds"]]
        out.append(f'<div class="{images_class}">' + "".join(
            "<figure>" + (page.img(os.path.join(base, p), f"{title}: {c}") if p is not None
                          else f'<div class="noimage">{DASH}</div>')
            + f"<figcaption>{esc(c)}</figcaption></figure>" for c, p in figures) + "</div>")
        extra = ""
        if images["side_by_side"]:
            side = link_path(os.path.join(base, images["side_by_side"]), page.out_dir)
            extra = f' &middot; <a href="{side}">side-by-side image</a>'
        out.append(f"<details><summary>{title} metrics{extra}</summary>"
                   + metric_table(rep["kinds"], view["blocks"]) + "</details>")
    out.append("</section>")
    return "\n".join(out)


def sweep_section(page, sweep, name, anchor):
    mesh = sweep["mesh"]
    ks = sorted({r["max_layers"] for r in sweep["runs"]})
    out = [f'<section id="{anchor}"><h2>{esc(name)}: convergence sweep</h2>']
    out.append(facts([
        ("mesh", f"<code>{esc(mesh['path'])}</code>, {fmt_int(mesh['faces'])} faces, "
                 f"bounding-box diagonal {fmt(mesh['bbox_diagonal'], '{:.4g}')}"),
        ("GL", esc(sweep["gl_renderer"])),
        ("views", ", ".join(view_text(v) for v in sweep["views"]) or DASH),
        ("image", f"{size_text(sweep['size'])} pixels per view"),
        ("runs", f"{len(sweep['runs'])}: K = " + ", ".join(str(k) for k in ks)
                 + (" crossing" if ks == [1] else " crossings") + " per texel line \u00d7 N = "
                 + ", ".join(number_text(n) for n in sorted({r["grid_n"] for r in sweep["runs"]}))
                 + " \u00d7 T = " + ", ".join(
                     number_text(t) for t in sorted({r["texture_size"] for r in sweep["runs"]}))),
        ("input", f'<a href="{link_path(sweep["file"], page.out_dir)}"><code>'
                  f'{esc(sweep["file"])}</code></a>'),
    ]))
    out.append('<ul class="sentences">' + "".join(
        f"<li>{esc(s)}</li>" for s in convergence_sentences(sweep)) + "</ul>")
    layers = layer_sentences(sweep)
    if layers:
        out.append("<h3>Single-layer against multi-layer maps</h3>"
                   '<ul class="sentences">' + "".join(f"<li>{esc(s)}</li>" for s in layers)
                   + "</ul>")
    err, size = f"{anchor}_error.png", f"{anchor}_storage.png"
    plot_sweep_error(sweep, page.plot(err))
    plot_sweep_bytes(sweep, page.plot(size))
    out.append('<div class="plots">'
               + page.img(page.plot(err), "primary error and hit agreement against T", link=False)
               + page.img(page.plot(size), "storage against T and error against storage",
                          link=False) + "</div>")
    head = ("<tr><th>K</th><th>grid N</th><th>T</th><th>G cells</th><th>domain faces</th>"
            "<th>extra layers</th><th>storage</th><th>bytes vs single layer</th><th>build s</th>"
            "<th>primary hit agree&shy;ment</th><th>primary pos p50</th>"
            "<th>primary pos p99</th><th>primary normal p90</th>"
            "<th>reflected same-ray hit agree&shy;ment</th>"
            "<th>refracted same-ray hit agree&shy;ment</th></tr>")
    rows = [head]
    empty = empty_block()
    previous = None
    for run in sorted(sweep["runs"], key=lambda r: (*line_key(r), r["texture_size"])):
        p = run["blocks"]["primary"]
        refl = run["blocks"].get("reflected_same_rays", empty)
        refr = run["blocks"].get("refracted_same_rays", empty)
        # A rule above the first run of each (K, N) line of the plots.
        group = ' class="group"' if previous is not None and line_key(run) != previous else ""
        previous = line_key(run)
        rows.append(
            f"<tr{group}><td>{run['max_layers']}</td><td>{fmt_int(run['grid_n'])}</td>"
            f"<td>{fmt_int(run['texture_size'])}</td>"
            f"<td>{fmt_int(run['g_cells'])}</td><td>{fmt_int(run['domain_faces'])}</td>"
            f"<td>{fmt_int(run['extra_layers'])}</td><td>{fmt_bytes(run['bytes'])}</td>"
            f"<td>{fmt_bytes_ratio(run['bytes'], run['single_layer_bytes'])}</td>"
            f"<td>{fmt(run['build_seconds'], '{:.3g}')}</td>"
            + cell("primary", "hit_agreement", p["hit_agreement"], fmt_percent(p["hit_agreement"]))
            + f"<td>{fmt_error_percent(p['position_error.p50'])}</td>"
            + cell("primary", "position_error.p99", p["position_error.p99"],
                   fmt_error_percent(p["position_error.p99"]))
            + cell("primary", "normal_error_deg.p90", p["normal_error_deg.p90"],
                   fmt(p["normal_error_deg.p90"]))
            + cell("reflected_same_rays", "hit_agreement", refl["hit_agreement"],
                   fmt_percent(refl["hit_agreement"]))
            + cell("refracted_same_rays", "hit_agreement", refr["hit_agreement"],
                   fmt_percent(refr["hit_agreement"])) + "</tr>")
    out.append('<p class="muted">K: surface crossings stored per texel line (1: the paper\'s '
               "single-layer maps). Bytes vs single layer: storage over what the same faces cost "
               "with K = 1. Position errors in % of the bounding-box diagonal, normal errors in "
               "degrees.</p>")
    out.append('<div class="scroll"><table class="metrics">' + "\n".join(rows) + "</table></div>")
    out.append("</section>")
    return "\n".join(out)


def overview(reps, names, anchors, page):
    """Multi-DIR pages: one line per model and the primary CDF of all of them."""
    rows = ["<tr><th>model</th><th>faces</th><th>K</th><th>N</th><th>T</th><th>storage</th>"
            "<th>bytes vs single layer</th>"
            "<th>primary hit agree&shy;ment</th><th>primary pos p99</th>"
            "<th>primary normal p90</th><th>reflected same-ray hit agree&shy;ment</th>"
            "<th>refracted same-ray hit agree&shy;ment</th><th>targets</th></tr>"]
    for rep, name, anchor in zip(reps, names, anchors):
        s, model = rep["summary"], rep["model"]
        empty = empty_block()
        p, refl, refr = (s.get(k, empty) for k in
                         ("primary", "reflected_same_rays", "refracted_same_rays"))
        rows.append(
            f'<tr><td class="left"><a href="#{anchor}">{esc(name)}</a></td>'
            f"<td>{fmt_int(rep['mesh']['faces'])}</td><td>{model['max_layers']}</td>"
            f"<td>{fmt_int(model['grid_n'])}</td><td>{fmt_int(model['texture_size'])}</td>"
            f"<td>{fmt_bytes(model['bytes'])}</td>"
            f"<td>{fmt_bytes_ratio(model['bytes'], model['single_layer_bytes'])}</td>"
            + cell("primary", "hit_agreement", p["hit_agreement"], fmt_percent(p["hit_agreement"]))
            + cell("primary", "position_error.p99", p["position_error.p99"],
                   fmt_error_percent(p["position_error.p99"]))
            + cell("primary", "normal_error_deg.p90", p["normal_error_deg.p90"],
                   fmt(p["normal_error_deg.p90"]))
            + cell("reflected_same_rays", "hit_agreement", refl["hit_agreement"],
                   fmt_percent(refl["hit_agreement"]))
            + cell("refracted_same_rays", "hit_agreement", refr["hit_agreement"],
                   fmt_percent(refr["hit_agreement"]))
            + f"<td>{verdict_html(s)}</td></tr>")
    plot_models_cdf(reps, names, page.plot("overview.primary_cdf.png"))
    return ("<h2>Overview</h2>"
            '<div class="scroll"><table class="metrics">' + "\n".join(rows) + "</table></div>"
            '<div class="plots">'
            + page.img(page.plot("overview.primary_cdf.png"),
                       "primary position error CDF per model", link=False) + "</div>")


def unique_names(dirs):
    """Section names from the folder names, made unique; anchors are safe for ids and files."""
    names, anchors, seen = [], [], {}
    for d in dirs:
        base = os.path.basename(os.path.normpath(os.path.abspath(d))) or "report"
        n = seen[base] = seen.get(base, 0) + 1
        name = base if n == 1 else f"{base} ({n})"
        anchor = "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
        names.append(name)
        anchors.append(anchor)
    return names, anchors


def render(reps, out_dir, title):
    page = Page(out_dir)
    os.makedirs(page.plot_dir, exist_ok=True)
    names, anchors = unique_names([r["dir"] for r in reps])
    compares = [(r, n, a) for r, n, a in zip(reps, names, anchors) if r["type"] == "compare"]
    body = []
    targets = "; ".join(target_text(k, m) for k, ms in TARGETS.items() for m in ms)
    body.append(f'<p class="meta">Relief raycaster against the Embree reference, ray by ray. '
                f"Targets: {esc(targets)}. Cells are "
                '<span class="pass">met</span>, <span class="fail">missed</span> or '
                '<span class="unknown">without data</span>; '
                f"{DASH} means no value (for example no rays that both backends hit).</p>")
    if len(reps) > 1:
        body.append("<nav><strong>Contents</strong><ul>" + "".join(
            f'<li><a href="#{a}">{esc(n)}</a>{" (sweep)" if r["type"] == "sweep" else ""}</li>'
            for r, n, a in zip(reps, names, anchors)) + "</ul></nav>")
    if len(compares) > 1:
        body.append(overview(*zip(*compares), page))
    for r, n, a in zip(reps, names, anchors):
        body.append(compare_section(page, r, n, a) if r["type"] == "compare"
                    else sweep_section(page, r, n, a))
    stamp = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    sources = ", ".join(f"<code>{esc(r['file'])}</code>" for r in reps)
    body.append(f'<p class="meta">Written by scripts/make_report.py at {esc(stamp)} from '
                f"{sources}.</p>")
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f"<title>{esc(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
            f"<h1>{esc(title)}</h1>\n" + "\n".join(body) + "\n</body>\n</html>\n"), page.missing


def write_atomically(path, text):
    """A failed run leaves no half-written page behind (and keeps the previous one)."""
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path) or ".", prefix=".index.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Writes an HTML report from `cuberelief compare` / `cuberelief sweep` "
                    "output folders.")
    parser.add_argument("dirs", nargs="+", metavar="DIR",
                        help="a folder holding report.json (compare) or sweep.json (sweep)")
    parser.add_argument("-o", "--output", metavar="OUT",
                        help="folder for index.html and plots/ (default: the only DIR)")
    parser.add_argument("--title", help="page title")
    args = parser.parse_args(argv)
    if args.output is None and len(args.dirs) > 1:
        parser.error("several DIRs need -o OUT")

    try:
        reps = [read_dir(d) for d in args.dirs]  # everything is checked before anything is written
    except ReportError as e:
        sys.stderr.write(f"make_report.py: error: {e}\n")
        return EXIT_BAD_INPUT
    out_dir = args.output or reps[0]["dir"]
    title = args.title
    if title is None:
        if len(reps) == 1 and reps[0]["type"] == "compare":
            title = f"cuberelief compare: {reps[0]['mesh']['path'] or reps[0]['dir']}"
        elif len(reps) == 1:
            title = f"cuberelief sweep: {reps[0]['mesh']['path'] or reps[0]['dir']}"
        else:
            title = "cuberelief accuracy report"
    try:
        os.makedirs(out_dir, exist_ok=True)
        text, missing = render(reps, out_dir, title)
        index = os.path.join(out_dir, "index.html")
        write_atomically(index, text)
    except OSError as e:
        sys.stderr.write(f"make_report.py: error: cannot write {e.filename or out_dir}: "
                         f"{e.strerror or e}\n")
        return EXIT_CANNOT_WRITE
    for path in missing:
        sys.stderr.write(f"make_report.py: warning: {path}: no such image; the page links it "
                         "anyway\n")
    print(index)
    return 0


if __name__ == "__main__":
    sys.exit(main())
