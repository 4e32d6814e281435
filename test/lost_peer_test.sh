#!/bin/bash
# A killed component process is noticed by the others: run plant and controller as two
# executors (realtime), kill -9 the plant, and expect the controller's executor to report the
# lost writer of robot_state within 5 s.
set -uo pipefail
foothold=$1
deployment=$2
work=$(mktemp -d)
"$foothold" run --process control "$deployment" 2> "$work/control.err" &
control=$!
"$foothold" run --process sim "$deployment" 2> "$work/sim.err" &
sim=$!
cleanup() { kill -9 $control $sim 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT
sleep 3
kill -9 $sim
killed_at=$(date +%s.%N)
for _ in $(seq 1 50); do
  if grep -q "topic 'robot_state': writer" "$work/control.err"; then
    noticed_at=$(date +%s.%N)
    grep "topic 'robot_state'" "$work/control.err" | head -3
    delay=$(echo "$noticed_at - $killed_at" | bc)
    echo "noticed ${delay} s after the kill"
    exit 0
  fi
  sleep 0.1
done
echo "FAIL: the controller did not report the lost plant within 5 s"
cat "$work/control.err"
exit 1
