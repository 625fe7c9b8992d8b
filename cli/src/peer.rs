//! The `shear5000` peer benchmark (`../shared/peers/SCENE.md`): the same packing, contact
//! law, walls, time step and neighbour settings as the LAMMPS and LIGGGHTS runs.

use crate::cputime::process_cpu_seconds;
use clap::Args;
use glam::DVec3;
use shearcell_kernel::{
    Capacity, CellDef, ContactLaw, Heap, ShearCell, SphereDef, WallControl, WallId,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `shearcell peer-scene`.
#[derive(Args, Debug)]
pub struct PeerArgs {
    /// Packing CSV with header x,y,z,r (metres), as in ../shared/peers.
    #[arg(long)]
    pub packing: PathBuf,
    /// Box file (xlo xhi ylo yhi zlo zhi); default: the packing path with extension .box.
    #[arg(long = "box")]
    pub box_file: Option<PathBuf>,
    /// Number of shear steps.
    #[arg(long, default_value_t = 20_000)]
    pub steps: usize,
    /// Time step, s.
    #[arg(long, default_value_t = 6.0e-5)]
    pub dt: f64,
    /// Neighbour skin, m.
    #[arg(long, default_value_t = 1.0e-3)]
    pub skin: f64,
    /// Threads (1: the serial step; results are bit-identical for any count).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Thread pool of the parallel step (same bits either way).
    #[arg(long, value_enum, default_value_t = crate::pool::PoolKind::Builtin)]
    pub pool: crate::pool::PoolKind,
    /// Force the portable scalar loops (default: the best vector units of the processor;
    /// the same bits either way).
    #[arg(long)]
    pub scalar: bool,
}

/// The scene's box: x periodic, y and z walls.
struct SceneBox {
    lx: f64,
    ly: f64,
    z0: f64,
    z1: f64,
}

fn read_box(path: &Path) -> Result<SceneBox, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read box file {}: {e}", path.display()))?;
    let numbers: Vec<f64> = text
        .lines()
        .filter_map(|l| {
            let v: Result<Vec<f64>, _> = l.split_whitespace().map(str::parse).collect();
            v.ok().filter(|v| v.len() == 6)
        })
        .next()
        .ok_or_else(|| format!("box file {} has no line of six numbers", path.display()))?;
    let b = SceneBox {
        lx: numbers[1] - numbers[0],
        ly: numbers[3] - numbers[2],
        z0: numbers[4],
        z1: numbers[5],
    };
    if numbers[0] != 0.0 || numbers[2] != 0.0 || !(b.lx > 0.0 && b.ly > 0.0 && b.z1 > b.z0) {
        return Err(format!(
            "box file {}: expected 0 lx 0 ly z0 z1 with positive sizes",
            path.display()
        ));
    }
    Ok(b)
}

/// Read a packing CSV (`x,y,z,r`).
pub fn read_packing(path: &Path) -> Result<Vec<[f64; 4]>, String> {
    let mut reader = csv::Reader::from_path(path)
        .map_err(|e| format!("cannot read packing {}: {e}", path.display()))?;
    let headers = reader
        .headers()
        .map_err(|e| format!("packing {}: {e}", path.display()))?
        .clone();
    let want = ["x", "y", "z", "r"];
    if headers.len() != 4 || headers.iter().zip(want).any(|(h, w)| h.trim() != w) {
        return Err(format!(
            "packing {}: header must be x,y,z,r",
            path.display()
        ));
    }
    let mut rows = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let record =
            record.map_err(|e| format!("packing {} row {}: {e}", path.display(), k + 2))?;
        let mut row = [0.0; 4];
        for (c, field) in record.iter().enumerate() {
            row[c] = field.trim().parse().map_err(|_| {
                format!(
                    "packing {} row {}: '{field}' is not a number",
                    path.display(),
                    k + 2
                )
            })?;
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(format!("packing {} holds no particles", path.display()));
    }
    Ok(rows)
}

