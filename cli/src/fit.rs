//! `shearcell fit`: least-squares fit of continuum-model parameters to a DEM run.
//!
//! The paper chose the internal friction, `n_str`, `χz` and the damping factor by trial and
//! error (Table 2, note a). This fits them, with the DEM's initial state as in
//! `shearcell continuum --dem` ([`crate::continuum_cmd::dem_initial_state`]).
//!
//! **Objective.** Over the shear window (shear start to the end of the DEM series, or
//! `--t-end`), both the DEM series and the continuum run are resampled by linear
//! interpolation to `samples` equally spaced common times. Four quantities are compared:
//! `σxz/σzz`, `σzz / load`, the solid fraction `η` (DEM: `solid_fraction_region`) and the
//! major principal stress direction (difference taken modulo 180°). Each difference is divided
//! by a scale ([`SCALES`]: 0.1 for the stress ratio, 0.1 for `σzz/load`, 0.01 for `η`, 10° for
//! the direction: a mismatch of one scale is a clearly visible one in the paper's panels), and
//! the cost is `Σ_q w_q · mean_i (Δ_qi / s_q)²`, the weights `w_q` given by `--weights`
//! (default 1). The reported *residual* is `√cost`, a weighted RMS mismatch in scale units.
//! Samples where the DEM (or the model) has no value are left out of that quantity's mean.
//!
//! **Optimiser.** [`crate::optim::least_squares`]: bounded Levenberg–Marquardt with a
//! finite-difference Jacobian, run from the paper's values (clamped into the bounds), then
//! from `restarts` Halton points of the box; the best result is kept. Each run only accepts
//! steps that lower the cost, so the result is never worse than the start. The model is run on
//! one column (results do not depend on the column count; the kernel tests that bit for bit).

use crate::continuum_cmd::{self as cc, DemInitialState, ModelArgs};
use crate::figure::{Table, continuum_figure};
use crate::optim::{self, Stop, halton};
use clap::Args;
use shearcell_kernel::continuum::{ContinuumCell, ContinuumMeasurement, ContinuumParams};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Options of `shearcell fit`.
#[derive(Args, Debug, Clone)]
pub struct FitArgs {
    /// DEM series.csv to fit.
    #[arg(long)]
    pub dem: PathBuf,
    /// Paper case giving the starting values: dense (Fig. 9) or loose (Fig. 10).
    #[arg(long, default_value = "dense")]
    pub case: String,
    /// Parameters to fit (comma separated): friction, n_str, chi_z, damping, and optionally
    /// chi_x, eta_c, youngs_modulus.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "friction,n_str,chi_z,damping"
    )]
    pub params: Vec<String>,
    /// Then also fit the slope of a solid-fraction dependent friction μ(η) = μ0 + μ1 (η − ηc)
    /// and report whether it lowers the residual.
    #[arg(long)]
    pub eta_dependent_friction: bool,
    /// Weights of the σxz/σzz, σzz/load, η and stress-direction residuals.
    #[arg(long, value_delimiter = ',', default_values_t = [1.0, 1.0, 1.0, 1.0])]
    pub weights: Vec<f64>,
    /// Bounds of a parameter, NAME=LO:HI (repeatable), replacing the default ones.
    #[arg(long = "bound", value_name = "NAME=LO:HI")]
    pub bounds: Vec<String>,
    /// End of the fit window, s (default: the end of the DEM series).
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Time step of the continuum runs, s.
    #[arg(long, default_value_t = 0.01)]
    pub dt: f64,
    /// Common times the curves are resampled to over the window.
    #[arg(long, default_value_t = 100)]
    pub samples: usize,
    /// Extra starts (Halton points of the parameter box) after the one from the paper's values.
    #[arg(long, default_value_t = 10)]
    pub restarts: usize,
    /// Residual evaluations (continuum runs) allowed per start.
    #[arg(long, default_value_t = 400)]
    pub max_evaluations: usize,
    /// Wall-clock limit of the whole fit, s.
    #[arg(long, default_value_t = 60.0)]
    pub time_limit: f64,
    /// Model parameters (fixed ones, and the starting values of fitted ones).
    #[command(flatten)]
    pub model: ModelArgs,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

