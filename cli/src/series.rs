//! The columns of `series.csv`, written by `shearcell run` (one row per output interval) and
//! read by `shearcell figure`, `continuum --dem`, `fit` and, straight from the measurement,
//! `accuracy`: **one** typed list, [`Column`], with each column's name, unit, meaning and
//! how its value is computed from a [`RowSource`].
//!
//! Conventions of every column: stresses in Pa and strain rates in 1/s, **compression
//! positive**; directions in degrees from `+x` towards `+z` in the `x–z` plane, in `[0, 180)`;
//! an empty cell where a quantity is undefined (NaN in memory). Numbers are written
//! `{:.9e}` (ten significant digits).

use crate::figure::Table;
use glam::DMat3;
use shearcell_kernel::math::{entry, major_principal_angle_deg};
use shearcell_kernel::measure::Measurement;
use std::path::Path;

/// File name of the time series in a run directory.
pub const SERIES_FILE: &str = "series.csv";

/// What one row of `series.csv` is computed from.
#[derive(Clone, Copy, Debug)]
pub struct RowSource<'a> {
    /// The kernel's measurement of the central region.
    pub measurement: &'a Measurement,
    /// Strain rate of the region from displacements over the output interval (1/s,
    /// compression positive); `None` for the first row, or when the region is too small.
    pub interval_strain_rate: Option<DMat3>,
    /// Protocol stage ([`shearcell_kernel::Stage`] as a number).
    pub stage: u32,
    /// Shear strain since shear start (relative wall displacement / gap).
    pub shear_strain: f64,
    /// K0 recorded at shear start, once it is.
    pub k0: Option<f64>,
}

impl RowSource<'_> {
    /// Stress entry `(r, c)`, Pa.
    fn stress(&self, r: usize, c: usize) -> f64 {
        self.measurement.stress_entry(r, c)
    }

    /// Symmetric part of the stress entry `(r, c)`, Pa.
    fn stress_sym(&self, r: usize, c: usize) -> f64 {
        0.5 * (self.stress(r, c) + self.stress(c, r))
    }

    /// Entry `(r, c)` of the interval strain rate, 1/s (NaN without one).
    fn rate(&self, r: usize, c: usize) -> f64 {
        self.interval_strain_rate
            .map_or(f64::NAN, |t| entry(&t, r, c))
    }

    /// Entry `(r, c)` of the contact-normal fabric (NaN without contacts).
    fn fabric(&self, r: usize, c: usize) -> f64 {
        let f = &self.measurement.fabric;
        if f.contacts > 0 {
            entry(&f.normals, r, c)
        } else {
            f64::NAN
        }
    }

    /// Entry `(r, c)` of the force-weighted fabric (NaN when no contact carries force).
    fn force_fabric(&self, r: usize, c: usize) -> f64 {
        let t = &self.measurement.fabric.force_weighted;
        if *t == DMat3::ZERO {
            f64::NAN
        } else {
            entry(t, r, c)
        }
    }

    /// Major principal direction in the `x–z` plane of the fabric (or of the force-weighted
    /// one), degrees in `[0, 180)` (NaN when undefined).
    fn fabric_angle(&self, force_weighted: bool) -> f64 {
        let (xx, zz, xz) = if force_weighted {
            (
                self.force_fabric(0, 0),
                self.force_fabric(2, 2),
                self.force_fabric(0, 2),
            )
        } else {
            (self.fabric(0, 0), self.fabric(2, 2), self.fabric(0, 2))
        };
        major_principal_angle_deg(xx, zz, xz).unwrap_or(f64::NAN)
    }

    /// Major principal direction of the interval strain rate, degrees (NaN without one).
    fn rate_angle(&self) -> f64 {
        self.interval_strain_rate
            .and_then(|t| {
                major_principal_angle_deg(entry(&t, 0, 0), entry(&t, 2, 2), entry(&t, 0, 2))
            })
            .unwrap_or(f64::NAN)
    }
}

