//! `shearcell bench`: cost per particle-step of loaded shear cells, measured side by side.
//!
//! Each scenario is prepared once (compressed under load, friction on, shear started) and
//! snapshotted; every variant then restores the same state and times the same number of
//! steps. Variants are interleaved over several rounds, so that a shared machine's load
//! affects them alike, and the medians and their ratios to the baseline are reported.

use crate::cputime::process_cpu_seconds;
use crate::pool::{PoolKind, StepPool};
use clap::Args;
use shearcell_cli::stats::median;
use shearcell_kernel::contact::ManifoldMode;
use shearcell_kernel::law::ContactLaw;
use shearcell_kernel::{Capacity, Heap, Scenario, ShearCell};
use std::time::Instant;

/// Options of `shearcell bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Particles per sample.
    #[arg(long, default_value_t = 2000)]
    pub particles: usize,
    /// Timed steps per measurement.
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
    /// Rounds (each variant is timed once per round; the median is reported).
    #[arg(long, default_value_t = 5)]
    pub rounds: usize,
    /// Which comparisons: shape (mix vs spheres), features (what a scene does not use costs
    /// nothing), threads (1 against 2 threads, wall time, with the state hashes compared),
    /// peer (the threads comparison on the peer-scene, from `--packing`), energy (drift of
    /// an undamped gas), or all (shape and features).
    #[arg(long, default_value = "all")]
    pub suite: String,
    /// Seed of the samples.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Packing of the peer suite (its box file beside it, as for `peer-scene`).
    #[arg(long, default_value = "../shared/peers/packing_spheres5000.csv")]
    pub packing: std::path::PathBuf,
}

/// A prepared, loaded sample: the cell and its snapshot.
struct Prepared {
    name: &'static str,
    cell: ShearCell<Heap>,
    snapshot: Vec<u8>,
}

impl Prepared {
    /// `cell` and its snapshot.
    fn new(name: &'static str, cell: ShearCell<Heap>) -> Result<Self, String> {
        let mut snapshot = vec![0u8; cell.snapshot_size()];
        cell.write_snapshot(&mut snapshot)
            .map_err(|e| e.to_string())?;
        Ok(Prepared {
            name,
            cell,
            snapshot,
        })
    }
}

/// Compress and shear a sample briefly (a quick protocol), then snapshot it.
fn prepare(scenario: Scenario, particles: usize, seed: u64) -> Result<Prepared, String> {
    let cell = shearcell_cli::sample::loaded(scenario, particles, seed)?;
    Prepared::new(scenario.name(), cell)
}

/// One timed configuration.
struct Variant {
    label: String,
    sample: usize,
    law: Option<ContactLaw>,
    measure_every: Option<usize>,
    /// Threads of the parallel step (1: the serial step; 0: the parallel path on the
    /// calling thread).
    threads: usize,
    /// Pool of a parallel variant.
    pool: PoolKind,
    /// Contact manifold of polyhedra (None: the sample's, multi-point).
    manifold: Option<ManifoldMode>,
}

impl Variant {
    /// The serial step of sample `sample` as prepared, unmeasured.
    fn serial(label: impl Into<String>, sample: usize) -> Self {
        Variant {
            label: label.into(),
            sample,
            law: None,
            measure_every: None,
            threads: 1,
            pool: PoolKind::Builtin,
            manifold: None,
        }
    }

    /// The same with another contact law.
    fn with_law(self, law: ContactLaw) -> Self {
        Variant {
            law: Some(law),
            ..self
        }
    }

    /// The same, measuring the central region every `every` steps.
    fn measured_every(self, every: usize) -> Self {
        Variant {
            measure_every: Some(every),
            ..self
        }
    }
}

/// The parallel step's decomposition run on the calling thread (a pool that claims two
/// threads but runs every item in order): the work overhead of the parallel path, without
/// any scheduling, whatever the machine's load.
struct SerialAsTwo;

impl shearcell_kernel::ParallelFor for SerialAsTwo {
    fn run(&self, count: usize, task: &(dyn Fn(usize) + Sync)) {
        (0..count).for_each(task);
    }
    fn threads(&self) -> usize {
        2
    }
}

