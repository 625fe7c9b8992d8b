#![no_main]
//! Fuzz target: the restore invariant of `shearcell_tests::snapshot_checks` (arbitrary bytes,
//! and a real snapshot with edits, with or without a recomputed checksum).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = shearcell_tests::snapshot_checks::check_snapshot_restore(data);
});
