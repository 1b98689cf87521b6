#!/usr/bin/env bash
# The tests docs/SAFETY.md cites exist, run from the repository root:
#   bash tests/cli/safety_citations.sh [BUILD_DIR]      (BUILD_DIR unused)
#
# The safety case cites tests by name, never by count. A citation is a suite
# name and a colon, then the suite's tests in backquotes:
#   test_engine: `a_silenced_channel_takes_torque_off_at_the_drive_within_sct`
# (up to the next suite name, table cell, list item or paragraph), or a path
# of the repository (tests/..., scripts/..., a module without its extension).
# Fails, naming each one:
#  - a cited test that its suite (tests/unit/<suite>.cpp or tests/vcan/) does
#    not register with cmocka_unit_test*(NAME...): a test defined but not
#    registered never runs, so it shows nothing;
#  - a cited suite that does not exist, a suite named without a test, a
#    path that does not exist, a count of tests after a suite's file.
# The mutants column of section 5 ("mutants killed", the campaign's
# tests/mutants/catalogue.py): every name cited there is a mutant of the
# catalogue, and every mutant of the catalogue is cited by some claim.
# The checkers are then run on documents of one line, one citation broken each
# way, and must fail naming it.
# Ends with "safety_citations.sh: N passed, M failed"; exit 0 only if M = 0.
set -uo pipefail

doc=docs/SAFETY.md
if [ ! -f "$doc" ] || [ ! -d tests/unit ]; then
  echo "safety_citations.sh: run from the repository root" >&2
  exit 2
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# shellcheck source=tests/cli/lib.bash
source "$(dirname "$0")/lib.bash"

# check_citations DOC: print each citation of DOC that is not found; exit 1
# when there is one (or when DOC cites no test at all).
check_citations() {
  python3 - "$1" <<'EOF'
import glob, os, re, sys

doc = sys.argv[1]
text = open(doc, encoding="utf-8").read()
dirs = "tests|scripts|docs|config|can_protocol|hal|firmware|channel_a|channel_b|sim"
path_re = re.compile(r"(?<![\w/.-])((?:%s)/[A-Za-z0-9_./-]*[A-Za-z0-9_/])" % dirs)
token_re = re.compile(
    r"`(?P<quoted>[^`\n]+)`"
    r"|(?<![\w/.-])(?P<marker>test_[a-z0-9_]+):"
    r"|(?<![\w/.-])(?P<bare>test_[a-z0-9_]+)\b(?![./])"
    r"|(?P<path>(?<![\w/.-])(?:" + dirs + r")/[A-Za-z0-9_./-]*[A-Za-z0-9_/])"
    r"|(?P<scope>\||\n[ \t]*\n|\n[ \t]*(?:[-*]|\d+\.)[ \t])"
)
ident_re = re.compile(r"[a-z_][a-z0-9_]*$")
problems = []
cited = 0
paths = 0
sources = {}


def line_of(pos):
    return text.count("\n", 0, pos) + 1


def registered(suite):
    if suite not in sources:
        sources[suite] = None
        for d in ("tests/unit", "tests/vcan"):
            f = "%s/%s.cpp" % (d, suite)
            if os.path.isfile(f):
                sources[suite] = (f, " ".join(open(f, encoding="utf-8").read().split()))
    return sources[suite]


def check_path(p, pos, end):
    global paths
    paths += 1
    count = re.match(r"`?\s*\(\d+\)", text[end:])
    if count:
        problems.append("%s:%d: a count of tests after %s (cite them by name): %s"
                        % (doc, line_of(pos), p, count.group(0).strip("` ")))
    if os.path.exists(p) or (not p.endswith("/") and glob.glob(glob.escape(p) + ".*")):
        return
    problems.append("%s:%d: no such file or folder: %s" % (doc, line_of(pos), p))


def close(suite, names, pos):
    global cited
    if suite is None:
        return
    src = registered(suite)
    if src is None:
        problems.append("%s:%d: %s: no suite tests/unit/%s.cpp or tests/vcan/%s.cpp"
                        % (doc, line_of(pos), suite, suite, suite))
        return
    if not names:
        problems.append("%s:%d: %s: cited without a test name" % (doc, line_of(pos), suite))
    for name, at in names:
        cited += 1
        if not re.search(r"cmocka_unit_test\w*\( ?%s ?[,)]" % re.escape(name), src[1]):
            problems.append("%s:%d: %s: no test `%s` registered in %s"
                            % (doc, line_of(at), suite, name, src[0]))


suite, names, suite_pos = None, [], 0
for m in token_re.finditer(text):
    kind = m.lastgroup
    if kind == "marker" or kind == "scope":
        close(suite, names, suite_pos)
        suite, names, suite_pos = m.group("marker"), [], m.start()  # None for a scope
    elif kind == "quoted":
        q = m.group("quoted")
        if path_re.fullmatch(q):
            check_path(q, m.start(), m.end())
        elif suite is not None and ident_re.match(q):
            names.append((q, m.start()))
    elif kind == "bare":
        problems.append("%s:%d: %s: cited without a test name (write %s: `test_name`, or its file)"
                        % (doc, line_of(m.start()), m.group("bare"), m.group("bare")))
    elif kind == "path":
        check_path(m.group("path"), m.start(), m.end())
close(suite, names, suite_pos)

for p in problems:
    print(p)
if cited == 0:
    print("%s: cites no test by name" % doc)
    sys.exit(1)
if problems:
    sys.exit(1)
print("%s: %d cited tests registered, %d paths found" % (doc, cited, paths))
EOF
}

