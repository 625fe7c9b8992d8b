//! Snapshot and exact restore (rollback), the state hash, and the representative-volume
//! controls (an imposed velocity gradient in, the sample's stress out).

use glam::DMat3;
use shearcell_kernel::{
    Capacity, Error, Heap, ProtocolRun, SampleDef, Scenario, ShearCell, ShearProtocol,
};
use shearcell_tests::cell;

fn loaded_cell(n: usize) -> (ShearCell<Heap>, ProtocolRun) {
    loaded_cell_with(n, Capacity::spheres(n))
}

fn loaded_cell_with(n: usize, capacity: Capacity) -> (ShearCell<Heap>, ProtocolRun) {
    let def = SampleDef::scaled(Scenario::SpheresLoose, n);
    let mut c = cell(&def.cell_def(), capacity);
    def.populate(&mut c).unwrap();
    let protocol = ShearProtocol {
        shear_start_time: 0.4,
        approach_velocity: 0.5,
        ..def.protocol()
    };
    let mut run = ProtocolRun::start(protocol, &mut c).unwrap();
    while c.time() < 0.42 {
        run.step(&mut c).unwrap();
    }
    (c, run)
}

#[test]
fn restoring_a_snapshot_replays_the_same_bits() {
    let (mut c, mut run) = loaded_cell(200);
    let mut buf = vec![0u8; c.snapshot_size()];
    let written = c.write_snapshot(&mut buf).unwrap();
    assert_eq!(written, buf.len());
    let run_saved = run;
    let h0 = c.state_hash();
    for _ in 0..500 {
        run.step(&mut c).unwrap();
    }
    let h_after = c.state_hash();
    assert_ne!(h0, h_after);
    // Roll back and replay.
    c.restore_snapshot(&buf).unwrap();
    assert_eq!(c.state_hash(), h0);
    let mut run = run_saved;
    for _ in 0..500 {
        run.step(&mut c).unwrap();
    }
    assert_eq!(
        c.state_hash(),
        h_after,
        "replay after rollback is bit-identical"
    );
    // Into a fresh cell with the same capacity.
    let (mut other, _) = loaded_cell(200);
    other.step().unwrap();
    other.restore_snapshot(&buf).unwrap();
    assert_eq!(other.state_hash(), h0);
}

/// A snapshot restored into a cell of twice the capacity continues bit for bit across
/// neighbour rebuilds: the order of force summation (the block layout of the pair lists)
/// depends on the state, not on the capacity.
#[test]
fn a_larger_cell_continues_a_snapshot_bit_for_bit() {
    let (mut c, mut run) = loaded_cell(200);
    c.set_skin(0.02 * c.skin()).unwrap();
    let mut buf = vec![0u8; c.snapshot_size()];
    c.write_snapshot(&mut buf).unwrap();
    let saved = run;
    let builds = c.neighbour_builds();
    for _ in 0..300 {
        run.step(&mut c).unwrap();
    }
    assert!(
        c.neighbour_builds() > builds + 2,
        "the window includes rebuilds"
    );
    let (mut big, _) = loaded_cell_with(200, Capacity::spheres(400));
    big.restore_snapshot(&buf).unwrap();
    let mut run = saved;
    for _ in 0..300 {
        run.step(&mut big).unwrap();
    }
    assert_eq!(big.block_layout(), c.block_layout());
    assert_eq!(big.state_hash(), c.state_hash());
}

#[test]
fn bad_snapshots_are_refused_and_the_state_kept() {
    let (mut c, _) = loaded_cell(120);
    let size = c.snapshot_size();
    let mut small = vec![0u8; size - 1];
    assert!(matches!(
        c.write_snapshot(&mut small),
        Err(Error::BufferSize { .. })
    ));
    let mut buf = vec![0u8; size];
    c.write_snapshot(&mut buf).unwrap();
    c.step().unwrap();
    let h = c.state_hash();
    let mut corrupt = buf.clone();
    corrupt[size / 2] ^= 0x10;
    assert_eq!(
        c.restore_snapshot(&corrupt),
        Err(Error::BadSnapshot("checksum mismatch (corrupted)"))
    );
    assert!(matches!(
        c.restore_snapshot(&buf[..size - 8]),
        Err(Error::BadSnapshot(_))
    ));
    assert!(matches!(
        c.restore_snapshot(&[1, 2, 3]),
        Err(Error::BadSnapshot(_))
    ));
    let mut wrong_magic = buf.clone();
    wrong_magic[0] ^= 1;
    assert!(matches!(
        c.restore_snapshot(&wrong_magic),
        Err(Error::BadSnapshot(_))
    ));
    assert_eq!(c.state_hash(), h, "failed restores change nothing");
    // A cell too small for the snapshot.
    let (small_cell, _) = loaded_cell(60);
    let mut small_cell = small_cell;
    let before = small_cell.state_hash();
    assert!(matches!(
        small_cell.restore_snapshot(&buf),
        Err(Error::CapacityExceeded(_))
    ));
    assert_eq!(small_cell.state_hash(), before);
}

