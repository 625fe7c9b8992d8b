#!/usr/bin/env bash
# SPDX-License-Identifier: MIT OR Apache-2.0
# pair_style shearcell against gran/hooke/history on the shear5000 scene, 1 rank, CPU time of
# the run's loop (loop time x LAMMPS's "% CPU use", without read-in and setup) and its Pair
# share. Rounds interleave the binaries so that a loaded machine weighs on each alike:
#   hosts/lammps/bench_shear5000.sh [OUTDIR]     (STEPS=2000, ROUNDS=3, SHARED=../shared,
#                                                 LMP, LMP_BEFORE: a second binary, optional)
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
OUT=${1:-$(mktemp -d "${TMPDIR:-/tmp}/shear5000-bench.XXXXXX")}
STEPS=${STEPS:-2000}
ROUNDS=${ROUNDS:-3}
SHARED=${SHARED:-$ROOT/../shared}
LMP=${LMP:-$("$HERE/build.sh" | tail -1)}
export OMP_NUM_THREADS=1
mkdir -p "$OUT" && cd "$OUT"
python3 "$SHARED/peers/csv2data.py" "$SHARED/peers/packing_spheres5000.csv" shear.data \
  0.13 0.13 0.13215866 > /dev/null
one() {  # tag binary pair
  "$2" -in "$HERE/in.shear5000" -var data shear.data -var nsteps "$STEPS" -var pair "$3" \
    -var dump /dev/null -var every "$STEPS" -log none > "$1.out" 2>&1 ||
    { echo "LAMMPS failed ($1)"; tail -5 "$1.out"; exit 1; }
  python3 - "$1.out" <<'PY'
import re, sys
t = open(sys.argv[1]).read()
m = re.search(r"Loop time of ([\d.e+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", t)
loop, steps, atoms = float(m[1]), int(m[3]), int(m[4])
cpu = loop * float(re.search(r"([\d.]+)% CPU use", t)[1]) / 100
pair = float(re.search(r"^Pair\s*\|\s*[\d.e+-]+\s*\|\s*([\d.e+-]+)", t, re.M)[1])
r = re.search(r"contacts=(\S+) sigtop=(\S+)", t)
print(f"{sys.argv[1][:-4]}: loop {loop:.3f} s, CPU {cpu:.3f} s, Pair {pair:.3f} s (avg), "
      f"{atoms * steps / cpu:.3g} particle-steps per CPU-second | contacts {r[1]} sigtop {r[2]}")
PY
}
for r in $(seq "$ROUNDS"); do
  one "hooke_$r" "$LMP" hooke
  [ -n "${LMP_BEFORE:-}" ] && one "before_$r" "$LMP_BEFORE" shearcell
  one "shearcell_$r" "$LMP" shearcell
done
