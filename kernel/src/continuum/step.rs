//! One implicit time step: velocities at the end of the step solved by a globalised Newton
//! iteration on the momentum residual, evaluated in the paper's order
//! (velocities → mid-step strain rate → stress → momentum residual → velocity correction),
//! see `docs/continuum.md` for the equations and the reasons behind each choice.

use super::grid::{Fields, Layout};
use super::params::ContinuumParams;
use super::plasticity::{
    dilatancy_increment, effective_modulus, elastic_increment, friction_coefficient, lame,
    mohr_coulomb_return, update_tangent,
};

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// Velocity corrections (linear solves) needed; 0 when the start of step already balances.
    pub iterations: u32,
    /// Final scaled momentum residual (`max |R| · h / σref`), ≤ the tolerance.
    pub residual: f64,
    /// Time weighting used for this step (1 for the two start-up steps after a jump in the
    /// boundary conditions, else `ContinuumParams::theta`).
    pub theta: f64,
}

/// Per-step constants.
pub(crate) struct Ctx<'p> {
    pub p: &'p ContinuumParams,
    pub l: Layout,
    pub b: usize,
    pub h: f64,
    pub dt: f64,
    pub theta: f64,
    /// Driven speed at the end of the step: bottom rows `+vb`, top rows `−vb`.
    pub vb: f64,
    pub flux: bool,
    pub load: f64,
    pub mu_d: f64,
    pub sigma_ref: f64,
}

/// Why an evaluation failed.
pub(crate) enum Failure {
    /// A value went NaN or infinite.
    NotFinite,
    /// A solid fraction left (0, 1).
    Fraction,
    /// No trial along the Newton correction could be evaluated.
    NoUsableStep,
}

#[inline]
fn lerp(old: f64, new: f64, theta: f64) -> f64 {
    old + theta * (new - old)
}

/// Compression-positive strain rate `[ε̇xx, ε̇zz, ε̇xz]` of cell `(i, j)` from the face
/// velocities `old + θ (new − old)`.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn strain_rate(
    l: &Layout,
    h: f64,
    ux_old: &[f64],
    ux_new: &[f64],
    uz_old: &[f64],
    uz_new: &[f64],
    theta: f64,
    i: usize,
    j: usize,
) -> [f64; 3] {
    let ux = |ii: usize, k: usize| {
        let f = l.f(ii, k);
        lerp(ux_old[f], ux_new[f], theta)
    };
    let uz = |ii: usize, k: usize| {
        let f = l.f(ii, k);
        lerp(uz_old[f], uz_new[f], theta)
    };
    let (il, ir) = (l.left(i), l.right(i));
    let dux_dz = (ux(i, j + 1) - ux(i, j)) / h;
    let duz_dz = (uz(i, j + 1) - uz(i, j)) / h;
    // x derivatives: centred differences of the row-centre averages in the neighbour columns.
    let uxc = |ii: usize| 0.5 * (ux(ii, j) + ux(ii, j + 1));
    let uzc = |ii: usize| 0.5 * (uz(ii, j) + uz(ii, j + 1));
    let dux_dx = (uxc(ir) - uxc(il)) * (0.5 / h);
    let duz_dx = (uzc(ir) - uzc(il)) * (0.5 / h);
    [-dux_dx, -duz_dz, -0.5 * (dux_dz + duz_dx)]
}

/// Viscous (damping) stress `2 μd dev(ε̇)` (plane strain, 3D deviator, no bulk viscosity).
#[inline]
pub(crate) fn viscous_stress(mu_d: f64, r: [f64; 3]) -> [f64; 3] {
    let third = (r[0] + r[1]) / 3.0;
    [
        2.0 * mu_d * (r[0] - third),
        2.0 * mu_d * (r[1] - third),
        2.0 * mu_d * r[2],
    ]
}

