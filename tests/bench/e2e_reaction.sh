#!/usr/bin/env bash
# End-to-end reaction benchmark, and the PLC processes' resident memory.
# Runs INSIDE scripts/with-vcan, from the repository root:
#   scripts/with-vcan bash tests/bench/e2e_reaction.sh BUILD OUTDIR
# (`make bench-e2e`). Re-times the shipped cell (E2E_BENCH_PERIOD ms, default
# 20: the user-mode-linux guest's one CPU cannot carry two channels at 4 ms;
# `cell`: the cell as written, for a host with native vcan) with
# scripts/cell-retime, starts both PLC channel processes (BUILD/bin/plc; each
# raises itself to SCHED_FIFO 80 and locks its memory when permitted, and is
# started under chrt -f 80 as well when chrt may), waits until both run, then
# BUILD/bench/e2e_reaction (the six drives and the handle, SCHED_FIFO 90:
# above the PLC, as the simulator in scripts/demo-vcan; other hardware on a
# real machine) for E2E_BENCH_TRIPS trips (default 1000). Before the PLCs
# are stopped (SIGTERM) it reads VmSize, VmLck, VmHWM, VmRSS and the parts
# of VmRSS (RssAnon, RssFile, RssShmem) of each from /proc/PID/status.
# Writes OUTDIR/summary.txt, OUTDIR/trips.csv, OUTDIR/rss.txt, the cell used,
# the PLCs' event logs (a.jsonl, b.jsonl) and stderr; prints the summary, the
# checks the PLCs named for their trips (all of them) and the memory lines,
# and asserts that each channel named joint_acceleration for at least as many
# trips as were measured (the rows of trips.csv). Exit status: that of
# e2e_reaction when non-zero (0: every trip measured, every decision on the
# violating cycle; see its file header), else 1 when a PLC did not start or
# did not stop cleanly or a channel named joint_acceleration for fewer trips
# than were measured, 2 on bad usage. PLC_FLASHED=1: the flashed pair
# (scripts/target-run, the images in QEMU) in place of the processes; their
# memory lines are then the QEMU processes', and they are powered off
# (SIGKILL) at the end.
set -uo pipefail
build=${1:?usage: scripts/with-vcan bash tests/bench/e2e_reaction.sh BUILD OUTDIR}
out=${2:?usage: scripts/with-vcan bash tests/bench/e2e_reaction.sh BUILD OUTDIR}
period=${E2E_BENCH_PERIOD:-20}
trips=${E2E_BENCH_TRIPS:-1000}
cell=config/ga_ol.toml
plc=$build/bin/plc
tool=$build/bench/e2e_reaction
me=e2e_reaction.sh

for f in "$plc" "$tool" "$cell"; do
  [ -e "$f" ] || { echo "$me: $f missing (make all build/bench/e2e_reaction, from the repository root)" >&2; exit 2; }
done
for n in vcan0 vcan1; do
  ip link show dev "$n" 2>/dev/null | grep -q UP ||
    { echo "$me: $n is not up; run it as: scripts/with-vcan bash $0 $build $out" >&2; exit 2; }
done
mkdir -p "$out" || exit 2
rm -f "$out"/{summary.txt,trips.csv,rss.txt,a.jsonl,b.jsonl,a.err,b.err,e2e.err}
if [ "$period" != cell ]; then
  if ! [[ $period =~ ^[0-9]+$ ]] || [ "$period" -lt 2 ] || [ "$period" -gt 20 ]; then
    echo "$me: E2E_BENCH_PERIOD must be 2..20 (ms) or cell, not '$period'" >&2
    exit 2
  fi
  timed=$out/ga_ol_${period}ms.toml
  scripts/cell-retime "$cell" "$period" "$timed" || exit 2
  cell=$timed
fi

plc_rt=()
tool_rt=(--rt-priority 0)
if command -v chrt >/dev/null && chrt -f 90 true 2>/dev/null; then
  plc_rt=(chrt -f 80)
  tool_rt=(--rt-priority 90)
fi
flashed=${PLC_FLASHED:-0}
plc_cmd=("$plc")
up_tries=100
if [ "$flashed" = 1 ]; then
  plc_cmd=(scripts/target-run --build "$build")
  up_tries=400  # an emulated board boots in seconds
fi

pids=()
# shellcheck disable=SC2317  # run by the EXIT trap
cleanup() { local p; for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done; }
trap cleanup EXIT
alive() { kill -0 "$1" 2>/dev/null; }

"${plc_rt[@]}" "${plc_cmd[@]}" --channel a --config "$cell" --field vcan0 --link vcan1 \
  --events "$out/a.jsonl" >/dev/null 2>"$out/a.err" &
