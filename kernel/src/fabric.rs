//! Fabric of the contact network: the second-order tensors of contact normals (Satake's
//! `φ = ⟨n ⊗ n⟩`) and of normal-force-weighted normals, and the distribution of contact
//! orientations in the `x–z` plane (the rose diagram of the paper's Fig. 3).
//!
//! A contact normal `n` is a unit vector; its sign does not matter (`n ⊗ n = (−n) ⊗ (−n)`),
//! so orientations in the `x–z` plane are folded onto `[0°, 180°)`, measured from `+x`
//! towards `+z` like the principal directions of [`crate::measure`]. Nothing here allocates.

use crate::math::outer;
use glam::{DMat3, DVec3};

/// Bins of the `x–z` orientation distribution, each `180° / ROSE_BINS` wide.
pub const ROSE_BINS: usize = 18;

/// Width of one bin of [`Fabric::rose_xz`], degrees.
pub const ROSE_BIN_DEG: f64 = 180.0 / ROSE_BINS as f64;

/// The fabric of a set of contacts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fabric {
    /// Contacts counted.
    pub contacts: usize,
    /// `(1/N) Σ n ⊗ n` over the contacts (trace 1; `I/3` when isotropic), dimensionless;
    /// zero without contacts.
    pub normals: DMat3,
    /// `Σ f_n n ⊗ n / Σ f_n`, each contact point weighted by its compressive normal force
    /// `f_n = max(f · n, 0)` (trace 1), dimensionless; zero when no point carries force.
    pub force_weighted: DMat3,
    /// Share of the contacts whose `x–z` orientation `atan2(n_z, n_x)` (folded onto
    /// `[0°, 180°)`) lies in bin `k`, `[k, k + 1) ×` [`ROSE_BIN_DEG`]; each contact weighs
    /// `n_x² + n_z²` (its normal's squared length in the plane), so that a normal along `y`
    /// does not count. The shares sum to 1 (all zero when no contact has a normal in the
    /// plane).
    pub rose_xz: [f64; ROSE_BINS],
}

impl Fabric {
    /// No contacts.
    pub const EMPTY: Fabric = Fabric {
        contacts: 0,
        normals: DMat3::ZERO,
        force_weighted: DMat3::ZERO,
        rose_xz: [0.0; ROSE_BINS],
    };
}

/// Bin of [`Fabric::rose_xz`] that the orientation of `normal` in the `x–z` plane falls in,
/// or `None` for a normal along `y` (no orientation in the plane).
pub fn rose_bin(normal: DVec3) -> Option<usize> {
    if normal.x == 0.0 && normal.z == 0.0 {
        return None;
    }
    let mut deg = libm::atan2(normal.z, normal.x).to_degrees();
    if deg < 0.0 {
        deg += 180.0;
    }
    if deg >= 180.0 {
        deg -= 180.0;
    }
    Some(((deg / ROSE_BIN_DEG) as usize).min(ROSE_BINS - 1))
}

/// Running sums of a [`Fabric`].
#[derive(Clone, Copy, Debug)]
pub struct FabricSum {
    contacts: usize,
    normals: DMat3,
    force_weighted: DMat3,
    force_total: f64,
    rose: [f64; ROSE_BINS],
}

impl Default for FabricSum {
    fn default() -> Self {
        Self::new()
    }
}

impl FabricSum {
    /// No contacts yet.
    pub const fn new() -> Self {
        FabricSum {
            contacts: 0,
            normals: DMat3::ZERO,
            force_weighted: DMat3::ZERO,
            force_total: 0.0,
            rose: [0.0; ROSE_BINS],
        }
    }

    /// Count one contact of orientation `normal` (normalised here; a zero or non-finite
    /// normal is skipped).
    pub fn add_orientation(&mut self, normal: DVec3) {
        let Some(n) = normal.try_normalize() else {
            return;
        };
        self.contacts += 1;
        self.normals += outer(n, n);
        if let Some(k) = rose_bin(n) {
            self.rose[k] += n.x * n.x + n.z * n.z;
        }
    }

    /// Add the normal force `normal_force`, N (only its compressive part counts), carried
    /// along `normal` by one contact point.
    pub fn add_force(&mut self, normal: DVec3, normal_force: f64) {
        let Some(n) = normal.try_normalize() else {
            return;
        };
        let f = normal_force.max(0.0);
        if f.is_finite() && f > 0.0 {
            self.force_weighted += outer(n, n) * f;
            self.force_total += f;
        }
    }

    /// A single-point contact: its orientation and its normal force.
    pub fn add(&mut self, normal: DVec3, normal_force: f64) {
        self.add_orientation(normal);
        self.add_force(normal, normal_force);
    }

