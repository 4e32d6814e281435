#!/bin/bash
# The ports and parameters tables of the components' READMEs are what the plugins declare:
# each block between <!-- describe PLUGIN --> and <!-- /describe --> must equal
# `foothold describe --markdown PLUGIN`. With --update as third argument, rewrites the blocks.
set -euo pipefail
foothold=$1
source_dir=$2
update=${3:-}
status=0
for readme in "$source_dir"/components/*/README.md; do
  for plugin in $(sed -n 's/^<!-- describe \([a-z_0-9]*\) -->$/\1/p' "$readme"); do
    expected=$(FOOTHOLD_PLUGIN_PATH= "$foothold" describe --markdown "$plugin")
    actual=$(sed -n "/^<!-- describe $plugin -->\$/,/^<!-- \/describe -->\$/p" "$readme" | sed '1d;$d')
    if [ "$expected" = "$actual" ]; then
      echo "$readme: $plugin: up to date"
    elif [ "$update" = --update ]; then
      /usr/bin/python3 - "$readme" "$plugin" "$expected" <<'PY'
import sys
path, plugin, table = sys.argv[1], sys.argv[2], sys.argv[3]
text = open(path).read()
start = "<!-- describe %s -->\n" % plugin
end = "<!-- /describe -->"
a = text.index(start) + len(start)
b = text.index(end, a)
open(path, "w").write(text[:a] + table + "\n" + text[b:])
PY
      echo "$readme: $plugin: updated"
    else
      echo "FAIL: $readme: the $plugin tables differ from 'foothold describe --markdown $plugin'"
      diff <(echo "$expected") <(echo "$actual") | head -20 || true
      status=1
    fi
  done
done
# A plugin that is not there is named, with the folders searched.
if FOOTHOLD_PLUGIN_PATH= "$foothold" describe no_such_plugin > /dev/null 2> "${TMPDIR:-/tmp}/describe_missing.$$"; then
  echo "FAIL: describe of a missing plugin succeeded"; status=1
elif ! grep -q "libfoothold_no_such_plugin.so not found in \[" "${TMPDIR:-/tmp}/describe_missing.$$"; then
  cat "${TMPDIR:-/tmp}/describe_missing.$$"; echo "FAIL: the error does not say where it looked"; status=1
fi
rm -f "${TMPDIR:-/tmp}/describe_missing.$$"
exit $status