/// Build the scene's cell from a packing.
pub(crate) fn build_cell(args: &PeerArgs) -> Result<(ShearCell<Heap>, f64), String> {
    let box_path = args
        .box_file
        .clone()
        .unwrap_or_else(|| args.packing.with_extension("box"));
    let b = read_box(&box_path)?;
    let packing = read_packing(&args.packing)?;
    if !(args.dt > 0.0 && args.dt.is_finite()) {
        return Err(format!("--dt {} must be a positive number", args.dt));
    }
    if !(args.skin > 0.0 && args.skin.is_finite()) {
        return Err(format!("--skin {} must be a positive number", args.skin));
    }
    let def = CellDef {
        length_x: b.lx,
        length_y: b.ly,
        bottom_z: b.z0,
        top_z: b.z1,
        law: ContactLaw::PEER_SCENE,
        skin: args.skin,
        time_step: 0.0,
        ..CellDef::default()
    };
    let what = format!("{} spheres", packing.len());
    let buffers = shearcell_cli::memory::buffers_for(&Capacity::spheres(packing.len()), &what)?;
    let mut cell = ShearCell::new(&def, buffers).map_err(|e| e.to_string())?;
    for (k, p) in packing.iter().enumerate() {
        cell.add_sphere(&SphereDef {
            position: DVec3::new(p[0], p[1], p[2]),
            radius: p[3],
            density: 2600.0,
            ..SphereDef::default()
        })
        .map_err(|e| format!("packing particle {}: {e}", k + 1))?;
    }
    // Spatial order for cache locality (LAMMPS sorts its atoms likewise).
    cell.reorder_for_locality().map_err(|e| e.to_string())?;
    cell.set_time_step(args.dt).map_err(|e| e.to_string())?;
    if args.scalar {
        cell.set_vector_units(shearcell_kernel::VectorUnits::Scalar)
            .map_err(|e| e.to_string())?;
    }
    let vw = 0.1 * (b.z1 - b.z0) / 2.0;
    cell.set_wall_control(WallId::Bottom, WallControl::Kinematic)
        .map_err(|e| e.to_string())?;
    cell.set_wall_velocity(WallId::Bottom, DVec3::new(vw, 0.0, 0.0))
        .map_err(|e| e.to_string())?;
    cell.set_wall_velocity(WallId::Top, DVec3::new(-vw, 0.0, 0.0))
        .map_err(|e| e.to_string())?;
    Ok((cell, b.lx * b.ly))
}

/// Run the benchmark and print its figures.
pub fn run(args: &PeerArgs) -> Result<(), String> {
    if args.threads == 0 {
        return Err("--threads must be at least 1".into());
    }
    let pool = crate::pool::StepPool::new(args.pool, args.threads)?;
    let (mut cell, area) = build_cell(args)?;
    let n = cell.len();
    let (mut sig_top, mut sig_bot, mut tau_top, mut tau_bot) = (0.0, 0.0, 0.0, 0.0);
    let mut wall_samples = 0usize;
    let mut contacts = 0.0;
    let mut contact_samples = 0usize;
    let cpu0 = process_cpu_seconds();
    let wall0 = Instant::now();
    pool.install(|| -> Result<(), String> {
        for step in 1..=args.steps {
            cell.step_parallel(&pool)
                .map_err(|e| format!("step {step}: {e}"))?;
            if step % 100 == 0 {
                let top = cell.wall(WallId::Top).force;
                let bottom = cell.wall(WallId::Bottom).force;
                sig_top += top.z / area;
                sig_bot += -bottom.z / area;
                tau_top += top.x.abs() / area;
                tau_bot += bottom.x.abs() / area;
                wall_samples += 1;
            }
            if step % 1000 == 0 {
                contacts += 2.0 * cell.contact_count() as f64 / n as f64;
                contact_samples += 1;
            }
        }
        Ok(())
    })?;
    let cpu = process_cpu_seconds() - cpu0;
    let wall = wall0.elapsed().as_secs_f64();
    let mean = |s: f64, k: usize| if k > 0 { s / k as f64 } else { f64::NAN };
    let work = (n * args.steps) as f64;
    println!(
        "particles={n} steps={} dt={:e} threads={} pool={:?}",
        args.steps, args.dt, args.threads, args.pool
    );
    println!("vector_units={:?}", cell.vector_units());
    println!("state_hash={:016x}", cell.state_hash());
    println!("neighbour_builds={}", cell.neighbour_builds());
    println!(
        "parallel_neighbour_searches={}",
        cell.parallel_neighbour_searches()
    );
    let layout = cell.block_layout();
    println!("pair_blocks={}x{}x{}", layout.sx, layout.sy, layout.sz);
    println!(
        "half_list_pairs_per_particle={:.3}",
        cell.sphere_pair_count() as f64 / n as f64
    );
    println!("tau_bottom_pa={:.2}", mean(tau_bot, wall_samples));
    println!("wall_s={wall:.3} cpu_s={cpu:.3}");
    println!("particle_steps_per_wall_s={:.4e}", work / wall);
    println!(
        "contacts_per_particle={:.4}",
        mean(contacts, contact_samples)
    );
    println!("sigma_top_pa={:.2}", mean(sig_top, wall_samples));
    println!("sigma_bottom_pa={:.2}", mean(sig_bot, wall_samples));
    println!("tau_top_pa={:.2}", mean(tau_top, wall_samples));
    // Whole-process CPU (read-in included), as the peers' run.sh scripts count it.
    println!(
        "particle_steps_per_process_cpu_s={:.4e}",
        work / process_cpu_seconds()
    );
    println!("particle_steps_per_cpu_s={:.4e}", work / cpu);
    Ok(())
}
