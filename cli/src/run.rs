//! `shearcell run`: one of the paper's four shear-cell scenarios, from sample creation to the
//! end of shear, writing `series.csv`, `summary.txt`, `figure.svg` and VTK snapshots.

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use shearcell_cli::rose::{ROSE_FILE, RoseWriter};
use shearcell_cli::series::{RowSource, SERIES_FILE, SeriesWriter};
use shearcell_cli::summary::{RunName, RunSummary};
use shearcell_kernel::{
    Heap, ParallelFor, ProtocolRun, SampleDef, Scenario, ShearCell, Stage, WallId,
};
use std::path::PathBuf;
use std::time::Instant;

/// Options of `shearcell run`.
#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// spheres-dense, spheres-loose, mix-dense or mix-loose.
    #[arg(long, default_value = "spheres-dense")]
    pub scenario: String,
    /// Number of particles.
    #[arg(long, default_value_t = 5000)]
    pub particles: i64,
    /// End time, s (shear runs from 3.0 s).
    #[arg(long, default_value_t = 6.0)]
    pub t_end: f64,
    /// Seed of the random sample.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory (default: runs/<scenario>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Simulated time between rows of series.csv, s.
    #[arg(long, default_value_t = 0.01)]
    pub output_interval: f64,
    /// Times at which VTK snapshots are written, s (comma separated).
    #[arg(long, value_delimiter = ',', default_values_t = [0.0, 2.5, 3.0, 6.0])]
    pub vtk_times: Vec<f64>,
    /// Cell side, m (default 0.08 for spheres, 0.085 for the mixture).
    #[arg(long)]
    pub cell_length: Option<f64>,
    /// Half-width of the uniform diameter spread of the spheres sample (fraction).
    #[arg(long, default_value_t = 0.05)]
    pub size_spread: f64,
    /// Time step as a fraction of the shortest contact duration (default: the sample's,
    /// 0.12 for spheres, 0.1 for the mixture whose contact time counts lever arms).
    #[arg(long)]
    pub dt_fraction: Option<f64>,
    /// Neighbour skin as a fraction of the particle diameter.
    #[arg(long, default_value_t = 0.125)]
    pub skin_fraction: f64,
    /// Normal contact stiffness, N/m.
    #[arg(long)]
    pub stiffness: Option<f64>,
    /// Friction coefficient of the front and back (y) walls (default: the wall friction, 0.9).
    #[arg(long)]
    pub side_wall_friction: Option<f64>,
    /// Rough shearing walls: at shear start the particles touching the top or bottom wall
    /// (surface within a tenth of the smallest particle radius) are bound to it and move
    /// with it, like the rough platens of a laboratory cell (default: flat frictional walls).
    #[arg(long)]
    pub rough_walls: bool,
    /// Particle–particle Coulomb friction coefficient (default: Table 1's 0.6). The dense
    /// preparation's frictionless stage still switches it off until 2.5 s.
    #[arg(long)]
    pub friction: Option<f64>,
    /// What the dense preparation's frictionless stage (to 2.5 s) switches off: `all`
    /// (particle and wall friction and rolling resistance) or `particle` (particle–particle
    /// friction only, the paper's words).
    #[arg(long, value_enum, default_value_t = FrictionlessStage::All)]
    pub frictionless_stage: FrictionlessStage,
    /// Contact points of a polyhedron pair: `multi` (one per touching feature pair) or
    /// `single` (one at the largest overlap, Mack et al. 2011).
    #[arg(long, value_enum, default_value_t = ManifoldChoice::Multi)]
    pub manifold: ManifoldChoice,
    /// Do not draw a progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Threads (0: one per core; results are bit-identical for any count).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Thread pool of the parallel step (same bits either way).
    #[arg(long, value_enum, default_value_t = crate::pool::PoolKind::Builtin)]
    pub pool: crate::pool::PoolKind,
    /// Wall-clock minutes between checkpoints (`checkpoint.snap`, `checkpoint.txt` in the
    /// output directory; 0: none). Running the same command again continues an interrupted
    /// run from its last checkpoint, with the same results bit for bit.
    #[arg(long, default_value_t = 10.0)]
    pub checkpoint_minutes: f64,
    /// Stop with a checkpoint once the run has taken this many wall-clock minutes in this
    /// invocation (at the next output row); run the same command again to continue.
    #[arg(long)]
    pub wall_limit_minutes: Option<f64>,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Completion {
    /// It reached its end time: summary and figures written, checkpoint removed.
    Finished,
    /// It stopped at its wall-clock limit with a checkpoint.
    Stopped,
}

