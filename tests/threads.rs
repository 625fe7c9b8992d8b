//! The parallel step gives the same bits as the serial step, for any number of threads, with
//! spheres and with polyhedra, across neighbour-list rebuilds.

use shearcell_kernel::{Capacity, Heap, ProtocolRun, SampleDef, Scenario, ShearCell};
use shearcell_tests::ScopedPool;

fn loaded(scenario: Scenario, n: usize) -> (ShearCell<Heap>, ProtocolRun) {
    shearcell_tests::fast_sheared(&SampleDef::scaled(scenario, n), 0.15)
}

fn check(scenario: Scenario, n: usize, steps: usize) {
    let (mut cell, run) = loaded(scenario, n);
    // A thin skin makes the window include several neighbour-list rebuilds.
    cell.set_skin(0.02 * cell.skin()).unwrap();
    let mut snapshot = vec![0u8; cell.snapshot_size()];
    cell.write_snapshot(&mut snapshot).unwrap();
    let mut hashes = Vec::new();
    for threads in [1usize, 2, 3, 4] {
        cell.restore_snapshot(&snapshot).unwrap();
        let mut run = run;
        let pool = ScopedPool { threads };
        let builds = cell.neighbour_builds();
        let searches = cell.parallel_neighbour_searches();
        for _ in 0..steps {
            run.update(&mut cell).unwrap();
            if threads == 1 {
                cell.step().unwrap();
            } else {
                cell.step_parallel(&pool).unwrap();
            }
        }
        assert!(
            cell.neighbour_builds() > builds,
            "the window includes rebuilds"
        );
        // On threads the pair search of every build ran in parallel (no chunk overflowed).
        let parallel_searches = cell.parallel_neighbour_searches() - searches;
        if threads == 1 {
            assert_eq!(parallel_searches, 0);
        } else {
            assert_eq!(parallel_searches, cell.neighbour_builds() - builds);
        }
        let layout = cell.block_layout();
        assert!(
            layout.sy >= 3 && layout.sz >= 3,
            "the cell is cut into blocks along y and z: {layout:?}"
        );
        assert_eq!(cell.block_colouring_conflicts(), 0);
        hashes.push(cell.state_hash());
    }
    assert!(
        hashes.iter().all(|h| *h == hashes[0]),
        "{scenario:?}: {hashes:x?}"
    );
}

#[test]
fn spheres_parallel_step_is_bit_identical_to_serial() {
    check(Scenario::SpheresDense, 600, 400);
}

#[test]
fn mixture_parallel_step_is_bit_identical_to_serial() {
    check(Scenario::MixDense, 600, 200);
}

/// `count` spheres of radius 1 mm on a lattice of pitch 1.999 mm (`nx` × `ny` per layer,
/// first centre at `(x0, 1.1 mm, 1.1 mm)`: neighbours overlap by 1 µm), with scrambled
/// velocities.
fn add_lattice(c: &mut ShearCell<Heap>, count: u32, (nx, ny): (u32, u32), x0: f64) {
    use shearcell_kernel::{DVec3, SphereDef};
    for k in 0..count {
        let (ix, iy, iz) = (k % nx, (k / nx) % ny, k / (nx * ny));
        let wobble = (k.wrapping_mul(2_654_435_761) % 1000) as f64 / 1000.0 - 0.5;
        c.add_sphere(&SphereDef {
            position: DVec3::new(
                x0 + 0.001999 * ix as f64,
                0.0011 + 0.001999 * iy as f64,
                0.0011 + 0.001999 * iz as f64,
            ),
            radius: 1e-3,
            velocity: DVec3::new(0.9 * wobble, -0.6 * wobble, 0.75 * wobble),
            ..SphereDef::default()
        })
        .unwrap();
    }
}