/// A parameter the fit can vary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FitParam {
    /// Internal friction coefficient μ0.
    Friction,
    /// Exponent `n_str` of eq. 7.
    NStr,
    /// Strain-rate factor `χz` of eq. 6.
    ChiZ,
    /// Damping proportional factor.
    Damping,
    /// Slope μ1 of the solid-fraction dependent friction.
    FrictionSlope,
    /// Critical solid fraction ηc.
    EtaC,
    /// Strain-rate factor `χx` of eq. 6.
    ChiX,
    /// Young's modulus `E` of eq. 7 (fitted on a log scale).
    YoungsModulus,
}

impl FitParam {
    /// Every parameter, in report order.
    pub const ALL: [FitParam; 8] = [
        FitParam::Friction,
        FitParam::NStr,
        FitParam::ChiZ,
        FitParam::Damping,
        FitParam::FrictionSlope,
        FitParam::EtaC,
        FitParam::ChiX,
        FitParam::YoungsModulus,
    ];

    /// Whether the optimiser works with its logarithm (a positive quantity whose range spans
    /// decades).
    pub fn log_scale(self) -> bool {
        self == FitParam::YoungsModulus
    }

    /// Name used by `--params` and in the outputs.
    pub fn name(self) -> &'static str {
        match self {
            FitParam::Friction => "friction",
            FitParam::NStr => "n_str",
            FitParam::ChiZ => "chi_z",
            FitParam::Damping => "damping",
            FitParam::FrictionSlope => "friction_slope",
            FitParam::EtaC => "eta_c",
            FitParam::ChiX => "chi_x",
            FitParam::YoungsModulus => "youngs_modulus",
        }
    }

    /// The parameter called `name` (`-` and `_` alike, case-insensitive).
    pub fn from_name(name: &str) -> Option<Self> {
        let n = name.trim().to_ascii_lowercase().replace('-', "_");
        let n = if n == "damping_factor" {
            "damping".into()
        } else {
            n
        };
        Self::ALL.into_iter().find(|p| p.name() == n)
    }

    /// Its value in `p`.
    pub fn get(self, p: &ContinuumParams) -> f64 {
        match self {
            FitParam::Friction => p.friction,
            FitParam::NStr => p.n_str,
            FitParam::ChiZ => p.chi_z,
            FitParam::Damping => p.damping_factor,
            FitParam::FrictionSlope => p.friction_slope,
            FitParam::EtaC => p.eta_c,
            FitParam::ChiX => p.chi_x,
            FitParam::YoungsModulus => p.youngs_modulus,
        }
    }

    /// Set it in `p`.
    pub fn set(self, p: &mut ContinuumParams, v: f64) {
        match self {
            FitParam::Friction => p.friction = v,
            FitParam::NStr => p.n_str = v,
            FitParam::ChiZ => p.chi_z = v,
            FitParam::Damping => p.damping_factor = v,
            FitParam::FrictionSlope => p.friction_slope = v,
            FitParam::EtaC => p.eta_c = v,
            FitParam::ChiX => p.chi_x = v,
            FitParam::YoungsModulus => p.youngs_modulus = v,
        }
    }

    /// Default bounds. The friction's lower bound is the smallest μ whose Mohr–Coulomb limit
    /// contains the initial stress (`K0`), below which the model rejects the parameters; `ηc`
    /// may range 0.05 beyond the DEM's solid fractions in the window.
    pub fn default_bounds(self, p: &ContinuumParams, target: &Target) -> (f64, f64) {
        match self {
            FitParam::Friction => {
                let s = (p.k0 - 1.0).abs() / (p.k0 + 1.0);
                let mu_min = s / (1.0 - s * s).sqrt();
                ((mu_min * (1.0 + 1e-6) + 1e-9).max(0.01), 1.5)
            }
            FitParam::NStr => (0.0, 20.0),
            FitParam::ChiZ => (0.0, 200.0),
            FitParam::Damping => (0.001, 1.0),
            FitParam::FrictionSlope => (-50.0, 50.0),
            FitParam::EtaC => {
                let (lo, hi) = target.values[2]
                    .iter()
                    .filter(|v| v.is_finite())
                    .fold((p.eta0, p.eta0), |(a, b), &v| (a.min(v), b.max(v)));
                ((lo - 0.05).max(0.05), (hi + 0.05).min(0.95))
            }
            FitParam::ChiX => (-100.0, 100.0),
            FitParam::YoungsModulus => (5.0e3, 5.0e7),
        }
    }
}