/// What the frictionless stage of the dense preparation switches off.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrictionlessStage {
    /// Particle and wall friction and rolling resistance (the default).
    All,
    /// Particle–particle friction only; wall friction and rolling resistance stay on.
    Particle,
}

/// The contact manifold of polyhedron pairs.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ManifoldChoice {
    /// One point per touching feature pair (the default).
    Multi,
    /// One point at the largest overlap (Mack et al. 2011).
    Single,
}

impl RunArgs {
    /// The run's settings that differ from the defaults of the paper's protocol, for
    /// `summary.txt` (`default` when none does).
    pub fn reading(&self) -> String {
        let mut parts = Vec::new();
        if let Some(mu) = self.side_wall_friction {
            parts.push(format!("side_wall_friction={mu}"));
        }
        if self.frictionless_stage == FrictionlessStage::Particle {
            parts.push("frictionless_stage=particle".to_owned());
        }
        if self.manifold == ManifoldChoice::Single {
            parts.push("manifold=single".to_owned());
        }
        if self.rough_walls {
            parts.push("rough_walls".to_owned());
        }
        for (name, value) in [
            ("cell_length", self.cell_length),
            ("dt_fraction", self.dt_fraction),
            ("stiffness", self.stiffness),
            ("friction", self.friction),
        ] {
            if let Some(v) = value {
                parts.push(format!("{name}={v}"));
            }
        }
        if parts.is_empty() {
            "default".to_owned()
        } else {
            parts.join(" ")
        }
    }
}

/// The sample definition the options describe.
pub fn sample_def(args: &RunArgs) -> Result<SampleDef, String> {
    let scenario = Scenario::from_name(&args.scenario).ok_or_else(|| {
        format!(
            "unknown scenario '{}' (expected spheres-dense, spheres-loose, mix-dense or mix-loose)",
            args.scenario
        )
    })?;
    if args.particles <= 0 {
        return Err(format!(
            "--particles {} must be a positive count",
            args.particles
        ));
    }
    // The paper's cell scaled by the cube root of the count, keeping its solid fraction
    // (exactly the paper's cell at 5000 particles), unless --cell-length says otherwise.
    let mut def = SampleDef::scaled(scenario, args.particles as usize);
    def.seed = args.seed;
    def.size_spread = args.size_spread;
    if let Some(f) = args.dt_fraction {
        def.time_step_fraction = f;
    }
    def.skin_fraction = args.skin_fraction;
    if let Some(l) = args.cell_length {
        def.cell_length = l;
    }
    if let Some(k) = args.stiffness {
        def.law.normal_stiffness = k;
    }
    if let Some(mu) = args.side_wall_friction {
        def.law.side_wall_friction = mu;
    }
    if let Some(mu) = args.friction {
        def.law.friction = mu;
    }
    def.validate().map_err(|e| format!("invalid sample: {e}"))?;
    Ok(def)
}

fn check_args(args: &RunArgs) -> Result<(), String> {
    if !(args.t_end.is_finite() && args.t_end > 0.0) {
        return Err(format!("--t-end {} must be a positive time", args.t_end));
    }
    if !(args.output_interval.is_finite() && args.output_interval > 0.0) {
        return Err(format!(
            "--output-interval {} must be a positive time",
            args.output_interval
        ));
    }
    if let Some(t) = args.vtk_times.iter().find(|t| !t.is_finite() || **t < 0.0) {
        return Err(format!("--vtk-times: {t} is not a valid time"));
    }
    check_checkpoint_options(args.checkpoint_minutes, args.wall_limit_minutes)
}

