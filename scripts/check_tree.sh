#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The repository's shape, checked in seconds (scripts/test.sh runs it first; README "Layout"):
# - C++ formatted as .clang-format says (clang-format --dry-run --Werror);
# - src/ grouped: no source directly in src/, no folder of src/ but cmd/ with more than 12;
# - no function over 120 lines in src/, gpu/, reference/ or shaders/ (scripts/function_lengths.py);
# - no comment or document outside results/ citing a file the repository does not hold: the
#   design notes it once leaned on are src/DESIGN.md, and an issue tracker is no file of it.
# Prints every violation and exits 1 when there is any.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
status=0
fail() { echo "check_tree: $*" >&2; status=1; }

mapfile -t cxx < <(git ls-files '*.cpp' '*.h')
if ! out=$(clang-format --dry-run --Werror "${cxx[@]}" 2>&1); then
  echo "$out" | grep -E '^[^ ].*error:' | cut -d: -f1 | sort -u | sed 's/^/  /' >&2
  fail "C++ files not formatted (clang-format -i FILE)"
fi

top=$(git ls-files 'src/*.cpp' | grep -E '^src/[^/]+\.cpp$')
[ -z "$top" ] || fail "sources directly in src/ (put them in the folder of their stage): $top"
for d in $(git ls-files 'src/*.cpp' | grep -E '^src/[^/]+/' | cut -d/ -f2 | sort -u); do
  [ "$d" = cmd ] && continue
  n=$(git ls-files "src/$d/*.cpp" | grep -cE "^src/$d/[^/]+\.cpp$")
  [ "$n" -le 12 ] || fail "src/$d/ holds $n sources (at most 12: split it by concept)"
done

mapfile -t code < <(git ls-files 'src/*.cpp' 'src/*.h' 'gpu/*.cpp' 'gpu/*.h' 'reference/*.cpp' \
  'reference/*.h' 'shaders/*')
python3 scripts/function_lengths.py --max 120 "${code[@]}" >&2 || fail "functions over 120 lines"

cites=$(git grep -n -E '(^|[^/A-Za-z_])(FINDINGS|DEPENDENCIES)\.md|[Ii]ssue [0-9]' -- . ':!results' \
  ':!scripts/check_tree.sh')
[ -z "$cites" ] || { echo "$cites" | sed 's/^/  /' >&2; fail "citations of files that are not in the repository (cite src/DESIGN.md)"; }
exit $status