/// The compared quantities, in the order of [`Target::values`], [`SCALES`] and `--weights`.
pub const QUANTITIES: [&str; 4] = [
    "ratio_xz_zz",
    "sigma_zz",
    "solid_fraction",
    "angle_stress_deg",
];

/// DEM columns of the [`QUANTITIES`].
pub const DEM_COLUMNS: [&str; 4] = [
    "ratio_xz_zz",
    "sigma_zz",
    "solid_fraction_region",
    "angle_stress_deg",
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
        let t = table
            .column("t")
            .ok_or("DEM series has no column 't' (needed for the fit)")?;
        if t.windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err("DEM series: the times in column 't' do not increase".into());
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
        for (k, name) in DEM_COLUMNS.iter().enumerate() {
            let y = table
                .column(name)
                .ok_or_else(|| format!("DEM series has no column '{name}' (needed for the fit)"))?;
            values[k] = times
                .iter()
                .map(|&s| interpolate(t, y, s, k == 3))
                .collect();
            if weights[k] > 0.0 && values[k].iter().all(|v| !v.is_finite()) {
                return Err(format!(
                    "DEM series: no value of '{name}' in the fit window {t0} s to {t1} s"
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

/// A fit problem: which parameters vary, within which bounds, against which target.
#[derive(Clone, Debug)]
pub struct Problem {
    /// Every other parameter (and the start of the free ones).
    pub base: ContinuumParams,
    /// The free parameters.
    pub free: Vec<FitParam>,
    /// Their lower bounds.
    pub lower: Vec<f64>,
    /// Their upper bounds.
    pub upper: Vec<f64>,
    /// The DEM curves.
    pub target: Target,
    /// Time step of the continuum runs, s.
    pub dt: f64,
}

impl Problem {
    /// `free` with their default bounds, starting from `base`.
    pub fn new(base: ContinuumParams, free: Vec<FitParam>, target: Target, dt: f64) -> Self {
        let (lower, upper) = free
            .iter()
            .map(|f| f.default_bounds(&base, &target))
            .unzip();
        Problem {
            base,
            free,
            lower,
            upper,
            target,
            dt,
        }
    }

    /// The parameters at `x` (values of the free parameters, in order).
    pub fn params(&self, x: &[f64]) -> ContinuumParams {
        let mut p = self.base;
        for (f, &v) in self.free.iter().zip(x) {
            f.set(&mut p, v);
        }
        p
    }

    /// The free parameters' values in `base`.
    pub fn start(&self) -> Vec<f64> {
        self.free.iter().map(|f| f.get(&self.base)).collect()
    }

    /// The model curves at `x`.
    ///
    /// # Errors
    /// Invalid parameters or a failed run.
    pub fn curves(&self, x: &[f64]) -> Result<[Vec<f64>; 4], String> {
        self.target.model_curves(&self.params(x), self.dt)
    }

    /// The residual vector at `x`, `None` if the model cannot be run there.
    pub fn residuals(&self, x: &[f64]) -> Option<Vec<f64>> {
        self.curves(x).ok().map(|c| self.target.residuals(&c))
    }

    /// The cost (squared residual norm) at `x`, infinite if the model cannot be run there.
    pub fn cost(&self, x: &[f64]) -> f64 {
        self.residuals(x)
            .map_or(f64::INFINITY, |r| r.iter().map(|v| v * v).sum())
    }
}

/// Budget of [`fit`].
#[derive(Clone, Copy, Debug)]
pub struct FitOptions {
    /// Starts after the first (Halton points of the box).
    pub restarts: usize,
    /// Evaluations per start.
    pub max_evaluations: usize,
    /// Stop starting new runs (and stop the current one) after this instant.
    pub deadline: Option<Instant>,
}

/// Result of [`fit`].
#[derive(Clone, Debug, PartialEq)]
pub struct FitOutcome {
    /// The start (projected onto the bounds).
    pub start: Vec<f64>,
    /// Cost at the start (infinite if the model cannot run there).
    pub start_cost: f64,
    /// Best parameters found.
    pub x: Vec<f64>,
    /// Cost there.
    pub cost: f64,
    /// Continuum runs used.
    pub evaluations: usize,
    /// Starts run (1 + restarts completed or begun).
    pub starts: usize,
    /// Which start gave the best result (0: the given start).
    pub best_start: usize,
    /// Why the best start's minimiser stopped.
    pub stop: Stop,
}

/// Minimise the problem's cost from `start`, then from `opts.restarts` Halton points; keep
/// the best. Never returns a cost above the start's.
pub fn fit(problem: &Problem, start: &[f64], opts: &FitOptions) -> FitOutcome {
    // The optimiser's variables: the parameters, or their logarithms (`log_scale`).
    let logs: Vec<bool> = problem.free.iter().map(|f| f.log_scale()).collect();
    let to_y = |x: &[f64]| -> Vec<f64> {
        x.iter()
            .zip(&logs)
            .map(|(&v, &l)| if l { v.ln() } else { v })
            .collect()
    };
    let to_x = |y: &[f64]| -> Vec<f64> {
        y.iter()
            .zip(&logs)
            .map(|(&v, &l)| if l { v.exp() } else { v })
            .collect()
    };
    let (lower, upper) = (to_y(&problem.lower), to_y(&problem.upper));
    let clamp = |x: &[f64]| -> Vec<f64> {
        x.iter()
            .zip(problem.lower.iter().zip(&problem.upper))
            .map(|(&v, (&lo, &hi))| v.clamp(lo, hi))
            .collect()
    };
    let lm = |x0: &[f64]| {
        // Map back exactly: a variable still at its starting value is the given start.
        let x0 = clamp(x0);
        let y0 = to_y(&x0);
        let back = |y: &[f64]| -> Vec<f64> {
            let x = clamp(&to_x(y));
            (0..y.len())
                .map(|j| if y[j] == y0[j] { x0[j] } else { x[j] })
                .collect()
        };
        let o = optim::least_squares(
            |y| problem.residuals(&back(y)),
            &y0,
            &lower,
            &upper,
            &optim::Options {
                max_evaluations: opts.max_evaluations,
                deadline: opts.deadline,
                ..optim::Options::default()
            },
        );
        (back(&o.x), o)
    };
    let (x, first) = lm(start);
    let mut out = FitOutcome {
        start: clamp(start),
        start_cost: first.start_cost,
        x,
        cost: first.cost,
        evaluations: first.evaluations,
        starts: 1,
        best_start: 0,
        stop: first.stop,
    };
    let n = problem.free.len();
    for i in 1..=opts.restarts {
        if opts.deadline.is_some_and(|d| Instant::now() >= d) {
            break;
        }
        let u = halton(i, n);
        let y0: Vec<f64> = (0..n)
            .map(|j| lower[j] + u[j] * (upper[j] - lower[j]))
            .collect();
        let (x, o) = lm(&clamp(&to_x(&y0)));
        out.evaluations += o.evaluations;
        out.starts += 1;
        if o.cost < out.cost {
            out.x = x;
            out.cost = o.cost;
            out.best_start = i;
            out.stop = o.stop;
        }
    }
    out
}

/// Parse `--params`.
///
/// # Errors
/// An unknown name, or none.
pub fn parse_params(names: &[String]) -> Result<Vec<FitParam>, String> {
    let mut out = Vec::new();
    for name in names.iter().filter(|n| !n.trim().is_empty()) {
        let p = FitParam::from_name(name).ok_or_else(|| {
            let all: Vec<_> = FitParam::ALL.iter().map(|p| p.name()).collect();
            format!(
                "unknown parameter '{name}' in --params (expected {})",
                all.join(", ")
            )
        })?;
        if !out.contains(&p) {
            out.push(p);
        }
    }
    if out.is_empty() {
        return Err("--params names no parameter".into());
    }
    Ok(out)
}

/// Apply `--bound NAME=LO:HI` overrides to a problem.
///
/// # Errors
/// A malformed bound, a parameter not being fitted, or `lo > hi`.
pub fn apply_bounds(problem: &mut Problem, bounds: &[String]) -> Result<(), String> {
    for b in bounds {
        let bad = || format!("--bound {b}: expected NAME=LO:HI, e.g. chi_z=0:50");
        let (name, range) = b.split_once('=').ok_or_else(bad)?;
        let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
        let (lo, hi): (f64, f64) = (
            lo.trim().parse().map_err(|_| bad())?,
            hi.trim().parse().map_err(|_| bad())?,
        );
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(format!("--bound {b}: need finite LO ≤ HI"));
        }
        let p = FitParam::from_name(name).ok_or_else(bad)?;
        if let Some(j) = problem.free.iter().position(|f| *f == p) {
            problem.lower[j] = lo;
            problem.upper[j] = hi;
        }
    }
    Ok(())
}

/// A fit stage's report: parameters and residuals at the start and at the fit.
#[derive(Clone, Debug)]
pub struct StageReport {
    /// Stage name in `fit.csv`.
    pub stage: &'static str,
    /// The problem.
    pub problem: Problem,
    /// The outcome.
    pub outcome: FitOutcome,
    /// RMS differences at the start ([`Target::rms`]).
    pub start_rms: [f64; 4],
    /// RMS differences at the fit.
    pub fitted_rms: [f64; 4],
}

impl StageReport {
    fn new(stage: &'static str, problem: Problem, outcome: FitOutcome) -> Self {
        let rms = |x: &[f64]| {
            problem
                .curves(x)
                .map_or([f64::NAN; 4], |c| problem.target.rms(&c))
        };
        let start_rms = rms(&outcome.start);
        let fitted_rms = rms(&outcome.x);
        StageReport {
            stage,
            problem,
            outcome,
            start_rms,
            fitted_rms,
        }
    }

    fn text(&self) -> String {
        let o = &self.outcome;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:<16} {:>12} {:>14} {:>12} {:>12}",
            "parameter", "start", "fitted", "lower", "upper"
        );
        for (j, f) in self.problem.free.iter().enumerate() {
            let _ = writeln!(
                s,
                "{:<16} {:>12.6} {:>14.8} {:>12.6} {:>12.6}",
                f.name(),
                o.start[j],
                o.x[j],
                self.problem.lower[j],
                self.problem.upper[j]
            );
        }
        let _ = writeln!(
            s,
            "residual (weighted RMS, scale units): start {:.6}, fitted {:.6} ({:+.1} %)",
            o.start_cost.sqrt(),
            o.cost.sqrt(),
            100.0 * (o.cost.sqrt() / o.start_cost.sqrt() - 1.0)
        );
        let units = ["", " Pa", "", "°"];
        for k in 0..4 {
            let _ = writeln!(
                s,
                "  RMS {:<18} start {:>10.5}{u}  fitted {:>10.5}{u}",
                QUANTITIES[k],
                self.start_rms[k],
                self.fitted_rms[k],
                u = units[k]
            );
        }
        let _ = writeln!(
            s,
            "{} continuum runs, {} starts, best from {}, stopped: {}",
            o.evaluations,
            o.starts,
            if o.best_start == 0 {
                "the initial values".to_string()
            } else {
                format!("restart {}", o.best_start)
            },
            o.stop.describe()
        );
        s
    }

    fn csv_rows(&self) -> Vec<[String; 6]> {
        let o = &self.outcome;
        let f = cc::cell_text;
        let mut rows = Vec::new();
        for (j, p) in self.problem.free.iter().enumerate() {
            rows.push([
                self.stage.to_string(),
                p.name().to_string(),
                f(o.start[j]),
                f(o.x[j]),
                f(self.problem.lower[j]),
                f(self.problem.upper[j]),
            ]);
        }
        let mut extra = |name: String, a: f64, b: f64| {
            rows.push([
                self.stage.to_string(),
                name,
                f(a),
                f(b),
                String::new(),
                String::new(),
            ])
        };
        extra("residual".into(), o.start_cost.sqrt(), o.cost.sqrt());
        for (k, q) in QUANTITIES.iter().enumerate() {
            extra(format!("rms_{q}"), self.start_rms[k], self.fitted_rms[k]);
        }
        extra("evaluations".into(), f64::NAN, o.evaluations as f64);
        rows
    }
}

fn write_fitted_run(
    dir: &Path,
    prefix: &str,
    p: &ContinuumParams,
    dt: f64,
    t_end: f64,
    dem: &Table,
    title: &str,
) -> Result<(), String> {
    let mut p = *p;
    p.columns = 4;
    let run = cc::simulate(&p, dt, t_end, dt)?;
    cc::write_run(dir, &run, prefix)?;
    continuum_figure(title, &run.table(), Some(dem), Some(p.shear_start - 0.2))
        .write_svg(&dir.join(format!("{prefix}figure.svg")))
        .map_err(|e| format!("{prefix}figure.svg: {e}"))
}

/// `shearcell fit`.
pub fn run(args: &FitArgs) -> Result<(), String> {
    let started = Instant::now();
    cc::check_time(args.dt, "--dt")?;
    if let Some(t) = args.t_end {
        cc::check_time(t, "--t-end")?;
    }
    cc::check_time(args.time_limit, "--time-limit")?;
    if args.weights.len() != 4
        || args.weights.iter().any(|w| !(w.is_finite() && *w >= 0.0))
        || args.weights.iter().all(|w| *w == 0.0)
    {
        return Err(format!(
            "--weights needs 4 non-negative numbers, not all zero (σxz/σzz, σzz, η, direction), got {:?}",
            args.weights
        ));
    }
    if args.max_evaluations < 2 {
        return Err("--max-evaluations must be at least 2".into());
    }
    let free = parse_params(&args.params)?;
    if args.eta_dependent_friction && free.contains(&FitParam::FrictionSlope) {
        return Err(
            "friction_slope is fitted by --eta-dependent-friction; leave it out of --params".into(),
        );
    }
    let table = cc::read_dem(&args.dem)?;
    let init: DemInitialState =
        cc::dem_initial_state(&table, cc::shear_start(&args.case, &args.model))
            .map_err(|e| format!("{}: {e}", args.dem.display()))?;
    let base = cc::resolve_params(&args.case, 11, 1, Some(&init), &args.model)?;
    if let Some(note) = cc::shear_start_note(&init, &base) {
        println!("{note}");
    }
    let t_first = table
        .column("t")
        .and_then(|t| t.first().copied())
        .unwrap_or(0.0);
    let t0 = base.shear_start.max(t_first);
    let t1 = args.t_end.unwrap_or(init.t_last).min(init.t_last);
    let weights = [
        args.weights[0],
        args.weights[1],
        args.weights[2],
        args.weights[3],
    ];
    let target = Target::from_table(&table, t0, t1, args.samples, base.external_load, weights)
        .map_err(|e| format!("{}: {e}", args.dem.display()))?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;

    let limit = Duration::from_secs_f64(args.time_limit);
    let stage_deadline = |share: f64| Some(started + limit.mul_f64(share));
    let mut problem = Problem::new(base, free.clone(), target, args.dt);
    apply_bounds(&mut problem, &args.bounds)?;
    let start = problem.start();
    let opts = FitOptions {
        restarts: args.restarts,
        max_evaluations: args.max_evaluations,
        deadline: stage_deadline(if args.eta_dependent_friction {
            0.6
        } else {
            1.0
        }),
    };
    let outcome = fit(&problem, &start, &opts);
    if !outcome.cost.is_finite() {
        return Err(format!(
            "the continuum model could not be run at the start or at any restart point ({})",
            outcome.stop.describe()
        ));
    }
    let mut stages = vec![StageReport::new("constant_friction", problem, outcome)];

    if args.eta_dependent_friction {
        let first = &stages[0];
        let mut free2 = first.problem.free.clone();
        free2.push(FitParam::FrictionSlope);
        let base2 = first.problem.params(&first.outcome.x);
        let mut problem2 = Problem::new(base2, free2, first.problem.target.clone(), args.dt);
        // Keep the first stage's bounds.
        for (j, f) in first.problem.free.iter().enumerate() {
            let k = problem2
                .free
                .iter()
                .position(|g| g == f)
                .expect("same parameter");
            problem2.lower[k] = first.problem.lower[j];
            problem2.upper[k] = first.problem.upper[j];
        }
        apply_bounds(&mut problem2, &args.bounds)?;
        let start2 = problem2.start();
        let opts2 = FitOptions {
            restarts: args.restarts.div_ceil(2),
            deadline: stage_deadline(1.0),
            ..opts
        };
        let outcome2 = fit(&problem2, &start2, &opts2);
        stages.push(StageReport::new(
            "eta_dependent_friction",
            problem2,
            outcome2,
        ));
    }

    // Reports.
    let reference = cc::resolve_params(&args.case, 11, 4, Some(&init), &ModelArgs::default())?;
    let mut text = String::new();
    let _ = writeln!(text, "DEM series: {}", args.dem.display());
    let _ = writeln!(
        text,
        "initial state from the DEM at t = {} s (row {}): σzz = {:.2} Pa (load {:.2} Pa), K0 = {:.4} ({}), η0 = {:.5}; ηc = {:.5} (mean of the last {} rows, {:.3}–{:.3} s){}",
        init.time,
        init.row + 1,
        init.sigma_zz,
        stages[0].problem.base.external_load,
        init.k0,
        init.k0_column,
        init.eta0,
        init.eta_c,
        init.eta_c_rows,
        init.eta_c_window.0,
        init.eta_c_window.1,
        if args.model.eta_c.is_some() {
            " — overridden by --eta-c"
        } else {
            ""
        }
    );
    let st = &stages[0].problem.target;
    let _ = writeln!(
        text,
        "window {:.4}–{:.4} s, {} common times, dt = {} s; residual scales: σxz/σzz {}, σzz/load {}, η {}, direction {}°; weights {:?}",
        st.times[0],
        st.times[st.times.len() - 1],
        st.times.len(),
        args.dt,
        SCALES[0],
        SCALES[1],
        SCALES[2],
        SCALES[3],
        st.weights
    );
    let mut csv_rows = Vec::new();
    for s in &stages {
        let _ = writeln!(text, "\n[{}]", s.stage);
        text.push_str(&s.text());
        csv_rows.extend(s.csv_rows());
    }
    if let [a, b] = &stages[..] {
        let (ra, rb) = (a.outcome.cost.sqrt(), b.outcome.cost.sqrt());
        let slope = b.outcome.x[b.problem.free.len() - 1];
        let verdict = if rb < ra * (1.0 - 1e-6) {
            format!(
                "η-dependent friction lowers the residual from {ra:.6} to {rb:.6} ({:+.1} %), with μ1 = {slope:.4}",
                100.0 * (rb / ra - 1.0)
            )
        } else {
            format!(
                "η-dependent friction does not lower the residual ({ra:.6} → {rb:.6}, μ1 = {slope:.4})"
            )
        };
        let _ = writeln!(text, "\n{verdict}");
    }
    let best = stages.last().expect("one stage");
    let fitted = {
        let mut p = best.problem.params(&best.outcome.x);
        p.columns = 4;
        p
    };
    let mut command = format!(
        "shearcell continuum --case {} --dem {} --dt {:?} --t-end {:?} --output-interval {:?}",
        args.case.to_ascii_lowercase(),
        args.dem.display(),
        args.dt,
        t1,
        args.dt
    );
    for o in cc::differing_options(&reference, &fitted) {
        command.push(' ');
        command.push_str(&o);
    }
    let _ = writeln!(text, "\nreproduce: {command} --out DIR");
    let _ = writeln!(text, "wall time {:.1} s", started.elapsed().as_secs_f64());

    let csv_path = args.out.join("fit.csv");
    let err = |e: csv::Error| format!("cannot write {}: {e}", csv_path.display());
    let mut w = csv::Writer::from_path(&csv_path).map_err(err)?;
    w.write_record(["stage", "quantity", "start", "fitted", "lower", "upper"])
        .map_err(err)?;
    for r in &csv_rows {
        w.write_record(r).map_err(err)?;
    }
    w.flush()
        .map_err(|e| format!("cannot write {}: {e}", csv_path.display()))?;
    std::fs::write(args.out.join("fit.txt"), &text)
        .map_err(|e| format!("cannot write fit.txt: {e}"))?;
    std::fs::write(args.out.join("params.txt"), cc::params_text(&fitted))
        .map_err(|e| format!("cannot write params.txt: {e}"))?;

    let describe = |free: &[FitParam], x: &[f64]| {
        free.iter()
            .zip(x)
            .map(|(f, v)| format!("{} = {v:.4}", f.name()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let s0 = &stages[0];
    write_fitted_run(
        &args.out,
        "",
        &s0.problem.params(&s0.outcome.x),
        args.dt,
        t1,
        &table,
        &format!(
            "Continuum fit to {}: {}",
            args.dem.display(),
            describe(&s0.problem.free, &s0.outcome.x)
        ),
    )?;
    // The starting values may not run (e.g. outside the kernel's limits): best effort.
    let p_start = s0.problem.params(&s0.outcome.start);
    if s0.outcome.start_cost.is_finite() {
        write_fitted_run(
            &args.out,
            "start_",
            &p_start,
            args.dt,
            t1,
            &table,
            &format!(
                "Continuum at the starting values: {}",
                describe(&s0.problem.free, &s0.outcome.start)
            ),
        )?;
    }
    if let Some(s1) = stages.get(1) {
        write_fitted_run(
            &args.out,
            "eta_friction_",
            &s1.problem.params(&s1.outcome.x),
            args.dt,
            t1,
            &table,
            &format!(
                "Continuum fit with μ(η): {}",
                describe(&s1.problem.free, &s1.outcome.x)
            ),
        )?;
    }
    print!("{text}");
    println!(
        "wrote {}/fit.txt, fit.csv, params.txt, continuum.csv, profile.csv, figure.svg{}",
        args.out.display(),
        if stages.len() > 1 {
            " and eta_friction_*"
        } else {
            ""
        }
    );
    Ok(())
}

#[cfg(test)]
mod tests {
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

    fn target() -> Target {
        let t: Vec<f64> = (0..=40).map(|i| i as f64 * 0.05).collect();
        let f = |g: fn(f64) -> f64| t.iter().map(|&s| g(s)).collect::<Vec<_>>();
        let table = Table::from_columns(vec![
            ("t", t.clone()),
            ("ratio_xz_zz", f(|s| 0.4 * s / (1.0 + s))),
            ("sigma_zz", f(|s| 5000.0 + 100.0 * s)),
            ("solid_fraction_region", f(|s| 0.6 - 0.01 * s)),
            (
                "angle_stress_deg",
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

    #[test]
    fn parameters_and_bounds_parse() {
        let names: Vec<String> = ["friction", "n-str", "CHI_Z", "damping_factor", "chi_z"]
            .map(String::from)
            .to_vec();
        assert_eq!(
            parse_params(&names).unwrap(),
            [
                FitParam::Friction,
                FitParam::NStr,
                FitParam::ChiZ,
                FitParam::Damping
            ]
        );
        assert!(
            parse_params(&["mass".into()])
                .unwrap_err()
                .contains("'mass'")
        );
        assert!(parse_params(&[String::new()]).is_err());
        let p = ContinuumParams::paper_dense();
        let mut pr = Problem::new(p, vec![FitParam::Friction, FitParam::EtaC], target(), 0.05);
        // K0 = 1.4: sin φ ≥ 0.4/2.4, μ ≥ 0.169.
        assert!((pr.lower[0] - 0.169_031).abs() < 1e-5);
        assert!(FitParam::Friction.default_bounds(&p, &pr.target).0 > 0.169);
        // ηc: 0.05 around the DEM's η (0.58..0.6) and η0 (0.494).
        assert!((pr.lower[1] - 0.444).abs() < 1e-12 && (pr.upper[1] - 0.65).abs() < 1e-12);
        apply_bounds(&mut pr, &["friction=0.3:0.9".into(), "chi_z=0:1".into()]).unwrap();
        assert_eq!((pr.lower[0], pr.upper[0]), (0.3, 0.9));
        assert!(apply_bounds(&mut pr, &["friction=0.3".into()]).is_err());
        assert!(apply_bounds(&mut pr, &["friction=a:b".into()]).is_err());
        assert!(apply_bounds(&mut pr, &["nothing=0:1".into()]).is_err());
        let mut q = pr.params(&[0.7, 0.5]);
        assert_eq!((q.friction, q.eta_c), (0.7, 0.5));
        FitParam::YoungsModulus.set(&mut q, 1e5);
        assert_eq!(FitParam::YoungsModulus.get(&q), 1e5);
        assert!(FitParam::YoungsModulus.log_scale() && !FitParam::ChiZ.log_scale());
    }
}
