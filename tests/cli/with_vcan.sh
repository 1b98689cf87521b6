#!/usr/bin/env bash
# Self-check of scripts/with-vcan, run from the repository root:
#   bash tests/cli/with_vcan.sh [BUILD_DIR]      (BUILD_DIR is ignored)
#
# On each backend this host has (WITH_VCAN_TEST_BACKENDS, default: native
# where the host kernel has vcan; uml; uml with the xstate shim forced on, so
# that its path runs on every host; qemu, forced), the same checks:
#  - `with-vcan true` exits 0 (stdin as the caller has it, TMPDIR unset);
#  - `with-vcan sh -c 'echo out; echo err >&2; exit 7' </dev/null` exits 7,
#    with "out" alone on stdout and "err" alone on stderr, beside with-vcan's
#    own line naming the backend;
#  - one run of an inner script, with stdin closed, finds: vcan0 and vcan1
#    UP; the working directory (one with a space in it), an exported
#    variable, HOME and the uid unchanged; arguments with spaces, quotes,
#    '$HOME', '*' and '' intact; stdin /dev/null; WITH_VCAN_GUEST=1 in a
#    guest and for a nested with-vcan there, whatever the caller set, and
#    dropped natively where the kernel is not a guest's (a host); candump seeing the frame
#    that cansend sent on vcan0; and the register-state check: 3 processes
#    of 3 threads each doing vectorised floating-point work at once
#    (build/vcan-guest/fp-stress, the widest ISA the guest offers) give the
#    digest the same work gave on the host, bit for bit;
#  - WITH_VCAN_TIMEOUT=1 gives status 125 and a message (guests);
#  - no temporary directory and no guest process is left behind.
# The runs of one backend go concurrently (several guest boots at once),
# which also checks that concurrent runs do not clash.
# Ends with "with_vcan.sh: N passed, M failed"; exit status 0 only if M = 0.
set -uo pipefail

root=$PWD
wv=$root/scripts/with-vcan
if [ ! -x "$wv" ]; then
  echo "with_vcan.sh: run from the repository root ($wv not found)" >&2
  exit 2
fi

unset WITH_VCAN_KEEP  # the check that nothing is left behind needs the default
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir "$tmp/t" "$tmp/work dir"
export TMPDIR=$tmp/t  # with-vcan makes its temporary directories here

passed=0
failed=0
pass() { passed=$((passed + 1)); }
fail() {  # fail DESCRIPTION [DETAIL FILE...]
  failed=$((failed + 1))
  echo "  FAIL: $1"
  shift
  local f
  for f in "$@"; do
    [ -s "$f" ] && sed "s|^|    $(basename "$f") \| |" "$f" | head -n 40
  done
  return 0
}
check() {  # check DESCRIPTION CONDITION... (the condition is a command)
  local what=$1; shift
  if "$@"; then pass; else fail "$what"; fi
}

# The inner script of one boot: cwd, environment, interfaces, can-utils.
cat >"$tmp/inner.sh" <<'EOF'
#!/bin/bash
echo "args=$(printf '%s|' "$@")"
echo "stdin=$(readlink /proc/self/fd/0)"
echo "cwd=$PWD"
echo "probe=${WITH_VCAN_PROBE-unset}"
echo "home=$HOME"
echo "uid=$(id -u)"
echo "guest=${WITH_VCAN_GUEST-unset}"
if [ -n "${WITH_VCAN_GUEST:-}" ]; then
  # A nested with-vcan runs natively in the guest: it keeps the variable
  # there, and drops it where the kernel's command line is not a guest's.
  probe='echo "${WITH_VCAN_GUEST-unset}"'
  echo "nested=$(WITH_VCAN_BACKEND=native "$WV" sh -c "$probe" 2>/dev/null)"
  printf 'BOOT_IMAGE=/boot/vmlinuz root=/dev/sda1 ro quiet\n' >"$HOST_CMDLINE"
  echo "nested_on_host=$(WITH_VCAN_PROC_CMDLINE=$HOST_CMDLINE WITH_VCAN_BACKEND=native \
    "$WV" sh -c "$probe" 2>/dev/null)"
fi
for n in vcan0 vcan1; do echo "link $n: $(ip -o link show dev "$n" 2>&1)"; done
d=$(mktemp -d)
candump -n 1 -L vcan0 >"$d/dump" 2>&1 &
p=$!
for _ in $(seq 50); do  # until candump, once bound, has seen a frame
  cansend vcan0 123#DEADBEEF || break
  sleep 0.1
  kill -0 "$p" 2>/dev/null || break
