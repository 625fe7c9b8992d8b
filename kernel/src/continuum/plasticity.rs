//! Constitutive law of the continuum model: non-linear plane-strain elasticity (eqs. 7–8),
//! the extra strain increment of eq. 6, and the Mohr–Coulomb limit (eq. 9).
//!
//! Stresses and strains are compression positive and given as `[xx, zz, xz]` with the tensor
//! (not engineering) shear component.

use super::params::ContinuumParams;

/// `E* = E (η / ηc)^n_str` (eqs. 7–8), Pa.
#[inline]
pub fn effective_modulus(p: &ContinuumParams, eta: f64) -> f64 {
    p.youngs_modulus * libm::pow(eta / p.eta_c, p.n_str)
}

/// Internal friction coefficient `μ(η) = clamp(μ0 + μ1 (η − ηc), μmin, μmax)`; with the paper's
/// `μ1 = 0` this is the constant `μ0` (still clamped).
#[inline]
pub fn friction_coefficient(p: &ContinuumParams, eta: f64) -> f64 {
    (p.friction + p.friction_slope * (eta - p.eta_c)).clamp(p.friction_min, p.friction_max)
}

/// Largest admissible Mohr-circle radius in the `x–z` plane, eq. 9:
/// `r_max = sin φ (σm + c / tan φ) = sin φ σm + c cos φ`, with `tan φ = μ`.
/// Negative when the mean stress is beyond the apex (tension).
#[inline]
pub fn mohr_coulomb_limit(mean_stress: f64, mu: f64, cohesion: f64) -> f64 {
    let sec = libm::sqrt(1.0 + mu * mu);
    (mu * mean_stress + cohesion) / sec
}

/// Radius of the Mohr circle of `[σxx, σzz, σxz]` in the `x–z` plane.
#[inline]
pub fn mohr_radius(s: [f64; 3]) -> f64 {
    libm::hypot(0.5 * (s[0] - s[1]), s[2])
}

/// Lamé constants `(λ, G)` for modulus `e` and Poisson's ratio `nu`.
#[inline]
pub fn lame(e: f64, nu: f64) -> (f64, f64) {
    let g = e / (2.0 * (1.0 + nu));
    let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    (lambda, g)
}

/// Plane-strain (`ε_yy = 0`) isotropic elastic stress increment of the strain increment
/// `d = [Δεxx, Δεzz, Δεxz]`.
#[inline]
pub fn elastic_increment(e: f64, nu: f64, d: [f64; 3]) -> [f64; 3] {
    let (lambda, g) = lame(e, nu);
    let vol = d[0] + d[1];
    [
        lambda * vol + 2.0 * g * d[0],
        lambda * vol + 2.0 * g * d[1],
        2.0 * g * d[2],
    ]
}

/// Plane-strain strains of a stress, the inverse of [`elastic_increment`] (used for the initial
/// strain estimate from the initial stresses).
#[inline]
pub fn elastic_strain(e: f64, nu: f64, s: [f64; 3]) -> [f64; 3] {
    let k = (1.0 + nu) / e;
    [
        k * ((1.0 - nu) * s[0] - nu * s[1]),
        k * ((1.0 - nu) * s[1] - nu * s[0]),
        k * s[2],
    ]
}

/// The extra strain increment of eq. 6, `[Δε'xx, Δε'zz]`, from the shear strain increment
/// `Δεzx`: `Δε'xx = (η − ηc) χx |Δεzx|`, `Δε'zz = (η − ηc) χz |Δεzx|`.
///
/// The paper writes `Δεzx` without the absolute value; in its sense of shear `Δεzx > 0`, and
/// the absolute value makes the mirror image (negative shear rate) dilate or compact the same
/// way, as a granular material does.
#[inline]
pub fn dilatancy_increment(p: &ContinuumParams, eta: f64, d_exz: f64) -> [f64; 2] {
    let s = (eta - p.eta_c) * libm::fabs(d_exz);
    [s * p.chi_x, s * p.chi_z]
}

