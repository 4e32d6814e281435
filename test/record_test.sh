#!/bin/bash
# Recordings through the `foothold` command: a run killed with SIGKILL leaves a file whose
# complete chunks are read back (and equal the same ticks of a full run); bad paths fail
# before the first tick; record info/diff/view reject damaged files naming file and offset.
set -uo pipefail
foothold=$1
deployment=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$foothold" run --quiet --ticks 9000 --record "$work/full.mcap" "$deployment" > /dev/null ||
  fail "the full run failed"

# kill -9 mid-recording.
"$foothold" run --quiet --record "$work/killed.mcap" "$deployment" > /dev/null 2>&1 &
pid=$!
# Killed once a few chunks (about 1 MB of samples each, before compression) are on disk.
for i in $(seq 1 200); do
  [ "$(stat -c %s "$work/killed.mcap" 2> /dev/null || echo 0)" -gt 2000000 ] && break
  sleep 0.1
done
kill -9 $pid
wait $pid 2>/dev/null
"$foothold" record info "$work/killed.mcap" > "$work/info.txt" || fail "record info on the killed recording"
cat "$work/info.txt"
grep -q "INCOMPLETE" "$work/info.txt" || fail "the killed recording is not reported incomplete"
messages=$(sed -n 's/^  messages: \([0-9]*\) in.*/\1/p' "$work/info.txt")
[ "${messages:-0}" -gt 100 ] || fail "only ${messages:-0} messages recovered"
# hqp_solution carries the solver's wall time: the one topic that differs between runs.
"$foothold" record diff --ignore hqp_solution "$work/killed.mcap" "$work/full.mcap" > "$work/diff.txt"
status=$?
cat "$work/diff.txt"
[ $status = 1 ] && grep -q "^identical up to tick [1-9][0-9]*: .*; $work/killed.mcap is incomplete" "$work/diff.txt" ||
  fail "the recovered samples are not the first samples of the full run"
echo "killed run: $messages samples recovered; up to the tick where it was cut they equal the full run's"

# Unwritable paths fail before the first tick and name the path.
out=$("$foothold" run --quiet --record /nonexistent/x.mcap "$deployment" 2>&1) && fail "run accepted /nonexistent/x.mcap"
echo "$out" | grep -q "'/nonexistent/x.mcap'" || fail "the error does not name the path: $out"
touch "$work/a_file"
out=$("$foothold" launch --quiet --record-dir "$work/a_file/sub" "$deployment" 2>&1) && fail "launch accepted a folder under a file"
echo "$out" | grep -q "$work/a_file/sub" || fail "the error does not name the folder: $out"
"$foothold" launch --quiet --record-dir "$work/made/by/launch" "$deployment" > /dev/null 2>&1 &
launch=$!
sleep 1
kill $launch 2>/dev/null; wait $launch 2>/dev/null
[ -d "$work/made/by/launch" ] || fail "launch did not create its record folder"

# A full disk mid-run (a 3 MB tmpfs in a private mount namespace, where we may make one):
# the run stops, fails and names the file and the error.
if [ "$(id -u)" = 0 ] && unshare -m true 2> /dev/null; then
  mkdir -p "$work/full"
  out=$(unshare -m sh -c "mount -t tmpfs -o size=3m tmpfs '$work/full' &&
        '$foothold' run --quiet --record '$work/full/x.mcap' '$deployment'" 2>&1); s=$?
  [ $s != 0 ] || fail "a run whose recording filled the disk exited 0"
  echo "$out" | grep -q "recording '$work/full/x.mcap': write failed at offset [0-9]*: No space left on device" ||
    fail "the full disk was not reported: $out"
  echo "$out" | grep "^run:"
  echo "$out" | grep -q "stopped by error" || fail "the run did not stop at the error"
else
  echo "full-disk case skipped: no private mount namespace here"
fi

# Damaged files: a clear error naming the file and the offset, exit 2 for diff errors.
echo "not a recording" > "$work/text.mcap"
head -c 30 "$work/full.mcap" > "$work/header_cut.mcap"
for bad in text.mcap header_cut.mcap; do
  out=$("$foothold" record info "$work/$bad" 2>&1); s=$?
  [ $s = 1 ] || fail "record info $bad exited $s"
  echo "$out" | grep -q "$work/$bad: offset [0-9]*:" || fail "record info $bad: $out"
  out=$("$foothold" record diff "$work/full.mcap" "$work/$bad" 2>&1); s=$?
  [ $s = 2 ] || fail "record diff with $bad exited $s"
  out=$("$foothold" view "$work/$bad" -o "$work/x.html" 2>&1); s=$?
  [ $s = 1 ] && echo "$out" | grep -q "$work/$bad" || fail "view $bad: $s $out"
done
# Seeded mutation fuzzing of the commands: no crash (no exit by signal), every error names
# the file. Mutations: overwritten bytes and truncations of a short recording.
"$foothold" run --quiet --ticks 300 --record "$work/small.mcap" "$deployment" > /dev/null
size=$(stat -c %s "$work/small.mcap")
RANDOM=2026
cases=0; rejected=0
for i in $(seq 1 40); do
  cp "$work/small.mcap" "$work/fuzz.mcap"
  if [ $((i % 4)) = 0 ]; then
    truncate -s $(( (RANDOM * 32768 + RANDOM) % size )) "$work/fuzz.mcap"
  else
    for e in 1 2 3; do
      offset=$(( (RANDOM * 32768 + RANDOM) % size ))
      printf "\\x$(printf %02x $((RANDOM % 256)))" | dd of="$work/fuzz.mcap" bs=1 seek=$offset conv=notrunc 2> /dev/null
    done
  fi
  for command in "record info" "record diff $work/small.mcap" "view -o $work/fuzz.html"; do
    out=$("$foothold" $command "$work/fuzz.mcap" 2>&1); s=$?
    cases=$((cases + 1))
    [ $s -lt 128 ] || fail "'$command' on mutation $i: exit $s (a signal): $out"
    if [ $s != 0 ]; then
      rejected=$((rejected + 1))
      [ $s = 1 ] && [ "$command" = "record diff $work/small.mcap" ] && continue   # a real difference
      echo "$out" | grep -q "$work/fuzz.mcap" || fail "'$command' on mutation $i: the error does not name the file: $out"
    fi
  done
done
echo "fuzz: $cases command runs on 40 mutated recordings, $rejected rejected or different, 0 crashes"
echo "passed"
