//! Run one of the paper's continuum cases and print the sample averages as CSV.
//!
//! `cargo run --release -p shearcell-kernel --example continuum_case -- dense [dt] [t_end] [every]`
use shearcell_kernel::continuum::{ContinuumCell, ContinuumParams};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).map(String::as_str).unwrap_or("dense");
    let dt: f64 = args.get(2).map(|s| s.parse().expect("dt")).unwrap_or(0.01);
    let t_end: f64 = args
        .get(3)
        .map(|s| s.parse().expect("t_end"))
        .unwrap_or(10.0);
    let every: u64 = args.get(4).map(|s| s.parse().expect("every")).unwrap_or(10);
    let params = match ContinuumParams::paper_case(case) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let storage = vec![0.0; shearcell_kernel::continuum::buffer_len(params.columns, params.rows)];
    let mut cell = ContinuumCell::new(params, storage).expect("valid parameters");
    println!(
        "t,sigma_xx,sigma_zz,sigma_xz,ratio_xz,ratio_xx,stress_angle,rate_angle,eta,mass,iterations"
    );
    let n = (t_end / dt).round() as u64;
    let mut max_iter = 0;
    for s in 1..=n {
        let r = cell.step(dt).expect("step");
        max_iter = max_iter.max(r.iterations);
        if s.is_multiple_of(every) {
            let m = cell.measure();
            println!(
                "{:.4},{:.3},{:.3},{:.3},{:.5},{:.5},{:.3},{:.3},{:.6},{:.6},{}",
                m.time,
                m.sigma_xx,
                m.sigma_zz,
                m.sigma_xz,
                m.stress_ratio.unwrap_or(f64::NAN),
                m.lateral_ratio.unwrap_or(f64::NAN),
                m.principal_stress_angle_deg.unwrap_or(f64::NAN),
                m.principal_strain_rate_angle_deg.unwrap_or(f64::NAN),
                m.eta,
                m.mass,
                max_iter
            );
            max_iter = 0;
        }
    }
}