/// Defines [`Column`] from one list: variant, CSV name, unit, description, value.
macro_rules! series_columns {
    ($( $variant:ident = $name:literal, $unit:literal, $description:literal, |$src:ident| $value:expr; )*) => {
        /// A column of `series.csv`, in file order ([`Column::ALL`]).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Column {
            $(
                #[doc = concat!("`", $name, "` (", $unit, "): ", $description, ".")]
                $variant,
            )*
        }

        impl Column {
            /// Every column, in the order of the file.
            pub const ALL: &'static [Column] = &[$(Column::$variant),*];

            /// Name in the CSV header.
            pub const fn name(self) -> &'static str {
                match self { $(Column::$variant => $name,)* }
            }

            /// Unit (`1`: dimensionless, `deg`: degrees, `count`: a number of things).
            pub const fn unit(self) -> &'static str {
                match self { $(Column::$variant => $unit,)* }
            }

            /// What the column holds.
            pub const fn description(self) -> &'static str {
                match self { $(Column::$variant => $description,)* }
            }

            /// Its value in the row of `source` (NaN: undefined, an empty cell).
            pub fn value(self, source: &RowSource<'_>) -> f64 {
                match self { $(Column::$variant => { let $src = source; $value })* }
            }
        }
    };
}

series_columns! {
    Time = "t", "s", "simulated time",
        |r| r.measurement.time;
    Stage = "stage", "1", "protocol stage: 0 approach, 1 compression, 2 shear",
        |r| f64::from(r.stage);
    ShearStrain = "shear_strain", "1", "shear strain since shear start, relative wall displacement in x over the gap",
        |r| r.shear_strain;
    Gap = "gap", "m", "distance between the bottom and top walls",
        |r| r.measurement.gap;
    SigmaXx = "sigma_xx", "Pa", "stress σxx of the central measurement sphere",
        |r| r.stress(0, 0);
    SigmaYy = "sigma_yy", "Pa", "stress σyy of the measurement sphere",
        |r| r.stress(1, 1);
    SigmaZz = "sigma_zz", "Pa", "stress σzz of the measurement sphere",
        |r| r.stress(2, 2);
    SigmaXy = "sigma_xy", "Pa", "shear stress σxy (symmetric part) of the measurement sphere",
        |r| r.stress_sym(0, 1);
    SigmaXz = "sigma_xz", "Pa", "shear stress σxz (symmetric part) of the measurement sphere",
        |r| r.stress_sym(0, 2);
    SigmaYz = "sigma_yz", "Pa", "shear stress σyz (symmetric part) of the measurement sphere",
        |r| r.stress_sym(1, 2);
    MeanStress = "mean_stress", "Pa", "mean stress tr(σ)/3 of the measurement sphere",
        |r| r.measurement.mean_stress;
    StrainRateXx = "strain_rate_xx", "1/s", "strain rate ε̇xx from displacements over the output interval",
        |r| r.rate(0, 0);
    StrainRateYy = "strain_rate_yy", "1/s", "strain rate ε̇yy over the output interval",
        |r| r.rate(1, 1);
    StrainRateZz = "strain_rate_zz", "1/s", "strain rate ε̇zz over the output interval",
        |r| r.rate(2, 2);
    StrainRateXz = "strain_rate_xz", "1/s", "strain rate ε̇xz over the output interval",
        |r| r.rate(0, 2);
    AngleStressDeg = "angle_stress_deg", "deg", "major principal stress direction",
        |r| r.measurement.angle_stress_deg.unwrap_or(f64::NAN);
    AngleStrainRateDeg = "angle_strain_rate_deg", "deg", "major principal strain-rate direction over the output interval",
        |r| r.rate_angle();
    AngleStrainRateInstantDeg = "angle_strain_rate_instant_deg", "deg", "major principal direction of the instantaneous strain rate (eq. 3)",
        |r| r.measurement.angle_strain_rate_deg.unwrap_or(f64::NAN);
    RatioXxZz = "ratio_xx_zz", "1", "stress ratio σxx/σzz",
        |r| r.measurement.ratio_xx_zz;
    RatioYyZz = "ratio_yy_zz", "1", "stress ratio σyy/σzz",
        |r| r.measurement.ratio_yy_zz;
    RatioXzZz = "ratio_xz_zz", "1", "stress ratio σxz/σzz",
        |r| r.measurement.ratio_xz_zz;
    K0 = "k0", "1", "K0, σxx/σzz recorded at shear start (empty before)",
        |r| r.k0.unwrap_or(f64::NAN);
    SolidFractionRegion = "solid_fraction_region", "1", "solid volume fraction of the measurement sphere (particles whose centre is in it)",
        |r| r.measurement.solid_fraction_region;
    SolidFractionCell = "solid_fraction_cell", "1", "solid volume fraction of the whole cell (all particles over the gap volume)",
        |r| r.measurement.solid_fraction_cell;
    InertialNumber = "inertial_number", "1", "inertial number γ̇ d √(ρ_s/p) with the walls' shear rate, the mean volume-equivalent diameter, the particle (solid) density and the mean stress (docs/accuracy.md)",
        |r| r.measurement.inertial_number;
    InertialNumberBulk = "inertial_number_bulk", "1", "inertial number γ̇ d √(ρ_b/p) with eq. 1's bulk density ρ_b = η ρ_s (η of the measurement sphere), otherwise as inertial_number",
        |r| r.measurement.inertial_number_bulk;
    ShearRate = "shear_rate", "1/s", "nominal shear rate, relative wall speed in x over the gap",
        |r| r.measurement.shear_rate;
    WallSigmaTop = "wall_sigma_top", "Pa", "normal stress on the top wall",
        |r| r.measurement.wall_sigma_top;
    WallSigmaBottom = "wall_sigma_bottom", "Pa", "normal stress on the bottom wall",
        |r| r.measurement.wall_sigma_bottom;
    WallTauTop = "wall_tau_top", "Pa", "shear stress on the top wall, with the sign of σxz",
        |r| r.measurement.wall_tau_top;
    WallTauBottom = "wall_tau_bottom", "Pa", "shear stress on the bottom wall, with the sign of σxz",
        |r| r.measurement.wall_tau_bottom;
    ContactsPerParticle = "contacts_per_particle", "1", "particle–particle contacts per particle (each counted on both)",
        |r| r.measurement.contacts_per_particle;
    MeanOverlapRatio = "mean_overlap_ratio", "1", "mean overlap of particle–particle contacts over the pair's mean diameter",
        |r| r.measurement.mean_overlap_ratio;
    MaxOverlapRatio = "max_overlap_ratio", "1", "largest overlap over the pair's mean diameter",
        |r| r.measurement.max_overlap_ratio;
    KineticEnergy = "kinetic_energy", "J", "translational plus rotational kinetic energy of the particles",
        |r| r.measurement.kinetic_energy;
    ParticlesInRegion = "particles_in_region", "count", "particles whose centre lies in the measurement sphere",
        |r| r.measurement.particles_in_region as f64;
    FabricContacts = "fabric_contacts", "count", "particle–particle contacts of the fabric (at least one particle centre in the measurement sphere)",
        |r| r.measurement.fabric.contacts as f64;
    FabricXx = "fabric_xx", "1", "fabric tensor of contact normals ⟨n⊗n⟩, entry xx (trace 1, isotropic 1/3)",
        |r| r.fabric(0, 0);
    FabricYy = "fabric_yy", "1", "fabric tensor of contact normals, entry yy",
        |r| r.fabric(1, 1);
    FabricZz = "fabric_zz", "1", "fabric tensor of contact normals, entry zz",
        |r| r.fabric(2, 2);
    FabricXy = "fabric_xy", "1", "fabric tensor of contact normals, entry xy",
        |r| r.fabric(0, 1);
    FabricXz = "fabric_xz", "1", "fabric tensor of contact normals, entry xz",
        |r| r.fabric(0, 2);
    FabricYz = "fabric_yz", "1", "fabric tensor of contact normals, entry yz",
        |r| r.fabric(1, 2);
    AngleFabricDeg = "angle_fabric_deg", "deg", "major principal direction of the contact-normal fabric in the x–z plane",
        |r| r.fabric_angle(false);
    ForceFabricXx = "force_fabric_xx", "1", "normal-force-weighted fabric Σ f_n n⊗n / Σ f_n, entry xx (trace 1)",
        |r| r.force_fabric(0, 0);
    ForceFabricYy = "force_fabric_yy", "1", "force-weighted fabric, entry yy",
        |r| r.force_fabric(1, 1);
    ForceFabricZz = "force_fabric_zz", "1", "force-weighted fabric, entry zz",
        |r| r.force_fabric(2, 2);
    ForceFabricXy = "force_fabric_xy", "1", "force-weighted fabric, entry xy",
        |r| r.force_fabric(0, 1);
    ForceFabricXz = "force_fabric_xz", "1", "force-weighted fabric, entry xz",
        |r| r.force_fabric(0, 2);
    ForceFabricYz = "force_fabric_yz", "1", "force-weighted fabric, entry yz",
        |r| r.force_fabric(1, 2);
    AngleForceFabricDeg = "angle_force_fabric_deg", "deg", "major principal direction of the force-weighted fabric in the x–z plane",
        |r| r.fabric_angle(true);
}

