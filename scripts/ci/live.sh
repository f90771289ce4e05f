#!/usr/bin/env bash
# CI: `hsim run --live` against a real Foxglove WebSocket client (scripts/checks/live_client.py, the
# Python `websockets` package): at least 100 messages of /state and /tf decoded; Ctrl-C ends
# the run cleanly (exit 130, no file left); a live run that ends by itself writes the same log,
# byte for byte, as a run without --live, in the plane and in space.
set -euo pipefail
cd "$(dirname "$0")/../.."
hsim=./target/release/hsim
scenario=scenarios/pm_two_obstacles.toml
port=8765
out=out/live
rm -rf "$out" && mkdir -p "$out"

wait_for_port() {
  for _ in $(seq 100); do
    if python3 -c "import socket; socket.create_connection(('127.0.0.1', $port), 0.2)" 2>/dev/null; then
      return 0
    fi
    sleep 0.1
  done
  echo "no server on port $port" >&2
  return 1
}

# Ctrl-C to `$pid`: it must exit with code $1.
interrupt() {
  kill -INT "$pid"
  local code=0
  wait "$pid" || code=$?
  test "$code" -eq "$1" || { echo "Ctrl-C: exit $code, expected $1" >&2; exit 1; }
}

# Nothing left in folder $1.
left_nothing() {
  test -z "$(ls -A "$1")" || { echo "Ctrl-C left files: $(ls -A "$1")" >&2; exit 1; }
}

echo "-- interrupted live run"
"$hsim" run --live --port "$port" --speed 200 --out "$out/interrupted" "$scenario" &
pid=$!
wait_for_port
python3 scripts/checks/live_client.py "ws://127.0.0.1:$port" --count 100 --timeout 60
interrupt 130
left_nothing "$out/interrupted"
echo "Ctrl-C: exit 130, nothing left behind"

echo "-- live run to the end, and the same run without --live"
"$hsim" run --live --port "$port" --speed 100000 --out "$out/live" "$scenario" &
pid=$!
wait_for_port
python3 scripts/checks/live_client.py "ws://127.0.0.1:$port" --count 100 --timeout 60
wait "$pid"
"$hsim" run --out "$out/plain" "$scenario" > /dev/null
cmp "$out/live/pm_two_obstacles.mcap" "$out/plain/pm_two_obstacles.mcap"
echo "the live run's log is byte-identical to the plain run's"

echo "-- a run in space, live to the end, and the same run without --live"
space=scenarios/pm3_two_spheres.toml
"$hsim" run --live --port "$port" --speed 100000 --out "$out/space" "$space" &
pid=$!
wait_for_port
python3 scripts/checks/live_client.py "ws://127.0.0.1:$port" --count 100 --timeout 60
wait "$pid"
"$hsim" run --out "$out/space-plain" "$space" > /dev/null
cmp "$out/space/pm3_two_spheres.mcap" "$out/space-plain/pm3_two_spheres.mcap"
echo "in space too, the live run's log is byte-identical to the plain run's"

echo "-- playback controls and parameters, then Ctrl-C"
"$hsim" run --live --port "$port" --speed 2 --out "$out/controls" "$scenario" &
pid=$!
wait_for_port
python3 scripts/checks/live_controls.py "ws://127.0.0.1:$port" --hsim "$hsim" \
  --scenario "$scenario" --timeout 90
interrupt 130
left_nothing "$out/controls"
echo "Ctrl-C after the controls: exit 130, nothing left behind"

echo "-- after the end (--stay): a new parameter reruns the scenario into the log; a seek replays"
"$hsim" run --live --stay --port "$port" --speed 100000 --out "$out/stay" "$scenario" &
pid=$!
wait_for_port
python3 scripts/checks/live_controls.py "ws://127.0.0.1:$port" \
  --after-end "$out/stay/pm_two_obstacles.mcap" --speed 100000 --timeout 120
interrupt 0
python3 scripts/checks/check_logs.py "$out/stay/pm_two_obstacles.mcap"
