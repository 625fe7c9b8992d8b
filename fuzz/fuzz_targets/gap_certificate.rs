#![no_main]
//! Fuzz target: the exactness of the force loop's skip of pairs certified apart
//! (`shearcell_tests::certificate_checks::check_gap_certificate`).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = shearcell_tests::certificate_checks::check_gap_certificate(data);
});
