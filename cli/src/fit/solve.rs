//! A fit problem (free parameters, bounds, target) and its minimisation from several starts.

use super::{FitParam, Target};
use crate::optim::{self, Stop, halton};
use shearcell_kernel::continuum::ContinuumParams;
use std::time::Instant;

/// A fit problem: which parameters vary, within which bounds, against which target.
#[derive(Clone, Debug)]
pub struct Problem {
    /// Every other parameter (and the start of the free ones).
    pub base: ContinuumParams,
    /// The free parameters.
    pub free: Vec<FitParam>,
    /// Their lower bounds.
    pub lower: Vec<f64>,
    /// Their upper bounds.
    pub upper: Vec<f64>,
    /// The DEM curves.
    pub target: Target,
    /// Time step of the continuum runs, s.
    pub dt: f64,
}

impl Problem {
    /// `free` with their default bounds, starting from `base`.
    pub fn new(base: ContinuumParams, free: Vec<FitParam>, target: Target, dt: f64) -> Self {
        let (lower, upper) = free
            .iter()
            .map(|f| f.default_bounds(&base, &target))
            .unzip();
        Problem {
            base,
            free,
            lower,
            upper,
            target,
            dt,
        }
    }

    /// The parameters at `x` (values of the free parameters, in order).
    pub fn params(&self, x: &[f64]) -> ContinuumParams {
        let mut p = self.base;
        for (f, &v) in self.free.iter().zip(x) {
            f.set(&mut p, v);
        }
        p
    }

    /// The free parameters' values in `base`.
    pub fn start(&self) -> Vec<f64> {
        self.free.iter().map(|f| f.get(&self.base)).collect()
    }

    /// The model curves at `x`.
    ///
    /// # Errors
    /// Invalid parameters or a failed run.
    pub fn curves(&self, x: &[f64]) -> Result<[Vec<f64>; 4], String> {
        self.target.model_curves(&self.params(x), self.dt)
    }

    /// The residual vector at `x`, `None` if the model cannot be run there.
    pub fn residuals(&self, x: &[f64]) -> Option<Vec<f64>> {
        self.curves(x).ok().map(|c| self.target.residuals(&c))
    }

    /// The cost (squared residual norm) at `x`, infinite if the model cannot be run there.
    pub fn cost(&self, x: &[f64]) -> f64 {
        self.residuals(x)
            .map_or(f64::INFINITY, |r| r.iter().map(|v| v * v).sum())
    }
}

/// Budget of [`fit`].
#[derive(Clone, Copy, Debug)]
pub struct FitOptions {
    /// Starts after the first (Halton points of the box).
    pub restarts: usize,
    /// Evaluations per start.
    pub max_evaluations: usize,
    /// Stop starting new runs (and stop the current one) after this instant.
    pub deadline: Option<Instant>,
}

/// Result of [`fit`].
#[derive(Clone, Debug, PartialEq)]
pub struct FitOutcome {
    /// The start (projected onto the bounds).
    pub start: Vec<f64>,
    /// Cost at the start (infinite if the model cannot run there).
    pub start_cost: f64,
    /// Best parameters found.
    pub x: Vec<f64>,
    /// Cost there.
    pub cost: f64,
    /// Continuum runs used.
    pub evaluations: usize,
    /// Starts run (1 + restarts completed or begun).
    pub starts: usize,
    /// Which start gave the best result (0: the given start).
    pub best_start: usize,
    /// Why the best start's minimiser stopped.
    pub stop: Stop,
}

/// Minimise the problem's cost from `start`, then from `opts.restarts` Halton points; keep
/// the best. Never returns a cost above the start's.
pub fn fit(problem: &Problem, start: &[f64], opts: &FitOptions) -> FitOutcome {
    // The optimiser's variables: the parameters, or their logarithms (`log_scale`).
    let logs: Vec<bool> = problem.free.iter().map(|f| f.log_scale()).collect();
    let to_y = |x: &[f64]| -> Vec<f64> {
        x.iter()
            .zip(&logs)
            .map(|(&v, &l)| if l { v.ln() } else { v })
            .collect()
    };
    let to_x = |y: &[f64]| -> Vec<f64> {
        y.iter()
            .zip(&logs)
            .map(|(&v, &l)| if l { v.exp() } else { v })
            .collect()
    };
    let (lower, upper) = (to_y(&problem.lower), to_y(&problem.upper));
    let clamp = |x: &[f64]| -> Vec<f64> {
        x.iter()
            .zip(problem.lower.iter().zip(&problem.upper))
            .map(|(&v, (&lo, &hi))| v.clamp(lo, hi))
            .collect()
    };
    let lm = |x0: &[f64]| {
        // Map back exactly: a variable still at its starting value is the given start.
        let x0 = clamp(x0);
        let y0 = to_y(&x0);
        let back = |y: &[f64]| -> Vec<f64> {
            let x = clamp(&to_x(y));
            (0..y.len())
                .map(|j| if y[j] == y0[j] { x0[j] } else { x[j] })
                .collect()
        };
        let o = optim::least_squares(
            |y| problem.residuals(&back(y)),
            &y0,
            &lower,
            &upper,
            &optim::Options {
                max_evaluations: opts.max_evaluations,
                deadline: opts.deadline,
                ..optim::Options::default()
            },
        );
        (back(&o.x), o)
    };
    let (x, first) = lm(start);
    let mut out = FitOutcome {
        start: clamp(start),
        start_cost: first.start_cost,
        x,
        cost: first.cost,
        evaluations: first.evaluations,
        starts: 1,
        best_start: 0,
        stop: first.stop,
    };
    let n = problem.free.len();
    for i in 1..=opts.restarts {
        if opts.deadline.is_some_and(|d| Instant::now() >= d) {
            break;
        }
        let u = halton(i, n);
        let y0: Vec<f64> = (0..n)
            .map(|j| lower[j] + u[j] * (upper[j] - lower[j]))
            .collect();
        let (x, o) = lm(&clamp(&to_x(&y0)));
        out.evaluations += o.evaluations;
        out.starts += 1;
        if o.cost < out.cost {
            out.x = x;
            out.cost = o.cost;
            out.best_start = i;
            out.stop = o.stop;
        }
    }
    out
}