done
kill "$p" 2>/dev/null
wait "$p"
echo "candump: $(cat "$d/dump")"
rm -rf "$d"
if [ -n "${FP_EXPECT:-}" ]; then
  "$FP_STRESS" --processes 3 --threads 3 --iterations "$FP_ITERATIONS" --expect "$FP_EXPECT" >"$FP_OUT" 2>&1
  echo "fp-stress: $?"
fi
EOF

# run NAME CMD... (stdin as given to run), with TMPDIR=$tmp/t/NAME: writes
# $tmp/NAME.out, .err and .rc.
run() {
  local name=$1; shift
  mkdir -p "$tmp/t/$name"
  TMPDIR=$tmp/t/$name "$@" >"$tmp/$name.out" 2>"$tmp/$name.err"
  echo $? >"$tmp/$name.rc"
}

# The register-state work, done on the host first: its digest is what every
# worker in every guest must give.
# Iterations per worker: about 0.2 s of a guest's time each (QEMU's TCG
# emulates AVX2 some 900 times slower than the host runs it).
fp=$root/build/vcan-guest/fp-stress
declare -A fp_iterations=([native]=1000000 [uml]=1000000 [qemu]=10000) fp_expect=()
for n in 1000000 10000; do
  [ -x "$fp" ] && fp_expect[$n]=$("$fp" --iterations "$n" | sed -n 's/^worker 0\.0 .*digest=\([0-9a-f]*\)$/\1/p')
  [ -n "${fp_expect[$n]:-}" ] || fail "fp-stress gives a digest on the host ($fp: make vcan-guest builds it)"
done

# The backends to check.
if [ -n "${WITH_VCAN_TEST_BACKENDS:-}" ]; then
  read -r -a backends <<<"$WITH_VCAN_TEST_BACKENDS"
else
  backends=()
  WITH_VCAN_BACKEND=native "$wv" true >/dev/null 2>&1 && backends+=(native)
  if command -v linux.uml >/dev/null 2>&1 || [ -x /usr/bin/linux.uml ]; then
    backends+=(uml uml+shim)
  fi
  command -v qemu-system-x86_64 >/dev/null 2>&1 && backends+=(qemu)
fi

rc() { cat "$tmp/$1.rc" 2>/dev/null || echo none; }
out() { cat "$tmp/$1.out" 2>/dev/null; }
own() { grep -v '^with-vcan: ' "$tmp/$1.err" 2>/dev/null; }  # CMD's stderr alone
expect_rc() {  # expect_rc NAME STATUS DESCRIPTION
  if [ "$(rc "$1")" = "$2" ]; then pass; else
    fail "$3: exit status $(rc "$1"), expected $2" "$tmp/$1.out" "$tmp/$1.err"
  fi
}
inner() { sed -n "s/^$1//p" "$tmp/inner.out"; }

