#!/bin/bash
# One-process vs three-process lockstep run of the same pipeline: the samples of every topic
# (CDR bytes, tick by tick) must be identical.
set -euo pipefail
foothold=$1
deployment=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$foothold" run --quiet --record "$work/one.rec" "$deployment"
mkdir "$work/three"
"$foothold" launch --quiet --record-dir "$work/three" "$deployment"
sort "$work/one.rec" > "$work/one.sorted"
cat "$work/three"/*.rec | sort > "$work/three.sorted"
lines=$(wc -l < "$work/one.sorted")
topics=$(cut -d' ' -f1 "$work/one.sorted" | sort -u | tr '\n' ' ')
echo "one process: $lines samples on topics: $topics"
echo "three processes: $(wc -l < "$work/three.sorted") samples from $(ls "$work/three" | wc -l) recordings"
[ "$lines" -ge 2997 ] || { echo "FAIL: too few samples"; exit 1; }
cmp "$work/one.sorted" "$work/three.sorted" || { echo "FAIL: the runs differ"; exit 1; }
echo "identical"
