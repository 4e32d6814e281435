#!/bin/bash
# DDS Security (deploy/walk_flat_secure.xml, plant and controller in two processes): run as
# is, it creates its test credentials when they are missing and says so; while it walks,
#  - a foothold tool without credentials discovers none of the deployment's endpoints, reads
#    no robot_state, and its stop and walking commands reach no one (the walk ends by its
#    duration);
#  - a Cyclone DDS participant without credentials reads no robot_state, and the writer it
#    creates on joint_command is not seen by the deployment;
#  - a tool with the deployment's 'tools' identity reads robot_state and the components.
set -uo pipefail
foothold=$1
deployment=$2
cyclone_peer=${3:-}
root=$(cd "$(dirname "$deployment")/.." && pwd)
credentials="$root/build/security/walk_flat_secure"
work=$(mktemp -d)
launch=
cleanup() { kill $launch 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; echo "--- launch"; tail -20 "$work/launch.err"; exit 1; }

rm -rf "$credentials"   # test credentials only: made again below
"$foothold" launch --quiet "$deployment" > "$work/launch.out" 2> "$work/launch.err" &
launch=$!
secure=(--security "$credentials")
for _ in $(seq 1 50); do [ -f "$credentials/tools.permissions.p7s" ] && break; sleep 0.1; done
grep -q "security: no credentials in $credentials: created test credentials" "$work/launch.err" ||
  fail "the missing credentials were not created and announced"

# An authenticated tool sees the walk.
timeout 10 "$foothold" echo "${secure[@]}" --count 1 --wait 8 robot_state > "$work/secure_echo.txt" 2>&1
grep -q '^joint_position:' "$work/secure_echo.txt" || fail "the authenticated tool read no robot_state"
echo "authenticated tool: $(grep -m1 '^tick:' "$work/secure_echo.txt")"
timeout 10 "$foothold" components "${secure[@]}" --wait 2 > "$work/secure_components.txt" 2>&1
grep -q "^sim  *plant  *simbody_plant" "$work/secure_components.txt" ||
  fail "the authenticated tool saw no component status"

# Strangers, all at once while the walk goes on.
timeout 10 "$foothold" topics --wait 3 > "$work/open_topics.txt" 2>&1 &
t1=$!
timeout 10 "$foothold" echo --count 1 --wait 3 robot_state > "$work/open_echo.txt" 2>&1 &
t2=$!
timeout 10 "$foothold" stop --wait 3 > "$work/open_stop.txt" 2>&1 &
t3=$!
timeout 10 "$foothold" walk --forward 0.3 --wait 3 > "$work/open_walk.txt" 2>&1 &
t4=$!
if [ -n "$cyclone_peer" ]; then
  export CYCLONEDDS_URI="file://$(dirname "$0")/cyclone/cyclone_localhost.xml"
  "$cyclone_peer" read-state 1 3 > "$work/cyclone_read.txt" 2>&1
  cyclone_read=$?
  "$cyclone_peer" write-command 5.0 15 > /dev/null 2>&1 &
  cyclone_writer=$!
  sleep 2
  # While Cyclone writes (15 s, longer than the three tries): the tool names a writer once it has its participant's
  # discovery data, which may come after the writer's under load (then it prints a GUID);
  # asked again, up to three times, it must name the controller as the only writer.
  for attempt in 1 2 3; do
    timeout 10 "$foothold" topics "${secure[@]}" --wait 2 > "$work/secure_topics.txt" 2>&1
    grep "joint_command" "$work/secure_topics.txt" | grep -q "1 w \[foothold/walk_flat_secure/control\]" && break
  done
  wait $cyclone_writer
fi
wait $t1 $t2 $t3 $t4

echo "--- what a foothold tool without credentials saw:"
cat "$work/open_topics.txt" "$work/open_echo.txt" "$work/open_stop.txt" "$work/open_walk.txt"
# It may see the other strangers (the Cyclone peer, the other tools), never the deployment.
grep -q "foothold/walk_flat_secure" "$work/open_topics.txt" && fail "a stranger discovered the deployment's endpoints"
grep -q '^joint_position:' "$work/open_echo.txt" && fail "a stranger read robot_state"
grep -q "no writer of topic 'robot_state'" "$work/open_echo.txt" || fail "unexpected echo output"
grep -q "no reader of topic 'walking_command'" "$work/open_walk.txt" ||
  fail "a stranger's walking command found a reader"
if [ -n "$cyclone_peer" ]; then
  echo "--- Cyclone DDS without credentials: read-state exit $cyclone_read"
  cat "$work/cyclone_read.txt"
  [ "$cyclone_read" -ne 0 ] || fail "Cyclone read robot_state"
  echo "--- joint_command as the deployment sees it while Cyclone writes on it:"
  grep "joint_command" "$work/secure_topics.txt" || fail "the authenticated tool saw no topics"
  grep "joint_command" "$work/secure_topics.txt" | grep -q "1 w \[foothold/walk_flat_secure/control\]" ||
    fail "the deployment saw a writer on joint_command besides its controller"
fi

wait $launch
status=$?
launch=
grep -q "stopped by duration" "$work/launch.err" || fail "the walk did not run to its end (a stranger's stop?)"
[ $status -eq 0 ] || fail "launch exited $status"
echo "secure walk completed; strangers saw nothing"
