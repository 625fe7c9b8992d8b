//! What the fit compares: the DEM curves resampled to common times, the model's curves there,
//! and the weighted residuals between them.

use crate::continuum_cmd as cc;
use crate::figure::Table;
use crate::series::Column;
use shearcell_kernel::continuum::{ContinuumCell, ContinuumMeasurement, ContinuumParams};

/// The compared quantities, in the order of [`Target::values`], [`SCALES`] and `--weights`.
pub const QUANTITIES: [&str; 4] = [
    "ratio_xz_zz",
    "sigma_zz",
    "solid_fraction",
    "angle_stress_deg",
];

/// DEM columns of the [`QUANTITIES`].
pub const DEM_COLUMNS: [Column; 4] = [
    Column::RatioXzZz,
    Column::SigmaZz,
    Column::SolidFractionRegion,
    Column::AngleStressDeg,
];

/// Residual scales of the [`QUANTITIES`]: σxz/σzz, σzz as a fraction of the load, η, degrees.
pub const SCALES: [f64; 4] = [0.1, 0.1, 0.01, 10.0];

/// Difference of two axial directions in degrees, in `[−90, 90)`.
pub fn angle_difference(a: f64, b: f64) -> f64 {
    (a - b + 90.0).rem_euclid(180.0) - 90.0
}

/// Linear interpolation of `(t, y)` at `s` (`t` increasing); `angle`: `y` is an axial
/// direction in degrees. NaN outside the range or next to a missing value.
fn interpolate(t: &[f64], y: &[f64], s: f64, angle: bool) -> f64 {
    let k = t.partition_point(|&v| v <= s);
    if k == 0 {
        return f64::NAN;
    }
    if k == t.len() {
        return if t[k - 1] == s { y[k - 1] } else { f64::NAN };
    }
    let (t0, t1, y0, y1) = (t[k - 1], t[k], y[k - 1], y[k]);
    if !(y0.is_finite() && y1.is_finite() && t1 > t0) {
        return if s == t0 { y0 } else { f64::NAN };
    }
    let w = (s - t0) / (t1 - t0);
    if angle {
        (y0 + w * angle_difference(y1, y0)).rem_euclid(180.0)
    } else {
        y0 + w * (y1 - y0)
    }
}

/// The DEM curves on the common times of the fit window.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// Common times, s.
    pub times: Vec<f64>,
    /// DEM values of the [`QUANTITIES`] at `times` (NaN: none).
    pub values: [Vec<f64>; 4],
    /// Load normalising σzz, Pa.
    pub load: f64,
    /// Weights of the [`QUANTITIES`].
    pub weights: [f64; 4],
}

