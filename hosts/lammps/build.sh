#!/usr/bin/env bash
# SPDX-License-Identifier: MIT OR Apache-2.0
# Build lmp_shearcell: Debian's LAMMPS (liblammps0, 29 Sep 2021 Update 2, unchanged) with
# pair_style shearcell and fix wall/shearcell registered, linked against shearcell's static C
# library; and the two LAMMPS-free helpers of the poly1000 scene, polypack (the packing, its
# data file and shearcell's own cell on it) and polycheck (per-atom forces of a LAMMPS run
# against the per-pair API).
#
#   hosts/lammps/build.sh            -> target/lammps/lmp_shearcell (prints its path last)
#
# Installs with apt what is missing (liblammps0, lammps, OpenMPI, g++, xz) when run as root
# or with sudo. The LAMMPS headers the style needs (fix_neigh_history.h, neigh_request.h and
# the bundled fmt are not in liblammps-dev) come from the matching Debian source package,
# downloaded once into target/lammps/src (or set LAMMPS_SRC to a LAMMPS source tree's src/
# of the same version as the library). Environment: LAMMPS_SRC, LAMMPS_LIB (liblammps.so.0).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
OUT=${SHEARCELL_LAMMPS_BUILD:-$ROOT/target/lammps}
mkdir -p "$OUT"
say() { printf '[lammps build] %s\n' "$*" >&2; }

if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
missing=""
[ -e /usr/lib/x86_64-linux-gnu/liblammps.so.0 ] || [ -n "${LAMMPS_LIB:-}" ] || missing="$missing liblammps0 lammps"
command -v mpicxx.openmpi >/dev/null 2>&1 || missing="$missing libopenmpi-dev"
command -v mpirun.openmpi >/dev/null 2>&1 || missing="$missing openmpi-bin"
command -v g++ >/dev/null 2>&1 || missing="$missing g++"
command -v xz >/dev/null 2>&1 || missing="$missing xz-utils"
if [ -n "$missing" ]; then
  say "installing$missing"
  # shellcheck disable=SC2086
  $SUDO apt-get update -qq && $SUDO apt-get install -y -qq $missing >/dev/null
fi
LAMMPS_LIB=${LAMMPS_LIB:-/usr/lib/x86_64-linux-gnu/liblammps.so.0}

# The headers of the library's own version, from the Debian source package.
fetch_headers() {
  local dest=$OUT/src work=$OUT/apt
  rm -rf "$work" && mkdir -p "$work/parts" "$work/lists/partial" "$work/archives/partial"
  # A private deb-src list made from the system's deb sources: the system's apt state is untouched.
  local n=0
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -e "$f" ] || continue
    sed 's/^Types:.*/Types: deb-src/' "$f" > "$work/parts/src$n.sources"; n=$((n + 1))
  done
  if [ -e /etc/apt/sources.list ]; then
    grep -E '^deb ' /etc/apt/sources.list | sed 's/^deb /deb-src /' > "$work/parts/src.list" || true
  fi
  local opts=(-o "Dir::Etc::SourceList=/dev/null" -o "Dir::Etc::SourceParts=$work/parts"
              -o "Dir::State::Lists=$work/lists" -o "Dir::Cache::Archives=$work/archives")
  say "fetching the LAMMPS source package (about 80 MB) for its headers"
  apt-get "${opts[@]}" update -qq
  (cd "$work" && apt-get "${opts[@]}" source --download-only -qq lammps >/dev/null)
  local orig
  orig=$(ls "$work"/lammps_*.orig.tar.* | head -1)
  mkdir -p "$work/x"
  tar -xf "$orig" -C "$work/x" --wildcards '*/src/*.h' '*/src/fmt/*'
  rm -rf "$dest" && mv "$work"/x/*/src "$dest"
  rm -rf "$work"
}
if [ -z "${LAMMPS_SRC:-}" ]; then
  LAMMPS_SRC=$OUT/src
  [ -e "$LAMMPS_SRC/fix_neigh_history.h" ] || fetch_headers
fi
[ -e "$LAMMPS_SRC/fix_neigh_history.h" ] || { say "no fix_neigh_history.h in $LAMMPS_SRC"; exit 1; }

say "building the shearcell static library (release)"
(cd "$ROOT" && cargo build --release -p shearcell-ffi >&2)
LIB=$ROOT/target/release/libshearcell.a

say "compiling the pair style, the wall fix and the driver"
mpicxx.openmpi -O2 -std=c++11 -Wall -Wextra -DOMPI_SKIP_MPICXX -DLAMMPS_SMALLBIG \
  -I"$LAMMPS_SRC" -I"$LAMMPS_SRC/BODY" -I"$ROOT/include" -I"$HERE" \
  "$HERE/driver.cpp" "$HERE/pair_shearcell.cpp" "$HERE/fix_wall_shearcell.cpp" "$LIB" "$LAMMPS_LIB" \
  -lm -lpthread -ldl -o "$OUT/lmp_shearcell"
say "compiling polypack and polycheck"
for tool in polypack polycheck; do
  g++ -O2 -std=c++11 -Wall -Wextra -I"$ROOT/include" -I"$HERE" "$HERE/$tool.cpp" "$LIB" \
    -lm -lpthread -ldl -o "$OUT/$tool"
done
echo "$OUT/lmp_shearcell"
