//! Shared helpers for the workspace integration tests.

pub mod certificate_checks;
pub mod contact_checks;
pub mod snapshot_checks;

use shearcell_kernel::{
    Buffers, Capacity, CellDef, Heap, ParallelFor, ProtocolRun, SampleDef, ShearCell, ShearProtocol,
};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A heap-backed cell with the given definition and capacity.
pub fn cell(def: &CellDef, capacity: Capacity) -> ShearCell<Heap> {
    ShearCell::new(def, Buffers::allocate(&capacity)).expect("valid cell definition")
}

/// A sample of `def` under a fast protocol (approach at 0.5 m/s, load change and friction at
/// 0.12 s, shear from 0.14 s at 2 s⁻¹), stepped until `until` s: a small loaded, shearing
/// cell in a second or two.
pub fn fast_sheared(def: &SampleDef, until: f64) -> (ShearCell<Heap>, ProtocolRun) {
    let mut c = cell(&def.cell_def(), def.capacity());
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
    while c.time() < until {
        run.step(&mut c).unwrap();
    }
    (c, run)
}

/// Time at which the sampled signal `(t, y)` first crosses zero in the given direction
/// (`rising`: from negative to non-negative), by linear interpolation.
pub fn crossing(samples: &[(f64, f64)], rising: bool, after: f64) -> Option<f64> {
    samples.windows(2).find_map(|w| {
        let ((t0, y0), (t1, y1)) = (w[0], w[1]);
        if t0 < after {
            return None;
        }
        let hit = if rising {
            y0 < 0.0 && y1 >= 0.0
        } else {
            y0 > 0.0 && y1 <= 0.0
        };
        hit.then(|| t0 + (t1 - t0) * (-y0) / (y1 - y0))
    })
}

/// A minimal pool: `threads` scoped threads pull work items from a shared counter, so items
/// run in a nondeterministic order on nondeterministic threads.
pub struct ScopedPool {
    /// Worker threads.
    pub threads: usize,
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
