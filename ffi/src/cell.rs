//! Cell handles: creation, building, driving (the paper's protocol or by hand), walls, law,
//! time step, measurements, particle data and the representative-volume controls.
//!
//! Every function returns a `ShearcellStatus`. Output arguments are written only on
//! success, except the size/count arguments of `SHEARCELL_STATUS_BUFFER_TOO_SMALL`, the
//! `steps_done` of the stepping calls and the truncated text of
//! `shearcell_cell_last_error`, as documented per function.

use crate::guard::{
    Inner, ShearcellCell, check_ptr, destroy, finite, finite_all, read, read_doubles, remember,
    slice, slice_mut, step_count, with_cell, with_cell_unpoisoned, with_message, write,
    write_last_error,
};
use crate::parallel::{HostPool, SHEARCELL_MAX_THREADS, ShearcellParallelFor};
use crate::pool::SpinPool;
use crate::status::{Failure, FfiResult, ShearcellStatus};
use crate::types::{
    ShearcellCapacity, ShearcellCellDef, ShearcellCellInfo, ShearcellContactLaw,
    ShearcellMeasurement, ShearcellMessage, ShearcellProtocol, ShearcellProtocolState,
    ShearcellRegion, ShearcellSampleDef, ShearcellSphereDef, ShearcellWallState, flag,
    mat3_row_major, row_major, vec3, wall_id,
};
use core::ffi::c_char;
use shearcell_kernel::ParallelFor;
use shearcell_kernel::{
    Buffers, Capacity, CellDef, DMat3, DVec3, Error, Heap, ProtocolRun, ShearCell, WallControl,
};

// ----- creation ----------------------------------------------------------------------------

/// Bytes the kernel's buffers take for `c` (every slab and the parallel step's slots).
fn buffer_bytes(c: &Capacity) -> Option<usize> {
    Buffers::<Heap>::bytes_needed(c)
}

/// A kernel cell of capacity `c`; `OUT_OF_MEMORY` (rather than an abort) when the memory is
/// clearly not there: the whole amount is reserved once, and released, before the kernel
/// allocates.
fn new_cell(def: &CellDef, c: &Capacity) -> FfiResult<ShearCell<Heap>> {
    let oom = |bytes: Option<usize>| {
        Failure::new(
            ShearcellStatus::OutOfMemory,
            match bytes {
                Some(b) => format!("cannot allocate {b} bytes for the requested capacity"),
                None => "the requested capacity overflows the address space".to_string(),
            },
        )
    };
    let bytes = buffer_bytes(c).filter(|b| *b <= isize::MAX as usize);
    let Some(bytes) = bytes else {
        return Err(oom(None));
    };
    let mut probe: Vec<u8> = Vec::new();
    probe
        .try_reserve_exact(bytes)
        .map_err(|_| oom(Some(bytes)))?;
    drop(probe);
    Ok(ShearCell::new(def, Buffers::allocate(c))?)
}

/// Create an empty cell.
///
/// `def` is checked field by field (the first bad one is named in the message); `capacity`
/// fixes how many particles, neighbour pairs, wall contacts and bins the cell can ever hold
/// (every count within its `SHEARCELL_MAX_*` limit, `particles` >= 1, `bins` >= 3). Memory
/// is allocated here, once: stepping never allocates. On success `*out_cell` receives the
/// new handle, which the caller owns and must pass to `shearcell_cell_destroy`.
///
/// On failure `*out_cell` is left unchanged and, when `message` is not NULL, it receives the
/// reason (it is cleared on success).
///
/// # Safety
/// `def` and `capacity` are NULL (refused) or point to readable structs; `out_cell` is NULL
/// (refused) or points to a writable `ShearcellCell *`; `message` is NULL or points to a
/// writable `ShearcellMessage`.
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

/// Create one of the paper's samples with its protocol, ready for
/// `shearcell_cell_protocol_step`: a cell of side `sample->cell_length` whose top wall is at
/// the height of the creation column, filled with `sample->particles` non-contacting
/// particles at seeded random positions, every particle and the bottom wall given the
/// approach velocity, and the preparation law set.
///
/// `protocol` may be NULL for the scenario's protocol (`shearcell_protocol_default`); tests
/// and examples pass a shortened one. The mixture scenarios fail with
/// `SHEARCELL_STATUS_INVALID_STATE` until the kernel has polyhedra.
///
/// On success `*out_cell` receives the new handle (owned by the caller); on failure it is
/// unchanged and `message` (if not NULL) receives the reason.
///
/// # Safety
/// `sample` is NULL (refused) or points to a readable `ShearcellSampleDef`; `protocol` is
/// NULL or points to a readable `ShearcellProtocol`; `out_cell` and `message` as for
/// `shearcell_cell_create`.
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
        let capacity = if def.scenario.is_mix() {
            Capacity::mixed(def.particles)
        } else {
            Capacity::spheres(def.particles)
        };
        let mut cell = new_cell(&def.cell_def(), &capacity)?;
        def.populate(&mut cell)?;
        let run = ProtocolRun::start(protocol, &mut cell)?;
        // SAFETY: checked; writable by the caller's contract.
        unsafe { write(out_cell, ShearcellCell::boxed(cell, Some(run))) };
        Ok(())
    })
}

/// Destroy a cell and free everything it owns. NULL is refused with
/// `SHEARCELL_STATUS_NULL_POINTER` (harmlessly); a handle in use by another thread is
/// refused with `SHEARCELL_STATUS_BUSY` and not destroyed. After `SHEARCELL_STATUS_OK` the
/// handle is invalid.
///
/// # Safety
/// `cell` is NULL or a live handle from `shearcell_cell_create*` that no other call will use
/// afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_destroy(cell: *mut ShearcellCell) -> ShearcellStatus {
    destroy(cell)
}

