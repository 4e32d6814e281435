#!/bin/bash
# One-process vs three-process lockstep run of the same pipeline: the samples of every topic
# (CDR bytes, tick by tick) must be identical (`foothold record diff`, a folder of recordings
# being the union of its files). Two one-process runs are identical too, and the recording of
# one process alone differs from the whole, naming the first missing topic and tick.
set -euo pipefail
foothold=$1
deployment=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$foothold" run --quiet --record "$work/one.mcap" "$deployment"
"$foothold" run --quiet --record "$work/again.mcap" "$deployment"
"$foothold" launch --quiet --record-dir "$work/three" "$deployment"
"$foothold" record info "$work/one.mcap"
echo "three processes: $(ls "$work/three" | wc -l) recordings"
samples=$("$foothold" record diff "$work/one.mcap" "$work/three" | tee /dev/stderr |
          sed -n 's/^identical: \([0-9]*\) samples.*/\1/p')
[ -n "$samples" ] || { echo "FAIL: one process and three processes differ"; exit 1; }
[ "$samples" -ge 2997 ] || { echo "FAIL: too few samples ($samples)"; exit 1; }
"$foothold" record diff "$work/one.mcap" "$work/again.mcap" | grep -q '^identical' ||
  { echo "FAIL: two lockstep runs differ"; exit 1; }
# A recording that lacks a topic differs, and says which one and where.
if "$foothold" record diff "$work/one.mcap" "$work/three/control.mcap" > "$work/diff.txt"; then
  echo "FAIL: record diff found no difference with one process' recording alone"; exit 1
fi
cat "$work/diff.txt"
grep -q "^differ: topic '.*' tick 0 is only in $work/one.mcap" "$work/diff.txt" ||
  { echo "FAIL: unexpected diff report"; exit 1; }
echo "identical"
