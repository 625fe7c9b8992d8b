//! The invariant of a snapshot restore, for the `snapshot_restore` fuzz target and its replay:
//! whatever bytes a host hands in, the restore either fails with a named error and leaves the
//! cell exactly as it was (and still steppable), or succeeds and the cell steps without a
//! panic; the unmodified snapshot continues exactly like the original.
//!
//! The input's first byte chooses the mode:
//! - even: the rest is the snapshot itself (arbitrary bytes);
//! - odd: the rest is a list of edits `(offset: u16 LE, xor: u8)` applied to a real snapshot
//!   of a small mixed cell under the paper's protocol; with bit 1 set the checksum is
//!   recomputed after the edits, so the checks behind the checksum (counts, indices, tags,
//!   list order) are reached too.

use shearcell_kernel::hash::Hasher;
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
use shearcell_kernel::snapshot::HEADER_BYTES;
use shearcell_kernel::{
    Buffers, Capacity, Error, Heap, ProtocolRun, SampleDef, Scenario, ShearCell, ShearProtocol,
};
use std::cell::RefCell;
use std::sync::OnceLock;

/// Particles of the reference cell.
const PARTICLES: usize = 30;
/// Steps taken after a restore.
const STEPS: usize = 3;

/// The reference: a snapshot of a small mixed cell in contact, its protocol run and hashes.
struct Reference {
    snapshot: Vec<u8>,
    run: ProtocolRun,
    hash: u64,
    hash_after_steps: u64,
}

/// The paper's mixture in a cell just wide enough for the neighbour grid (3.4 cm), created
/// in a tall column so that it fits.
fn sample() -> SampleDef {
    SampleDef {
        cell_length: 0.034,
        initial_solid_fraction: 0.05,
        ..SampleDef::scaled(Scenario::MixDense, PARTICLES)
    }
}

fn capacity() -> Capacity {
    sample().capacity()
}

/// An empty cell of the sample's definition and shape table (the tetrahedron and the
/// octahedron, as `populate` registers them), without particles: cheap to make.
fn empty_cell() -> ShearCell<Heap> {
    let mut cell = ShearCell::new(&sample().cell_def(), Buffers::allocate(&capacity()))
        .expect("valid definition");
    for shape in &reference_shapes().0 {
        cell.add_shape(shape.clone()).expect("room for the shapes");
    }
    cell
}

/// The paper's tetrahedron and octahedron, made once.
fn reference_shapes() -> &'static (Vec<ConvexPolyhedron>,) {
    static SHAPES: OnceLock<(Vec<ConvexPolyhedron>,)> = OnceLock::new();
    SHAPES.get_or_init(|| {
        (vec![
            ConvexPolyhedron::paper_tetrahedron(),
            ConvexPolyhedron::paper_octahedron(),
        ],)
    })
}

fn reference() -> &'static Reference {
    static REFERENCE: OnceLock<Reference> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let def = sample();
        let mut cell = ShearCell::new(&def.cell_def(), Buffers::allocate(&capacity()))
            .expect("valid definition");
        def.populate(&mut cell).expect("the sample fits");
        let protocol = ShearProtocol {
            approach_velocity: 1.0,
            load_change_time: 0.02,
            friction_start_time: 0.02,
            shear_start_time: 0.03,
            ..sample().protocol()
        };
        let mut run = ProtocolRun::start(protocol, &mut cell).expect("protocol starts");
        // On until polyhedra touch each other, spheres and a wall (with apart pairs left).
        let rich = |c: &ShearCell<Heap>| {
            let ((pp, pp_touching), (sp, sp_touching)) = c.shape_pair_counts();
            pp_touching > 0
                && sp_touching > 0
                && pp + sp > pp_touching + sp_touching
                && c.diagnostics().wall_contacts > 0
        };
        while cell.time() < 0.04 || !rich(&cell) {
            assert!(cell.time() < 0.5, "the reference never gets into contact");
            run.step(&mut cell).expect("the reference steps");
        }
        let mut snapshot = vec![0u8; cell.snapshot_size_with_protocol(Some(&run))];
        cell.write_snapshot_with_protocol(Some(&run), &mut snapshot)
            .expect("buffer sized");
        let hash = cell.state_hash();
        let saved_run = run;
        for _ in 0..STEPS {
            run.step(&mut cell).expect("the reference steps");
        }
        Reference {
            snapshot,
            run: saved_run,
            hash,
            hash_after_steps: cell.state_hash(),
        }
    })
}

/// Recompute the checksum word of a snapshot after edits (the format of
/// `shearcell_kernel::snapshot`'s docs: words 0–10 and the payload).
fn reseal(data: &mut [u8]) {
    if data.len() < HEADER_BYTES {
        return;
    }
    let mut h = Hasher::new();
    for k in 0..HEADER_BYTES / 8 - 1 {
        let mut w = [0u8; 8];
        w.copy_from_slice(&data[8 * k..8 * k + 8]);
        h.write_u64(u64::from_le_bytes(w));
    }
    h.write_bytes(&data[HEADER_BYTES..]);
    let at = HEADER_BYTES - 8;
    data[at..HEADER_BYTES].copy_from_slice(&h.finish().to_le_bytes());
}

