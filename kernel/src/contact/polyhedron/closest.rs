//! The vocabulary of the closest-feature algorithms: core features ([`Feat`]: a vertex, edge or
//! face), the closest (or deepest) point pair of two cores ([`Closest`]) and its feature key,
//! plus the point primitives GJK, SAT and the warm feature test share: the clamped ratio,
//! closest points of two segments (Ericson 2005, §5.1.9) and the point-in-face test.
//!
//! Calls only the feature keys of [`super`].

use super::{FeatureKind, feature_key};
use crate::shape::polyhedron::ConvexPolyhedron;
use glam::DVec3;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Feat {
    V(u8),
    E(u8),
    F(u8),
}

/// The feature of `poly` spanned by the distinct vertex indices `ids`.
#[inline]
pub(super) fn feature_of(poly: &ConvexPolyhedron, ids: &[u8]) -> Feat {
    match ids.len() {
        0 => Feat::V(0),
        1 => Feat::V(ids[0]),
        2 => match poly.edge_between(ids[0] as usize, ids[1] as usize) {
            Some(e) => Feat::E(e as u8),
            None => face_with(poly, ids).map_or(Feat::V(ids[0]), Feat::F),
        },
        _ => face_with(poly, ids).map_or(Feat::V(ids[0]), Feat::F),
    }
}

/// The first face around `ids[0]` that holds every vertex of `ids`.
fn face_with(poly: &ConvexPolyhedron, ids: &[u8]) -> Option<u8> {
    let m = ids.iter().fold(0u32, |m, &v| m | (1u32 << v));
    poly.vertex_faces(ids[0] as usize)
        .iter()
        .copied()
        .find(|&f| poly.face_vertex_mask(f as usize) & m == m)
}

#[inline]
pub(super) fn pair_key(fa: Feat, fb: Feat) -> u32 {
    use FeatureKind as K;
    let (kind, x, y) = match (fa, fb) {
        (Feat::V(x), Feat::F(y)) => (K::VertexFace, x, y),
        (Feat::F(x), Feat::V(y)) => (K::FaceVertex, x, y),
        (Feat::E(x), Feat::E(y)) => (K::EdgeEdge, x, y),
        (Feat::V(x), Feat::E(y)) => (K::VertexEdge, x, y),
        (Feat::E(x), Feat::V(y)) => (K::EdgeVertex, x, y),
        (Feat::V(x), Feat::V(y)) => (K::VertexVertex, x, y),
        (Feat::E(x), Feat::F(y)) => (K::EdgeFace, x, y),
        (Feat::F(x), Feat::E(y)) => (K::FaceEdge, x, y),
        (Feat::F(x), Feat::F(y)) => (K::FaceFace, x, y),
    };
    feature_key(kind, x, y)
}

/// Closest (or deepest) points of the cores, A's frame.
#[derive(Clone, Copy, Debug)]
pub(super) struct Closest {
    pub(super) d: f64,
    pub(super) n: DVec3,
    pub(super) p: DVec3,
    pub(super) q: DVec3,
    pub(super) fa: Feat,
    pub(super) fb: Feat,
}

#[inline]
pub(super) fn ratio(num: f64, den: f64) -> f64 {
    if den > 0.0 {
        (num / den).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

impl Closest {
    /// The pair `d` apart along the unit `n`, centred on the midpoint of `p` and `q` (points
    /// consistent with the exact direction, within rounding of `p` and `q`).
    #[inline]
    pub(super) fn midway(p: DVec3, q: DVec3, d: f64, n: DVec3, fa: Feat, fb: Feat) -> Closest {
        let mid = 0.5 * (p + q);
        Closest {
            d,
            n,
            p: mid + n * (0.5 * d),
            q: mid - n * (0.5 * d),
            fa,
            fb,
        }
    }
}

/// Closest points of two segments `p1 + s (q1 − p1)`, `p2 + t (q2 − p2)` (Ericson §5.1.9).
#[inline]
pub(super) fn segment_segment(
    p1: DVec3,
    q1: DVec3,
    p2: DVec3,
    q2: DVec3,
) -> (DVec3, DVec3, f64, f64) {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.dot(d1);
    let e = d2.dot(d2);
    let f = d2.dot(r);
    let (s, t);
    if a <= 0.0 && e <= 0.0 {
        return (p1, p2, 0.0, 0.0);
    }
    if a <= 0.0 {
        s = 0.0;
        t = ratio(f, e);
    } else {
        let c = d1.dot(r);
        if e <= 0.0 {
            t = 0.0;
            s = ratio(-c, a);
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > 1e-14 * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = ratio(-c, a);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ratio(b - c, a);
            }
            s = s0;
            t = t0;
        }
    }
    (p1 + d1 * s, p2 + d2 * t, s, t)
}

/// Whether `x` (on the plane of face `f` of `poly`, vertices `vs` in the same frame, normal
/// `nf`) lies in the face (inclusive).
#[inline]
pub(super) fn in_face(
    poly: &ConvexPolyhedron,
    f: usize,
    vs: &[DVec3],
    nf: DVec3,
    x: DVec3,
) -> bool {
    let fv = poly.face_vertices(f);
    let m = fv.len();
    (0..m).all(|k| {
        let p0 = vs[fv[k] as usize];
        let p1 = vs[fv[if k + 1 == m { 0 } else { k + 1 }] as usize];
        (p1 - p0).cross(x - p0).dot(nf) >= 0.0
    })
}
