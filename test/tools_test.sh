#!/bin/bash
# The DDS tools against a running two-process realtime deployment: topics, echo, components,
# swap (accepted, refused, unknown component) and stop.
set -uo pipefail
foothold=$1
deployment=$2
test_plugin=$3
work=$(mktemp -d)
"$foothold" launch "$deployment" > "$work/launch.out" 2>&1 &
launcher=$!
trap 'kill $launcher 2>/dev/null; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; cat "$work/launch.out"; exit 1; }

# Discovery takes a moment (longer on a loaded machine): ask again until everything shows,
# for at most 30 s.
found=0
for _ in $(seq 1 10); do
  "$foothold" topics --wait 3 > "$work/topics" || fail "topics"
  if grep -Eq "^robot_state +foothold::msg::RobotState +1 w .*sim.* / 1 r .*control" "$work/topics" &&
     grep -q "^_fastdds_statistics_history2history_latency" "$work/topics"; then found=1; break; fi
done
cat "$work/topics"
[ $found = 1 ] || fail "topics does not show robot_state written by sim and read by control"
grep -q "^foothold/status" "$work/topics" || fail "no status topic"
grep -q "^_fastdds_statistics_history2history_latency" "$work/topics" ||
  fail "Fast DDS statistics topics are not published (statistics=\"true\")"

"$foothold" echo --count 1 robot_state > "$work/echo" || fail "echo"
cat "$work/echo"
grep -q "^joint_position: \[" "$work/echo" || fail "echo does not print joint_position"
grep -q "^  orientation: \[" "$work/echo" || fail "echo does not print nested arrays"

"$foothold" components --wait 3 > "$work/components" || fail "components"
cat "$work/components"
grep -Eq "^sim +plant +simbody_pendulum +active" "$work/components" || fail "plant not listed"
grep -Eq "^control +controller +joint_pd +active" "$work/components" || fail "controller not listed"
# Each realtime input from the other process, with the age of the samples used.
grep -Eq "^ +<- (joint_command|joint_state|robot_state) +age p50 +[0-9.]+us" "$work/components" ||
  fail "no sample ages in components"

"$foothold" swap controller "$test_plugin" > "$work/swap" || fail "swap to the test plugin"
cat "$work/swap"
grep -q "^swapped: component 'controller' now runs plugin" "$work/swap" || fail "swap reply"

"$foothold" swap plant joint_pd > "$work/refused"; code=$?
cat "$work/refused"
[ $code = 1 ] && grep -q "does not declare the same ports" "$work/refused" || fail "swap with other ports"

"$foothold" swap nothere joint_pd 2> "$work/unknown"; code=$?
cat "$work/unknown"
[ $code = 2 ] && grep -q "none of the 2 executors" "$work/unknown" || fail "unknown component"

sleep 1
"$foothold" components --wait 3 > "$work/components2"
grep -Eq "^control +controller +.*test_constant_effort.* +active" "$work/components2" ||
  fail "components does not show the swapped plugin"

"$foothold" stop || fail "stop"
for _ in $(seq 1 50); do
  if ! kill -0 $launcher 2>/dev/null; then
    wait $launcher; code=$?
    [ $code = 0 ] || fail "launch exited with $code after stop"
    echo "all executors stopped"
    exit 0
  fi
  sleep 0.1
done
fail "the deployment did not stop within 5 s"
