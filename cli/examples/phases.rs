//! Where the parallel step's time goes: per-phase wall time of `ShearCell::step_parallel` on a
//! loaded cell, on rayon pools of 1 and 2 threads (twice each, interleaved). Phases in order:
//! first half kick and drift, the colours of pair blocks, wall contacts, second half kick.
//! `cargo run --release -p shearcell-cli --example phases -- mix-dense 2000 200`

use shearcell_kernel::{
    Buffers, Capacity, ParallelFor, ProtocolRun, SampleDef, Scenario, ShearCell, ShearProtocol,
    Stage,
};
use std::time::Instant;

struct Timed {
    pool: rayon::ThreadPool,
    log: std::sync::Mutex<Vec<(usize, f64)>>,
}

impl ParallelFor for Timed {
    fn run(&self, count: usize, task: &(dyn Fn(usize) + Sync)) {
        use rayon::prelude::*;
        let t0 = Instant::now();
        (0..count).into_par_iter().for_each(task);
        self.log
            .lock()
            .unwrap()
            .push((count, t0.elapsed().as_secs_f64()));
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
    let mut def = SampleDef::paper(scenario);
    def.particles = n;
    def.cell_length *= (n as f64 / 5000.0).cbrt();
    let cap = if scenario.is_mix() {
        Capacity::mixed(n)
    } else {
        Capacity::spheres(n)
    };
    let mut cell = ShearCell::new(&def.cell_def(), Buffers::allocate(&cap)).unwrap();
    def.populate(&mut cell).unwrap();
    let protocol = ShearProtocol {
        approach_velocity: 0.5,
        load_change_time: 0.3,
        friction_start_time: 0.3,
        shear_start_time: 0.35,
        ..def.protocol()
    };
    let mut run = ProtocolRun::start(protocol, &mut cell).unwrap();
    while cell.time() < 0.4 || run.stage() != Stage::Shear {
        run.step(&mut cell).unwrap();
    }
    measure(&mut cell, steps);
}

/// Time `steps` steps on pools of 1 and 2 threads (twice each), phase by phase.
fn measure(cell: &mut ShearCell<shearcell_kernel::Heap>, steps: usize) {
    println!("layout {:?}", cell.block_layout());
    for threads in [1usize, 2, 1, 2] {
        let pool = Timed {
            pool: rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap(),
            log: Default::default(),
        };
        let mut per_phase = [0.0f64; 16];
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
                for (k, (c, t)) in log.iter().enumerate() {
                    per_phase[k] += t;
                    counts[k] = *c;
                }
                per_phase[15] += dt - phases;
            }
        });
        println!(
            "threads {threads}: {:.1} us/step; phases (items: us/step):",
            1e6 * total / steps as f64
        );
        for k in 0..15 {
            if counts[k] > 0 {
                println!(
                    "  {:2} ({:4} items): {:8.1}",
                    k,
                    counts[k],
                    1e6 * per_phase[k] / steps as f64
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
