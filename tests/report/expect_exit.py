#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Runs a command that must end in one particular way: passes only when the command exits with
the expected status, its output matches a regular expression and the given files do not exist.
A plain WILL_FAIL would also pass when the command fails for an unrelated reason (a missing
tool, a crash), and ctest's PASS_REGULAR_EXPRESSION ignores the exit status.

    expect_exit.py --rc N --output REGEX [--absent PATH ...] -- COMMAND [ARG ...]
"""
import argparse
import os
import re
import subprocess
import sys


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rc", type=int, required=True, help="the exit status expected")
    parser.add_argument("--output", required=True,
                        help="regular expression that stdout+stderr must match")
    parser.add_argument("--absent", action="append", default=[],
                        help="a file the command must not have written (removed first)")
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("no command given")

    for path in args.absent:
        if os.path.exists(path):
            os.remove(path)
    run = subprocess.run(command, capture_output=True, text=True)
    output = run.stdout + run.stderr
    sys.stdout.write(output)

    problems = []
    if run.returncode != args.rc:
        problems.append(f"expected exit status {args.rc}, got {run.returncode}")
    if not re.search(args.output, output):
        problems.append(f"output does not match /{args.output}/")
    problems += [f"{p} was written" for p in args.absent if os.path.exists(p)]
    for p in problems:
        print(f"expect_exit: {p}", file=sys.stderr)
    if not problems:
        print(f"expect_exit: exited as expected (status {run.returncode})")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
