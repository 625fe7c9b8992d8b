#!/usr/bin/env bash
# test.sh: the femxdem tests (docs/femxdem.md), run by .ci/run. Needs an MPI (OpenMPI or
# MPICH: mpicc, mpif90, mpirun) and gfortran; skips with a message when mpirun is absent.
#
#   hosts/femxdem/test.sh [OUT]     (OUT: a scratch directory, default target/femxdem-test)
#   MPICC=mpicc.mpich MPIFC=mpif90.mpich MPIRUN=mpirun.mpich hosts/femxdem/test.sh   (MPICH)
#
# Builds target/release/libshearcell.a and both hosts, then checks:
#   1. ranks: every RVE's state hash and the column's whole history (stresses, strains,
#      displacements, tangents) are bitwise equal on 1, 2 and 3 ranks, with samples freshly
#      prepared and restored from the preparation cache (snapshot files, fresh handles);
#   2. migration: cells moved between ranks (MPI_Send of snapshot bytes) leave it unchanged;
#   3. restart: a run stopped after increment 2 and restarted from its files on another
#      number of ranks continues bit for bit;
#   4. wire faults: a truncated or corrupted snapshot received over MPI is refused by name,
#      the receiving rank reports it, the cell stays where it was and the run goes on;
#   5. one Gauss point under the strain of c_examples/rve.c prints rve.c's stresses bitwise;
#   6. equilibrium: sym sigma_xz of neighbouring elements within the tolerance, sigma_zz of
#      the top element within it of the load, at every increment;
#   7. tangent: the column's response to a small extra shear increment equals the series
#      combination of its RVEs' tangents,
#      and a homogeneous column's response the tangent of one RVE alone;
#   8. the Fortran 2008 driver prints the C driver's lines, bit for bit, on 1, 2 and 3 ranks,
#      with migrations, a refused migration, and restarted from the C driver's checkpoint.
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
OUT="${1:-$ROOT/target/femxdem-test}"

LAUNCHER="${MPIRUN:-mpirun}"
if ! command -v "$LAUNCHER" >/dev/null 2>&1; then
  echo "femxdem tests: no $LAUNCHER on this machine: skipped"
  exit 0
fi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
version="$("$LAUNCHER" --version 2>&1 || true)"
case "$version" in
  *"Open MPI"*) MPIRUN=("$LAUNCHER" --oversubscribe) ;;
  *) MPIRUN=("$LAUNCHER") ;;
esac

rm -rf "$OUT"
mkdir -p "$OUT/prep"
(cd "$ROOT" && cargo build --release -q -p shearcell-ffi)
make -s -C "$HERE" BUILD="$OUT/build" ROOT="$ROOT" >/dev/null
C="$OUT/build/femxdem"
F="$OUT/build/femxdem_f"

failures=0
pass() { printf 'ok    %s\n' "$*"; }
fail() { printf 'FAIL  %s\n' "$*"; failures=$((failures + 1)); }
# The lines of a run that must not depend on ranks, migration or restart.
history() { grep -E '^(dt|step|elem|tangent|node),' "$1"; }
# run NAME NP HOST ARGS...: stdout to OUT/NAME.csv, stderr to OUT/NAME.err, status in $rc.
run() {
  local name="$1" np="$2" host="$3"
  shift 3
  rc=0
  "${MPIRUN[@]}" -np "$np" "$host" "$@" >"$OUT/$name.csv" 2>"$OUT/$name.err" || rc=$?
}
same() { # same WHAT A B: the history of two runs is equal
  if diff -q <(history "$OUT/$2.csv") <(history "$OUT/$3.csv") >/dev/null; then
    pass "$1"
  else
    fail "$1 ($2 vs $3: diff <(grep -v -E '^(config|timing)' $OUT/$2.csv) ...)"
  fi
}
ran() { # ran NAME: the run succeeded
  if [ "$rc" -ne 0 ]; then
    fail "$1 exited with $rc: $(tail -3 "$OUT/$1.err")"
    return 1
  fi
}

# A small column: 6 elements, 200-particle sphere samples, 4 increments of 150 DEM steps.
COL=(--elements 6 --particles 200 --prep-time 0.3 --increments 4 --steps 150)

