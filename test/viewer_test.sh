#!/bin/bash
# The replay page of a short recorded walk: every channel decoded in node by packages nobody
# here wrote (@mcap/core, @foxglove/omgidl-serialization) and compared with the walk CSV, then
# the page opened in Debian's chromium (headless), seeked twice, judged from its pixels.
#   viewer_test.sh FOOTHOLD DEPLOYMENT VIEWER_DIR SCREENSHOT_DIR
# Exit 77 (skipped) when chromium cannot start.
set -euo pipefail
foothold=$1
deployment=$2
viewer=$3
shots=$4
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The walk's recorder writes its CSV under the deployment's root: point it at $work.
sed "s|<param name=\"output\" value=\"[^\"]*\"/>|<param name=\"output\" value=\"$work/walk\"/>|" \
  "$deployment" > "$work/walk.xml"
# Every walking_status sample, so that every CSV row has its sample.
sed -i 's|<topic name="robot_state" every="1"/>|&<topic name="walking_status" every="1"/>|' "$work/walk.xml"
grep -q '<topic name="walking_status" every="1"/>' "$work/walk.xml" || { echo "FAIL: no record policy to edit"; exit 1; }
root=$(cd "$(dirname "$deployment")" && pwd)
sed -i "s|root=\"..\"|root=\"$root/..\"|" "$work/walk.xml"
"$foothold" run --quiet --ticks 5000 --record "$work/walk.mcap" "$work/walk.xml" > /dev/null
"$foothold" view "$work/walk.mcap" -o "$work/walk.html"
node "$viewer/test/decode_test.mjs" --mcap "$work/walk.mcap" --csv "$work/walk.csv"
mkdir -p "$shots"
# A fixed camera: the walk must move the robot across the picture, not only its legs.
node "$viewer/test/browser_test.mjs" --no-follow --html "$work/walk.html" --out-dir "$shots"