    /// The fabric of the contacts added.
    pub fn finish(&self) -> Fabric {
        let normals = if self.contacts > 0 {
            self.normals * (1.0 / self.contacts as f64)
        } else {
            DMat3::ZERO
        };
        let force_weighted = if self.force_total > 0.0 {
            self.force_weighted * (1.0 / self.force_total)
        } else {
            DMat3::ZERO
        };
        let in_plane: f64 = self.rose.iter().sum();
        let mut rose_xz = [0.0; ROSE_BINS];
        if in_plane > 0.0 {
            for (share, w) in rose_xz.iter_mut().zip(&self.rose) {
                *share = w / in_plane;
            }
        }
        Fabric {
            contacts: self.contacts,
            normals,
            force_weighted,
            rose_xz,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::entry;

    fn close(a: &DMat3, b: &DMat3, tol: f64) -> bool {
        (0..3).all(|r| (0..3).all(|c| (entry(a, r, c) - entry(b, r, c)).abs() <= tol))
    }

    #[test]
    fn the_six_axis_normals_are_isotropic() {
        let mut s = FabricSum::new();
        for n in [DVec3::X, DVec3::Y, DVec3::Z] {
            s.add(n, 2.0);
            s.add(-n, 2.0);
        }
        let f = s.finish();
        assert_eq!(f.contacts, 6);
        assert!(close(&f.normals, &(DMat3::IDENTITY / 3.0), 1e-15));
        assert!(close(&f.force_weighted, &(DMat3::IDENTITY / 3.0), 1e-15));
        // In the x–z plane: half at 0°, half at 90°; y normals do not count.
        assert!((f.rose_xz[0] - 0.5).abs() < 1e-15);
        assert!((f.rose_xz[ROSE_BINS / 2] - 0.5).abs() < 1e-15);
        assert!((f.rose_xz.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn the_icosahedron_normals_are_isotropic() {
        // The 12 vertices (0, ±1, ±φ) and cyclic permutations: a spherical 2-design, so
        // ⟨n ⊗ n⟩ = I/3 exactly.
        let phi = 0.5 * (1.0 + libm::sqrt(5.0));
        let mut s = FabricSum::new();
        for a in [-1.0, 1.0] {
            for b in [-phi, phi] {
                for v in [
                    DVec3::new(0.0, a, b),
                    DVec3::new(a, b, 0.0),
                    DVec3::new(b, 0.0, a),
                ] {
                    s.add(v, 1.0);
                }
            }
        }
        let f = s.finish();
        assert_eq!(f.contacts, 12);
        assert!(close(&f.normals, &(DMat3::IDENTITY / 3.0), 1e-15));
        assert!((f.normals.col(0).x + f.normals.col(1).y + f.normals.col(2).z - 1.0).abs() < 1e-15);
    }

    #[test]
    fn normals_along_z_give_ez_ez() {
        let mut s = FabricSum::new();
        for k in 0..5 {
            s.add(
                if k % 2 == 0 { DVec3::Z } else { -DVec3::Z } * 3.0,
                1.0 + k as f64,
            );
        }
        let f = s.finish();
        let ezez = outer(DVec3::Z, DVec3::Z);
        assert!(close(&f.normals, &ezez, 1e-15));
        assert!(close(&f.force_weighted, &ezez, 1e-15));
        assert!((f.rose_xz[ROSE_BINS / 2] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn force_weighting_favours_the_loaded_direction() {
        // Equal numbers of x and z contacts; the z contacts carry three times the force and
        // a tensile x point adds nothing.
        let mut s = FabricSum::new();
        s.add(DVec3::X, 1.0);
        s.add(DVec3::Z, 3.0);
        s.add(DVec3::X, -5.0);
        let f = s.finish();
        assert!((entry(&f.normals, 0, 0) - 2.0 / 3.0).abs() < 1e-15);
        assert!((entry(&f.force_weighted, 0, 0) - 0.25).abs() < 1e-15);
        assert!((entry(&f.force_weighted, 2, 2) - 0.75).abs() < 1e-15);
    }

    #[test]
    fn orientations_fold_onto_the_half_circle() {
        let at = |deg: f64| {
            let r = deg.to_radians();
            rose_bin(DVec3::new(libm::cos(r), 0.3, libm::sin(r)))
        };
        assert_eq!(at(5.0), Some(0));
        assert_eq!(at(185.0), Some(0)); // the same line as 5°
        assert_eq!(at(-5.0), Some(ROSE_BINS - 1)); // 175°
        assert_eq!(at(45.0), Some(4));
        assert_eq!(at(135.0), Some(13));
        assert_eq!(rose_bin(DVec3::Y), None);
        // A normal along y is a contact but has no x–z orientation.
        let mut s = FabricSum::new();
        s.add(DVec3::Y, 1.0);
        let f = s.finish();
        assert_eq!(f.contacts, 1);
        assert!(f.rose_xz.iter().all(|w| *w == 0.0));
        assert_eq!(FabricSum::new().finish(), Fabric::EMPTY);
    }
}
