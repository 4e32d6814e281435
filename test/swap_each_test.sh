#!/bin/bash
# Each walking component swapped in the middle of the obstacle walk (lockstep) for the same
# plugin rebuilt (a copy of its library under another path: a second dlopen, a new instance),
# its state handed over (save_state/restore_state): the walk goes on and its recording equals
# the unswapped one, tick for tick (`record diff`; hqp_solution carries wall time). Then the
# same across processes: the plant swapped in its own process of a `launch`.
#   swap_each_test.sh FOOTHOLD DEPLOYMENT PLUGIN_DIR [COMPONENT=PLUGIN ...]
set -uo pipefail
foothold=$1
deployment=$2
plugins=$3
shift 3
work=$(mktemp -d)
trap 'kill $(jobs -p) 2> /dev/null; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
at=6000   # in single support over the first obstacles

"$foothold" run --quiet --no-progress --record "$work/plain.mcap" "$deployment" \
  > /dev/null 2>&1 || fail "the walk without a swap"

for pair in "$@"; do
  component=${pair%%=*}
  plugin=${pair#*=}
  rebuilt="$work/rebuilt_$plugin.so"
  cp "$plugins/libfoothold_$plugin.so" "$rebuilt"
  "$foothold" run --quiet --no-progress --record "$work/$component.mcap" "$deployment" \
    > "$work/$component.run" 2>&1 &
  pid=$!
  "$foothold" swap --at-tick $at --wait 30 "$component" "$rebuilt" > "$work/$component.swap" 2>&1 ||
    { cat "$work/$component.swap"; fail "swap of $component refused"; }
  wait $pid || { tail "$work/$component.run"; fail "the walk with $component swapped failed"; }
  grep -q "state handed over" "$work/$component.swap" ||
    { cat "$work/$component.swap"; fail "$component: no state handed over"; }
  "$foothold" record diff --ignore hqp_solution "$work/plain.mcap" "$work/$component.mcap" > "$work/$component.diff"
  grep -q '^identical' "$work/$component.diff" ||
    { cat "$work/$component.diff"; fail "$component swapped at tick $at: the walk differs from the unswapped one"; }
  echo "$component ($plugin) swapped at tick $at, state handed over: $(cat "$work/$component.diff")"
done

# Across processes: the plant, in process 'sim' of a launch, swapped while the controller in
# process 'control' waits for its state.
cp "$plugins/libfoothold_simbody_plant.so" "$work/rebuilt_plant_split.so"
"$foothold" launch --quiet --record-dir "$work/split" "$deployment" > "$work/split.run" 2>&1 &
pid=$!
"$foothold" swap --at-tick $at --wait 60 plant "$work/rebuilt_plant_split.so" > "$work/split.swap" 2>&1 ||
  { cat "$work/split.swap"; fail "swap of the plant in its own process refused"; }
wait $pid || { tail "$work/split.run"; fail "the launched walk with the plant swapped failed"; }
grep -q "state handed over" "$work/split.swap" || { cat "$work/split.swap"; fail "plant (launch): no state handed over"; }
"$foothold" record diff --ignore hqp_solution "$work/plain.mcap" "$work/split" > "$work/split.diff"
grep -q '^identical' "$work/split.diff" ||
  { cat "$work/split.diff"; fail "plant swapped in its own process: the walk differs"; }
echo "plant swapped in process 'sim' of a launch at tick $at: $(cat "$work/split.diff")"
echo "passed"