/// Set the first iterate: start-of-step velocities with the boundary values of the end of the
/// step, start-of-step solid fraction. A change `jump` of the driven speed is spread linearly
/// over the faces between the driven rows (the steady simple-shear profile): for long steps
/// that is close to the answer, while putting the whole jump into the first sample row would
/// strain it by `jump · dt / h` and can leave Newton without a usable first correction.
pub(crate) fn init_iterate(c: &Ctx, f: &mut Fields, jump: f64) {
    let (l, b, nz) = (c.l, c.b, c.l.nz);
    f.ux_new.copy_from_slice(f.ux);
    f.uz_new.copy_from_slice(f.uz);
    f.eta_new.copy_from_slice(f.eta);
    if jump != 0.0 {
        let span = (nz - 2 * b) as f64;
        for k in b + 1..nz - b {
            let add = jump * (1.0 - 2.0 * (k - b) as f64 / span);
            for i in 0..l.nx {
                f.ux_new[l.f(i, k)] += add;
            }
        }
    }
    for i in 0..l.nx {
        for k in 0..=b {
            f.ux_new[l.f(i, k)] = c.vb;
            f.ux_new[l.f(i, nz - k)] = -c.vb;
        }
        f.uz_new[l.f(i, 0)] = 0.0;
        if !c.flux {
            f.uz_new[l.f(i, nz)] = 0.0;
        }
    }
}

/// Volume-fraction flux `η u_z` through horizontal face `(i, k)` at the θ level, with the
/// donor cell's (upwind) mid-step fraction: the fraction jumps between the sheared sample and
/// the rigid boundary rows, and a centred face value would carry the wrong fraction across
/// that jump.
#[inline]
fn flux_z(c: &Ctx, f: &Fields, i: usize, k: usize) -> f64 {
    let (l, nz) = (c.l, c.l.nz);
    if k == 0 {
        return 0.0;
    }
    let fi = l.f(i, k);
    let u = lerp(f.uz[fi], f.uz_new[fi], c.theta);
    if k == nz {
        // Open top: the top cell's fraction leaves, and (zero gradient) enters.
        f.eta_mid[l.c(i, nz - 1)] * u
    } else if u >= 0.0 {
        f.eta_mid[l.c(i, k - 1)] * u
    } else {
        f.eta_mid[l.c(i, k)] * u
    }
}

/// Scaled momentum residual norms (`|R| · h / σref`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Norms {
    /// Largest over the faces: the convergence test.
    pub max: f64,
    /// Root of the sum of squares: the line-search merit.
    pub l2: f64,
}

