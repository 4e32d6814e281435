#!/bin/bash
# `foothold walk` steers a running pattern generator over DDS: from standing, a forward
# command makes it step (single support phases, CoM moving forward); --stop brings it back to
# double support.
set -uo pipefail
foothold=$1
deployment=$2
work=$(mktemp -d)
"$foothold" run "$deployment" > "$work/run.out" 2>&1 &
run=$!
trap 'kill $run 2>/dev/null; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; cat "$work/run.out"; exit 1; }
"$foothold" echo --count 1 walking_reference > "$work/standing" || fail "echo"
grep -q "^phase: SUPPORT_DOUBLE" "$work/standing" || fail "not standing at start"
"$foothold" walk --forward 0.2 || fail "walk"
sleep 4
# 400 consecutive samples (0.4 s at 1 kHz) span a single support phase whatever the moment.
"$foothold" echo --count 400 walking_reference > "$work/walking" || fail "echo"
head -12 "$work/walking"
grep -Eq "^phase: SUPPORT_(LEFT|RIGHT)" "$work/walking" || fail "not stepping after the command"
vx=$(grep "^com_velocity:" "$work/walking" | sed 's/.*\[\([^,]*\),.*/\1/')
awk -v v="$vx" 'BEGIN { exit !(v > 0.05) }' || fail "CoM not moving forward (vx = $vx)"
"$foothold" walk --stop || fail "walk --stop"
sleep 4
"$foothold" echo --count 1 walking_reference > "$work/stopped" || fail "echo"
grep -q "^phase: SUPPORT_DOUBLE" "$work/stopped" || fail "not back to double support after --stop"
echo "walked at vx = $vx m/s, then stopped"
