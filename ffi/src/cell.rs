//! Cell handles: the handle and what it owns, creation (empty or one of the paper's
//! samples), destruction, the last error, and adding spheres. Polyhedra are in `shape.rs`.
//!
//! Rules of the family (besides those of every call, `guard.rs`): `shearcell_cell_create*`
//! take an optional `ShearcellMessage *` (no handle exists yet to keep a message) and write
//! `*out_cell` only on success; the caller owns the handle and passes it to
//! `shearcell_cell_destroy` exactly once, when no other thread can still call it.

use crate::defs::ShearcellSphereDef;
use crate::defs::{ShearcellCapacity, ShearcellCellDef, ShearcellProtocol, ShearcellSampleDef};
use crate::guard::{
    Guarded, Handle, check_ptr, destroy, last_error, read, read_finite, with_handle, with_message,
    write,
};
use crate::status::{Failure, FfiResult, ShearcellStatus};
use crate::types::{ShearcellMessage, ShearcellVec3};
use core::ffi::c_char;
use shearcell_kernel::{Buffers, Capacity, CellDef, Heap, ProtocolRun, ShearCell};
use shearcell_pool::{SpinPool, memory};

/// An opaque shear-cell handle, used by one thread at a time (a concurrent call gets BUSY).
///
/// Create it with `shearcell_cell_create` or `shearcell_cell_create_scenario`, destroy it
/// with `shearcell_cell_destroy`. Different handles are independent and may be used
/// concurrently.
pub struct ShearcellCell(Guarded<Inner>);

impl Handle for ShearcellCell {
    type State = Inner;
    fn guarded(&self) -> &Guarded<Inner> {
        &self.0
    }
}

/// Everything a cell handle owns.
pub(crate) struct Inner {
    /// The kernel cell.
    pub cell: ShearCell<Heap>,
    /// The paper's protocol, when one drives this cell.
    pub protocol: Option<ProtocolRun>,
    /// Reused buffer for the rollback snapshot of `shearcell_cell_apply_strain_increment`.
    pub scratch: Vec<u8>,
    /// The handle's thread pool (`shearcell_cell_set_threads`), used by every stepping call
    /// that is not given a host callback; `None`: serial.
    pub pool: Option<SpinPool>,
    /// Per-item flags of a host callback's phase (`shearcell_cell_step_parallel`).
    pub task_flags: std::sync::Mutex<Vec<core::sync::atomic::AtomicBool>>,
}

fn _assert_send() {
    fn send<T: Send>() {}
    send::<Inner>();
}

impl ShearcellCell {
    /// A new handle owning `cell`.
    pub(crate) fn boxed(cell: ShearCell<Heap>, protocol: Option<ProtocolRun>) -> *mut Self {
        let inner = Inner {
            cell,
            protocol,
            scratch: Vec::new(),
            pool: None,
            task_flags: std::sync::Mutex::new(Vec::new()),
        };
        Box::into_raw(Box::new(ShearcellCell(Guarded::new(inner))))
    }
}

/// Run `f` on a cell handle's state: the guard of every call on a cell (see
/// [`with_handle`]).
pub(crate) fn with_cell<F>(cell: *const ShearcellCell, func: &'static str, f: F) -> ShearcellStatus
where
    F: FnOnce(&mut Inner) -> FfiResult,
{
    with_handle(cell, func, f)
}

// ----- creation ----------------------------------------------------------------------------

/// Bytes the kernel's buffers take for `c` (every slab and the parallel step's slots).
fn buffer_bytes(c: &Capacity) -> Option<usize> {
    Buffers::<Heap>::bytes_needed(c)
}

/// A kernel cell of capacity `c`; `OUT_OF_MEMORY` (rather than an abort or the operating
/// system's out-of-memory killer) when the memory is not there: the need is compared with
/// what the machine has available (`shearcell_pool::memory`, Linux), then the whole amount
/// is reserved once, and released, before the kernel allocates.
fn new_cell(def: &CellDef, c: &Capacity) -> FfiResult<ShearCell<Heap>> {
    let oom = |text: String| Failure::new(ShearcellStatus::OutOfMemory, text);
    let bytes = buffer_bytes(c);
    let what = format!("a cell of capacity {} particles", c.particles);
    memory::check_fits(bytes, &what).map_err(oom)?;
    let bytes = bytes.unwrap_or(usize::MAX);
    let mut probe: Vec<u8> = Vec::new();
    probe
        .try_reserve_exact(bytes)
        .map_err(|_| oom(format!("cannot allocate {bytes} bytes for {what}")))?;
    drop(probe);
    Ok(ShearCell::new(def, Buffers::allocate(c))?)
}

/// Create an empty cell of fixed capacity into `*out_cell` (free it: shearcell_cell_destroy).
///
/// `def` is checked field by field (the first bad one is named in the message); `capacity`
/// fixes how many particles, neighbour pairs, wall contacts, bins and shapes the cell can
/// ever hold (each within its `SHEARCELL_MAX_*` limit, `particles` >= 1, `bins` >= 3).
/// Memory is allocated here, once: stepping never allocates. `message` is optional.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_create(
    def: *const ShearcellCellDef,
    capacity: *const ShearcellCapacity,
    out_cell: *mut *mut ShearcellCell,
    message: *mut ShearcellMessage,
) -> ShearcellStatus {
    with_message("shearcell_cell_create", message, || {
        // SAFETY: the caller's contract.
        let def = unsafe { read(def, "def") }?.to_kernel()?;
        // SAFETY: the caller's contract.
        let capacity = unsafe { read(capacity, "capacity") }?.to_kernel()?;
        check_ptr(out_cell, "out_cell")?;
        let cell = new_cell(&def, &capacity)?;
        // SAFETY: checked; writable by the caller's contract.
        unsafe { write(out_cell, ShearcellCell::boxed(cell, None)) };
        Ok(())
    })
}