/// Return a stress to the Mohr–Coulomb limit (eq. 9) keeping the mean normal stress
/// `σm = (σxx + σzz) / 2`: if the Mohr circle's radius exceeds `r_max`, the deviatoric part
/// `((σxx − σzz)/2, σxz)` is scaled down to radius `r_max`. A mean stress beyond the apex
/// (`r_max < 0`, tension for `c = 0`) is moved to the apex `σm = −c/μ` with no deviator.
///
/// Returns the admissible stress and whether it was changed.
#[inline]
pub fn mohr_coulomb_return(s: [f64; 3], mu: f64, cohesion: f64) -> ([f64; 3], bool) {
    let mean = 0.5 * (s[0] + s[1]);
    let limit = mohr_coulomb_limit(mean, mu, cohesion);
    if limit <= 0.0 {
        // At or beyond the apex: isotropic stress at the apex (μ > 0 here, since μ = 0 gives
        // limit = c ≥ 0 and reaches this branch only when c = 0, where the apex is any σm
        // with no deviator).
        let apex = if mu > 0.0 { -cohesion / mu } else { mean };
        let m = if limit < 0.0 { apex } else { mean };
        let changed = !(s[0] == m && s[1] == m && s[2] == 0.0);
        return ([m, m, 0.0], changed);
    }
    let half_diff = 0.5 * (s[0] - s[1]);
    let radius = libm::hypot(half_diff, s[2]);
    if radius <= limit {
        return (s, false);
    }
    let scale = limit / radius;
    let hd = half_diff * scale;
    ([mean + hd, mean - hd, s[2] * scale], true)
}

/// Directional derivative of [`mohr_coulomb_return`] at the trial stress `trial` in the
/// direction `d` (a change of the trial stress): the change of the returned stress.
///
/// Inside the limit this is `d`. On the limit, with `m = (σxx + σzz)/2`, `hd = (σxx − σzz)/2`,
/// `τ = σxz` of the trial, `r = hypot(hd, τ)` and `s = r_max(m) / r` the returned stress is
/// `(m + s hd, m − s hd, s τ)`, whose derivative follows from `∂s/∂m = sin φ / r`,
/// `∂s/∂hd = −s hd / r²`, `∂s/∂τ = −s τ / r²`. Beyond the apex the return is constant: 0.
#[inline]
pub fn return_derivative(trial: [f64; 3], mu: f64, cohesion: f64, d: [f64; 3]) -> [f64; 3] {
    let mean = 0.5 * (trial[0] + trial[1]);
    let limit = mohr_coulomb_limit(mean, mu, cohesion);
    if limit <= 0.0 {
        return [0.0; 3];
    }
    let hd = 0.5 * (trial[0] - trial[1]);
    let tau = trial[2];
    let r = libm::hypot(hd, tau);
    if r <= limit {
        return d;
    }
    let s = limit / r;
    let sin_phi = mu / libm::sqrt(1.0 + mu * mu);
    let (dm, dhd, dtau) = (0.5 * (d[0] + d[1]), 0.5 * (d[0] - d[1]), d[2]);
    let ds = sin_phi / r * dm - s * (hd * dhd + tau * dtau) / (r * r);
    let dev = s * dhd + hd * ds;
    [dm + dev, dm - dev, s * dtau + tau * ds]
}