/// Evaluate everything at the current iterate (`ux_new`, `uz_new`, `eta_new`): the mid-step
/// strain rates, the end-of-step solid fraction and stresses, and the momentum residuals.
/// Returns the scaled residual norms.
pub(crate) fn evaluate(c: &Ctx, f: &mut Fields) -> Result<Norms, Failure> {
    let (l, h, dt, th) = (c.l, c.h, c.dt, c.theta);
    let (nx, nz, b) = (l.nx, l.nz, c.b);
    let p = c.p;
    let rho = p.solid_density;

    // b. Mid-step strain rates.
    for j in 0..nz {
        for i in 0..nx {
            let r = strain_rate(&l, h, f.ux, f.ux_new, f.uz, f.uz_new, th, i, j);
            let ci = l.c(i, j);
            f.rxx[ci] = r[0];
            f.rzz[ci] = r[1];
            f.rxz[ci] = r[2];
        }
    }

    // c. Mass balance: end-of-step solid fraction, with donor-cell fluxes at the mid-step
    // fraction `(η + η_new) / 2` and the current velocities. Along each column this is a
    // linear tridiagonal system in `η_new`, solved exactly (a fixed-point iteration diverges
    // once `u dt / h` exceeds ~1, which long steps reach in the top rows). The `x` fluxes use
    // the previous iterate's fraction (lagged; zero for the x-uniform state).
    let ux_th = |f: &Fields, ii: usize, k: usize| {
        let fi = l.f(ii, k);
        lerp(f.ux[fi], f.ux_new[fi], th)
    };
    for k in 0..l.cells() {
        f.eta_mid[k] = 0.5 * (f.eta[k] + f.eta_new[k]);
    }
    // Flux through the vertical face on the left of cell (i, j).
    let flux_x = |f: &Fields, i: usize, j: usize| {
        let il = l.left(i);
        let u =
            0.25 * (ux_th(f, il, j) + ux_th(f, il, j + 1) + ux_th(f, i, j) + ux_th(f, i, j + 1));
        let donor = if u >= 0.0 { l.c(il, j) } else { l.c(i, j) };
        f.eta_mid[donor] * u
    };
    for j in 0..nz {
        for i in 0..nx {
            f.dxx[l.c(i, j)] = flux_x(f, l.right(i), j) - flux_x(f, i, j);
        }
    }
    let courant = 0.5 * dt / h;
    for i in 0..nx {
        let uz = |f: &Fields, k: usize| {
            let fi = l.f(i, k);
            lerp(f.uz[fi], f.uz_new[fi], th)
        };
        for j in 0..nz {
            let ci = l.c(i, j);
            let (mut lo, mut di, mut up) = (0.0, 1.0, 0.0);
            let mut rhs = f.eta[ci] - dt / h * f.dxx[ci];
            // Face above (j + 1): out of this cell if u > 0 (donor j), or at the top face
            // (donor j whatever the sign); else in from j + 1.
            let ut = uz(f, j + 1);
            if ut >= 0.0 || j + 1 == nz {
                di += courant * ut;
                rhs -= courant * ut * f.eta[ci];
            } else {
                let ca = l.c(i, j + 1);
                up += courant * ut;
                rhs -= courant * ut * f.eta[ca];
            }
            // Face below (j): from j − 1 if u > 0, else out through it (donor j); none at
            // the bottom.
            if j > 0 {
                let ub = uz(f, j);
                if ub >= 0.0 {
                    let cb = l.c(i, j - 1);
                    lo -= courant * ub;
                    rhs += courant * ub * f.eta[cb];
                } else {
                    di -= courant * ub;
                    rhs += courant * ub * f.eta[ci];
                }
            }
            f.lower[j] = lo;
            f.diag[j] = di;
            f.upper[j] = up;
            f.rhs[j] = rhs;
        }
        thomas(f.lower, f.diag, f.upper, f.rhs, nz);
        for j in 0..nz {
            let e = f.rhs[j];
            if !e.is_finite() {
                return Err(Failure::NotFinite);
            }
            if !(e > 0.0 && e < 1.0) {
                return Err(Failure::Fraction);
            }
            // Held in `mxx` (rewritten below) until every column has succeeded: `eta_new`
            // carries over to the next evaluation, and a partial update would make the columns
            // differ (through the x fluxes) after a failed trial.
            f.mxx[l.c(i, j)] = e;
        }
    }
    f.eta_new.copy_from_slice(f.mxx);
    for k in 0..l.cells() {
        f.eta_mid[k] = 0.5 * (f.eta[k] + f.eta_new[k]);
    }

    // d. Stresses at the end of the step; momentum stresses at the θ level.
    let nu = p.poisson_ratio;
    for ci in 0..l.cells() {
        let em = f.eta_mid[ci];
        let e_star = effective_modulus(p, em);
        let mut d = [f.rxx[ci] * dt, f.rzz[ci] * dt, f.rxz[ci] * dt];
        let dil = dilatancy_increment(p, em, d[2]);
        d[0] += dil[0];
        d[1] += dil[1];
        let ds = elastic_increment(e_star, nu, d);
        let trial = [f.sxx[ci] + ds[0], f.szz[ci] + ds[1], f.sxz[ci] + ds[2]];
        let mu = friction_coefficient(p, f.eta_new[ci]);
        let (s, _) = mohr_coulomb_return(trial, mu, p.cohesion);
        if !(s[0].is_finite() && s[1].is_finite() && s[2].is_finite()) {
            return Err(Failure::NotFinite);
        }
        f.sxx_new[ci] = s[0];
        f.szz_new[ci] = s[1];
        f.sxz_new[ci] = s[2];
        f.dxx[ci] = d[0];
        f.dzz[ci] = d[1];
        f.dxz[ci] = d[2];
        // Consistent tangent of this update for the velocity correction.
        let (lambda, g) = lame(e_star, nu);
        let sign = if d[2] > 0.0 {
            1.0
        } else if d[2] < 0.0 {
            -1.0
        } else {
            0.0
        };
        let t = update_tangent(
            p,
            trial,
            mu,
            lambda,
            g,
            (em - p.eta_c) * sign,
            Some((0.5 * em, libm::fabs(d[2]), ds)),
        );
        let th2dt = th * th * dt;
        f.a_zz_zz[ci] = th2dt * t[0][0] + th * 4.0 / 3.0 * c.mu_d;
        f.a_zz_xz[ci] = 0.5 * th2dt * t[0][1];
        f.a_xz_zz[ci] = th2dt * t[1][0];
        f.a_xz_xz[ci] = 0.5 * th2dt * t[1][1] + th * c.mu_d;
        let v = viscous_stress(c.mu_d, [f.rxx[ci], f.rzz[ci], f.rxz[ci]]);
        f.mxx[ci] = lerp(f.sxx[ci], s[0], th) + v[0];
        f.mzz[ci] = lerp(f.szz[ci], s[1], th) + v[1];
        f.mxz[ci] = lerp(f.sxz[ci], s[2], th) + v[2];
    }

    // e. Momentum residuals (force per unit volume of the face control volume).
    let uz_th = |f: &Fields, ii: usize, k: usize| {
        let fi = l.f(ii, k);
        lerp(f.uz[fi], f.uz_new[fi], th)
    };
    // Momentum flux (per ρ) of component `u` through the centre of cell (i, j): the mass flux
    // there is the mean of the two face fluxes, the velocity the mean of the two faces.
    let phi = |f: &Fields, u: &dyn Fn(&Fields, usize, usize) -> f64, i: usize, j: usize| {
        0.5 * (flux_z(c, f, i, j) + flux_z(c, f, i, j + 1)) * 0.5 * (u(f, i, j) + u(f, i, j + 1))
    };
    let mut worst = 0.0f64;
    let mut sum_sq = 0.0f64;
    for k in 0..=nz {
        for i in 0..nx {
            let (il, ir) = (l.left(i), l.right(i));
            let fi = l.f(i, k);
            f.res_x[fi] = 0.0;
            f.res_z[fi] = 0.0;
            let top = k == nz;
            if k == 0 || (top && !c.flux) {
                continue;
            }
            // Face control volume: cells k−1 (below) and k (above); the top face has only the
            // upper half of cell nz−1.
            let below = l.c(i, k - 1);
            let (m_new, m_old, cv) = if top {
                (rho * f.eta_new[below], rho * f.eta[below], 0.5 * h)
            } else {
                let above = l.c(i, k);
                (
                    rho * 0.5 * (f.eta_new[below] + f.eta_new[above]),
                    rho * 0.5 * (f.eta[below] + f.eta[above]),
                    h,
                )
            };
            // Face value of a cell field in column ii (mean of the two cells, or the top cell).
            let face = |a: &[f64], ii: usize| {
                if top {
                    a[l.c(ii, nz - 1)]
                } else {
                    0.5 * (a[l.c(ii, k - 1)] + a[l.c(ii, k)])
                }
            };
            let eta_f = |f: &Fields, ii: usize| face(f.eta_mid, ii);

            // z component.
            let uz_now = uz_th(f, i, k);
            let inertia = (m_new * f.uz_new[fi] - m_old * f.uz[fi]) / dt;
            let div_z = if top {
                (c.load - f.mzz[below]) / cv
            } else {
                (f.mzz[l.c(i, k)] - f.mzz[below]) / cv
            };
            let div_x = (face(f.mxz, ir) - face(f.mxz, il)) * (0.5 / h);
            let out_z = if top {
                flux_z(c, f, i, nz) * uz_now
            } else {
                phi(f, &uz_th, i, k)
            };
            let adv_z = rho * (out_z - phi(f, &uz_th, i, k - 1)) / cv;
            let adv_x = rho
                * (eta_f(f, ir) * ux_th(f, ir, k) * uz_th(f, ir, k)
                    - eta_f(f, il) * ux_th(f, il, k) * uz_th(f, il, k))
                * (0.5 / h);
            let rz = inertia + adv_z + adv_x + div_z + div_x;
            f.res_z[fi] = rz;
            worst = worst.max(libm::fabs(rz));
            sum_sq += rz * rz;

            // x component, on the faces that are not driven.
            if k > b && k < nz - b {
                let inertia = (m_new * f.ux_new[fi] - m_old * f.ux[fi]) / dt;
                let div_z = (f.mxz[l.c(i, k)] - f.mxz[below]) / cv;
                let div_x = (face(f.mxx, ir) - face(f.mxx, il)) * (0.5 / h);
                let adv_z = rho * (phi(f, &ux_th, i, k) - phi(f, &ux_th, i, k - 1)) / cv;
                let adv_x = rho
                    * (eta_f(f, ir) * ux_th(f, ir, k) * ux_th(f, ir, k)
                        - eta_f(f, il) * ux_th(f, il, k) * ux_th(f, il, k))
                    * (0.5 / h);
                let rx = inertia + adv_z + adv_x + div_z + div_x;
                f.res_x[fi] = rx;
                worst = worst.max(libm::fabs(rx));
                sum_sq += rx * rx;
            }
        }
    }
    let scale = h / c.sigma_ref;
    let norms = Norms {
        max: worst * scale,
        l2: libm::sqrt(sum_sq) * scale,
    };
    if norms.max.is_finite() && norms.l2.is_finite() {
        Ok(norms)
    } else {
        Err(Failure::NotFinite)
    }
}