impl Target {
    /// Resample `table` to `samples` equally spaced times from `t0` to `t1`.
    ///
    /// # Errors
    /// A missing column, a window without DEM data, or bad numbers, in one line.
    pub fn from_table(
        table: &Table,
        t0: f64,
        t1: f64,
        samples: usize,
        load: f64,
        weights: [f64; 4],
    ) -> Result<Target, String> {
        if samples < 2 {
            return Err("--samples must be at least 2".into());
        }
        if t1.partial_cmp(&t0) != Some(std::cmp::Ordering::Greater) {
            return Err(format!("empty fit window: {t0} s to {t1} s"));
        }
        if !(load > 0.0 && load.is_finite()) {
            return Err(format!("the load {load} Pa must be positive"));
        }
        let t = Column::Time.require(table, "the fit")?;
        if t.windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(format!(
                "DEM series: the times in column '{}' do not increase",
                Column::Time.name()
            ));
        }
        let times: Vec<f64> = (0..samples)
            .map(|i| {
                if i + 1 == samples {
                    t1
                } else {
                    t0 + (t1 - t0) * i as f64 / (samples - 1) as f64
                }
            })
            .collect();
        let mut values: [Vec<f64>; 4] = Default::default();
        for (k, column) in DEM_COLUMNS.iter().enumerate() {
            let y = column.require(table, "the fit")?;
            values[k] = times
                .iter()
                .map(|&s| interpolate(t, y, s, k == 3))
                .collect();
            if weights[k] > 0.0 && values[k].iter().all(|v| !v.is_finite()) {
                return Err(format!(
                    "DEM series: no value of '{}' in the fit window {t0} s to {t1} s",
                    column.name()
                ));
            }
        }
        Ok(Target {
            times,
            values,
            load,
            weights,
        })
    }

    fn scale(&self, k: usize) -> f64 {
        if k == 1 {
            SCALES[1] * self.load
        } else {
            SCALES[k]
        }
    }

    fn difference(&self, k: usize, model: f64, dem: f64) -> f64 {
        if k == 3 {
            angle_difference(model, dem)
        } else {
            model - dem
        }
    }

    /// Residual vector `√(w_q / N_q) · Δ_qi / s_q` (0 where either value is missing), so that
    /// its squared norm is the cost.
    pub fn residuals(&self, model: &[Vec<f64>; 4]) -> Vec<f64> {
        let mut r = Vec::with_capacity(4 * self.times.len());
        for (k, curve) in model.iter().enumerate() {
            let n = self.values[k]
                .iter()
                .filter(|v| v.is_finite())
                .count()
                .max(1);
            let f = (self.weights[k] / n as f64).sqrt() / self.scale(k);
            for (i, &d) in self.values[k].iter().enumerate() {
                let m = curve[i];
                r.push(if d.is_finite() && m.is_finite() {
                    f * self.difference(k, m, d)
                } else {
                    0.0
                });
            }
        }
        r
    }

    /// RMS differences of the [`QUANTITIES`] in their units (σzz in Pa, direction in degrees).
    pub fn rms(&self, model: &[Vec<f64>; 4]) -> [f64; 4] {
        let mut out = [0.0; 4];
        for (k, o) in out.iter_mut().enumerate() {
            let (mut s, mut n) = (0.0, 0usize);
            for (i, &d) in self.values[k].iter().enumerate() {
                let m = model[k][i];
                if d.is_finite() && m.is_finite() {
                    s += self.difference(k, m, d).powi(2);
                    n += 1;
                }
            }
            *o = if n > 0 {
                (s / n as f64).sqrt()
            } else {
                f64::NAN
            };
        }
        out
    }

    /// The model's [`QUANTITIES`] at the common times, from a run of `p` with steps of `dt`
    /// (interpolated between steps).
    ///
    /// # Errors
    /// Invalid parameters or a failed step.
    pub fn model_curves(&self, p: &ContinuumParams, dt: f64) -> Result<[Vec<f64>; 4], String> {
        let t_end = *self.times.last().expect("at least two times");
        let steps = cc::step_count(t_end, dt);
        let n = steps as usize + 1;
        let mut t = Vec::with_capacity(n);
        let mut q: [Vec<f64>; 4] = Default::default();
        let mut push = |m: &ContinuumMeasurement| {
            t.push(m.time);
            q[0].push(m.stress_ratio.unwrap_or(f64::NAN));
            q[1].push(m.sigma_zz);
            q[2].push(m.eta);
            q[3].push(m.principal_stress_angle_deg.unwrap_or(f64::NAN));
        };
        let first = ContinuumCell::new_heap(*p).map_err(|e| format!("continuum: {e}"))?;
        push(&first.measure());
        drop(first);
        cc::run_model(p, dt, steps, |cell, _| push(&cell.measure()))?;
        let mut out: [Vec<f64>; 4] = Default::default();
        for k in 0..4 {
            out[k] = self
                .times
                .iter()
                .map(|&s| interpolate(&t, &q[k], s.min(t[t.len() - 1]), k == 3))
                .collect();
        }
        Ok(out)
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    #[test]
    fn directions_differ_modulo_180_degrees() {
        assert_eq!(angle_difference(10.0, 170.0), 20.0);
        assert_eq!(angle_difference(170.0, 10.0), -20.0);
        assert_eq!(angle_difference(45.0, 40.0), 5.0);
        assert_eq!(angle_difference(0.0, 90.0), -90.0);
        // Interpolating across 0°/180° goes the short way.
        let t = [0.0, 1.0];
        assert!((interpolate(&t, &[170.0, 10.0], 0.5, true) - 0.0).abs() < 1e-12);
        assert!((interpolate(&t, &[170.0, 10.0], 0.25, true) - 175.0).abs() < 1e-12);
        assert_eq!(interpolate(&t, &[170.0, 10.0], 0.5, false), 90.0);
        // Outside the range, or next to a gap: no value.
        assert!(interpolate(&t, &[1.0, 2.0], 1.5, false).is_nan());
        assert!(interpolate(&t, &[1.0, 2.0], -0.5, false).is_nan());
        assert!(interpolate(&t, &[1.0, f64::NAN], 0.5, false).is_nan());
        assert_eq!(interpolate(&t, &[1.0, 2.0], 1.0, false), 2.0);
    }

    /// A target of smooth curves, with a gap in the direction before 0.5 s.
    pub(in crate::fit) fn target() -> Target {
        let t: Vec<f64> = (0..=40).map(|i| i as f64 * 0.05).collect();
        let f = |g: fn(f64) -> f64| t.iter().map(|&s| g(s)).collect::<Vec<_>>();
        let table = Table::from_columns(vec![
            (Column::Time.name(), t.clone()),
            (Column::RatioXzZz.name(), f(|s| 0.4 * s / (1.0 + s))),
            (Column::SigmaZz.name(), f(|s| 5000.0 + 100.0 * s)),
            (Column::SolidFractionRegion.name(), f(|s| 0.6 - 0.01 * s)),
            (
                Column::AngleStressDeg.name(),
                f(|s| if s < 0.5 { f64::NAN } else { 40.0 }),
            ),
        ])
        .unwrap();
        Target::from_table(&table, 0.0, 2.0, 21, 5000.0, [1.0, 2.0, 1.0, 0.5]).unwrap()
    }

    #[test]
    fn the_cost_is_the_weighted_mean_square_in_scale_units() {
        let tg = target();
        assert_eq!(tg.times.len(), 21);
        assert_eq!((tg.times[0], tg.times[20]), (0.0, 2.0));
        // The DEM itself: zero residual.
        let same = tg.values.clone();
        assert!(tg.residuals(&same).iter().all(|&r| r == 0.0));
        // Offsets of one scale in every quantity: cost = Σ w = 4.5, whatever the gaps.
        let mut off = tg.values.clone();
        for (k, d) in [0.1, 500.0, 0.01, 10.0].iter().enumerate() {
            off[k].iter_mut().for_each(|v| *v += d);
        }
        let cost: f64 = tg.residuals(&off).iter().map(|r| r * r).sum();
        assert!((cost - 4.5).abs() < 1e-12, "{cost}");
        let rms = tg.rms(&off);
        assert!((rms[1] - 500.0).abs() < 1e-9 && (rms[3] - 10.0).abs() < 1e-9);
        // The angle is compared modulo 180°.
        let mut flipped = tg.values.clone();
        flipped[3].iter_mut().for_each(|v| *v += 180.0);
        assert!(tg.rms(&flipped)[3] < 1e-9);
        // The gap before 0.5 s is left out (samples at 0, 0.1, …, 0.4).
        assert_eq!(tg.values[3].iter().filter(|v| v.is_nan()).count(), 5);
    }
}
