//! Where the parallel step's time goes: per-phase wall time of `ShearCell::step_parallel` on a
//! loaded cell, on 1 thread and on 2 threads of the built-in and of a rayon pool (twice each,
//! interleaved), with the time spent inside work items (summed over threads: what the phase
//! costs without scheduling and waiting). Phases in order: first half kick and drift, the
//! colours of pair blocks, wall contacts, second half kick.
//! `cargo run --release -p shearcell-cli --example phases -- mix-dense 2000 200`

use shearcell_cli::pool::{PoolKind, StepPool};
use shearcell_kernel::{Buffers, Capacity, ParallelFor, Scenario, ShearCell};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

struct Timed {
    pool: StepPool,
    /// Per phase: items, wall seconds, seconds inside items (all threads).
    log: std::sync::Mutex<Vec<(usize, f64, f64)>>,
}

impl ParallelFor for Timed {
    fn run(&self, count: usize, task: &(dyn Fn(usize) + Sync)) {
        let busy = AtomicU64::new(0);
        let t0 = Instant::now();
        self.pool.run(count, &|k| {
            let t = Instant::now();
            task(k);
            busy.fetch_add(t.elapsed().as_nanos() as u64, Ordering::Relaxed);
        });
        let wall = t0.elapsed().as_secs_f64();
        self.log
            .lock()
            .unwrap()
            .push((count, wall, busy.into_inner() as f64 * 1e-9));
    }
    fn threads(&self) -> usize {
        2
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let steps: usize = args.get(3).map_or(200, |s| s.parse().unwrap());
    if args.get(1).is_some_and(|a| a.ends_with(".csv")) {
        // A packing CSV (x,y,z,r) in the peer scene's box (0.13 m cube): the peer-scene setup.
        let text = std::fs::read_to_string(&args[1]).unwrap();
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
            .collect();
        let def = shearcell_kernel::CellDef {
            length_x: 0.13,
            length_y: 0.13,
            bottom_z: 0.0,
            top_z: 0.13215866,
            law: shearcell_kernel::ContactLaw::PEER_SCENE,
            skin: 0.001,
            time_step: 0.0,
            ..Default::default()
        };
        let mut cell =
            ShearCell::new(&def, Buffers::allocate(&Capacity::spheres(rows.len()))).unwrap();
        for r in &rows {
            cell.add_sphere(&shearcell_kernel::SphereDef {
                position: shearcell_kernel::DVec3::new(r[0], r[1], r[2]),
                radius: r[3],
                density: 2600.0,
                ..Default::default()
            })
            .unwrap();
        }
        cell.reorder_for_locality().unwrap();
        cell.set_time_step(6e-5).unwrap();
        let vw = 0.1 * 0.13215866 / 2.0;
        use shearcell_kernel::{WallControl, WallId};
        cell.set_wall_control(WallId::Bottom, WallControl::Kinematic)
            .unwrap();
        cell.set_wall_velocity(WallId::Bottom, shearcell_kernel::DVec3::new(vw, 0.0, 0.0))
            .unwrap();
        cell.set_wall_velocity(WallId::Top, shearcell_kernel::DVec3::new(-vw, 0.0, 0.0))
            .unwrap();
        measure(&mut cell, steps);
        return;
    }
    let scenario = Scenario::from_name(args.get(1).map_or("mix-dense", |s| s)).unwrap();
    let n: usize = args.get(2).map_or(2000, |s| s.parse().unwrap());
    let mut cell = shearcell_cli::sample::loaded(scenario, n, 1).unwrap();
    measure(&mut cell, steps);
}

/// Time `steps` steps on 1 thread and on 2 threads of each pool (twice each), phase by phase.
fn measure(cell: &mut ShearCell<shearcell_kernel::Heap>, steps: usize) {
    println!("layout {:?}", cell.block_layout());
    let configs = [
        (1usize, PoolKind::Builtin),
        (2, PoolKind::Builtin),
        (2, PoolKind::Rayon),
    ];
    for (threads, kind) in configs.iter().chain(configs.iter()).copied() {
        let pool = Timed {
            pool: StepPool::new(kind, threads).unwrap(),
            log: Default::default(),
        };
        let mut per_phase = [0.0f64; 16];
        let mut busy_phase = [0.0f64; 16];
        let mut counts = [0usize; 16];
        let mut total = 0.0;
        let mut builds = cell.neighbour_builds();
        let mut rebuild_steps = 0.0;
        pool.pool.install(|| {
            for _ in 0..steps {
                pool.log.lock().unwrap().clear();
                let t0 = Instant::now();
                cell.step_parallel(&pool).unwrap();
                let dt = t0.elapsed().as_secs_f64();
                total += dt;
                let log = pool.log.lock().unwrap();
                let phases: f64 = log.iter().map(|x| x.1).sum();
                if cell.neighbour_builds() != builds {
                    builds = cell.neighbour_builds();
                    rebuild_steps += dt - phases;
                }
                for (k, (c, t, b)) in log.iter().enumerate() {
                    per_phase[k] += t;
                    busy_phase[k] += b;
                    counts[k] = *c;
                }
                per_phase[15] += dt - phases;
            }
        });
        println!(
            "threads {threads} ({kind:?}): {:.1} us/step; phases (items: wall us/step, in items us/step):",
            1e6 * total / steps as f64
        );
        for k in 0..15 {
            if counts[k] > 0 {
                println!(
                    "  {:2} ({:4} items): {:8.1} {:8.1}",
                    k,
                    counts[k],
                    1e6 * per_phase[k] / steps as f64,
                    1e6 * busy_phase[k] / steps as f64
                );
            }
        }
        println!(
            "  outside phases: {:.1} us/step (of which in rebuild steps {:.1})",
            1e6 * per_phase[15] / steps as f64,
            1e6 * rebuild_steps / steps as f64
        );
    }
}
