#!/bin/bash
# accept_requests="false": a running realtime deployment ignores `foothold stop` and refuses
# `foothold swap` from tools on the domain, and still ends itself (its own processes' stop).
set -uo pipefail
foothold=$1
deployment=$2
work=$(mktemp -d)
trap 'kill $(jobs -p) 2> /dev/null; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; cat "$work/run.out"; exit 1; }
root=$(cd "$(dirname "$deployment")/../.." && pwd)
sed -e "s|root=\"../..\"|root=\"$root\" accept_requests=\"false\"|" -e 's|duration="30"|duration="6"|' \
    -e 's|statistics="true"||' "$deployment" > "$work/closed.xml"
grep -q 'accept_requests="false"' "$work/closed.xml" || fail "could not make the closed deployment"
"$foothold" run "$work/closed.xml" > "$work/run.out" 2>&1 &
pid=$!
"$foothold" swap --wait 10 controller joint_pd > "$work/swap.out" 2>&1; status=$?
cat "$work/swap.out"
[ $status != 0 ] || fail "the swap was accepted"
grep -q 'refuses requests (accept_requests="false")' "$work/swap.out" || fail "the swap was not refused as such"
"$foothold" stop --wait 5 > "$work/stop.out" 2>&1
sleep 1
kill -0 $pid 2> /dev/null || fail "foothold stop stopped a deployment that refuses requests"
wait $pid; status=$?
grep -q "refused a stop request from 'foothold-stop" "$work/run.out" || fail "the refused stop was not reported"
grep -q "stopped by duration" "$work/run.out" || fail "the run did not end by its duration"
[ $status = 0 ] || fail "exit $status"
echo "passed"
