//! `shearcell reproduce --out DIR`: the paper at its own scale in one command. Runs the four
//! DEM scenarios (spheres-dense, spheres-loose, mix-dense, mix-loose; 5000 particles and the
//! paper's protocol by default), the continuum cases of Figs. 9–10 (the paper's parameters,
//! and started from the two mix runs' state with the paper's μ = 0.4), fits the continuum
//! to the two mix runs, and writes `DIR/report.md`: for each number and statement the paper
//! makes about Figs. 4–10, the paper's value, shearcell's and a computed verdict
//! ([`checks`]).
//!
//! Resumable: a scenario whose directory holds a complete `summary.txt` of the same
//! scenario, particle count, seed and end time is not rerun, nor a fit newer than its DEM
//! series. One progress bar covers the whole job.

mod checks;

use crate::run::{Completion, Progress, RunArgs, build_cell, run_cell, sample_def};
use clap::{Args, Parser};
use indicatif::{ProgressBar, ProgressStyle};
use shearcell_cli::continuum_cmd::ContinuumArgs;
use shearcell_cli::fit::FitArgs;
use shearcell_cli::summary::{RunName, SUMMARY_FILE, summary_value};
use std::path::{Path, PathBuf};

/// The four DEM scenarios of the paper, in the order they are run.
pub const SCENARIOS: [&str; 4] = ["spheres-dense", "spheres-loose", "mix-dense", "mix-loose"];

/// Cost of a particle-step of the mixture relative to one of spheres (docs/performance.md:
/// about 8×), for the progress bar only.
const MIX_STEP_WEIGHT: u64 = 8;

/// Progress-bar units of one fit second (a fit runs at most its time limit), roughly the
/// particle-steps of spheres a core does in a second.
const FIT_UNITS_PER_SECOND: u64 = 1_000_000;

/// Options of `shearcell reproduce`.
#[derive(Args, Debug, Clone)]
pub struct ReproduceArgs {
    /// Output directory: one subdirectory per run, and report.md.
    #[arg(long)]
    pub out: PathBuf,
    /// Particles of each DEM run (the paper: 5000; the cell scales with the cube root).
    #[arg(long, default_value_t = 5000)]
    pub particles: i64,
    /// End time of each DEM run, s (the paper: 6, shear from 3.0 s).
    #[arg(long, default_value_t = 6.0)]
    pub t_end: f64,
    /// Threads of each run (0: one per core; the results do not depend on it).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Seed of the random samples.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Scenarios to run (comma separated; default all four). The report marks what is
    /// missing.
    #[arg(long, value_delimiter = ',', default_values_t = SCENARIOS.map(String::from))]
    pub scenarios: Vec<String>,
    /// Wall-clock limit of each continuum fit, s.
    #[arg(long, default_value_t = 120.0)]
    pub fit_time_limit: f64,
    /// Do not draw the progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Wall-clock minutes between checkpoints of each DEM run (0: none); an interrupted job
    /// run again continues its unfinished run from its last checkpoint.
    #[arg(long, default_value_t = 10.0)]
    pub checkpoint_minutes: f64,
    /// Stop with a checkpoint once the job has taken this many wall-clock minutes (checked
    /// at the DEM runs' output rows); run the same command again to continue.
    #[arg(long)]
    pub wall_limit_minutes: Option<f64>,
    /// Rough shearing walls in every DEM run (`run --rough-walls`).
    #[arg(long)]
    pub rough_walls: bool,
    /// Friction coefficient of the front and back walls in every DEM run (default 0.9).
    /// With `--rough-walls --side-wall-friction 0` the dense runs follow the paper's
    /// statements about the walls and the stress rotation (docs/reproduction.md).
    #[arg(long)]
    pub side_wall_friction: Option<f64>,
}

/// Whether `dir` holds a finished run of `name` to `t_end` with `reading` (a complete
/// summary and a series).
fn finished(dir: &Path, name: &RunName, t_end: f64, reading: &str) -> bool {
    let Ok(text) = std::fs::read_to_string(dir.join(SUMMARY_FILE)) else {
        return false;
    };
    RunName::parse(&text).as_ref() == Some(name)
        && summary_value(&text, "t_end_s").and_then(|v| v.parse::<f64>().ok()) == Some(t_end)
        && summary_value(&text, "reading").unwrap_or("default") == reading
        && summary_value(&text, "state_hash").is_some_and(|h| !h.is_empty())
        && dir.join(shearcell_cli::series::SERIES_FILE).exists()
}

