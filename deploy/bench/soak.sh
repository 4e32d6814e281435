#!/bin/bash
# Soak benchmark: deploy/walk_on_command.xml in real time at 1 kHz, plant and controller in two
# processes, for SOAK_SECONDS (default 600): standing, then walking and turning on command,
# standing again, walking again. Prints the resident memory of both processes after the
# warm-up and at the end, the overruns and missed deadlines of each loop, the samples each
# side lost, superseded or rejected, and the plant's command losses. Not a CI test (10 minutes):
#   deploy/bench/soak.sh [build/bin/foothold]
set -uo pipefail
cd "$(dirname "$0")/../.."
foothold=${1:-build/bin/foothold}
seconds=${SOAK_SECONDS:-600}
warmup=${SOAK_WARMUP:-60}
deployment=deploy/walk_on_command.xml
work=$(mktemp -d)
trap 'kill $sim $control 2>/dev/null' EXIT

"$foothold" run --process sim --no-progress "$deployment" > "$work/sim.out" 2> "$work/sim.err" &
sim=$!
"$foothold" run --process control --no-progress "$deployment" > "$work/control.out" 2> "$work/control.err" &
control=$!
rss() { awk '/^VmRSS/ { print $2 }' "/proc/$1/status" 2>/dev/null; }

# What the robot is told, at which second of the run.
declare -A schedule=(
  [$((seconds * 10 / 100))]="--forward 0.1"
  [$((seconds * 30 / 100))]="--forward 0.1 --yaw-rate 0.1"
  [$((seconds * 50 / 100))]="--stop"
  [$((seconds * 60 / 100))]="--forward 0.1"
  [$((seconds * 80 / 100))]="--stop")
echo "second,sim_rss_kb,control_rss_kb" > "$work/rss.csv"
start=$(date +%s)
for ((t = 0; t < seconds; t = $(date +%s) - start)); do
  if [ -n "${schedule[$t]:-}" ]; then
    "$foothold" walk ${schedule[$t]} > /dev/null 2>&1 &
    echo "t = $t s: walk ${schedule[$t]}"
    unset "schedule[$t]"
  fi
  kill -0 $sim 2>/dev/null && kill -0 $control 2>/dev/null || { echo "a process ended early"; break; }
  echo "$t,$(rss $sim),$(rss $control)" >> "$work/rss.csv"
  sleep 1
done
kill -INT $control; wait $control
kill -INT $sim; wait $sim

awk -F, -v warmup="$warmup" 'NR > 1 {
    if ($1 >= warmup && !s0) { s0 = $2; c0 = $3 }
    if ($2 > smax) smax = $2; if ($3 > cmax) cmax = $3; s1 = $2; c1 = $3 }
  END { printf "resident memory after %d s: sim %.1f MB, control %.1f MB; at the end: sim %.1f MB (%+.2f MB), control %.1f MB (%+.2f MB); peaks %.1f and %.1f MB\n",
               warmup, s0 / 1024, c0 / 1024, s1 / 1024, (s1 - s0) / 1024, c1 / 1024, (c1 - c0) / 1024, smax / 1024, cmax / 1024 }' "$work/rss.csv"
for side in sim control; do
  echo "--- $side"
  grep -E "^run:|inputs:|command loss|safe command|joint_command back" "$work/$side.err" | cut -c1-420
done
grep -h "verdict" "$work/sim.err" && echo "the robot fell"
echo "memory samples: $work/rss.csv"
