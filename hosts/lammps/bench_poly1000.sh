#!/usr/bin/env bash
# SPDX-License-Identifier: MIT OR Apache-2.0
# The poly1000 throughput table of docs/lammps.md: the same packing (poly1000.packing) run
#   1. by LAMMPS's own pair_style body/rounded/polyhedron (in.poly1000 -var pair lammps,
#      the data file in mm g ms), 1 rank;
#   2. by pair_style shearcell (in.poly1000 -var pair shearcell, SI), 1 rank (ROUNDS times);
#   3. by shearcell's own cell (polypack bench), ROUNDS times;
# then pair_style shearcell and LAMMPS's style on 2 ranks. Particle-steps per CPU-second: for
# LAMMPS, atoms x steps / (loop time x LAMMPS's "% CPU use" x ranks) (the run's loop, without
# read-in and setup); for the cell, polypack's own getrusage around the steps.
#   hosts/lammps/bench_poly1000.sh [OUTDIR]        (STEPS=1000, LAMMPS_STEPS=1000, ROUNDS=3)
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
OUT=${1:-$(mktemp -d "${TMPDIR:-/tmp}/poly1000-bench.XXXXXX")}
STEPS=${STEPS:-1000}
LAMMPS_STEPS=${LAMMPS_STEPS:-1000}
ROUNDS=${ROUNDS:-3}
LMP=${LMP:-$("$HERE/build.sh" | tail -1)}
TOOLS=${TOOLS:-$(dirname "$LMP")}
export OMP_NUM_THREADS=1 OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p "$OUT" && cd "$OUT"
"$TOOLS/polypack" data "$HERE/poly1000.packing" poly.data 2> data.err
"$TOOLS/polypack" data "$HERE/poly1000.packing" poly_mm.data mm 2>> data.err
lammps() {  # tag ranks pair data steps
  local mpi=()
  [ "$2" -gt 1 ] && mpi=(mpirun.openmpi -np "$2" --oversubscribe)
  "${mpi[@]}" "$LMP" -in "$HERE/in.poly1000" -var data "$4" -var pair "$3" -var nsteps "$5" \
    -log "$1.log" > "$1.out" 2>&1 || { echo "LAMMPS failed ($1)"; tail -5 "$1.out"; exit 1; }
  python3 - "$1.out" <<'EOF'
import re, sys
t = open(sys.argv[1]).read()
m = re.search(r"Loop time of ([\d.e+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", t)
loop, ranks, steps, atoms = float(m[1]), int(m[2]), int(m[3]), int(m[4])
cpu = loop * float(re.search(r"([\d.]+)% CPU use", t)[1]) / 100 * ranks
r = re.search(r"^RESULT .*", t, re.M)[0]
print(f"{sys.argv[1][:-4]}: {ranks} rank(s), {steps} steps, loop {loop:.3f} s, CPU {cpu:.3f} s, "
      f"{atoms * steps / cpu:.3g} particle-steps per CPU-second | {r}")
EOF
}
lammps lammps1 1 lammps poly_mm.data "$LAMMPS_STEPS"
for r in $(seq "$ROUNDS"); do
  lammps "shearcell1_$r" 1 shearcell poly.data "$STEPS"
  "$TOOLS/polypack" bench "$HERE/poly1000.packing" "$STEPS" | sed "s/^/cell_$r: /"
done
lammps shearcell2 2 shearcell poly.data "$STEPS"
lammps lammps2 2 lammps poly_mm.data 200
lammps lammps1_200 1 lammps poly_mm.data 200
