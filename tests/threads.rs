//! The parallel step gives the same bits as the serial step, for any number of threads, with
//! spheres and with polyhedra, across neighbour-list rebuilds.

use shearcell_kernel::{
    Capacity, Heap, ParallelFor, ProtocolRun, SampleDef, Scenario, ShearCell, ShearProtocol,
};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A minimal pool: `threads` scoped threads pull work items from a shared counter, so items
/// run in a nondeterministic order on nondeterministic threads.
struct ScopedPool {
    threads: usize,
}

impl ParallelFor for ScopedPool {
    fn run(&self, count: usize, task: &(dyn Fn(usize) + Sync)) {
        let next = AtomicUsize::new(0);
        std::thread::scope(|s| {
            for _ in 0..self.threads {
                s.spawn(|| {
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= count {
                            break;
                        }
                        task(k);
                    }
                });
            }
        });
    }
    fn threads(&self) -> usize {
        self.threads
    }
}

fn loaded(scenario: Scenario, n: usize) -> (ShearCell<Heap>, ProtocolRun) {
    let mut def = SampleDef::paper(scenario);
    def.particles = n;
    def.cell_length *= (n as f64 / 5000.0).cbrt();
    let cap = if scenario.is_mix() {
        Capacity::mixed(n)
    } else {
        Capacity::spheres(n)
    };
    let mut c = shearcell_tests::cell(&def.cell_def(), cap);
    def.populate(&mut c).unwrap();
    let protocol = ShearProtocol {
        approach_velocity: 0.5,
        load_change_time: 0.12,
        friction_start_time: 0.12,
        shear_start_time: 0.14,
        shear_rate: 2.0,
        ..def.protocol()
    };
    let mut run = ProtocolRun::start(protocol, &mut c).unwrap();
    while c.time() < 0.15 {
        run.step(&mut c).unwrap();
    }
    (c, run)
}

fn check(scenario: Scenario, n: usize, steps: usize) {
    let (mut cell, run) = loaded(scenario, n);
    // A thin skin makes the window include several neighbour-list rebuilds.
    cell.set_skin(0.02 * cell.skin()).unwrap();
    let mut snapshot = vec![0u8; cell.snapshot_size()];
    cell.write_snapshot(&mut snapshot).unwrap();
    let mut hashes = Vec::new();
    for threads in [1usize, 2, 3, 4] {
        cell.restore_snapshot(&snapshot).unwrap();
        let mut run = run;
        let pool = ScopedPool { threads };
        let builds = cell.neighbour_builds();
        for _ in 0..steps {
            run.update(&mut cell).unwrap();
            if threads == 1 {
                cell.step().unwrap();
            } else {
                cell.step_parallel(&pool).unwrap();
            }
        }
        assert!(
            cell.neighbour_builds() > builds,
            "the window includes rebuilds"
        );
        hashes.push(cell.state_hash());
    }
    assert!(
        hashes.iter().all(|h| *h == hashes[0]),
        "{scenario:?}: {hashes:x?}"
    );
}

#[test]
fn spheres_parallel_step_is_bit_identical_to_serial() {
    check(Scenario::SpheresDense, 600, 400);
}

#[test]
fn mixture_parallel_step_is_bit_identical_to_serial() {
    check(Scenario::MixDense, 240, 300);
}
