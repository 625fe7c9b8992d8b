//! The CLI's choice of thread pool for the kernel's parallel step: the spinning pool of
//! `shearcell-pool` (`SpinPool`, what C hosts get from `shearcell_cell_set_threads`; the
//! default) or its rayon adapter. Both give the same bits; they differ in what a phase costs
//! to start and end (see `docs/performance.md`, "Threads").

use shearcell_kernel::ParallelFor;
use shearcell_pool::{RayonPool, SpinPool};

/// Which pool runs the parallel step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PoolKind {
    /// The spinning pool (`shearcell_pool::SpinPool`): workers spin briefly between phases,
    /// then park.
    Builtin,
    /// A rayon pool (work stealing; workers sleep between phases).
    Rayon,
}

/// The pool a stepping command uses.
pub enum StepPool {
    /// The spinning pool.
    Builtin(SpinPool),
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
            PoolKind::Builtin => StepPool::Builtin(SpinPool::new(threads)?),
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