pid_a=$!
pids+=("$pid_a")
"${plc_rt[@]}" "${plc_cmd[@]}" --channel b --config "$cell" --field vcan0 --link vcan1 \
  --events "$out/b.jsonl" >/dev/null 2>"$out/b.err" &
pid_b=$!
pids+=("$pid_b")
# Both are up once each has written its start event (bash builtins only: a
# fork costs tens of ms in the guest).
exec 9<> <(:)  # a pipe nobody writes: "read -t" on it sleeps without a fork
up=0
for _ in $(seq "$up_tries"); do
  if grep -qs '"event":"start"' "$out/a.jsonl" && grep -qs '"event":"start"' "$out/b.jsonl"; then
    up=1
    break
  fi
  if ! alive "$pid_a" || ! alive "$pid_b"; then break; fi
  read -r -t 0.05 -u 9 _
done
if [ "$up" != 1 ] || ! alive "$pid_a" || ! alive "$pid_b"; then
  echo "$me: a PLC channel process did not start" >&2
  sed 's/^/  a | /' "$out/a.err" >&2; sed 's/^/  b | /' "$out/b.err" >&2
  exit 1
fi
read -r -t 0.3 -u 9 _

echo "$me: cell $cell (E2E_BENCH_PERIOD=$period), $trips trips; PLC ${plc_rt[*]:-at its own priority}, player ${tool_rt[*]}"
t_start=$EPOCHREALTIME
"$tool" --config "$cell" --iface vcan0 --trips "$trips" "${tool_rt[@]}" \
  --csv "$out/trips.csv" --summary "$out/summary.txt" 2>"$out/e2e.err"
rc=$?
t_end=$EPOCHREALTIME

# Resident memory of each PLC process, still running, after all the trips.
{
  for ch in a b; do
    pid_var=pid_$ch
    pid=${!pid_var}
    line="plc channel $ch (pid $pid):"
    if [ -r "/proc/$pid/status" ]; then
      while read -r key value unit; do
        case $key in VmSize:|VmLck:|VmHWM:|VmRSS:|RssAnon:|RssFile:|RssShmem:) line+=" ${key%:} $value $unit" ;; esac
      done <"/proc/$pid/status"
    else
      line+=" not running"
    fi
    echo "$line"
  done
} >"$out/rss.txt"

# Stop the PLCs: SIGTERM, each sends safe torque off and exits 0; a board
# is powered off (SIGKILL: status 137).
stop_sig=TERM
stop_ok=0
if [ "$flashed" = 1 ]; then stop_sig=KILL; stop_ok=137; fi
exec 8>&2 2>/dev/null  # no "Killed" notice from bash for the boards
kill -"$stop_sig" "$pid_a" "$pid_b"
stop_rc=0
for p in "$pid_a" "$pid_b"; do
  wait "$p"
  s=$?
  [ "$s" -eq "$stop_ok" ] || { echo "$me: PLC pid $p exited $s" >&8; stop_rc=1; }
done
exec 2>&8 8>&-
pids=()

[ -s "$out/e2e.err" ] && sed 's/^/  e2e_reaction stderr | /' "$out/e2e.err"
[ -f "$out/summary.txt" ] || echo "$me: no summary (e2e_reaction exit $rc)"
# The trips measured: the data rows of trips.csv.
measured=0
if [ -f "$out/trips.csv" ]; then
  while IFS= read -r l; do
    [[ $l == trip,* ]] || measured=$((measured + 1))
  done <"$out/trips.csv"
fi
# The checks the channels named for their trips (from their event logs);
# each must name joint_acceleration for every measured trip at least.
check_rc=0
for ch in a b; do
  declare -A checks=()
  while IFS= read -r l; do
    [[ $l == *'"event":"trip"'* ]] || continue
    c=${l#*\"check\":\"}; c=${c%%\"*}
    checks[$c]=$(( ${checks[$c]:-0} + 1 ))
  done <"$out/$ch.jsonl"
  line="trips named by channel $ch:"
  for c in "${!checks[@]}"; do line+=" $c ${checks[$c]}"; done
  echo "$line" | tee -a "$out/summary.txt"
  acc=${checks[joint_acceleration]:-0}
  if [ "$acc" -lt "$measured" ]; then
    echo "$me: FAIL: channel $ch named joint_acceleration for $acc trips, fewer than the $measured measured" |
      tee -a "$out/summary.txt"
    check_rc=1
  fi
  unset checks
done
cat "$out/rss.txt" >>"$out/summary.txt"
cat "$out/rss.txt"
printf '%s: wall time of the trips %.1f s; outputs in %s\n' "$me" \
  "$(awk "BEGIN{print $t_end - $t_start}")" "$out"
exit $(( rc != 0 ? rc : (stop_rc != 0 ? stop_rc : check_rc) ))