# check_backend NAME: the runs on one backend, all at once, then the checks.
check_backend() {
  local b=$1 be=${1%+shim} shim=auto guest=yes
  [ "$b" != "$be" ] && shim=on
  [ "$be" = native ] && guest=
  echo "  backend $b"
  rm -rf "${tmp:?}"/t/* "$tmp"/*.out "$tmp"/*.err "$tmp"/*.rc "$tmp/fp.out"
  export WITH_VCAN_BACKEND=$be WITH_VCAN_XSTATE_SHIM=$shim
  local iterations=${fp_iterations[$be]}
  export FP_STRESS=$fp FP_ITERATIONS=$iterations FP_EXPECT=${fp_expect[$iterations]:-} FP_OUT=$tmp/fp.out
  # Set by the caller, as a careless root user might: only a guest's CMD may keep it.
  export WV=$wv HOST_CMDLINE=$tmp/host-cmdline WITH_VCAN_GUEST=1
  local start end pids=()
  start=$EPOCHREALTIME
  # stdin as the caller has it (a terminal, or none in CI); TMPDIR unset
  run true env -u TMPDIR "$wv" true & pids+=($!)
  # stdin from /dev/null
  run exit7 "$wv" sh -c 'echo out; echo err >&2; exit 7' </dev/null & pids+=($!)
  # stdin closed; in a directory with a space; odd arguments
  # shellcheck disable=SC2016  # a literal $HOME, which must stay one
  (cd "$tmp/work dir" && export WITH_VCAN_PROBE=hello &&
    run inner "$wv" bash "$tmp/inner.sh" 'a b' "c'd" '$HOME' '*' '' <&-) & pids+=($!)
  if [ -n "$guest" ]; then
    WITH_VCAN_TIMEOUT=1 run timeout "$wv" sleep 60 & pids+=($!)
  fi
  wait "${pids[@]}"
  end=$EPOCHREALTIME
  unset WITH_VCAN_BACKEND WITH_VCAN_XSTATE_SHIM FP_EXPECT WITH_VCAN_GUEST

  # 1. exit statuses, and the backend named
  expect_rc true 0 "[$b] with-vcan true"
  expect_rc exit7 7 "[$b] with-vcan sh -c 'echo out; echo err >&2; exit 7' </dev/null"
  check "[$b] with-vcan names the backend it used on stderr" grep -q "^with-vcan: backend $be\b" "$tmp/exit7.err"
  if [ "$shim" = on ]; then
    check "[$b] the xstate shim was loaded" grep -q "xstate shim asked for" "$tmp/exit7.err"
  fi
  # 2. stdout and stderr apart
  check "[$b] stdout of CMD comes back on stdout, alone" [ "$(out exit7)" = out ]
  check "[$b] stderr of CMD comes back on stderr, alone" [ "$(own exit7)" = err ]
  # 3. interfaces up
  expect_rc inner 0 "[$b] with-vcan bash inner.sh ... <&- (stdin closed)"
  local n
  for n in vcan0 vcan1; do
    if inner "link $n: " | grep -Eq "$n: <([A-Z_]+,)*UP[,>]"; then pass; else
      fail "[$b] $n is UP inside: '$(inner "link $n: ")'" "$tmp/inner.err"
    fi
  done
  # 4. working directory, environment, arguments
  check "[$b] the working directory arrives ($tmp/work dir)" [ "$(inner cwd=)" = "$tmp/work dir" ]
  check "[$b] an exported variable arrives (WITH_VCAN_PROBE=hello)" [ "$(inner probe=)" = hello ]
  check "[$b] HOME and the uid arrive" [ "$(inner home=)|$(inner uid=)" = "$HOME|$(id -u)" ]
  local expected="a b|c'd|\$HOME|*||"
  if [ "$(inner args=)" = "$expected" ]; then pass; else
    fail "[$b] arguments survive: got '$(inner args=)', expected '$expected'" "$tmp/inner.err"
  fi
  check "[$b] stdin of CMD is /dev/null inside: '$(inner stdin=)'" [ "$(inner stdin=)" = /dev/null ]
  # 4a. WITH_VCAN_GUEST=1 only where the clock is a guest's own (set by the caller here)
  if [ -n "$guest" ]; then
    check "[$b] WITH_VCAN_GUEST=1 in the guest: '$(inner guest=)'" [ "$(inner guest=)" = 1 ]
    check "[$b] a nested with-vcan in the guest keeps WITH_VCAN_GUEST: '$(inner nested=)'" \
      [ "$(inner nested=)" = 1 ]
    check "[$b] natively on a kernel with-vcan did not boot, WITH_VCAN_GUEST is dropped: '$(inner nested_on_host=)'" \
      [ "$(inner nested_on_host=)" = unset ]
  else
    check "[$b] natively on the host, an inherited WITH_VCAN_GUEST is dropped: '$(inner guest=)'" \
      [ "$(inner guest=)" = unset ]
  fi
  # 5. can-utils
  if inner "candump: " | grep -Eq 'vcan0 123#DEADBEEF$'; then pass; else
    fail "[$b] candump sees the frame of cansend vcan0 123#DEADBEEF: '$(inner "candump: ")'" "$tmp/inner.err"
  fi
  # 6. the register state of concurrent processes and threads
  if [ -n "${fp_expect[$iterations]:-}" ]; then
    if [ "$(inner "fp-stress: ")" = 0 ]; then
      pass
      echo "    $(tail -n 1 "$tmp/fp.out"), $iterations iterations each"
    else
      fail "[$b] 9 workers' vectorised FP work inside gives the host's digest ${fp_expect[$iterations]}" "$tmp/fp.out"
    fi
  fi
  # 7. the timeout
  if [ -n "$guest" ]; then
    if [ "$(rc timeout)" = 125 ] && grep -q 'timeout' "$tmp/timeout.err"; then pass; else
      fail "[$b] WITH_VCAN_TIMEOUT=1 with-vcan sleep 60: status $(rc timeout), expected 125 and a message" "$tmp/timeout.err"
    fi
  fi
  # 8. nothing left behind
  local left procs
  left=$(find "$tmp/t" -mindepth 2 -maxdepth 2 -name 'with-vcan.*' 2>/dev/null)
  check "[$b] no temporary directory left behind: ${left:-none}" [ -z "$left" ]
  procs=$(pgrep -af "(linux.uml|qemu-system).*init=$tmp/" 2>/dev/null)
  check "[$b] no guest process left behind: ${procs:-none}" [ -z "$procs" ]
  awk -v b="$b" -v n="${#pids[@]}" -v s="$start" -v e="$end" \
    'BEGIN { printf "    the %d with-vcan runs on %s took %.1f s together\n", n, b, e - s }'
}

for b in "${backends[@]}"; do
  check_backend "$b"
done
echo "with_vcan.sh: backends ${backends[*]}: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
