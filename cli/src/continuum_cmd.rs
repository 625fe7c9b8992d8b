//! `shearcell continuum`: the paper's 2D continuum model (Section 3, Table 2, Figs. 9–10) run
//! from the command line, optionally started from the state of a DEM run at shear start.
//!
//! Outputs in the run directory:
//! - `continuum.csv`: sample-region averages, one row per output interval (from `t = 0`), with
//!   the columns [`CONTINUUM_COLUMNS`];
//! - `profile.csv`: the per-row profile of column 0 at the end ([`PROFILE_COLUMNS`]);
//! - `params.txt`: every model parameter used (`name = value`, shortest round-trip decimal) and
//!   where the DEM-derived values came from;
//! - `figure.svg`: the four panels of the paper's Figs. 9–10, with the DEM curves overlaid
//!   (dashed) when a DEM series is given.
//!
//! How parameters are chosen, in increasing precedence: the paper case (`--case`, Table 2 and
//! Fig. 9 or 10), then the DEM series (`--dem`, see [`dem_initial_state`]), then explicit
//! options (`--friction`, `--k0`, ...).

use crate::figure::{Table, continuum_figure};
use crate::series::Column;
use crate::summary::series_label;
use clap::Args;
use shearcell_kernel::Stage;
use shearcell_kernel::continuum::{
    ContinuumCell, ContinuumMeasurement, ContinuumParams, PaperCase, RowProfile, StepReport,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Model options shared by `shearcell continuum` and `shearcell fit`. Every option overrides
/// the value of the paper case and the values taken from the DEM series.
#[derive(Args, Debug, Clone, Default)]
pub struct ModelArgs {
    /// Internal friction coefficient μ0 = tan φ (paper: 0.4).
    #[arg(long)]
    pub friction: Option<f64>,
    /// Slope μ1 of the solid-fraction dependent friction μ(η) = clamp(μ0 + μ1 (η − ηc)) (paper: 0).
    #[arg(long)]
    pub friction_slope: Option<f64>,
    /// Lower clamp of μ(η) (default 0).
    #[arg(long)]
    pub friction_min: Option<f64>,
    /// Upper clamp of μ(η) (default 10).
    #[arg(long)]
    pub friction_max: Option<f64>,
    /// Exponent n_str of eq. 7, E* = E (η/ηc)^n_str (paper: 1.5).
    #[arg(long)]
    pub n_str: Option<f64>,
    /// Strain-rate factor χx of eq. 6 (paper: 0).
    #[arg(long)]
    pub chi_x: Option<f64>,
    /// Strain-rate factor χz of eq. 6 (paper: 9).
    #[arg(long)]
    pub chi_z: Option<f64>,
    /// Damping proportional factor α: viscosity α G τ (paper: 0.1).
    #[arg(long)]
    pub damping: Option<f64>,
    /// Time scale τ of the damping viscosity, s (default 1).
    #[arg(long)]
    pub damping_time: Option<f64>,
    /// Initial solid fraction η0 (paper: 0.494 dense, 0.435 loose; with --dem: the DEM's).
    #[arg(long)]
    pub eta0: Option<f64>,
    /// Critical solid fraction ηc (paper: 0.470 dense, 0.457 loose; with --dem: the DEM's
    /// final solid fraction).
    #[arg(long)]
    pub eta_c: Option<f64>,
    /// Initial stress ratio K0 = σxx/σzz (paper: 1.4 dense, 0.66 loose; with --dem: the DEM's).
    #[arg(long)]
    pub k0: Option<f64>,
    /// Initial vertical stress σzz, Pa (paper: 5000; with --dem: the DEM's at shear start).
    #[arg(long)]
    pub sigma_zz: Option<f64>,
    /// External normal load during shear, Pa (paper: 5000; with --dem: the DEM's σzz at shear
    /// start, so that the column starts in equilibrium).
    #[arg(long)]
    pub load: Option<f64>,
    /// Nominal shear rate, 1/s (paper: 0.1).
    #[arg(long)]
    pub shear_rate: Option<f64>,
    /// Time at which shear starts, s (paper: 3.0).
    #[arg(long)]
    pub shear_start: Option<f64>,
    /// Young's modulus E, Pa (paper: 50e3).
    #[arg(long)]
    pub youngs_modulus: Option<f64>,
    /// Poisson's ratio ν (paper: 0.3).
    #[arg(long)]
    pub poisson_ratio: Option<f64>,
    /// Cohesion c, Pa (paper: 0).
    #[arg(long)]
    pub cohesion: Option<f64>,
    /// Particle solid density, kg/m³ (paper: 2600).
    #[arg(long)]
    pub solid_density: Option<f64>,
    /// Time weighting of the implicit step, 0.5 (trapezoidal, default) to 1 (backward Euler).
    #[arg(long)]
    pub theta: Option<f64>,
    /// Close the top face (constant mass; the load is then not held).
    #[arg(long)]
    pub closed_top: bool,
}

/// Options of `shearcell continuum`.
#[derive(Args, Debug, Clone)]
pub struct ContinuumArgs {
    /// Paper case giving the defaults: dense (Fig. 9) or loose (Fig. 10).
    #[arg(long, default_value = "dense")]
    pub case: String,
    /// DEM series.csv: initial σzz, K0, η0 and ηc are taken from it, and its curves are
    /// overlaid in figure.svg.
    #[arg(long)]
    pub dem: Option<PathBuf>,
    /// End time, s (default: the DEM's last time with --dem, else 10).
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Time step, s.
    #[arg(long, default_value_t = 0.01)]
    pub dt: f64,
    /// Number of rows: 11 (the paper) or a multiple of 11 (refined sub-cells, same 1.1 m
    /// height and 0.1 m boundary layers).
    #[arg(long, default_value_t = 11)]
    pub rows: usize,
    /// Number of columns (periodic in x; the results do not depend on it).
    #[arg(long, default_value_t = 4)]
    pub columns: usize,
    /// Simulated time between rows of continuum.csv, s (at least one step).
    #[arg(long, default_value_t = 0.01)]
    pub output_interval: f64,
    /// Start of the time axis of figure.svg, s (default: 0.2 s before shear start).
    #[arg(long)]
    pub t_min: Option<f64>,
    /// Figure title (default: the case and its parameters, and with --dem the DEM run's
    /// scenario, particles and seed from the summary.txt beside its series).
    #[arg(long)]
    pub title: Option<String>,
    /// Model parameters.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

/// Columns of `continuum.csv`, in order. Stresses in Pa (bulk: static + viscous, compression
/// positive), strain rates in 1/s, angles in degrees from `x` in `[0, 180)`; empty where
/// undefined. `iterations` is the largest number of implicit corrections of the steps since
/// the previous row, `residual` the last step's scaled momentum residual.
pub const CONTINUUM_COLUMNS: &[&str] = &[
    "t",
    "shearing",
    "shear_strain",
    "sigma_xx",
    "sigma_zz",
    "sigma_xz",
    "static_sigma_xx",
    "static_sigma_zz",
    "static_sigma_xz",
    "strain_rate_xx",
    "strain_rate_zz",
    "strain_rate_xz",
    "angle_stress_deg",
    "angle_strain_rate_deg",
    "ratio_xz_zz",
    "ratio_xx_zz",
    "solid_fraction",
    "mass",
    "sample_mass",
    "steps",
    "iterations",
    "residual",
];

/// Columns of `profile.csv` (column 0 of the grid, bottom row first; static stresses).
pub const PROFILE_COLUMNS: &[&str] = &[
    "row",
    "sample",
    "z",
    "solid_fraction",
    "u_x",
    "u_z",
    "sigma_xx",
    "sigma_zz",
    "sigma_xz",
    "strain_xx",
    "strain_zz",
    "strain_xz",
];

/// Fraction of the DEM shear-window rows, at its end, whose mean solid fraction is taken as
/// the critical solid fraction ηc.
pub const ETA_C_TAIL: f64 = 0.1;

/// The state of a DEM run at shear start, as the continuum model's initial state.
#[derive(Clone, Debug, PartialEq)]
pub struct DemInitialState {
    /// Index (0-based, data rows) of the row taken as shear start.
    pub row: usize,
    /// Its time, s.
    pub time: f64,
    /// Internal σzz at that row, Pa (becomes the initial σzz and the load).
    pub sigma_zz: f64,
    /// K0 (the `k0` column if it is filled at that row, else `ratio_xx_zz`, else
    /// `sigma_xx / sigma_zz`).
    pub k0: f64,
    /// Which column K0 came from.
    pub k0_column: &'static str,
    /// `solid_fraction_region` at that row.
    pub eta0: f64,
    /// Mean `solid_fraction_region` over the last [`ETA_C_TAIL`] of the rows from shear start
    /// to the end of the series (at least one row).
    pub eta_c: f64,
    /// Time span of the rows averaged for ηc, s.
    pub eta_c_window: (f64, f64),
    /// Number of rows averaged for ηc.
    pub eta_c_rows: usize,
    /// Last time of the series, s.
    pub t_last: f64,
}

/// A DEM series read from disk.
pub fn read_dem(path: &Path) -> Result<Table, String> {
    Table::from_csv(path).map_err(|e| format!("DEM series {}: {e}", path.display()))
}

/// The continuum's initial state from a DEM series (columns of `series.csv`).
///
/// Shear start is the first row with `stage` = 2 (shear), or, if there is no `stage` column
/// or no such row, the first row with `t ≥ shear_start`. At that row: σzz = `sigma_zz`,
/// K0 = `k0` (the value the DEM run recorded at shear start) or `ratio_xx_zz` or
/// `sigma_xx / sigma_zz`, η0 = `solid_fraction_region`. ηc is the mean of
/// `solid_fraction_region` over the last [`ETA_C_TAIL`] of the rows from shear start on: the
/// DEM's solid fraction at the end of its run, averaged over a few rows against the noise of
/// a small sample. (A DEM run that stops short of critical state gives an ηc between η0 and the
/// true one; `shearcell fit --params ...,eta_c` fits it instead.)
///
/// # Errors
/// A missing column, no row at or after shear start, or a non-finite or non-positive value at
/// that row, described in one line.
pub fn dem_initial_state(table: &Table, shear_start: f64) -> Result<DemInitialState, String> {
    let t = Column::Time.require(table, "the times")?;
    let szz = Column::SigmaZz.require(table, "the initial stress")?;
    let eta = Column::SolidFractionRegion.require(table, "η0 and ηc")?;
    let k0_col = Column::K0.read(table);
    let ratio_col = Column::RatioXxZz.read(table);
    let sxx_col = Column::SigmaXx.read(table);
    if k0_col.is_none() && ratio_col.is_none() && sxx_col.is_none() {
        return Err(format!(
            "DEM series has none of the columns '{}', '{}', '{}' (needed for K0)",
            Column::K0.name(),
            Column::RatioXxZz.name(),
            Column::SigmaXx.name()
        ));
    }
    if t.is_empty() {
        return Err("DEM series has no data rows".into());
    }
    let shear = f64::from(Stage::Shear as u32);
    let by_stage = Column::Stage
        .read(table)
        .and_then(|s| s.iter().position(|&v| v == shear));
    let row = by_stage
        .or_else(|| t.iter().position(|&v| v >= shear_start - 1e-9))
        .ok_or_else(|| {
            format!(
                "DEM series has no row at or after shear start (stage 2, or t ≥ {shear_start} s)"
            )
        })?;
    let time = t[row];
    let at = |v: f64, what: &str| -> Result<f64, String> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(format!(
                "DEM series: {what} at shear start (row {}, t = {time} s) is {v}, not a positive number",
                row + 1
            ))
        }
    };
    let sigma_zz = at(szz[row], Column::SigmaZz.name())?;
    let candidates = [
        (Column::K0.name(), k0_col.map(|k| k[row])),
        (Column::RatioXxZz.name(), ratio_col.map(|r| r[row])),
        ("sigma_xx/sigma_zz", sxx_col.map(|s| s[row] / sigma_zz)),
    ];
    let (k0_column, k0) = candidates
        .iter()
        .find(|(_, v)| v.is_some_and(f64::is_finite))
        .or_else(|| candidates.iter().find(|(_, v)| v.is_some()))
        .map(|(name, v)| (*name, v.unwrap_or(f64::NAN)))
        .expect("one of the K0 columns exists (checked above)");
    let k0 = at(k0, k0_column)?;
    let eta0 = at(eta[row], Column::SolidFractionRegion.name())?;
    // ηc: the tail of the rows from shear start on.
    let n = t.len() - row;
    let tail = ((n as f64 * ETA_C_TAIL).round() as usize).clamp(1, n);
    let first = t.len() - tail;
    let (mut sum, mut count) = (0.0, 0usize);
    for &v in &eta[first..] {
        if v.is_finite() {
            sum += v;
            count += 1;
        }
    }
    if count == 0 {
        return Err(format!(
            "DEM series: no solid_fraction_region value in the last {tail} rows (needed for ηc)"
        ));
    }
    let eta_c = sum / count as f64;
    if !(eta_c > 0.0 && eta_c < 1.0) {
        return Err(format!(
            "DEM series: final solid fraction {eta_c} is not in (0, 1)"
        ));
    }
    let t_last = t
        .iter()
        .rev()
        .copied()
        .find(|v| v.is_finite())
        .unwrap_or(time);
    Ok(DemInitialState {
        row,
        time,
        sigma_zz,
        k0,
        k0_column,
        eta0,
        eta_c,
        eta_c_window: (t[first], t[t.len() - 1]),
        eta_c_rows: count,
        t_last,
    })
}

