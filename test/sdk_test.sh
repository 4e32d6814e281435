#!/bin/bash
# The installable SDK: `cmake --install` of the build under test into a fresh prefix, a
# component built out of tree against it (find_package(foothold), foothold_add_plugin), and
# the installed `foothold` running it in a deployment beside the installed plugins. With gain 1
# the walk of samples equals the installed pendulum_hold's; with gain 0.5 it does not.
set -euo pipefail
build_dir=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
prefix=$work/prefix
cmake --install "$build_dir" --prefix "$prefix" > "$work/install.log"
for path in bin/foothold lib/libfoothold_runtime.so lib/libfoothold_msgs.so \
            lib/foothold/plugins/libfoothold_simbody_plant.so include/foothold/plugin.hpp \
            include/foothold_msgs/robot.h lib/cmake/foothold/footholdConfig.cmake \
            share/foothold/deploy/walk_obstacles.xml share/foothold/sim/robots/hrp2/hrp2.urdf; do
  [ -e "$prefix/$path" ] || fail "$path was not installed"
done
cmake -S "$source_dir/test/sdk" -B "$work/build" -DCMAKE_PREFIX_PATH="$prefix" \
      -DCMAKE_BUILD_TYPE=Release > "$work/configure.log" || { cat "$work/configure.log"; fail "configure"; }
cmake --build "$work/build" -j2 > "$work/build.log" || { cat "$work/build.log"; fail "build"; }
[ -f "$work/build/plugins/libfoothold_gain.so" ] || fail "the plugin is not in <build>/plugins"
foothold=$prefix/bin/foothold
# The installed command finds the installed plugins by itself, the out-of-tree one through
# FOOTHOLD_PLUGIN_PATH.
FOOTHOLD_PLUGIN_PATH="$work/build/plugins" "$foothold" run --no-progress --record "$work/gain.mcap" \
  "$source_dir/test/sdk/gain.xml" 2> "$work/gain.err" || { cat "$work/gain.err"; fail "the run"; }
grep -E "^  amplifier +gain +active +updates 5000" "$work/gain.err" ||
  { cat "$work/gain.err"; fail "the out-of-tree component did not run 5000 updates"; }
FOOTHOLD_PLUGIN_PATH= "$foothold" run --quiet --record "$work/hold.mcap" \
  "$prefix/share/foothold/deploy/pendulum_hold.xml" 2> /dev/null
"$foothold" record diff --ignore joint_command_raw "$work/hold.mcap" "$work/gain.mcap" | tee "$work/diff.txt"
grep -q '^identical' "$work/diff.txt" || fail "gain 1 does not give pendulum_hold's samples"
FOOTHOLD_PLUGIN_PATH="$work/build/plugins" "$foothold" run --quiet --set amplifier.gain=0.5 \
  --record "$work/half.mcap" "$source_dir/test/sdk/gain.xml" 2> /dev/null
if "$foothold" record diff --ignore joint_command_raw "$work/hold.mcap" "$work/half.mcap" > "$work/half.txt"; then
  fail "gain 0.5 changed nothing"
fi
cat "$work/half.txt"
# Without the path the plugin is missing, and the error says where it looked.
if FOOTHOLD_PLUGIN_PATH= "$foothold" check "$source_dir/test/sdk/gain.xml" 2> "$work/missing.txt"; then
  fail "a missing plugin was accepted"
fi
grep -q "libfoothold_gain.so not found in \[$prefix/lib/foothold/plugins" "$work/missing.txt" ||
  { cat "$work/missing.txt"; fail "the missing plugin's error does not name the installed folder"; }
echo "out-of-tree plugin against the installed SDK: ok"
