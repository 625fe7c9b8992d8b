//! Cost of a parallel phase in each pool: `cargo run --release -p shearcell-cli --example
//! pool_latency`. Runs phases of 40 items of about `work` ns each and prints the wall time
//! per phase against the ideal (items × work / threads).
use shearcell_cli::pool::{PoolKind, StepPool};
use shearcell_kernel::ParallelFor;
use std::time::Instant;

fn busy(ns: u64) {
    let t = Instant::now();
    while (t.elapsed().as_nanos() as u64) < ns {
        std::hint::spin_loop();
    }
}

fn main() {
    let pools = [
        ("builtin", StepPool::new(PoolKind::Builtin, 2).unwrap()),
        ("rayon", StepPool::new(PoolKind::Rayon, 2).unwrap()),
    ];
    for work in [0u64, 250, 1000, 2500] {
        for round in 0..3 {
            for (name, pool) in &pools {
                let phases = 20_000;
                let t = pool.install(|| {
                    let t = Instant::now();
                    for _ in 0..phases {
                        pool.run(40, &|_| busy(work));
                    }
                    t.elapsed().as_secs_f64()
                });
                let per = t / phases as f64 * 1e6;
                let ideal = 40.0 * work as f64 / 2.0 / 1e3;
                println!(
                    "work {work:5} ns round {round} {name:8}: {per:7.2} us per phase (ideal {ideal:6.2}, overhead {:6.2})",
                    per - ideal
                );
            }
        }
    }
}