impl Column {
    /// The column called `name` in the header, if it is one of these.
    pub fn from_name(name: &str) -> Option<Column> {
        Column::ALL.iter().copied().find(|c| c.name() == name)
    }

    /// Its values in a table read from a series, if the table has it.
    pub fn read(self, table: &Table) -> Option<&[f64]> {
        table.column(self.name())
    }

    /// Its values in a table read from a series.
    ///
    /// # Errors
    /// A missing column: "DEM series has no column 'NAME' (needed for WHAT)".
    pub fn require<'a>(self, table: &'a Table, what: &str) -> Result<&'a [f64], String> {
        self.read(table).ok_or_else(|| {
            format!(
                "DEM series has no column '{}' (needed for {what})",
                self.name()
            )
        })
    }
}

/// The row of `source`: [`Column::value`] of every column, in file order.
pub fn row(source: &RowSource<'_>) -> Vec<f64> {
    Column::ALL.iter().map(|c| c.value(source)).collect()
}

/// A field as written: `{:.9e}`, empty for NaN or infinite.
fn field(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.9e}")
    } else {
        String::new()
    }
}

/// A CSV writer of `series.csv`: the header of [`Column::ALL`], then [`row`]s.
pub struct SeriesWriter {
    inner: csv::Writer<std::fs::File>,
}

