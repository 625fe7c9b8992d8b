//! Contact geometry of rounded convex polyhedra (sphero-polyhedra): sphere–polyhedron,
//! polyhedron–polyhedron and polyhedron–plane, plus the exact signed core-to-core distance.
//!
//! The rounded bodies touch where their cores are closer than `r_A + r_B`, so everything
//! reduces to the distance between the convex cores:
//! - separated cores: GJK on the vertex sets in A's body frame, warm-started from the
//!   [`PairCache`] (last simplex), terminated on the exact finite-convergence test (the new
//!   support pair is already in the simplex) or on a 1e-13 relative duality gap;
//! - intersecting cores (overlap > `r_A + r_B`, a broken time step): separating-axis test
//!   over face normals and edge×edge axes, giving the minimum-translation axis and depth.
//!
//! Contacts come from core features. In [`ManifoldMode::SinglePoint`] a pair gives one point
//! at the closest core points (largest overlap, Mack et al. 2011). In
//! [`ManifoldMode::MultiPoint`] the contact faces are clipped against each other along the
//! contact normal and the pair overlap is **shared** among the vertices of the positive-overlap
//! region in proportion to their pressure weight (area share × local overlap), so that the
//! point overlaps sum to the single-point overlap: the summed force is continuous while the
//! centre of pressure follows the contact region (see `docs/polyhedra.md`).
//!
//! Conventions are those of [`crate::contact`]: the normal points from B to A, the overlap is
//! `r_A + r_B − core distance`, `position` is midway between the surface points.
//!
//! Input contract: poses must be finite with unit quaternions (they are renormalised on the
//! full path). Non-finite input gives no contact; no input makes these functions panic.
//!
//! One algorithm per file; a file calls only the files listed above it (one exception: `gjk`
//! reads the cached simplex of [`PairCache`], whose `features` file stores GJK's simplex back):
//! - this file: the feature keys, the touch tolerance, the finite-point check, the public face;
//! - `frame`: B in A's body frame (`with_relative`) and the support queries (lowest/highest
//!   vertex along a direction);
//! - `closest`: the feature vocabulary (vertex, edge, face; the closest point pair and its key)
//!   and the point primitives (segment–segment, point in face);
//! - `gjk`: GJK with the warm-start simplex; `sat`: the separating-axis test;
//! - `features`: the warm closest-feature test and [`PairCache`];
//! - `distance`: the core distance query (GJK, else SAT) and [`core_distance`];
//! - `sphere`: sphere–polyhedron contact and [`SphereCache`];
//! - `pressure`: positive-overlap part and area shares of a contact polygon;
//! - `reduce`: reduction of candidate points to four, the output helpers;
//! - `clip`: clipping of the two contact faces and the shared overlap at its vertices;
//! - `region`: the choice and projection of the contact faces of a region contact;
//! - `manifold`: [`polyhedron_polyhedron`] and [`polyhedron_plane`];
//! - `certificate`: lower bounds on the gap of a pair found apart (the force loop's skip).
//!
//! [`ManifoldMode::SinglePoint`]: crate::contact::ManifoldMode::SinglePoint
//! [`ManifoldMode::MultiPoint`]: crate::contact::ManifoldMode::MultiPoint

// `!(x < y)` is deliberate throughout: a NaN must take the rejecting branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod certificate;
mod clip;
mod closest;
mod distance;
mod features;
mod frame;
mod gjk;
mod manifold;
mod pressure;
mod reduce;
mod region;
mod sat;
mod sphere;

pub use certificate::{polyhedron_gap_bound, sphere_gap_bound};
pub use distance::{CoreDistance, core_distance};
pub use features::PairCache;
pub use manifold::{polyhedron_plane, polyhedron_polyhedron};
pub use sphere::{SphereCache, sphere_polyhedron, sphere_polyhedron_cached};

use crate::contact::ContactPoint;

/// Below this distance (relative to the configuration size) the cores are treated as
/// touching and resolved by the separating-axis test.
const TOUCH_REL: f64 = 1e-11;

/// Kinds of feature pairs encoded in [`ContactPoint::feature`].
///
/// [`ContactPoint::feature`]: crate::contact::ContactPoint::feature
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum FeatureKind {
    /// Vertex of A on face of B.
    VertexFace = 1,
    /// Face of A on vertex of B.
    FaceVertex = 2,
    /// Edge of A against edge of B.
    EdgeEdge = 3,
    /// Vertex of A against edge of B.
    VertexEdge = 4,
    /// Edge of A against vertex of B.
    EdgeVertex = 5,
    /// Vertex against vertex.
    VertexVertex = 6,
    /// Edge of A parallel to face of B (single-point mode).
    EdgeFace = 7,
    /// Face of A against edge of B (single-point mode).
    FaceEdge = 8,
    /// Parallel faces (single-point mode).
    FaceFace = 9,
    /// Vertex of the polyhedron against the plane.
    VertexPlane = 10,
    /// Sphere against a face of the polyhedron (id in the B byte).
    SphereFace = 11,
    /// Sphere against an edge.
    SphereEdge = 12,
    /// Sphere against a vertex.
    SphereVertex = 13,
}

/// Feature key `kind << 16 | id_A << 8 | id_B` (vertex, edge or face indices of the shapes).
#[inline]
pub fn feature_key(kind: FeatureKind, id_a: u8, id_b: u8) -> u32 {
    ((kind as u32) << 16) | ((id_a as u32) << 8) | id_b as u32
}

/// Splits a feature key into `(kind byte, id_A, id_B)`.
#[inline]
pub fn decode_feature(key: u32) -> (u8, u8, u8) {
    ((key >> 16) as u8, (key >> 8) as u8, key as u8)
}

/// Whether every field of `cp` is finite: no routine here outputs a point that is not (an
/// overflowing input gives no contact instead).
#[inline(always)]
fn is_finite_point(cp: &ContactPoint) -> bool {
    cp.position.is_finite() && cp.normal.is_finite() && cp.overlap.is_finite()
}
