//! Small numerical helpers shared by the DEM and continuum code: principal directions,
//! symmetric tensors, a deterministic random stream.

use glam::{DMat3, DVec3};

/// Angle in degrees, in `[0, 180)`, of the major principal axis of the symmetric 2×2 tensor
/// `[[a_xx, a_xz], [a_xz, a_zz]]` measured from the `x` axis towards `z`.
///
/// "Major" means the larger eigenvalue; with the compression-positive convention this is the
/// major principal (most compressive) direction. Returns `None` for an isotropic tensor, whose
/// direction is undefined.
pub fn major_principal_angle_deg(a_xx: f64, a_zz: f64, a_xz: f64) -> Option<f64> {
    let half_diff = 0.5 * (a_xx - a_zz);
    let radius = libm::hypot(half_diff, a_xz);
    let scale = libm::fabs(a_xx) + libm::fabs(a_zz) + libm::fabs(a_xz);
    if !(radius.is_finite()) || radius <= 1e-14 * scale || radius == 0.0 {
        return None;
    }
    let mut angle = 0.5 * libm::atan2(a_xz, half_diff).to_degrees_libm();
    if angle < 0.0 {
        angle += 180.0;
    }
    if angle >= 180.0 {
        angle -= 180.0;
    }
    Some(angle)
}

/// Degrees from radians without `std`.
pub trait ToDegrees {
    /// `self` (radians) in degrees.
    fn to_degrees_libm(self) -> f64;
}
impl ToDegrees for f64 {
    #[inline]
    fn to_degrees_libm(self) -> f64 {
        self * (180.0 / core::f64::consts::PI)
    }
}

/// Symmetric part of a 3×3 matrix.
#[inline]
pub fn symmetric_part(m: DMat3) -> DMat3 {
    (m + m.transpose()) * 0.5
}

/// Outer product `a ⊗ b` (the matrix with entries `a_i b_j`; column `j` is `a * b_j`).
#[inline]
pub fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Entry `(row, col)` of a glam matrix (glam stores columns).
#[inline]
pub fn entry(m: &DMat3, row: usize, col: usize) -> f64 {
    m.col(col)[row]
}

/// Reciprocal condition number estimate of a symmetric positive semi-definite 3×3 matrix
/// in the Frobenius norm, `1 / (‖A‖ ‖A⁻¹‖)`; zero when singular.
pub fn inverse_condition(a: &DMat3) -> f64 {
    let det = a.determinant();
    let norm = frobenius(a);
    if det == 0.0 || !det.is_finite() || norm == 0.0 {
        return 0.0;
    }
    let inv = a.inverse();
    let r = 1.0 / (norm * frobenius(&inv));
    if r.is_finite() { r } else { 0.0 }
}

/// Frobenius norm of a 3×3 matrix.
pub fn frobenius(a: &DMat3) -> f64 {
    let c = a.to_cols_array();
    libm::sqrt(c.iter().map(|x| x * x).sum())
}

/// Eigenvalues of a symmetric 3×3 matrix, in descending order (closed form, Smith 1961).
pub fn symmetric_eigenvalues(a: &DMat3) -> [f64; 3] {
    let a00 = entry(a, 0, 0);
    let a11 = entry(a, 1, 1);
    let a22 = entry(a, 2, 2);
    let a01 = 0.5 * (entry(a, 0, 1) + entry(a, 1, 0));
    let a02 = 0.5 * (entry(a, 0, 2) + entry(a, 2, 0));
    let a12 = 0.5 * (entry(a, 1, 2) + entry(a, 2, 1));
    let p1 = a01 * a01 + a02 * a02 + a12 * a12;
    if p1 == 0.0 {
        let mut e = [a00, a11, a22];
        e.sort_unstable_by(|x, y| y.partial_cmp(x).unwrap_or(core::cmp::Ordering::Equal));
        return e;
    }
    let q = (a00 + a11 + a22) / 3.0;
    let p2 = (a00 - q) * (a00 - q) + (a11 - q) * (a11 - q) + (a22 - q) * (a22 - q) + 2.0 * p1;
    let p = libm::sqrt(p2 / 6.0);
    let b = DMat3::from_cols_array(&[a00 - q, a01, a02, a01, a11 - q, a12, a02, a12, a22 - q])
        * (1.0 / p);
    let r = (b.determinant() * 0.5).clamp(-1.0, 1.0);
    let phi = libm::acos(r) / 3.0;
    let e1 = q + 2.0 * p * libm::cos(phi);
    let e3 = q + 2.0 * p * libm::cos(phi + 2.0 * core::f64::consts::PI / 3.0);
    let e2 = 3.0 * q - e1 - e3;
    [e1, e2, e3]
}

