#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Opens a report page in headless Chromium, saves a full-page screenshot and checks that it is a
working, self-contained page.

    check_report_chromium.py INDEX_HTML SCREENSHOT_PNG [--chromium PATH] [--width PX]

Checks, each named when it fails:
  - every src/href in the page is relative (no network, no absolute paths), and no <script>
    loads a file;
  - every <img> loaded (complete and naturalWidth > 0 once window.onload fired);
  - the rendered text shows no "None"/"nan" (missing values must read as a dash);
  - the screenshot is not blank: enough pixels differ from the background colour.

The page is not trusted to report on itself: a copy of it, with a <base> pointing at the page's
folder (so its relative links resolve exactly as they do for the original) and a small load
handler, is written to a temporary folder, and Chromium's --dump-dom output of that copy is read.
Exit status: 0 all checks pass, 1 a check failed, 2 usage or Chromium missing or not working.
"""
import argparse
import html.parser
import os
import re
import shutil
import subprocess
import sys
import tempfile
import urllib.parse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402
import numpy as np  # noqa: E402

# A page of text, tables and images covers far more than this; a blank or background-only
# screenshot covers (almost) nothing. Colour differences below the threshold are PNG/antialias
# noise, not content.
MIN_CONTENT_FRACTION = 0.02
COLOR_THRESHOLD = 8 / 255
# Chromium cannot make a surface much taller than this; longer pages are cut off at it.
MAX_SCREENSHOT_HEIGHT = 16000
# Budget of virtual time Chromium lets the page run before it dumps the DOM or screenshots;
# local files load in far less.
VIRTUAL_TIME_BUDGET_MS = 10000
CHROMIUM_TIMEOUT_S = 120

PROBE = """<script>
window.addEventListener("load", function () {
  var images = Array.prototype.slice.call(document.images);
  var failed = images.filter(function (i) { return !(i.complete && i.naturalWidth > 0); });
  var b = document.body;
  b.dataset.checkImagesLoaded = (images.length - failed.length) + "/" + images.length;
  b.dataset.checkImagesFailed =
      failed.map(function (i) { return i.getAttribute("src"); }).join("\\n");
  b.dataset.checkPageHeight = Math.ceil(document.documentElement.scrollHeight);
  b.dataset.checkText = b.innerText.slice(0, 200000);
});
</script>"""


class LinkCollector(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.links, self.external_scripts = [], []

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if name in ("src", "href") and value is not None:
                self.links.append((tag, name, value))
        if tag == "script" and any(n == "src" for n, _ in attrs):
            self.external_scripts.append(dict(attrs)["src"])


def non_relative_links(text):
    parser = LinkCollector()
    parser.feed(text)
    bad = [f"<{t} {n}=\"{v}\">" for t, n, v in parser.links
           if urllib.parse.urlsplit(v).scheme not in ("", "data") or v.startswith(("/", "//"))]
    bad += [f'<script src="{s}">' for s in parser.external_scripts]
    return bad


def chromium(exe, profile, *args):
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
           "--disable-extensions", "--disable-background-networking", "--mute-audio",
           f"--user-data-dir={profile}", f"--virtual-time-budget={VIRTUAL_TIME_BUDGET_MS}",
           *args]
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=CHROMIUM_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        sys.stderr.write(f"check_report_chromium.py: chromium took over {CHROMIUM_TIMEOUT_S} s: "
                         f"{' '.join(cmd)}\n")
        sys.exit(2)


def body_data(dom):
    """The data-check-* attributes of <body> in Chromium's dumped DOM."""
    match = re.search(r"<body\b([^>]*)>", dom)
    if not match:
        return {}
    attrs = {}
    for name, value in re.findall(r'data-check-([a-z-]+)="([^"]*)"', match.group(1)):
        attrs[name] = html.unescape(value)
    return attrs


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("index_html")
    parser.add_argument("screenshot_png")
    parser.add_argument("--chromium", default=shutil.which("chromium") or "/usr/bin/chromium",
                        help="the Chromium binary (default: chromium on PATH)")
    parser.add_argument("--width", type=int, default=1400, help="viewport width in pixels")
    args = parser.parse_args()

    if not (os.path.isfile(args.chromium) and os.access(args.chromium, os.X_OK)):
        sys.stderr.write(f"check_report_chromium.py: chromium not found at '{args.chromium}'; "
                         "install it (apt-get install -y --no-install-recommends chromium) and "
                         "configure again\n")
        return 2
    page = Path(args.index_html).resolve()
    try:
        text = page.read_text(encoding="utf-8")
    except OSError as e:
        sys.stderr.write(f"check_report_chromium.py: {page}: {e.strerror}\n")
        return 2

    failures = []
    bad_links = non_relative_links(text)
    if bad_links:
        failures.append(f"{len(bad_links)} links are not relative: " + ", ".join(bad_links[:5]))

    base = f'<base href="{page.parent.as_uri()}/">'
    head = re.search(r"<head\b[^>]*>", text, re.IGNORECASE)
    if not head:
        sys.stderr.write(f"check_report_chromium.py: {page}: no <head> element\n")
        return 1
    probe_text = text[:head.end()] + base + PROBE + text[head.end():]

    with tempfile.TemporaryDirectory(prefix="check_report_") as tmp:
        probe = Path(tmp, "page.html")
        probe.write_text(probe_text, encoding="utf-8")
        profile = Path(tmp, "profile")

        dump = chromium(args.chromium, profile, f"--window-size={args.width},1000", "--dump-dom",
                        probe.as_uri())
        data = body_data(dump.stdout)
        if dump.returncode != 0 or "images-loaded" not in data:
            sys.stderr.write(f"check_report_chromium.py: chromium did not render {page} "
                             f"(exit {dump.returncode}); its stderr ends:\n"
                             + "\n".join(dump.stderr.splitlines()[-15:]) + "\n")
            return 2

        loaded, total = (int(x) for x in data["images-loaded"].split("/"))
        print(f"{page}: {loaded} of {total} images loaded")
        if total == 0:
            failures.append("the page has no images")
        if loaded != total:
            names = [n for n in data.get("images-failed", "").split("\n") if n]
            failures.append(f"{total - loaded} of {total} images did not load: "
                            + ", ".join(urllib.parse.unquote(n) for n in names))
        shown = re.findall(r"\b(?:None|NaN|nan|null|undefined)\b", data.get("text", ""))
        if shown:
            failures.append(f"the page shows {sorted(set(shown))} where a value should be "
                            "(missing values must read as a dash)")

        height = min(max(int(data.get("page-height", "1000")), 200), MAX_SCREENSHOT_HEIGHT)
        screenshot = Path(args.screenshot_png).resolve()
        screenshot.parent.mkdir(parents=True, exist_ok=True)
        if screenshot.exists():
            screenshot.unlink()
        shot = chromium(args.chromium, profile, f"--window-size={args.width},{height}",
                        "--hide-scrollbars", f"--screenshot={screenshot}", probe.as_uri())
        if shot.returncode != 0 or not screenshot.is_file():
            sys.stderr.write(f"check_report_chromium.py: chromium wrote no screenshot "
                             f"{screenshot} (exit {shot.returncode}); its stderr ends:\n"
                             + "\n".join(shot.stderr.splitlines()[-15:]) + "\n")
            return 2

    pixels = matplotlib.image.imread(str(screenshot))[..., :3]
    flat = pixels.reshape(-1, 3)
    colors, counts = np.unique(np.round(flat * 255).astype(np.uint8), axis=0, return_counts=True)
    background = colors[counts.argmax()] / 255.0
    content = float(np.mean(np.abs(flat - background).max(axis=1) > COLOR_THRESHOLD))
    print(f"{screenshot}: {pixels.shape[1]}x{pixels.shape[0]}, {100 * content:.1f}% of pixels "
          f"differ from the background {tuple(int(255 * c) for c in background)}")
    if content < MIN_CONTENT_FRACTION:
        failures.append(f"the screenshot {screenshot} is blank: only {100 * content:.2f}% of "
                        f"pixels differ from the background (need {100 * MIN_CONTENT_FRACTION}%)")

    for f in failures:
        print(f"FAIL: {page}: {f}", file=sys.stderr)
    if not failures:
        print(f"{page}: all checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
