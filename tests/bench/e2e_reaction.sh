#!/usr/bin/env bash
# End-to-end reaction benchmark, its floor, and the PLC processes' resident
# memory. Runs INSIDE scripts/with-vcan, from the repository root:
#   scripts/with-vcan bash tests/bench/e2e_reaction.sh BUILD OUTDIR
# (`make bench-e2e`). Re-times the shipped cell (E2E_BENCH_PERIOD ms, default
# 20: the user-mode-linux guest's one CPU cannot carry two channels at 4 ms;
# `cell`: the cell as written, for a host with native vcan) with
# scripts/cell-retime.
#
# First the floor: BUILD/bench/e2e_echo (one receive, one send: it answers
# each cycle's last frame 0x10E with one frame 0x7E5, on the PLC's socket
# set-up) under the same chrt as the PLCs, then BUILD/bench/e2e_reaction
# --floor for E2E_FLOOR_TRIPS trips (default E2E_BENCH_TRIPS), the echo
# stopped by SIGTERM: OUTDIR/floor/{summary.txt,trips.csv,echo.out,...}.
# Then the PLC: starts both PLC channel processes (E2E_PLC, default
# BUILD/bin/plc: a baseline build's plc runs against the same tool; each
# raises itself to SCHED_FIFO 80 and locks its memory when permitted, and is
# started under chrt -f 80 as well when chrt may), waits until both run, then
# BUILD/bench/e2e_reaction (the six drives and the handle, SCHED_FIFO 90:
# above the PLC, as the simulator in scripts/demo-vcan; other hardware on a
# real machine) for E2E_BENCH_TRIPS trips (default 1000). Before the PLCs
# are stopped (SIGTERM) it reads VmSize, VmLck, VmHWM, VmRSS and the parts
# of VmRSS (RssAnon, RssFile, RssShmem) of each from /proc/PID/status.
# Writes OUTDIR/summary.txt, OUTDIR/trips.csv, OUTDIR/rss.txt, the cell used,
# the PLCs' event logs (a.jsonl, b.jsonl) and stderr; prints the summary, the
# checks the PLCs named for their trips (all of them), the memory lines, the
# floor (p50, p99, max) and the ratios reaction p50 / floor p50 and reaction
# p99 / floor p99, and the PLCs' own syscall counts: the event logs'
# "event":"health" lines whose check starts with "syscalls", as written,
# per channel (or that this PLC reports none). It asserts that each channel
# named joint_acceleration for at least as many trips as were measured (the
# rows of trips.csv).
#
# E2E_STRACE=1: afterwards one shorter run per channel (E2E_STRACE_TRIPS
# trips, default 100; outputs in OUTDIR/strace/CH) with strace -c -f
# attached to that channel's PLC once it runs (-p: its start-up is not
# counted; SIGTERM still reaches the PLC itself, which then writes its last
# events; the other channel untraced, since a traced process is slow enough
# in the guest to fail its peer's checks): OUTDIR/strace-a.txt and
# strace-b.txt, and the syscalls per cycle (cycles: what the player sent in
# that run, so the PLC's cycles between the attach and the player's first
# frame and after its last are counted in as well). Timings under strace
# are not figures; those runs' status does not count.
#
# Exit status: the floor's e2e_reaction's when non-zero, else the PLC run's
# e2e_reaction's when non-zero (0: every trip measured, every decision on the
# violating cycle; see its file header), else 1 when the echo or a PLC did
# not start or did not stop cleanly or a channel named joint_acceleration for
# fewer trips than were measured, 2 on bad usage. PLC_FLASHED=1: the flashed
# pair (scripts/target-run, the images in QEMU) in place of the processes;
# their memory lines are then the QEMU processes', and they are powered off
# (SIGKILL) at the end, once their event logs have stopped growing (E2E_PLC
# and E2E_STRACE do not apply).
set -uo pipefail
build=${1:?usage: scripts/with-vcan bash tests/bench/e2e_reaction.sh BUILD OUTDIR}
out=${2:?usage: scripts/with-vcan bash tests/bench/e2e_reaction.sh BUILD OUTDIR}
period=${E2E_BENCH_PERIOD:-20}
trips=${E2E_BENCH_TRIPS:-1000}
floor_trips=${E2E_FLOOR_TRIPS:-$trips}
strace_on=${E2E_STRACE:-0}
strace_trips=${E2E_STRACE_TRIPS:-100}
cell=config/ga_ol.toml
plc=${E2E_PLC:-$build/bin/plc}
tool=$build/bench/e2e_reaction
echo_bin=$build/bench/e2e_echo
me=e2e_reaction.sh