# 1. ranks (the first run prepares the samples without a cache, the second fills it)
run fresh 1 "$C" "${COL[@]}" && ran fresh
run c1 1 "$C" "${COL[@]}" --prep-dir "$OUT/prep" && ran c1
run c2 2 "$C" "${COL[@]}" --prep-dir "$OUT/prep" && ran c2
run c3 3 "$C" "${COL[@]}" --prep-dir "$OUT/prep" && ran c3
same "preparation cache: restored samples equal freshly prepared ones" fresh c1
same "2 ranks equal 1 rank (hashes, stresses, strains, displacements)" c1 c2
same "3 ranks equal 1 rank" c1 c3
if [ "$(grep -c '^elem,' "$OUT/c1.csv")" -ne 30 ]; then fail "expected 5 x 6 element lines"; fi

# 2. migration
run m2 2 "$C" "${COL[@]}" --prep-dir "$OUT/prep" --migrate 1:0:1,2:5:0,3:0:0 && ran m2
run m3 3 "$C" "${COL[@]}" --prep-dir "$OUT/prep" --migrate 1:1:2,1:4:0,2:1:0,3:2:0 && ran m3
same "2 ranks with 3 migrations equal 1 rank" c1 m2
same "3 ranks with 4 migrations equal 1 rank" c1 m3
accepted=$(cat "$OUT/m2.csv" "$OUT/m3.csv" | grep -c '^migrate,.*,accepted$' || true)
if [ "$accepted" -eq 7 ]; then
  pass "7 migrations accepted"
else
  fail "$accepted of 7 migrations accepted"
fi

# 3. restart from files (written on 2 ranks, continued on 3 and on 1)
mkdir -p "$OUT/ckpt"
run s2 2 "$C" "${COL[@]}" --prep-dir "$OUT/prep" --checkpoint 2:"$OUT/ckpt" --stop-after 2 && ran s2
run r3 3 "$C" "${COL[@]}" --restart "$OUT/ckpt" && ran r3
run r1 1 "$C" "${COL[@]}" --restart "$OUT/ckpt" && ran r1
cat "$OUT/s2.csv" "$OUT/r3.csv" >"$OUT/sr3.csv"
cat "$OUT/s2.csv" "$OUT/r1.csv" >"$OUT/sr1.csv"
same "stopped after 2 on 2 ranks + restarted on 3 ranks = uninterrupted" c1 sr3
same "stopped after 2 on 2 ranks + restarted on 1 rank = uninterrupted" c1 sr1
run rbad 2 "$C" --elements 5 --restart "$OUT/ckpt"
if [ "$rc" -ne 0 ] && grep -q "written with elements = 6, this run has 5" "$OUT/rbad.err"; then
  pass "a restart with another column is refused by name"
else
  fail "a restart with another column was not refused by name"
fi

# 3b. damaged checkpoint files: the rank that reads one reports it by name, and the run
#     stops with status 2 instead of crashing
flip_byte() { # FILE OFFSET: invert the bits of one byte in place
  local b
  b=$(od -An -tu1 -j "$2" -N1 "$1" | tr -d ' ')
  printf "\\$(printf '%03o' $((b ^ 255)))" | dd of="$1" bs=1 seek="$2" count=1 conv=notrunc \
    2>/dev/null
}
cp -r "$OUT/ckpt" "$OUT/ckflip"
flip_byte "$OUT/ckflip/cell_4.cell" 5000
run rflip 3 "$C" "${COL[@]}" --restart "$OUT/ckflip"
want="rank 2: restart: element 4: .*ckflip/cell_4.cell: restore the snapshot"
if [ "$rc" -eq 2 ] && grep -q "$want: SHEARCELL_STATUS_BAD_SNAPSHOT" "$OUT/rflip.err"; then
  pass "a corrupted checkpoint cell is refused as BAD_SNAPSHOT by its rank"
else
  fail "a corrupted checkpoint cell (rc $rc): $(grep -m1 'element 4' "$OUT/rflip.err" || true)"
fi
cp -r "$OUT/ckpt" "$OUT/ckcut"
head -c 20000 "$OUT/ckpt/cell_1.cell" >"$OUT/ckcut/cell_1.cell"
run rcut 2 "$F" "${COL[@]}" --restart "$OUT/ckcut"
want="rank 0: restart: element 1: .*ckcut/cell_1.cell: truncated cell file"
if [ "$rc" -eq 2 ] && grep -q "$want" "$OUT/rcut.err"; then
  pass "a truncated checkpoint cell is refused by name by its rank (Fortran)"
else
  fail "a truncated checkpoint cell (rc $rc): $(grep -m1 'element 1' "$OUT/rcut.err" || true)"
fi

