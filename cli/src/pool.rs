//! The CLI's thread pool for the kernel's parallel step (rayon).

use shearcell_kernel::ParallelFor;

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
