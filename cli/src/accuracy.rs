//! `shearcell accuracy`: run time against error of the DEM shear cell.
//!
//! Sweeps the knobs that trade speed for accuracy — time step (fraction of the contact
//! time), normal stiffness, neighbour skin, output interval and, for polyhedra, the contact
//! manifold — and for each setting reports the run time and the error of what users read off
//! the cell (σxz/σzz and solid fraction against shear strain, the principal stress direction,
//! K0) against a reference run (small time step, stiffer contacts). Every setting runs for
//! several seeds, and the error is set against the sample-to-sample scatter of the reference
//! runs: an error below the scatter is free speed.

use crate::cputime::process_cpu_seconds;
use crate::pool::{PoolKind, StepPool};
use clap::Args;
use shearcell_cli::figure::{ScatterPoint, scatter_figure};
use shearcell_cli::series::{Column, RowSource};
use shearcell_cli::stats::median;
use shearcell_kernel::contact::ManifoldMode;
use shearcell_kernel::{
    Heap, ProtocolRun, SampleDef, Scenario, ShearCell, ShearProtocol, Stage, WallId,
};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Options of `shearcell accuracy`.
#[derive(Args, Debug)]
pub struct AccuracyArgs {
    /// spheres-dense, spheres-loose, mix-dense or mix-loose.
    #[arg(long, default_value = "spheres-dense")]
    pub scenario: String,
    /// Particles per sample.
    #[arg(long, default_value_t = 1500)]
    pub particles: usize,
    /// Seeds per setting.
    #[arg(long, default_value_t = 3)]
    pub seeds: u64,
    /// Shear strain at which runs stop.
    #[arg(long, default_value_t = 0.12)]
    pub strain: f64,
    /// Threads per run.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Output directory (table, SVG plot).
    #[arg(long, default_value = "runs/accuracy")]
    pub out: PathBuf,
    /// Only these settings (comma-separated labels; default: all).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
}

/// One point of the sweep.
#[derive(Clone, Debug)]
struct Setting {
    label: String,
    knob: &'static str,
    dt_fraction: f64,
    stiffness_factor: f64,
    skin_fraction: f64,
    interval: f64,
    manifold: ManifoldMode,
}

impl Setting {
    fn base(label: &str, knob: &'static str, default_dt: f64) -> Self {
        Setting {
            label: label.into(),
            knob,
            dt_fraction: default_dt,
            stiffness_factor: 1.0,
            skin_fraction: 0.125,
            interval: 0.01,
            manifold: ManifoldMode::MultiPoint,
        }
    }
}

/// The curves compared against shear strain, as the `series.csv` columns they are (in the
/// order of the table's error columns).
const CURVES: [Column; 3] = [
    Column::RatioXzZz,
    Column::SolidFractionCell,
    Column::AngleStressDeg,
];

/// What a run gives: the [`CURVES`] against shear strain, K0 and the cost.
struct Outcome {
    strain: Vec<f64>,
    curves: [Vec<f64>; 3],
    k0: f64,
    cpu_seconds: f64,
    inertial: f64,
}

/// A quick protocol: compress fast, switch friction on at 0.8 s, shear from 1.0 s.
fn protocol_of(def: &SampleDef) -> ShearProtocol {
    ShearProtocol {
        approach_velocity: 0.3,
        load_change_time: if def.scenario.is_dense() { 0.8 } else { 0.0 },
        friction_start_time: if def.scenario.is_dense() { 0.8 } else { 0.0 },
        shear_start_time: 1.0,
        ..def.protocol()
    }
}