fn check_positive(value: f64, option: &str, what: &str) -> Result<f64, String> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(format!("{option} {value} must be a positive {what}"))
    }
}

/// The parameters of `case` on a grid of `rows` × `columns`, with the DEM's initial state (if
/// any) and the explicit options applied, validated.
///
/// # Errors
/// An unknown case, a row count that is not a multiple of 11, or a parameter set the kernel
/// rejects, in one line.
pub fn resolve_params(
    case: &str,
    rows: usize,
    columns: usize,
    dem: Option<&DemInitialState>,
    m: &ModelArgs,
) -> Result<ContinuumParams, String> {
    let case = PaperCase::from_name(case)
        .map_err(|_| format!("unknown case '{case}' (expected dense or loose)"))?;
    let mut p = case.params();
    if rows == 0 || !rows.is_multiple_of(11) {
        return Err(format!(
            "--rows {rows} must be a positive multiple of 11 (the paper's grid refined)"
        ));
    }
    if columns == 0 {
        return Err("--columns must be at least 1".into());
    }
    let r = rows / 11;
    p.rows = rows;
    p.boundary_rows = r;
    p.cell_size = 0.1 / r as f64;
    p.columns = columns;
    if let Some(d) = dem {
        p.initial_sigma_zz = d.sigma_zz;
        p.external_load = d.sigma_zz;
        p.k0 = d.k0;
        p.eta0 = d.eta0;
        p.eta_c = d.eta_c;
    }
    let set = |field: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *field = v;
        }
    };
    set(&mut p.friction, m.friction);
    set(&mut p.friction_slope, m.friction_slope);
    set(&mut p.friction_min, m.friction_min);
    set(&mut p.friction_max, m.friction_max);
    set(&mut p.n_str, m.n_str);
    set(&mut p.chi_x, m.chi_x);
    set(&mut p.chi_z, m.chi_z);
    set(&mut p.damping_factor, m.damping);
    set(&mut p.damping_time, m.damping_time);
    set(&mut p.eta0, m.eta0);
    set(&mut p.eta_c, m.eta_c);
    set(&mut p.k0, m.k0);
    set(&mut p.initial_sigma_zz, m.sigma_zz);
    set(&mut p.external_load, m.load);
    set(&mut p.shear_rate, m.shear_rate);
    set(&mut p.shear_start, m.shear_start);
    set(&mut p.youngs_modulus, m.youngs_modulus);
    set(&mut p.poisson_ratio, m.poisson_ratio);
    set(&mut p.cohesion, m.cohesion);
    set(&mut p.solid_density, m.solid_density);
    set(&mut p.theta, m.theta);
    if m.closed_top {
        p.mass_flux = false;
    }
    p.validate()
        .map_err(|e| format!("invalid continuum parameters: {e}"))?;
    Ok(p)
}

