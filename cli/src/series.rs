//! The columns of `series.csv`: one row per output interval, every measurement of the kernel.
//! Stresses in Pa and strain rates in 1/s, compression positive; angles in degrees from `x`.

use glam::DMat3;
use shearcell_kernel::math::entry;
use shearcell_kernel::measure::Measurement;

/// Column names, in order.
pub const COLUMNS: &[&str] = &[
    "t",
    "stage",
    "shear_strain",
    "gap",
    "sigma_xx",
    "sigma_yy",
    "sigma_zz",
    "sigma_xy",
    "sigma_xz",
    "sigma_yz",
    "mean_stress",
    "strain_rate_xx",
    "strain_rate_yy",
    "strain_rate_zz",
    "strain_rate_xz",
    "angle_stress_deg",
    "angle_strain_rate_deg",
    "angle_strain_rate_instant_deg",
    "ratio_xx_zz",
    "ratio_yy_zz",
    "ratio_xz_zz",
    "k0",
    "solid_fraction_region",
    "solid_fraction_cell",
    "inertial_number",
    "shear_rate",
    "wall_sigma_top",
    "wall_sigma_bottom",
    "wall_tau_top",
    "wall_tau_bottom",
    "contacts_per_particle",
    "mean_overlap_ratio",
    "max_overlap_ratio",
    "kinetic_energy",
    "particles_in_region",
];

/// One row of values for `m`; `NaN` where a quantity is undefined (written as an empty
/// cell). `interval_strain_rate` is the strain rate from displacements over the output
/// interval; the strain-rate columns and direction use it (the instantaneous direction has
/// its own column).
pub fn row(
    m: &Measurement,
    interval_strain_rate: Option<DMat3>,
    stage: u32,
    shear_strain: f64,
    k0: Option<f64>,
) -> Vec<f64> {
    let s = |r, c| m.stress_entry(r, c);
    let sym = |r, c| 0.5 * (s(r, c) + s(c, r));
    let e = |r, c| interval_strain_rate.map_or(f64::NAN, |t| entry(&t, r, c));
    let angle = interval_strain_rate.and_then(|t| {
        shearcell_kernel::math::major_principal_angle_deg(
            entry(&t, 0, 0),
            entry(&t, 2, 2),
            entry(&t, 0, 2),
        )
    });
    vec![
        m.time,
        stage as f64,
        shear_strain,
        m.gap,
        s(0, 0),
        s(1, 1),
        s(2, 2),
        sym(0, 1),
        sym(0, 2),
        sym(1, 2),
        m.mean_stress,
        e(0, 0),
        e(1, 1),
        e(2, 2),
        e(0, 2),
        m.angle_stress_deg.unwrap_or(f64::NAN),
        angle.unwrap_or(f64::NAN),
        m.angle_strain_rate_deg.unwrap_or(f64::NAN),
        m.ratio_xx_zz,
        m.ratio_yy_zz,
        m.ratio_xz_zz,
        k0.unwrap_or(f64::NAN),
        m.solid_fraction_region,
        m.solid_fraction_cell,
        m.inertial_number,
        m.shear_rate,
        m.wall_sigma_top,
        m.wall_sigma_bottom,
        m.wall_tau_top,
        m.wall_tau_bottom,
        m.contacts_per_particle,
        m.mean_overlap_ratio,
        m.max_overlap_ratio,
        m.kinetic_energy,
        m.particles_in_region as f64,
    ]
}

/// A CSV writer of rows with the header [`COLUMNS`].
pub struct SeriesWriter {
    inner: csv::Writer<std::fs::File>,
}

impl SeriesWriter {
    /// Create `path` and write the header.
    pub fn create(path: &std::path::Path) -> Result<Self, String> {
        let mut inner = csv::Writer::from_path(path)
            .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        inner.write_record(COLUMNS).map_err(|e| e.to_string())?;
        Ok(SeriesWriter { inner })
    }

    /// Append a row (NaN becomes an empty field).
    pub fn write(&mut self, values: &[f64]) -> Result<(), String> {
        debug_assert_eq!(values.len(), COLUMNS.len());
        let fields: Vec<String> = values
            .iter()
            .map(|v| {
                if v.is_finite() {
                    format!("{v:.9e}")
                } else {
                    String::new()
                }
            })
            .collect();
        self.inner
            .write_record(&fields)
            .map_err(|e| e.to_string())?;
        Ok(())
    }

    /// Flush to disk.
    pub fn flush(&mut self) -> Result<(), String> {
        self.inner.flush().map_err(|e| e.to_string())
    }
}
