//! Rounded convex polyhedra (sphero-polyhedra): to be written.