/// Solve `A x = rhs` for a tridiagonal `A` (sub-diagonal `lower[1..n]`, diagonal `diag`,
/// super-diagonal `upper[..n−1]`) in place: `rhs` becomes `x`, `diag` is overwritten.
/// Used for the mass balance, whose matrix is diagonally dominant unless a cell would be
/// compressed by more than 200 % in one step, so no pivoting is needed.
fn thomas(lower: &[f64], diag: &mut [f64], upper: &[f64], rhs: &mut [f64], n: usize) {
    for k in 1..n {
        let w = lower[k] / diag[k - 1];
        diag[k] -= w * upper[k - 1];
        rhs[k] -= w * rhs[k - 1];
    }
    rhs[n - 1] /= diag[n - 1];
    for k in (0..n - 1).rev() {
        rhs[k] = (rhs[k] - upper[k] * rhs[k + 1]) / diag[k];
    }
}

type Block = [f64; 4]; // row-major 2×2

#[inline]
fn mul(a: &Block, b: &Block) -> Block {
    [
        a[0] * b[0] + a[1] * b[2],
        a[0] * b[1] + a[1] * b[3],
        a[2] * b[0] + a[3] * b[2],
        a[2] * b[1] + a[3] * b[3],
    ]
}

#[inline]
fn mul_vec(a: &Block, v: [f64; 2]) -> [f64; 2] {
    [a[0] * v[0] + a[1] * v[1], a[2] * v[0] + a[3] * v[1]]
}

