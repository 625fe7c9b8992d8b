#!/usr/bin/env bash
# SPDX-License-Identifier: MIT OR Apache-2.0
# pair_style shearcell against LAMMPS's gran/hooke/history on the shear5000 scene
# (../shared/peers/SCENE.md), in the same binary (hosts/lammps/build.sh builds it):
#   1. per-atom forces and torques every 10 steps over 100 steps, 1 rank: within FORCE_TOL
#      of each frame's largest magnitude (the laws coincide; rounding differs);
#   2. the same run on 2 MPI ranks against 1 rank: within RANKS_TOL (LAMMPS itself is not
#      bitwise across rank counts: gran/hooke/history differs by ~2e-12 there too);
#   3. a restart file written at step 100, read back on 1 and on 2 ranks and run to step 200,
#      against the same process continuing: bitwise on 1 rank, within RANKS_TOL on 2;
#   4. 1000 steps: contacts per particle and wall stresses at step 1000 against the peers'
#      LAMMPS figures (SCENE.md: 5.347, sigma_top 4321.6 Pa, sigma_bot 3402.2 Pa).
# and pair_style shearcell on rounded polyhedra (atom_style body rounded/polyhedron, the
# poly1000 scene of in.poly1000 with fix wall/shearcell walls, from poly1000.packing):
#   5. the setup forces and torques against shearcell's own cell on the same packing at rest
#      (polypack forces): within CELL_TOL (the same geometry, rounded differently: the data
#      file holds the cell's vertices turned into the world frame);
#   6. 20 steps, neighbour lists rebuilt every step, on 1 and on 2 ranks: every step's
#      per-atom forces and torques against the per-pair C API evaluated directly by polycheck
#      (its own histories): within POLY_TOL; and 2 ranks against 1 rank within RANKS_TOL;
#   7. a restart file at step 20, read back on 1 rank (bitwise) and 2 ranks (RANKS_TOL)
#      against the same process continuing, steps 20..40.
# Environment: SHARED (../shared), PACKING (the packing CSV), LMP (the binary), TOOLS (where
# polypack and polycheck are; default: beside LMP), FORCE_TOL, RANKS_TOL, CELL_TOL, POLY_TOL.
# Prints "N passed, N failed" last; exits non-zero on any failure.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
SHARED=${SHARED:-$ROOT/../shared}
PACKING=${PACKING:-$SHARED/peers/packing_spheres5000.csv}
FORCE_TOL=${FORCE_TOL:-1e-11}
RANKS_TOL=${RANKS_TOL:-1e-10}
CELL_TOL=${CELL_TOL:-1e-11}
POLY_TOL=${POLY_TOL:-1e-12}
[ -e "$PACKING" ] || { echo "no packing at $PACKING (set PACKING)" >&2; exit 1; }
LMP=${LMP:-$("$HERE/build.sh" | tail -1)}
TOOLS=${TOOLS:-$(dirname "$LMP")}
WORK=$(mktemp -d "${TMPDIR:-/tmp}/shearcell-lammps.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
export OMP_NUM_THREADS=1 OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
python3 "$SHARED/peers/csv2data.py" "$PACKING" "$WORK/shear.data" 0.13 0.13 0.13215866

passed=0; failed=0
check() {  # name, command...
  local name=$1; shift
  if "$@"; then echo "ok   $name"; passed=$((passed + 1)); else echo "FAIL $name"; failed=$((failed + 1)); fi
}
run() {  # ranks pair steps every tag
  local ranks=$1 pair=$2 steps=$3 every=$4 tag=$5
  local cmd=("$LMP" -in "$HERE/in.shear5000" -var data "$WORK/shear.data" -var nsteps "$steps"
             -var pair "$pair" -var dump "$WORK/$tag.dump" -var every "$every" -log "$WORK/$tag.log")
  if [ "$ranks" -gt 1 ]; then
    mpirun.openmpi -np "$ranks" --oversubscribe "${cmd[@]}" > "$WORK/$tag.out" 2>&1
  else
    "${cmd[@]}" > "$WORK/$tag.out" 2>&1
  fi || { echo "LAMMPS failed ($tag):"; tail -20 "$WORK/$tag.out"; return 1; }
  grep -E '^Loop time|^RESULT' "$WORK/$tag.out"
}

run 1 hooke 100 10 hooke1
run 1 shearcell 100 10 shearcell1
run 2 shearcell 100 10 shearcell2
check "per-atom forces and torques vs gran/hooke/history, 100 steps, 1 rank" \
  python3 "$HERE/compare.py" "$WORK/hooke1.dump" "$WORK/shearcell1.dump" "$FORCE_TOL"
check "pair_style shearcell on 2 ranks vs 1 rank, 100 steps" \
  python3 "$HERE/compare.py" "$WORK/shearcell1.dump" "$WORK/shearcell2.dump" "$RANKS_TOL"

# Restart files: 100 steps, then a restart file and, in the same process, 100 more steps;
# the file read back (on 1 and on 2 ranks) and run for 100 steps gives the same forces at
# its setup (step 100) and at step 200: the law, every pair's shearcell history, the walls'
# history and the atoms all come back from the file. (Against a run never interrupted the
# setup step differs in LAMMPS itself: its dashpots see the full-step velocity there.)
"$LMP" -in "$HERE/in.shear5000" -var data "$WORK/shear.data" -var nsteps 100 -var pair shearcell \
  -var dump "$WORK/first.dump" -var every 100 -var restart "$WORK/r.restart" -var write_restart 1 \
  -var continued "$WORK/continued.dump" -var continue_run 1 -var continue_steps 100 \
  -log "$WORK/first.log" > "$WORK/first.out" 2>&1 || { tail -20 "$WORK/first.out"; exit 1; }
restarted() {  # ranks tag
  local ranks=$1 tag=$2 mpi=()
  [ "$ranks" -gt 1 ] && mpi=(mpirun.openmpi -np "$ranks" --oversubscribe)
  "${mpi[@]}" "$LMP" -in "$HERE/in.shear5000.restart" -var restart "$WORK/r.restart" \
    -var nsteps 100 -var dump "$WORK/$tag.dump" -var every 100 -log "$WORK/$tag.log" \
    > "$WORK/$tag.out" 2>&1 || { echo "LAMMPS failed ($tag):"; tail -20 "$WORK/$tag.out"; return 1; }
}
restarted 1 restarted1
check "restart file read on 1 rank, steps 100 and 200, vs the same process continuing (bitwise)" \
  python3 "$HERE/compare.py" "$WORK/continued.dump" "$WORK/restarted1.dump" 0
restarted 2 restarted2
check "restart file read on 2 ranks, steps 100 and 200, vs 1 rank continuing" \
  python3 "$HERE/compare.py" "$WORK/continued.dump" "$WORK/restarted2.dump" "$RANKS_TOL"

run 2 shearcell 1000 1000 long2
result=$(grep '^RESULT' "$WORK/long2.out")
within() {  # key reference relative-tolerance
  local v
  v=$(sed -E "s/.* $1=([-0-9.e+]+).*/\1/" <<<"$result")
  python3 -c "import sys; v, r, t = $v, $2, $3; print(f'  $1 = {v} (peers {r}, within {t:.1%}: {abs(v - r) <= t * abs(r)})'); sys.exit(abs(v - r) > t * abs(r))"
}
check "contacts per particle at step 1000 (2 ranks)" within contacts 5.347 0.005
check "sigma_top at step 1000 (2 ranks)" within sigtop 4321.6 0.002
check "sigma_bot at step 1000 (2 ranks)" within sigbot 3402.2 0.002

echo "sphere checks: $SECONDS s"
poly_start=$SECONDS
# Rounded polyhedra (the poly1000 scene). Dumps: id x y z vx vy vz quat(4) angmom(3) f(3)
# torque(3): the forces and torques start at column 14.
POLY=$WORK/poly.data
"$TOOLS/polypack" data "$HERE/poly1000.packing" "$POLY" 2> "$WORK/polypack.out"
"$TOOLS/polypack" forces "$HERE/poly1000.packing" "$WORK/cell0.dump" 2>> "$WORK/polypack.out"
poly() {  # ranks steps tag [-var ...]
  local ranks=$1 steps=$2 tag=$3 mpi=()
  shift 3
  [ "$ranks" -gt 1 ] && mpi=(mpirun.openmpi -np "$ranks" --oversubscribe)
  "${mpi[@]}" "$LMP" -in "$HERE/in.poly1000" -var data "$POLY" -var pair shearcell \
    -var nsteps "$steps" -var every 1 -var dump "$WORK/$tag.dump" -log "$WORK/$tag.log" "$@" \
    > "$WORK/$tag.out" 2>&1 || { echo "LAMMPS failed ($tag):"; tail -20 "$WORK/$tag.out"; return 1; }
  grep -E '^Loop time|^RESULT' "$WORK/$tag.out"
}
poly 1 0 poly0
check "bodies: setup forces and torques vs shearcell's cell on the packing at rest" \
  python3 "$HERE/compare.py" "$WORK/cell0.dump" "$WORK/poly0.dump" "$CELL_TOL" 1 14
poly 1 20 poly1 -var neigh_check no
check "bodies: 20 steps, 1 rank, vs the per-pair API evaluated directly (polycheck)" \
  "$TOOLS/polycheck" "$POLY" "$WORK/poly1.dump" "$POLY_TOL"
poly 2 20 poly2 -var neigh_check no
check "bodies: 20 steps, 2 ranks, vs the per-pair API evaluated directly (polycheck)" \
  "$TOOLS/polycheck" "$POLY" "$WORK/poly2.dump" "$POLY_TOL"
check "bodies: 2 ranks vs 1 rank, 20 steps" \
  python3 "$HERE/compare.py" "$WORK/poly1.dump" "$WORK/poly2.dump" "$RANKS_TOL" 14
"$LMP" -in "$HERE/in.poly1000" -var data "$POLY" -var pair shearcell -var nsteps 20 -var every 10 \
  -var dump "$WORK/pfirst.dump" -var restart "$WORK/p.restart" -var write_restart 1 \
  -var continued "$WORK/pcontinued.dump" -var continue_steps 20 -log "$WORK/pfirst.log" \
  > "$WORK/pfirst.out" 2>&1 || { tail -20 "$WORK/pfirst.out"; exit 1; }
prestarted() {  # ranks tag
  local ranks=$1 tag=$2 mpi=()
  [ "$ranks" -gt 1 ] && mpi=(mpirun.openmpi -np "$ranks" --oversubscribe)
  "${mpi[@]}" "$LMP" -in "$HERE/in.poly1000.restart" -var restart "$WORK/p.restart" \
    -var data "$POLY" -var nsteps 20 -var dump "$WORK/$tag.dump" -var every 10 \
    -log "$WORK/$tag.log" > "$WORK/$tag.out" 2>&1 ||
    { echo "LAMMPS failed ($tag):"; tail -20 "$WORK/$tag.out"; return 1; }
}
prestarted 1 prestarted1
check "bodies: restart file read on 1 rank, steps 20..40, vs the same process continuing (bitwise)" \
  python3 "$HERE/compare.py" "$WORK/pcontinued.dump" "$WORK/prestarted1.dump" 0 14
prestarted 2 prestarted2
check "bodies: restart file read on 2 ranks, steps 20..40, vs 1 rank continuing" \
  python3 "$HERE/compare.py" "$WORK/pcontinued.dump" "$WORK/prestarted2.dump" "$RANKS_TOL" 14

echo "polyhedron checks: $((SECONDS - poly_start)) s"
echo "$passed passed, $failed failed"
[ "$failed" = 0 ]
