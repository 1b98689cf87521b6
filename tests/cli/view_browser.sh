#!/usr/bin/env bash
# plc-view's page in a real browser: Debian's headless Chromium, WebGL on
# SwiftShader (no GPU). Run from the repository root:
#   bash tests/cli/view_browser.sh [BUILD_DIR]      (default: build)
#
# A recording with a trip (sim's joint_velocity scenario in virtual time,
# the field bus and the internal link) is served by plc-view --log, and the
# page is loaded at a moment (?t=SECONDS, paused) and read from its DOM
# (docs/VIEW.md's ids), every page in one browser (tests/view/browse.py):
#  - before the trip it shows torque permitted, state run, no cause;
#  - after it, torque off with the cause the simulator names for the trip
#    (its summary line: "observed trip CHECK at T s"), state tripped;
#  - its minimum distance is the recording's (the simulator's CSV
#    min_distance_m at the shown counter) within 1 mm;
#  - its screenshot (out/view-browser/trip.png) is not blank
#    (tests/view/not_blank.py), the 3D view drawn;
# the same for the exported page (plc-view --export) opened from file://
# (out/view-browser/export.png); and a page whose scene cannot be loaded
# shows status "error: ...". And the player, worked in the page
# (tests/view/player.js): the time slider seeks, play moves the time at the
# chosen speed (0.25x), pause holds it.
# Ends with "view_browser.sh: N passed, M failed"; exit status 0 only if M = 0.
set -uo pipefail
# Debian's python3 first: PIL (python3-pil) is Debian's, which a pyenv shim
# earlier in PATH does not see.
export PATH=/usr/bin:$PATH

build=${1:-build}
view="$build/bin/plc-view"
sim="$build/bin/sim"
www="$build/view/www"
scenario=sim/scenarios/joint_velocity.toml
cell=config/ga_ol.toml
shots=out/view-browser

for f in "$view" "$sim"; do
  [ -x "$f" ] || { echo "view_browser.sh: $f not found (make all)" >&2; exit 2; }
done
if [ ! -f "$www/index.html" ] || [ ! -f "$www/standalone.html" ]; then
  echo "view_browser.sh: $www: the page is not built (make all)" >&2
  exit 2
fi
command -v chromium >/dev/null || { echo "view_browser.sh: chromium not found (make deps)" >&2; exit 2; }

# shellcheck source=tests/cli/lib.bash
source "$(dirname "$0")/lib.bash"

tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
  rm -rf "$tmp"
}
trap cleanup EXIT
mkdir -p "$shots"

id_of() { sed -n "s/^$2=//p" "$tmp/$1.ids"; }

# expect NAME ID VALUE DESCRIPTION
expect() {
  local got
  got=$(id_of "$1" "$2")
  if [ "$got" = "$3" ]; then
    pass
  else
    echo "$2 is \"$got\", expected \"$3\"" >"$tmp/why"
    cat "$tmp/$1.ids" >>"$tmp/why"
    fail "$4" "$tmp/why"
  fi
}

# expect_min_distance NAME DESCRIPTION: the page's min-distance against the
# CSV row of the shown counter (the counter wraps at 256: the row nearest the
# shown time among those of that counter).
expect_min_distance() {
  local out
  if out=$(python3 - "$tmp/sim.csv" "$(id_of "$1" counter)" "$(id_of "$1" time)" "$(id_of "$1" min-distance)" 2>&1 <<'EOF'
import csv, sys
path, counter, shown_s, page = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
rows = [r for r in csv.DictReader(open(path)) if int(r["counter"]) == counter]
row = min(rows, key=lambda r: abs(float(r["time_s"]) - shown_s))
want = float(row["min_distance_m"])
print(f"page {page:.3f} m, recording {want:.6f} m (counter {counter}, t {row['time_s']} s)")
sys.exit(0 if abs(page - want) <= 0.001 else 1)
EOF
  ); then
    pass
  else
    echo "$out" >"$tmp/why"
    fail "$2" "$tmp/why"
  fi
  echo "  $1: min-distance: $out"
}

