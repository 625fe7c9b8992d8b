//! Shared helpers for the workspace integration tests.

pub mod certificate_checks;
pub mod contact_checks;
pub mod snapshot_checks;

use shearcell_kernel::{Buffers, Capacity, CellDef, Heap, ShearCell};

/// A heap-backed cell with the given definition and capacity.
pub fn cell(def: &CellDef, capacity: Capacity) -> ShearCell<Heap> {
    ShearCell::new(def, Buffers::allocate(&capacity)).expect("valid cell definition")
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