#[inline]
fn inverse(a: &Block) -> Block {
    let det = a[0] * a[3] - a[1] * a[2];
    let k = 1.0 / det;
    [a[3] * k, -a[1] * k, -a[2] * k, a[0] * k]
}

#[inline]
fn get(s: &[f64], k: usize) -> Block {
    [s[4 * k], s[4 * k + 1], s[4 * k + 2], s[4 * k + 3]]
}

#[inline]
fn put(s: &mut [f64], k: usize, b: Block) {
    s[4 * k..4 * k + 4].copy_from_slice(&b);
}

/// Solve the block-tridiagonal system (2×2 blocks `lower[k]`, `diag[k]`, `upper[k]`, blocks
/// `k = 0..n`) in place by block elimination: `rhs` becomes the solution, `diag` is
/// overwritten. The blocks are dominated by the mass term, so no pivoting is needed.
fn block_thomas(lower: &[f64], diag: &mut [f64], upper: &[f64], rhs: &mut [f64], n: usize) {
    for k in 1..n {
        let w = mul(&get(lower, k), &inverse(&get(diag, k - 1)));
        let wu = mul(&w, &get(upper, k - 1));
        let d = get(diag, k);
        put(
            diag,
            k,
            [d[0] - wu[0], d[1] - wu[1], d[2] - wu[2], d[3] - wu[3]],
        );
        let wr = mul_vec(&w, [rhs[2 * (k - 1)], rhs[2 * k - 1]]);
        rhs[2 * k] -= wr[0];
        rhs[2 * k + 1] -= wr[1];
    }
    let mut next = [0.0f64; 2];
    for k in (0..n).rev() {
        let mut r = [rhs[2 * k], rhs[2 * k + 1]];
        if k + 1 < n {
            let u = mul_vec(&get(upper, k), next);
            r = [r[0] - u[0], r[1] - u[1]];
        }
        next = mul_vec(&inverse(&get(diag, k)), r);
        rhs[2 * k] = next[0];
        rhs[2 * k + 1] = next[1];
    }
}