/// The snapshot an input describes (see the module docs).
pub fn snapshot_of_input(input: &[u8]) -> Vec<u8> {
    let Some((&mode, rest)) = input.split_first() else {
        return Vec::new();
    };
    if mode & 1 == 0 {
        return rest.to_vec();
    }
    let mut data = reference().snapshot.clone();
    let len = data.len();
    for edit in rest.chunks_exact(3) {
        let at = u16::from_le_bytes([edit[0], edit[1]]) as usize % len;
        data[at] ^= edit[2];
    }
    if mode & 2 != 0 {
        reseal(&mut data);
    }
    data
}

/// The cells the checks reuse from input to input (creating and filling a cell per input
/// would cost more than the restore under test): `main` holds the reference state whenever
/// `at_reference` says so, `other` receives re-written snapshots.
struct Cells {
    main: ShearCell<Heap>,
    at_reference: bool,
    other: ShearCell<Heap>,
}

thread_local! {
    static CELLS: RefCell<Option<Cells>> = const { RefCell::new(None) };
}

/// Whether a refused input also checks that the untouched cell still steps exactly like the
/// reference: one input in 8, chosen by the input's bytes (so a failure reproduces). The
/// other refused inputs check the state hash only, which is what the steps would continue
/// from.
fn steps_after_refusal(input: &[u8]) -> bool {
    let mut h = Hasher::new();
    h.write_bytes(input);
    h.finish().is_multiple_of(8)
}

/// Check the restore invariant on one input; panics (with the reason) when it is broken.
/// Returns whether the restore succeeded.
pub fn check_snapshot_restore(input: &[u8]) -> bool {
    let r = reference();
    let data = snapshot_of_input(input);
    CELLS.with_borrow_mut(|cells| {
        let cells = cells.get_or_insert_with(|| Cells {
            main: empty_cell(),
            at_reference: false,
            other: empty_cell(),
        });
        if !cells.at_reference {
            cells
                .main
                .restore_snapshot(&r.snapshot)
                .expect("the reference snapshot restores");
        }
        // Until proven otherwise (a panic below leaves it so, too).
        cells.at_reference = false;
        check_restore_into(&mut cells.main, &mut cells.other, &data, input)
            .inspect(|&at_reference| cells.at_reference = at_reference)
            .is_none()
    })
}

/// The invariant on `cell` (at the reference state) restoring `data`: `Some(unchanged)` for a
/// refused restore (`unchanged`: the cell is still at the reference state), `None` for a
/// restore that succeeded.
fn check_restore_into(
    cell: &mut ShearCell<Heap>,
    other: &mut ShearCell<Heap>,
    data: &[u8],
    input: &[u8],
) -> Option<bool> {
    let r = reference();
    match cell.restore_snapshot(data) {
        Err(e) => {
            assert!(
                matches!(e, Error::BadSnapshot(_) | Error::CapacityExceeded(_)),
                "a refused snapshot must be named as such, got {e:?}"
            );
            assert!(!e.to_string().is_empty());
            assert_eq!(
                cell.state_hash(),
                r.hash,
                "a refused restore changed the cell"
            );
            if !steps_after_refusal(input) {
                return Some(true);
            }
            // Still steppable, exactly as before.
            let mut run = r.run;
            for _ in 0..STEPS {
                run.step(cell).expect("the untouched cell steps");
            }
            assert_eq!(cell.state_hash(), r.hash_after_steps);
            Some(false)
        }
        Ok(run) => {
            if data == r.snapshot {
                let mut run = run.expect("the reference holds its protocol");
                assert_eq!(cell.state_hash(), r.hash);
                for _ in 0..STEPS {
                    run.step(cell).expect("the restored cell steps");
                }
                assert_eq!(
                    cell.state_hash(),
                    r.hash_after_steps,
                    "a restore must continue exactly"
                );
            } else {
                // Edited but consistent: it must step (or refuse to) without a panic, and
                // snapshot and restore again to the same state.
                let mut run = run;
                for _ in 0..STEPS {
                    let stepped = match run.as_mut() {
                        Some(p) => p.step(cell),
                        None => cell.step(),
                    };
                    if stepped.is_err() {
                        break;
                    }
                }
                let mut again = vec![0u8; cell.snapshot_size_with_protocol(run.as_ref())];
                cell.write_snapshot_with_protocol(run.as_ref(), &mut again)
                    .expect("sized");
                let hash = cell.state_hash();
                other
                    .restore_snapshot(&again)
                    .expect("a written snapshot restores");
                assert_eq!(other.state_hash(), hash);
            }
            None
        }
    }
}

/// A snapshot input that applies `edits` to the reference (`reseal`: recompute the checksum).
pub fn edit_input(edits: &[(u16, u8)], reseal: bool) -> Vec<u8> {
    let mut input = vec![if reseal { 3 } else { 1 }];
    for &(at, x) in edits {
        input.extend_from_slice(&at.to_le_bytes());
        input.push(x);
    }
    input
}

/// Length of the reference snapshot, bytes.
pub fn reference_len() -> usize {
    reference().snapshot.len()
}