/// The message of the most recent failed call on this handle (e.g.
/// `"shearcell_cell_set_time_step: time step 1e0 s exceeds the stable limit 3.2e-4 s"`), or
/// the empty string if no call has failed. Reading it does not change it, and it stays
/// readable on a poisoned handle.
///
/// `buffer` receives the message NUL-terminated; `*written` receives the bytes of the whole
/// message including its NUL. When `length` is smaller than that, the message is truncated
/// to fit (NUL-terminated, if `length` > 0) and `SHEARCELL_STATUS_BUFFER_TOO_SMALL` is
/// returned with `*written` the size needed.
///
/// # Safety
/// `cell` is NULL or a live handle; `buffer` is NULL (refused) or points to `length`
/// writable bytes; `written` is NULL (refused) or points to a writable `size_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_last_error(
    cell: *const ShearcellCell,
    buffer: *mut c_char,
    length: usize,
    written: *mut usize,
) -> ShearcellStatus {
    with_cell_unpoisoned(cell, |c| {
        // SAFETY: the caller's contract.
        unsafe { write_last_error(&c.last_error, buffer, length, written) }
    })
}

// ----- building ----------------------------------------------------------------------------

/// Add a sphere. On success `*index` receives its particle index (0-based, in order of
/// addition). Fails, with the cell unchanged, when the cell is full
/// (`SHEARCELL_STATUS_CAPACITY_EXCEEDED`), a value is not finite or out of range (radius and
/// density > 0, centre inside the walls).
///
/// # Safety
/// `cell` is NULL or a live handle; `def` is NULL (refused) or points to a readable
/// `ShearcellSphereDef`; `index` is NULL (refused) or points to a writable `size_t`.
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

// Polyhedra (shape table, `shearcell_cell_add_polyhedron`): see `shape.rs`.

/// Set the velocity (m/s) and angular velocity (rad/s, world frame) of particle `index`.
/// `SHEARCELL_STATUS_NO_SUCH_OBJECT` when `index` >= the particle count.
///
/// # Safety
/// `cell` is NULL or a live handle; `velocity` and `angular_velocity` are NULL (refused) or
/// point to 3 readable doubles each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_particle_velocity(
    cell: *mut ShearcellCell,
    index: usize,
    velocity: *const f64,
    angular_velocity: *const f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_particle_velocity", |c| {
        // SAFETY: the caller's contract.
        let v = unsafe { read_doubles::<3>(velocity, "velocity") }?;
        // SAFETY: the caller's contract.
        let w = unsafe { read_doubles::<3>(angular_velocity, "angular_velocity") }?;
        finite_all(&v, "velocity")?;
        finite_all(&w, "angular_velocity")?;
        c.cell.set_velocity(index, vec3(v), vec3(w))?;
        Ok(())
    })
}

// ----- the paper's protocol ------------------------------------------------------------------

fn no_protocol() -> Failure {
    Failure::new(
        ShearcellStatus::InvalidState,
        "no protocol drives this cell (create it with shearcell_cell_create_scenario or call \
         shearcell_cell_protocol_start)",
    )
}

/// Refuse before anything changes when the time step is unset or above the stable limit
/// (the same test the kernel's step makes first), so that a protocol update does not move
/// walls for a step that will not be taken.
fn check_step_possible(cell: &ShearCell<Heap>) -> FfiResult {
    let dt = cell.time_step();
    let limit = cell.stable_time_step();
    if dt.is_nan() || dt <= 0.0 {
        return Err(Error::OutOfRange("time step (not set: add particles or set it)").into());
    }
    if dt > limit {
        return Err(Error::UnstableTimeStep {
            requested: dt,
            limit,
        }
        .into());
    }
    Ok(())
}

/// Start the paper's protocol on a cell that holds a sample at rest: every particle and the
/// bottom wall get the approach velocity and the preparation law is set. Replaces a protocol
/// already running. Fails (cell unchanged) on an invalid protocol or an empty cell.
///
/// # Safety
/// `cell` is NULL or a live handle; `protocol` is NULL (refused) or points to a readable
/// `ShearcellProtocol`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_protocol_start(
    cell: *mut ShearcellCell,
    protocol: *const ShearcellProtocol,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_protocol_start", |c| {
        // SAFETY: the caller's contract.
        let p = unsafe { read(protocol, "protocol") }?.to_kernel()?;
        let run = ProtocolRun::start(p, &mut c.cell)?;
        c.protocol = Some(run);
        c.remember_run();
        Ok(())
    })
}

/// Advance `count` steps under the protocol (1 ..= SHEARCELL_MAX_STEPS_PER_CALL): before
/// each step the protocol sets the wall load, friction and shear velocities for the current
/// time. `*steps_done` (if not NULL) receives the steps completed, also on failure.
///
/// Refused before anything changes when no protocol drives the cell
/// (`SHEARCELL_STATUS_INVALID_STATE`), a velocity gradient is imposed (release it first), the
/// count is out of range or the time step is unstable. A failure detected during a step
/// (`SHEARCELL_STATUS_NUMERICAL_INSTABILITY`, `SHEARCELL_STATUS_CAPACITY_EXCEEDED` for a
/// full neighbour list) leaves the cell in the state reached at detection: take a snapshot
/// first if you need to roll back.
///
/// # Safety
/// `cell` is NULL or a live handle; `steps_done` is NULL or points to a writable `size_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_protocol_step(
    cell: *mut ShearcellCell,
    count: usize,
    steps_done: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_protocol_step", |c| {
        drive(c, count, steps_done, true, None)
    })
}

/// Which threads a run of steps uses.
enum Threads<'a> {
    /// The handle's own: its pool if `shearcell_cell_set_threads` made one, else serial.
    Handle,
    /// A host callback.
    Host(HostPool<'a>),
}

