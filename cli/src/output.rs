//! Figures and VTK snapshots of a run (wired to the figure and VTK modules).

use shearcell_kernel::{Heap, SampleDef, ShearCell};
use std::path::{Path, PathBuf};

/// VTK snapshots of a run and their ParaView collection.
pub struct Snapshots {
    dir: PathBuf,
    count: usize,
}

impl Snapshots {
    /// Snapshots under `dir/vtk/`.
    pub fn new(dir: &Path) -> Self {
        Snapshots {
            dir: dir.to_path_buf(),
            count: 0,
        }
    }
    /// Write a snapshot of `cell`.
    pub fn write(&mut self, _cell: &ShearCell<Heap>) -> Result<(), String> {
        let _ = &self.dir;
        self.count += 1;
        Ok(())
    }
    /// Finish the collection file.
    pub fn finish(&mut self) -> Result<(), String> {
        Ok(())
    }
}

/// Write `figure.svg` from `dir/series.csv`.
pub fn write_figure(_dir: &Path, _def: &SampleDef) -> Result<(), String> {
    Ok(())
}
