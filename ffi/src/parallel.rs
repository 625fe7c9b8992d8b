//! A host's threads as the kernel's `ParallelFor`: the C callback struct
//! ([`ShearcellParallelFor`]) and the adapter that checks the host keeps its contract. (The
//! handle's own pool, `shearcell_cell_set_threads`, is `shearcell_pool::SpinPool`.) Neither
//! changes the result: the kernel's work items depend only on the state and every sum is
//! taken in a fixed order, so serial, pooled and host-threaded steps give the same bits.

use core::ffi::c_void;
use shearcell_kernel::ParallelFor;
use shearcell_pool::panic_text;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Most threads a pool or a host callback may declare.
pub const SHEARCELL_MAX_THREADS: usize = 1024;

/// One work item of a parallel phase, called by the host as `task(task_ctx, k)` on any thread.
///
/// It never unwinds and may be called concurrently.
pub type ShearcellTaskFn = unsafe extern "C" fn(task_ctx: *mut c_void, k: usize);

/// The host's parallel for: call `task(task_ctx, k)` once for each k in 0 .. count, then return.
///
/// In any order, on any of its threads (the calling thread included); return only after
/// every call has returned. `user` is `ShearcellParallelFor.user`. The library calls it from
/// the thread that made the stepping call, never concurrently, and `count` is never 0.
pub type ShearcellRunFn = Option<
    unsafe extern "C" fn(
        user: *mut c_void,
        count: usize,
        task: ShearcellTaskFn,
        task_ctx: *mut c_void,
    ),
>;

/// A host's threads for `shearcell_cell_step_parallel` (Box2D v3-style task callbacks).
///
/// The library calls `run` several times per step, from the thread that made the stepping
/// call, never concurrently, and keeps no pointer after the call returns.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct ShearcellParallelFor {
    /// The parallel for (required; see `ShearcellRunFn` for its contract).
    pub run: ShearcellRunFn,
    /// Threads the host offers, 1 ..= SHEARCELL_MAX_THREADS (a hint; 1 steps serially).
    pub threads: usize,
    /// Passed back to `run` unchanged (the library never dereferences it).
    pub user: *mut c_void,
}

// ----- the host callback ---------------------------------------------------------------------

/// What a trampoline call needs: the kernel's task and the bookkeeping that checks the host
/// keeps its contract.
struct TaskCtx<'a> {
    task: &'a (dyn Fn(usize) + Sync),
    count: usize,
    /// One flag per work item: set when it has been run.
    done: &'a [AtomicBool],
    /// Trampoline calls in progress.
    running: AtomicUsize,
    panicked: Mutex<Option<String>>,
    out_of_range: AtomicBool,
    repeated: AtomicBool,
}

struct Decrement<'a>(&'a AtomicUsize);
impl Drop for Decrement<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::AcqRel);
    }
}

/// The `task` handed to the host: runs work item `k` once, never unwinds.
unsafe extern "C" fn trampoline(task_ctx: *mut c_void, k: usize) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if task_ctx.is_null() {
            return;
        }
        // SAFETY: `task_ctx` is the `TaskCtx` that `HostPool::run` passed to the host, alive
        // until `run` returns (the host's contract: every call returns before `run` does).
        let ctx = unsafe { &*task_ctx.cast::<TaskCtx>() };
        ctx.running.fetch_add(1, Ordering::AcqRel);
        let _running = Decrement(&ctx.running);
        if k >= ctx.count {
            ctx.out_of_range.store(true, Ordering::Relaxed);
            return;
        }
        // Each item runs at most once: a repeated `k` would alias the kernel's chunk.
        if ctx.done[k].swap(true, Ordering::AcqRel) {
            ctx.repeated.store(true, Ordering::Relaxed);
            return;
        }
        if let Err(payload) = catch_unwind(AssertUnwindSafe(|| (ctx.task)(k))) {
            let mut slot = ctx.panicked.lock().unwrap_or_else(|e| e.into_inner());
            slot.get_or_insert_with(|| panic_text(payload.as_ref()));
        }
    }));
}

/// A host's [`ShearcellParallelFor`] as the kernel's [`ParallelFor`].
pub(crate) struct HostPool<'a> {
    run: unsafe extern "C" fn(*mut c_void, usize, ShearcellTaskFn, *mut c_void),
    threads: usize,
    user: *mut c_void,
    /// Per-item flags, reused across calls (grown when a phase has more items).
    flags: &'a Mutex<Vec<AtomicBool>>,
}

// SAFETY: `user` is never dereferenced here, only handed back to the host's `run`, which the
// kernel calls from the stepping thread; the host's contract makes `run` callable from it.
unsafe impl Sync for HostPool<'_> {}

impl<'a> HostPool<'a> {
    /// `None` when `run` is NULL.
    pub(crate) fn new(p: &ShearcellParallelFor, flags: &'a Mutex<Vec<AtomicBool>>) -> Option<Self> {
        Some(HostPool {
            run: p.run?,
            threads: p.threads,
            user: p.user,
            flags,
        })
    }
}

impl ParallelFor for HostPool<'_> {
    fn run(&self, count: usize, task: &(dyn Fn(usize) + Sync)) {
        if count == 0 {
            return;
        }
        let mut flags = self.flags.lock().unwrap_or_else(|e| e.into_inner());
        if flags.len() < count {
            flags.resize_with(count, || AtomicBool::new(false));
        }
        for f in &flags[..count] {
            f.store(false, Ordering::Relaxed);
        }
        let ctx = TaskCtx {
            task,
            count,
            done: &flags[..count],
            running: AtomicUsize::new(0),
            panicked: Mutex::new(None),
            out_of_range: AtomicBool::new(false),
            repeated: AtomicBool::new(false),
        };
        // SAFETY: the host's `run` with its own `user`; `trampoline` and `ctx` stay valid for
        // the whole call.
        unsafe {
            (self.run)(
                self.user,
                count,
                trampoline,
                (&ctx as *const TaskCtx).cast_mut().cast(),
            )
        };
        // A host that returned while tasks still ran: wait for them (`ctx` must outlive them).
        while ctx.running.load(Ordering::Acquire) != 0 {
            std::thread::yield_now();
        }
        if let Some(text) = ctx
            .panicked
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
        {
            panic!("a work item panicked on a host thread: {text}");
        }
        let missing = ctx
            .done
            .iter()
            .filter(|f| !f.load(Ordering::Acquire))
            .count();
        if missing > 0
            || ctx.out_of_range.load(Ordering::Relaxed)
            || ctx.repeated.load(Ordering::Relaxed)
        {
            panic!(
                "the host's ShearcellParallelFor.run broke its contract (count {count}: {missing} \
                 items not run{}{}); the step was left half done",
                if ctx.out_of_range.load(Ordering::Relaxed) {
                    ", an index >= count"
                } else {
                    ""
                },
                if ctx.repeated.load(Ordering::Relaxed) {
                    ", an item run twice"
                } else {
                    ""
                },
            );
        }
    }

    fn threads(&self) -> usize {
        self.threads
    }
}
