//! ParaView collection files (`.pvd`): `(time, part, file)` entries that open a series of
//! `.vtp` files as one time-dependent data set.

use super::xml::{escape, num};
use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// One data set of a [`PvdWriter`] collection.
#[derive(Clone, Debug, PartialEq)]
pub struct PvdEntry {
    /// Simulation time (s).
    pub time: f64,
    /// Part (block) number: data sets with the same time and different parts are shown
    /// together.
    pub part: u32,
    /// File, relative to the `.pvd` file's folder when it lies inside it.
    pub file: String,
}

/// Collects `(time, part, file)` entries and writes a ParaView `.pvd` collection.
///
/// [`PvdWriter::write`] rewrites the whole file each time, so calling it after every frame
/// keeps a readable collection even if the run stops early.
#[derive(Clone, Debug)]
pub struct PvdWriter {
    path: PathBuf,
    entries: Vec<PvdEntry>,
}

impl PvdWriter {
    /// A collection to be written at `path` (e.g. `out/particles.pvd`).
    pub fn new(path: impl Into<PathBuf>) -> Self {
        PvdWriter {
            path: path.into(),
            entries: Vec::new(),
        }
    }

    /// A collection `dir/particles.pvd`.
    pub fn in_dir(dir: &Path) -> Self {
        PvdWriter::new(dir.join("particles.pvd"))
    }

    /// Where the collection is written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Entries so far.
    pub fn entries(&self) -> &[PvdEntry] {
        &self.entries
    }

    /// Record `file` at `time` as part 0.
    pub fn add(&mut self, time: f64, file: &Path) {
        self.add_part(time, 0, file);
    }

    /// Record `file` at `time` as `part`. A file inside the collection's folder is stored
    /// relative to it, so the output folder can be moved.
    pub fn add_part(&mut self, time: f64, part: u32, file: &Path) {
        let dir = self.path.parent().unwrap_or(Path::new(""));
        let rel = if dir.as_os_str().is_empty() {
            file
        } else {
            file.strip_prefix(dir).unwrap_or(file)
        };
        let file = rel
            .to_string_lossy()
            .replace(std::path::MAIN_SEPARATOR, "/");
        self.entries.push(PvdEntry { time, part, file });
    }

    /// Write the collection file.
    pub fn write(&self) -> io::Result<()> {
        let mut out = String::new();
        out.push_str("<?xml version=\"1.0\"?>\n");
        out.push_str("<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n");
        out.push_str("  <Collection>\n");
        for e in &self.entries {
            out.push_str("    <DataSet timestep=\"");
            num(&mut out, e.time);
            let _ = writeln!(
                out,
                "\" group=\"\" part=\"{}\" file=\"{}\"/>",
                e.part,
                escape(&e.file)
            );
        }
        out.push_str("  </Collection>\n</VTKFile>\n");
        let mut w = BufWriter::new(File::create(&self.path)?);
        w.write_all(out.as_bytes())?;
        w.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::TempDir;
    use super::*;

    #[test]
    fn pvd_lists_the_entries_relative_to_its_folder() {
        let dir = TempDir::new("pvd");
        let mut pvd = PvdWriter::in_dir(&dir.0);
        assert_eq!(pvd.path(), dir.0.join("particles.pvd"));
        pvd.add(0.0, &dir.0.join("spheres_0000.vtp"));
        pvd.add_part(0.0, 1, &dir.0.join("frames/poly_0000.vtp"));
        pvd.add(0.1 + 0.2, Path::new("spheres_0001.vtp"));
        pvd.add(2.5e-7, Path::new("/elsewhere/a&b.vtp"));
        pvd.write().unwrap();
        let text = std::fs::read_to_string(dir.0.join("particles.pvd")).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        assert_eq!(doc.root_element().attribute("type"), Some("Collection"));
        let sets: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("DataSet"))
            .map(|n| {
                (
                    n.attribute("timestep").unwrap().parse::<f64>().unwrap(),
                    n.attribute("part").unwrap().to_owned(),
                    n.attribute("file").unwrap().to_owned(),
                )
            })
            .collect();
        assert_eq!(
            sets,
            [
                (0.0, "0".to_owned(), "spheres_0000.vtp".to_owned()),
                (0.0, "1".to_owned(), "frames/poly_0000.vtp".to_owned()),
                (0.1 + 0.2, "0".to_owned(), "spheres_0001.vtp".to_owned()),
                (2.5e-7, "0".to_owned(), "/elsewhere/a&b.vtp".to_owned()),
            ]
        );
        assert_eq!(pvd.entries().len(), 4);
        // Rewriting after more frames replaces the file.
        pvd.add(1.0, Path::new("spheres_0002.vtp"));
        pvd.write().unwrap();
        let text = std::fs::read_to_string(pvd.path()).unwrap();
        assert_eq!(text.matches("<DataSet ").count(), 5);
    }
}
