//! # shearcell (C ABI)
//!
//! The C ABI of the shearcell kernel, in the style of Box2D v3's C API (definition structs
//! filled by `*_default` functions, opaque handles, one step call, small vectors by value)
//! with rustls-ffi's boundary discipline:
//!
//! - every function that can fail returns a [`ShearcellStatus`] and gives its outputs
//!   through pointer arguments; the getters that cannot fail return their value, as in
//!   Box2D (`shearcell_version`, `shearcell_contact_law_paper`,
//!   `shearcell_contact_law_peer_scene`, `shearcell_cell_def_default`,
//!   `shearcell_sphere_def_default`, `shearcell_polyhedron_def_default` return a struct by
//!   value, `shearcell_status_string` static text);
//! - every body that can fail runs inside `catch_unwind`: no panic crosses the boundary (it
//!   comes out as `SHEARCELL_STATUS_PANIC` and poisons the handle); the value getters only
//!   copy constants and cannot panic;
//! - NULL and misaligned pointers, NaN/±Inf, out-of-range values, zero/negative/oversize
//!   counts, full stores, unstable time steps and wrong buffer sizes each have a named
//!   status, and a failed call leaves the state unchanged (except the documented mid-run
//!   stepping failures);
//! - each handle keeps the text of its last failure (`shearcell_cell_last_error`); creation
//!   calls, which have no handle yet, take an optional `ShearcellMessage` out-argument. The
//!   only global state is the switch of `shearcell_set_quiet_panics` (panic output).
//! - a handle is used by one thread at a time (a concurrent call gets
//!   `SHEARCELL_STATUS_BUSY`); different handles are independent.
//!
//! Units are SI (m, kg, s, N, Pa, rad; angles of principal directions in degrees). Stresses
//! and strain rates are compression positive; imposed velocity and displacement gradients
//! are plain kinematics (tension positive). Matrices are 9 doubles, row-major.
//!
//! The header `include/shearcell.h` is generated from this crate by cbindgen
//! (`ffi/cbindgen.toml`): one doc line per call, the first line of its doc comment here; the
//! rules of the calls stand once, in the header's preamble (`cbindgen.toml`), in the module
//! docs of each family and in `docs/c-api.md`. `include/shearcell.f90` is the Fortran
//! module. This layer has no physics: it checks, converts and forwards.

#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]
// The exported functions are `unsafe extern "C"` because they trust caller pointers; their
// safety rules are not repeated on each: they stand once per family, in the module docs
// (`guard.rs` for the rules of every call), the header's preamble and `docs/c-api.md`.
#![allow(clippy::missing_safety_doc)]

// The order of the modules is the order of the items in the header: one module per group,
// so that rustfmt keeps them in this order.
// Statuses and their text.
mod status;
// Constants, enums, small value types.
mod types;
// Definition structs.
mod defs;
// Result structs.
mod results;
// The handles' guard and checked caller memory.
mod guard;
// Version and defaults.
mod defaults;
// Cell handles: lifecycle and spheres.
mod cell;
// Shapes and polyhedra.
mod shape;
// Stepping, the protocol, threads.
mod stepping;
// Host threads.
mod parallel;
// Walls, law, time step, gravity, summary.
mod controls;
// Measurements.
mod measure;
// Particle data.
mod particles;
// The contact network.
mod contacts;
// The representative volume.
mod rve;
// Snapshots.
mod snapshot;
// The per-pair contact for host engines (LAMMPS).
mod pair;
// The continuum model.
mod continuum;

pub use cell::*;
pub use contacts::*;
pub use continuum::*;
pub use controls::*;
pub use defaults::*;
pub use defs::*;
pub use measure::*;
pub use pair::*;
pub use parallel::{SHEARCELL_MAX_THREADS, ShearcellParallelFor, ShearcellRunFn, ShearcellTaskFn};
pub use particles::*;
pub use results::*;
pub use rve::*;
pub use shape::*;
pub use snapshot::*;
pub use status::{ShearcellStatus, shearcell_status_string};
pub use stepping::*;
pub use types::*;
