#!/usr/bin/env bash
# A long fuzzing campaign on a shared machine: fuzz/campaign.sh GOAL TARGET... runs the
# targets round-robin, one chunk of at most CHUNK_SECONDS (default 900) each in turn, under
# `nice -n 19`, until they have executed GOAL inputs in all (counted over every run of
# the script, from fuzz/campaign/chunks.log), resuming every chunk from the kept corpus
# (fuzz/corpus/<target>, plus the committed seeds). While the file $PAUSE_FILE (default
# /work/wt/PAUSE_FUZZ) exists, no chunk starts, and a running chunk is ended at once
# (libFuzzer stops cleanly on SIGINT; its corpus is on disk). The binaries are copied to
# fuzz/campaign/bin once at the start (build them first: cargo +nightly fuzz build), so
# editing the sources meanwhile does not change what runs.
# Every chunk appends "target executions seconds status" to fuzz/campaign/chunks.log;
# a crash is left in fuzz/artifacts/<target>/ and ends that target's share (the others go on).
set -uo pipefail
cd "$(dirname "$0")"
GOAL="$1"; shift
CHUNK="${CHUNK_SECONDS:-900}"
PAUSE_FILE="${PAUSE_FILE:-/work/wt/PAUSE_FUZZ}"
BUILT=target/x86_64-unknown-linux-gnu/release
mkdir -p campaign/bin
for t in "$@"; do cp "$BUILT/$t" "campaign/bin/$t.$$"; done
done_execs() { awk -v t="$1" '$1 == t { s += $2 } END { print s + 0 }' campaign/chunks.log 2>/dev/null || echo 0; }
total_execs() { local s=0 t; for t in "$@"; do s=$(( s + $(done_execs "$t") )); done; echo "$s"; }
live=("$@")
for t in "$@"; do mkdir -p "corpus/$t" "artifacts/$t"; done
while [ "${#live[@]}" -gt 0 ] && [ "$(total_execs "$@")" -lt "$GOAL" ]; do
    next=()
    for t in "${live[@]}"; do
        while [ -e "$PAUSE_FILE" ]; do sleep 30; done
        log="campaign/$t.$$.$(date +%s).log"
        start=$(date +%s)
        nice -n 19 "campaign/bin/$t.$$" "corpus/$t" "seeds/$t" -max_total_time="$CHUNK" \
            -timeout=30 -print_final_stats=1 -artifact_prefix="artifacts/$t/" >"$log" 2>&1 &
        pid=$!
        while kill -0 "$pid" 2>/dev/null; do
            if [ -e "$PAUSE_FILE" ]; then kill -INT "$pid" 2>/dev/null; fi
            sleep 5
        done
        wait "$pid"; rc=$?
        n=$(awk '/stat::number_of_executed_units/ { print $2 }' "$log" | tail -1)
        echo "$t ${n:-0} $(( $(date +%s) - start )) rc=$rc" >>campaign/chunks.log
        # 0: the chunk's time ran out; 72: interrupted for a pause; anything else is a finding.
        if [ "$rc" -ne 0 ] && [ "$rc" -ne 72 ]; then
            echo "$t crashed: see $log and artifacts/$t/" >>campaign/chunks.log
            continue
        fi
        rm -f "$log"
        next+=("$t")
    done
    live=("${next[@]}")
done
rm -f campaign/bin/*."$$"
