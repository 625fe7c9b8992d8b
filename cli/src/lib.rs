//! Library part of the `shearcell` command-line program: output modules shared by the
//! binary and its tests.
//!
//! - [`figure`]: multi-panel SVG figures in the layout of the paper's Figs. 4–7 and 9–10,
//!   plus generic line and scatter plots.
//! - [`vtk`]: VTK XML PolyData (`.vtp`) and ParaView collection (`.pvd`) files for spheres,
//!   rounded polyhedra and the cell walls.
#![warn(missing_docs)]

pub mod figure;
pub mod vtk;
