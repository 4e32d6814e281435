#!/bin/bash
# One-process vs three-process lockstep run of the same pipeline: the samples of every topic
# (CDR bytes, tick by tick) must be identical (`foothold record diff`, a folder of recordings
# being the union of its files), through the shared-memory lockstep link and through DDS. Two one-process runs are identical too, and the recording of
# one process alone differs from the whole, naming the first missing topic and tick.
set -euo pipefail
foothold=$1
deployment=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$foothold" run --quiet --record "$work/one.mcap" "$deployment"
"$foothold" run --quiet --record "$work/again.mcap" "$deployment"
rings_before=$(ls /dev/shm | grep -c '^foothold-ring-' || true)
"$foothold" launch --record-dir "$work/three" "$deployment" 2> "$work/launch.err" ||
  { cat "$work/launch.err"; echo "FAIL: launch"; exit 1; }
# Every cross-process edge of this lockstep pipeline goes through a shared-memory ring: each
# writer's side says so, and so does each reader's. Their names are gone after the run.
links_to=$(grep -c "lockstep link through shared memory to" "$work/launch.err" || true)
links_from=$(grep -c "lockstep link through shared memory from" "$work/launch.err" || true)
grep "lockstep link" "$work/launch.err"
[ "$links_to" -ge 3 ] && [ "$links_to" = "$links_from" ] ||
  { cat "$work/launch.err"; echo "FAIL: $links_to ring writers, $links_from ring readers"; exit 1; }
rings_after=$(ls /dev/shm | grep -c '^foothold-ring-' || true)
[ "$rings_after" -le "$rings_before" ] || { ls /dev/shm; echo "FAIL: rings left in /dev/shm"; exit 1; }
# The same edges through DDS (--lockstep-link dds) carry the same samples.
"$foothold" launch --lockstep-link dds --record-dir "$work/dds" "$deployment" 2> "$work/dds.err" ||
  { cat "$work/dds.err"; echo "FAIL: launch through DDS"; exit 1; }
if grep -q "lockstep link" "$work/dds.err"; then echo "FAIL: a ring with --lockstep-link dds"; exit 1; fi
"$foothold" record diff "$work/three" "$work/dds" | grep -q '^identical' ||
  { echo "FAIL: the ring and DDS carry different samples"; exit 1; }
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