/// Reads one parameter of a [`ContinuumParams`].
pub type ParamGetter = fn(&ContinuumParams) -> f64;

/// The `f64` options of [`ModelArgs`] and the parameter each sets, to write a command line
/// that reproduces a parameter set.
pub const MODEL_OPTIONS: &[(&str, ParamGetter)] = &[
    ("--friction", |p| p.friction),
    ("--friction-slope", |p| p.friction_slope),
    ("--friction-min", |p| p.friction_min),
    ("--friction-max", |p| p.friction_max),
    ("--n-str", |p| p.n_str),
    ("--chi-x", |p| p.chi_x),
    ("--chi-z", |p| p.chi_z),
    ("--damping", |p| p.damping_factor),
    ("--damping-time", |p| p.damping_time),
    ("--eta0", |p| p.eta0),
    ("--eta-c", |p| p.eta_c),
    ("--k0", |p| p.k0),
    ("--sigma-zz", |p| p.initial_sigma_zz),
    ("--load", |p| p.external_load),
    ("--shear-rate", |p| p.shear_rate),
    ("--shear-start", |p| p.shear_start),
    ("--youngs-modulus", |p| p.youngs_modulus),
    ("--poisson-ratio", |p| p.poisson_ratio),
    ("--cohesion", |p| p.cohesion),
    ("--solid-density", |p| p.solid_density),
    ("--theta", |p| p.theta),
];

