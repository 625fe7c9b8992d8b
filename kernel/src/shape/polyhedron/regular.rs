//! Regular cores (tetrahedron, octahedron, cube) and the two particles of the paper
//! (Langston, Ai & Yu 2013): the tetrahedron of Table 1 and the octahedron of the same rounding
//! and volume, its core edge solved from Steiner's formula.
//!
//! Calls [`ConvexPolyhedron::from_vertices`] ([`super::hull`]).

use super::ConvexPolyhedron;
use crate::error::Result;
use core::f64::consts::PI;
use glam::DVec3;

impl ConvexPolyhedron {
    /// A regular tetrahedron core with circumradius `core_circumradius` (m), rounded by
    /// `rounding` (m). Its body frame is the user frame: vertices at
    /// `(1,1,1), (1,−1,−1), (−1,1,−1), (−1,−1,1)` × `core_circumradius/√3`.
    pub fn tetrahedron(core_circumradius: f64, rounding: f64) -> Result<ConvexPolyhedron> {
        crate::error::positive(core_circumradius, "tetrahedron core circumradius")?;
        let s = core_circumradius / libm::sqrt(3.0);
        let v = [
            DVec3::new(s, s, s),
            DVec3::new(s, -s, -s),
            DVec3::new(-s, s, -s),
            DVec3::new(-s, -s, s),
        ];
        Self::from_vertices(&v, rounding).map(|(p, _)| p)
    }

    /// A regular octahedron core with circumradius `core_circumradius` (m, vertices on the
    /// axes), rounded by `rounding` (m). Core edge = circumradius·√2.
    pub fn octahedron(core_circumradius: f64, rounding: f64) -> Result<ConvexPolyhedron> {
        crate::error::positive(core_circumradius, "octahedron core circumradius")?;
        let a = core_circumradius;
        let v = [
            DVec3::X * a,
            -DVec3::X * a,
            DVec3::Y * a,
            -DVec3::Y * a,
            DVec3::Z * a,
            -DVec3::Z * a,
        ];
        Self::from_vertices(&v, rounding).map(|(p, _)| p)
    }

    /// A cube core of half edge `core_half_edge` (m), axis-aligned, rounded by `rounding` (m).
    pub fn cube(core_half_edge: f64, rounding: f64) -> Result<ConvexPolyhedron> {
        crate::error::positive(core_half_edge, "cube core half edge")?;
        let h = core_half_edge;
        let mut v = [DVec3::ZERO; 8];
        for (i, p) in v.iter_mut().enumerate() {
            *p = DVec3::new(
                if i & 1 == 0 { -h } else { h },
                if i & 2 == 0 { -h } else { h },
                if i & 4 == 0 { -h } else { h },
            );
        }
        Self::from_vertices(&v, rounding).map(|(p, _)| p)
    }

    /// The paper's tetrahedron (Langston, Ai & Yu 2013, Table 1), read as a sharp regular
    /// tetrahedron of circumradius 0.5 cm whose edges and corners are rounded by 0.05 cm inside
    /// its faces: core circumradius [`PAPER_TETRA_CORE_CIRCUMRADIUS`] = 0.35 cm, rounding
    /// [`PAPER_ROUNDING`] = 0.05 cm, volume 0.0590 cm³.
    pub fn paper_tetrahedron() -> ConvexPolyhedron {
        Self::tetrahedron(PAPER_TETRA_CORE_CIRCUMRADIUS, PAPER_ROUNDING)
            .expect("the paper's tetrahedron is a fixed valid shape")
    }

    /// The paper's octahedron: regular, same rounding (0.05 cm) and same volume as
    /// [`Self::paper_tetrahedron`]; its core edge (≈ 0.3817 cm) is solved for here.
    pub fn paper_octahedron() -> ConvexPolyhedron {
        let target = steiner_tetra(PAPER_TETRA_CORE_CIRCUMRADIUS, PAPER_ROUNDING);
        let a = paper_octahedron_core_edge_for(target, PAPER_ROUNDING);
        Self::octahedron(a / libm::sqrt(2.0), PAPER_ROUNDING)
            .expect("the paper's octahedron is a fixed valid shape")
    }
}

/// Core circumradius of the paper's tetrahedron, m (0.35 cm): the sharp 0.5 cm tetrahedron
/// shrunk by the rounding inside its faces (circumradius = 3 × inradius).
pub const PAPER_TETRA_CORE_CIRCUMRADIUS: f64 = 0.005 - 3.0 * PAPER_ROUNDING;
/// The paper's rounding radius, m (0.05 cm).
pub const PAPER_ROUNDING: f64 = 0.0005;

/// Steiner volume of a rounded regular tetrahedron of core circumradius `rc`.
fn steiner_tetra(rc: f64, r: f64) -> f64 {
    let a = rc * libm::sqrt(8.0 / 3.0);
    let v = a * a * a / (6.0 * libm::sqrt(2.0));
    let area = libm::sqrt(3.0) * a * a;
    let phi = PI - libm::acos(1.0 / 3.0);
    let m = 0.5 * 6.0 * a * phi;
    v + area * r + m * r * r + 4.0 / 3.0 * PI * r * r * r
}

/// Steiner volume of a rounded regular octahedron of core edge `a`.
fn steiner_octa(a: f64, r: f64) -> f64 {
    let v = libm::sqrt(2.0) / 3.0 * a * a * a;
    let area = 2.0 * libm::sqrt(3.0) * a * a;
    let phi = PI - libm::acos(-1.0 / 3.0);
    let m = 0.5 * 12.0 * a * phi;
    v + area * r + m * r * r + 4.0 / 3.0 * PI * r * r * r
}

/// Core edge of the regular octahedron of rounding `r` and volume `target` (bisection).
pub fn paper_octahedron_core_edge_for(target: f64, r: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, libm::cbrt(target) * 2.0 + r);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if steiner_octa(mid, r) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