/// What one timed run gives.
struct Timing {
    /// CPU nanoseconds (all threads) per particle-step.
    cpu_ns: f64,
    /// Wall nanoseconds per particle-step.
    wall_ns: f64,
    /// State hash after the run.
    hash: u64,
}

/// Time `steps` steps of `variant` from its sample's snapshot.
fn time_variant(
    samples: &mut [Prepared],
    v: &Variant,
    steps: usize,
    pools: &[(usize, PoolKind, StepPool)],
) -> Result<Timing, String> {
    let s = &mut samples[v.sample];
    s.cell
        .restore_snapshot(&s.snapshot)
        .map_err(|e| e.to_string())?;
    if let Some(law) = v.law {
        s.cell.set_law(law).map_err(|e| e.to_string())?;
    }
    if let Some(mode) = v.manifold {
        s.cell.set_manifold_mode(mode);
    }
    let region = s.cell.central_region(0.8).map_err(|e| e.to_string())?;
    let pool = pools
        .iter()
        .find(|(n, kind, _)| *n == v.threads && *kind == v.pool)
        .map(|(_, _, p)| p);
    let cpu0 = process_cpu_seconds();
    let wall0 = Instant::now();
    let cell = &mut s.cell;
    match pool {
        _ if v.threads == 0 => cell.step_n_parallel(steps, &SerialAsTwo),
        Some(pool) => pool.install(|| cell.step_n_parallel(steps, pool)),
        None => (0..steps).try_for_each(|k| {
            cell.step()?;
            if v.measure_every.is_some_and(|every| k % every == 0) {
                std::hint::black_box(cell.measure(&region)?);
            }
            Ok(())
        }),
    }
    .map_err(|e| e.to_string())?;
    let wall = wall0.elapsed().as_secs_f64();
    let cpu = process_cpu_seconds() - cpu0;
    let per = 1e9 / (steps as f64 * s.cell.len() as f64);
    Ok(Timing {
        cpu_ns: cpu * per,
        wall_ns: wall * per,
        hash: s.cell.state_hash(),
    })
}