/// The options (`--name=value`, shortest round-trip decimals) that turn `reference` into `p`
/// (model parameters only; the grid is not included).
pub fn differing_options(reference: &ContinuumParams, p: &ContinuumParams) -> Vec<String> {
    let mut out = Vec::new();
    for (option, get) in MODEL_OPTIONS {
        let v = get(p);
        if v.to_bits() != get(reference).to_bits() {
            out.push(format!("{option}={v:?}"));
        }
    }
    if reference.mass_flux && !p.mass_flux {
        out.push("--closed-top".into());
    }
    out
}

/// The shear start time the options imply (needed before the DEM series is read).
pub fn shear_start(case: &str, m: &ModelArgs) -> f64 {
    m.shear_start.unwrap_or_else(|| {
        PaperCase::from_name(case)
            .map(|c| c.params().shear_start)
            .unwrap_or(3.0)
    })
}

/// A note if the DEM's shear-start row is more than 0.05 s from the continuum's shear start
/// (e.g. a DEM run with another protocol: set `--shear-start`).
pub fn shear_start_note(d: &DemInitialState, p: &ContinuumParams) -> Option<String> {
    ((d.time - p.shear_start).abs() > 0.05).then(|| {
        format!(
            "note: the DEM's shear-start row is at t = {} s but the continuum shears from {} s (--shear-start)",
            d.time, p.shear_start
        )
    })
}

