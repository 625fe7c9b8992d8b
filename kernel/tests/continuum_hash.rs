//! The continuum state hash (`ContinuumCell::state_hash`, the kernel's one `Hasher`): equal
//! states give equal hashes whatever the storage, and every part of the state counts.

use shearcell_kernel::continuum::{ContinuumCell, ContinuumParams, buffer_len};
use shearcell_kernel::hash::Hasher;

fn params() -> ContinuumParams {
    ContinuumParams::paper_dense()
}

#[test]
fn equal_states_hash_equal_in_any_storage() {
    let p = params();
    let n = buffer_len(p.columns, p.rows);
    let mut a = ContinuumCell::new(p, vec![0.0; n]).unwrap();
    let mut buf = vec![0.0; n + 7];
    let mut b = ContinuumCell::new(p, &mut buf[..]).unwrap();
    assert_eq!(a.state_hash(), b.state_hash());
    for _ in 0..5 {
        a.step(0.01).unwrap();
        b.step(0.01).unwrap();
    }
    assert_eq!(a.state_hash(), b.state_hash());
}

#[test]
fn the_hash_covers_the_fields_the_clock_and_the_load() {
    let p = params();
    let n = buffer_len(p.columns, p.rows);
    let mut c = ContinuumCell::new(p, vec![0.0; n]).unwrap();
    let start = c.state_hash();
    // It is the kernel's Hasher over the state, then time, steps, speed and load.
    let mut h = Hasher::new();
    for v in c.state() {
        h.write_f64(*v);
    }
    h.write_f64(c.time());
    h.write_u64(c.steps());
    h.write_f64(c.driven_speed());
    h.write_f64(c.params().external_load);
    assert_eq!(start, h.finish());
    c.set_external_load(p.external_load + 1.0).unwrap();
    let loaded = c.state_hash();
    assert_ne!(loaded, start, "the load counts");
    c.step(0.01).unwrap();
    assert_ne!(c.state_hash(), loaded, "a step changes it");
    let mut other = ContinuumCell::new(ContinuumParams::paper_loose(), vec![0.0; n]).unwrap();
    assert_ne!(other.state_hash(), start, "another initial state");
    other.step(0.01).unwrap();
    assert_ne!(other.state_hash(), c.state_hash());
}
