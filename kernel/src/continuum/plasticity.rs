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
