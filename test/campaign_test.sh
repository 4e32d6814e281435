#!/bin/bash
# `foothold campaign`: three runs of the standing robot with the plant's fall height swept
# (0.45 m: it stands the 10 s; 0.95 m: above its base, a fall at once; "x": not a number, an
# error): a row each with the right outcome, in the printed table and in the CSV, the success
# rate, and exit code 1 (an error among the runs).
set -uo pipefail
foothold=$1
deployment=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$foothold" campaign --jobs 2 --csv "$work/table.csv" --set plant.fall_height=0.45,0.95,x \
  "$deployment" > "$work/out.txt" 2>&1
status=$?
cat "$work/out.txt"
[ $status -eq 1 ] || { echo "FAIL: exit code $status, expected 1 (one run failed)"; exit 1; }
grep -q "^completed 1 of 3 (33.3 %), 1 falls, 1 errors" "$work/out.txt" || { echo "FAIL: success rate"; exit 1; }
cat "$work/table.csv"
[ "$(wc -l < "$work/table.csv")" -eq 4 ] || { echo "FAIL: the CSV has not 3 rows"; exit 1; }
grep -q '^"plant.fall_height=0.45",completed,10,' "$work/table.csv" || { echo "FAIL: the standing run"; exit 1; }
grep -q '^"plant.fall_height=0.95",fall,.*,3,"fall: BODY' "$work/table.csv" || { echo "FAIL: the fall"; exit 1; }
grep -q '^"plant.fall_height=x",error,.*fall_height' "$work/table.csv" || { echo "FAIL: the error"; exit 1; }
# A sweep the deployment cannot take is refused before any run starts.
if "$foothold" campaign --set plant.no_such=1,2 "$deployment" > "$work/bad.txt" 2>&1; then
  echo "FAIL: an unknown parameter was accepted"; exit 1
fi
grep -q "has no parameter 'no_such'" "$work/bad.txt" || { cat "$work/bad.txt"; echo "FAIL: unclear error"; exit 1; }
grep -q "^campaign:" "$work/bad.txt" && { echo "FAIL: runs started"; exit 1; }
echo "campaign: ok"
