#!/usr/bin/env bash
# The boundary rule the documents state is the rule the code keeps, run from
# the repository root:
#   bash tests/cli/bounds_inclusive.sh [BUILD_DIR]      (default: build)
#
#  - docs/CHECKS.md, "Common rules", states that every bound is inclusive
#    (its sentence "Every bound is inclusive: a value equal to its bound
#    passes.") and that a non-finite value fails;
#  - docs/SAFETY.md, section 2, states the same sentence and no other rule
#    (nothing "strictly" inside a bound, nothing exclusive);
#  - the code: BUILD_DIR/tests/test_bounds_inclusive runs each of the five
#    checks (tcp, joint velocity, joint acceleration, distance, approach)
#    exactly at its bound (must pass) and one step past it (must fail) in
#    both channels, and passes; each check has both tests registered.
# The document check is then run on a copy of SAFETY.md that states the
# strict rule, and must fail naming it.
# Ends with "bounds_inclusive.sh: N passed, M failed"; exit 0 only if M = 0.
set -uo pipefail

build=${1:-build}
if [ ! -f docs/CHECKS.md ] || [ ! -f docs/SAFETY.md ]; then
  echo "bounds_inclusive.sh: run from the repository root" >&2
  exit 2
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# shellcheck source=tests/cli/lib.bash
source "$(dirname "$0")/lib.bash"

# check_docs CHECKS SAFETY: print what disagrees; exit 1 when anything does.
check_docs() {
  python3 - "$1" "$2" <<'EOF'
import re, sys

RULE = "Every bound is inclusive: a value equal to its bound passes."
checks_path, safety_path = sys.argv[1], sys.argv[2]


def section(path, heading_re):
    text = open(path, encoding="utf-8").read()
    m = re.search(r"^(#+) " + heading_re + r".*$", text, re.M)
    if not m:
        return None
    level = len(m.group(1))
    rest = text[m.end():]
    end = re.search(r"^#{1,%d} " % level, rest, re.M)
    return " ".join((rest[:end.start()] if end else rest).split())


problems = []
common = section(checks_path, r"Common rules")
if common is None:
    problems.append(f"{checks_path}: no section \"Common rules\"")
else:
    if RULE not in common:
        problems.append(f"{checks_path}, Common rules: does not state \"{RULE}\"")
    if not re.search(r"non-finite value fails", common):
        problems.append(f"{checks_path}, Common rules: does not state that a non-finite value fails")
two = section(safety_path, r"2\. ")
if two is None:
    problems.append(f"{safety_path}: no section 2")
else:
    if RULE not in two:
        problems.append(f"{safety_path}, section 2: does not state \"{RULE}\"")
    for word in ("strictly", "exclusive", "strict "):
        if word in two:
            problems.append(f"{safety_path}, section 2: says \"{word.strip()}\" (the rule is inclusive)")
    if not re.search(r"not a number fails|non-finite value fails", two):
        problems.append(f"{safety_path}, section 2: does not state that a non-finite value fails")
for p in problems:
    print(p)
sys.exit(1 if problems else 0)
EOF
}

echo "the documents: docs/CHECKS.md (Common rules) and docs/SAFETY.md (section 2) state one rule"
if check_docs docs/CHECKS.md docs/SAFETY.md >"$tmp/docs" 2>&1; then
  pass
else
  fail "the documents do not state the same inclusive rule" "$tmp/docs"
fi

echo "the code: each check exactly at its bound and one step past it, in both channels"
suite="$build/tests/test_bounds_inclusive"
src=tests/unit/test_bounds_inclusive.cpp
if [ ! -x "$suite" ]; then
  fail "$suite not found (make all)"
else
  "$suite" >"$tmp/suite" 2>&1
  rc=$?
  if [ "$rc" -eq 0 ] && grep -q '^\[  PASSED  \] [1-9][0-9]* test' "$tmp/suite" &&
    ! grep -q 'FAILED' "$tmp/suite"; then
    pass
  else
    fail "$suite: exit $rc, not every test passed" "$tmp/suite"
  fi
fi
registered=$(tr -s ' \n' ' ' <"$src" | grep -o 'cmocka_unit_test( *[a-z0-9_]* *)' | tr -d ' ')
for check in tcp_speed joint_velocity joint_acceleration distance approach_velocity; do
  at=$(grep -Ec "\(an?_${check}_exactly_at_its[a-z0-9_]*_passes" <<<"$registered")
  past=$(grep -Ec "\(an?_${check}_(one_step|below)[a-z0-9_]*_fails" <<<"$registered")
  if [ "$at" -ge 1 ] && [ "$past" -ge 1 ]; then
    pass
  else
    fail "$src: $check has $at test(s) at its bound and $past past it registered (1 each at least)"
  fi
done

echo "the document check fails on a safety case that states the strict rule"
sed 's/Every bound is inclusive: a value equal to its bound passes\./A check passes only when its value is strictly inside its bound./' \
  docs/SAFETY.md >"$tmp/SAFETY.md"
if check_docs docs/CHECKS.md "$tmp/SAFETY.md" >"$tmp/broken" 2>&1; then
  fail "the strict rule in section 2 was not noticed" "$tmp/broken"
elif grep -q 'section 2: does not state' "$tmp/broken" && grep -q 'says "strictly"' "$tmp/broken"; then
  pass
else
  fail "the strict rule in section 2 was not named" "$tmp/broken"
fi

summary bounds_inclusive.sh
