//! Invariant checks of the contact geometry, shared by the cargo-fuzz targets in `fuzz/` and
//! by the stable replay test `fuzz_replay` (to be written with the polyhedra).
