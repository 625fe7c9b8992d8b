//! A bounded Levenberg–Marquardt least-squares minimiser for small problems (a handful of
//! parameters, a few hundred residuals, a residual function that may fail), used by
//! `shearcell fit`.
//!
//! - The parameters are mapped linearly onto the unit box `[0, 1]ⁿ` (`x = lo + (hi − lo) u`),
//!   so that the damping, the finite-difference steps and the tolerances are the same for
//!   every parameter whatever its units.
//! - The Jacobian is by forward differences of step `fd_step` in `u` (backward at the upper
//!   bound, or where the forward point cannot be evaluated).
//! - A step solves `(JᵀJ + λ diag(JᵀJ)) δ = −Jᵀr` over the *free* parameters: a parameter on a
//!   bound whose gradient points out of the box is held there for that step (a simple active
//!   set); the trial point is then projected onto the box.
//! - A trial is accepted only if it lowers the cost `‖r‖²`, so the cost never rises from the
//!   start: the result is never worse than the starting point. `λ` is divided by 3 on success
//!   and multiplied by 4 on failure.
//! - A residual function returning `None` (or a non-finite value) is an infinitely bad point:
//!   the trial is rejected and `λ` grows, which shortens the step.

use std::time::Instant;

/// Stopping rules.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Residual-function evaluations allowed (the Jacobian costs one per free parameter).
    pub max_evaluations: usize,
    /// Accepted-or-not Jacobian iterations allowed.
    pub max_iterations: usize,
    /// Stop (with the best point so far) once this instant has passed.
    pub deadline: Option<Instant>,
    /// Finite-difference step in unit-box coordinates.
    pub fd_step: f64,
    /// Converged when an accepted step lowers the cost by less than this fraction.
    pub cost_tolerance: f64,
    /// Converged when the step (in unit-box coordinates, max norm) is below this.
    pub step_tolerance: f64,
    /// Converged when the cost is below this (an exact fit).
    pub cost_floor: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            max_evaluations: 1000,
            max_iterations: 200,
            deadline: None,
            fd_step: 1e-5,
            cost_tolerance: 1e-9,
            step_tolerance: 1e-9,
            cost_floor: 1e-28,
        }
    }
}

/// Why the minimiser stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// An accepted step changed the cost by less than the tolerance, the cost reached the
    /// floor, or no parameter can move (all held on bounds).
    Converged,
    /// The step became smaller than the step tolerance.
    SmallStep,
    /// No step of any length lowered the cost (λ grew past 1e12).
    NoProgress,
    /// The iteration limit was reached.
    MaxIterations,
    /// The evaluation limit was reached.
    MaxEvaluations,
    /// The deadline passed.
    Deadline,
    /// The residuals could not be evaluated at the starting point.
    StartFailed,
}

impl Stop {
    /// A short description.
    pub fn describe(self) -> &'static str {
        match self {
            Stop::Converged => "converged",
            Stop::SmallStep => "step below tolerance",
            Stop::NoProgress => "no further decrease found",
            Stop::MaxIterations => "iteration limit",
            Stop::MaxEvaluations => "evaluation limit",
            Stop::Deadline => "time limit",
            Stop::StartFailed => "start point cannot be evaluated",
        }
    }
}

/// Result of [`least_squares`].
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Best parameters found (the start, projected onto the box, if nothing was better).
    pub x: Vec<f64>,
    /// `‖r‖²` at `x` (infinite if the start failed).
    pub cost: f64,
    /// `‖r‖²` at the (projected) start.
    pub start_cost: f64,
    /// Residual evaluations used.
    pub evaluations: usize,
    /// Jacobian iterations used.
    pub iterations: usize,
    /// Why it stopped.
    pub stop: Stop,
}

fn cost_of(r: &[f64]) -> f64 {
    let c: f64 = r.iter().map(|v| v * v).sum();
    if c.is_finite() { c } else { f64::INFINITY }
}

/// Solve `a x = b` (dense, `n ≤ ~10`) by Gaussian elimination with partial pivoting.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for k in 0..n {
        let p = (k..n).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        if a[p][k] == 0.0 || a[p][k].is_nan() {
            return None;
        }
        a.swap(k, p);
        b.swap(k, p);
        let (top, rest) = a.split_at_mut(k + 1);
        let pivot = &top[k];
        for (i, row) in rest.iter_mut().enumerate() {
            let f = row[k] / pivot[k];
            for (x, &y) in row[k..].iter_mut().zip(&pivot[k..]) {
                *x -= f * y;
            }
            b[k + 1 + i] -= f * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k][j] * x[j]).sum();
        x[k] = (b[k] - s) / a[k][k];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Minimise `‖f(x)‖²` over the box `lo ≤ x ≤ hi`, from `x0` (projected onto the box).
