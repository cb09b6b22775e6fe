#!/usr/bin/env bash
# `make test-pcl`: builds examples/pcl against an installed ri (find_package(ri)) and
# PCL, runs it on tests/pcl/make_cloud.py's PCD file, and checks its output with
# tests/pcl/reference.py (an f64 reference that reads the file on its own).
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
CARGO=${CARGO:-cargo}
TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target}
case "$TARGET_DIR" in /*) ;; *) TARGET_DIR=$ROOT/$TARGET_DIR ;; esac
BUILD=$TARGET_DIR/pcl-example
rm -rf "$BUILD"
mkdir -p "$BUILD"

$CARGO build -p ri-ffi --release --locked
bash ffi/install.sh "$BUILD/prefix" "$TARGET_DIR/release"
cmake -S examples/pcl -B "$BUILD/build" -DCMAKE_PREFIX_PATH="$BUILD/prefix" \
  -DCMAKE_BUILD_TYPE=Release >"$BUILD/configure.log" 2>&1 || { cat "$BUILD/configure.log"; exit 1; }
cmake --build "$BUILD/build" -j 2 >"$BUILD/build.log" 2>&1 || { cat "$BUILD/build.log"; exit 1; }
echo "built $BUILD/build/ri_pcl_roughest (PCL $(dpkg-query -W -f '${Version}' libpcl-dev))"

python3 tests/pcl/make_cloud.py "$BUILD/cloud.pcd"
# The reference's cells are on the world lattice floor(x / 0.2); 15 roughest, h = 0.09 m.
"$BUILD/build/ri_pcl_roughest" "$BUILD/cloud.pcd" 0.2 0.09 15 >"$BUILD/out.txt"
python3 tests/pcl/reference.py "$BUILD/cloud.pcd" 0.2 0.09 15 <"$BUILD/out.txt"

# Bad input: a missing file and a bad cell size fail with a message, not a crash.
if "$BUILD/build/ri_pcl_roughest" "$BUILD/missing.pcd" 2>"$BUILD/err.txt"; then
  echo "pcl-example: a missing file was accepted"; exit 1
fi
if "$BUILD/build/ri_pcl_roughest" "$BUILD/cloud.pcd" 0 2>"$BUILD/err.txt"; then
  echo "pcl-example: cell size 0 was accepted"; exit 1
fi
grep -q cell_size_m "$BUILD/err.txt"
echo "pcl-example: bad input refused (2 passed, 0 failed)"
echo "test-pcl: all checks passed"
