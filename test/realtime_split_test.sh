#!/bin/bash
# The obstacle walk at 1 kHz in real time, split in 2 processes (plant | controller) and in 3
# (plant | generator, detector, stack | solver, by --isolate): the processes agree on tick
# 0, every one runs the 26 s to the end without a fall, and each run reports its period
# error, overruns, and the age of the samples it used from the other processes.
set -uo pipefail
foothold=$1
deployment=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for split in "" "--isolate solver"; do
  processes=$([ -z "$split" ] && echo 2 || echo 3)
  # shellcheck disable=SC2086
  "$foothold" launch --mode realtime $split "$deployment" > "$work/out" 2> "$work/err"
  status=$?
  echo "--- $processes processes: exit $status"
  grep -E "^run:|age of the sample used" "$work/err"
  [ $status -eq 0 ] || { cat "$work/err"; echo "FAIL: $processes processes: exit $status"; exit 1; }
  [ "$(grep -c "^run: 26000 ticks (26.000 s simulated), stopped by duration" "$work/err")" -eq "$processes" ] ||
    { cat "$work/err"; echo "FAIL: $processes processes: not every process ran to the end"; exit 1; }
  grep -q "realtime start agreed with" "$work/err" || { echo "FAIL: no start agreement"; exit 1; }
  grep -q "joint_command  age of the sample used" "$work/err" || { echo "FAIL: no sample ages"; exit 1; }
done
echo "realtime split walks: ok"