# expect_moment NAME T DESCRIPTION: the page shows the last sample at or
# before T: its time is at most T and less than one 4 ms cycle before it
# (the shown time has 3 decimals: 1 ms of slack).
expect_moment() {
  local shown
  shown=$(id_of "$1" time)
  if python3 -c 'import sys; shown, t = float(sys.argv[1]), float(sys.argv[2]); sys.exit(0 if t - 0.005 < shown <= t else 1)' \
    "$shown" "$2" 2>/dev/null; then
    pass
  else
    echo "time is \"$shown\", asked for $2" >"$tmp/why"
    fail "$3" "$tmp/why"
  fi
}

expect_not_blank() {
  if python3 tests/view/not_blank.py "$1" >"$tmp/why" 2>&1; then pass; else fail "$2" "$tmp/why"; fi
  sed 's/^/  /' "$tmp/why"
}

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# wait_http PORT PID: until the server answers (10 s), or it has exited.
wait_http() {
  for _ in $(seq 100); do
    kill -0 "$2" 2>/dev/null || return 1
    python3 -c 'import sys, urllib.request; urllib.request.urlopen(f"http://127.0.0.1:{sys.argv[1]}/", timeout=1)' "$1" \
      2>/dev/null && return 0
    sleep 0.1
  done
  return 1
}

# --- the recording -----------------------------------------------------------
"$sim" --fast --scenario "$scenario" --record "$tmp/bus.log" --record-link "$tmp/link.log" \
  --csv "$tmp/sim.csv" >"$tmp/sim.out" 2>&1
summary_line=$(tail -n 1 "$tmp/sim.out")
echo "recording: $summary_line"
if [[ $summary_line =~ observed\ trip\ ([a-z_]+)\ at\ ([0-9.]+)\ s ]]; then
  cause=${BASH_REMATCH[1]}
  trip_s=${BASH_REMATCH[2]}
else
  echo "view_browser.sh: the simulator's summary names no trip:" >&2
  cat "$tmp/sim.out" >&2
  exit 2
fi
# Half a 4 ms cycle past a cycle's start: the sample shown at or before such
# a moment is told apart from the next one even in 3 decimals.
before_s=$(python3 -c "print(f'{$trip_s - 0.3 + 0.002:.3f}')")
after_s=$(python3 -c "print(f'{$trip_s + 0.1 + 0.002:.3f}')")

# --- the page served by plc-view ----------------------------------------------
port=$(free_port)
"$view" --config "$cell" --log "$tmp/bus.log" --log "$tmp/link.log" --port "$port" --www "$www" \
  >"$tmp/view.out" 2>&1 &
pids+=($!)
if ! wait_http "$port" "${pids[-1]}"; then
  fail "plc-view serves the recording" "$tmp/view.out"
  summary view_browser.sh
  exit 1
fi
url="http://127.0.0.1:$port/"

export_html="$tmp/export.html"
if "$view" --config "$cell" --log "$tmp/bus.log" --log "$tmp/link.log" --www "$www" --export "$export_html" \
  >"$tmp/export.out" 2>&1; then
  pass
else
  fail "plc-view --export writes the page" "$tmp/export.out"
fi
export_url="file://$(realpath "$export_html")"

# The page's own files with no api/ beside them: /api/scene answers 404.
bare_port=$(free_port)
python3 -m http.server "$bare_port" --bind 127.0.0.1 --directory "$www" >"$tmp/http.out" 2>&1 &
pids+=($!)
wait_http "$bare_port" "${pids[-1]}" || fail "python3 -m http.server serves the page's files" "$tmp/http.out"

# All the pages in one browser: its start-up is most of a page's cost here.
start=$SECONDS
timeout 300 python3 tests/view/browse.py "$tmp" \
  "before=$url?t=$before_s" "after=$url?t=$after_s,$shots/trip.png" \
  "export-before=$export_url?t=$before_s" "export-after=$export_url?t=$after_s,$shots/export.png" \
  "noscene=http://127.0.0.1:$bare_port/index.html" "player=$url?play=0,,tests/view/player.js" 2>"$tmp/browse.err" ||
  fail "headless Chromium loads the six pages" "$tmp/browse.err"
