//! `rose.csv` of a run directory: the distribution of contact orientations in the `x–z`
//! plane ([`shearcell_kernel::fabric::Fabric::rose_xz`]) at every output time, which
//! `shearcell figure --rose-times` draws as rose diagrams (the paper's Fig. 3).
//!
//! Columns: `t` (s), `shear_strain` (1), then one column per bin, `rose_AAA` for the bin
//! starting at `AAA` degrees from `+x` towards `+z` (share of the contacts, dimensionless,
//! summing to 1 over the bins; empty when no contact is counted).

use crate::figure::{RoseDisc, Table};
use shearcell_kernel::fabric::{Fabric, ROSE_BIN_DEG, ROSE_BINS};
use std::path::Path;

/// File name of the orientation distribution in a run directory.
pub const ROSE_FILE: &str = "rose.csv";

/// Name of the column of bin `k`.
pub fn bin_column(k: usize) -> String {
    format!("rose_{:03}", (k as f64 * ROSE_BIN_DEG).round() as u32)
}

/// A CSV writer of `rose.csv`.
pub struct RoseWriter {
    inner: csv::Writer<std::fs::File>,
}

impl RoseWriter {
    /// Create `path` and write the header.
    pub fn create(path: &Path) -> Result<Self, String> {
        let mut inner = csv::Writer::from_path(path)
            .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        let mut header = vec!["t".to_owned(), "shear_strain".to_owned()];
        header.extend((0..ROSE_BINS).map(bin_column));
        inner.write_record(&header).map_err(|e| e.to_string())?;
        Ok(RoseWriter { inner })
    }

    /// Append to an existing `path` (a run resumed from its checkpoint): no header.
    pub fn append(path: &Path) -> Result<Self, String> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| format!("cannot append to {}: {e}", path.display()))?;
        Ok(RoseWriter {
            inner: csv::Writer::from_writer(file),
        })
    }

    /// Append the distribution of `fabric` at time `t` (s) and shear strain `strain`.
    pub fn write(&mut self, t: f64, strain: f64, fabric: &Fabric) -> Result<(), String> {
        let counted = fabric.rose_xz.iter().any(|s| *s > 0.0);
        let mut record = vec![format!("{t:.9e}"), format!("{strain:.9e}")];
        record.extend(fabric.rose_xz.iter().map(|s| {
            if counted {
                format!("{s:.6e}")
            } else {
                String::new()
            }
        }));
        self.inner.write_record(&record).map_err(|e| e.to_string())
    }

    /// Flush to disk.
    pub fn flush(&mut self) -> Result<(), String> {
        self.inner.flush().map_err(|e| e.to_string())
    }
}

/// The discs of `table` (a read `rose.csv`) at the rows nearest to each of `times`, s.
///
/// # Errors
/// A missing column, an empty table, or a chosen row without contacts.
pub fn discs_at(table: &Table, times: &[f64]) -> Result<Vec<RoseDisc>, String> {
    let column = |name: &str| {
        table
            .column(name)
            .ok_or_else(|| format!("{ROSE_FILE} has no column '{name}'"))
    };
    let t = column("t")?;
    let strain = column("shear_strain")?;
    let bins: Vec<&[f64]> = (0..ROSE_BINS)
        .map(|k| column(&bin_column(k)))
        .collect::<Result<_, _>>()?;
    if t.is_empty() {
        return Err(format!("{ROSE_FILE} has no rows"));
    }
    times
        .iter()
        .map(|&want| {
            let row = (0..t.len())
                .min_by(|&a, &b| (t[a] - want).abs().total_cmp(&(t[b] - want).abs()))
                .expect("not empty");
            let shares: Vec<f64> = bins.iter().map(|b| b[row]).collect();
            if shares.iter().any(|s| !s.is_finite()) {
                return Err(format!(
                    "{ROSE_FILE}: no contacts at t = {:.3} s (nearest to {want} s)",
                    t[row]
                ));
            }
            Ok(RoseDisc {
                label: format!("t = {:.2} s, shear strain {:.3}", t[row], strain[row]),
                shares,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use shearcell_kernel::fabric::FabricSum;

    #[test]
    fn a_written_distribution_reads_back_at_the_nearest_time() {
        let mut s = FabricSum::new();
        s.add(glam::DVec3::X, 1.0);
        s.add(glam::DVec3::new(1.0, 0.0, 1.0), 1.0);
        let fabric = s.finish();
        let dir = std::env::temp_dir().join(format!("shearcell-rose-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(ROSE_FILE);
        let mut w = RoseWriter::create(&path).unwrap();
        w.write(2.99, 0.0, &Fabric::EMPTY).unwrap();
        w.write(3.5, 0.05, &fabric).unwrap();
        w.flush().unwrap();
        let table = Table::from_csv(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(bin_column(4), "rose_040");
        let discs = discs_at(&table, &[3.4]).unwrap();
        assert_eq!(discs[0].shares[0], 0.5);
        assert_eq!(discs[0].shares[4], 0.5);
        assert!(discs[0].label.contains("t = 3.50 s"));
        let err = discs_at(&table, &[2.9]).unwrap_err();
        assert!(err.contains("no contacts"), "{err}");
    }
}