fn run_args(args: &ReproduceArgs, scenario: &str, out: PathBuf) -> RunArgs {
    RunArgs {
        scenario: scenario.to_owned(),
        particles: args.particles,
        t_end: args.t_end,
        seed: args.seed,
        out: Some(out),
        output_interval: 0.01,
        vtk_times: Vec::new(),
        cell_length: None,
        size_spread: 0.05,
        dt_fraction: None,
        skin_fraction: 0.125,
        stiffness: None,
        side_wall_friction: args.side_wall_friction,
        friction: None,
        rough_walls: args.rough_walls,
        frictionless_stage: crate::run::FrictionlessStage::All,
        manifold: crate::run::ManifoldChoice::Multi,
        quiet: true,
        threads: args.threads,
        pool: crate::pool::PoolKind::Builtin,
        checkpoint_minutes: args.checkpoint_minutes,
        wall_limit_minutes: None,
    }
}

/// Parse `words` as the options of a subcommand's argument struct.
fn parse_args<A: Args>(words: &[String]) -> Result<A, String> {
    #[derive(Parser)]
    struct Wrap<A: Args> {
        #[command(flatten)]
        inner: A,
    }
    let argv = std::iter::once("shearcell".to_owned()).chain(words.iter().cloned());
    Wrap::<A>::try_parse_from(argv)
        .map(|w| w.inner)
        .map_err(|e| e.to_string())
}

fn words(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| (*s).to_owned()).collect()
}

