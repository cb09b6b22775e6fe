#!/usr/bin/env bash
# Installs the hosted C library: `ffi/install.sh PREFIX [LIBDIR_OF_BUILD]`.
#   PREFIX/include/ri.h, ri.hpp
#   PREFIX/lib/libri.a
#   PREFIX/lib/libri.so.X.Y.Z, libri.so.<ABI> -> libri.so.X.Y.Z, libri.so -> libri.so.<ABI>
#   PREFIX/lib/cmake/ri/riConfig.cmake, riConfigVersion.cmake   (find_package(ri))
#   PREFIX/lib/pkgconfig/ri.pc         (pkg-config ri: the shared library)
#   PREFIX/lib/pkgconfig/ri-static.pc  (pkg-config ri-static: libri.a by path)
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
# The SONAME is set once, in ffi/build.rs; read it back instead of repeating it here.
SONAME=$(readelf -d "$BUILT/libri.so" | sed -n 's/.*Library soname: \[\(.*\)\]/\1/p')
case "$SONAME" in
  libri.so.[0-9]*) ;;
  *) echo "$BUILT/libri.so has no SONAME libri.so.N (got '$SONAME'): rebuild ri-ffi" >&2; exit 1 ;;
esac
REAL=libri.so.$VERSION
install -d "$PREFIX/include" "$PREFIX/lib/cmake/ri" "$PREFIX/lib/pkgconfig"
install -m 644 include/ri.h include/ri.hpp "$PREFIX/include/"
install -m 644 "$BUILT/libri.a" "$PREFIX/lib/"
# Replace, never write through, an old link: it may point at a library still in use.
rm -f "$PREFIX/lib/libri.so" "$PREFIX/lib/$SONAME" "$PREFIX/lib/$REAL"
install -m 755 "$BUILT/libri.so" "$PREFIX/lib/$REAL"
ln -s "$REAL" "$PREFIX/lib/$SONAME"   # what the dynamic loader opens
ln -s "$SONAME" "$PREFIX/lib/libri.so" # what the linker finds for -lri
sed -e "s/@VERSION@/$VERSION/" -e "s/@SONAME@/$SONAME/" -e "s/@REAL@/$REAL/" \
  ffi/cmake/riConfig.cmake.in >"$PREFIX/lib/cmake/ri/riConfig.cmake"
sed "s/@VERSION@/$VERSION/" ffi/cmake/riConfigVersion.cmake.in >"$PREFIX/lib/cmake/ri/riConfigVersion.cmake"
sed -e "s|@PREFIX@|$PREFIX|" -e "s/@VERSION@/$VERSION/" ffi/ri.pc.in >"$PREFIX/lib/pkgconfig/ri.pc"
sed -e "s|@PREFIX@|$PREFIX|" -e "s/@VERSION@/$VERSION/" ffi/ri-static.pc.in >"$PREFIX/lib/pkgconfig/ri-static.pc"
echo "installed ri $VERSION ($SONAME) into $PREFIX"