for f in "$plc" "$tool" "$echo_bin" "$cell"; do
  [ -e "$f" ] || { echo "$me: $f missing (make all build/bench/e2e_reaction build/bench/e2e_echo, from the repository root)" >&2; exit 2; }
done
for v in trips floor_trips strace_trips; do
  [[ ${!v} =~ ^[1-9][0-9]*$ ]] || { echo "$me: $v must be a positive integer, not '${!v}'" >&2; exit 2; }
done
for n in vcan0 vcan1; do
  ip link show dev "$n" 2>/dev/null | grep -q UP ||
    { echo "$me: $n is not up; run it as: scripts/with-vcan bash $0 $build $out" >&2; exit 2; }
done
mkdir -p "$out" "$out/floor" || exit 2
rm -f "$out"/{summary.txt,trips.csv,rss.txt,a.jsonl,b.jsonl,a.err,b.err,e2e.err,strace-a.txt,strace-b.txt}
rm -f "$out"/floor/{summary.txt,trips.csv,echo.out,echo.err,e2e.err}
rm -rf "$out/strace"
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
  strace_on=0
fi

pids=()
# shellcheck disable=SC2317  # run by the EXIT trap
cleanup() { local p; for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done; }
trap cleanup EXIT
alive() { kill -0 "$1" 2>/dev/null; }
# Bash builtins only from here on where it loops: a fork costs tens of ms in
# the guest.
exec 9<> <(:)  # a pipe nobody writes: "read -t" on it sleeps without a fork
nap() { read -r -t "$1" -u 9 _; }
# has FILE PATTERN: a line of FILE matches the glob PATTERN.
has() {
  local l
  [ -f "$1" ] || return 1
  # shellcheck disable=SC2053  # $2 is the pattern
  while IFS= read -r l; do [[ $l == $2 ]] && return 0; done <"$1"
  return 1
}
# stats FILE: the reaction line of an e2e_reaction summary into s_p50, s_p99, s_max.
stats() {
  local l w
  s_p50=- s_p99=- s_max=-
  [ -f "$1" ] || return 1
  while IFS= read -r l; do
    [[ $l == 'reaction t1 - t0 (us):'* ]] || continue
    read -r -a w <<<"${l#*:}"
    [ "${w[0]:-}" = p50 ] || return 1
    s_p50=${w[1]} s_p99=${w[3]} s_max=${w[5]}
    return 0
  done <"$1"
  return 1
}
# ratio VAR A B: A / B with two decimals into VAR (n/a unless both are integers, B > 0).
r50='' r99='' per=''
ratio() {
  local r
  if [[ $2 =~ ^[0-9]+$ && $3 =~ ^[0-9]+$ ]] && [ "$3" -gt 0 ]; then
    r=$(( ($2 * 100 + $3 / 2) / $3 ))
    printf -v "$1" '%d.%02d' $((r / 100)) $((r % 100))
  else
    printf -v "$1" 'n/a'
  fi
}

# ---- the floor: e2e_echo in place of the PLC, the same player
floor_dir=$out/floor
"${plc_rt[@]}" "$echo_bin" --iface vcan0 >"$floor_dir/echo.out" 2>"$floor_dir/echo.err" &
pid_e=$!
pids+=("$pid_e")
up=0
for _ in $(seq "$up_tries"); do
  if has "$floor_dir/echo.out" 'e2e_echo: listening*'; then up=1; break; fi
  alive "$pid_e" || break
  nap 0.05
done
floor_rc=0
if [ "$up" != 1 ] || ! alive "$pid_e"; then
  echo "$me: e2e_echo did not start" >&2
  sed 's/^/  e2e_echo | /' "$floor_dir/echo.err" >&2
  floor_rc=1