/// Check a host's `ShearcellParallelFor` (NULL struct, NULL `run`, `threads` out of range).
///
/// # Safety
/// `pool` is NULL or points to a readable `ShearcellParallelFor`.
unsafe fn host_pool<'a>(
    pool: *const ShearcellParallelFor,
    flags: &'a std::sync::Mutex<Vec<std::sync::atomic::AtomicBool>>,
) -> FfiResult<HostPool<'a>> {
    // SAFETY: the caller's contract.
    let p = unsafe { read(pool, "pool") }?;
    if p.threads == 0 || p.threads > SHEARCELL_MAX_THREADS {
        return Err(Failure::new(
            ShearcellStatus::OutOfRange,
            format!(
                "pool->threads = {} is outside 1 ..= {SHEARCELL_MAX_THREADS}",
                p.threads
            ),
        ));
    }
    HostPool::new(&p, flags)
        .ok_or_else(|| Failure::new(ShearcellStatus::NullPointer, "pool->run is NULL"))
}

/// One step of the cell on `threads` (`None`: serially).
fn step_once(cell: &mut ShearCell<Heap>, threads: Option<&dyn ParallelFor>) -> Result<(), Error> {
    match threads {
        Some(p) => cell.step_parallel(p),
        None => cell.step(),
    }
}

/// The body of the stepping calls: `count` steps, under the protocol when `protocol`, on the
/// handle's threads or the host's.
fn drive(
    c: &mut Inner,
    count: usize,
    steps_done: *mut usize,
    protocol: bool,
    host: Option<*const ShearcellParallelFor>,
) -> FfiResult {
    if !steps_done.is_null() {
        check_ptr(steps_done, "steps_done")?;
    }
    let count = step_count(count, "count")?;
    let threads = match host {
        // SAFETY: the caller's contract (documented on the exported functions).
        Some(p) => Threads::Host(unsafe { host_pool(p, &c.task_flags) }?),
        None => Threads::Handle,
    };
    if protocol {
        if c.protocol.is_none() {
            return Err(no_protocol());
        }
        if c.cell.imposed_velocity_gradient().is_some() {
            return Err(Failure::new(
                ShearcellStatus::InvalidState,
                "a velocity gradient is imposed: release it before stepping the protocol",
            ));
        }
        check_step_possible(&c.cell)?;
    }
    let pool: Option<&dyn ParallelFor> = match &threads {
        Threads::Host(h) => Some(h),
        Threads::Handle => c.pool.as_ref().map(|p| p as &dyn ParallelFor),
    };
    let mut done = 0;
    let mut result = Ok(());
    while done < count {
        let r = if protocol {
            let Some(run) = c.protocol.as_mut() else {
                break;
            };
            let r = run
                .update(&mut c.cell)
                .and_then(|()| step_once(&mut c.cell, pool));
            if let Some(run) = c.protocol {
                remember(&mut c.seen_runs, run);
            }
            r
        } else {
            step_once(&mut c.cell, pool)
        };
        if let Err(e) = r {
            result = Err(Failure::from(e));
            break;
        }
        done += 1;
    }
    if !steps_done.is_null() {
        // SAFETY: checked.
        unsafe { write(steps_done, done) };
    }
    result.map_err(|f| {
        Failure::new(
            f.status,
            format!("{} (after {done} of {count} steps)", f.message),
        )
    })
}

/// The protocol's state: stage, K0, wall mass, applied stress and the protocol itself.
/// `out->active` is 0 (and the rest zero/NaN) when no protocol drives the cell; this is not
/// an error.
///
/// # Safety
/// `cell` is NULL or a live handle; `out` is NULL (refused) or points to a writable
/// `ShearcellProtocolState`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_protocol_state(
    cell: *const ShearcellCell,
    out: *mut ShearcellProtocolState,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_protocol_state", |c| {
        check_ptr(out, "out")?;
        let s = match &c.protocol {
            Some(run) => ShearcellProtocolState::from_run(run, c.cell.time()),
            None => ShearcellProtocolState::inactive(),
        };
        // SAFETY: checked.
        unsafe { write(out, s) };
        Ok(())
    })
}

/// Record K0 = sigma_xx / sigma_zz (dimensionless) at shear start; the first recorded value
/// is kept, later calls succeed without changing it. `k0` must be finite.
///
/// # Safety
/// `cell` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_protocol_record_k0(
    cell: *mut ShearcellCell,
    k0: f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_protocol_record_k0", |c| {
        finite(k0, "k0")?;
        let run = c.protocol.as_mut().ok_or_else(no_protocol)?;
        run.record_k0(k0);
        c.remember_run();
        Ok(())
    })
}

// ----- driving by hand ---------------------------------------------------------------------

/// Advance `count` time steps (1 ..= SHEARCELL_MAX_STEPS_PER_CALL) with the current walls,
/// law and time step. `*steps_done` (if not NULL) receives the steps completed, also on
/// failure.
///
/// Refused before anything changes when the count is out of range, the time step is unset
/// or above the stable limit (`SHEARCELL_STATUS_UNSTABLE_TIME_STEP`, e.g. after adding a
/// lighter particle). A failure detected during a step (non-finite state, a full neighbour
/// list) leaves the state reached at detection.
///
/// # Safety
/// `cell` is NULL or a live handle; `steps_done` is NULL or points to a writable `size_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_step(
    cell: *mut ShearcellCell,
    count: usize,
    steps_done: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_step", |c| {
        drive(c, count, steps_done, false, None)
    })
}

