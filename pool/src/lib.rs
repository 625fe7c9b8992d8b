//! # shearcell-pool
//!
//! Thread pools for the kernel's parallel step. The kernel spawns nothing: a host hands
//! [`ShearCell::step_parallel`](shearcell_kernel::ShearCell::step_parallel) a
//! [`ParallelFor`](shearcell_kernel::ParallelFor), which runs a phase's work items on its
//! threads. This crate has two:
//!
//! - [`SpinPool`]: persistent std threads that spin between the phases of a step and park
//!   when idle; what the C ABI's `shearcell_cell_set_threads` gives a handle and the
//!   `shearcell` program's default (`--pool builtin`);
//! - [`RayonPool`] (feature `rayon`): a rayon pool as a `ParallelFor`.
//!
//! Neither changes a result: the kernel's work items depend only on the state and every sum
//! is taken in a fixed order, so any number of threads gives the serial bits.
//!
//! Crates point one way: the kernel knows nothing of threads; this crate depends on the
//! kernel only for the `ParallelFor` trait; the C ABI (`shearcell-ffi`) and the CLI use it.

#![warn(missing_docs)]

pub mod memory;
#[cfg(feature = "rayon")]
mod rayon_pool;
mod spin;

#[cfg(feature = "rayon")]
pub use rayon_pool::RayonPool;
pub use spin::{SPIN_BEFORE_PARK, SPIN_BEFORE_YIELD, SpinPool};

use std::any::Any;

/// The text of a panic payload (`&str` or `String`; anything else is named as such).
pub fn panic_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".to_string()
    }
}