/// Velocity correction, a Newton step for each column: the unknowns are `(u_z, u_x)` on the
/// faces `1..=K` (`K = rows` with the open top, else `rows − 1`); the Jacobian of the momentum
/// residual holds the inertia and, through each cell's 2×2 tangent `A` (inertia-free part of
/// `∂(S_zz, S_xz) / ∂(Δu_z, Δu_x) · (−h)`, viscosity and the consistent tangent of the
/// elastic–plastic update including eq. 6), the coupling of the faces above and below — a
/// block-tridiagonal system. Driven `u_x` are fixed (identity rows). Advection, the
/// dependence of the mass and of `E*` on `η`, and the `x` coupling are left to the iteration.
///
/// With `elastic`, the tangent is the elastic one of `E*(η_mid)` instead (no plastic, eq. 6
/// or cross terms): the paper's "relaxation of stress", a slower but more forgiving
/// direction used when the Newton direction does not reduce the residual.
pub(crate) fn correct(c: &Ctx, f: &mut Fields, elastic: bool) {
    let (l, h, dt) = (c.l, c.h, c.dt);
    let (nz, b) = (l.nz, c.b);
    let rho = c.p.solid_density;
    let Fields {
        eta_new,
        a_zz_zz,
        a_zz_xz,
        a_xz_zz,
        a_xz_xz,
        eta_mid,
        res_x,
        res_z,
        ux_new,
        uz_new,
        lower,
        diag,
        upper,
        rhs,
        ..
    } = f;
    let (th, nu) = (c.theta, c.p.poisson_ratio);
    let kmax = if c.flux { nz } else { nz - 1 };
    let x_free = |k: usize| k > b && k < nz - b;
    for i in 0..l.nx {
        let a = |j: usize| -> Block {
            let ci = l.c(i, j);
            if elastic {
                let (lambda, g) = lame(effective_modulus(c.p, eta_mid[ci]), nu);
                [
                    th * (th * dt * (lambda + 2.0 * g) + 4.0 / 3.0 * c.mu_d),
                    0.0,
                    0.0,
                    th * (th * dt * g + c.mu_d),
                ]
            } else {
                [a_zz_zz[ci], a_zz_xz[ci], a_xz_zz[ci], a_xz_xz[ci]]
            }
        };
        for (idx, k) in (1..=kmax).enumerate() {
            let below = a(k - 1);
            let top = k == nz;
            let (m, cv, above) = if top {
                (rho * eta_new[l.c(i, nz - 1)], 0.5 * h, [0.0; 4])
            } else {
                let m = rho * 0.5 * (eta_new[l.c(i, k - 1)] + eta_new[l.c(i, k)]);
                (m, h, a(k))
            };
            let s = 1.0 / (h * cv);
            let mut lo = [-below[0] * s, -below[1] * s, -below[2] * s, -below[3] * s];
            let mut di = [
                m / dt + (below[0] + above[0]) * s,
                (below[1] + above[1]) * s,
                (below[2] + above[2]) * s,
                m / dt + (below[3] + above[3]) * s,
            ];
            let mut up = [-above[0] * s, -above[1] * s, -above[2] * s, -above[3] * s];
            let fi = l.f(i, k);
            let mut r = [-res_z[fi], -res_x[fi]];
            // Fixed u_x: identity row, and no coupling into the fixed unknowns.
            if !x_free(k) {
                lo[2] = 0.0;
                lo[3] = 0.0;
                up[2] = 0.0;
                up[3] = 0.0;
                di = [di[0], 0.0, 0.0, 1.0];
                r[1] = 0.0;
            }
            if !x_free(k - 1) {
                lo[1] = 0.0;
                lo[3] = 0.0;
            }
            if !x_free(k + 1) {
                up[1] = 0.0;
                up[3] = 0.0;
            }
            put(lower, idx, lo);
            put(diag, idx, di);
            put(upper, idx, up);
            rhs[2 * idx] = r[0];
            rhs[2 * idx + 1] = r[1];
        }
        block_thomas(lower, diag, upper, rhs, kmax);
        for (idx, k) in (1..=kmax).enumerate() {
            let fi = l.f(i, k);
            uz_new[fi] += rhs[2 * idx];
            if x_free(k) {
                ux_new[fi] += rhs[2 * idx + 1];
            }
        }
    }
}

