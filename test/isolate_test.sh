#!/bin/bash
# `launch --isolate solver`: the walk with its solver moved to a process of its own, without
# editing the deployment: three processes, the walk completes, and its lockstep recording
# equals the one-process run's (the solver's wall-clock solve time aside), with a tool
# reading one of its cross-process topics meanwhile.
set -euo pipefail
foothold=$1
deployment=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$foothold" run --quiet --no-progress --record "$work/one.mcap" "$deployment"
# A tool reads a topic that the lockstep ring carries between the processes: the writer then
# writes it on DDS too, and the reader in the deployment drops those copies.
"$foothold" echo --count 20 --wait 60 robot_state > "$work/echo.txt" 2>&1 &
echo_pid=$!
"$foothold" launch --quiet --isolate solver --record-dir "$work/isolated" "$deployment" 2> "$work/launch.err" ||
  { cat "$work/launch.err"; echo "FAIL: the isolated run failed"; exit 1; }
wait "$echo_pid" || { cat "$work/echo.txt"; echo "FAIL: echo during the lockstep run"; exit 1; }
[ "$(grep -c '^tick:' "$work/echo.txt")" = 20 ] || { cat "$work/echo.txt"; echo "FAIL: echo saw no 20 samples"; exit 1; }
ls "$work/isolated"
[ -f "$work/isolated/solver.mcap" ] || { echo "FAIL: no process of its own for the solver"; exit 1; }
grep -q "stopped by duration" "$work/launch.err" || { cat "$work/launch.err"; echo "FAIL: not to the end"; exit 1; }
"$foothold" record diff --ignore hqp_solution "$work/one.mcap" "$work/isolated" | tee "$work/diff.txt"
grep -q '^identical' "$work/diff.txt" || { echo "FAIL: the isolated run differs from one process"; exit 1; }
# A component the deployment does not have is named.
if "$foothold" check --isolate solvr "$deployment" 2> "$work/bad.txt"; then echo "FAIL: accepted"; exit 1; fi
grep -q -- "--isolate solvr: no component 'solvr'" "$work/bad.txt" || { cat "$work/bad.txt"; exit 1; }
echo "isolated: ok"