/// `shearcell_cell_step` on the host's threads: `pool->run` is called several times per
/// step to run the step's work items (see `ShearcellParallelFor` for the contract). The
/// result is bit-identical to `shearcell_cell_step` whatever the threads and the order the
/// host runs the items in. `*steps_done` as for `shearcell_cell_step`.
///
/// Refused before anything changes: a NULL `pool` or `pool->run` (`NULL_POINTER`),
/// `pool->threads` 0 or above SHEARCELL_MAX_THREADS (`OUT_OF_RANGE`), and everything
/// `shearcell_cell_step` refuses. A host that breaks the contract (an item not run, run
/// twice or an index >= count) leaves a step half done: the call returns
/// `SHEARCELL_STATUS_PANIC` and the handle is poisoned.
///
/// # Safety
/// `cell` is NULL or a live handle; `pool` is NULL (refused) or points to a readable
/// `ShearcellParallelFor` whose `run` keeps the contract; `steps_done` is NULL or points to
/// a writable `size_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_step_parallel(
    cell: *mut ShearcellCell,
    count: usize,
    pool: *const ShearcellParallelFor,
    steps_done: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_step_parallel", |c| {
        drive(c, count, steps_done, false, Some(pool))
    })
}

/// `shearcell_cell_protocol_step` on the host's threads (as `shearcell_cell_step_parallel`).
///
/// # Safety
/// As for `shearcell_cell_step_parallel`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_protocol_step_parallel(
    cell: *mut ShearcellCell,
    count: usize,
    pool: *const ShearcellParallelFor,
    steps_done: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_protocol_step_parallel", |c| {
        drive(c, count, steps_done, true, Some(pool))
    })
}

/// Give the handle a pool of `threads` threads in all (the calling thread and
/// `threads - 1` std threads it owns), used from now on by `shearcell_cell_step`,
/// `shearcell_cell_protocol_step` and `shearcell_cell_apply_strain_increment`. 0 picks the
/// available parallelism of the machine; 1 removes the pool (serial stepping). Results are
/// bit-identical to serial stepping whatever the count. Between the phases of a step the
/// threads spin (yielding their core after 20 µs); after 200 µs without work they sleep, so
/// they sleep between calls. They are stopped by the next `shearcell_cell_set_threads` or
/// `shearcell_cell_destroy`.
///
/// `threads` above SHEARCELL_MAX_THREADS is `OUT_OF_RANGE`; a thread that cannot be started
/// is `OUT_OF_MEMORY`. On failure the previous pool stays.
///
/// # Safety
/// `cell` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_threads(
    cell: *mut ShearcellCell,
    threads: usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_threads", |c| {
        if threads > SHEARCELL_MAX_THREADS {
            return Err(Failure::new(
                ShearcellStatus::OutOfRange,
                format!(
                    "threads = {threads} is above SHEARCELL_MAX_THREADS ({SHEARCELL_MAX_THREADS})"
                ),
            ));
        }
        let n = if threads == 0 {
            std::thread::available_parallelism()
                .map_or(1, |n| n.get())
                .min(SHEARCELL_MAX_THREADS)
        } else {
            threads
        };
        let pool = if n > 1 {
            Some(SpinPool::new(n).map_err(|e| Failure::new(ShearcellStatus::OutOfMemory, e))?)
        } else {
            None
        };
        c.pool = pool;
        Ok(())
    })
}

/// The number of threads the handle steps with (1 without a pool).
///
/// # Safety
/// `cell` is NULL or a live handle; `out` is NULL (refused) or points to a writable `size_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_threads(
    cell: *const ShearcellCell,
    out: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_threads", |c| {
        check_ptr(out, "out")?;
        let n = c.pool.as_ref().map_or(1, ParallelFor::threads);
        // SAFETY: checked.
        unsafe { write(out, n) };
        Ok(())
    })
}

/// Set a wall's velocity (3 doubles, m/s). For a load-controlled wall only the tangential
/// part is used (its normal velocity is integrated). `wall` is a `ShearcellWall` value.
///
/// # Safety
/// `cell` is NULL or a live handle; `velocity` is NULL (refused) or points to 3 readable
/// doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_wall_velocity(
    cell: *mut ShearcellCell,
    wall: u32,
    velocity: *const f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_wall_velocity", |c| {
        let id = wall_id(wall)?;
        // SAFETY: the caller's contract.
        let v = unsafe { read_doubles::<3>(velocity, "velocity") }?;
        finite_all(&v, "velocity")?;
        c.cell.set_wall_velocity(id, vec3(v))?;
        Ok(())
    })
}

/// Make a wall load-controlled: free along its normal with mass `mass` (kg, > 0) under the
/// external force `load` (N, finite; positive pushes the wall into the particles). Its
/// tangential velocity stays prescribed.
///
/// # Safety
/// `cell` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_wall_load(
    cell: *mut ShearcellCell,
    wall: u32,
    mass: f64,
    load: f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_wall_load", |c| {
        let id = wall_id(wall)?;
        finite(mass, "mass")?;
        finite(load, "load")?;
        c.cell
            .set_wall_control(id, WallControl::Load { mass, load })?;
        Ok(())
    })
}

/// Make a wall kinematic: it moves with its prescribed velocity.
///
/// # Safety
/// `cell` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_wall_kinematic(
    cell: *mut ShearcellCell,
    wall: u32,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_wall_kinematic", |c| {
        let id = wall_id(wall)?;
        c.cell.set_wall_control(id, WallControl::Kinematic)?;
        Ok(())
    })
}

/// Enable (1) or disable (0) a wall. Only the front and back walls may be disabled.
///
/// # Safety
/// `cell` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_wall_enabled(
    cell: *mut ShearcellCell,
    wall: u32,
    enabled: u32,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_wall_enabled", |c| {
        let id = wall_id(wall)?;
        let on = flag(enabled, "enabled")?;
        c.cell.set_wall_enabled(id, on)?;
        Ok(())
    })
}