/// Consistent tangent of the whole stress update of one cell for the two strain components
/// the column solver treats implicitly: `[[∂σzz/∂Δεzz, ∂σzz/∂Δεxz], [∂σxz/∂Δεzz, ∂σxz/∂Δεxz]]`
/// for the trial `trial` reached with Lamé constants `(lambda, g)`, including the eq. 6
/// increment (through `psi = (η − ηc) sign(Δεxz)`) and the Mohr–Coulomb return.
///
/// `eta_path = (½ η, |Δεxz|, Δσ_e)` adds the dependence on `η` of the mid-step: a
/// compression `Δεzz` raises the mid-step fraction by `≈ ½ η Δεzz` (mass balance), which
/// raises `E*` (by `n_str / η` per unit `η`, scaling the elastic increment `Δσ_e`) and the eq. 6
/// factor `(η − ηc)` (by `χ |Δεxz|`). `None` leaves it out.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn update_tangent(
    p: &ContinuumParams,
    trial: [f64; 3],
    mu: f64,
    lambda: f64,
    g: f64,
    psi: f64,
    eta_path: Option<(f64, f64, [f64; 3])>,
) -> [[f64; 2]; 2] {
    let c = p.cohesion;
    let m = lambda + 2.0 * g;
    let mut dir_zz = [lambda, m, 0.0];
    if let Some((half_eta, abs_dxz, ds_e)) = eta_path {
        let (dx, dz) = (p.chi_x * abs_dxz, p.chi_z * abs_dxz);
        let k = half_eta;
        let e_path = 0.5 * p.n_str; // (n / η) · (½ η)
        dir_zz[0] += k * (m * dx + lambda * dz) + e_path * ds_e[0];
        dir_zz[1] += k * (lambda * dx + m * dz) + e_path * ds_e[1];
        dir_zz[2] += e_path * ds_e[2];
    }
    let by_zz = return_derivative(trial, mu, c, dir_zz);
    let (ax, az) = (psi * p.chi_x, psi * p.chi_z);
    let by_xz = return_derivative(
        trial,
        mu,
        c,
        [m * ax + lambda * az, lambda * ax + m * az, 2.0 * g],
    );
    [[by_zz[1], by_xz[1]], [by_zz[2], by_xz[2]]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn return_keeps_mean_and_lands_on_the_limit() {
        let mu = 0.4;
        let s = [7.0e3, 5.0e3, 4.0e3];
        let (r, changed) = mohr_coulomb_return(s, mu, 0.0);
        assert!(changed);
        assert!((r[0] + r[1] - s[0] - s[1]).abs() < 1e-9);
        let lim = mohr_coulomb_limit(0.5 * (r[0] + r[1]), mu, 0.0);
        assert!((mohr_radius(r) - lim).abs() < 1e-9);
        // Principal direction kept: the deviator is only scaled.
        assert!(((r[0] - r[1]) / r[2] - (s[0] - s[1]) / s[2]).abs() < 1e-12);
        // sin φ for μ = 0.4.
        let phi = libm::atan(mu);
        assert!((mohr_coulomb_limit(1.0, mu, 0.0) - libm::sin(phi)).abs() < 1e-15);
        assert!((mohr_coulomb_limit(0.0, mu, 10.0) - 10.0 * libm::cos(phi)).abs() < 1e-12);
        // Inside: unchanged.
        let (r, changed) = mohr_coulomb_return([6.0, 5.0, 0.5], mu, 0.0);
        assert!(!changed);
        assert_eq!(r, [6.0, 5.0, 0.5]);
        // Tension with c = 0: the apex, zero stress.
        let (r, changed) = mohr_coulomb_return([-1.0, -2.0, 0.3], mu, 0.0);
        assert!(changed);
        assert_eq!(r, [0.0, 0.0, 0.0]);
    }

    #[test]
    fn return_derivative_matches_finite_differences() {
        let mu = 0.4;
        let dirs = [
            [1.0, 0.3, -0.2],
            [0.0, 0.0, 1.0],
            [-0.5, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        for trial in [
            [7.0e3, 5.0e3, 2.5e3],
            [5.5e3, 5.0e3, 2.2e3],
            [4.0e3, 6.0e3, 1.9e3],
        ] {
            assert!(
                mohr_coulomb_return(trial, mu, 0.0).1,
                "{trial:?} must be plastic"
            );
            for d in dirs {
                let e = 1e-3;
                let at = |k: f64| {
                    mohr_coulomb_return(
                        [
                            trial[0] + k * d[0],
                            trial[1] + k * d[1],
                            trial[2] + k * d[2],
                        ],
                        mu,
                        0.0,
                    )
                    .0
                };
                let (up, dn) = (at(e), at(-e));
                let an = return_derivative(trial, mu, 0.0, d);
                for k in 0..3 {
                    let fd = (up[k] - dn[k]) / (2.0 * e);
                    assert!(
                        (fd - an[k]).abs() < 1e-6,
                        "{trial:?} {d:?} [{k}]: {} vs {fd}",
                        an[k]
                    );
                }
            }
        }
        // Inside the limit: identity. Beyond the apex: zero.
        assert_eq!(
            return_derivative([6.0, 5.0, 0.1], mu, 0.0, [1.0, 2.0, 3.0]),
            [1.0, 2.0, 3.0]
        );
        assert_eq!(
            return_derivative([-6.0, -5.0, 0.1], mu, 0.0, [1.0, 2.0, 3.0]),
            [0.0; 3]
        );
    }

    #[test]
    fn update_tangent_matches_finite_differences_of_the_update() {
        let p = ContinuumParams::paper_dense();
        let (lambda, g) = lame(effective_modulus(&p, 0.49), p.poisson_ratio);
        let s0 = [6.9e3, 5.0e3, 2.0e3];
        let update = |dzz: f64, dxz: f64| {
            let dil = dilatancy_increment(&p, 0.49, dxz);
            let ds = elastic_increment(
                effective_modulus(&p, 0.49),
                p.poisson_ratio,
                [dil[0], dzz + dil[1], dxz],
            );
            let trial = [s0[0] + ds[0], s0[1] + ds[1], s0[2] + ds[2]];
            (trial, mohr_coulomb_return(trial, 0.4, 0.0).0)
        };
        let (dzz, dxz) = (-1e-4, 5e-3);
        let (trial, s) = update(dzz, dxz);
        assert!(mohr_coulomb_return(trial, 0.4, 0.0).1);
        let t = update_tangent(&p, trial, 0.4, lambda, g, (0.49 - p.eta_c) * 1.0, None);
        let e = 1e-8;
        let (a, b) = (update(dzz + e, dxz).1, update(dzz - e, dxz).1);
        let (c, d) = (update(dzz, dxz + e).1, update(dzz, dxz - e).1);
        let fd = [
            [(a[1] - b[1]) / (2.0 * e), (c[1] - d[1]) / (2.0 * e)],
            [(a[2] - b[2]) / (2.0 * e), (c[2] - d[2]) / (2.0 * e)],
        ];
        for i in 0..2 {
            for j in 0..2 {
                assert!(
                    (fd[i][j] - t[i][j]).abs() < 1e-4 * g,
                    "[{i}][{j}] {} vs {}",
                    t[i][j],
                    fd[i][j]
                );
            }
        }
        assert!(s[2] > 0.0);
    }

    #[test]
    fn elastic_strain_inverts_the_increment() {
        let (e, nu) = (5.0e4, 0.3);
        let d = [1e-3, -2e-3, 5e-4];
        let s = elastic_increment(e, nu, d);
        let back = elastic_strain(e, nu, s);
        for k in 0..3 {
            assert!((back[k] - d[k]).abs() < 1e-15);
        }
        // 1D compression: σxx / σzz = ν / (1 − ν); σzz / εzz = constrained modulus.
        let s = elastic_increment(e, nu, [0.0, 1e-3, 0.0]);
        assert!((s[0] / s[1] - nu / (1.0 - nu)).abs() < 1e-14);
        let m = e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
        assert!((s[1] / 1e-3 - m).abs() < 1e-9);
    }

    #[test]
    fn friction_law_and_dilatancy() {
        let mut p = ContinuumParams::paper_dense();
        assert_eq!(friction_coefficient(&p, 0.3), 0.4);
        p.friction_slope = 5.0;
        p.friction_min = 0.2;
        p.friction_max = 0.6;
        assert!((friction_coefficient(&p, 0.48) - 0.45).abs() < 1e-12);
        assert_eq!(friction_coefficient(&p, 0.60), 0.6);
        assert_eq!(friction_coefficient(&p, 0.30), 0.2);
        let p = ContinuumParams::paper_dense();
        let d = dilatancy_increment(&p, 0.494, -1e-3);
        assert_eq!(d[0], 0.0);
        assert!((d[1] - 0.024 * 9.0 * 1e-3).abs() < 1e-15);
        assert!((effective_modulus(&p, 0.47) - 5.0e4).abs() < 1e-9);
    }
}