/// A small, fast, deterministic pseudo-random stream (xoshiro256**, seeded by SplitMix64).
/// The same seed gives the same sequence on every platform.
#[derive(Clone, Debug)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A stream seeded from `seed`.
    pub fn new(seed: u64) -> Self {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^ (x >> 31)
        };
        Rng {
            s: [next(), next(), next(), next()],
        }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform in `[0, 1)`, 53 bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in `[0, n)` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (((self.next_u64() >> 11) as u128 * n as u128) >> 53) as usize
    }

    /// A uniformly distributed random rotation (Shoemake 1992).
    pub fn rotation(&mut self) -> glam::DQuat {
        let u1 = self.uniform();
        let u2 = self.uniform() * core::f64::consts::TAU;
        let u3 = self.uniform() * core::f64::consts::TAU;
        let a = libm::sqrt(1.0 - u1);
        let b = libm::sqrt(u1);
        glam::DQuat::from_xyzw(
            a * libm::sin(u2),
            a * libm::cos(u2),
            b * libm::sin(u3),
            b * libm::cos(u3),
        )
        .normalize()
    }

    /// A uniformly distributed unit vector.
    pub fn unit_vector(&mut self) -> DVec3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.uniform() * core::f64::consts::TAU;
        let s = libm::sqrt((1.0 - z * z).max(0.0));
        DVec3::new(s * libm::cos(phi), s * libm::sin(phi), z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn principal_angle_of_known_tensors() {
        // Pure shear with positive xz: major axis at 45 degrees.
        assert!((major_principal_angle_deg(0.0, 0.0, 1.0).unwrap() - 45.0).abs() < 1e-12);
        // Negative xz: 135 degrees.
        assert!((major_principal_angle_deg(0.0, 0.0, -1.0).unwrap() - 135.0).abs() < 1e-12);
        // sigma_xx major: 0; sigma_zz major: 90.
        assert!(major_principal_angle_deg(2.0, 1.0, 0.0).unwrap().abs() < 1e-12);
        assert!((major_principal_angle_deg(1.0, 2.0, 0.0).unwrap() - 90.0).abs() < 1e-12);
        // A rotated tensor: diag(3, 1) rotated by 30 degrees.
        let t = 30f64.to_radians();
        let (c, s) = (t.cos(), t.sin());
        let (l1, l2) = (3.0, 1.0);
        let axx = l1 * c * c + l2 * s * s;
        let azz = l1 * s * s + l2 * c * c;
        let axz = (l1 - l2) * s * c;
        assert!((major_principal_angle_deg(axx, azz, axz).unwrap() - 30.0).abs() < 1e-12);
        assert!(major_principal_angle_deg(1.0, 1.0, 0.0).is_none());
    }

    #[test]
    fn eigenvalues_of_a_symmetric_matrix() {
        let a = DMat3::from_cols_array(&[4.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 1.0]);
        let e = symmetric_eigenvalues(&a);
        for l in e {
            let d = (a - DMat3::IDENTITY * l).determinant();
            assert!(d.abs() < 1e-10, "{l} {d}");
        }
        assert!(e[0] >= e[1] && e[1] >= e[2]);
    }

    #[test]
    fn rng_is_deterministic_and_uniform() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        let mut sum = 0.0;
        for _ in 0..10000 {
            let x = a.uniform();
            assert_eq!(x.to_bits(), b.uniform().to_bits());
            assert!((0.0..1.0).contains(&x));
            sum += x;
        }
        assert!((sum / 10000.0 - 0.5).abs() < 0.01);
        let q = a.rotation();
        assert!((q.length() - 1.0).abs() < 1e-12);
    }
}