else
  echo "$me: floor: $floor_trips trips against e2e_echo (${plc_rt[*]:-at its own priority}), player ${tool_rt[*]}"
  "$tool" --floor --config "$cell" --iface vcan0 --trips "$floor_trips" "${tool_rt[@]}" \
    --csv "$floor_dir/trips.csv" --summary "$floor_dir/summary.txt" 2>"$floor_dir/e2e.err" >/dev/null
  floor_rc=$?
  kill -TERM "$pid_e"
  wait "$pid_e"
  s=$?
  [ "$s" -eq 0 ] || { echo "$me: e2e_echo exited $s" >&2; [ "$floor_rc" -ne 0 ] || floor_rc=1; }
  [ -s "$floor_dir/echo.err" ] && sed 's/^/  e2e_echo stderr | /' "$floor_dir/echo.err"
  [ -s "$floor_dir/e2e.err" ] && sed 's/^/  e2e_reaction --floor stderr | /' "$floor_dir/e2e.err"
  [ -f "$floor_dir/summary.txt" ] || echo "$me: no floor summary (e2e_reaction --floor exit $floor_rc)"
fi
pids=()

# ---- the PLC
# start_plcs DIR [WRAPPER...]: both channels, event logs and stderr in DIR;
# pid_a, pid_b; status 0 once both have written their start event.
start_plcs() {
  local dir=$1
  shift
  "$@" "${plc_cmd[@]}" --channel a --config "$cell" --field vcan0 --link vcan1 \
    --events "$dir/a.jsonl" >/dev/null 2>"$dir/a.err" &
  pid_a=$!
  pids+=("$pid_a")
  "$@" "${plc_cmd[@]}" --channel b --config "$cell" --field vcan0 --link vcan1 \
    --events "$dir/b.jsonl" >/dev/null 2>"$dir/b.err" &
  pid_b=$!
  pids+=("$pid_b")
  local up=0
  for _ in $(seq "$up_tries"); do
    if has "$dir/a.jsonl" '*"event":"start"*' && has "$dir/b.jsonl" '*"event":"start"*'; then
      up=1
      break
    fi
    if ! alive "$pid_a" || ! alive "$pid_b"; then break; fi
    nap 0.05
  done
  if [ "$up" != 1 ] || ! alive "$pid_a" || ! alive "$pid_b"; then
    echo "$me: a PLC channel process did not start" >&2
    sed 's/^/  a | /' "$dir/a.err" >&2; sed 's/^/  b | /' "$dir/b.err" >&2
    return 1
  fi
  nap 0.3
  return 0  # nap's read times out: status > 128
}
# stop_plcs: SIGTERM, each sends safe torque off and exits 0; a board is
# powered off (SIGKILL: status 137). stop_rc 1 when one exited otherwise.
# A board's UART is its slowest output (the loop hands it at most a FIFO's
# worth, 32 bytes, per pass, and a storm of trips writes faster than that at
# T = 20 ms): before the power off, wait until both boards' event logs have
# not grown for 1 s (at most 20 s), so that every trip's lines are out.
wait_uarts_quiet() {
  local before="" now i
  for i in $(seq 200); do
    now="$(stat -c %s "$out/a.jsonl" "$out/b.jsonl" 2>/dev/null | tr '\n' ' ')"
    if [ "$now" = "$before" ] && [ $((i % 10)) -eq 0 ]; then
      return 0
    fi
    [ $((i % 10)) -eq 0 ] && before=$now
    nap 0.1
  done
  echo "$me: the boards' event logs still grew after 20 s" >&2
}
stop_plcs() {
  local sig=TERM ok=0 p s
  if [ "$flashed" = 1 ]; then
    sig=KILL
    ok=137
    wait_uarts_quiet
  fi
  exec 8>&2 2>/dev/null  # no "Killed" notice from bash for the boards
  kill -"$sig" "$pid_a" "$pid_b"
  stop_rc=0
  for p in "$pid_a" "$pid_b"; do
    wait "$p"
    s=$?
    [ "$s" -eq "$ok" ] || { echo "$me: PLC pid $p exited $s" >&8; stop_rc=1; }
  done
  exec 2>&8 8>&-
  pids=()
}

start_plcs "$out" "${plc_rt[@]}" || exit 1
echo "$me: cell $cell (E2E_BENCH_PERIOD=$period), $trips trips; PLC ${plc_cmd[*]} ${plc_rt[*]:-at its own priority}, player ${tool_rt[*]}"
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

stop_plcs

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