/// Create one of the paper's samples with its protocol started (`protocol` optional: default).
///
/// A cell of side `sample->cell_length` whose top wall is at the height of the creation
/// column, filled with `sample->particles` non-contacting particles at seeded random
/// positions, sized by the kernel for the sample (`Capacity::for_sample`); every particle
/// and the bottom wall get the approach velocity and the preparation law is set, ready for
/// `shearcell_cell_protocol_step`. `protocol` and `message` are optional.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_create_scenario(
    sample: *const ShearcellSampleDef,
    protocol: *const ShearcellProtocol,
    out_cell: *mut *mut ShearcellCell,
    message: *mut ShearcellMessage,
) -> ShearcellStatus {
    with_message("shearcell_cell_create_scenario", message, || {
        // SAFETY: the caller's contract.
        let def = unsafe { read(sample, "sample") }?.to_kernel()?;
        let protocol = if protocol.is_null() {
            def.protocol()
        } else {
            // SAFETY: the caller's contract.
            unsafe { read(protocol, "protocol") }?.to_kernel()?
        };
        check_ptr(out_cell, "out_cell")?;
        let mut cell = new_cell(&def.cell_def(), &Capacity::for_sample(&def))?;
        def.populate(&mut cell)?;
        let run = ProtocolRun::start(protocol, &mut cell)?;
        // SAFETY: checked; writable by the caller's contract.
        unsafe { write(out_cell, ShearcellCell::boxed(cell, Some(run))) };
        Ok(())
    })
}

/// Destroy a cell and free everything it owns (a busy handle is refused with BUSY).
///
/// NULL is refused with `SHEARCELL_STATUS_NULL_POINTER`, harmlessly. After
/// `SHEARCELL_STATUS_OK` the handle is invalid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_destroy(cell: *mut ShearcellCell) -> ShearcellStatus {
    // SAFETY: the caller's contract.
    unsafe { destroy(cell) }
}

/// Copy the message of this handle's last failed call into `buffer` (`*written`: size with NUL).
///
/// E.g. `"shearcell_cell_set_time_step: time step 1e0 s exceeds the stable limit 3.2e-4 s"`,
/// or "" when no call has failed. Reading does not change it, and it stays readable on a
/// poisoned handle. A `length` below `*written` truncates the copy (NUL-terminated when
/// `length` > 0) and gives `SHEARCELL_STATUS_BUFFER_TOO_SMALL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_last_error(
    cell: *const ShearcellCell,
    buffer: *mut c_char,
    length: usize,
    written: *mut usize,
) -> ShearcellStatus {
    // SAFETY: the caller's contract.
    unsafe { last_error(cell, buffer, length, written) }
}

// ----- building ----------------------------------------------------------------------------

/// Add a sphere; `*index` receives its particle index (0-based, in order of addition).
///
/// Fails, with the cell unchanged, when the cell is full (`CAPACITY_EXCEEDED`) or a value is
/// not finite or out of range (radius and density > 0, centre inside the walls).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_add_sphere(
    cell: *mut ShearcellCell,
    def: *const ShearcellSphereDef,
    index: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_add_sphere", |c| {
        // SAFETY: the caller's contract.
        let def = unsafe { read(def, "def") }?;
        check_ptr(index, "index")?;
        let i = c.cell.add_sphere(&def.to_kernel())?;
        // SAFETY: checked.
        unsafe { write(index, i) };
        Ok(())
    })
}

/// Set the velocity (m/s) and angular velocity (rad/s, world frame) of particle `index`.
///
/// `NO_SUCH_OBJECT` when `index` >= the particle count.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_particle_velocity(
    cell: *mut ShearcellCell,
    index: usize,
    velocity: ShearcellVec3,
    angular_velocity: ShearcellVec3,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_particle_velocity", |c| {
        let v = velocity.to_kernel("velocity")?;
        let w = angular_velocity.to_kernel("angular_velocity")?;
        c.cell.set_velocity(index, v, w)?;
        Ok(())
    })
}

/// Move particle `index` to `position`, m, keeping its velocities (x wraps into [0, L_x)).
///
/// Its contacts start afresh (their histories are erased) and the neighbour lists are rebuilt
/// at the next step. `NO_SUCH_OBJECT` for an unknown index, `OUT_OF_RANGE` outside the walls.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_particle_position(
    cell: *mut ShearcellCell,
    index: usize,
    position: ShearcellVec3,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_particle_position", |c| {
        let p = position.to_kernel("position")?;
        c.cell.set_position(index, p)?;
        Ok(())
    })
}

/// Turn particle `index` to `orientation`, a quaternion `{x, y, z, w}` (body to world).
///
/// Normalised here (zero: `OUT_OF_RANGE`); a polyhedron's contacts start afresh as for
/// `shearcell_cell_set_particle_position`, a sphere's keep their histories.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_particle_orientation(
    cell: *mut ShearcellCell,
    index: usize,
    orientation: *const f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_particle_orientation", |c| {
        // SAFETY: the caller's contract: 4 readable doubles.
        let [x, y, z, w] = unsafe { read_finite::<4>(orientation, "orientation") }?;
        c.cell
            .set_orientation(index, shearcell_kernel::DQuat::from_xyzw(x, y, z, w))?;
        Ok(())
    })
}

/// Remove particle `index`; the particles after it move down one index, in order.
///
/// Its contacts go, the others keep their histories; the neighbour lists are rebuilt at the
/// next step, and an automatic time step follows the remaining particles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_remove_particle(
    cell: *mut ShearcellCell,
    index: usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_remove_particle", |c| {
        c.cell.remove_particle(index)?;
        Ok(())
    })
}