/// Largest number of halvings of a Newton correction in the line search.
pub(crate) const MAX_BACKTRACKS: u32 = 12;

/// One globalised iteration from the current iterate, whose residual norms are `residual`:
/// the Newton correction, halved until the root-sum-square residual decreases (at most
/// [`MAX_BACKTRACKS`] halvings); if it never does, the same with the elastic-tangent
/// correction; if that fails too, the smallest step is kept (so the state stays near an
/// evaluated one) and the iteration limit decides. A trial state that cannot be evaluated
/// (non-finite, `η` out of (0, 1)) counts as an infinite residual. Returns the new norms.
pub(crate) fn newton_iteration(c: &Ctx, f: &mut Fields, residual: Norms) -> Result<Norms, Failure> {
    f.ux_prev.copy_from_slice(f.ux_new);
    f.uz_prev.copy_from_slice(f.uz_new);
    let mut smallest = None;
    for elastic in [false, true] {
        f.ux_new.copy_from_slice(f.ux_prev);
        f.uz_new.copy_from_slice(f.uz_prev);
        if elastic {
            // The tangent arrays belong to the previous iterate; re-evaluate it.
            evaluate(c, f)?;
        }
        correct(c, f, elastic);
        for k in 0..f.ux_new.len() {
            f.ux_step[k] = f.ux_new[k] - f.ux_prev[k];
            f.uz_step[k] = f.uz_new[k] - f.uz_prev[k];
        }
        let mut alpha = 1.0;
        for _ in 0..=MAX_BACKTRACKS {
            if let Ok(r) = evaluate(c, f) {
                if r.l2 < residual.l2 {
                    return Ok(r);
                }
                if !elastic {
                    smallest = Some(alpha);
                }
            }
            alpha *= 0.5;
            set_step(f, alpha);
        }
    }
    // Neither direction reduced the residual: the smallest evaluable Newton step.
    let alpha = smallest.ok_or(Failure::NoUsableStep)?;
    f.ux_new.copy_from_slice(f.ux_prev);
    f.uz_new.copy_from_slice(f.uz_prev);
    evaluate(c, f)?;
    correct(c, f, false);
    for k in 0..f.ux_new.len() {
        f.ux_step[k] = f.ux_new[k] - f.ux_prev[k];
        f.uz_step[k] = f.uz_new[k] - f.uz_prev[k];
    }
    set_step(f, alpha);
    evaluate(c, f)
}

/// Iterate = previous + `alpha` × correction.
fn set_step(f: &mut Fields, alpha: f64) {
    for k in 0..f.ux_new.len() {
        f.ux_new[k] = f.ux_prev[k] + alpha * f.ux_step[k];
        f.uz_new[k] = f.uz_prev[k] + alpha * f.uz_step[k];
    }
}

/// Make the converged iterate the new state.
pub(crate) fn commit(f: &mut Fields) {
    f.eta.copy_from_slice(f.eta_new);
    f.sxx.copy_from_slice(f.sxx_new);
    f.szz.copy_from_slice(f.szz_new);
    f.sxz.copy_from_slice(f.sxz_new);
    for k in 0..f.exx.len() {
        f.exx[k] += f.dxx[k];
        f.ezz[k] += f.dzz[k];
        f.exz[k] += f.dxz[k];
    }
    f.ux.copy_from_slice(f.ux_new);
    f.uz.copy_from_slice(f.uz_new);
}
