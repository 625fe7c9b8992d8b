//! Library part of the `shearcell` command-line program: output modules shared by the
//! binary and its tests.
//!
//! - [`figure`]: multi-panel SVG figures in the layout of the paper's Figs. 4–7 and 9–10,
//!   plus generic line and scatter plots.
//! - [`vtk`]: VTK XML PolyData (`.vtp`) and ParaView collection (`.pvd`) files for spheres,
//!   rounded polyhedra and the cell walls.
//! - [`continuum_cmd`]: `shearcell continuum`, the paper's continuum model started from the
//!   paper's cases or from a DEM run;
//! - [`fit`]: `shearcell fit`, least-squares fit of continuum parameters to a DEM run, with
//!   [`optim`], a bounded Levenberg–Marquardt minimiser;
//! - [`memory`]: cell buffers allocated only when the machine has the memory;
//! - [`pool`]: the thread pools that run the parallel step (the library's and rayon's);
//! - [`rose`]: `rose.csv`, the contact orientations in the `x–z` plane over time;
//! - [`sample`]: the loaded sample the benchmarks time;
//! - [`series`]: the columns of `series.csv` (one typed list) and its writer;
//! - [`stats`]: the median of measured values;
//! - [`summary`]: a run's `summary.txt`, and the run's name that titles its figures.
#![warn(missing_docs)]

pub mod continuum_cmd;
pub mod figure;
pub mod fit;
pub mod memory;
pub mod optim;
pub mod pool;
pub mod rose;
pub mod sample;
pub mod series;
pub mod stability;
pub mod stats;
pub mod summary;
pub mod vtk;
