#!/usr/bin/env bash
# Checks of the fault campaign's judge (tests/faults/analyze.py), run from
# the repository root:  bash tests/cli/fault_judge.sh
#
# Its drive is written from the ICD alone; these candump logs of STO halves
# show that it decides as can_protocol's receiver does (can_protocol/ICD.md,
# the corner cases):
#  - the halves of two cycles interleaved (A's two before B's two, as the
#    PLC sends them after a stall) are two pairs, torque stays on;
#  - the later cycle's pair completed first skips a counter: torque off;
#  - the same half twice within SRVT is a duplicate; a fifth waiting half of
#    one kind overflows;
#  - a remote frame, an FD frame and a DLC code above 8 on an STO COB-ID are
#    each a wrong format, not skipped;
#  - each waiting half expires on its own SRVT;
#  - an SCT timeout resynchronises: it drops the halves waiting (as the
#    simulator's drive does when it resets its receiver), and the timers
#    run in time order.
# Ends with "fault_judge.sh: N passed, M failed"; exit status 0 only if M = 0.
set -uo pipefail
export PYTHONDONTWRITEBYTECODE=1
. tests/cli/lib.bash
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# judge NAME EXPECTED LINE...: the drive's events ("on"/"off:cause", in
# order, comma-separated) for a log of the given candump -L lines.
judge() {
  local name=$1 want=$2; shift 2
  printf '%s\n' "$@" >"$tmp/$name.log"
  local got
  got=$(python3 - "$tmp/$name.log" <<'PY' 2>&1
import sys
sys.path.insert(0, "tests/faults")
from analyze import Drive, read_candump
d = Drive(srvt_us=10000, sct_us=50000)
frames = read_candump(sys.argv[1], every_format=True)
for t, cob, data, classic in frames:
    d.frame(t, cob, data, classic)
d.finish(frames[-1][0] + 1)
print(",".join("on" if p else "off:" + c for _, p, c in d.events))
PY
)
  if [ "$got" = "$want" ]; then pass; else
    echo "$name: got '$got', expected '$want'" >"$tmp/why"; fail "$name" "$tmp/why"; fi
}

# STO pair halves: normal A5/run with counter C, and its inverted frame.
n() { python3 -c "
import sys; sys.path.insert(0, 'tests/thirdparty')
from icd_producer import crc8_autosar as c
p = bytes([0xA5, 0, $1]); print((p + bytes([c(bytes([1, 1]) + p)])).hex().upper())"; }
i() { python3 -c "print(bytes(b ^ 0xFF for b in bytes.fromhex('$(n "$1")')).hex().upper())"; }
N7=$(n 7) N8=$(n 8) N9=$(n 9) N10=$(n 10) N11=$(n 11) I7=$(i 7) I8=$(i 8)

judge interleaved on \
  "(1.000000) vcan0 101#$N7" "(1.000100) vcan0 101#$N8" \
  "(1.000300) vcan0 102#$I7" "(1.000400) vcan0 102#$I8"
judge later_pair_first on,off:counter_skipped,on \
  "(1.000000) vcan0 101#$(n 6)" "(1.000100) vcan0 102#$(i 6)" \
  "(1.020000) vcan0 101#$N7" "(1.020100) vcan0 101#$N8" \
  "(1.020300) vcan0 102#$I8" "(1.020400) vcan0 102#$I7"
judge duplicate off:duplicate_half,on \
  "(1.000000) vcan0 101#$N7" "(1.000100) vcan0 101#$N7" "(1.000300) vcan0 102#$I7"
judge overflow off:waiting_overflow,off:not_inverted \
  "(1.000000) vcan0 101#$N7" "(1.000100) vcan0 101#$N8" "(1.000200) vcan0 101#$N9" \
  "(1.000300) vcan0 101#$N10" "(1.000400) vcan0 101#$N11" "(1.000500) vcan0 102#$I7"
judge remote off:wrong_format,off:srvt_timeout \
  "(1.000000) vcan0 101#$N7" "(1.000100) vcan0 101#R" "(1.000300) vcan0 102#$I7" \
  "(1.030000) vcan0 10F#00"
judge fd off:wrong_format,off:srvt_timeout \
  "(1.000000) vcan0 101#$N7" "(1.000100) vcan0 102##0$I7" "(1.000200) vcan0 102#$I7" \
  "(1.030000) vcan0 10F#00"
judge dlc_code_above_8 off:wrong_format \
  "(1.000000) vcan0 101#$N7" "(1.000100) vcan0 102#${I7}00000000_9"
judge sct_drops_waiting_halves on,off:sct_timeout,off:srvt_timeout \
  "(1.000000) vcan0 101#$(n 5)" "(1.000100) vcan0 102#$(i 5)" \
  "(1.049600) vcan0 101#$(n 6)" "(1.050600) vcan0 102#$(i 6)" "(1.080000) vcan0 10F#00"
judge each_half_expires off:srvt_timeout,off:srvt_timeout \
  "(1.000000) vcan0 101#$N7" "(1.005000) vcan0 101#$N8" "(1.030000) vcan0 10F#00"

summary fault_judge.sh
