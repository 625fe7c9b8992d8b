//! Host-supplied parallelism. The kernel spawns nothing: like Box2D v3's task callbacks, the
//! host hands [`ShearCell::step_parallel`](crate::ShearCell::step_parallel) something that
//! runs a range of work items on its threads ([`ParallelFor`]), and the kernel splits each
//! phase of a step into work items: integration and wall contacts by fixed-size chunks of
//! particles, pair forces by the blocks of one colour at a time ([`crate::blocks`]).
//!
//! Work items depend only on the state, never on the number of threads, no two concurrent
//! items touch the same particle, and every sum is taken in a fixed order (the order the
//! serial step uses). So 1, 2 or N threads, and the serial step, give the same bits.

use core::marker::PhantomData;
use core::ops::Range;

/// Runs work items on the host's threads.
pub trait ParallelFor: Sync {
    /// Call `task(k)` exactly once for every `k` in `0..count`, in any order and on any
    /// threads, and return when all calls have returned. `task` never panics across this
    /// call in the kernel's use; an implementation may run everything on the calling thread.
    fn run(&self, count: usize, task: &(dyn Fn(usize) + Sync));

    /// Number of threads the host offers (a hint; 1 for a serial implementation).
    fn threads(&self) -> usize {
        1
    }
}

/// Runs every item on the calling thread, in order.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl ParallelFor for Serial {
    fn run(&self, count: usize, task: &(dyn Fn(usize) + Sync)) {
        for k in 0..count {
            task(k);
        }
    }
}

/// Particles per integration or summation chunk.
pub const PARTICLE_CHUNK: usize = 128;

/// Number of chunks of `chunk` items covering `len` items.
#[inline]
pub(crate) fn chunks(len: usize, chunk: usize) -> usize {
    len.div_ceil(chunk)
}

/// Range of chunk `k`.
#[inline]
pub(crate) fn chunk_range(k: usize, len: usize, chunk: usize) -> Range<usize> {
    let start = k * chunk;
    start..(start + chunk).min(len)
}

/// A mutable slice that tasks running concurrently write through in disjoint ranges.
pub(crate) struct SharedSlice<'a, T> {
    ptr: *mut T,
    len: usize,
    _marker: PhantomData<&'a mut [T]>,
}

// SAFETY: the slice is only accessed through `range`, whose contract requires concurrent
// callers to use disjoint ranges; `T: Send` lets its elements be written from other threads.
unsafe impl<T: Send> Sync for SharedSlice<'_, T> {}
// SAFETY: as above.
unsafe impl<T: Send> Send for SharedSlice<'_, T> {}

impl<'a, T> SharedSlice<'a, T> {
    /// Share `slice` for the duration of a parallel phase.
    pub(crate) fn new(slice: &'a mut [T]) -> Self {
        SharedSlice {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            _marker: PhantomData,
        }
    }

    /// The elements in `r`.
    ///
    /// # Safety
    /// No two live results of `range` may overlap, and `r` must lie within the slice.
    #[inline]
    pub(crate) unsafe fn range(&self, r: Range<usize>) -> &'a mut [T] {
        debug_assert!(r.start <= r.end && r.end <= self.len);
        // SAFETY: in bounds (asserted by the caller's contract) and not aliased by any other
        // live reference (the caller's contract), for the lifetime of the shared borrow.
        unsafe { core::slice::from_raw_parts_mut(self.ptr.add(r.start), r.end - r.start) }
    }
}

/// How the work items of a step's phases run. Every phase of [`crate::ShearCell`]'s step is
/// written once, as work items with a result each, and run through a schedule: the serial
/// step runs the items in order on the calling thread, the parallel step on the host's
/// threads (one result slot per item). Either way the results are folded in item order, so
/// both give the same bits.
pub(crate) enum Schedule<'a> {
    /// In item order on the calling thread; each result is folded as it comes.
    Serial,
    /// On the host's threads; results go to `slots`, then are folded in item order.
    Pool {
        /// The host's threads.
        pool: &'a dyn ParallelFor,
        /// One result slot per item of the largest phase.
        slots: &'a mut [crate::cell::ChunkStats],
    },
}

impl Schedule<'_> {
    /// Run `item(k)` for every `k` in `0..count`, then `fold(result)` for each in order of
    /// `k`. Result slots too few for `count` items run them serially (the same results).
    pub(crate) fn run(
        &mut self,
        count: usize,
        item: &(dyn Fn(usize) -> crate::cell::ChunkStats + Sync),
        mut fold: impl FnMut(&crate::cell::ChunkStats),
    ) {
        match self {
            Schedule::Pool { pool, slots } if count > 0 && slots.len() >= count => {
                let shared = SharedSlice::new(&mut slots[..count]);
                pool.run(count, &|k| {
                    // SAFETY: one slot per item, `k < count`.
                    unsafe { shared.range(k..k + 1)[0] = item(k) };
                });
                for s in &slots[..count] {
                    fold(s);
                }
            }
            _ => {
                for k in 0..count {
                    fold(&item(k));
                }
            }
        }
    }
}
