//! Unit tests that need the internals.

use super::*;
use std::vec;
use std::vec::Vec;

fn cell(p: ContinuumParams) -> ContinuumCell<Vec<f64>> {
    ContinuumCell::new(p, vec![0.0; buffer_len(p.columns, p.rows)]).unwrap()
}

/// The columns are coupled through the `x` terms: a disturbance in one column reaches its
/// neighbours (and only through them), and the iteration still converges. Without this, the
/// bit-identical columns of a uniform run would prove nothing.
#[test]
fn columns_are_coupled_through_the_x_terms() {
    let mut p = ContinuumParams::paper_dense();
    p.columns = 5;
    p.shear_start = 1.0e3;
    let mut c = cell(p);
    let l = c.layout;
    {
        let f = l.split(c.storage.as_mut_slice());
        f.szz[l.c(2, 5)] += 100.0;
    }
    let mut worst = 0u32;
    // The x coupling is lagged in the iteration (Jacobi across columns), which converges
    // quickly only for steps small against the viscous time across a cell: fine here, and
    // never needed by the x-uniform runs of the model.
    for _ in 0..100 {
        worst = worst.max(c.step(0.002).unwrap().iterations);
    }
    let st = l.state(c.storage.as_slice());
    let uz = |i: usize| st.uz[l.f(i, 6)];
    let ux = |i: usize| st.ux[l.f(i, 5)];
    // Vertical motion in the disturbed column, and its neighbours dragged along.
    assert!(uz(2).abs() > 1e-5, "{}", uz(2));
    assert!(
        uz(1).abs() > 1e-9 && uz(3).abs() > 1e-9,
        "{} {}",
        uz(1),
        uz(3)
    );
    // Horizontal flow in the neighbours (the σxz of ∂u_z/∂x), antisymmetric about column 2.
    assert!(ux(1).abs() > 1e-9, "{}", ux(1));
    assert!(
        (ux(1) + ux(3)).abs() < 1e-3 * ux(1).abs(),
        "{} {}",
        ux(1),
        ux(3)
    );
    std::println!("worst iterations {worst}");
    assert!(worst < 40, "{worst} iterations");
}

#[test]
fn a_failed_step_leaves_the_state_alone() {
    let mut p = ContinuumParams::paper_dense();
    p.max_iterations = 1;
    p.shear_start = 0.0;
    let mut c = cell(p);
    let before: Vec<u64> = c.state().iter().map(|x| x.to_bits()).collect();
    assert_eq!(
        c.step(0.1),
        Err(Error::NumericalInstability(
            "continuum implicit iteration did not converge"
        ))
    );
    let after: Vec<u64> = c.state().iter().map(|x| x.to_bits()).collect();
    assert_eq!(before, after);
    assert_eq!(
        (c.time(), c.steps(), c.driven_speed(), c.startup),
        (0.0, 0, 0.0, 0)
    );
    // The scratch space was used, so the check above is not vacuous.
    let scratch = &c.storage[state_len(p.columns, p.rows)..];
    assert!(scratch.iter().any(|&x| x != 0.0));
}
