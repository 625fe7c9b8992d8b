//! # shearcell-kernel
//!
//! A `no_std` discrete-element kernel for granular simple shear (Langston, Ai & Yu 2013):
//! spheres and rounded polyhedra in a shear cell with periodic `x`, frictional walls and a
//! load-controlled bottom wall, plus the simplified 2D Eulerian continuum model of the paper.
//!
//! Units are SI throughout: metres, kilograms, seconds, newtons, pascals, radians.
//! Stresses and strain rates use the soil-mechanics sign convention: **compression positive**.
//!
//! The kernel owns fixed-capacity storage chosen at creation ([`storage`]); stepping never
//! allocates. It knows nothing about files, threads, the C ABI or the command line.
#![no_std]
#![forbid(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(test)]
extern crate std;

mod blocks;
pub mod cell;
pub mod contact;
pub mod contacts;
pub mod continuum;
pub mod error;
pub mod fabric;
mod forces;
pub mod hash;
mod integrate;
pub mod law;
pub mod math;
pub mod measure;
mod neighbour;
pub mod pair;
pub mod parallel;
pub mod particle;
pub mod protocol;
pub mod rve;
pub mod scenario;
pub mod shape;
pub mod snapshot;
pub mod storage;
pub mod vector;
pub mod wall;

#[cfg(feature = "internals")]
pub use blocks::BlockLayout;
pub use cell::{Buffers, CellDef, FixedBuffers, ShearCell, StepDiagnostics};
pub use contacts::{Contact, ContactPartner};
pub use error::{Error, Result};
pub use glam::{DMat3, DQuat, DVec3};
pub use law::{ContactLaw, NormalDamping};
pub use measure::{Measurement, Region};
pub use parallel::{ParallelFor, Serial};
pub use particle::SphereDef;
pub use protocol::{ProtocolRun, ShearProtocol, Stage};
pub use scenario::{SampleDef, Scenario};
#[cfg(feature = "alloc")]
pub use storage::Heap;
pub use storage::{Borrowed, Capacity, Storage};
pub use vector::VectorUnits;
pub use wall::{WallControl, WallId};
