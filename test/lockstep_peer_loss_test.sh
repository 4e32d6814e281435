#!/bin/bash
# A lockstep process whose peer dies (kill -9) mid-walk, while their edges go through the
# shared-memory lockstep link: it stops with an error that names the topic it waited for and
# the peer's process, within seconds, and no ring is left in /dev/shm.
set -uo pipefail
foothold=$1
deployment=$2
work=$(mktemp -d)
trap 'kill -9 $(jobs -p) 2> /dev/null; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
rings_before=$(ls /dev/shm | grep -c '^foothold-ring-' || true)
for victim in control sim; do
  "$foothold" run --process sim --no-progress "$deployment" > /dev/null 2> "$work/sim.err" &
  sim=$!
  "$foothold" run --process control --no-progress "$deployment" > /dev/null 2> "$work/control.err" &
  control=$!
  for i in $(seq 1 100); do   # until both sides have their rings and tick
    grep -q "lockstep link through shared memory from" "$work/sim.err" &&
      grep -q "lockstep link through shared memory from" "$work/control.err" && break
    sleep 0.1
  done
  sleep 1
  if [ $victim = control ]; then kill -9 $control; survivor=$sim; other=sim; else kill -9 $sim; survivor=$control; other=control; fi
  killed_at=$(date +%s.%N)
  for i in $(seq 1 150); do kill -0 $survivor 2> /dev/null || break; sleep 0.1; done
  kill -0 $survivor 2> /dev/null && fail "process $other still runs 15 s after $victim was killed"
  wait $survivor
  code=$?
  seconds=$(echo "$(date +%s.%N) - $killed_at" | bc)
  [ $code = 1 ] || { cat "$work/$other.err"; fail "process $other exited with $code, expected 1"; }
  grep -E "lockstep: .*topic '[a-z_]+'" "$work/$other.err" | tail -1
  grep -qE "lockstep: .*topic '[a-z_]+'.*process $victim" "$work/$other.err" ||
    { cat "$work/$other.err"; fail "the error does not name the topic and the lost peer"; }
  printf '%s killed: %s stopped %.1f s later\n' $victim $other "$seconds"
done
rings_after=$(ls /dev/shm | grep -c '^foothold-ring-' || true)
[ "$rings_after" -le "$rings_before" ] || { ls /dev/shm; fail "rings left in /dev/shm"; }
echo "peer loss over the lockstep link: ok"
