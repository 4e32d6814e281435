#!/bin/bash
# Two "machines": the obstacle walk with the plant on one host and the controller on the other,
# over transport "lan" (Fast DDS's UDP with multicast discovery). The hosts are two network
# namespaces joined by a veth pair; their addresses (10.213.0.1 and .2) exist only inside
# them, so nothing reaches any other network. Shows:
#  - lockstep: the walk completes and its recording equals the one-process run's (the
#    solver's wall-clock solve time aside);
#  - realtime: the walk completes at 1 kHz, the start agreed over the veth;
#  - the samples really crossed the veth (its byte counters), not shared memory.
# Needs root and `ip netns`; exits 77 (skipped) without them.
set -uo pipefail
foothold=$1
deployment=$2
if [ "$(id -u)" != 0 ] || ! command -v ip > /dev/null; then
  echo "skipped: needs root and ip (network namespaces)"; exit 77
fi
work=$(mktemp -d)
a=fh_a$$ b=fh_b$$            # namespace names; the interfaces: at most 15 characters
va=fhva$$ vb=fhvb$$
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -9 "$pid" 2>/dev/null; done
  ip netns del $a 2>/dev/null; ip netns del $b 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$work"/*.err; do echo "--- $f"; tail -15 "$f"; done; exit 1; }

ip netns add $a && ip netns add $b || { echo "skipped: cannot create network namespaces"; exit 77; }
ip link add $va type veth peer name $vb || fail "cannot create the veth pair"
ip link set $va netns $a && ip link set $vb netns $b || fail "cannot move the veth ends"
host=1
for pair in "$a $va" "$b $vb"; do
  read -r ns dev <<< "$pair"
  ip -n "$ns" addr add 10.213.0.$host/24 dev "$dev"
  ip -n "$ns" link set "$dev" up
  ip -n "$ns" link set "$dev" multicast on
  ip -n "$ns" link set lo up
  ip -n "$ns" route add 224.0.0.0/4 dev "$dev"   # discovery by multicast, on the veth
  host=$((host + 1))
done
# Bytes host A received and sent on its veth end.
veth_bytes() { ip -n $a -s link show $va | awk '/RX:/ { getline; rx = $1 } /TX:/ { getline; tx = $1 } END { print rx, tx }'; }
# Each direction carries at least a sample per tick (26 000 ticks): robot_state one way,
# joint_command (30 torques, over 240 bytes) the other; discovery alone is a few kB.
check_crossed() {   # before (rx tx), after (rx tx), mode
  local rx=$(( $3 - $1 )) tx=$(( $4 - $2 ))
  echo "$5: host A received $((rx / 1000000)) MB and sent $((tx / 1000000)) MB on the veth"
  (( rx > 26000 * 240 && tx > 26000 * 240 )) || fail "$5: the samples took another path than the veth"
}

# One process, for the reference recording (inside host A: a namespace of its own).
ip netns exec $a "$foothold" run --quiet --no-progress --record "$work/one.mcap" "$deployment" \
  2> "$work/one.err" || fail "the one-process run failed"

run_split() {   # mode, record dir: the plant on host A, the controller on host B
  local mode=$1 dir=$2
  mkdir -p "$dir"
  pids=()
  ip netns exec $a "$foothold" run --process sim --transport lan --mode "$mode" --no-progress \
    --record "$dir/sim.mcap" "$deployment" > /dev/null 2> "$work/$mode.sim.err" &
  pids+=($!)
  ip netns exec $b "$foothold" run --process control --transport lan --mode "$mode" --no-progress \
    --record "$dir/control.mcap" "$deployment" > /dev/null 2> "$work/$mode.control.err" &
  pids+=($!)
  local status=0
  for pid in "${pids[@]}"; do wait "$pid" || status=1; done
  pids=()
  return $status
}

before=$(veth_bytes)
started=$(date +%s.%N)
run_split lockstep "$work/lockstep" || fail "the lockstep run over two hosts failed"
lockstep_s=$(echo "$(date +%s.%N) - $started" | bc)
check_crossed $before $(veth_bytes) lockstep
for side in sim control; do
  grep -q "stopped by duration" "$work/lockstep.$side.err" || fail "lockstep: $side did not run to the end"
done
"$foothold" record diff --ignore hqp_solution "$work/one.mcap" "$work/lockstep" > "$work/diff.txt"
grep -q '^identical' "$work/diff.txt" || { cat "$work/diff.txt"; fail "lockstep over two hosts differs from one process"; }
printf 'lockstep over two hosts: identical to one process, %.1f s for 26 s simulated\n' "$lockstep_s"

before=$(veth_bytes)
run_split realtime "$work/realtime" || fail "the realtime run over two hosts failed"
check_crossed $before $(veth_bytes) realtime
for side in sim control; do
  grep -q "stopped by duration" "$work/realtime.$side.err" || fail "realtime: $side did not run to the end"
  grep -q "^verdict" "$work/realtime.$side.err" && fail "realtime: $(grep '^verdict' "$work/realtime.$side.err")"
done
grep -h "realtime start\|^run:\|inputs:\|age" "$work"/realtime.*.err | cut -c1-220
echo "realtime over two hosts: the walk completed"
echo "two hosts: ok"