#[test]
fn an_imposed_velocity_gradient_shears_the_sample_and_returns_its_stress() {
    let (mut c, _) = loaded_cell(200);
    // Simple shear with the top moving -x: L_xz = -0.5 1/s, plus compression in z (enough
    // to outpace the compaction of this loose sample under shear, which at constant volume
    // would unload its stiff contacts).
    let mut l = DMat3::ZERO;
    l.z_axis.x = -0.5;
    l.z_axis.z = -0.1;
    let gap0 = c.gap();
    c.impose_velocity_gradient(l, true).unwrap();
    let steps = (0.05 / c.time_step()) as usize;
    c.step_n(steps).unwrap();
    let m = c.measure_cell().unwrap();
    assert!(
        m.stress_entry(0, 2) > 0.0,
        "shear stress has the sign of the imposed shear"
    );
    assert!(m.mean_stress > 0.0);
    let expected_gap = gap0 * (1.0 - 0.1 * steps as f64 * c.time_step());
    assert!(
        (c.gap() - expected_gap).abs() < 1e-3 * gap0,
        "{} vs {expected_gap}",
        c.gap()
    );
    let e = m.strain_rate.unwrap();
    assert!(
        e.z_axis.x > 0.0,
        "compression-positive shear strain rate follows the walls"
    );
    // A gradient walls cannot impose is refused and nothing changes.
    let h = c.state_hash();
    let mut bad = DMat3::ZERO;
    bad.x_axis.z = 0.1;
    assert!(matches!(
        c.impose_velocity_gradient(bad, false),
        Err(Error::OutOfRange(_))
    ));
    assert!(matches!(
        c.impose_velocity_gradient(DMat3::NAN, false),
        Err(Error::NotFinite(_))
    ));
    assert_eq!(c.state_hash(), h);
    assert_eq!(c.imposed_velocity_gradient(), Some(l));
    // Stretching the periodic length.
    let lx0 = c.length_x();
    let mut stretch = DMat3::ZERO;
    stretch.x_axis.x = 0.2;
    c.impose_velocity_gradient(stretch, false).unwrap();
    c.step_n(1000).unwrap();
    let t = 1000.0 * c.time_step();
    assert!((c.length_x() / lx0 - (0.2 * t).exp()).abs() < 1e-9);
}

/// A snapshot holds the protocol run: restored into a fresh, empty cell (no particles, no
/// history) it continues the protocol bit for bit.
#[test]
fn a_snapshot_with_its_protocol_continues_in_a_fresh_cell() {
    let (mut c, mut run) = loaded_cell(200);
    let mut buf = vec![0u8; c.snapshot_size_with_protocol(Some(&run))];
    c.write_snapshot_with_protocol(Some(&run), &mut buf)
        .unwrap();
    let def = SampleDef::scaled(Scenario::SpheresLoose, 200);
    let mut fresh = cell(&def.cell_def(), Capacity::spheres(200));
    let mut fresh_run = fresh
        .restore_snapshot(&buf)
        .unwrap()
        .expect("the protocol run");
    assert_eq!(fresh_run, run);
    assert_eq!(fresh.state_hash(), c.state_hash());
    for _ in 0..400 {
        run.step(&mut c).unwrap();
        fresh_run.step(&mut fresh).unwrap();
    }
    assert_eq!(fresh.state_hash(), c.state_hash());
    // Without a protocol section there is no run to give back.
    let mut plain = vec![0u8; c.snapshot_size()];
    c.write_snapshot(&mut plain).unwrap();
    assert_eq!(fresh.restore_snapshot(&plain), Ok(None));
}

