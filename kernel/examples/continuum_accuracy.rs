//! Run time against error for the continuum model.
//!
//! `cargo run --release -p shearcell-kernel --example continuum_accuracy [-- dense|loose [repeats]]`
//!
//! For a range of sub-cell sizes (11, 22, 44 rows over the paper's 1.1 m, the boundary layers
//! kept 0.1 m thick) and time steps, runs the paper case from t = 0 to 10 s (shear from 3 s)
//! and compares the sample-average curves σxz/σzz, σzz and η over the shear phase, sampled
//! every 0.1 s (every step for dt > 0.1 s), with a finely resolved reference run (88 rows,
//! dt = 0.000625 s) at the same times. The wall time
//! is the median of several repeats, all measured side by side in this one process. Prints a
//! markdown table; `docs/continuum.md` holds a copy.
//!
//! One column is used (the state is uniform along x, so the results are the same for any
//! number of columns; the run time grows linearly with it).

use shearcell_kernel::continuum::{ContinuumCell, ContinuumParams, buffer_len};
use std::time::Instant;

const T_END: f64 = 10.0;
const SAMPLE_EVERY: f64 = 0.1;

struct Curves {
    /// Sample times as multiples of SAMPLE_EVERY.
    index: Vec<u64>,
    ratio: Vec<f64>,
    szz: Vec<f64>,
    eta: Vec<f64>,
    max_iterations: u32,
    total_iterations: u64,
}

fn run(base: &ContinuumParams, refine: usize, dt: f64) -> Curves {
    let mut p = *base;
    p.columns = 1;
    p.rows = 11 * refine;
    p.boundary_rows = refine;
    p.cell_size = 0.1 / refine as f64;
    let mut cell = ContinuumCell::new(p, vec![0.0; buffer_len(p.columns, p.rows)]).unwrap();
    let steps = (T_END / dt).round() as u64;
    // Sample every SAMPLE_EVERY, or every step when the step is longer; `index` counts
    // SAMPLE_EVERY intervals so that runs can be compared at common times.
    let every = (SAMPLE_EVERY / dt).round().max(1.0) as u64;
    let spacing = every as f64 * dt;
    let per = (spacing / SAMPLE_EVERY).round() as u64;
    assert!(
        (per as f64 * SAMPLE_EVERY - spacing).abs() < 1e-9,
        "dt must fit the sampling"
    );
    let mut c = Curves {
        index: Vec::new(),
        ratio: Vec::new(),
        szz: Vec::new(),
        eta: Vec::new(),
        max_iterations: 0,
        total_iterations: 0,
    };
    for s in 1..=steps {
        let r = cell.step(dt).unwrap();
        c.max_iterations = c.max_iterations.max(r.iterations);
        c.total_iterations += r.iterations as u64;
        if s.is_multiple_of(every) && s as f64 * dt > p.shear_start - 1e-9 {
            let m = cell.measure();
            c.index.push(s / every * per);
            c.ratio.push(m.stress_ratio.unwrap());
            c.szz.push(m.sigma_zz);
            c.eta.push(m.eta);
        }
    }
    c
}

/// Max and RMS difference of curve `a` (taken at times `ia`) from `b` (at times `ib`), at the
/// times `a` has.
fn errors_at(ia: &[u64], a: &[f64], ib: &[u64], b: &[f64]) -> (f64, f64) {
    let mut max = 0.0f64;
    let mut sq = 0.0;
    for (t, x) in ia.iter().zip(a) {
        let k = ib.binary_search(t).expect("reference sample at this time");
        let d = (x - b[k]).abs();
        max = max.max(d);
        sq += d * d;
    }
    (max, (sq / a.len() as f64).sqrt())
}

fn errors(a: &[f64], b: &[f64]) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    let i: Vec<u64> = (0..a.len() as u64).collect();
    errors_at(&i, a, &i, b)
}