fn simulate(
    scenario: Scenario,
    particles: usize,
    seed: u64,
    s: &Setting,
    strain_end: f64,
    pool: &StepPool,
) -> Result<Outcome, String> {
    let mut def = SampleDef::scaled(scenario, particles);
    def.seed = seed;
    def.time_step_fraction = s.dt_fraction;
    def.skin_fraction = s.skin_fraction;
    def.law.normal_stiffness *= s.stiffness_factor;
    let mut cell_def = def.cell_def();
    cell_def.manifold = s.manifold;
    let buffers =
        shearcell_cli::memory::buffers_for(&def.capacity(), &format!("{particles} particles"))?;
    let mut cell: ShearCell<Heap> =
        ShearCell::new(&cell_def, buffers).map_err(|e| e.to_string())?;
    def.populate(&mut cell).map_err(|e| e.to_string())?;
    let protocol = protocol_of(&def);
    let mut run = ProtocolRun::start(protocol, &mut cell).map_err(|e| e.to_string())?;
    let steps_per_row = ((s.interval / cell.time_step()).round() as usize).max(1);
    let t_end = protocol.shear_start_time + strain_end / protocol.shear_rate;
    let mut out = Outcome {
        strain: Vec::new(),
        curves: Default::default(),
        k0: f64::NAN,
        cpu_seconds: 0.0,
        inertial: f64::NAN,
    };
    let cpu0 = process_cpu_seconds();
    let mut x0 = None;
    let mut inertial = Vec::new();
    while cell.time() < t_end {
        for _ in 0..steps_per_row {
            run.update(&mut cell).map_err(|e| e.to_string())?;
            cell.step_parallel(pool).map_err(|e| e.to_string())?;
        }
        if cell.time() + 0.5 * cell.time_step() < protocol.shear_start_time {
            continue;
        }
        let region = cell.central_region(0.8).map_err(|e| e.to_string())?;
        let m = cell.measure(&region).map_err(|e| e.to_string())?;
        let rel = cell.wall(WallId::Bottom).displacement.x - cell.wall(WallId::Top).displacement.x;
        let x_start = *x0.get_or_insert(rel);
        let row = RowSource {
            measurement: &m,
            interval_strain_rate: None,
            stage: run.stage() as u32,
            shear_strain: (rel - x_start) / cell.gap(),
            k0: None,
        };
        if out.k0.is_nan() {
            out.k0 = Column::RatioXxZz.value(&row);
        }
        if run.stage() == Stage::Shear {
            inertial.push(Column::InertialNumber.value(&row));
        }
        out.strain.push(row.shear_strain);
        for (curve, column) in out.curves.iter_mut().zip(CURVES) {
            curve.push(column.value(&row));
        }
    }
    out.cpu_seconds = process_cpu_seconds() - cpu0;
    inertial.retain(|x| x.is_finite());
    if !inertial.is_empty() {
        out.inertial = inertial.iter().sum::<f64>() / inertial.len() as f64;
    }
    Ok(out)
}

/// Linear interpolation of `(x, y)` at `at` (x increasing).
fn interpolate(x: &[f64], y: &[f64], at: f64) -> f64 {
    match x.iter().position(|&v| v >= at) {
        None => f64::NAN,
        Some(0) => y[0],
        Some(k) => {
            let w = (at - x[k - 1]) / (x[k] - x[k - 1]);
            y[k - 1] + w * (y[k] - y[k - 1])
        }
    }
}

/// Root-mean-square difference of curve `k` of two runs on a common strain grid.
fn rms_difference(a: &Outcome, b: &Outcome, k: usize, strain: f64) -> f64 {
    let grid: Vec<f64> = (1..=40).map(|k| strain * k as f64 / 40.0).collect();
    let mut sum = 0.0;
    let mut count = 0;
    for g in grid {
        let (u, v) = (
            interpolate(&a.strain, &a.curves[k], g),
            interpolate(&b.strain, &b.curves[k], g),
        );
        if u.is_finite() && v.is_finite() {
            sum += (u - v) * (u - v);
            count += 1;
        }
    }
    if count == 0 {
        f64::NAN
    } else {
        (sum / count as f64).sqrt()
    }
}

/// The errors of `run` against `reference`: the RMS difference of each of the [`CURVES`],
/// then the difference of K0.
fn errors(run: &Outcome, reference: &Outcome, strain: f64) -> [f64; 4] {
    let curve = |k| rms_difference(run, reference, k, strain);
    [curve(0), curve(1), curve(2), (run.k0 - reference.k0).abs()]
}

