//! The spinning pool: a persistent set of std threads that run the kernel's work items
//! ([`ParallelFor`]). It backs `shearcell_cell_set_threads` in the C ABI and the `shearcell`
//! program's `--pool builtin`.
//!
//! A step calls `run` about seven times (one per phase), each for 10–100 µs of work, so what
//! matters is the cost of starting and ending a phase. Idle workers spin on an epoch counter
//! for a short while ([`SPIN_BEFORE_YIELD`]), then yield their core between looks, and after
//! [`SPIN_BEFORE_PARK`] they park on a condition variable. Items are claimed one at a time
//! (the kernel's items differ in cost), the calling thread from the front of the range and
//! the workers from the back. Starting a phase is one atomic store, ending it one atomic
//! load, unless a worker parked.
//!
//! The pool never changes a result: the kernel's work items depend only on the state, and it
//! sums in a fixed order, so any number of threads gives the serial bits.

use crate::panic_text;
use shearcell_kernel::ParallelFor;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicUsize, Ordering::SeqCst};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long an idle worker spins for the next phase before it parks.
pub const SPIN_BEFORE_PARK: Duration = Duration::from_micros(200);

/// How long an idle worker spins without yielding (then, until [`SPIN_BEFORE_PARK`], it
/// yields its core between looks, which keeps a loaded machine's other threads going).
pub const SPIN_BEFORE_YIELD: Duration = Duration::from_micros(20);

/// One phase: the kernel's task and its items, on the stack of the thread that called `run`.
struct Job<'a> {
    task: &'a (dyn Fn(usize) + Sync),
    /// Unclaimed items `lo..hi`, packed as `hi << 32 | lo`: the calling thread claims from the
    /// front and the workers from the back, so that with two threads each runs one contiguous
    /// run of items (the kernel's neighbouring items touch neighbouring memory).
    range: AtomicU64,
    /// Text of the first panic of an item.
    panicked: Mutex<Option<String>>,
}

impl Job<'_> {
    /// Claim and run items until none is left, from the front or from the back. A panicking
    /// item stops the handing out of items; the calling thread re-raises it once the phase
    /// has ended.
    fn drain(&self, front: bool) {
        let mut cur = self.range.load(SeqCst);
        loop {
            let (lo, hi) = (cur & 0xffff_ffff, cur >> 32);
            if lo >= hi {
                return;
            }
            let (k, new) = if front {
                (lo, hi << 32 | (lo + 1))
            } else {
                (hi - 1, (hi - 1) << 32 | lo)
            };
            match self.range.compare_exchange_weak(cur, new, SeqCst, SeqCst) {
                Ok(_) => {}
                Err(actual) => {
                    cur = actual;
                    continue;
                }
            }
            if let Err(payload) = catch_unwind(AssertUnwindSafe(|| (self.task)(k as usize))) {
                self.range.store(0, SeqCst);
                let mut slot = self.panicked.lock().unwrap_or_else(|e| e.into_inner());
                slot.get_or_insert_with(|| panic_text(payload.as_ref()));
            }
            cur = self.range.load(SeqCst);
        }
    }
}

struct Shared {
    /// The current job (a `*const Job`), null between phases.
    job: AtomicPtr<()>,
    /// Bumped when a job is published (and at shutdown): what idle workers watch.
    epoch: AtomicU64,
    /// Workers between looking at `job` and being done with it.
    active: AtomicUsize,
    /// Workers parked on `wake`.
    sleepers: AtomicUsize,
    shutdown: AtomicBool,
    lock: Mutex<()>,
    wake: Condvar,
}

/// A persistent pool of `threads - 1` std threads plus the calling thread; it stops its
/// threads when dropped. Each `run` drains its own items on the calling thread too, so two
/// callers sharing one pool concurrently both finish (the workers help the later one).
pub struct SpinPool {
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
}

impl SpinPool {
    /// A pool of `threads` threads in all (the caller's included; `threads <= 1` makes a
    /// pool that runs everything on the calling thread). The error names the thread that
    /// could not be started (those already started are stopped).
    pub fn new(threads: usize) -> Result<SpinPool, String> {
        let shared = Arc::new(Shared {
            job: AtomicPtr::new(core::ptr::null_mut()),
            epoch: AtomicU64::new(0),
            active: AtomicUsize::new(0),
            sleepers: AtomicUsize::new(0),
            shutdown: AtomicBool::new(false),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        });
        let mut pool = SpinPool {
            shared,
            workers: Vec::new(),
        };
        for i in 1..threads {
            let shared = Arc::clone(&pool.shared);
            let spawned = std::thread::Builder::new()
                .name(format!("shearcell-{i}"))
                .spawn(move || worker(&shared));
            match spawned {
                Ok(handle) => pool.workers.push(handle),
                Err(e) => return Err(format!("cannot start thread {i} of {threads}: {e}")),
            }
        }
        Ok(pool)
    }
}

