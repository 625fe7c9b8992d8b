#!/usr/bin/env bash
# Runs every contact fuzz target for FUZZ_SECONDS (default 45) each, starting from the
# committed seeds. Needs a nightly toolchain; skips (exit 0) when none is installed.
# Crashes are left in fuzz/artifacts/<target>/ and make the script fail.
set -euo pipefail
cd "$(dirname "$0")"
SECONDS_EACH="${FUZZ_SECONDS:-45}"
if ! rustup toolchain list 2>/dev/null | grep -q nightly; then
    echo "fuzz/run.sh: no nightly toolchain, skipping fuzzing"
    exit 0
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --locked
fi
status=0
for target in sphere_polyhedron polyhedron_polyhedron polyhedron_plane snapshot_restore; do
    mkdir -p "corpus/$target"
    echo "== fuzzing $target for ${SECONDS_EACH}s"
    if ! cargo +nightly fuzz run "$target" "corpus/$target" "seeds/$target" -- \
        -max_total_time="$SECONDS_EACH" -print_final_stats=1; then
        echo "fuzz/run.sh: $target found a failure (see fuzz/artifacts/$target)"
        status=1
    fi
done
exit $status
