//! # shearcell (C ABI)
//!
//! The C ABI of the shearcell kernel, in the style of Box2D v3's C API (definition structs
//! filled by `*_default` functions, opaque handles, one step call) with rustls-ffi's
//! boundary discipline:
//!
//! - every function returns a [`ShearcellStatus`] (except `shearcell_status_string`, which
//!   returns static text); outputs go through pointer arguments;
//! - every body runs inside `catch_unwind`: no panic crosses the boundary (it comes out as
//!   `SHEARCELL_STATUS_PANIC` and poisons the handle);
//! - NULL and misaligned pointers, NaN/±Inf, out-of-range values, zero/negative/oversize
//!   counts, full stores, unstable time steps and wrong buffer sizes each have a named
//!   status, and a failed call leaves the state unchanged (except the documented mid-run
//!   stepping failures);
//! - each handle keeps the text of its last failure (`shearcell_cell_last_error`); creation
//!   calls, which have no handle yet, take an optional `ShearcellMessage` out-argument. There
//!   is no global mutable state.
//! - a handle is used by one thread at a time (a concurrent call gets
//!   `SHEARCELL_STATUS_BUSY`); different handles are independent.
//!
//! Units are SI (m, kg, s, N, Pa, rad; angles of principal directions in degrees). Stresses
//! and strain rates are compression positive; imposed velocity and displacement gradients
//! are plain kinematics (tension positive). Matrices are 9 doubles, row-major.
//!
//! The header `include/shearcell.h` is generated from this crate by cbindgen
//! (`ffi/cbindgen.toml`); `include/shearcell.f90` is the Fortran module; `docs/c-api.md`
//! is the guide. This layer has no physics: it checks, converts and forwards.

#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]

mod cell;
mod continuum;
mod defaults;
mod guard;
mod parallel;
pub mod pool;
mod shape;
mod snapshot;
mod status;
mod types;

pub use cell::*;
pub use continuum::*;
pub use defaults::*;
pub use guard::ShearcellCell;
pub use parallel::{SHEARCELL_MAX_THREADS, ShearcellParallelFor, ShearcellRunFn, ShearcellTaskFn};
pub use shape::*;
pub use snapshot::*;
pub use status::{ShearcellStatus, shearcell_status_string};
pub use types::*;