/// Wait for an epoch other than `seen` (spinning, then parked); `None` at shutdown.
fn next_epoch(shared: &Shared, seen: u64) -> Option<u64> {
    let start = Instant::now();
    let mut spins = 0u32;
    loop {
        let e = shared.epoch.load(SeqCst);
        if shared.shutdown.load(SeqCst) {
            return None;
        }
        if e != seen {
            return Some(e);
        }
        spins = spins.wrapping_add(1);
        if !spins.is_multiple_of(256) {
            core::hint::spin_loop();
            continue;
        }
        let idle = start.elapsed();
        if idle < SPIN_BEFORE_YIELD {
            core::hint::spin_loop();
            continue;
        }
        if idle < SPIN_BEFORE_PARK {
            // Still waiting: let another runnable thread (the caller's, on a loaded machine)
            // have the core meanwhile.
            std::thread::yield_now();
            continue;
        }
        // Park. `sleepers` is raised before `epoch` is looked at again, and `run` bumps
        // `epoch` before it looks at `sleepers` (both SeqCst): either this thread sees the
        // new epoch or `run` sees a sleeper and notifies under the lock this thread holds
        // until it waits.
        let mut guard = shared.lock.lock().unwrap_or_else(|e| e.into_inner());
        shared.sleepers.fetch_add(1, SeqCst);
        while shared.epoch.load(SeqCst) == seen && !shared.shutdown.load(SeqCst) {
            guard = shared.wake.wait(guard).unwrap_or_else(|e| e.into_inner());
        }
        shared.sleepers.fetch_sub(1, SeqCst);
        drop(guard);
        return if shared.shutdown.load(SeqCst) {
            None
        } else {
            Some(shared.epoch.load(SeqCst))
        };
    }
}

fn worker(shared: &Shared) {
    let mut seen = 0;
    while let Some(e) = next_epoch(shared, seen) {
        seen = e;
        // `active` is raised before `job` is read and `run` clears `job` before it waits for
        // `active` to fall to zero (both SeqCst): a worker that sees a job is waited for.
        shared.active.fetch_add(1, SeqCst);
        let job = shared.job.load(SeqCst);
        if !job.is_null() {
            // SAFETY: a non-null `job` is the `Job` that a `run` in progress published; that
            // `run` does not return (and its `Job` stays alive) until `active` is zero again.
            unsafe { &*job.cast::<Job<'_>>() }.drain(false);
        }
        shared.active.fetch_sub(1, SeqCst);
    }
}

impl ParallelFor for SpinPool {
    fn run(&self, count: usize, task: &(dyn Fn(usize) + Sync)) {
        if count == 0 {
            return;
        }
        if count == 1 || self.workers.is_empty() || count > u32::MAX as usize {
            for k in 0..count {
                task(k);
            }
            return;
        }
        let shared = &*self.shared;
        let job = Job {
            task,
            range: AtomicU64::new((count as u64) << 32),
            panicked: Mutex::new(None),
        };
        shared
            .job
            .store((&job as *const Job<'_>).cast_mut().cast(), SeqCst);
        shared.epoch.fetch_add(1, SeqCst);
        if shared.sleepers.load(SeqCst) > 0 {
            let _guard = shared.lock.lock().unwrap_or_else(|e| e.into_inner());
            shared.wake.notify_all();
        }
        job.drain(true);
        // Every item is claimed; withdraw the job and wait for the workers inside it.
        shared.job.store(core::ptr::null_mut(), SeqCst);
        let mut spins = 0u32;
        while shared.active.load(SeqCst) != 0 {
            spins = spins.wrapping_add(1);
            if spins < 1 << 14 {
                core::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
        let panicked = job
            .panicked
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take();
        if let Some(text) = panicked {
            resume_unwind(Box::new(format!(
                "a work item panicked in the pool: {text}"
            )));
        }
    }

    fn threads(&self) -> usize {
        self.workers.len() + 1
    }
}

impl Drop for SpinPool {
    fn drop(&mut self) {
        self.shared.shutdown.store(true, SeqCst);
        self.shared.epoch.fetch_add(1, SeqCst);
        {
            let _guard = self.shared.lock.lock().unwrap_or_else(|e| e.into_inner());
            self.shared.wake.notify_all();
        }
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pool_runs_every_item_once_and_reraises_a_panic() {
        let pool = SpinPool::new(4).unwrap();
        assert_eq!(pool.threads(), 4);
        for count in [0, 1, 3, 100, 1000] {
            let hits: Vec<AtomicUsize> = (0..count).map(|_| AtomicUsize::new(0)).collect();
            pool.run(count, &|k| {
                hits[k].fetch_add(1, SeqCst);
            });
            assert!(hits.iter().all(|h| h.load(SeqCst) == 1));
        }
        let r = catch_unwind(AssertUnwindSafe(|| {
            pool.run(10, &|k| assert!(k != 7, "item seven"));
        }));
        let text = panic_text(r.unwrap_err().as_ref());
        assert!(text.contains("item seven"), "{text}");
        // Still usable afterwards.
        let n = AtomicUsize::new(0);
        pool.run(5, &|_| {
            n.fetch_add(1, SeqCst);
        });
        assert_eq!(n.load(SeqCst), 5);
    }

    #[test]
    fn parked_workers_wake_for_the_next_phase() {
        let pool = SpinPool::new(3).unwrap();
        for _ in 0..3 {
            // Long enough for every worker to park.
            std::thread::sleep(SPIN_BEFORE_PARK * 5);
            let seen: Vec<AtomicUsize> = (0..64).map(|_| AtomicUsize::new(0)).collect();
            pool.run(64, &|k| {
                std::thread::sleep(Duration::from_micros(200));
                seen[k].fetch_add(1, SeqCst);
            });
            assert!(seen.iter().all(|h| h.load(SeqCst) == 1));
        }
    }

    #[test]
    fn many_short_phases_back_to_back() {
        let pool = SpinPool::new(2).unwrap();
        let total = AtomicUsize::new(0);
        let phases = if cfg!(miri) { 200 } else { 20_000usize };
        for phase in 0..phases {
            let count = 1 + phase % 7;
            pool.run(count, &|k| {
                total.fetch_add(k + 1, SeqCst);
            });
        }
        let expect: usize = (0..phases)
            .map(|p| {
                let c = 1 + p % 7;
                c * (c + 1) / 2
            })
            .sum();
        assert_eq!(total.load(SeqCst), expect);
    }
}
