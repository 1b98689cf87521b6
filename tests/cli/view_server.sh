#!/usr/bin/env bash
# plc-view from the command line (docs/VIEW.md), on a recording the simulator
# makes in virtual time (field bus and link): it serves the page's files, the
# scene and the timeline on 127.0.0.1 and stops cleanly on SIGTERM; --export
# writes one page with the data in place of the template's placeholder; bad
# input (a garbage line in the log, an interface that does not exist, a port
# another program holds) is a clear error, a non-zero exit, and nothing is
# left listening. Needs no CAN: the host has none, so every interface is unknown.
#   bash tests/cli/view_server.sh [BUILD_DIR]      (default: build)
set -uo pipefail
build=${1:-build}
view="$build/bin/plc-view"
cell=config/ga_ol.toml

# shellcheck source=tests/cli/lib.bash
source "$(dirname "$0")/lib.bash"
check() {  # check DESCRIPTION DETAIL_FILE COMMAND...
  local what=$1 detail=$2; shift 2
  if "$@"; then pass; echo "  ok: $what"; else fail "$what" "$detail"; fi
}

tmp=$(mktemp -d)
server=
cleanup() {
  [ -n "$server" ] && kill "$server" 2>/dev/null && wait "$server" 2>/dev/null
  [ -n "${holder:-}" ] && kill "$holder" 2>/dev/null && wait "$holder" 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
listening() {  # listening PORT: something accepts connections on 127.0.0.1:PORT
  (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null
}
wait_listening() {  # wait_listening PORT: up to 10 s
  for _ in $(seq 100); do listening "$1" && return 0; sleep 0.1; done
  return 1
}

# A trip recorded by the simulator, the field bus and the link apart.
"$build/bin/sim" --scenario sim/scenarios/tcp_overspeed.toml --fast --record "$tmp/trip.log" \
  --record-link "$tmp/trip.link.log" >"$tmp/sim.out" 2>&1
check "the simulator records the trip with the link" "$tmp/sim.out" \
  bash -c "grep -q -- '-> PASS' '$tmp/sim.out' && grep -q ' vcan1 181#' '$tmp/trip.link.log'"

# The page's files: a tiny page of our own (the real one is the page's build).
mkdir -p "$tmp/www"
echo '<!doctype html><title>plc-view test page</title>' >"$tmp/www/index.html"
echo 'console.log("app");' >"$tmp/www/app.js"
printf '<html><script>/*PLC_VIEW_DATA*/</script></html>\n' >"$tmp/www/standalone.html"

# --help
"$view" --help >"$tmp/help" 2>"$tmp/err"; rc=$?
check "--help exits 0 with the usage" "$tmp/help" \
  bash -c "[ $rc -eq 0 ] && grep -q '^Usage: plc-view' '$tmp/help' && grep -q 'not a safety function' '$tmp/help'"

# A log: served on 127.0.0.1, stopped by SIGTERM with exit 0.
port=$(free_port)
"$view" --config "$cell" --log "$tmp/trip.log" --log "$tmp/trip.link.log" --www "$tmp/www" \
  --port "$port" >"$tmp/serve.out" 2>"$tmp/serve.err" &
server=$!
if wait_listening "$port"; then
  curl -sf "http://127.0.0.1:$port/" >"$tmp/index" 2>&1
  check "/ is the page's index.html" "$tmp/index" grep -q 'plc-view test page' "$tmp/index"
  curl -sf "http://127.0.0.1:$port/app.js" >"$tmp/app" 2>&1
  check "the page's other files are served" "$tmp/app" grep -q 'console.log' "$tmp/app"
  curl -sf "http://127.0.0.1:$port/api/scene" >"$tmp/scene" 2>&1
  check "/api/scene has the cell's limits and the notice" "$tmp/scene" \
    bash -c "grep -q '\"tcp_speed_m_s\":1.300000' '$tmp/scene' && grep -q '\"min_distance_m\":0.455000' '$tmp/scene' && grep -q 'Monitor only: not a safety function.' '$tmp/scene'"
  curl -sf "http://127.0.0.1:$port/api/timeline" >"$tmp/timeline" 2>&1
  check "/api/timeline has the samples, the trip's cause among them" "$tmp/timeline" \
    bash -c "grep -q '^{\"samples\":\\[{\"t_s\":' '$tmp/timeline' && grep -q '\"cause\":\"tcp_speed\"' '$tmp/timeline'"
  timeout 5 "$view" --config "$cell" --log "$tmp/trip.log" --www "$tmp/www" --port "$port" \
    >"$tmp/second.out" 2>"$tmp/second.err"; rc=$?
  check "a second plc-view on the same port is refused (no SO_REUSEPORT)" "$tmp/second.err" \
    bash -c "[ $rc -ne 0 ] && [ $rc -ne 124 ] && grep -q 'cannot listen on 127.0.0.1:$port' '$tmp/second.err'"
  code=$(curl -s --path-as-is -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port/../../etc/passwd")
  check "nothing outside the page's folder is served" /dev/null test "$code" != 200
else
  fail "a log is served on 127.0.0.1:$port" "$tmp/serve.err"
fi
kill -TERM "$server" 2>/dev/null
wait "$server"; rc=$?
server=
check "SIGTERM stops the server with exit 0" "$tmp/serve.err" test "$rc" -eq 0
check "and nothing listens on the port afterwards" /dev/null bash -c "! (exec 3<>/dev/tcp/127.0.0.1/$port) 2>/dev/null"

# A log with a garbage line: refused before anything is served.
{ head -n 40 "$tmp/trip.log"; echo '(0000000001.160000) vcan0 10Z#0011'; tail -n +41 "$tmp/trip.log"; } >"$tmp/garbage.log"
port=$(free_port)
timeout 20 "$view" --config "$cell" --log "$tmp/garbage.log" --www "$tmp/www" --port "$port" \
  >"$tmp/out" 2>"$tmp/err"; rc=$?
check "a log with a garbage line exits 2" "$tmp/err" test "$rc" -eq 2
check "naming the file and the line" "$tmp/err" \
  bash -c "grep -q 'plc-view: .*garbage.log: bus log line 41' '$tmp/err'"
check "nothing listens on the port afterwards" /dev/null bash -c "! (exec 3<>/dev/tcp/127.0.0.1/$port) 2>/dev/null"

# An interface that does not exist (here every one: the host has no CAN).
port=$(free_port)
timeout 20 "$view" --config "$cell" --bus vcan-nope --www "$tmp/www" --port "$port" \
  >"$tmp/out" 2>"$tmp/err"; rc=$?
check "an unknown interface exits 2" "$tmp/err" test "$rc" -eq 2
check "naming it" "$tmp/err" grep -q 'plc-view: cannot open the field-bus interface vcan-nope' "$tmp/err"
check "nothing listens on the port afterwards" /dev/null bash -c "! (exec 3<>/dev/tcp/127.0.0.1/$port) 2>/dev/null"

# A port another program holds.
port=$(free_port)
python3 -c "import socket, time; s = socket.socket(); s.bind(('127.0.0.1', $port)); s.listen(); time.sleep(60)" &
holder=$!
wait_listening "$port"
timeout 20 "$view" --config "$cell" --log "$tmp/trip.log" --www "$tmp/www" --port "$port" \
  >"$tmp/out" 2>"$tmp/err"; rc=$?
check "a port in use exits non-zero" "$tmp/err" test "$rc" -ne 0
check "saying it cannot listen there" "$tmp/err" grep -q "plc-view: cannot listen on 127.0.0.1:$port" "$tmp/err"
kill "$holder" 2>/dev/null; wait "$holder" 2>/dev/null; holder=

# --export: the page with the data in place of the placeholder.
"$view" --config "$cell" --log "$tmp/trip.log" --log "$tmp/trip.link.log" --www "$tmp/www" \
  --export "$tmp/page.html" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "--export exits 0" "$tmp/err" test "$rc" -eq 0
check "--export writes the scene and the timeline into the page" "$tmp/page.html" \
  bash -c "grep -q '^<html><script>window.PLC_VIEW_SCENE = {\"source\":\"log\",\"name\":\"trip.log\"' '$tmp/page.html' && grep -q 'window.PLC_VIEW_TIMELINE = {\"samples\":\\[' '$tmp/page.html' && grep -q '\"cause\":\"tcp_speed\"' '$tmp/page.html' && ! grep -q 'PLC_VIEW_DATA' '$tmp/page.html'"
check "--export serves nothing and says nothing on stdout" "$tmp/out" test ! -s "$tmp/out"
printf '<html>no placeholder</html>\n' >"$tmp/www/standalone.html"
"$view" --config "$cell" --log "$tmp/trip.log" --www "$tmp/www" --export "$tmp/none.html" \
  >"$tmp/out" 2>"$tmp/err"; rc=$?
check "--export with a template without the placeholder exits 2 naming it" "$tmp/err" \
  bash -c "[ $rc -eq 2 ] && grep -q 'PLC_VIEW_DATA' '$tmp/err' && [ ! -e '$tmp/none.html' ]"

summary view_server.sh
