#!/bin/bash
# Faults in real time, plant and controller in two processes (deploy/walk_on_command.xml):
#  - TRIALS times (default 6), the controller is killed (kill -9) or stopped (SIGSTOP), in
#    turn: the plant must apply its safe command within 3 control periods of the missed
#    command (the plant stamps the instant it did, on the wall clock, in its status); the
#    controller is then restarted (or continued) and must take the robot over again;
#  - the robot never falls, and walks on command after the last restart;
#  - walked away from its start and stopped, the controller restarted plans from the measured
#    feet: the robot stays where it stands and walks on from there;
#  - the plant killed: the controller reports the lost writer and stops commanding.
# Prints the fault-to-safe-command times (median, worst).
set -uo pipefail
foothold=$1
deployment=$2
trials=${TRIALS:-6}
work=$(mktemp -d)
sim= control=
cleanup() { kill -9 $sim $control 2>/dev/null; kill -CONT $control 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; echo "--- sim"; tail -20 "$work/sim.err"; echo "--- control"; tail -20 "$work/control.err"; exit 1; }

start_control() {
  "$foothold" run --process control "$deployment" >> "$work/control.out" 2>> "$work/control.err" &
  control=$!
}
plant_message() {   # the plant's status message, as `foothold components` shows it
  # A new tool participant may miss the status for a while after a peer was killed (its
  # shared-memory port lingers): ask again.
  for _ in 1 2 3; do
    local line
    line=$("$foothold" components --wait 2 2>/dev/null | awk '$1 == "sim" && $2 == "plant"')
    if [ -n "$line" ]; then
      sed 's/.*  \(no valid joint_command\|no joint_command\|joint_command back\|fall\)/\1/' <<< "$line"
      return
    fi
  done
}
wait_for_commands() {   # until the plant applies the controller's commands again (<= 20 s)
  local since=$1
  for _ in $(seq 1 20); do
    local m
    m=$(plant_message)
    if [[ "$m" == "joint_command back"* ]]; then return 0; fi
    # A later loss (an overrun of this noisy machine) also means commands had come back.
    local stamp
    stamp=$(sed -n 's/.*wall clock \([0-9.]*\) s.*/\1/p' <<< "$m")
    if [[ "$m" == "no valid"* ]] && [ -n "$stamp" ] && (( $(echo "$stamp > $since" | bc) )); then return 0; fi
    sleep 0.2
  done
  return 1
}
base_x() {
  timeout 5 "$foothold" echo --count 1 robot_state 2>/dev/null |
    sed -n '/^base_pose:/{n;s/.*position: \[\([^,]*\),.*/\1/p}'
}

"$foothold" run --process sim "$deployment" > "$work/sim.out" 2> "$work/sim.err" &
sim=$!
start_control
wait_for_commands 0 || fail "the controller never took the robot over"
echo "controller in charge: $(plant_message)"

delays=()
for trial in $(seq 1 "$trials"); do
  sleep 1
  if (( trial % 2 )); then fault=kill; else fault=stop; fi
  at=$(date +%s.%N)   # just before the fault: the delay measured is an upper bound
  if [ $fault = kill ]; then kill -9 $control; else kill -STOP $control; fi
  sleep 0.5
  m=$(plant_message)
  stamp=$(sed -n "s/.*safe command 'hold' from t = [0-9.]* s (wall clock \([0-9.]*\) s).*/\1/p" <<< "$m")
  [ -n "$stamp" ] || fail "trial $trial ($fault): the plant did not report its safe command: '$m'"
  delay_ms=$(echo "($stamp - $at) * 1000" | bc -l)
  missed=$(sed -n 's/no valid joint_command for \([0-9.]*\) ms.*/\1/p' <<< "$m")
  printf 'trial %2d  %-4s  safe command %6.2f ms after the fault, %s ms after the last command\n' \
    "$trial" $fault "$delay_ms" "$missed"
  # Within 3 control periods of the first missed command: 1 ms for the command that did not
  # come, at most 3 more. The fault's own instant is taken by this script, after the signal.
  (( $(echo "$missed <= 4.0" | bc) )) || fail "safe command $missed ms after the last command"
  delays+=("$delay_ms")
  kill -0 $sim 2>/dev/null || fail "the plant's process ended"
  restart_at=$(date +%s.%N)
  if [ $fault = kill ]; then wait $control 2>/dev/null; start_control; else kill -CONT $control; fi
  wait_for_commands "$restart_at" || fail "trial $trial: the controller did not take over again"
  # The status keeps the latest event only: a short gap after the restart replaces the figure.
  back=$(plant_message | sed -n 's/^joint_command back after \([0-9.]*\) ms.*/\1/p')
  if [ -n "$back" ] && (( $(echo "$back > 50" | bc) )); then
    echo "          commands back after $back ms without one ($fault: the restart or the continue included)"
  fi