/// Number of steps of size `dt` that reach `t_end` (the last one may pass it by < `dt`).
pub fn step_count(t_end: f64, dt: f64) -> u64 {
    ((t_end / dt) * (1.0 - 1e-12)).ceil().max(1.0) as u64
}

/// Run the model from `t = 0` for `steps` steps of `dt`, calling `each` after every step with
/// the cell and the step's report.
///
/// # Errors
/// Invalid parameters or a failed step, with the time.
pub fn run_model(
    p: &ContinuumParams,
    dt: f64,
    steps: u64,
    mut each: impl FnMut(&ContinuumCell<Vec<f64>>, &StepReport),
) -> Result<ContinuumCell<Vec<f64>>, String> {
    let mut cell = ContinuumCell::new_heap(*p).map_err(|e| format!("continuum: {e}"))?;
    for _ in 0..steps {
        let report = cell
            .step(dt)
            .map_err(|e| format!("continuum step at t = {:.6} s: {e}", cell.time()))?;
        each(&cell, &report);
    }
    Ok(cell)
}

/// The values of one `continuum.csv` row ([`CONTINUUM_COLUMNS`]); NaN where undefined.
pub fn row_values(
    m: &ContinuumMeasurement,
    shearing: bool,
    steps: u64,
    iterations: u32,
    residual: f64,
) -> Vec<f64> {
    let o = |v: Option<f64>| v.unwrap_or(f64::NAN);
    vec![
        m.time,
        if shearing { 1.0 } else { 0.0 },
        m.nominal_shear_strain,
        m.sigma_xx,
        m.sigma_zz,
        m.sigma_xz,
        m.static_sigma_xx,
        m.static_sigma_zz,
        m.static_sigma_xz,
        m.strain_rate_xx,
        m.strain_rate_zz,
        m.strain_rate_xz,
        o(m.principal_stress_angle_deg),
        o(m.principal_strain_rate_angle_deg),
        o(m.stress_ratio),
        o(m.lateral_ratio),
        m.eta,
        m.mass,
        m.sample_mass,
        steps as f64,
        iterations as f64,
        residual,
    ]
}

