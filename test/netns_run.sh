#!/bin/sh
# Runs a command in a private network namespace with only a loopback interface (multicast
# enabled), so that DDS tests cannot send a packet off this machine. Without the rights to
# make one (not root, no unshare), runs the command as is: foothold's default transport is
# localhost-only anyway.
if [ "$(id -u)" = 0 ] && command -v unshare >/dev/null 2>&1 && command -v ip >/dev/null 2>&1 \
   && [ -z "$FOOTHOLD_IN_NETNS" ]; then
  exec unshare -n sh -c 'ip link set lo up && ip link set lo multicast on &&
    ip route add 224.0.0.0/4 dev lo && FOOTHOLD_IN_NETNS=1 exec "$@"' netns_run "$@"
fi
exec "$@"