# check_mutants DOC [CATALOGUE_DIR]: print each mutant name of DOC's section 5
# column "mutants killed" that the catalogue lacks, and each catalogue mutant
# no claim cites; exit 1 when there is one.
check_mutants() {
  python3 - "$1" "${2:-tests/mutants}" <<'EOF'
import re, sys

doc, catdir = sys.argv[1], sys.argv[2]
sys.path.insert(0, catdir)
import catalogue

names = {m.name for m in catalogue.MUTANTS}
text = open(doc, encoding="utf-8").read()
sec = re.search(r"^## 5\..*?(?=^## |\Z)", text, re.M | re.S)
problems = []
cited = {}
column = None
if sec is None:
    problems.append("%s: no section 5" % doc)
else:
    start = text.count("\n", 0, sec.start()) + 1
    for i, line in enumerate(sec.group(0).splitlines()):
        if not line.startswith("|"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if column is None:
            if "mutants killed" in cells:
                column = cells.index("mutants killed")
            continue
        if column >= len(cells) or re.fullmatch(r":?-+:?", cells[0]):
            continue
        for q in re.findall(r"`([^`\n]+)`", cells[column]):
            cited.setdefault(q, start + i)
    if column is None:
        problems.append("%s: section 5 has no column \"mutants killed\"" % doc)
for q, line in sorted(cited.items(), key=lambda kv: kv[1]):
    if q not in names:
        problems.append("%s:%d: no mutant `%s` in %s/catalogue.py" % (doc, line, q, catdir))
for n in sorted(names - set(cited)):
    problems.append("%s: mutant `%s` of the catalogue is cited by no claim" % (doc, n))
for p in problems:
    print(p)
if problems:
    sys.exit(1)
print("%s: %d mutants cited, every one in the catalogue and every one of it cited" % (doc, len(cited)))
EOF
}

# --- the safety case as it is ----------------------------------------------
echo "citations of $doc"
if check_citations "$doc" >"$tmp/out" 2>&1; then
  sed 's/^/  /' "$tmp/out"
  pass
else
  fail "$doc cites what does not exist" "$tmp/out"
fi
echo "mutants of $doc"
if check_mutants "$doc" >"$tmp/out" 2>&1; then
  sed 's/^/  /' "$tmp/out"
  pass
else
  fail "$doc and tests/mutants/catalogue.py disagree" "$tmp/out"
fi

# --- the checker on documents of one line each ---------------------------------
# one_line TEXT: a document holding the one line TEXT, in $tmp/one.md.
one_line() { printf '# doc\n\n%s\n' "$1" >"$tmp/one.md"; }

one_line '| a fault is latched | test_voter: `a_fault_survives_every_reset`; `tests/cli/plc_check.sh` |'
if check_citations "$tmp/one.md" >"$tmp/out" 2>&1; then
  pass
else
  fail "a good citation is refused" "$tmp/out"
fi

# must_fail DESCRIPTION EXPECTED TEXT: the document of the line TEXT must be
# refused with EXPECTED in the output.
must_fail() {
  one_line "$3"
  if check_citations "$tmp/one.md" >"$tmp/out" 2>&1; then
    fail "$1: accepted" "$tmp/out"
  elif ! grep -qF -- "$2" "$tmp/out"; then
    fail "$1: the output does not name $2" "$tmp/out"
  else
    pass
  fi
}
must_fail "a test renamed" "test_voter: no test \`a_fault_survives_any_reset\`" \
  '| c | test_voter: `a_fault_survives_any_reset` |'
must_fail "a function of the suite that is not a registered test" "no test \`feed\` registered" \
  '| c | test_srdo_receiver: `feed` |'
must_fail "a suite that does not exist" "test_votr: no suite" \
  '| c | test_votr: `a_fault_survives_every_reset` |'
must_fail "a suite named alone" "test_voter: cited without a test name" '| c | test_voter |'
must_fail "a suite with words for its tests" "test_voter: cited without a test name" \
  '| c | test_voter: the fault tests |'
must_fail "a file that does not exist" "no such file or folder: tests/cli/plc_checks.sh" \
  '| c | `tests/cli/plc_checks.sh` |'
must_fail "a count of tests" "a count of tests after tests/unit/test_voter.cpp" \
  '| c | tests/unit/test_voter.cpp (18) |'

# --- the mutants checker on a catalogue of two and documents of one claim ---------
mkdir -p "$tmp/cat"
cat >"$tmp/cat/catalogue.py" <<'EOF'
from collections import namedtuple
Mutant = namedtuple("Mutant", "name")
MUTANTS = [Mutant("voter_trip_not_latched"), Mutant("srdo_crc_ignored")]
EOF
# mutants_doc ROW: a section 5 with the one claim ROW.
mutants_doc() {
  printf '# doc\n\n## 5. Claims\n\n| claim | shown by | mutants killed |\n|---|---|---|\n%s\n' \
    "$1" >"$tmp/one.md"
}
mutants_doc '| c | test_voter: `a_fault_survives_every_reset` | `voter_trip_not_latched`, `srdo_crc_ignored` |'
if check_mutants "$tmp/one.md" "$tmp/cat" >"$tmp/out" 2>&1; then
  pass
else
  fail "a good mutants column is refused" "$tmp/out"
fi
mutants_doc '| c | t | `voter_trip_not_latched`, `srdo_crc_ignored`, `voter_trip_unlatched` |'
if check_mutants "$tmp/one.md" "$tmp/cat" >"$tmp/out" 2>&1; then
  fail "a mutant that is not in the catalogue: accepted" "$tmp/out"
elif ! grep -qF 'no mutant `voter_trip_unlatched`' "$tmp/out"; then
  fail "a mutant that is not in the catalogue: not named" "$tmp/out"
else
  pass
fi
mutants_doc '| c | t | `voter_trip_not_latched` |'
if check_mutants "$tmp/one.md" "$tmp/cat" >"$tmp/out" 2>&1; then
  fail "a catalogue mutant cited by no claim: accepted" "$tmp/out"
elif ! grep -qF 'mutant `srdo_crc_ignored` of the catalogue is cited by no claim' "$tmp/out"; then
  fail "a catalogue mutant cited by no claim: not named" "$tmp/out"
else
  pass
fi

summary safety_citations.sh