/// Run the sweep.
pub fn run(args: &AccuracyArgs) -> Result<(), String> {
    let scenario = Scenario::from_name(&args.scenario)
        .ok_or_else(|| format!("unknown scenario '{}'", args.scenario))?;
    if args.particles < 100
        || args.seeds == 0
        || args.strain.is_nan()
        || args.strain <= 0.0
        || args.threads == 0
    {
        return Err("--particles ≥ 100, --seeds ≥ 1, --strain > 0 and --threads ≥ 1".into());
    }
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let pool = StepPool::new(PoolKind::Builtin, args.threads)?;
    let default_dt = SampleDef::paper(scenario).time_step_fraction;
    let mut settings = vec![Setting::base("default", "default", default_dt)];
    for f in [0.5, 1.5, 2.0, 3.0] {
        let mut s = Setting::base(&format!("dt x{f}"), "time step", default_dt);
        s.dt_fraction = default_dt * f;
        if s.dt_fraction <= shearcell_kernel::cell::STABLE_FRACTION_OF_CONTACT_TIME {
            settings.push(s);
        }
    }
    for f in [0.25, 0.5, 2.0, 4.0] {
        let mut s = Setting::base(&format!("k_n x{f}"), "stiffness", default_dt);
        s.stiffness_factor = f;
        settings.push(s);
    }
    for (k, f) in [(2.0, 2.0), (2.0, 3.0), (4.0, 3.0)] {
        let mut s = Setting::base(
            &format!("k_n x{k} + dt x{f}"),
            "stiffness and time step",
            default_dt,
        );
        s.stiffness_factor = k;
        s.dt_fraction = default_dt * f;
        if s.dt_fraction <= shearcell_kernel::cell::STABLE_FRACTION_OF_CONTACT_TIME {
            settings.push(s);
        }
    }
    for skin in [0.05, 0.25] {
        let mut s = Setting::base(&format!("skin {skin} d"), "skin", default_dt);
        s.skin_fraction = skin;
        settings.push(s);
    }
    for interval in [0.002, 0.05] {
        let mut s = Setting::base(
            &format!("output every {interval} s"),
            "output interval",
            default_dt,
        );
        s.interval = interval;
        settings.push(s);
    }
    if scenario.is_mix() {
        let mut s = Setting::base("single-point manifold", "manifold", default_dt);
        s.manifold = ManifoldMode::SinglePoint;
        settings.push(s);
    }
    if !args.only.is_empty() {
        settings.retain(|s| s.label == "default" || args.only.contains(&s.label));
    }
    // Reference: four times stiffer contacts (the first sweep showed the error is dominated
    // by contact softness, so the reference must be well beyond every swept stiffness but
    // one) and half the default time step (as a fraction of the stiffer contact time).
    let mut reference = Setting::base("reference", "reference", default_dt / 2.0);
    reference.stiffness_factor = 4.0;
    let mut refs = Vec::new();
    for seed in 1..=args.seeds {
        eprintln!("reference, seed {seed} ...");
        refs.push(pool.install(|| {
            simulate(
                scenario,
                args.particles,
                seed,
                &reference,
                args.strain,
                &pool,
            )
        })?);
    }
    // Sample-to-sample scatter: RMS difference between reference runs of different seeds.
    let mut scatter = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    for a in 0..refs.len() {
        for b in a + 1..refs.len() {
            for (q, e) in scatter
                .iter_mut()
                .zip(errors(&refs[a], &refs[b], args.strain))
            {
                q.push(e);
            }
        }
    }
    let scatter: Vec<f64> = scatter
        .into_iter()
        .map(|v| median(v) / std::f64::consts::SQRT_2)
        .collect();
    let mut table = String::new();
    writeln!(
        table,
        "| setting | CPU s per run | σxz/σzz error | η error | angle error (°) | K0 error | max error / scatter |"
    )
    .unwrap();
    writeln!(table, "|---|---:|---:|---:|---:|---:|---:|").unwrap();
    writeln!(
        table,
        "| reference (dt/2, 4 k_n) | {:.1} | scatter {:.4} | scatter {:.5} | scatter {:.2} | scatter {:.3} | — |",
        median(refs.iter().map(|r| r.cpu_seconds)),
        scatter[0],
        scatter[1],
        scatter[2],
        scatter[3]
    )
    .unwrap();
    let mut points = Vec::new();
    for s in &settings {
        let mut costs = Vec::new();
        let mut errs = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
        let mut inertial = Vec::new();
        for (k, seed) in (1..=args.seeds).enumerate() {
            eprintln!("{}, seed {seed} ...", s.label);
            let o =
                pool.install(|| simulate(scenario, args.particles, seed, s, args.strain, &pool))?;
            for (q, e) in errs.iter_mut().zip(errors(&o, &refs[k], args.strain)) {
                q.push(e);
            }
            costs.push(o.cpu_seconds);
            inertial.push(o.inertial);
        }
        let e: Vec<f64> = errs.into_iter().map(median).collect();
        let worst = (0..4).map(|q| e[q] / scatter[q]).fold(0.0f64, f64::max);
        let cost = median(costs);
        writeln!(
            table,
            "| {} | {:.1} | {:.4} | {:.5} | {:.2} | {:.3} | {:.2} |",
            s.label, cost, e[0], e[1], e[2], e[3], worst
        )
        .unwrap();
        points.push(ScatterPoint {
            group: s.knob.to_string(),
            label: s.label.clone(),
            x: worst,
            y: cost,
        });
        if s.label == "default" {
            writeln!(
                table,
                "<!-- inertial number (mean over shear, default setting): {:.2e} -->",
                median(inertial)
            )
            .unwrap();
        }
    }
    let header = format!(
        "shearcell accuracy: {} with {} particles, {} seeds, shear to strain {}; errors are RMS \
         differences from the reference run of the same seed (median over seeds); scatter is the \
         RMS difference between reference runs of different seeds / √2.\n\n",
        scenario.name(),
        args.particles,
        args.seeds,
        args.strain
    );
    let text = header + &table;
    std::fs::write(args.out.join("accuracy.md"), &text).map_err(|e| e.to_string())?;
    scatter_figure(
        &format!("Run time against error — {}", scenario.name()),
        "largest error / sample-to-sample scatter",
        "CPU seconds per run",
        &points,
        true,
    )
    .write_svg(&args.out.join("accuracy.svg"))
    .map_err(|e| e.to_string())?;
    print!("{text}");
    Ok(())
}
