#!/usr/bin/env bash
# Installs the hosted C library: `ffi/install.sh PREFIX [LIBDIR_OF_BUILD]`.
#   PREFIX/include/ri.h, ri.hpp
#   PREFIX/lib/libri.a, libri.so
#   PREFIX/lib/cmake/ri/riConfig.cmake, riConfigVersion.cmake   (find_package(ri))
#   PREFIX/lib/pkgconfig/ri.pc                                   (pkg-config ri)
# Build first: cargo build -p ri-ffi --release (or `make install-ffi PREFIX=...`).
set -euo pipefail
PREFIX=$(realpath -m "${1:?usage: ffi/install.sh PREFIX [BUILD_LIB_DIR]}")
BUILT=$(realpath -m "${2:-${CARGO_TARGET_DIR:-target}/release}")
cd "$(dirname "$0")/.."
VERSION=$(sed -n 's/^version = "\(.*\)"/\1/p' Cargo.toml | head -1)
test -n "$VERSION"
for f in "$BUILT/libri.a" "$BUILT/libri.so"; do
  test -f "$f" || { echo "missing $f: run cargo build -p ri-ffi --release" >&2; exit 1; }
done
install -d "$PREFIX/include" "$PREFIX/lib/cmake/ri" "$PREFIX/lib/pkgconfig"
install -m 644 include/ri.h include/ri.hpp "$PREFIX/include/"
install -m 644 "$BUILT/libri.a" "$PREFIX/lib/"
install -m 755 "$BUILT/libri.so" "$PREFIX/lib/"
install -m 644 ffi/cmake/riConfig.cmake "$PREFIX/lib/cmake/ri/"
sed "s/@VERSION@/$VERSION/" ffi/cmake/riConfigVersion.cmake.in >"$PREFIX/lib/cmake/ri/riConfigVersion.cmake"
sed -e "s|@PREFIX@|$PREFIX|" -e "s/@VERSION@/$VERSION/" ffi/ri.pc.in >"$PREFIX/lib/pkgconfig/ri.pc"
echo "installed ri $VERSION into $PREFIX"
