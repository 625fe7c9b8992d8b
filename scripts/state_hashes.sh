#!/usr/bin/env bash
# State hashes of short runs of every scenario, the peer-scene and the continuum cases: the
# guard of a behaviour-neutral refactor (equal output before and after).
#   scripts/state_hashes.sh [BINARY=target/release/shearcell] [THREADS=1]
# Prints one "name hash" line per case.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/shearcell}
threads=${2:-1}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
hash_of() { grep -o 'state_hash=[0-9a-f]*' "$1" | cut -d= -f2; }
for case in "spheres-dense 800 3.15" "spheres-loose 800 2.7" "mix-dense 300 0.6" "mix-loose 300 0.6"; do
  set -- $case
  "$bin" run --scenario "$1" --particles "$2" --t-end "$3" --quiet --threads "$threads" --vtk-times 100 \
    --out "$tmp/$1" >"$tmp/$1.log" 2>&1 || { cat "$tmp/$1.log"; exit 1; }
  echo "$1 $(hash_of "$tmp/$1/summary.txt") $(sha256sum "$tmp/$1/series.csv" | cut -c1-16)"
done
if [ -f ../shared/peers/packing_spheres5000.csv ]; then
  "$bin" peer-scene --packing ../shared/peers/packing_spheres5000.csv --steps 1500 \
    --threads "$threads" >"$tmp/peer.log"
  echo "peer-scene $(hash_of "$tmp/peer.log")"
fi
for c in dense loose; do
  "$bin" continuum --case "$c" --out "$tmp/c-$c" >/dev/null
  echo "continuum-$c $(sha256sum "$tmp/c-$c/continuum.csv" | cut -c1-16) $(sha256sum "$tmp/c-$c/profile.csv" | cut -c1-16)"
done
