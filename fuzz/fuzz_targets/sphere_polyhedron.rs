#![no_main]
//! Fuzz target: the invariant checks of `shearcell_tests::contact_checks::check_sphere_polyhedron`.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = shearcell_tests::contact_checks::check_sphere_polyhedron(data);
});
