#!/bin/bash
# `foothold launch` leaves no orphans: when the launcher is killed (even with SIGKILL), its
# executor processes die with it.
set -uo pipefail
foothold=$1
deployment=$2
"$foothold" launch "$deployment" > /dev/null 2>&1 &
launcher=$!
sleep 2
children=$(pgrep -P $launcher | tr '\n' ' ')
count=$(echo $children | wc -w)
[ "$count" = 2 ] || { echo "FAIL: expected 2 executor processes, found '$children'"; kill -9 $launcher $children; exit 1; }
kill -9 $launcher
for _ in $(seq 1 50); do
  alive=0
  for pid in $children; do kill -0 $pid 2>/dev/null && alive=1; done
  if [ $alive = 0 ]; then echo "executors $children stopped with their launcher"; exit 0; fi
  sleep 0.1
done
echo "FAIL: orphans left: $children"
kill -9 $children 2>/dev/null
exit 1