echo "six pages in one headless Chromium: $((SECONDS - start)) s"
for name in before after export-before export-after noscene player; do
  touch "$tmp/$name.ids"
  echo "  $name: $(grep -E '^(status|torque|cause|time|counter|load_ms)=' "$tmp/$name.ids" | tr '\n' ' ')"
done

echo "served page, the trip ($cause) at $trip_s s; before at $before_s s, after at $after_s s"
expect before status ready "the served page is ready before the trip"
expect_moment before "$before_s" "the served page shows the last sample at or before ?t=$before_s"
expect before torque permitted "the served page shows torque permitted before the trip"
expect before state run "the served page shows state run before the trip"
expect before cause - "the served page shows no cause before the trip"
expect before notice "Monitor only: not a safety function." "the served page says it is a monitor, not a safety function"
expect_min_distance before "the served page shows the recording's minimum distance before the trip, within 1 mm"
expect after status ready "the served page is ready after the trip"
expect_moment after "$after_s" "the served page shows the last sample at or before ?t=$after_s"
expect after torque off "the served page shows torque off after the trip"
expect after state tripped "the served page shows state tripped after the trip"
expect after cause "$cause" "the served page shows the trip's cause, $cause, after the trip"
expect_min_distance after "the served page shows the recording's minimum distance after the trip, within 1 mm"
expect_not_blank "$shots/trip.png" "the served page's screenshot after the trip is not blank"

echo "exported page, from file://"
expect export-before status ready "the exported page is ready from file:// before the trip"
expect export-before torque permitted "the exported page shows torque permitted before the trip"
expect export-after status ready "the exported page is ready from file:// after the trip"
expect_moment export-after "$after_s" "the exported page shows the last sample at or before ?t=$after_s"
expect export-after torque off "the exported page shows torque off after the trip"
expect export-after cause "$cause" "the exported page shows the trip's cause, $cause, after the trip"
expect export-after notice "Monitor only: not a safety function." "the exported page says it is a monitor, not a safety function"
expect_min_distance export-after "the exported page shows the recording's minimum distance after the trip, within 1 mm"
expect_not_blank "$shots/export.png" "the exported page's screenshot after the trip is not blank"

echo "a server without the scene"
status=$(id_of noscene status)
if [[ $status == "error: "*scene* ]]; then
  pass
else
  echo "status is \"$status\"" >"$tmp/why"
  fail "a page whose scene cannot be loaded shows status error: and names the scene" "$tmp/why"
fi

echo "the player"
python3 -c 'import json, sys, urllib.request
samples = json.load(urllib.request.urlopen(f"http://127.0.0.1:{sys.argv[1]}/api/timeline", timeout=10))["samples"]
print("%.3f" % samples[100]["t_s"])' "$port" >"$tmp/sample100" 2>&1
expect player seek_time "$(cat "$tmp/sample100")" "the time slider shows the sample it is moved to (sample 100)"
moved=$(id_of player play_moved_s)
wall=$(id_of player play_wall_s)
echo "  player: at 0.25x the shown time moved ${moved:-?} s in ${wall:-?} s"
if python3 -c 'import sys; sys.exit(0 if float(sys.argv[1]) >= 0.1 else 1)' "$moved" 2>/dev/null; then
  pass
else
  echo "moved ${moved:-nothing} s in ${wall:-?} s" >"$tmp/why"
  fail "play moves the shown time forward" "$tmp/why"
fi
if python3 -c 'import sys; m, w = map(float, sys.argv[1:]); sys.exit(0 if m <= 0.25 * w + 0.002 else 1)' "$moved" "$wall" 2>/dev/null; then
  pass
else
  echo "moved ${moved:-nothing} s in ${wall:-?} s, more than a quarter" >"$tmp/why"
  fail "at 0.25x the shown time moves at most a quarter of the page's clock" "$tmp/why"
fi
expect player paused_still true "pause holds the shown time"
expect player button play "after pause the button offers play"

summary view_browser.sh