/// A parameter with `lo == hi` is fixed. `f` returns the residual vector (always of the same
/// length), or `None` where it cannot be evaluated.
///
/// # Panics
/// If the slices differ in length or a bound is not finite or `lo > hi`.
pub fn least_squares<F>(mut f: F, x0: &[f64], lo: &[f64], hi: &[f64], opts: &Options) -> Outcome
where
    F: FnMut(&[f64]) -> Option<Vec<f64>>,
{
    let n = x0.len();
    assert!(lo.len() == n && hi.len() == n, "bounds of the wrong length");
    for j in 0..n {
        assert!(
            lo[j].is_finite() && hi[j].is_finite() && lo[j] <= hi[j],
            "bad bounds for parameter {j}"
        );
    }
    let span: Vec<f64> = (0..n).map(|j| hi[j] - lo[j]).collect();
    let to_x = |u: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|j| (lo[j] + span[j] * u[j]).clamp(lo[j], hi[j]))
            .collect()
    };
    // The start exactly as given (projected), not as mapped to u and back.
    let x_start: Vec<f64> = (0..n).map(|j| x0[j].clamp(lo[j], hi[j])).collect();
    let mut u: Vec<f64> = (0..n)
        .map(|j| {
            if span[j] > 0.0 {
                ((x0[j] - lo[j]) / span[j]).clamp(0.0, 1.0)
            } else {
                0.0
            }
        })
        .collect();
    let mut evaluations = 0usize;
    let mut eval_x = |x: &[f64], evaluations: &mut usize| -> Option<(Vec<f64>, f64)> {
        *evaluations += 1;
        let r = f(x)?;
        let c = cost_of(&r);
        c.is_finite().then_some((r, c))
    };
    let first = eval_x(&x_start, &mut evaluations);
    let mut eval = |u: &[f64], evaluations: &mut usize| eval_x(&to_x(u), evaluations);
    let Some((mut r, mut cost)) = first else {
        return Outcome {
            x: x_start,
            cost: f64::INFINITY,
            start_cost: f64::INFINITY,
            evaluations,
            iterations: 0,
            stop: Stop::StartFailed,
        };
    };
    let start_cost = cost;
    let mut moved = false;
    let movable: Vec<usize> = (0..n).filter(|&j| span[j] > 0.0).collect();
    let mut lambda = 1e-3;
    let mut iterations = 0usize;
    let out_of_time = || opts.deadline.is_some_and(|d| Instant::now() >= d);
    let stop = 'outer: loop {
        if cost <= opts.cost_floor {
            break Stop::Converged;
        }
        if iterations >= opts.max_iterations {
            break Stop::MaxIterations;
        }
        if evaluations + movable.len() + 1 > opts.max_evaluations {
            break Stop::MaxEvaluations;
        }
        if out_of_time() {
            break Stop::Deadline;
        }
        iterations += 1;
        // Jacobian by finite differences in u.
        let m = r.len();
        let mut jac = vec![vec![0.0; m]; n];
        for &j in &movable {
            let h0 = if u[j] + opts.fd_step > 1.0 {
                -opts.fd_step
            } else {
                opts.fd_step
            };
            for h in [h0, -h0] {
                let mut up = u.clone();
                up[j] = (u[j] + h).clamp(0.0, 1.0);
                let dh = up[j] - u[j];
                if dh == 0.0 {
                    continue;
                }
                if let Some((rp, _)) = eval(&up, &mut evaluations) {
                    for i in 0..m {
                        jac[j][i] = (rp[i] - r[i]) / dh;
                    }
                    break;
                }
            }
        }
        let grad: Vec<f64> = (0..n)
            .map(|j| (0..m).map(|i| jac[j][i] * r[i]).sum())
            .collect();
        let gram = |a: usize, b: usize| -> f64 { (0..m).map(|i| jac[a][i] * jac[b][i]).sum() };
        // Inner loop: adjust λ until a step lowers the cost.
        loop {
            let free: Vec<usize> = movable
                .iter()
                .copied()
                .filter(|&j| !((u[j] <= 0.0 && grad[j] > 0.0) || (u[j] >= 1.0 && grad[j] < 0.0)))
                .filter(|&j| gram(j, j) > 0.0)
                .collect();
            if free.is_empty() {
                break 'outer Stop::Converged;
            }
            let max_diag = free.iter().map(|&j| gram(j, j)).fold(0.0, f64::max);
            let a: Vec<Vec<f64>> = free
                .iter()
                .map(|&p| {
                    free.iter()
                        .map(|&q| {
                            let g = gram(p, q);
                            if p == q {
                                g + lambda * g.max(1e-12 * max_diag)
                            } else {
                                g
                            }
                        })
                        .collect()
                })
                .collect();
            let b: Vec<f64> = free.iter().map(|&j| -grad[j]).collect();
            let Some(delta) = solve(a, b) else {
                lambda *= 4.0;
                if lambda > 1e12 {
                    break 'outer Stop::NoProgress;
                }
                continue;
            };
            let mut trial = u.clone();
            for (k, &j) in free.iter().enumerate() {
                trial[j] = (u[j] + delta[k]).clamp(0.0, 1.0);
            }
            let step = (0..n).map(|j| (trial[j] - u[j]).abs()).fold(0.0, f64::max);
            if step < opts.step_tolerance {
                break 'outer Stop::SmallStep;
            }
            if evaluations >= opts.max_evaluations {
                break 'outer Stop::MaxEvaluations;
            }
            match eval(&trial, &mut evaluations) {
                Some((rt, ct)) if ct < cost => {
                    let relative = (cost - ct) / cost;
                    moved = true;
                    u = trial;
                    r = rt;
                    cost = ct;
                    lambda = (lambda / 3.0).max(1e-12);
                    if relative < opts.cost_tolerance {
                        break 'outer Stop::Converged;
                    }
                    break;
                }
                _ => {
                    lambda *= 4.0;
                    if lambda > 1e12 {
                        break 'outer Stop::NoProgress;
                    }
                    if out_of_time() {
                        break 'outer Stop::Deadline;
                    }
                }
            }
        }
    };
    Outcome {
        x: if moved { to_x(&u) } else { x_start },
        cost,
        start_cost,
        evaluations,
        iterations,
        stop,
    }
}

