#!/usr/bin/env bash
# The shear5000 scene run by shearcell, LAMMPS and LIGGGHTS, interleaved, REPS times each,
# with the same step count; prints each run's particle-steps per CPU-second and the physics
# figures, and the medians. Needs `apt-get install -y lammps liggghts` and a release build.
# usage: scripts/peer_comparison.sh [STEPS] [REPS] [THREADS]
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS=${1:-20000}; REPS=${2:-3}; THREADS=${3:-1}
PEERS=../shared/peers
PACKING=$PEERS/packing_spheres5000.csv
BIN=target/release/shearcell
[ -x "$BIN" ] || cargo build --release -p shearcell-cli
OUT=${RUNS_DIR:-/tmp/shearcell-peer-comparison}; mkdir -p "$OUT"
for i in $(seq 1 "$REPS"); do
  echo "== round $i"
  "$BIN" peer-scene --packing "$PACKING" --steps "$STEPS" --threads "$THREADS" | tee "$OUT/shearcell_$i.txt" | tail -5
  NSTEPS=$STEPS REPS=1 RUNS_DIR="$OUT/lammps_$i" bash "$PEERS/lammps/run.sh" | tail -3
  NSTEPS=$STEPS REPS=1 RUNS_DIR="$OUT/liggghts_$i" bash "$PEERS/liggghts/run.sh" | tail -3
done
python3 - "$OUT" "$REPS" <<'PY'
import json, re, statistics, sys
out, reps = sys.argv[1], int(sys.argv[2])
def ours(i):
    t = open(f"{out}/shearcell_{i}.txt").read()
    return {k: float(v) for k, v in re.findall(r"^(\w+)=([-0-9.e+]+)$", t, re.M)}
rows = []
s = [ours(i) for i in range(1, reps + 1)]
rows.append(("shearcell", [r["particle_steps_per_process_cpu_s"] for r in s], s[0]["contacts_per_particle"],
             s[0]["sigma_top_pa"], s[0]["sigma_bottom_pa"], s[0]["tau_top_pa"]))
for code in ("lammps", "liggghts"):
    runs = [json.load(open(f"{out}/{code}_{i}/summary.json"))["runs"][0] for i in range(1, reps + 1)]
    rows.append((code, [r["particle_steps_per_cpu_s"] for r in runs], runs[0]["contacts_per_particle_mean"],
                 runs[0]["mean_sigtop_Pa"], runs[0]["mean_sigbot_Pa"], runs[0]["mean_tautop_Pa"]))
print("| code | particle-steps per process CPU-s (median [min..max]) | contacts/particle | sigma_top Pa | sigma_bottom Pa | tau_top Pa |")
print("|---|---|---:|---:|---:|---:|")
base = statistics.median(rows[0][1])
for name, cps, z, st, sb, tt in rows:
    m = statistics.median(cps)
    print(f"| {name} | {m:.3e} [{min(cps):.3e}..{max(cps):.3e}] ({m/base:.2f}x of shearcell) | {z:.3f} | {st:.1f} | {sb:.1f} | {tt:.1f} |")
PY