/// A continuum run's time series and final profile.
#[derive(Clone, Debug)]
pub struct ContinuumRun {
    /// Rows of `continuum.csv` ([`CONTINUUM_COLUMNS`]), the first at `t = 0`.
    pub rows: Vec<Vec<f64>>,
    /// Profile of column 0 at the end.
    pub profile: Vec<RowProfile>,
    /// Boundary rows (at each end) of the grid, for the `sample` flag of the profile.
    pub boundary_rows: usize,
}

impl ContinuumRun {
    /// The series as a [`Table`] (for figures).
    pub fn table(&self) -> Table {
        let cols = CONTINUUM_COLUMNS
            .iter()
            .enumerate()
            .map(|(j, name)| (*name, self.rows.iter().map(|r| r[j]).collect()))
            .collect();
        Table::from_columns(cols).expect("rows of equal length")
    }
}

/// Run `p` to `t_end` with steps of `dt`, keeping a row every `output_interval` (rounded to a
/// whole number of steps, at least one) and after the last step.
///
/// # Errors
/// As [`run_model`].
pub fn simulate(
    p: &ContinuumParams,
    dt: f64,
    t_end: f64,
    output_interval: f64,
) -> Result<ContinuumRun, String> {
    let steps = step_count(t_end, dt);
    let every = ((output_interval / dt).round() as u64).max(1);
    let mut rows = Vec::new();
    {
        let cell = ContinuumCell::new_heap(*p).map_err(|e| format!("continuum: {e}"))?;
        rows.push(row_values(&cell.measure(), false, 0, 0, 0.0));
    }
    let mut max_iter = 0u32;
    let cell = run_model(p, dt, steps, |cell, report| {
        max_iter = max_iter.max(report.iterations);
        let n = cell.steps();
        if n.is_multiple_of(every) || n == steps {
            rows.push(row_values(
                &cell.measure(),
                cell.driven_speed() != 0.0,
                n,
                max_iter,
                report.residual,
            ));
            max_iter = 0;
        }
    })?;
    let mut profile = vec![RowProfile::default(); p.rows];
    cell.profile(0, &mut profile).map_err(|e| e.to_string())?;
    Ok(ContinuumRun {
        rows,
        profile,
        boundary_rows: p.boundary_rows,
    })
}

