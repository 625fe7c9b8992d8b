//! Contact geometry of rounded polyhedra: to be written.
