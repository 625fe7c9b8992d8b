//! Driving a cell: the paper's protocol, steps by hand, and the threads a step runs on (the
//! handle's pool or a host's callback). The stepping loops are the kernel's
//! (`ShearCell::run_steps`, `ProtocolRun::run_steps`); this file checks and forwards.
//!
//! Rules of the family (besides those of every call): `count` is in
//! 1 ..= SHEARCELL_MAX_STEPS_PER_CALL; `steps_done` is optional and, when given, receives the
//! steps completed on success and on any failure after the call's arguments were accepted.
//! Everything that can be checked up front is checked before anything changes; a failure
//! detected during a step (`NUMERICAL_INSTABILITY`, `CAPACITY_EXCEEDED` from a full neighbour
//! list) leaves the state reached at detection (take a snapshot first to roll back). A host
//! `ShearcellParallelFor.run` keeps the contract of `ShearcellRunFn`, or the call returns
//! `SHEARCELL_STATUS_PANIC` and the handle is poisoned.

use crate::cell::{Inner, ShearcellCell, with_cell};
use crate::defs::ShearcellProtocol;
use crate::guard::{check_optional, finite, put, read, step_count, write};
use crate::parallel::{HostPool, SHEARCELL_MAX_THREADS, ShearcellParallelFor};
use crate::results::ShearcellProtocolState;
use crate::status::{Failure, FfiResult, ShearcellStatus};
use shearcell_kernel::{ParallelFor, ProtocolRun, Serial};
use shearcell_pool::SpinPool;

fn no_protocol() -> Failure {
    Failure::new(
        ShearcellStatus::InvalidState,
        "no protocol drives this cell (create it with shearcell_cell_create_scenario or call \
         shearcell_cell_protocol_start)",
    )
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

/// The body of the stepping calls: `count` steps, under the protocol when `protocol`, on the
/// host's threads (`host`) or the handle's.
///
/// # Safety
/// `steps_done` is NULL or points to a writable `size_t`; `host` is `None` or a pointer that
/// is NULL or points to a readable `ShearcellParallelFor` whose `run` keeps the contract.
unsafe fn drive(
    c: &mut Inner,
    count: usize,
    steps_done: *mut usize,
    protocol: bool,
    host: Option<*const ShearcellParallelFor>,
) -> FfiResult {
    check_optional(steps_done, "steps_done")?;
    let count = step_count(count, "count")?;
    let host = match host {
        // SAFETY: the caller's contract.
        Some(p) => Some(unsafe { host_pool(p, &c.task_flags) }?),
        None => None,
    };
    let pool: &dyn ParallelFor = match (&host, &c.pool) {
        (Some(h), _) => h,
        (None, Some(p)) => p,
        (None, None) => &Serial,
    };
    let result = if protocol {
        let run = c.protocol.as_mut().ok_or_else(no_protocol)?;
        run.run_steps(&mut c.cell, count, pool)
    } else {
        c.cell.run_steps(count, pool)
    };
    let done = result.as_ref().map_or_else(|e| e.done, |()| count);
    if !steps_done.is_null() {
        // SAFETY: checked.
        unsafe { write(steps_done, done) };
    }
    result.map_err(|e| Failure::new(crate::status::status_of(&e.error), e.to_string()))
}

/// Start the paper's protocol on a cell holding a sample at rest (replaces a running one).
///
/// Every particle and the bottom wall get the approach velocity and the preparation law is
/// set. Fails, with the cell unchanged, on an invalid protocol or an empty cell.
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
        Ok(())
    })
}

/// Advance `count` steps under the protocol; `*steps_done` (optional) receives the steps taken.
///
/// Before each step the protocol sets the wall load, friction and shear velocities for the
/// current time. Refused before anything changes when no protocol drives the cell or a
/// velocity gradient is imposed (`INVALID_STATE`: release it first), or the time step is
/// unset or unstable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_protocol_step(
    cell: *mut ShearcellCell,
    count: usize,
    steps_done: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_protocol_step", |c| {
        // SAFETY: the caller's contract.
        unsafe { drive(c, count, steps_done, true, None) }
    })
}

/// The protocol's stage, K0, wall mass (kg) and applied stress (Pa); `active` 0 without a protocol.
///
/// A cell without a protocol is not an error: `out->active` is 0 and the rest zero or NaN.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_protocol_state(
    cell: *const ShearcellCell,
    out: *mut ShearcellProtocolState,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_protocol_state", |c| {
        let s = match &c.protocol {
            Some(run) => ShearcellProtocolState::from_run(run, c.cell.time()),
            None => ShearcellProtocolState::inactive(),
        };
        // SAFETY: the caller's contract.
        unsafe { put(out, s) }
    })
}

/// Record K0 = sigma_xx / sigma_zz at shear start (the first value recorded is kept).
///
/// Later calls succeed without changing it. `k0` must be finite.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_protocol_record_k0(
    cell: *mut ShearcellCell,
    k0: f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_protocol_record_k0", |c| {
        finite(k0, "k0")?;
        let run = c.protocol.as_mut().ok_or_else(no_protocol)?;
        run.record_k0(k0);
        Ok(())
    })
}

/// Advance `count` time steps by hand; `*steps_done` (optional) receives the steps taken.
///
/// With the current walls, law and time step. Refused before anything changes when the time
/// step is unset or above the stable limit (`UNSTABLE_TIME_STEP`, e.g. after adding a
/// lighter particle).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_step(
    cell: *mut ShearcellCell,
    count: usize,
    steps_done: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_step", |c| {
        // SAFETY: the caller's contract.
        unsafe { drive(c, count, steps_done, false, None) }
    })
}

/// `shearcell_cell_step` on the host's threads (`pool`): bit-identical to the serial step.
///
/// `pool->run` is called several times per step (see `ShearcellRunFn` for the contract), in
/// any order of items. Refused before anything changes: a NULL `pool` or `pool->run`
/// (`NULL_POINTER`), `pool->threads` 0 or above SHEARCELL_MAX_THREADS (`OUT_OF_RANGE`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_step_parallel(
    cell: *mut ShearcellCell,
    count: usize,
    pool: *const ShearcellParallelFor,
    steps_done: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_step_parallel", |c| {
        // SAFETY: the caller's contract.
        unsafe { drive(c, count, steps_done, false, Some(pool)) }
    })
}

/// `shearcell_cell_protocol_step` on the host's threads (`pool`): bit-identical to the serial step.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_protocol_step_parallel(
    cell: *mut ShearcellCell,
    count: usize,
    pool: *const ShearcellParallelFor,
    steps_done: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_protocol_step_parallel", |c| {
        // SAFETY: the caller's contract.
        unsafe { drive(c, count, steps_done, true, Some(pool)) }
    })
}

/// Give the handle a pool of `threads` threads in all (0: the machine's cores; 1: serial).
///
/// The calling thread and `threads - 1` std threads the handle owns, used from now on by
/// `shearcell_cell_step`, `shearcell_cell_protocol_step` and
/// `shearcell_cell_apply_strain_increment`; results are bit-identical to serial stepping.
/// Between the phases of a step the threads spin (yielding their core after 20 µs); after
/// 200 µs without work they sleep. `threads` above SHEARCELL_MAX_THREADS is `OUT_OF_RANGE`;
/// a thread that cannot be started is `OUT_OF_MEMORY`. On failure the previous pool stays.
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
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_threads(
    cell: *const ShearcellCell,
    out: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_threads", |c| {
        let n = c.pool.as_ref().map_or(1, ParallelFor::threads);
        // SAFETY: the caller's contract.
        unsafe { put(out, n) }
    })
}