/// Observed order from three solutions at resolutions r, r/2, r/4 (successive differences).
fn orders(a: &Curves, b: &Curves, c: &Curves) -> [f64; 3] {
    let o = |x: &[f64], y: &[f64], z: &[f64]| {
        let d1 = errors(x, y).0;
        let d2 = errors(y, z).0;
        (d1 / d2).log2()
    };
    [
        o(&a.ratio, &b.ratio, &c.ratio),
        o(&a.szz, &b.szz, &c.szz),
        o(&a.eta, &b.eta, &c.eta),
    ]
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).map(String::as_str).unwrap_or("dense");
    let repeats: usize = args
        .get(2)
        .map(|s| s.parse().expect("repeats"))
        .unwrap_or(5);
    let base = ContinuumParams::paper_case(case).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });

    let t0 = Instant::now();
    let reference = run(&base, 8, 0.000625);
    let ref_time = t0.elapsed().as_secs_f64();

    println!(
        "Case `{case}`, t = 0–{T_END} s, shear from {} s; reference 88 rows, dt = 0.000625 s ({ref_time:.2} s).",
        base.shear_start
    );
    println!(
        "Errors are max (RMS) over the samples every {SAMPLE_EVERY} s in the shear phase; wall time is the median of {repeats} runs.\n"
    );
    println!(
        "| rows | h (m) | dt (s) | dt / (h/c_p) | wall (ms) | iterations/step (max) | σxz/σzz err | σzz err (Pa) | η err |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---|---|---|");
    let c_p = {
        let p = base;
        let e = p.youngs_modulus * (p.eta0 / p.eta_c).powf(p.n_str);
        let nu = p.poisson_ratio;
        let m = e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
        (m / (p.solid_density * p.eta0)).sqrt()
    };
    for refine in [1usize, 2, 4] {
        for dt in [1.0, 0.5, 0.2, 0.1, 0.05, 0.025, 0.0125, 0.00625] {
            let mut times = Vec::new();
            let mut curves = None;
            for _ in 0..repeats {
                let t = Instant::now();
                let c = run(&base, refine, dt);
                times.push(t.elapsed().as_secs_f64());
                curves = Some(c);
            }
            let c = curves.unwrap();
            let h = 0.1 / refine as f64;
            let steps = (T_END / dt).round();
            let (ci, ri) = (&c.index, &reference.index);
            let (rm, rr) = errors_at(ci, &c.ratio, ri, &reference.ratio);
            let (sm, sr) = errors_at(ci, &c.szz, ri, &reference.szz);
            let (em, er) = errors_at(ci, &c.eta, ri, &reference.eta);
            println!(
                "| {} | {h} | {dt} | {:.1} | {:.2} | {:.1} ({}) | {rm:.2e} ({rr:.2e}) | {sm:.2} ({sr:.2}) | {em:.2e} ({er:.2e}) |",
                11 * refine,
                dt / (h / c_p),
                median(times) * 1e3,
                c.total_iterations as f64 / steps,
                c.max_iterations,
            );
        }
    }

    println!(
        "\nObserved orders from successive differences (max norm), log2(|u1 − u2| / |u2 − u4|):\n"
    );
    println!(
        "| study | resolutions | σxz/σzz | σzz | η | max \\|u1 − u2\\| of σxz/σzz, σzz (Pa), η |"
    );
    println!("|---|---|---:|---:|---:|---|");
    let fine_dt: f64 = args
        .get(3)
        .map(|s| s.parse().expect("fine dt"))
        .unwrap_or(0.00125);
    let space: Vec<Curves> = [1usize, 2, 4, 8]
        .iter()
        .map(|&r| run(&base, r, fine_dt))
        .collect();
    for w in 0..2 {
        let o = orders(&space[w], &space[w + 1], &space[w + 2]);
        println!(
            "| space, dt = {fine_dt} s | {}, {}, {} rows | {:.2} | {:.2} | {:.2} | {:.1e}, {:.1e}, {:.1e} |",
            11 << w,
            22 << w,
            44 << w,
            o[0],
            o[1],
            o[2],
            errors(&space[w].ratio, &space[w + 1].ratio).0,
            errors(&space[w].szz, &space[w + 1].szz).0,
            errors(&space[w].eta, &space[w + 1].eta).0,
        );
    }
    let dts = [0.1, 0.05, 0.025, 0.0125, 0.00625];
    let time: Vec<Curves> = dts.iter().map(|&dt| run(&base, 1, dt)).collect();
    for w in 0..3 {
        let o = orders(&time[w], &time[w + 1], &time[w + 2]);
        println!(
            "| time, 11 rows | dt = {}, {}, {} s | {:.2} | {:.2} | {:.2} | {:.1e}, {:.1e}, {:.1e} |",
            dts[w],
            dts[w + 1],
            dts[w + 2],
            o[0],
            o[1],
            o[2],
            errors(&time[w].ratio, &time[w + 1].ratio).0,
            errors(&time[w].szz, &time[w + 1].szz).0,
            errors(&time[w].eta, &time[w + 1].eta).0,
        );
    }
}
