//! Replays the committed fuzz seeds (`fuzz/seeds/<target>/*`) and a seeded pseudo-random
//! stream of inputs through the contact invariant checks, under plain stable `cargo test`.

use shearcell_kernel::math::Rng;
use shearcell_tests::certificate_checks::check_gap_certificate;
use shearcell_tests::contact_checks::{
    check_polyhedron_plane, check_polyhedron_polyhedron, check_sphere_polyhedron,
};
use std::path::PathBuf;

type Check = fn(&[u8]) -> bool;
const TARGETS: [(&str, Check); 4] = [
    ("sphere_polyhedron", check_sphere_polyhedron),
    ("polyhedron_polyhedron", check_polyhedron_polyhedron),
    ("polyhedron_plane", check_polyhedron_plane),
    ("gap_certificate", check_gap_certificate),
];

fn seeds_dir(target: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz/seeds")
        .join(target)
}

#[test]
fn committed_seeds_pass() {
    let mut total = 0;
    for (target, check) in TARGETS {
        let dir = seeds_dir(target);
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        assert!(!files.is_empty(), "no seeds for {target}");
        for f in files {
            let data = std::fs::read(&f).unwrap();
            let r = std::panic::catch_unwind(|| check(&data));
            assert!(r.is_ok(), "seed {} fails", f.display());
            total += 1;
        }
    }
    assert!(total >= 3);
}

#[test]
fn seeded_random_inputs_pass() {
    let n = if cfg!(miri) { 20 } else { 10_000 };
    for (t, (target, check)) in TARGETS.iter().enumerate() {
        let mut rng = Rng::new(0x5eed_0000 + t as u64);
        let mut checked = 0;
        for i in 0..n {
            let len = rng.below(160) + 8;
            let data: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
            let r = std::panic::catch_unwind(|| check(&data));
            assert!(r.is_ok(), "{target}: input {i} fails: {data:?}");
            checked += r.unwrap() as usize;
        }
        // Most inputs must reach the full invariant checks, not stop at decoding.
        assert!(
            checked * 2 > n,
            "{target}: only {checked} of {n} inputs fully checked"
        );
    }
}

/// The snapshot-restore target: its committed seeds and a seeded stream of edited snapshots
/// (half of them with a recomputed checksum) keep the restore invariant of
/// `shearcell_tests::snapshot_checks`.
#[test]
fn snapshot_seeds_and_edited_snapshots_pass() {
    use shearcell_tests::snapshot_checks::{check_snapshot_restore, edit_input, reference_len};
    let dir = seeds_dir("snapshot_restore");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(files.len() >= 10, "too few snapshot seeds");
    let mut restored = 0;
    for f in &files {
        let data = std::fs::read(f).unwrap();
        let r = std::panic::catch_unwind(|| check_snapshot_restore(&data));
        assert!(r.is_ok(), "seed {} fails", f.display());
        restored += r.unwrap() as usize;
    }
    assert!(restored >= 1, "the unedited reference must restore");
    let n = if cfg!(miri) { 4 } else { 300 };
    let len = reference_len();
    let mut rng = Rng::new(0x5eed_5a4e);
    for i in 0..n {
        let edits: Vec<(u16, u8)> = (0..1 + rng.below(3))
            .map(|_| ((rng.below(len) as u16), (rng.next_u64() as u8) | 1))
            .collect();
        let input = edit_input(&edits, i % 2 == 0);
        let r = std::panic::catch_unwind(|| check_snapshot_restore(&input));
        assert!(r.is_ok(), "edited snapshot {i} fails: {edits:?}");
    }
}