/// `--checkpoint-minutes` and `--wall-limit-minutes` (of `run` and `reproduce`).
pub fn check_checkpoint_options(
    checkpoint_minutes: f64,
    wall_limit_minutes: Option<f64>,
) -> Result<(), String> {
    if !(checkpoint_minutes.is_finite() && checkpoint_minutes >= 0.0) {
        return Err(format!(
            "--checkpoint-minutes {checkpoint_minutes} must be a non-negative number of minutes"
        ));
    }
    if let Some(w) = wall_limit_minutes
        && !(w.is_finite() && w >= 0.0)
    {
        return Err(format!(
            "--wall-limit-minutes {w} must be a non-negative number of minutes"
        ));
    }
    Ok(())
}

/// A cell of the right capacity, populated with the sample.
pub fn build_cell(def: &SampleDef) -> Result<ShearCell<Heap>, String> {
    let what = format!("{} particles", def.particles);
    let buffers = shearcell_cli::memory::buffers_for(&def.capacity(), &what)?;
    let mut cell = ShearCell::new(&def.cell_def(), buffers)
        .map_err(|e| format!("cannot create the cell: {e}"))?;
    def.populate(&mut cell)
        .map_err(|e| format!("cannot create the sample: {e}"))?;
    Ok(cell)
}

/// Run the scenario.
pub fn run(args: &RunArgs) -> Result<(), String> {
    check_args(args)?;
    let pool = crate::pool::StepPool::new(args.pool, args.threads)?;
    pool.install(|| run_in(args, &pool))
}

fn run_in(args: &RunArgs, pool: &crate::pool::StepPool) -> Result<(), String> {
    let def = sample_def(args)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&args.scenario));
    std::fs::create_dir_all(&out)
        .map_err(|e| format!("cannot create output directory {}: {e}", out.display()))?;
    let mut cell = build_cell(&def)?;
    run_cell(args, pool, &def, &mut cell, &out, None).map(|_| ())
}

/// Where a run reports its progress: an outside progress bar (one over several runs) and
/// the position on it at which this run starts, in particle-steps weighted by `weight`.
pub struct Progress<'a> {
    /// The bar.
    pub bar: &'a ProgressBar,
    /// Its position when this run starts.
    pub start: u64,
    /// Units per particle-step.
    pub weight: u64,
    /// Prefix of the bar's message (the run's name).
    pub label: String,
}