/// Point `index` (≥ 1) of the Halton sequence in `[0, 1)^dim` (bases 2, 3, 5, …): evenly
/// spread, deterministic starting points for restarts. `dim ≤ 10`.
pub fn halton(index: usize, dim: usize) -> Vec<f64> {
    const PRIMES: [usize; 10] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29];
    PRIMES[..dim]
        .iter()
        .map(|&b| {
            let (mut i, mut f, mut v) = (index, 1.0, 0.0);
            while i > 0 {
                f /= b as f64;
                v += f * (i % b) as f64;
                i /= b;
            }
            v
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rosenbrock(x: &[f64]) -> Option<Vec<f64>> {
        Some(vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]])
    }

    #[test]
    fn finds_the_rosenbrock_minimum() {
        let out = least_squares(
            rosenbrock,
            &[-1.2, 1.0],
            &[-2.0, -2.0],
            &[2.0, 2.0],
            &Options::default(),
        );
        assert!(
            (out.x[0] - 1.0).abs() < 1e-6 && (out.x[1] - 1.0).abs() < 1e-6,
            "{out:?}"
        );
        assert!(out.cost < 1e-12 && out.start_cost > 1.0);
    }

    #[test]
    fn stops_on_the_bound_when_the_minimum_is_outside() {
        // Minimum of (x − 3)² + (y − 0.5)² is at x = 3; the box stops x at 2.
        let f = |x: &[f64]| Some(vec![x[0] - 3.0, x[1] - 0.5]);
        let out = least_squares(
            f,
            &[0.5, 0.0],
            &[0.0, 0.0],
            &[2.0, 1.0],
            &Options::default(),
        );
        assert_eq!(out.x[0], 2.0);
        assert!((out.x[1] - 0.5).abs() < 1e-9, "{out:?}");
        assert!((out.cost - 1.0).abs() < 1e-9);
    }

    #[test]
    fn failing_points_are_avoided_and_the_cost_never_rises() {
        // The unconstrained minimum (x = 2) cannot be evaluated: nothing beyond 1.5 can.
        let f = |x: &[f64]| (x[0] <= 1.5).then(|| vec![x[0] - 2.0]);
        let out = least_squares(f, &[0.0], &[-5.0], &[5.0], &Options::default());
        assert!(out.x[0] <= 1.5 && out.x[0] > 1.4, "{out:?}");
        assert!(out.cost < 0.4 && out.cost <= out.start_cost);
        // A start that cannot be evaluated is reported as such.
        let g = |_: &[f64]| -> Option<Vec<f64>> { None };
        let out = least_squares(g, &[0.0], &[-1.0], &[1.0], &Options::default());
        assert_eq!(out.stop, Stop::StartFailed);
        assert_eq!(out.evaluations, 1);
    }

    #[test]
    fn fixed_parameters_and_budgets_are_respected() {
        let f = |x: &[f64]| Some(vec![x[0] - 1.0, x[1] - 1.0]);
        let out = least_squares(
            f,
            &[0.0, 0.3],
            &[-2.0, 0.3],
            &[2.0, 0.3],
            &Options::default(),
        );
        assert_eq!(out.x[1], 0.3);
        assert!((out.x[0] - 1.0).abs() < 1e-8);
        let opts = Options {
            max_evaluations: 5,
            ..Options::default()
        };
        let out = least_squares(rosenbrock, &[-1.2, 1.0], &[-2.0, -2.0], &[2.0, 2.0], &opts);
        assert!(out.evaluations <= 5 && out.stop == Stop::MaxEvaluations);
        assert!(out.cost < out.start_cost);
    }

    #[test]
    fn halton_points_are_in_the_unit_box_and_distinct() {
        assert_eq!(halton(1, 2), vec![0.5, 1.0 / 3.0]);
        assert_eq!(halton(2, 2), vec![0.25, 2.0 / 3.0]);
        let pts: Vec<_> = (1..50).map(|i| halton(i, 4)).collect();
        assert!(pts.iter().flatten().all(|v| (0.0..1.0).contains(v)));
        for i in 0..pts.len() {
            for j in 0..i {
                assert_ne!(pts[i], pts[j]);
            }
        }
    }
}
