//! Print the row profile of a paper case at a given time.
//!
//! `cargo run --release -p shearcell-kernel --example continuum_profile -- dense [t] [refine] [dt]`
//! (`refine` divides the sub-cell size, keeping the 1.1 m height and 0.1 m boundary layers).
use shearcell_kernel::continuum::{ContinuumCell, ContinuumParams, RowProfile, buffer_len};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).map(String::as_str).unwrap_or("dense");
    let t_end: f64 = args.get(2).map(|s| s.parse().expect("t")).unwrap_or(10.0);
    let refine: usize = args.get(3).map(|s| s.parse().expect("refine")).unwrap_or(1);
    let dt: f64 = args.get(4).map(|s| s.parse().expect("dt")).unwrap_or(0.01);
    let mut p = ContinuumParams::paper_case(case).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    p.rows *= refine;
    p.boundary_rows *= refine;
    p.cell_size /= refine as f64;
    let mut cell = ContinuumCell::new(p, vec![0.0; buffer_len(p.columns, p.rows)]).unwrap();
    for _ in 0..(t_end / dt).round() as u64 {
        cell.step(dt).unwrap();
    }
    let mut rows = vec![RowProfile::default(); p.rows];
    cell.profile(0, &mut rows).unwrap();
    println!("z,eta,u_x,u_z,sigma_xx,sigma_zz,sigma_xz");
    for r in rows.iter().rev() {
        println!(
            "{:.4},{:.6},{:.6},{:.3e},{:.2},{:.2},{:.2}",
            r.z, r.eta, r.u_x, r.u_z, r.sigma_xx, r.sigma_zz, r.sigma_xz
        );
    }
    let m = cell.measure();
    println!("# sample eta {:.6}, mass {:.6}", m.eta, m.mass);
}
