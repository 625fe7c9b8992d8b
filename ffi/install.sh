#!/usr/bin/env bash
# Install the shearcell C ABI under PREFIX:
#   PREFIX/lib/libshearcell.a, PREFIX/lib/libshearcell.so
#   PREFIX/include/shearcell.h, shearcell.hpp (C++11 wrapper), shearcell.f90 (Fortran module
#   source: compile it with your Fortran compiler, .mod files are compiler specific)
#   PREFIX/lib/pkgconfig/shearcell.pc
#   PREFIX/lib/cmake/shearcell/shearcellConfig.cmake, shearcellConfigVersion.cmake
# Then: export PKG_CONFIG_PATH=PREFIX/lib/pkgconfig
#       cc app.c $(pkg-config --cflags --libs shearcell)
# or, in CMake: find_package(shearcell REQUIRED) (with CMAKE_PREFIX_PATH=PREFIX) and
#       target_link_libraries(app PRIVATE shearcell::shearcell)
# usage: ffi/install.sh PREFIX
set -euo pipefail
if [ $# -ne 1 ]; then
  echo "usage: $0 PREFIX" >&2
  exit 2
fi
mkdir -p "$1"
prefix="$(cd "$1" && pwd)"
cd "$(dirname "$0")/.."
cargo build --release -p shearcell-ffi
version="$(sed -n 's/^version = "\(.*\)"$/\1/p' Cargo.toml | head -n 1)"
install -d "$prefix/lib/pkgconfig" "$prefix/lib/cmake/shearcell" "$prefix/include"
install -m 644 target/release/libshearcell.a "$prefix/lib/"
install -m 755 target/release/libshearcell.so "$prefix/lib/"
install -m 644 include/shearcell.h include/shearcell.f90 c_examples/shearcell.hpp "$prefix/include/"
sed -e "s|@PREFIX@|$prefix|g" -e "s|@VERSION@|$version|g" include/shearcell.pc.in \
  > "$prefix/lib/pkgconfig/shearcell.pc"
install -m 644 ffi/cmake/shearcellConfig.cmake "$prefix/lib/cmake/shearcell/"
sed -e "s|@VERSION@|$version|g" ffi/cmake/shearcellConfigVersion.cmake.in \
  > "$prefix/lib/cmake/shearcell/shearcellConfigVersion.cmake"
echo "installed shearcell $version under $prefix"
