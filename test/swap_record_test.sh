#!/bin/bash
# A walk whose solver is swapped (HCOD -> cascade) at a given tick, in lockstep, twice: the two
# recordings are identical (`record diff`; hqp_solution carries wall time and is left out),
# and differ from the walk without the swap first at that very tick.
set -uo pipefail
foothold=$1
deployment=$2
work=$(mktemp -d)
trap 'kill $(jobs -p) 2> /dev/null; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
at=8000
for i in 1 2; do
  "$foothold" run --quiet --ticks 11000 --record "$work/swap$i.mcap" "$deployment" > "$work/run$i.txt" 2>&1 &
  pid=$!
  "$foothold" swap --at-tick $at --wait 20 solver hqp_cascade > "$work/swap$i.txt" 2>&1 ||
    { cat "$work/swap$i.txt"; fail "swap $i refused"; }
  wait $pid || { cat "$work/run$i.txt"; fail "run $i failed"; }
  cat "$work/swap$i.txt"
done
"$foothold" run --quiet --ticks 11000 --record "$work/plain.mcap" "$deployment" > /dev/null 2>&1 || fail "plain run"
"$foothold" record diff --ignore hqp_solution "$work/swap1.mcap" "$work/swap2.mcap" | tee "$work/same.txt"
grep -q "^identical: " "$work/same.txt" || fail "two swapped walks differ"
"$foothold" record diff --ignore hqp_solution "$work/plain.mcap" "$work/swap1.mcap" | tee "$work/other.txt"
grep -q "^differ: topic '[a-z_]*' tick $at:" "$work/other.txt" || fail "the swap did not change the walk at tick $at"
echo "passed"