/// A small cell cut into blocks along x, y and z (eight colours), stepped across rebuilds on
/// 1 and 3 threads (small
/// enough for Miri, which checks the parallel phases for data races:
/// `cargo +nightly miri test -p shearcell-tests --features soft-floats --test threads small`).
#[test]
fn small_cell_with_blocks_is_bit_identical_on_threads() {
    use shearcell_kernel::{CellDef, ContactLaw, DVec3};
    let def = CellDef {
        length_x: 0.0085,
        length_y: 0.0105,
        top_z: 0.0105,
        skin: 1e-5,
        law: ContactLaw::PAPER,
        ..CellDef::default()
    };
    let cap = Capacity {
        particles: 100,
        sphere_pairs: 800,
        shape_pairs: 0,
        wall_contacts: 400,
        bins: 64,
        shapes: 0,
    };
    let mut hashes = Vec::new();
    for threads in [1usize, 3] {
        let mut c = shearcell_tests::cell(&def, cap);
        add_lattice(&mut c, 100, (4, 5), 0.0012);
        c.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
        let pool = ScopedPool { threads };
        for _ in 0..if cfg!(miri) { 40 } else { 200 } {
            if threads == 1 {
                c.step().unwrap();
            } else {
                c.step_parallel(&pool).unwrap();
            }
        }
        let layout = c.block_layout();
        assert!(
            layout.sx == 4 && layout.sy >= 3 && layout.sz >= 3,
            "{layout:?}"
        );
        assert_eq!(c.block_colouring_conflicts(), 0);
        assert!(c.neighbour_builds() > 1);
        assert!(c.diagnostics().pair_contacts > 0);
        hashes.push(c.state_hash());
    }
    assert_eq!(hashes[0], hashes[1]);
}

/// Pair lists so short that the parallel search's equal shares of them overflow: the build
/// falls back to the serial search, with the same result.
#[test]
fn a_parallel_build_that_overflows_its_shares_falls_back_to_the_serial_search() {
    let (mut roomy, run) = loaded(Scenario::SpheresDense, 600);
    roomy.set_skin(0.02 * roomy.skin()).unwrap();
    roomy.rebuild().unwrap();
    let mut snapshot = vec![0u8; roomy.snapshot_size()];
    roomy.write_snapshot(&mut snapshot).unwrap();
    let pairs = roomy.sphere_pair_count();
    let mut cap = Capacity::spheres(600);
    // Room for the lists, but well under one equal share per chunk for the busiest chunks.
    cap.sphere_pairs = pairs + pairs / 50;
    let mut hashes = Vec::new();
    for threads in [1usize, 2] {
        let def = SampleDef::scaled(Scenario::SpheresDense, 600);
        let mut cell = shearcell_tests::cell(&def.cell_def(), cap);
        cell.restore_snapshot(&snapshot).unwrap();
        let mut run = run;
        let pool = ScopedPool { threads };
        let builds = cell.neighbour_builds();
        for _ in 0..100 {
            run.update(&mut cell).unwrap();
            cell.step_parallel(&pool).unwrap();
        }
        assert!(cell.neighbour_builds() > builds);
        assert_eq!(cell.parallel_neighbour_searches(), 0, "{threads} threads");
        hashes.push(cell.state_hash());
    }
    assert_eq!(hashes[0], hashes[1]);
}

/// The parallel neighbour build (pair search by particle chunk, scatter into block order) on a
/// cell of three chunks, rebuilt at every step, on 1 and 3 threads (small enough for Miri:
/// `cargo +nightly miri test -p shearcell-tests --features soft-floats --test threads small`).
#[test]
fn small_cell_parallel_build_is_bit_identical_on_threads() {
    use shearcell_kernel::{CellDef, ContactLaw};
    let def = CellDef {
        length_x: 0.0125,
        length_y: 0.0145,
        top_z: 0.0145,
        skin: 2e-4,
        law: ContactLaw::PAPER,
        ..CellDef::default()
    };
    let cap = Capacity {
        particles: 300,
        sphere_pairs: 3000,
        shape_pairs: 0,
        wall_contacts: 1200,
        bins: 128,
        shapes: 0,
    };
    let mut hashes = Vec::new();
    for threads in [1usize, 3] {
        let mut c = shearcell_tests::cell(&def, cap);
        add_lattice(&mut c, 294, (6, 7), 0.0011);
        let pool = ScopedPool { threads };
        let steps = if cfg!(miri) { 2 } else { 30 };
        for _ in 0..steps {
            // A new skin invalidates the lists: every step rebuilds them.
            c.set_skin(def.skin).unwrap();
            if threads == 1 {
                c.step().unwrap();
            } else {
                c.step_parallel(&pool).unwrap();
            }
        }
        assert_eq!(c.neighbour_builds(), steps as u64);
        let expected = if threads == 1 { 0 } else { steps as u64 };
        assert_eq!(c.parallel_neighbour_searches(), expected);
        assert!(c.diagnostics().pair_contacts > 0);
        hashes.push(c.state_hash());
    }
    assert_eq!(hashes[0], hashes[1]);
}
