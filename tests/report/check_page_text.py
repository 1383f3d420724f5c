#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Checks what a report page says: its text (tags dropped, entities decoded, white space folded
to single spaces) must match every --has regular expression and none of the --lacks ones.
Chromium's check (check_report_chromium.py) proves the page loads; this one that the parts a
change added are there, and absent where the input has no data for them.

    check_page_text.py INDEX_HTML [--has REGEX ...] [--lacks REGEX ...]

Exit status: 0 all match, 1 a pattern failed (each is named), 2 the page cannot be read.
"""
import argparse
import html
import re
import sys


def page_text(markup):
    markup = re.sub(r"<(style|script)\b.*?</\1>", " ", markup, flags=re.S | re.I)
    text = html.unescape(re.sub(r"<[^>]+>", " ", markup)).replace("\u00ad", "")
    return re.sub(r"\s+", " ", text)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("index_html")
    parser.add_argument("--has", action="append", default=[], metavar="REGEX")
    parser.add_argument("--lacks", action="append", default=[], metavar="REGEX")
    args = parser.parse_args()
    try:
        with open(args.index_html, encoding="utf-8") as f:
            text = page_text(f.read())
    except OSError as e:
        sys.stderr.write(f"check_page_text.py: {args.index_html}: {e.strerror}\n")
        return 2
    failures = [f"no text matches /{p}/" for p in args.has if not re.search(p, text)]
    for p in args.lacks:
        m = re.search(p, text)
        if m:
            failures.append(f"the text matches /{p}/ but must not: "
                            f"...{text[max(m.start() - 60, 0):m.end() + 60]}...")
    for f in failures:
        print(f"FAIL: {args.index_html}: {f}", file=sys.stderr)
    if not failures:
        print(f"{args.index_html}: {len(args.has)} patterns found, {len(args.lacks)} absent")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
