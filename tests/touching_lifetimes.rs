//! How long a touching polyhedron pair keeps its contact topology (issue 13, items 3 and 4:
//! worth caching only if it lasts): over a stretch of shear, for every touching
//! polyhedron–polyhedron pair at every step, the closest feature pair (the key of the
//! single-point contact) and the feature labels of the multi-point manifold (the sorted keys
//! of its points), each tracked from step to step with the pair's own warm cache. Prints the
//! histogram of how many consecutive steps each stays the same. A diagnostic, not a check:
//! `cargo test --release -p shearcell-tests --test touching_lifetimes -- --ignored --nocapture`.

use shearcell_kernel::contact::polyhedron::{PairCache, polyhedron_polyhedron};
use shearcell_kernel::contact::{Manifold, ManifoldMode, Pose};
use shearcell_kernel::particle::SPHERE;
use shearcell_kernel::{DVec3, Heap, ProtocolRun, SampleDef, Scenario, ShearCell};
use std::collections::HashMap;

/// Upper bounds of the histogram's bins, in steps (the last bin is open).
const BINS: [u64; 10] = [1, 2, 4, 8, 16, 32, 64, 128, 256, 512];

#[derive(Default)]
struct Lifetimes {
    /// Completed runs per bin (the last entry: longer than the last bound).
    runs: [u64; BINS.len() + 1],
    /// Steps per bin.
    steps: [u64; BINS.len() + 1],
    /// Runs still going at the end (censored), and their steps.
    open: (u64, u64),
}

impl Lifetimes {
    fn close(&mut self, len: u64) {
        let b = BINS.iter().position(|&u| len <= u).unwrap_or(BINS.len());
        self.runs[b] += 1;
        self.steps[b] += len;
    }

    fn print(&self, what: &str) {
        let total: u64 = self.steps.iter().sum::<u64>() + self.open.1;
        let runs: u64 = self.runs.iter().sum::<u64>() + self.open.0;
        // Evaluations that reuse the previous step's topology: all but the first of a run.
        let reused = total - runs;
        eprintln!(
            "{what}: {runs} runs over {total} pair-steps; reuse {:.1} % of pair-steps",
            100.0 * reused as f64 / total as f64
        );
        let mut lo = 1;
        for (b, (&r, &s)) in self.runs.iter().zip(&self.steps).enumerate() {
            let label = match BINS.get(b) {
                Some(&hi) if hi == lo => format!("{hi}"),
                Some(&hi) => format!("{lo}-{hi}"),
                None => format!("> {}", BINS[BINS.len() - 1]),
            };
            eprintln!(
                "  {label:>9} steps: {r:6} runs, {:5.1} % of pair-steps",
                100.0 * s as f64 / total as f64
            );
            lo = BINS.get(b).map_or(lo, |&hi| hi + 1);
        }
        eprintln!(
            "  still going at the end: {} runs, {:.1} % of pair-steps",
            self.open.0,
            100.0 * self.open.1 as f64 / total as f64
        );
    }
}

/// Per pair: warm caches of both modes, the last topology of each and its run length.
struct Track {
    single_cache: PairCache,
    multi_cache: PairCache,
    closest: (u32, u64),
    labels: (Vec<u32>, u64),
    seen: u64,
}

#[test]
#[ignore]
fn report_touching_lifetimes() {
    let n: usize = std::env::var("PARTICLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(600);
    let steps: u64 = std::env::var("STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    // The bench's quick protocol (`shearcell bench`): compression to 0.3 s, friction from
    // 0.3 s, shear at the paper's rate from 0.35 s; measured from 0.36 s on.
    let def = SampleDef::scaled(Scenario::MixDense, n);
    let mut cell: ShearCell<Heap> = shearcell_tests::cell(&def.cell_def(), def.capacity());
    def.populate(&mut cell).unwrap();
    let protocol = def.quick_protocol();
    let mut run = ProtocolRun::start(protocol, &mut cell).unwrap();
    while cell.time() < 0.36 {
        run.step(&mut cell).unwrap();
    }
    let mut tracks: HashMap<(usize, usize, u64), Track> = HashMap::new();
    let (mut closest, mut labels) = (Lifetimes::default(), Lifetimes::default());
    let mut manifold = Manifold::new();
    for step in 1..=steps {
        run.step(&mut cell).unwrap();
        let (b, props, q) = (cell.bodies(), cell.props(), cell.orientations());
        let pairs: Vec<_> = cell
            .touching_shape_pairs()
            .filter(|&(i, j, _)| props[i].shape != SPHERE && props[j].shape != SPHERE)
            .collect();
        for (i, j, image) in pairs {
            let (si, sj) = (
                cell.shape(props[i].shape).unwrap(),
                cell.shape(props[j].shape).unwrap(),
            );
            let pi = Pose {
                position: b[i].position,
                rotation: q[i],
            };
            let pj = Pose {
                position: b[j].position + DVec3::X * (image * cell.length_x()),
                rotation: q[j],
            };
            let t = tracks.entry((i, j, image.to_bits())).or_insert(Track {
                single_cache: PairCache::default(),
                multi_cache: PairCache::default(),
                closest: (u32::MAX, 0),
                labels: (Vec::new(), 0),
                seen: 0,
            });
            polyhedron_polyhedron(
                si,
                &pi,
                sj,
                &pj,
                ManifoldMode::SinglePoint,
                &mut t.single_cache,
                &mut manifold,
            );
            let key = manifold.first().map_or(u32::MAX, |c| c.feature);
            polyhedron_polyhedron(
                si,
                &pi,
                sj,
                &pj,
                ManifoldMode::MultiPoint,
                &mut t.multi_cache,
                &mut manifold,
            );
            let mut keys: Vec<u32> = manifold.iter().map(|c| c.feature).collect();
            keys.sort_unstable();
            // A pair not seen at the previous step starts new runs.
            let fresh = t.seen + 1 != step;
            if fresh || key != t.closest.0 {
                if !fresh && t.closest.1 > 0 {
                    closest.close(t.closest.1);
                }
                t.closest = (key, 0);
            }
            if fresh || keys != t.labels.0 {
                if !fresh && t.labels.1 > 0 {
                    labels.close(t.labels.1);
                }
                t.labels = (keys, 0);
            }
            t.closest.1 += 1;
            t.labels.1 += 1;
            t.seen = step;
        }
        // Pairs that stopped touching end their runs.
        for t in tracks.values_mut() {
            if t.seen + 1 == step && t.closest.1 > 0 {
                closest.close(t.closest.1);
                labels.close(t.labels.1);
                t.closest.1 = 0;
                t.labels.1 = 0;
            }
        }
    }
    for t in tracks.values() {
        if t.seen == steps {
            closest.open.0 += 1;
            closest.open.1 += t.closest.1;
            labels.open.0 += 1;
            labels.open.1 += t.labels.1;
        }
    }
    eprintln!(
        "mix-dense {n} particles, {steps} steps of shear from t = 0.36 s (dt {:.3e} s)",
        cell.time_step()
    );
    closest.print("closest feature pair (single-point key)");
    labels.print("multi-point manifold labels (sorted point keys)");
}