impl SeriesWriter {
    /// Create `path` and write the header.
    pub fn create(path: &Path) -> Result<Self, String> {
        let mut inner = csv::Writer::from_path(path)
            .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        inner
            .write_record(Column::ALL.iter().map(|c| c.name()))
            .map_err(|e| e.to_string())?;
        Ok(SeriesWriter { inner })
    }

    /// Append to an existing `path` (a run resumed from its checkpoint): no header.
    pub fn append(path: &Path) -> Result<Self, String> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| format!("cannot append to {}: {e}", path.display()))?;
        Ok(SeriesWriter {
            inner: csv::Writer::from_writer(file),
        })
    }

    /// Append the row of `source`.
    pub fn write(&mut self, source: &RowSource<'_>) -> Result<(), String> {
        self.inner
            .write_record(row(source).into_iter().map(field))
            .map_err(|e| e.to_string())
    }

    /// Flush to disk.
    pub fn flush(&mut self) -> Result<(), String> {
        self.inner.flush().map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// Contacts along x (two), z (one) and at 45° in x–z (one), each carrying 1 N.
    fn fabric() -> shearcell_kernel::fabric::Fabric {
        let mut s = shearcell_kernel::fabric::FabricSum::new();
        for n in [DVec3::X, -DVec3::X, DVec3::Z, DVec3::new(1.0, 0.0, 1.0)] {
            s.add(n, 1.0);
        }
        s.finish()
    }

    fn measurement() -> Measurement {
        Measurement {
            time: 3.25,
            stress: DMat3::from_cols(
                DVec3::new(6.0e3, 10.0, 1.1e3),
                DVec3::new(30.0, 6.5e3, -4.0),
                DVec3::new(0.9e3, 2.0, 5.0e3),
            ),
            strain_rate: None,
            particles_in_region: 812,
            solid_fraction_region: 0.612,
            solid_fraction_cell: 0.598,
            angle_stress_deg: Some(37.5),
            angle_strain_rate_deg: None,
            mean_stress: 5.833e3,
            ratio_xx_zz: 1.2,
            ratio_yy_zz: 1.3,
            ratio_xz_zz: 0.2,
            inertial_number: 2.6e-4,
            inertial_number_bulk: 2.6e-4 * 0.612f64.sqrt(),
            shear_rate: 0.1,
            wall_sigma_top: 5.1e3,
            wall_sigma_bottom: 5.0e3,
            wall_tau_top: 1.0e3,
            wall_tau_bottom: 0.98e3,
            contacts_per_particle: 5.9,
            mean_overlap_ratio: 1.3e-3,
            max_overlap_ratio: 1.6e-2,
            kinetic_energy: 2.5e-7,
            gap: 0.081,
            fabric: fabric(),
        }
    }

    #[test]
    fn names_are_unique_and_every_column_is_documented() {
        for (i, a) in Column::ALL.iter().enumerate() {
            assert_eq!(Column::from_name(a.name()), Some(*a));
            assert!(!a.unit().is_empty() && !a.description().is_empty(), "{a:?}");
            assert!(Column::ALL[i + 1..].iter().all(|b| b.name() != a.name()));
        }
        assert_eq!(Column::ALL.len(), 51);
        assert_eq!(Column::ALL[0], Column::Time);
        assert_eq!(Column::from_name("nope"), None);
    }

    #[test]
    fn a_written_row_reads_back_by_column() {
        let m = measurement();
        let rate = DMat3::from_cols(
            DVec3::new(-0.02, 0.0, 0.05),
            DVec3::ZERO,
            DVec3::new(0.05, 0.0, 0.02),
        );
        let with_rate = RowSource {
            measurement: &m,
            interval_strain_rate: Some(rate),
            stage: 2,
            shear_strain: 0.025,
            k0: Some(1.21),
        };
        let first = RowSource {
            interval_strain_rate: None,
            k0: None,
            stage: 1,
            ..with_rate
        };
        let dir = std::env::temp_dir().join(format!("shearcell-series-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("series.csv");
        let mut w = SeriesWriter::create(&path).unwrap();
        w.write(&first).unwrap();
        w.write(&with_rate).unwrap();
        w.flush().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let header = text.lines().next().unwrap();
        let names: Vec<&str> = Column::ALL.iter().map(|c| c.name()).collect();
        assert_eq!(header, names.join(","));
        let table = Table::from_csv(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(table.n_rows(), 2);
        let at = |c: Column, i: usize| table.column(c.name()).unwrap()[i];
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
        assert!(close(at(Column::Time, 1), 3.25));
        assert_eq!(at(Column::Stage, 0), 1.0);
        assert!(close(at(Column::SigmaXz, 1), 1.0e3)); // (1.1e3 + 0.9e3) / 2
        assert!(close(at(Column::SigmaYz, 1), -1.0));
        assert!(close(at(Column::StrainRateXz, 1), 0.05));
        // Before a strain rate and a K0 exist, their cells are empty.
        for c in [Column::StrainRateXx, Column::AngleStrainRateDeg, Column::K0] {
            assert!(at(c, 0).is_nan(), "{c:?}");
        }
        assert!(at(Column::AngleStrainRateInstantDeg, 1).is_nan());
        // ε̇ = [[-0.02, 0.05], [0.05, 0.02]]: the major axis at ½ atan2(2 ε̇xz, ε̇xx − ε̇zz).
        let expected = 0.5 * 0.1f64.atan2(-0.04).to_degrees();
        assert!(
            (at(Column::AngleStrainRateDeg, 1) - expected).abs() < 1e-7,
            "{expected}"
        );
        assert!(close(at(Column::K0, 1), 1.21));
        assert_eq!(at(Column::ParticlesInRegion, 1), 812.0);
        // Fabric: ⟨n⊗n⟩ of x, x, z and (x + z)/√2.
        assert_eq!(at(Column::FabricContacts, 1), 4.0);
        assert!(close(at(Column::FabricXx, 1), (2.0 + 0.5) / 4.0));
        assert!(close(at(Column::FabricZz, 1), (1.0 + 0.5) / 4.0));
        assert!(close(at(Column::FabricXz, 1), 0.5 / 4.0));
        assert!(at(Column::FabricYy, 1).abs() < 1e-12);
        let fabric_angle = 0.5 * (0.25f64).atan2(0.25).to_degrees();
        assert!((at(Column::AngleFabricDeg, 1) - fabric_angle).abs() < 1e-7);
        assert!(close(at(Column::ForceFabricXx, 1), at(Column::FabricXx, 1)));
        assert!(close(
            at(Column::InertialNumberBulk, 1),
            2.6e-4 * 0.612f64.sqrt()
        ));
    }
}