/// A number as written in the CSV files: the shortest decimal that reads back to the same
/// `f64`, empty for NaN or infinite.
pub fn cell_text(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else {
        String::new()
    }
}

/// Write a CSV file of `header` and `rows` (NaN as empty cells).
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> Result<(), String> {
    let err = |e: csv::Error| format!("cannot write {}: {e}", path.display());
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    w.write_record(header).map_err(err)?;
    for r in rows {
        w.write_record(r.iter().map(|&v| cell_text(v)))
            .map_err(err)?;
    }
    w.flush()
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Write `continuum.csv` and `profile.csv` of `run` into `dir`.
pub fn write_run(dir: &Path, run: &ContinuumRun, prefix: &str) -> Result<(), String> {
    write_csv(
        &dir.join(format!("{prefix}continuum.csv")),
        CONTINUUM_COLUMNS,
        &run.rows,
    )?;
    let n = run.profile.len();
    let b = run.boundary_rows;
    let rows: Vec<Vec<f64>> = run
        .profile
        .iter()
        .enumerate()
        .map(|(j, r)| {
            vec![
                j as f64,
                if j >= b && j + b < n { 1.0 } else { 0.0 },
                r.z,
                r.eta,
                r.u_x,
                r.u_z,
                r.sigma_xx,
                r.sigma_zz,
                r.sigma_xz,
                r.strain_xx,
                r.strain_zz,
                r.strain_xz,
            ]
        })
        .collect();
    write_csv(
        &dir.join(format!("{prefix}profile.csv")),
        PROFILE_COLUMNS,
        &rows,
    )
}

/// `name = value` lines of every parameter (shortest round-trip decimals).
pub fn params_text(p: &ContinuumParams) -> String {
    let mut s = String::new();
    let mut f = |name: &str, v: String| {
        let _ = writeln!(s, "{name} = {v}");
    };
    f("columns", p.columns.to_string());
    f("rows", p.rows.to_string());
    f("cell_size", format!("{:?}", p.cell_size));
    f("boundary_rows", p.boundary_rows.to_string());
    f("external_load", format!("{:?}", p.external_load));
    f("shear_rate", format!("{:?}", p.shear_rate));
    f("shear_start", format!("{:?}", p.shear_start));
    f("mass_flux", p.mass_flux.to_string());
    f("youngs_modulus", format!("{:?}", p.youngs_modulus));
    f("poisson_ratio", format!("{:?}", p.poisson_ratio));
    f("cohesion", format!("{:?}", p.cohesion));
    f("solid_density", format!("{:?}", p.solid_density));
    f("friction", format!("{:?}", p.friction));
    f("friction_slope", format!("{:?}", p.friction_slope));
    f("friction_min", format!("{:?}", p.friction_min));
    f("friction_max", format!("{:?}", p.friction_max));
    f("damping_factor", format!("{:?}", p.damping_factor));
    f("damping_time", format!("{:?}", p.damping_time));
    f("n_str", format!("{:?}", p.n_str));
    f("chi_x", format!("{:?}", p.chi_x));
    f("chi_z", format!("{:?}", p.chi_z));
    f("eta0", format!("{:?}", p.eta0));
    f("eta_c", format!("{:?}", p.eta_c));
    f("k0", format!("{:?}", p.k0));
    f("initial_sigma_zz", format!("{:?}", p.initial_sigma_zz));
    f("theta", format!("{:?}", p.theta));
    f("tolerance", format!("{:?}", p.tolerance));
    f("max_iterations", p.max_iterations.to_string());
    s
}

/// Lines describing where the DEM-derived values came from.
pub fn dem_text(path: &Path, d: &DemInitialState) -> String {
    format!(
        "dem = {}\n\
         dem_shear_start_row = {}\n\
         dem_shear_start_t = {:?}\n\
         dem_sigma_zz = {:?}\n\
         dem_k0 = {:?}\n\
         dem_k0_column = {}\n\
         dem_eta0 = {:?}\n\
         dem_eta_c = {:?}\n\
         dem_eta_c_rule = mean solid_fraction_region over the last {} rows, t = {:?}..{:?} s\n",
        path.display(),
        d.row + 1,
        d.time,
        d.sigma_zz,
        d.k0,
        d.k0_column,
        d.eta0,
        d.eta_c,
        d.eta_c_rows,
        d.eta_c_window.0,
        d.eta_c_window.1,
    )
}

/// Check a time-like option.
pub fn check_time(value: f64, option: &str) -> Result<f64, String> {
    check_positive(value, option, "time")
}

/// `shearcell continuum`.
pub fn run(args: &ContinuumArgs) -> Result<(), String> {
    check_time(args.dt, "--dt")?;
    check_time(args.output_interval, "--output-interval")?;
    if let Some(t) = args.t_end {
        check_time(t, "--t-end")?;
    }
    let dem = match &args.dem {
        Some(path) => {
            let table = read_dem(path)?;
            let init = dem_initial_state(&table, shear_start(&args.case, &args.model))
                .map_err(|e| format!("{}: {e}", path.display()))?;
            Some((path.clone(), table, init))
        }
        None => None,
    };
    let p = resolve_params(
        &args.case,
        args.rows,
        args.columns,
        dem.as_ref().map(|(_, _, d)| d),
        &args.model,
    )?;
    if let Some(note) = dem.as_ref().and_then(|(_, _, d)| shear_start_note(d, &p)) {
        println!("{note}");
    }
    let t_end = args
        .t_end
        .or(dem.as_ref().map(|(_, _, d)| d.t_last))
        .unwrap_or(10.0);
    let t_end = check_time(t_end, "--t-end")?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let run = simulate(&p, args.dt, t_end, args.output_interval)?;
    write_run(&args.out, &run, "")?;
    let mut text = format!(
        "case = {}\ndt = {:?}\nt_end = {:?}\n",
        args.case.to_ascii_lowercase(),
        args.dt,
        t_end
    );
    if let Some((path, _, d)) = &dem {
        text.push_str(&dem_text(path, d));
    }
    text.push_str(&params_text(&p));
    std::fs::write(args.out.join("params.txt"), &text)
        .map_err(|e| format!("cannot write params.txt: {e}"))?;
    let title = args.title.clone().unwrap_or_else(|| {
        let mut t = format!(
            "Continuum, {} case: μ = {}, η0 = {:.3}, ηc = {:.3}, K0 = {:.2}",
            args.case.to_ascii_lowercase(),
            p.friction,
            p.eta0,
            p.eta_c,
            p.k0
        );
        if let Some((path, _, _)) = &dem {
            let _ = write!(t, " — DEM {}", series_label(path));
        }
        t
    });
    let t_min = args.t_min.unwrap_or(p.shear_start - 0.2);
    continuum_figure(
        &title,
        &run.table(),
        dem.as_ref().map(|(_, t, _)| t),
        Some(t_min),
    )
    .write_svg(&args.out.join("figure.svg"))
    .map_err(|e| format!("figure.svg: {e}"))?;
    let last = run.rows.last().expect("at least the initial row");
    let col = |name: &str| last[CONTINUUM_COLUMNS.iter().position(|c| *c == name).unwrap()];
    println!(
        "t = {:.3} s: σzz = {:.1} Pa, σxz/σzz = {:.4}, stress direction = {:.2}°, η = {:.5}",
        col("t"),
        col("sigma_zz"),
        col("ratio_xz_zz"),
        col("angle_stress_deg"),
        col("solid_fraction")
    );
    println!(
        "wrote {}/continuum.csv, profile.csv, params.txt, figure.svg",
        args.out.display()
    );
    Ok(())
}