# The floor beside the reaction: both from the same tool in this guest.
{
  stats "$floor_dir/summary.txt"
  f50=$s_p50 f99=$s_p99 fmax=$s_max
  stats "$out/summary.txt"
  ratio r50 "$s_p50" "$f50"
  ratio r99 "$s_p99" "$f99"
  echo "floor p50 $f50  p99 $f99  max $fmax (us; e2e_echo, one hop, $floor_trips trips asked: $floor_dir)"
  echo "ratio reaction p50 / floor p50: $r50 ($s_p50 / $f50 us)"
  echo "ratio reaction p99 / floor p99: $r99 ($s_p99 / $f99 us)"
  # What the PLC itself counted: its health lines at exit, as written.
  n=0
  for ch in a b; do
    while IFS= read -r l; do
      [[ $l == *'"event":"health"'* && $l =~ \"check\":[[:space:]]*\"syscalls ]] || continue
      echo "syscalls, channel $ch: $l"
      n=$((n + 1))
    done <"$out/$ch.jsonl"
  done
  [ "$n" -gt 0 ] || echo "syscalls per cycle: not reported by this PLC"
} | tee -a "$out/summary.txt"

# ---- E2E_STRACE=1: the syscalls of each PLC per player cycle, a shorter
# run per channel with only that channel traced (a traced process is slow
# enough in the guest to fail its peer's checks).
strace_channel() {  # strace_channel CH: one run, OUTDIR/strace/CH, OUTDIR/strace-CH.txt
  local ch=$1 sdir=$out/strace/$1 spid tpid tracer key value src l w total top cycles=0 fault=""
  mkdir -p "$sdir" || return 2
  start_plcs "$sdir" "${plc_rt[@]}" || { echo "strace run, channel $ch: the PLCs did not start"; return 1; }
  tpid=pid_$ch
  tpid=${!tpid}
  strace -c -S calls -f -o "$out/strace-$ch.txt" -p "$tpid" 2>"$sdir/strace.err" &
  spid=$!
  # Attached once the kernel names a tracer.
  for _ in $(seq 100); do
    tracer=0
    while read -r key value; do [ "$key" = TracerPid: ] && tracer=$value; done <"/proc/$tpid/status"
    [ "$tracer" != 0 ] && break
    nap 0.05
  done
  "$tool" --config "$cell" --iface vcan0 --trips "$strace_trips" "${tool_rt[@]}" \
    --csv "$sdir/trips.csv" --summary "$sdir/summary.txt" >/dev/null 2>"$sdir/e2e.err"
  src=$?
  stop_plcs
  wait "$spid"
  while IFS= read -r l; do
    [[ $l =~ ^producer:\ ([0-9]+)\ cycles\ sent ]] && cycles=${BASH_REMATCH[1]}
    [[ $l == *'the PLC went to FAULT'* ]] && fault="; the PLC went to FAULT (the counts include cycles in fault)"
  done <"$sdir/summary.txt"
  total=0
  top=""
  while read -r -a w; do
    [[ ${w[0]:-} =~ ^[0-9.]+$ && ${w[3]:-} =~ ^[0-9]+$ ]] || continue
    [ "${w[-1]}" = total ] && continue
    total=$((total + w[3]))
    # The calls that come at least once every ten cycles, by count.
    if [ "$cycles" -gt 0 ] && [ $((w[3] * 10)) -ge "$cycles" ]; then
      ratio per "${w[3]}" "$cycles"
      top+=" ${w[-1]} $per"
    fi
  done <"$out/strace-$ch.txt"
  ratio per "$total" "$cycles"
  echo "strace syscalls per cycle, channel $ch: $per ($total calls / $cycles cycles played;$top)"
  echo "strace run, channel $ch: $strace_trips trips asked, e2e_reaction exit $src$fault (timings under strace are no figures: $sdir)"
}
if [ "$strace_on" = 1 ]; then
  echo "$me: strace: $strace_trips trips per channel, strace -c -f attached to that channel's PLC"
  for ch in a b; do strace_channel "$ch" | tee -a "$out/summary.txt"; done
fi

printf '%s: wall time of the trips %.1f s; outputs in %s\n' "$me" \
  "$(awk "BEGIN{print $t_end - $t_start}")" "$out"
if [ "$floor_rc" -ne 0 ]; then exit "$floor_rc"; fi
exit $(( rc != 0 ? rc : (stop_rc != 0 ? stop_rc : check_rc) ))
