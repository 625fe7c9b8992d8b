//! A rayon thread pool as the kernel's [`ParallelFor`] (feature `rayon`): work stealing, and
//! workers that sleep between phases, so a phase costs more to start and end than on the
//! [`SpinPool`](crate::SpinPool) (`docs/performance.md`, "Threads").

use shearcell_kernel::ParallelFor;

/// A rayon pool offered to the kernel.
pub struct RayonPool {
    pool: rayon::ThreadPool,
}

impl RayonPool {
    /// A pool of `threads` threads (0: one per core). The error names the thread count that
    /// could not be started.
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};

    #[test]
    fn every_item_runs_once_inside_and_outside_the_pool() {
        let pool = RayonPool::new(3).unwrap();
        assert_eq!(pool.threads(), 3);
        for count in [1, 2, 100] {
            let hits: Vec<AtomicUsize> = (0..count).map(|_| AtomicUsize::new(0)).collect();
            pool.run(count, &|k| {
                hits[k].fetch_add(1, SeqCst);
            });
            pool.install(|| {
                pool.run(count, &|k| {
                    hits[k].fetch_add(1, SeqCst);
                })
            });
            assert!(hits.iter().all(|h| h.load(SeqCst) == 2));
        }
    }
}
