//! The vector path gives the scalar path's bits: the same sheared sample stepped with
//! [`VectorUnits::Scalar`] and with [`VectorUnits::best`] (AVX2 where the processor has it)
//! on 1 and 2 threads ends in the same state hash, across neighbour-list rebuilds, with
//! contacts touching down, sliding and opening in the window, with and without rolling
//! resistance.

use shearcell_kernel::{Heap, ProtocolRun, SampleDef, Scenario, ShearCell, VectorUnits};
use shearcell_tests::ScopedPool;

/// A dense sphere sample with friction (the laws the lanes evaluate) and rolling resistance
/// `rolling_friction`, loaded and sheared until friction is on.
fn loaded(n: usize, rolling_friction: f64) -> (ShearCell<Heap>, ProtocolRun) {
    let mut def = SampleDef::scaled(Scenario::SpheresDense, n);
    def.law.rolling_friction = rolling_friction;
    shearcell_tests::fast_sheared(&def, 0.15)
}

/// Steps the sample with rolling resistance `rolling_friction` on both paths and 1 and 2
/// threads; asserts one state hash.
fn same_bits(rolling_friction: f64) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        assert_eq!(
            VectorUnits::best(),
            VectorUnits::Avx2,
            "AVX2 detected by std"
        );
    }
    let (mut cell, run) = loaded(600, rolling_friction);
    // A thin skin makes the window include several neighbour-list rebuilds.
    cell.set_skin(0.02 * cell.skin()).unwrap();
    let mut snapshot = vec![0u8; cell.snapshot_size()];
    cell.write_snapshot(&mut snapshot).unwrap();
    let mut hashes = Vec::new();
    for units in [VectorUnits::Scalar, VectorUnits::best()] {
        for threads in [1usize, 2] {
            cell.restore_snapshot(&snapshot).unwrap();
            cell.set_vector_units(units).unwrap();
            let mut run = run;
            let pool = ScopedPool { threads };
            let builds = cell.neighbour_builds();
            let mut contacts = 0;
            for _ in 0..300 {
                run.update(&mut cell).unwrap();
                if threads == 1 {
                    cell.step().unwrap();
                } else {
                    cell.step_parallel(&pool).unwrap();
                }
                contacts = contacts.max(cell.diagnostics().pair_contacts);
            }
            assert!(
                cell.neighbour_builds() > builds,
                "the window includes rebuilds"
            );
            assert!(contacts > 600, "a dense packing: {contacts} contacts");
            hashes.push((units, threads, cell.state_hash()));
        }
    }
    assert!(hashes.iter().all(|h| h.2 == hashes[0].2), "{hashes:x?}");
}

#[test]
fn vector_and_scalar_paths_give_the_same_bits_on_1_and_2_threads() {
    same_bits(0.0);
}

#[test]
fn vector_and_scalar_paths_give_the_same_bits_with_rolling_resistance() {
    same_bits(
        SampleDef::scaled(Scenario::SpheresDense, 600)
            .law
            .rolling_friction,
    );
}

#[test]
fn units_the_processor_lacks_are_refused() {
    let (mut cell, _) = loaded(50, 0.0);
    assert!(cell.set_vector_units(VectorUnits::Scalar).is_ok());
    assert_eq!(cell.vector_units(), VectorUnits::Scalar);
    let avx2 = VectorUnits::Avx2;
    assert_eq!(cell.set_vector_units(avx2).is_ok(), avx2.available());
    if !avx2.available() {
        assert_eq!(cell.vector_units(), VectorUnits::Scalar, "nothing changed");
    }
}