fn path_word(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// Run the whole job.
pub fn run(args: &ReproduceArgs) -> Result<(), String> {
    if args.particles <= 0 {
        return Err(format!(
            "--particles {} must be a positive count",
            args.particles
        ));
    }
    if !(args.t_end.is_finite() && args.t_end > 0.0) {
        return Err(format!("--t-end {} must be a positive time", args.t_end));
    }
    crate::run::check_checkpoint_options(args.checkpoint_minutes, args.wall_limit_minutes)?;
    if !(args.fit_time_limit.is_finite() && args.fit_time_limit > 0.0) {
        return Err(format!(
            "--fit-time-limit {} must be a positive time",
            args.fit_time_limit
        ));
    }
    if let Some(s) = args
        .scenarios
        .iter()
        .find(|s| !SCENARIOS.contains(&s.as_str()))
    {
        return Err(format!(
            "--scenarios: unknown scenario '{s}' (expected {})",
            SCENARIOS.join(", ")
        ));
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let pool = crate::pool::StepPool::new(crate::pool::PoolKind::Builtin, args.threads)?;
    pool.install(|| run_in(args, &pool))
}

/// A DEM run still to do.
struct Pending {
    args: RunArgs,
    def: shearcell_kernel::SampleDef,
    cell: shearcell_kernel::ShearCell<shearcell_kernel::Heap>,
    dir: PathBuf,
    weight: u64,
    units: u64,
}

fn run_in(args: &ReproduceArgs, pool: &crate::pool::StepPool) -> Result<(), String> {
    let mut log = Vec::new();
    let mut pending = Vec::new();
    for scenario in SCENARIOS
        .iter()
        .filter(|s| args.scenarios.iter().any(|a| a == *s))
    {
        let dir = args.out.join(scenario);
        let run = run_args(args, scenario, dir.clone());
        let def = sample_def(&run)?;
        if finished(&dir, &RunName::of(&def), args.t_end, &run.reading()) {
            log.push(format!(
                "{scenario}: finished run found in {}, not rerun",
                dir.display()
            ));
            continue;
        }
        std::fs::create_dir_all(&dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        let cell = build_cell(&def)?;
        let steps = (args.t_end / cell.time_step()).ceil() as u64;
        let weight = if def.scenario.is_mix() {
            MIX_STEP_WEIGHT
        } else {
            1
        };
        let units = steps * cell.len() as u64 * weight;
        pending.push(Pending {
            args: run,
            def,
            cell,
            dir,
            weight,
            units,
        });
    }
    let mix_runs: Vec<&str> = ["mix-dense", "mix-loose"]
        .into_iter()
        .filter(|s| {
            args.out.join(s).join(SUMMARY_FILE).exists()
                || pending.iter().any(|p| p.args.scenario == *s)
        })
        .collect();
    let fit_units = (args.fit_time_limit as u64).max(1) * FIT_UNITS_PER_SECOND;
    let total: u64 =
        pending.iter().map(|p| p.units).sum::<u64>() + fit_units * mix_runs.len() as u64;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total.max(1))
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% {msg} ETA {eta}",
        )
        .map_err(|e| e.to_string())?,
    );
    let note = |line: &str| {
        if args.quiet {
            println!("{line}");
        } else {
            bar.println(line);
        }
    };
    for line in &log {
        note(line);
    }
    let mut position = 0;
    let job_started = std::time::Instant::now();
    for mut p in pending {
        let progress = Progress {
            bar: &bar,
            start: position,
            weight: p.weight,
            label: format!("{}: ", p.args.scenario),
        };
        p.args.wall_limit_minutes = args
            .wall_limit_minutes
            .map(|w| (w - job_started.elapsed().as_secs_f64() / 60.0).max(0.0));
        let done = run_cell(&p.args, pool, &p.def, &mut p.cell, &p.dir, Some(&progress))?;
        if done == Completion::Stopped {
            bar.finish_and_clear();
            println!(
                "stopped at the wall-clock limit with a checkpoint in {}; run the same \
                 command again to continue",
                p.dir.display()
            );
            return Ok(());
        }
        position += p.units;
        bar.set_position(position);
        note(&format!("{}: done ({})", p.args.scenario, p.dir.display()));
    }

    // The continuum of Figs. 9–10: the paper's parameters, then from each mix run's state.
    bar.set_message("continuum cases");
    for case in ["dense", "loose"] {
        let out = args.out.join(format!("continuum-{case}"));
        let a: ContinuumArgs = parse_args(&words(&["--case", case, "--out", &path_word(&out)]))?;
        bar.suspend(|| shearcell_cli::continuum_cmd::run(&a))?;
        let mix = args.out.join(format!("mix-{case}"));
        let series = mix.join(shearcell_cli::series::SERIES_FILE);
        if finished_any(&mix) {
            let out = args.out.join(format!("continuum-mix-{case}"));
            let a: ContinuumArgs = parse_args(&words(&[
                "--case",
                case,
                "--dem",
                &path_word(&series),
                "--out",
                &path_word(&out),
            ]))?;
            bar.suspend(|| shearcell_cli::continuum_cmd::run(&a))?;
        }
    }
    for case in ["dense", "loose"] {
        let mix = args.out.join(format!("mix-{case}"));
        if !finished_any(&mix) {
            continue;
        }
        let series = mix.join(shearcell_cli::series::SERIES_FILE);
        let out = args.out.join(format!("fit-mix-{case}"));
        if !newer(&out.join("fit.csv"), &series) {
            bar.set_message(format!("fit to mix-{case}"));
            let a: FitArgs = parse_args(&words(&[
                "--dem",
                &path_word(&series),
                "--case",
                case,
                "--time-limit",
                &args.fit_time_limit.to_string(),
                "--out",
                &path_word(&out),
            ]))?;
            bar.suspend(|| shearcell_cli::fit::run(&a))?;
        }
        position += fit_units;
        bar.set_position(position);
    }
    bar.finish_and_clear();
    let report = checks::report(&args.out, args)?;
    let path = args.out.join("report.md");
    std::fs::write(&path, report).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

/// Whether `dir` holds a finished run of any settings.
fn finished_any(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join(SUMMARY_FILE))
        .is_ok_and(|t| summary_value(&t, "state_hash").is_some())
}

/// Whether `a` exists and was modified no earlier than `b`.
fn newer(a: &Path, b: &Path) -> bool {
    let time = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    match (time(a), time(b)) {
        (Some(ta), Some(tb)) => ta >= tb,
        _ => false,
    }
}