# 4. wire faults: the cell stays on its rank, the run continues unchanged
REFUSED="rank 1: element 0: the snapshot from rank 0 .* was refused, the cell stays on rank 0"
REFUSED="$REFUSED: restore the snapshot: SHEARCELL_STATUS_BAD_SNAPSHOT"
for fault in truncate flip; do
  run "w$fault" 2 "$C" "${COL[@]}" --prep-dir "$OUT/prep" --migrate 2:0:1 --wire-fault "$fault"
  ran "w$fault" || continue
  if grep -q '^migrate,2,0,0,1,refused$' "$OUT/w$fault.csv" \
      && grep -q "$REFUSED" "$OUT/w$fault.err"; then
    pass "a $fault snapshot over the wire is refused as BAD_SNAPSHOT by the receiving rank"
  else
    fail "a $fault snapshot over the wire: $(grep -m1 'rank 1' "$OUT/w$fault.err" || true)"
  fi
  same "the run goes on unchanged after the refused ($fault) migration" c1 "w$fault"
done

# 5. one Gauss point = c_examples/rve.c (300 particles, 0.3 s, 5 increments of 200 steps)
cc -O2 -I"$ROOT/include" "$ROOT/c_examples/rve.c" -o "$OUT/build/rve" \
  "$ROOT/target/release/libshearcell.a" -lm -lpthread -ldl
"$OUT/build/rve" >"$OUT/rve.csv"
run one 1 "$C" --elements 1 --top-z strain --vertical-strain -0.25 --increments 5 && ran one
if diff <(grep -E '^[0-9]' "$OUT/rve.csv" | cut -d, -f2-) \
    <(grep -E '^elem,[1-9]' "$OUT/one.csv" | cut -d, -f7-15) >/dev/null; then
  pass "one Gauss point reproduces c_examples/rve.c's stresses bitwise"
else
  fail "one Gauss point differs from c_examples/rve.c"
fi

# 6. equilibrium at every converged increment
check_equilibrium() { # NAME TOL P
  awk -F, -v tol="$2" -v p="$3" '
    $1 == "elem" && $2 > 0 {
      k = $2; e = $3; s = 0.5 * ($9 + $13); zz = $15
      if (e > 0) { d = s - prev; if (d < 0) d = -d; if (d > worst) worst = d }
      prev = s; top = zz
    }
    $1 == "step" { n++ }
    END {
      d = top - p; if (d < 0) d = -d
      printf "max |jump of sym sigma_xz| %.3g Pa, |sigma_zz(top) - p| %.3g Pa", worst, d
      printf " over %d increments\n", n
      exit !(n > 0 && worst <= tol && d <= tol)
    }' "$OUT/$1.csv"
}
if msg=$(check_equilibrium c1 5 5000); then
  pass "equilibrium: $msg"
else
  fail "equilibrium: $msg"
fi

# 7. tangent: from the checkpoint after increment 2, one more increment of shear 5e-5 and
#    one of 0, both with a tolerance of 0.05 Pa. The column's d(sym sigma_xz) / d(shear)
#    must match 1 / mean(1 / G_e), G_e = D11 - D12 D21 / D22 from the RVEs' probes (the
#    normal stress held), within 15 %.
TAN=(--elements 6 --particles 200 --prep-time 0.3 --increments 3 --steps 150 --tol 0.05
  --max-iter 20)
