#!/bin/bash
# foothold set-up on Debian 12, in one command (run as root, or with sudo):
#
#   ./setup.sh run    install the missing Debian packages, build, run the default deployment,
#                     record it and write its replay page
#   ./setup.sh test   install the missing Debian packages, build, run the whole test suite
#                     (and the fuzz tests again in an ASan + UBSan build, build-asan)
#   ./setup.sh bench  the same, Release build, then every benchmark
#
# BUILD_DIR (default: build) and JOBS (default: 2) may be set in the environment.
set -euo pipefail
cd "$(dirname "$0")"
what=${1:-run}
build_dir=${BUILD_DIR:-build}
jobs=${JOBS:-2}

packages=(build-essential cmake pkg-config
  libeigen3-dev libfastrtps-dev libfastcdr-dev fastddsgen liburdfdom-dev libsimbody-dev libfcl-dev
  libtinyxml2-dev nlohmann-json3-dev libzstd-dev zlib1g-dev libgtest-dev libgmock-dev libbenchmark-dev
  # DDS Security credentials (`foothold security init`, deploy/walk_flat_secure.xml)
  openssl
  # test-only: schema check, private network namespace for DDS tests, bc for timings,
  # Cyclone DDS as the other vendor of the interop test, scipy as the independent QP oracle
  libxml2-utils iproute2 util-linux bc cyclonedds-dev cyclonedds-tools python3-scipy
  # the replay page (`foothold view`): Node.js builds it; chromium runs its browser test
  nodejs chromium)
# Debian's npm, unless an npm came with the installed Node.js.
command -v npm > /dev/null 2>&1 || packages+=(npm)

missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$package")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  if [ "$(id -u)" != 0 ]; then sudo=sudo; else sudo=; fi
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

build_type=RelWithDebInfo
[ "$what" = bench ] && build_type=Release
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE="$build_type" > "$build_dir.configure.log" 2>&1 ||
  { cat "$build_dir.configure.log"; exit 1; }
cmake --build "$build_dir" -j"$jobs"

case "$what" in
  run)
    # The paper's walk, recorded (MCAP), and its 3D replay page.
    status=0
    "$build_dir/bin/foothold" run --record "$build_dir/walk_obstacles.mcap" deploy/walk_obstacles.xml ||
      status=$?
    if [ -f "$build_dir/share/foothold/viewer_template.html" ]; then
      "$build_dir/bin/foothold" view "$build_dir/walk_obstacles.mcap" -o "$build_dir/walk_obstacles.html" ||
        status=$?
      echo "recording: $build_dir/walk_obstacles.mcap  replay page: $build_dir/walk_obstacles.html"
    else
      echo "recording: $build_dir/walk_obstacles.mcap  (no replay page: Node.js/npm were not found)"
    fi
    exit $status ;;
  test)
    # The fuzz tests once more under AddressSanitizer + UBSan, in a build of their own.
    cmake -S . -B "$build_dir-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFOOTHOLD_SANITIZE=ON \
      > "$build_dir-asan.configure.log" 2>&1 || { cat "$build_dir-asan.configure.log"; exit 1; }
    cmake --build "$build_dir-asan" -j"$jobs" --target foothold_parser_fuzz_tests
    # Fast DDS 2.9 itself deletes its RTPSWriter through a base of another size (reported by
    # ASan at participant teardown, inside libfastrtps): that one check is off.
    ASAN_OPTIONS=new_delete_type_mismatch=0 "$build_dir-asan/bin/foothold_parser_fuzz_tests"
    exec ctest --test-dir "$build_dir" --output-on-failure -j1 ;;
  bench)
    exec cmake --build "$build_dir" --target bench ;;
  *)
    echo "usage: ./setup.sh run|test|bench" >&2; exit 2 ;;
esac
