#!/bin/bash
# The `foothold` command as a script sees it: documented exit codes (0 completed, 1 error,
# 2 wrong command line, 3 a verdict such as a fall), `--help` for every command, SIGTERM
# while a deployment is still being set up, and a scene without ground (which used to make
# `check` spin forever).
set -uo pipefail
foothold=$1
deploy=$2   # the deploy/ folder
work=$(mktemp -d)
trap 'kill $(jobs -p) 2> /dev/null; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
expect() {   # expect CODE COMMAND...: runs it, checks its exit code
  local code=$1; shift
  "$@" > "$work/out.txt" 2>&1; local got=$?
  [ $got = "$code" ] || { cat "$work/out.txt"; fail "'$*' exited $got, expected $code"; }
}
root=$(cd "$deploy/.." && pwd)

expect 0 "$foothold" run --quiet --ticks 200 "$deploy/stand_flat.xml"
# A fall: the base is below fall_height from the first tick.
sed -e "s|root=\"..\"|root=\"$root\"|" -e 's|name="fall_height" value="0.45"|name="fall_height" value="1.5"|' \
  "$deploy/stand_flat.xml" > "$work/fall.xml"
expect 3 "$foothold" run --quiet "$work/fall.xml"
grep -q "^verdict: fall" "$work/out.txt" || { cat "$work/out.txt"; fail "no fall verdict"; }
expect 1 "$foothold" run --quiet "$work/no_such_deployment.xml"
expect 2 "$foothold" run --no-such-option "$deploy/stand_flat.xml"
expect 2 "$foothold" run

for command in run launch check swap stop topics echo components walk record view hqp; do
  expect 0 "$foothold" $command --help
  grep -q "^usage: foothold $command" "$work/out.txt" || { cat "$work/out.txt"; fail "$command --help"; }
done
expect 0 "$foothold" walk --forward 0.1 --help
expect 0 "$foothold" hqp solve --help

# A scene without <ground>: check answers (and the plant starts the robot 1 m up where
# nothing is under it).
grep -v "<ground" "$root/sim/scenes/random_obstacles.xml" > "$work/no_ground.xml"
sed -e "s|root=\"..\"|root=\"$root\"|" -e "s|sim/scenes/flat.xml|$work/no_ground.xml|g" \
  "$deploy/walk_flat.xml" > "$work/no_ground_walk.xml"
expect 0 timeout 60 "$foothold" check "$work/no_ground_walk.xml"

# SIGTERM while the deployment is being set up (plugins, DDS, configure) ends the process.
"$foothold" run --quiet "$deploy/walk_obstacles.xml" > /dev/null 2>&1 &
pid=$!
sleep 0.05
start=$(date +%s.%N)
kill -TERM $pid
for i in $(seq 1 50); do kill -0 $pid 2> /dev/null || break; sleep 0.1; done
kill -0 $pid 2> /dev/null && fail "SIGTERM did not end the run within 5 s"
wait $pid; code=$?
echo "SIGTERM: ended in $(echo "$(date +%s.%N) - $start" | bc) s, exit $code"
# 143: ended by the signal while setting up; 130: the loop had started and stopped cleanly.
[ $code = 143 ] || [ $code = 130 ] || fail "exit $code after SIGTERM"
echo "passed"