/// Run the benchmark.
pub fn run(args: &BenchArgs) -> Result<(), String> {
    if args.particles < 50 || args.steps == 0 || args.rounds == 0 {
        return Err("--particles must be at least 50, --steps and --rounds positive".into());
    }
    let suites = match args.suite.as_str() {
        "all" => vec!["shape", "features"],
        "shape" => vec!["shape"],
        "features" => vec!["features"],
        "threads" => vec!["threads"],
        "peer" => vec!["threads", "peer"],
        "energy" => return energy_drift(args.steps.max(1_000_000)),
        other => {
            return Err(format!(
                "unknown --suite '{other}' (shape, features, threads, peer, energy or all)"
            ));
        }
    };
    let peer = suites.contains(&"peer");
    let mut samples = if peer {
        // The peer-scene from its packing (not a loaded sample: the scene starts there).
        let (cell, _) = crate::peer::build_cell(&crate::peer::PeerArgs {
            packing: args.packing.clone(),
            box_file: None,
            steps: args.steps,
            dt: 6.0e-5,
            skin: 1.0e-3,
            threads: 1,
            pool: PoolKind::Builtin,
            scalar: false,
        })?;
        vec![Prepared::new("peer-scene", cell)?]
    } else {
        eprintln!(
            "preparing loaded samples of {} particles ...",
            args.particles
        );
        vec![prepare(Scenario::SpheresDense, args.particles, args.seed)?]
    };
    if !peer && (suites.contains(&"shape") || suites.contains(&"threads")) {
        samples.push(prepare(Scenario::MixDense, args.particles, args.seed)?);
    }
    let law = *samples[0].cell.law();
    let mut variants = Vec::new();
    if suites.contains(&"shape") {
        variants.push(Variant::serial("spheres", 0));
        variants.push(Variant::serial("mix (1/3 tetra, 1/3 octa)", 1));
        variants.push(Variant {
            manifold: Some(ManifoldMode::SinglePoint),
            ..Variant::serial("mix, single-point manifold", 1)
        });
    }
    if suites.contains(&"features") {
        variants.push(Variant::serial("spheres, full law", 0));
        variants.push(
            Variant::serial("spheres, no rolling resistance", 0).with_law(ContactLaw {
                rolling_friction: 0.0,
                ..law
            }),
        );
        variants.push(
            Variant::serial("spheres, frictionless", 0).with_law(ContactLaw {
                friction: 0.0,
                wall_friction: 0.0,
                side_wall_friction: 0.0,
                rolling_friction: 0.0,
                ..law
            }),
        );
        variants
            .push(Variant::serial("spheres, measured every 1000 steps", 0).measured_every(1000));
        variants.push(Variant::serial("spheres, measured every step", 0).measured_every(1));
    }
    let threaded = suites.contains(&"threads");
    let mut pools = Vec::new();
    if threaded {
        let cells: &[(usize, &str)] = if peer {
            &[(0, "peer-scene")]
        } else {
            &[(0, "spheres"), (1, "mix")]
        };
        for &(sample, name) in cells {
            for (threads, pool) in [
                (1, PoolKind::Builtin),
                (0, PoolKind::Builtin),
                (2, PoolKind::Builtin),
                (2, PoolKind::Rayon),
            ] {
                let label = match (threads, pool) {
                    (0, _) => format!("{name}, parallel path on 1 thread"),
                    (1, _) => format!("{name}, 1 thread (serial step)"),
                    (_, PoolKind::Builtin) => {
                        format!("{name}, {threads} threads (built-in pool)")
                    }
                    (_, PoolKind::Rayon) => format!("{name}, {threads} threads (rayon)"),
                };
                variants.push(Variant {
                    threads,
                    pool,
                    ..Variant::serial(label, sample)
                });
            }
        }
        for kind in [PoolKind::Builtin, PoolKind::Rayon] {
            pools.push((2, kind, StepPool::new(kind, 2)?));
        }
    }
    let mut times: Vec<Vec<Timing>> = (0..variants.len()).map(|_| Vec::new()).collect();
    // A discarded warm-up round: caches, page faults and frequency settle.
    for v in &variants {
        time_variant(&mut samples, v, args.steps.div_ceil(4), &pools)?;
    }
    for round in 0..args.rounds {
        for (k, v) in variants.iter().enumerate() {
            times[k].push(time_variant(&mut samples, v, args.steps, &pools)?);
        }
        eprintln!("round {}/{} done", round + 1, args.rounds);
    }
    if threaded {
        println!(
            "shearcell bench --suite {}: {} particles, {} steps per measurement, {} rounds \
             (wall time, median; speed-up = 1-thread wall / 2-thread wall)",
            args.suite,
            samples[0].cell.len(),
            args.steps,
            args.rounds
        );
        println!(
            "| variant | wall ns per particle-step | CPU ns per particle-step | speed-up | state hash |"
        );
        println!("|---|---:|---:|---:|---|");
        let mut base = (f64::NAN, 0u64);
        for (k, v) in variants.iter().enumerate() {
            let wall = median(times[k].iter().map(|t| t.wall_ns));
            let cpu = median(times[k].iter().map(|t| t.cpu_ns));
            let hash = times[k][0].hash;
            if times[k].iter().any(|t| t.hash != hash) {
                return Err(format!("{}: state hash differs between rounds", v.label));
            }
            if v.threads == 1 {
                base = (wall, hash);
            } else if hash != base.1 {
                return Err(format!(
                    "{}: state hash {hash:016x} differs from the 1-thread run's {:016x}",
                    v.label, base.1
                ));
            }
            println!(
                "| {} | {wall:.1} | {cpu:.1} | {:.3} | {hash:016x} |",
                v.label,
                base.0 / wall
            );
        }
    } else {
        println!(
            "shearcell bench: {} particles, {} steps per measurement, {} rounds (CPU time, median)",
            args.particles, args.steps, args.rounds
        );
        println!(
            "| variant | ns per particle-step | ratio | ns per particle per simulated ms | ratio |"
        );
        println!("|---|---:|---:|---:|---:|");
        let (mut base, mut base_sim) = (f64::NAN, f64::NAN);
        for (k, v) in variants.iter().enumerate() {
            let m = median(times[k].iter().map(|t| t.cpu_ns));
            // Per simulated time: the sample's own time step sets the steps per second.
            let sim = m * 1e-3 / samples[v.sample].cell.time_step();
            if k == 0 || v.label == "spheres, full law" {
                base = m;
                base_sim = sim;
            }
            println!(
                "| {} | {:.1} | {:.3} | {:.0} | {:.2} |",
                v.label,
                m,
                m / base,
                sim,
                sim / base_sim
            );
        }
    }
    for s in &samples {
        let ((pp, ppt), (sp, spt)) = s.cell.shape_pair_counts();
        println!(
            "sample {}: {} particles, dt {:.3e} s, {} pair contacts; neighbour entries: {} \
             sphere-sphere, {pp} polyhedron-polyhedron ({ppt} touching), {sp} sphere-polyhedron \
             ({spt} touching)",
            s.name,
            s.cell.len(),
            s.cell.time_step(),
            s.cell.diagnostics().pair_contacts,
            s.cell.sphere_pair_count(),
        );
    }
    Ok(())
}