/// Run the protocol on `cell` (a freshly populated sample of `def`) to `args.t_end`, writing
/// the run's files to `out`; with `progress`, on that bar instead of one of its own.
pub fn run_cell(
    args: &RunArgs,
    pool: &crate::pool::StepPool,
    def: &SampleDef,
    cell: &mut ShearCell<Heap>,
    out: &std::path::Path,
    progress: Option<&Progress<'_>>,
) -> Result<Completion, String> {
    let started = Instant::now();
    if args.manifold == ManifoldChoice::Single {
        cell.set_manifold_mode(shearcell_kernel::contact::ManifoldMode::SinglePoint);
    }
    let cell = &mut *cell;
    let identity = run_identity(args, def);
    let resumed = if args.checkpoint_minutes > 0.0 || args.wall_limit_minutes.is_some() {
        crate::checkpoint::load(out, &identity, cell)?
    } else {
        None
    };
    let series_path = out.join(SERIES_FILE);
    let rose_path = out.join(ROSE_FILE);
    let (mut protocol, mut series, mut rose, mut snapshots, mut x_at_shear_start, prior) =
        match resumed {
            Some(r) => {
                let rows = r.state.rows;
                crate::checkpoint::truncate_csv(&series_path, rows)?;
                crate::checkpoint::truncate_csv(&rose_path, rows)?;
                let snapshots =
                    crate::output::Snapshots::resume(out, &r.state.vtk_times, cell.polyhedra() > 0);
                if progress.is_none() && !args.quiet {
                    eprintln!(
                        "resuming {} from its checkpoint at t = {:.4} s",
                        out.display(),
                        cell.time()
                    );
                }
                (
                    r.protocol,
                    SeriesWriter::append(&series_path)?,
                    RoseWriter::append(&rose_path)?,
                    snapshots,
                    r.state.x_at_shear_start,
                    (rows, r.state.wall_seconds),
                )
            }
            None => {
                let protocol = start_protocol(args, def, cell)?;
                (
                    protocol,
                    SeriesWriter::create(&series_path)?,
                    RoseWriter::create(&rose_path)?,
                    crate::output::Snapshots::new(out),
                    None,
                    (0, 0.0),
                )
            }
        };
    let (mut rows, prior_seconds) = prior;
    let dt = cell.time_step();
    let steps_per_row = ((args.output_interval / dt).round() as usize).max(1);
    let total_steps = (args.t_end / dt).ceil() as u64;
    // VTK times already written (by the run this one resumes) are not written again.
    let mut vtk_pending: Vec<f64> = args
        .vtk_times
        .iter()
        .copied()
        .filter(|t| *t <= args.t_end && !snapshots.times().iter().any(|w| w >= &(t - 0.5 * dt)))
        .collect();
    vtk_pending.sort_by(f64::total_cmp);
    let mut last_checkpoint = Instant::now();

    let own_bar = if args.quiet || progress.is_some() {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total_steps)
    };
    own_bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {msg} ETA {eta}")
            .map_err(|e| e.to_string())?,
    );
    let (bar, start, weight, label) = match progress {
        Some(p) => (
            p.bar,
            p.start,
            p.weight * cell.len() as u64,
            p.label.as_str(),
        ),
        None => (&own_bar, 0, 1, ""),
    };
    let shear_start = def.protocol().shear_start_time;
    // A checkpoint is taken right after a row: the positions of that row are the state's.
    let mut previous: Option<(f64, Vec<glam::DVec3>)> = (rows > 0).then(|| {
        (
            cell.time(),
            cell.bodies().iter().map(|b| b.position).collect(),
        )
    });
    while cell.steps() < total_steps {
        if vtk_pending
            .first()
            .is_some_and(|t| cell.time() >= *t - 0.5 * dt)
        {
            snapshots.write(cell)?;
            vtk_pending.remove(0);
        }
        let n = steps_per_row.min((total_steps - cell.steps()) as usize);
        for _ in 0..n {
            if args.rough_walls && cell.bound_count() == 0 && cell.time() >= shear_start - 0.5 * dt
            {
                cell.bind_wall_layer().map_err(|e| e.to_string())?;
            }
            protocol.update(cell).map_err(|e| e.to_string())?;
            cell.step_parallel(pool).map_err(|e| {
                format!("step {} (t = {:.6} s): {e}", cell.steps() + 1, cell.time())
            })?;
        }
        let region = cell.central_region(0.8).map_err(|e| e.to_string())?;
        let m = cell.measure(&region).map_err(|e| e.to_string())?;
        let interval_rate = match &previous {
            Some((t0, before)) => cell
                .strain_rate_from_displacements(&region, before, cell.time() - t0)
                .map_err(|e| e.to_string())?,
            None => None,
        };
        previous = Some((
            cell.time(),
            cell.bodies().iter().map(|b| b.position).collect(),
        ));
        let relative_x =
            cell.wall(WallId::Bottom).displacement.x - cell.wall(WallId::Top).displacement.x;
        let shearing = protocol.stage() == Stage::Shear || cell.time() >= shear_start - 0.5 * dt;
        if shearing && x_at_shear_start.is_none() {
            x_at_shear_start = Some(relative_x);
            protocol.record_k0(m.ratio_xx_zz);
        }
        let strain = x_at_shear_start.map_or(0.0, |x0| (relative_x - x0) / cell.gap());
        series.write(&RowSource {
            measurement: &m,
            interval_strain_rate: interval_rate,
            stage: protocol.stage() as u32,
            shear_strain: strain,
            k0: protocol.k0(),
        })?;
        rose.write(m.time, strain, &m.fabric)?;
        rows += 1;
        let stop = args
            .wall_limit_minutes
            .is_some_and(|w| started.elapsed().as_secs_f64() >= 60.0 * w)
            && cell.steps() < total_steps;
        let due = args.checkpoint_minutes > 0.0
            && last_checkpoint.elapsed().as_secs_f64() >= 60.0 * args.checkpoint_minutes;
        if stop || due {
            series.flush()?;
            rose.flush()?;
            let state = crate::checkpoint::LoopState {
                rows,
                x_at_shear_start,
                vtk_times: snapshots.times().to_vec(),
                wall_seconds: prior_seconds + started.elapsed().as_secs_f64(),
            };
            crate::checkpoint::save(out, &identity, cell, &protocol, &state)?;
            last_checkpoint = Instant::now();
        }
        if stop {
            snapshots.finish()?;
            own_bar.finish_and_clear();
            if progress.is_none() {
                println!(
                    "stopped at t = {:.4} s of {} s (wall-clock limit) with a checkpoint in {}; \
                     run the same command again to continue",
                    cell.time(),
                    args.t_end,
                    out.display()
                );
            }
            return Ok(Completion::Stopped);
        }
        bar.set_position(start + cell.steps() * weight);
        bar.set_message(format!(
            "{label}t={:.3}/{:.2} s  {:?}  σzz={:.2} kPa  η={:.3}",
            cell.time(),
            args.t_end,
            protocol.stage(),
            m.stress_entry(2, 2) * 1e-3,
            m.solid_fraction_region
        ));
    }
    if !vtk_pending.is_empty() {
        snapshots.write(cell)?;
    }
    series.flush()?;
    rose.flush()?;
    own_bar.finish_and_clear();
    snapshots.finish()?;
    let elapsed = prior_seconds + started.elapsed().as_secs_f64();
    let summary = RunSummary {
        name: RunName::of(def),
        t_end: args.t_end,
        reading: args.reading(),
        cell_length: def.cell_length,
        time_step: dt,
        steps: cell.steps(),
        neighbour_builds: cell.neighbour_builds(),
        k0: protocol.k0(),
        wall_seconds: elapsed,
        particle_steps_per_s: cell.len() as f64 * cell.steps() as f64 / elapsed,
        threads: pool.threads(),
        state_hash: cell.state_hash(),
    };
    summary.write(out)?;
    crate::output::write_figure(out, def)?;
    crate::checkpoint::remove(out);
    if progress.is_none() {
        print!("{}", summary.text());
        println!("wrote {}", out.display());
    }
    Ok(Completion::Finished)
}

/// The protocol of a fresh run, started on `cell`.
fn start_protocol(
    args: &RunArgs,
    def: &SampleDef,
    cell: &mut ShearCell<Heap>,
) -> Result<ProtocolRun, String> {
    let protocol = ProtocolRun::start(def.protocol(), cell).map_err(|e| e.to_string())?;
    if args.frictionless_stage == FrictionlessStage::Particle
        && def.protocol().friction_start_time > 0.0
    {
        // Before friction starts the protocol switches everything off; keep the walls' and
        // the rolling resistance, switching off particle friction only.
        cell.set_law(shearcell_kernel::ContactLaw {
            friction: 0.0,
            ..def.law
        })
        .map_err(|e| e.to_string())?;
    }
    Ok(protocol)
}

/// What a checkpoint must match to be resumed: the sample definition (scenario, size, seed,
/// law, time-step fraction, ...), the end time and every loop setting that changes the files
/// (threads and pool do not).
fn run_identity(args: &RunArgs, def: &SampleDef) -> String {
    format!(
        "{def:?}; t_end={}; output_interval={}; vtk_times={:?}; {}",
        args.t_end,
        args.output_interval,
        args.vtk_times,
        args.reading()
    )
}
