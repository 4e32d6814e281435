#!/bin/bash
# Interop with a DDS the project did not write: a Cyclone DDS writer commands the plant of a
# running foothold deployment (joint_command) and a Cyclone reader decodes the plant's
# robot_state, where the applied effort must be the one Cyclone sent.
set -uo pipefail
foothold=$1
deployment=$2
peer=$3
export CYCLONEDDS_URI="file://$(dirname "$0")/cyclone_localhost.xml"
work=$(mktemp -d)
"$foothold" run "$deployment" > "$work/run.out" 2>&1 &
run=$!
trap 'kill $run $writer 2>/dev/null; rm -rf "$work"' EXIT
"$peer" write-command 0.75 12 &
writer=$!
sleep 3
"$peer" read-state 40 8 > "$work/states" || { echo "FAIL: Cyclone received fewer than 40 robot_state samples"; cat "$work/run.out"; exit 1; }
head -3 "$work/states"; tail -2 "$work/states"
# Decoded correctly: 2 joints, unit quaternion w = 1, sim_time = tick * 0.002.
awk '{ if ($7 != 2 || $13 != "1.000") bad = 1; if (($3 * 0.002 - $5) > 1e-9 || ($5 - $3 * 0.002) > 1e-9) bad = 1 }
     END { exit bad }' "$work/states" || { echo "FAIL: samples decoded wrongly"; exit 1; }
# Cyclone -> foothold: the plant applied the effort Cyclone wrote.
tail -1 "$work/states" | grep -q "effort0 0.750000000" ||
  { echo "FAIL: the plant did not apply the Cyclone command"; cat "$work/run.out"; exit 1; }
echo "interop both ways: ok"