/// Energy drift of an undamped, frictionless closed assembly (a gas of 300 spheres in a closed
/// box, at dt = t_c/25), per million steps.
fn energy_drift(steps: usize) -> Result<(), String> {
    use glam::DVec3;
    use shearcell_kernel::law::NormalDamping;
    use shearcell_kernel::math::Rng;
    use shearcell_kernel::{CellDef, SphereDef};
    let law = ContactLaw {
        damping: NormalDamping::Restitution(1.0),
        wall_damping: NormalDamping::Restitution(1.0),
        friction: 0.0,
        wall_friction: 0.0,
        side_wall_friction: 0.0,
        rolling_friction: 0.0,
        ..ContactLaw::PAPER
    };
    let (l, r, n) = (0.03, 1.0e-3, 300usize);
    let def = CellDef {
        length_x: l,
        length_y: l,
        top_z: l,
        law,
        skin: 0.2 * r,
        ..CellDef::default()
    };
    let buffers =
        shearcell_cli::memory::buffers_for(&Capacity::spheres(n), &format!("{n} spheres"))?;
    let mut cell = ShearCell::new(&def, buffers).map_err(|e| e.to_string())?;
    let mut rng = Rng::new(5);
    let mut placed: Vec<DVec3> = Vec::new();
    while placed.len() < n {
        let p = DVec3::new(rng.range(0.0, l), rng.range(r, l - r), rng.range(r, l - r));
        if placed.iter().all(|q| {
            let mut d = p - *q;
            d.x -= l * (d.x / l).round();
            d.length() > 2.05 * r
        }) {
            placed.push(p);
            cell.add_sphere(&SphereDef {
                position: p,
                radius: r,
                velocity: rng.unit_vector() * 0.3,
                ..SphereDef::default()
            })
            .map_err(|e| e.to_string())?;
        }
    }
    cell.set_time_step(0.04 * cell.contact_time())
        .map_err(|e| e.to_string())?;
    let energy = |c: &ShearCell<Heap>| c.kinetic_energy() + c.elastic_energy();
    let e0 = energy(&cell);
    let mut max_dev: f64 = 0.0;
    let chunk = 10_000;
    for _ in 0..steps.div_ceil(chunk) {
        cell.step_n(chunk).map_err(|e| e.to_string())?;
        max_dev = max_dev.max((energy(&cell) - e0).abs() / e0);
    }
    let drift = (energy(&cell) - e0) / e0;
    println!(
        "undamped frictionless gas, {n} spheres, dt = t_c/25, {} steps: relative energy drift {:.3e} \
         ({:.3e} per 10^6 steps), largest deviation {:.3e}, {} neighbour builds",
        cell.steps(),
        drift,
        drift * 1.0e6 / cell.steps() as f64,
        max_dev,
        cell.neighbour_builds()
    );
    Ok(())
}
