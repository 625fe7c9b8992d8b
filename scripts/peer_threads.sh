#!/usr/bin/env bash
# The peer-scene on 1 thread and on 2 threads of each pool, interleaved over ROUNDS rounds
# (the machine's load drifts; interleaving shares the drift), with medians and speed-ups.
#   scripts/peer_threads.sh [ROUNDS=5] [STEPS=10000]
# Needs a release build: cargo build --release -p shearcell-cli
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-5}
steps=${2:-10000}
bin=target/release/shearcell
packing=../shared/peers/packing_spheres5000.csv
[ -x "$bin" ] || { echo "build first: cargo build --release -p shearcell-cli" >&2; exit 1; }
[ -f "$packing" ] || { echo "missing $packing" >&2; exit 1; }
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for r in $(seq "$rounds"); do
  for cfg in "1 builtin" "2 builtin" "2 rayon"; do
    set -- $cfg
    res=$("$bin" peer-scene --packing "$packing" --steps "$steps" --threads "$1" --pool "$2")
    hash=$(grep -o 'state_hash=[0-9a-f]*' <<<"$res" | cut -d= -f2)
    rate=$(grep -o 'particle_steps_per_wall_s=[0-9.e+]*' <<<"$res" | cut -d= -f2)
    echo "$r $1 $2 $hash $rate" | tee -a "$out"
  done
done
python3 - "$out" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
hashes = {r[3] for r in rows}
by = {}
for r in rows:
    by.setdefault((r[1], r[2]), []).append(float(r[4]))
base = statistics.median(by[("1", "builtin")])
print("state hashes:", ", ".join(sorted(hashes)), "(same)" if len(hashes) == 1 else "(DIFFER)")
for (t, pool), v in by.items():
    m = statistics.median(v)
    print(f"threads {t} {pool:8}: median {m:.3e} particle-steps/s, speed-up {m / base:.3f}")
sys.exit(0 if len(hashes) == 1 else 1)
PY
