#!/usr/bin/env bash
# The PLC of an older commit, for side-by-side runs of the end-to-end
# benchmark (make bench-e2e-baseline). Run from the repository root, on the
# host (not in a guest):
#   bash tests/bench/baseline_build.sh REV
# Extracts REV's tree with git archive into build/baseline/REV (slashes of
# REV as '_'; re-extracted only when REV names another commit than the tree
# there: a branch that moved), then builds that tree's own plc program with
# its own Makefile (`make build/bin/plc` there, BUILD=build: REV's sources,
# flags and libraries, today's compilers). A tree, not a `git worktree`:
# the repository's list of worktrees stays as it is. Prints the program's
# path as the last line of stdout (the build's output goes to stderr).
# Exit status: 0 built; 2 bad usage or REV is no commit; else make's.
set -euo pipefail
me=baseline_build.sh
rev=${1:?usage: bash tests/bench/baseline_build.sh REV}
[ -f config/ga_ol.toml ] || { echo "$me: run from the repository root" >&2; exit 2; }
hash=$(git rev-parse --verify --quiet "$rev^{commit}") ||
  { echo "$me: '$rev' names no commit of this repository" >&2; exit 2; }
dir=build/baseline/${rev//\//_}
have=""
[ -f "$dir/.rev" ] && have=$(<"$dir/.rev")
if [ "$have" != "$hash" ]; then
  echo "$me: $rev = $hash into $dir (git archive)" >&2
  rm -rf "$dir"
  mkdir -p "$dir"
  git archive --format=tar "$hash" | tar -x -C "$dir"
  echo "$hash" >"$dir/.rev"  # last: an interrupted extraction is redone
fi
echo "$me: building $dir/build/bin/plc (its own Makefile)" >&2
${MAKE:-make} --no-print-directory -C "$dir" BUILD=build build/bin/plc >&2
echo "$dir/build/bin/plc"