/// State of a wall: normal, position, velocity, force of the particles during the last step
/// (N), tangential displacement, control.
///
/// # Safety
/// `cell` is NULL or a live handle; `out` is NULL (refused) or points to a writable
/// `ShearcellWallState`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_wall_state(
    cell: *const ShearcellCell,
    wall: u32,
    out: *mut ShearcellWallState,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_wall_state", |c| {
        let id = wall_id(wall)?;
        check_ptr(out, "out")?;
        let s = ShearcellWallState::from_kernel(id, c.cell.wall(id));
        // SAFETY: checked.
        unsafe { write(out, s) };
        Ok(())
    })
}

/// The current contact law.
///
/// # Safety
/// `cell` is NULL or a live handle; `out` is NULL (refused) or points to a writable
/// `ShearcellContactLaw`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_law(
    cell: *const ShearcellCell,
    out: *mut ShearcellContactLaw,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_law", |c| {
        check_ptr(out, "out")?;
        let law = ShearcellContactLaw::from_kernel(c.cell.law());
        // SAFETY: checked.
        unsafe { write(out, law) };
        Ok(())
    })
}

/// Replace the contact law (checked field by field). The history of a mechanism switched on
/// or off (friction, wall friction, rolling resistance) is erased, so it starts from rest.
/// With an automatic time step (0 in the definition) the step is re-derived.
///
/// # Safety
/// `cell` is NULL or a live handle; `law` is NULL (refused) or points to a readable
/// `ShearcellContactLaw`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_law(
    cell: *mut ShearcellCell,
    law: *const ShearcellContactLaw,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_law", |c| {
        // SAFETY: the caller's contract.
        let law = unsafe { read(law, "law") }?.to_kernel()?;
        c.cell.set_law(law)?;
        Ok(())
    })
}

/// Set the Coulomb friction coefficients (dimensionless, >= 0) between particles, with the
/// top and bottom walls, and with the front and back walls; the rest of the law is kept.
/// 0 switches a kind of friction off (its history is erased).
///
/// # Safety
/// `cell` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_friction(
    cell: *mut ShearcellCell,
    particle: f64,
    wall: f64,
    side_wall: f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_friction", |c| {
        finite(particle, "particle")?;
        finite(wall, "wall")?;
        finite(side_wall, "side_wall")?;
        let law = shearcell_kernel::ContactLaw {
            friction: particle,
            wall_friction: wall,
            side_wall_friction: side_wall,
            ..*c.cell.law()
        };
        c.cell.set_law(law)?;
        Ok(())
    })
}

/// The current time step, s (0 while unset).
///
/// # Safety
/// `cell` is NULL or a live handle; `out` is NULL (refused) or points to a writable double.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_time_step(
    cell: *const ShearcellCell,
    out: *mut f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_time_step", |c| {
        check_ptr(out, "out")?;
        // SAFETY: checked.
        unsafe { write(out, c.cell.time_step()) };
        Ok(())
    })
}

/// The largest accepted time step, s: 0.2 of the shortest undamped contact duration
/// `pi sqrt(m_min / (2 k_n))`; +Inf for an empty cell.
///
/// # Safety
/// `cell` is NULL or a live handle; `out` is NULL (refused) or points to a writable double.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_stable_time_step(
    cell: *const ShearcellCell,
    out: *mut f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_stable_time_step", |c| {
        check_ptr(out, "out")?;
        // SAFETY: checked.
        unsafe { write(out, c.cell.stable_time_step()) };
        Ok(())
    })
}

/// Set the time step, s (finite, > 0, at most the stable limit: else
/// `SHEARCELL_STATUS_UNSTABLE_TIME_STEP` with the limit in the message). Turns off the
/// automatic time step.
///
/// # Safety
/// `cell` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_time_step(
    cell: *mut ShearcellCell,
    time_step: f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_time_step", |c| {
        c.cell.set_time_step(time_step)?;
        Ok(())
    })
}

/// Set the body force per unit mass (3 doubles, m/s^2).
///
/// # Safety
/// `cell` is NULL or a live handle; `gravity` is NULL (refused) or points to 3 readable
/// doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_gravity(
    cell: *mut ShearcellCell,
    gravity: *const f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_gravity", |c| {
        // SAFETY: the caller's contract.
        let g = unsafe { read_doubles::<3>(gravity, "gravity") }?;
        finite_all(&g, "gravity")?;
        c.cell.set_gravity(vec3(g))?;
        Ok(())
    })
}

/// A summary of the cell: counts, capacity, time, time steps, geometry, last-step
/// diagnostics, kinetic energy.
///
/// # Safety
/// `cell` is NULL or a live handle; `out` is NULL (refused) or points to a writable
/// `ShearcellCellInfo`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_info(
    cell: *const ShearcellCell,
    out: *mut ShearcellCellInfo,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_info", |c| {
        check_ptr(out, "out")?;
        let k = &c.cell;
        let d = k.diagnostics();
        let info = ShearcellCellInfo {
            particles: k.len(),
            capacity: ShearcellCapacity::from_kernel(&k.capacity()),
            time: k.time(),
            steps: k.steps(),
            time_step: k.time_step(),
            stable_time_step: k.stable_time_step(),
            contact_time: k.contact_time(),
            length_x: k.length_x(),
            length_y: k.length_y(),
            bottom_z: k.bottom_z(),
            top_z: k.top_z(),
            gap: k.gap(),
            skin: k.skin(),
            gravity: k.gravity().to_array(),
            neighbour_builds: k.neighbour_builds(),
            pair_contacts: d.pair_contacts,
            wall_contacts: d.wall_contacts,
            max_overlap_ratio: d.max_overlap_ratio,
            rebuilt: d.rebuilt as u32,
            kinetic_energy: k.kinetic_energy(),
            velocity_gradient_imposed: k.imposed_velocity_gradient().is_some() as u32,
            protocol_active: c.protocol.is_some() as u32,
        };
        // SAFETY: checked.
        unsafe { write(out, info) };
        Ok(())
    })
}