done
sorted=$(printf '%s\n' "${delays[@]}" | sort -g)
median=$(sed -n "$(( (trials + 1) / 2 ))p" <<< "$sorted")
worst=$(tail -1 <<< "$sorted")
printf 'fault to safe command over %d trials: median %.2f ms, worst %.2f ms\n' "$trials" "$median" "$worst"

# Walks on command after the restarts.
x0=$(base_x)
"$foothold" walk --forward 0.1 > /dev/null || fail "walk command not delivered"
sleep 6
x1=$(base_x)
echo "walked from x = $x0 m to x = $x1 m"
(( $(echo "$x1 - $x0 > 0.15" | bc -l) )) || fail "the robot did not walk on command"
grep -q "verdict\|fall:" "$work/sim.err" "$work/sim.out" && fail "the robot fell"

# Stopped away from its start, the controller killed and restarted: its pattern generator
# (initial_feet = measured) plans from where the robot stands, so the robot stays there and
# walks on from there.
"$foothold" walk --stop > /dev/null || fail "stop command not delivered"
sleep 5
x_stopped=$(base_x)
kill -9 $control
wait $control 2>/dev/null
restart_at=$(date +%s.%N)
start_control
wait_for_commands "$restart_at" || fail "the controller did not take over after the walk"
sleep 2
started=$("$foothold" components --wait 2 2>/dev/null | grep -m1 -o "started from the measured feet.*")
[ -n "$started" ] || fail "the restarted generator did not start from the measured feet"
echo "restarted at x = $x_stopped m, the generator $started"
com_gap=$(timeout 5 "$foothold" echo --count 1 walking_status 2>/dev/null | awk '
  /^com_measured:/ { gsub(/[][,]/, " "); mx = $2; my = $3 }
  /^com_reference:/ { gsub(/[][,]/, " "); rx = $2; ry = $3 }
  END { if (mx == "" || rx == "") print "none"; else printf "%.4f", sqrt((mx - rx)^2 + (my - ry)^2) }')
echo "CoM reference to measured CoM after the restart: $com_gap m"
[ "$com_gap" != none ] && (( $(echo "$com_gap < 0.03" | bc -l) )) ||
  fail "the generator's CoM is $com_gap m from the measured one after the restart"
x_restarted=$(base_x)
(( $(echo "($x_restarted - $x_stopped)^2 < 0.03^2" | bc -l) )) ||
  fail "the robot moved from x = $x_stopped to $x_restarted m at the restart"
"$foothold" walk --forward 0.1 > /dev/null || fail "walk command not delivered"
sleep 6
x_walked=$(base_x)
echo "walked on from x = $x_restarted m to x = $x_walked m"
(( $(echo "$x_walked - $x_restarted > 0.15" | bc -l) )) || fail "the robot did not walk on after the restart"
grep -q "verdict\|fall:" "$work/sim.err" "$work/sim.out" && fail "the robot fell"

# The plant killed: the controller says so and stops commanding.
before=$(wc -l < "$work/control.err")   # what the controller said before (a SIGSTOP trial may
                                        # have made it see the plant's lease expire)
kill -9 $sim
killed_at=$(date +%s.%N)
lost_notice() { tail -n +$((before + 1)) "$work/control.err" | grep -m1 "topic 'robot_state': writer"; }
for _ in $(seq 1 50); do
  [ -n "$(lost_notice)" ] && break
  sleep 0.1
done
[ -n "$(lost_notice)" ] || fail "the controller did not report the lost plant within 5 s"
printf 'plant killed: the controller reported it %.1f s later: %s\n' \
  "$(echo "$(date +%s.%N) - $killed_at" | bc)" "$(lost_notice)"
if timeout 2 "$foothold" echo --count 1 --wait 1 joint_command > "$work/after.txt" 2>&1 &&
   grep -q '^---' "$work/after.txt"; then
  fail "the controller still commands after the plant is gone"
fi
echo "no joint_command after the plant was killed"
