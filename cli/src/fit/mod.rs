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
//!
//! The files: this one holds the command (options, stages, reports); `params` the fitted
//! parameters and their bounds, `target` the DEM curves and the residuals, `solve` the
//! problem and the multi-start minimisation.

mod params;
mod solve;
mod target;

pub use params::{FitParam, apply_bounds, parse_params};
pub use solve::{FitOptions, FitOutcome, Problem, fit};
pub use target::{DEM_COLUMNS, QUANTITIES, SCALES, Target, angle_difference};

use crate::continuum_cmd::{self as cc, DemInitialState, ModelArgs};
use crate::figure::{Table, continuum_figure};
use crate::series::Column;
use crate::summary::series_label;
use clap::Args;
use shearcell_kernel::continuum::ContinuumParams;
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
    let t_first = Column::Time
        .read(&table)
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

    // Figures are titled by the DEM run (its summary.txt) and the case, never by its path.
    let dem_name = series_label(&args.dem);
    let case = args.case.to_ascii_lowercase();
    let write = |prefix: &str, what: &str, problem: &Problem, x: &[f64]| {
        let values: Vec<String> = problem
            .free
            .iter()
            .zip(x)
            .map(|(f, v)| format!("{} = {v:.4}", f.name()))
            .collect();
        let title = format!("{what} ({case} case) to {dem_name}: {}", values.join(", "));
        write_fitted_run(
            &args.out,
            prefix,
            &problem.params(x),
            args.dt,
            t1,
            &table,
            &title,
        )
    };
    let s0 = &stages[0];
    write("", "Continuum fit", &s0.problem, &s0.outcome.x)?;
    // The starting values may not run (e.g. outside the kernel's limits): best effort.
    if s0.outcome.start_cost.is_finite() {
        write(
            "start_",
            "Continuum at the starting values",
            &s0.problem,
            &s0.outcome.start,
        )?;
    }
    if let Some(s1) = stages.get(1) {
        write(
            "eta_friction_",
            "Continuum fit with μ(η)",
            &s1.problem,
            &s1.outcome.x,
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