// ----- measurements ------------------------------------------------------------------------

/// The paper's measurement region: a sphere at the centre of the cell whose diameter is
/// `fraction` (0.8 in the paper; finite, > 0) of the smallest cell dimension.
///
/// # Safety
/// `cell` is NULL or a live handle; `out` is NULL (refused) or points to a writable
/// `ShearcellRegion`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_central_region(
    cell: *const ShearcellCell,
    fraction: f64,
    out: *mut ShearcellRegion,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_central_region", |c| {
        check_ptr(out, "out")?;
        let r = c.cell.central_region(fraction)?;
        // SAFETY: checked.
        unsafe { write(out, ShearcellRegion::from_kernel(&r)) };
        Ok(())
    })
}

/// Measure over `region` (stress of eq. 2 over the region's volume, strain rate of eq. 3,
/// solid fractions, principal directions, inertial number, wall stresses, contacts,
/// overlaps, kinetic energy). The state is not changed.
///
/// # Safety
/// `cell` is NULL or a live handle; `region` is NULL (refused) or points to a readable
/// `ShearcellRegion`; `out` is NULL (refused) or points to a writable `ShearcellMeasurement`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_measure(
    cell: *const ShearcellCell,
    region: *const ShearcellRegion,
    out: *mut ShearcellMeasurement,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_measure", |c| {
        // SAFETY: the caller's contract.
        let region = unsafe { read(region, "region") }?;
        finite_all(&region.center, "region.center")?;
        finite(region.radius, "region.radius")?;
        check_ptr(out, "out")?;
        let m = c.cell.measure(&region.to_kernel())?;
        // SAFETY: checked.
        unsafe { write(out, ShearcellMeasurement::from_kernel(&m)) };
        Ok(())
    })
}

/// Measure over the central region of diameter `fraction` x the smallest cell dimension
/// (`shearcell_cell_central_region` then `shearcell_cell_measure`).
///
/// # Safety
/// `cell` is NULL or a live handle; `out` is NULL (refused) or points to a writable
/// `ShearcellMeasurement`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_measure_central(
    cell: *const ShearcellCell,
    fraction: f64,
    out: *mut ShearcellMeasurement,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_measure_central", |c| {
        check_ptr(out, "out")?;
        let region = c.cell.central_region(fraction)?;
        let m = c.cell.measure(&region)?;
        // SAFETY: checked.
        unsafe { write(out, ShearcellMeasurement::from_kernel(&m)) };
        Ok(())
    })
}

/// Measure the whole sample: every particle, over the cell volume `L_x L_y gap`. This is the
/// stress a representative volume returns to a continuum host.
///
/// # Safety
/// `cell` is NULL or a live handle; `out` is NULL (refused) or points to a writable
/// `ShearcellMeasurement`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_measure_cell(
    cell: *const ShearcellCell,
    out: *mut ShearcellMeasurement,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_measure_cell", |c| {
        check_ptr(out, "out")?;
        let m = c.cell.measure_cell()?;
        // SAFETY: checked.
        unsafe { write(out, ShearcellMeasurement::from_kernel(&m)) };
        Ok(())
    })
}

/// Strain rate of `region` from displacements over an interval (1/s, compression positive,
/// row-major into `out`, 9 doubles): the least-squares fit of eq. 3 to the mean velocities
/// `(x_now - x_before) / interval` (minimum image in x). `before` holds `count` x 3 doubles,
/// every particle's position `interval` seconds (finite, > 0) earlier, e.g. from
/// `shearcell_cell_positions`; `count` must equal the particle count
/// (`SHEARCELL_STATUS_WRONG_BUFFER_SIZE` otherwise). `*valid` receives 1, or 0 with `out`
/// set to NaN when the fit is ill-conditioned.
///
/// # Safety
/// `cell` is NULL or a live handle; `region` is NULL (refused) or readable; `before` is NULL
/// (refused) or points to `3 * count` readable doubles; `out` is NULL (refused) or points to
/// 9 writable doubles; `valid` is NULL (refused) or points to a writable `uint32_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_strain_rate_from_displacements(
    cell: *const ShearcellCell,
    region: *const ShearcellRegion,
    before: *const f64,
    count: usize,
    interval: f64,
    out: *mut f64,
    valid: *mut u32,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_strain_rate_from_displacements", |c| {
        // SAFETY: the caller's contract.
        let region = unsafe { read(region, "region") }?;
        finite_all(&region.center, "region.center")?;
        finite(region.radius, "region.radius")?;
        finite(interval, "interval")?;
        check_ptr(out, "out")?;
        check_ptr(valid, "valid")?;
        let n = c.cell.len();
        if count != n {
            return Err(Failure::new(
                ShearcellStatus::WrongBufferSize,
                format!("count = {count} but the cell has {n} particles"),
            ));
        }
        let len = count
            .checked_mul(3)
            .ok_or_else(|| Failure::new(ShearcellStatus::OutOfRange, "count is too large"))?;
        // SAFETY: the caller's contract.
        let xs = unsafe { slice(before, len, "before") }?;
        finite_all(xs, "before")?;
        let positions: Vec<DVec3> = xs
            .chunks_exact(3)
            .map(|p| DVec3::new(p[0], p[1], p[2]))
            .collect();
        let rate =
            c.cell
                .strain_rate_from_displacements(&region.to_kernel(), &positions, interval)?;
        let (values, ok) = match rate {
            Some(e) => (row_major(&e), 1),
            None => ([f64::NAN; 9], 0),
        };
        // SAFETY: checked; 9 writable doubles by the caller's contract.
        unsafe {
            core::ptr::copy_nonoverlapping(values.as_ptr(), out, 9);
            write(valid, ok);
        }
        Ok(())
    })
}

