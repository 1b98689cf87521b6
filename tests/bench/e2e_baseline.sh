#!/usr/bin/env bash
# Before and after in one guest: the end-to-end benchmark
# (tests/bench/e2e_reaction.sh, each run with its own floor) for a baseline
# build's plc, then for this build's, and a table of both side by side.
# Runs INSIDE scripts/with-vcan, from the repository root
# (make bench-e2e-baseline BASELINE=REV, which builds the baseline first
# with tests/bench/baseline_build.sh):
#   scripts/with-vcan bash tests/bench/e2e_baseline.sh BUILD BASELINE_PLC LABEL_OLD LABEL_NEW
# The same player, echo and cell (BUILD/bench) for both; the environment of
# e2e_reaction.sh applies to both runs (E2E_BENCH_TRIPS, E2E_FLOOR_TRIPS,
# E2E_BENCH_PERIOD, E2E_STRACE, E2E_STRACE_TRIPS). Outputs in
# out/bench-e2e-baseline (E2E_PLC=BASELINE_PLC) and out/bench-e2e; the table
# also in out/bench-e2e-baseline/compare.txt. Figures: reaction and floor
# p50, p99 and max of each run, the reaction over its own floor, new/old;
# with E2E_STRACE=1 also the syscalls per cycle strace counted.
# Exit status: the first non-zero status of the two runs, else 0; 2 on bad
# usage.
set -uo pipefail
me=e2e_baseline.sh
usage="usage: scripts/with-vcan bash tests/bench/e2e_baseline.sh BUILD BASELINE_PLC LABEL_OLD LABEL_NEW"
build=${1:?$usage}
old_plc=${2:?$usage}
old_label=${3:?$usage}
new_label=${4:?$usage}
old_out=out/bench-e2e-baseline
new_out=out/bench-e2e
[ -x "$old_plc" ] || { echo "$me: $old_plc is no program" >&2; exit 2; }

echo "== $me: baseline $old_label ($old_plc)"
E2E_PLC=$old_plc bash tests/bench/e2e_reaction.sh "$build" "$old_out"
rc_old=$?
echo "== $me: current $new_label ($build/bin/plc)"
E2E_PLC=$build/bin/plc bash tests/bench/e2e_reaction.sh "$build" "$new_out"
rc_new=$?

# Bash builtins only: a fork costs tens of ms in the guest.
# figures DIR PREFIX: the figures of one run into PREFIX_* variables.
figures() {
  local dir=$1 pre=$2 l w v
  local -A f=([r50]=- [r99]=- [rmax]=- [f50]=- [f99]=- [fmax]=- [q50]=- [q99]=- [sa]=- [sb]=-)
  if [ -f "$dir/summary.txt" ]; then
    while IFS= read -r l; do
      case $l in
        'reaction t1 - t0 (us):'*)
          read -r -a w <<<"${l#*:}"
          f[r50]=${w[1]:--} f[r99]=${w[3]:--} f[rmax]=${w[5]:--} ;;
        'floor p50 '*)
          read -r -a w <<<"$l"
          f[f50]=${w[2]:--} f[f99]=${w[4]:--} f[fmax]=${w[6]:--} ;;
        'ratio reaction p50 / floor p50: '*)
          v=${l#*: }; f[q50]=${v%% *} ;;
        'ratio reaction p99 / floor p99: '*)
          v=${l#*: }; f[q99]=${v%% *} ;;
        'strace syscalls per cycle, channel a: '*)
          v=${l#*: }; f[sa]=${v%% *} ;;
        'strace syscalls per cycle, channel b: '*)
          v=${l#*: }; f[sb]=${v%% *} ;;
      esac
    done <"$dir/summary.txt"
  fi
  for v in "${!f[@]}"; do printf -v "${pre}_$v" '%s' "${f[$v]}"; done
}
# centi VAR X: X (an integer or a decimal with up to two places) in hundredths, or empty.
centi() {
  local int frac
  if [[ $2 =~ ^([0-9]+)(\.([0-9]{1,2}))?$ ]]; then
    int=${BASH_REMATCH[1]} frac=${BASH_REMATCH[3]}
    frac=${frac}00
    printf -v "$1" '%d' $(( 10#$int * 100 + 10#${frac:0:2} ))
  else
    printf -v "$1" '%s' ''
  fi
}
# newold VAR NEW OLD: NEW / OLD with two decimals, or -.
q=""
newold() {
  local n o r
  centi n "$2"
  centi o "$3"
  if [ -n "$n" ] && [ -n "$o" ] && [ "$o" -gt 0 ]; then
    r=$(( (n * 100 + o / 2) / o ))
    printf -v "$1" '%d.%02d' $((r / 100)) $((r % 100))
  else
    printf -v "$1" '-'
  fi
}

figures "$old_out" o
figures "$new_out" n
{
  printf '%-32s %16s %16s %8s\n' "figure" "$old_label" "$new_label" "new/old"
  for row in "r50:reaction p50 (us)" "r99:reaction p99 (us)" "rmax:reaction max (us)" \
             "f50:floor p50 (us)" "f99:floor p99 (us)" "fmax:floor max (us)" \
             "q50:reaction p50 / floor p50" "q99:reaction p99 / floor p99" \
             "sa:strace syscalls/cycle A" "sb:strace syscalls/cycle B"; do
    key=${row%%:*}
    ov=o_$key nv=n_$key
    [ "$key" = sa ] || [ "$key" = sb ] && [ "${!ov}" = - ] && [ "${!nv}" = - ] && continue
    newold q "${!nv}" "${!ov}"
    printf '%-32s %16s %16s %8s\n' "${row#*:}" "${!ov}" "${!nv}" "$q"
  done
  echo "(same guest, same player and echo; each run's floor measured just before its PLC run: $old_out, $new_out)"
} | tee "$old_out/compare.txt"
exit $(( rc_old != 0 ? rc_old : rc_new ))