run t1 1 "$C" "${TAN[@]}" --shear 5e-5 --restart "$OUT/ckpt" && ran t1
run t0 1 "$C" "${TAN[@]}" --shear 0 --restart "$OUT/ckpt" && ran t0
if msg=$(awk -F, -v shear=5e-5 '
    FNR == 1 { file++ }
    $1 == "elem" && $2 == 3 { s[file, $3] = 0.5 * ($9 + $13); n = $3 + 1 }
    $1 == "tangent" && $2 == 3 && file == 1 { inv += 1 / ($4 - $5 * $6 / $7) }
    END {
      for (e = 0; e < n; e++) col += (s[1, e] - s[2, e]) / n
      col /= shear; pred = n / inv
      r = (col - pred) / pred; if (r < 0) r = -r
      printf "column %.4g Pa, RVE tangents in series %.4g Pa (%.1f %%)\n", col, pred, 100 * r
      exit !(n == 6 && r <= 0.15)
    }' "$OUT/t1.csv" "$OUT/t0.csv"); then
  pass "tangent: $msg"
else
  fail "tangent: $msg"
fi

# 7b. a homogeneous column (3 copies of element 0's sample) against one RVE alone: the
#     column's d(sym sigma_xz) / d(shear) after one increment must match that RVE's own
#     response within 5 % and its tangent G = D11 - D12 D21 / D22 within 15 %.
HOM=(--particles 200 --prep-time 0.3 --steps 150 --tol 0.05 --max-iter 20)
mkdir -p "$OUT/ckh" "$OUT/cks"
run hc 1 "$C" "${HOM[@]}" --elements 3 --homogeneous --prep-dir "$OUT/prep" --increments 1 \
  --checkpoint 1:"$OUT/ckh" && ran hc
run sc 1 "$C" "${HOM[@]}" --elements 1 --prep-dir "$OUT/prep" --increments 1 \
  --checkpoint 1:"$OUT/cks" && ran sc
run h1 1 "$C" "${HOM[@]}" --elements 3 --increments 2 --shear 5e-5 --restart "$OUT/ckh" && ran h1
run h0 1 "$C" "${HOM[@]}" --elements 3 --increments 2 --shear 0 --restart "$OUT/ckh" && ran h0
run s1 1 "$C" "${HOM[@]}" --elements 1 --increments 2 --shear 5e-5 --restart "$OUT/cks" && ran s1
run s0 1 "$C" "${HOM[@]}" --elements 1 --increments 2 --shear 0 --restart "$OUT/cks" && ran s0
if msg=$(awk -F, -v shear=5e-5 '
    FNR == 1 { file++ }
    $1 == "elem" && $2 == 2 && file <= 2 { s[file, $3] = 0.5 * ($9 + $13); n = $3 + 1 }
    $1 == "elem" && $2 == 2 && file >= 3 { one[file] = 0.5 * ($9 + $13) }
    $1 == "tangent" && $2 == 2 && file == 3 { g = $4 - $5 * $6 / $7 }
    END {
      for (e = 0; e < n; e++) col += (s[1, e] - s[2, e]) / n
      col /= shear; rve = (one[3] - one[4]) / shear
      r = (col - g) / g; if (r < 0) r = -r
      q = (col - rve) / rve; if (q < 0) q = -q
      printf "homogeneous column %.4g Pa, the RVE alone %.4g Pa (%.1f %%),", col, rve, 100 * q
      printf " its tangent %.4g Pa", g
      printf " (%.1f %%)\n", 100 * r
      exit !(n == 3 && q <= 0.05 && r <= 0.15)
    }' "$OUT/h1.csv" "$OUT/h0.csv" "$OUT/s1.csv" "$OUT/s0.csv"); then
  pass "tangent: $msg"
else
  fail "tangent: $msg"
fi

# 8. the Fortran driver prints the C driver's lines, also with migrations, with a refused
#    migration and restarted from the C driver's checkpoint
for np in 1 2 3; do
  run "f$np" "$np" "$F" "${COL[@]}" --prep-dir "$OUT/prep" && ran "f$np"
  same "Fortran on $np rank(s) equals C" c1 "f$np"
done
run fm3 3 "$F" "${COL[@]}" --prep-dir "$OUT/prep" --migrate 1:1:2,1:4:0,2:1:0,3:2:0 && ran fm3
same "Fortran on 3 ranks with 4 migrations equals C" c1 fm3
run fw 2 "$F" "${COL[@]}" --prep-dir "$OUT/prep" --migrate 2:0:1 --wire-fault flip && ran fw
if grep -q '^migrate,2,0,0,1,refused$' "$OUT/fw.csv" \
    && grep -q "$REFUSED" "$OUT/fw.err"; then
  pass "Fortran: a corrupted snapshot over the wire is refused as BAD_SNAPSHOT"
else
  fail "Fortran: a corrupted snapshot over the wire: $(grep -m1 'rank 1' "$OUT/fw.err" || true)"
fi
same "Fortran: the run goes on unchanged after the refused migration" c1 fw
run fr2 2 "$F" "${COL[@]}" --restart "$OUT/ckpt" && ran fr2
cat "$OUT/s2.csv" "$OUT/fr2.csv" >"$OUT/sfr2.csv"
same "C stopped after 2 + Fortran restarted from its files on 2 ranks = uninterrupted" c1 sfr2

if [ "$failures" -ne 0 ]; then
  echo "femxdem tests: $failures failed (outputs in $OUT)"
  exit 1
fi
echo "femxdem tests: all passed"
