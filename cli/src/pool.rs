//! The CLI's thread pools for the kernel's parallel step: the library's built-in pool
//! (`shearcell_ffi::pool::SpinPool`, what C hosts get from `shearcell_cell_set_threads`; the
//! default) or rayon's. Both give the same bits; they differ in what a phase costs to start
//! and end (see `docs/performance.md`, "Threads").

use shearcell_kernel::ParallelFor;

/// Which pool runs the parallel step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PoolKind {
    /// The library's pool: workers spin briefly between phases, then park.
    Builtin,
    /// A rayon pool (work stealing; workers sleep between phases).
    Rayon,
}

/// A rayon pool offered to the kernel.
pub struct RayonPool {
    pool: rayon::ThreadPool,
}

impl RayonPool {
    /// A pool of `threads` threads (0: one per core).
    pub fn new(threads: usize) -> Result<Self, String> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| format!("cannot start {threads} threads: {e}"))?;
        Ok(RayonPool { pool })
    }

    /// Run `f` on a thread of the pool (stepping from inside the pool keeps each parallel
    /// phase cheap to start).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.pool.install(f)
    }
}

impl ParallelFor for RayonPool {
    fn run(&self, count: usize, task: &(dyn Fn(usize) + Sync)) {
        use rayon::prelude::*;
        if count == 1 {
            task(0);
        } else if rayon::current_thread_index().is_some() {
            (0..count).into_par_iter().for_each(task);
        } else {
            self.pool
                .install(|| (0..count).into_par_iter().for_each(task));
        }
    }

    fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
}

/// The pool a stepping command uses.
pub enum StepPool {
    /// The library's built-in pool.
    Builtin(shearcell_ffi::pool::SpinPool),
    /// A rayon pool.
    Rayon(RayonPool),
}

impl StepPool {
    /// A pool of `threads` threads (0: one per core) of the given kind.
    pub fn new(kind: PoolKind, threads: usize) -> Result<Self, String> {
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        };
        Ok(match kind {
            PoolKind::Builtin => StepPool::Builtin(shearcell_ffi::pool::SpinPool::new(threads)?),
            PoolKind::Rayon => StepPool::Rayon(RayonPool::new(threads)?),
        })
    }

    /// Run `f` where this pool steps best (inside the pool for rayon, here for the built-in
    /// pool, whose calling thread is one of its threads).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match self {
            StepPool::Builtin(_) => f(),
            StepPool::Rayon(p) => p.install(f),
        }
    }
}

impl ParallelFor for StepPool {
    fn run(&self, count: usize, task: &(dyn Fn(usize) + Sync)) {
        match self {
            StepPool::Builtin(p) => p.run(count, task),
            StepPool::Rayon(p) => p.run(count, task),
        }
    }

    fn threads(&self) -> usize {
        match self {
            StepPool::Builtin(p) => p.threads(),
            StepPool::Rayon(p) => p.threads(),
        }
    }
}