/// The environment variables through which the parent test hands a snapshot file to the
/// child process (this same test binary).
const CHILD_SNAPSHOT: &str = "SHEARCELL_TEST_SNAPSHOT_FILE";

/// Child half of `a_snapshot_continues_in_another_process`: restore the file into a fresh
/// cell, continue 300 protocol steps and print the state hash. Does nothing in a normal run.
#[test]
fn child_restores_a_snapshot_file() {
    let Ok(path) = std::env::var(CHILD_SNAPSHOT) else {
        return;
    };
    let data = std::fs::read(path).unwrap();
    let def = SampleDef::scaled(Scenario::SpheresLoose, 200);
    let mut c = cell(&def.cell_def(), Capacity::spheres(200));
    let mut run = c
        .restore_snapshot(&data)
        .unwrap()
        .expect("the protocol run");
    for _ in 0..300 {
        run.step(&mut c).unwrap();
    }
    println!("child-state-hash={:016x}", c.state_hash());
}

#[test]
fn a_snapshot_continues_in_another_process() {
    let (mut c, mut run) = loaded_cell(200);
    let mut buf = vec![0u8; c.snapshot_size_with_protocol(Some(&run))];
    c.write_snapshot_with_protocol(Some(&run), &mut buf)
        .unwrap();
    let path = std::env::temp_dir().join(format!("shearcell-snapshot-{}.bin", std::process::id()));
    std::fs::write(&path, &buf).unwrap();
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "child_restores_a_snapshot_file",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_SNAPSHOT, &path)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&path);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "child failed: {stdout}");
    let child = stdout
        .lines()
        .find_map(|l| l.split("child-state-hash=").nth(1))
        .unwrap_or_else(|| panic!("no hash from the child: {stdout}"));
    for _ in 0..300 {
        run.step(&mut c).unwrap();
    }
    assert_eq!(child, format!("{:016x}", c.state_hash()));
}

/// Every byte of the header, and bytes throughout the payload, flipped one at a time: each
/// corrupted snapshot is refused as bad (the checksum covers the header), and the cell is
/// unchanged.
#[test]
fn any_flipped_byte_is_refused_by_name_and_changes_nothing() {
    let (mut c, run) = loaded_cell(60);
    let mut buf = vec![0u8; c.snapshot_size_with_protocol(Some(&run))];
    c.write_snapshot_with_protocol(Some(&run), &mut buf)
        .unwrap();
    c.step().unwrap();
    let h = c.state_hash();
    let header = shearcell_kernel::snapshot::HEADER_BYTES;
    let stride = (buf.len() / 400).max(1);
    for at in (0..header).chain((header..buf.len()).step_by(stride)) {
        for bit in [0x01u8, 0x80] {
            let mut bad = buf.clone();
            bad[at] ^= bit;
            match c.restore_snapshot(&bad) {
                Err(Error::BadSnapshot(_)) => {}
                other => panic!("byte {at} bit {bit:#x}: {other:?}"),
            }
        }
    }
    assert_eq!(c.state_hash(), h);
    c.step().unwrap();
}

/// Edits behind a recomputed checksum: counts, indices, tags and list order are checked on
/// their own (named errors), the layout tag refuses a snapshot of another build.
#[test]
fn consistent_looking_but_invalid_snapshots_are_refused() {
    use shearcell_tests::snapshot_checks::{check_snapshot_restore, edit_input, reference_len};
    // The reference as it is restores and continues exactly.
    assert!(check_snapshot_restore(&edit_input(&[], false)));
    // Header words: layout tag (2), counts (3..8), flags (8), length (9), fingerprint (10).
    for word in 2..11u16 {
        for x in [0x01u8, 0x40] {
            assert!(!check_snapshot_restore(&edit_input(&[(8 * word, x)], true)));
        }
    }
    // Throughout the payload, resealed: refused by name or consistent; never a panic.
    let len = reference_len() as u16;
    let mut refused = 0;
    for k in 0..200u16 {
        let at = 96 + (k as u32 * 7919 % (len as u32 - 96)) as u16;
        refused += usize::from(!check_snapshot_restore(&edit_input(&[(at, 0x5a)], true)));
    }
    assert!(refused > 0, "some edits must hit a checked field");
}