// ----- particle data -----------------------------------------------------------------------

/// The number of particles in the cell.
///
/// # Safety
/// `cell` is NULL or a live handle; `out` is NULL (refused) or points to a writable `size_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_particle_count(
    cell: *const ShearcellCell,
    out: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_particle_count", |c| {
        check_ptr(out, "out")?;
        // SAFETY: checked.
        unsafe { write(out, c.cell.len()) };
        Ok(())
    })
}

/// Copy `W` values per particle into the caller's buffer of `*count` particles.
fn copy_out<T: Copy, const W: usize>(
    c: &Inner,
    out: *mut T,
    count: *mut usize,
    value: impl Fn(&ShearCell<Heap>, usize) -> FfiResult<[T; W]>,
) -> FfiResult {
    check_ptr(count, "count")?;
    check_ptr(out, "out")?;
    // SAFETY: checked.
    let given = unsafe { count.read() };
    let n = c.cell.len();
    if given < n {
        // SAFETY: checked.
        unsafe { write(count, n) };
        return Err(Failure::new(
            ShearcellStatus::BufferTooSmall,
            format!("the buffer holds {given} particles, the cell has {n} (now in *count)"),
        ));
    }
    let len = n * W;
    // SAFETY: the caller's contract: `given >= n` particles of `W` values.
    let buf = unsafe { slice_mut(out, len, "out") }?;
    for (i, chunk) in buf.chunks_exact_mut(W).enumerate() {
        chunk.copy_from_slice(&value(&c.cell, i)?);
    }
    // SAFETY: checked.
    unsafe { write(count, n) };
    Ok(())
}

/// Particle centres (m), x wrapped into [0, L_x): 3 doubles per particle `{x, y, z}`.
///
/// `*count` is, on entry, the number of particles `out` has room for (`3 * *count`
/// doubles) and, on return, the number of particles in the cell. When the buffer is too
/// small nothing is written to it, `*count` receives the particle count and the status is
/// `SHEARCELL_STATUS_BUFFER_TOO_SMALL`.
///
/// # Safety
/// `cell` is NULL or a live handle; `count` is NULL (refused) or points to a readable and
/// writable `size_t`; `out` is NULL (refused) or points to `3 * *count` writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_positions(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_positions", |c| {
        copy_out::<f64, 3>(c, out, count, |k, i| Ok(k.position(i)?.to_array()))
    })
}

/// Particle velocities (m/s): 3 doubles per particle. `count` as for
/// `shearcell_cell_positions`.
///
/// # Safety
/// As for `shearcell_cell_positions`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_velocities(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_velocities", |c| {
        copy_out::<f64, 3>(c, out, count, |k, i| Ok(k.bodies()[i].velocity.to_array()))
    })
}

/// Particle angular velocities in the world frame (rad/s): 3 doubles per particle. `count`
/// as for `shearcell_cell_positions`.
///
/// # Safety
/// As for `shearcell_cell_positions`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_angular_velocities(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_angular_velocities", |c| {
        copy_out::<f64, 3>(c, out, count, |k, i| {
            Ok(k.bodies()[i].angular_velocity.to_array())
        })
    })
}

/// Particle orientations, body to world, as unit quaternions: 4 doubles per particle in the
/// order `{x, y, z, w}` (w is the scalar part). `count` as for `shearcell_cell_positions`
/// (`out` holds `4 * *count` doubles).
///
/// # Safety
/// As for `shearcell_cell_positions`, with `4 * *count` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_orientations(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_orientations", |c| {
        copy_out::<f64, 4>(c, out, count, |k, i| Ok(k.orientations()[i].to_array()))
    })
}

/// Particle radii (m; for a polyhedron its bounding radius about the centre of mass): one
/// double per particle. `count` as for `shearcell_cell_positions`.
///
/// # Safety
/// As for `shearcell_cell_positions`, with `*count` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_radii(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_radii", |c| {
        copy_out::<f64, 1>(c, out, count, |k, i| Ok([k.bodies()[i].radius]))
    })
}

/// Particle masses (kg): one double per particle. `count` as for
/// `shearcell_cell_positions`.
///
/// # Safety
/// As for `shearcell_cell_positions`, with `*count` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_masses(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_masses", |c| {
        copy_out::<f64, 1>(c, out, count, |k, i| Ok([k.props()[i].mass]))
    })
}

/// Principal moments of inertia about each particle's body axes (kg m^2): 3 doubles per
/// particle (equal for a sphere). `count` as for `shearcell_cell_positions`.
///
/// # Safety
/// As for `shearcell_cell_positions`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_principal_inertias(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_principal_inertias", |c| {
        copy_out::<f64, 3>(c, out, count, |k, i| Ok(k.props()[i].inertia.to_array()))
    })
}

/// Particle shape ids: one `uint32_t` per particle, `SHEARCELL_SHAPE_SPHERE` (0) for a
/// sphere, `1 + shape-table index` for a polyhedron. `count` as for
/// `shearcell_cell_positions`.
///
/// # Safety
/// As for `shearcell_cell_positions`, with `*count` writable `uint32_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_shape_ids(
    cell: *const ShearcellCell,
    out: *mut u32,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_shape_ids", |c| {
        copy_out::<u32, 1>(c, out, count, |k, i| Ok([k.props()[i].shape]))
    })
}

// ----- representative volume ---------------------------------------------------------------

/// A velocity gradient from 9 row-major doubles, checked.
///
/// # Safety
/// `p` is NULL or points to 9 readable doubles.
unsafe fn gradient(p: *const f64, what: &str) -> FfiResult<DMat3> {
    // SAFETY: the caller's contract.
    let l = unsafe { read_doubles::<9>(p, what) }?;
    finite_all(&l, what)?;
    Ok(mat3_row_major(&l))
}

