//! Particle shapes and their mass properties.
//!
//! A sphere is described by its radius alone (stored per particle). Non-spherical particles
//! are rounded convex polyhedra (sphero-polyhedra), kept in the cell's shape table and
//! referenced by index.

pub mod polyhedron;
pub mod sphere;