/// Impose a macroscopic velocity gradient on the cell's boundaries, as a representative
/// volume under a continuum host's deformation. `l` is 9 doubles, row-major,
/// `l[3*i + j] = dv_i/dx_j` in 1/s, **tension positive** (plain kinematics; measured
/// stresses and strain rates are compression positive). Every wall becomes kinematic with
/// the velocity `L (x - x_c)` of its centre relative to the cell centre, updated every step
/// as the cell deforms, and the periodic length changes at the rate `L_xx`, until
/// `shearcell_cell_release_velocity_gradient`. Walls normal to y and z cannot impose
/// `dv_y/dx` or `dv_z/dx`: `l[3]` and `l[6]` must be 0 (`SHEARCELL_STATUS_OUT_OF_RANGE`).
/// With `affine` = 1 the particle velocities are also set to the affine field (a start
/// without a velocity shock); 0 leaves them.
///
/// # Safety
/// `cell` is NULL or a live handle; `l` is NULL (refused) or points to 9 readable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_impose_velocity_gradient(
    cell: *mut ShearcellCell,
    l: *const f64,
    affine: u32,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_impose_velocity_gradient", |c| {
        // SAFETY: the caller's contract.
        let l = unsafe { gradient(l, "l") }?;
        let affine = flag(affine, "affine")?;
        c.cell.impose_velocity_gradient(l, affine)?;
        Ok(())
    })
}

/// Stop imposing a velocity gradient: the walls keep their current velocities and control.
/// Succeeds (doing nothing) when none is imposed.
///
/// # Safety
/// `cell` is NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_release_velocity_gradient(
    cell: *mut ShearcellCell,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_release_velocity_gradient", |c| {
        c.cell.release_velocity_gradient();
        Ok(())
    })
}

/// The imposed velocity gradient (9 doubles, row-major, 1/s): `*active` receives 1 and `out`
/// the gradient, or 0 and zeros when none is imposed.
///
/// # Safety
/// `cell` is NULL or a live handle; `out` is NULL (refused) or points to 9 writable doubles;
/// `active` is NULL (refused) or points to a writable `uint32_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_velocity_gradient(
    cell: *const ShearcellCell,
    out: *mut f64,
    active: *mut u32,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_velocity_gradient", |c| {
        check_ptr(out, "out")?;
        check_ptr(active, "active")?;
        let l = c.cell.imposed_velocity_gradient();
        let values = l.map_or([0.0; 9], |l| row_major(&l));
        // SAFETY: checked; 9 writable doubles by the caller's contract.
        unsafe {
            core::ptr::copy_nonoverlapping(values.as_ptr(), out, 9);
            write(active, l.is_some() as u32);
        }
        Ok(())
    })
}

/// One increment of a continuum host: impose the velocity gradient
/// `L = dh / (steps * time_step)` (each entry divided by the product) for `steps` steps
/// (1 ..= SHEARCELL_MAX_STEPS_PER_CALL), then measure the whole sample
/// (`shearcell_cell_measure_cell`) into `out`.
///
/// `dh` is the increment of the displacement gradient over the increment, 9 doubles,
/// row-major, `dh[3*i + j] = d(du_i)/dx_j`, dimensionless, **tension positive** (for a
/// symmetric small-strain increment this is the strain increment); `dh[3]` and `dh[6]` must
/// be 0 (see `shearcell_cell_impose_velocity_gradient`). `affine` as there. The gradient
/// stays imposed afterwards (the next increment replaces it).
///
/// Transactional: on any failure, including one detected part-way through the steps, the
/// cell is restored to its state before the call.
///
/// # Safety
/// `cell` is NULL or a live handle; `dh` is NULL (refused) or points to 9 readable doubles;
/// `out` is NULL (refused) or points to a writable `ShearcellMeasurement`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_apply_strain_increment(
    cell: *mut ShearcellCell,
    dh: *const f64,
    steps: usize,
    affine: u32,
    out: *mut ShearcellMeasurement,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_apply_strain_increment", |c| {
        // SAFETY: the caller's contract.
        let dh = unsafe { read_doubles::<9>(dh, "dh") }?;
        finite_all(&dh, "dh")?;
        let steps = step_count(steps, "steps")?;
        let affine = flag(affine, "affine")?;
        check_ptr(out, "out")?;
        check_step_possible(&c.cell)?;
        let duration = steps as f64 * c.cell.time_step();
        let l = mat3_row_major(&dh.map(|x| x / duration));
        if !l.is_finite() {
            return Err(Failure::new(
                ShearcellStatus::NotFinite,
                "dh / (steps * time_step) is not finite",
            ));
        }
        let size = c.cell.snapshot_size();
        c.scratch.resize(size, 0);
        c.cell.write_snapshot(&mut c.scratch)?;
        let run = (|| {
            c.cell.impose_velocity_gradient(l, affine)?;
            let pool = c.pool.as_ref().map(|p| p as &dyn ParallelFor);
            for _ in 0..steps {
                step_once(&mut c.cell, pool)?;
            }
            c.cell.measure_cell()
        })();
        match run {
            Ok(m) => {
                // SAFETY: checked.
                unsafe { write(out, ShearcellMeasurement::from_kernel(&m)) };
                Ok(())
            }
            Err(e) => {
                if let Err(again) = c.cell.restore_snapshot(&c.scratch) {
                    c.poisoned = true;
                    return Err(Failure::new(
                        ShearcellStatus::Panic,
                        format!("{e}; the rollback failed too ({again}): the handle is poisoned"),
                    ));
                }
                Err(Failure::new(
                    crate::status::status_of(&e),
                    format!("{e} (the cell was restored to its state before the call)"),
                ))
            }
        }
    })
}

// The continuum stepper has its own handle: see `continuum.rs`.
