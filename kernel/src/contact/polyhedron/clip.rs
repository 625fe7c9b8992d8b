//! Clipping of the two contact faces (Sutherland–Hodgman, A's face against B's edges, in the
//! contact plane), with a feature key for every vertex of the clipped polygon, then the
//! sharing of the pair overlap among the vertices of its positive-overlap part (pressure
//! weights, reduced to four points) and the world contact points.
//!
//! Calls [`super::pressure`], [`super::reduce`], the relative frame and the feature vocabulary.

use super::closest::{Closest, pair_key};
use super::frame::Relative;
use super::pressure::{
    NO_TAG, POLY_CAP, PV, PolyBuf, ShareBuf, crossing, fan_shares, positive_part,
};
use super::reduce::{Candidates, push_finite, sort_by_feature};
use super::{FeatureKind, feature_key};
use crate::contact::{ContactPoint, Manifold};
use crate::shape::polyhedron::ConvexPolyhedron;
use glam::{DMat3, DVec2, DVec3};

/// A vertex of the clipped contact polygon.
#[derive(Clone, Copy)]
struct CVert {
    s: DVec2,
    /// Feature key of the point.
    key: u32,
    /// What the polygon edge from this vertex to the next lies on: A edge (`< 256`) or
    /// B edge (`256 +`).
    on: u16,
}

type ClipBuf = heapless::Vec<CVert, POLY_CAP>;

/// The shared vertex of two edges of `poly`.
fn common_vertex(poly: &ConvexPolyhedron, e1: usize, e2: usize) -> u8 {
    let a = poly.edges()[e1].vertices;
    let b = poly.edges()[e2].vertices;
    if a[0] == b[0] || a[0] == b[1] {
        a[0]
    } else {
        a[1]
    }
}

/// The two contact faces of a region contact, projected onto the contact plane.
pub(super) struct ClipFaces<'f> {
    pub(super) fa: usize,
    pub(super) fb: usize,
    pub(super) la: &'f [DVec2],
    pub(super) lb: &'f [DVec2],
    pub(super) fva: &'f [u8],
    pub(super) fea: &'f [u8],
    pub(super) fvb: &'f [u8],
    pub(super) feb: &'f [u8],
    /// Heights of A's and B's face planes above the contact plane at its origin...
    pub(super) heights: [f64; 2],
    /// ... and their gradients: height = h0 + g · s.
    pub(super) slopes: [DVec2; 2],
    /// Origin and axes of the contact plane (A's frame).
    pub(super) frame: [DVec3; 3],
}

/// Clips the two contact faces against each other and shares the overlap among the vertices
/// of the positive-overlap region (see `docs/polyhedra.md`); false when the region is a
/// single point.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub(super) fn clipped_manifold(
    b: &ConvexPolyhedron,
    rel: &Relative<'_>,
    c: &Closest,
    faces: &ClipFaces<'_>,
    [ra, rb]: [f64; 2],
    reach: f64,
    total: f64,
    out: &mut Manifold,
) -> bool {
    let ClipFaces {
        fa,
        fb,
        la,
        lb,
        fva,
        fea,
        fvb,
        feb,
        heights: [ha0, hb0],
        slopes: [ga, gb],
        frame: [origin, t1, t2],
    } = *faces;
    let n = c.n;
    // Subject: A's face, reversed so that it runs counter-clockwise about n.
    let mut buf0: ClipBuf = heapless::Vec::new();
    let mut buf1: ClipBuf = heapless::Vec::new();
    {
        let m = fva.len();
        for k in 0..m {
            let i = m - 1 - k;
            // The reversed edge from fv[i] to fv[i-1] is A edge fe[i-1].
            let e = fea[if i == 0 { m - 1 } else { i - 1 }];
            let _ = buf0.push(CVert {
                s: la[i],
                key: feature_key(FeatureKind::VertexFace, fva[i], fb as u8),
                on: e as u16,
            });
        }
    }
    // Clip by each edge of B's face (counter-clockwise about n), Sutherland–Hodgman.
    let (mut src, mut dst) = (&mut buf0, &mut buf1);
    {
        let m = fvb.len();
        for k in 0..m {
            if src.is_empty() {
                break;
            }
            dst.clear();
            let c0 = lb[k];
            let c1 = lb[if k + 1 == m { 0 } else { k + 1 }];
            let eb = feb[k];
            let dir = c1 - c0;
            let side = |s: DVec2| dir.perp_dot(s - c0);
            let np = src.len();
            let mut sn = side(src[0].s);
            for i in 0..np {
                let cv = src[i];
                let nx = src[if i + 1 == np { 0 } else { i + 1 }];
                let sc = sn;
                sn = side(nx.s);
                if sc >= 0.0 {
                    let _ = dst.push(cv);
                }
                if (sc >= 0.0) != (sn >= 0.0) {
                    let t = crossing(sc, sn);
                    let key = if cv.on < 256 {
                        feature_key(FeatureKind::EdgeEdge, cv.on as u8, eb)
                    } else {
                        let vb = common_vertex(b, (cv.on - 256) as usize, eb as usize);
                        feature_key(FeatureKind::FaceVertex, fa as u8, vb)
                    };
                    let on = if sc >= 0.0 { 256 + eb as u16 } else { cv.on };
                    let _ = dst.push(CVert {
                        s: cv.s + (nx.s - cv.s) * t,
                        key,
                        on,
                    });
                }
            }
            core::mem::swap(&mut src, &mut dst);
        }
    }
    let poly: &ClipBuf = src;
    if poly.is_empty() {
        return false;
    }
    // Local overlap at each vertex.
    let mut p2: PolyBuf = heapless::Vec::new();
    let mut mids: heapless::Vec<f64, POLY_CAP> = heapless::Vec::new();
    let mut positive = 0;
    for (k, v) in poly.iter().enumerate() {
        let ta = ha0 + ga.dot(v.s);
        let tb = hb0 + gb.dot(v.s);
        let delta = reach - (ta - tb);
        positive += (delta > 0.0) as usize;
        let _ = mids.push(0.5 * (ta + tb));
        let _ = p2.push(PV {
            p: v.s,
            delta,
            tag: k as u8,
        });
    }
    // Only one vertex with positive overlap: a point contact after all (e.g. crossing edges).
    if positive <= 1 {
        return false;
    }
    let mut part: PolyBuf = heapless::Vec::new();
    positive_part(&p2, &mut part);
    let mut shares: ShareBuf = heapless::Vec::new();
    let area_ok = fan_shares(&part, &mut shares);
    let mut cand = Candidates::new();
    for (k, pv) in part.iter().enumerate() {
        if pv.tag == NO_TAG {
            continue;
        }
        let wgt = if area_ok { shares[k] } else { 1.0 };
        cand.push(pv.p, wgt * pv.delta, pv.tag as u32);
    }
    // A region that collapses to one point is the single closest-pair contact (its key names
    // the true feature pair, e.g. vertex–edge, whatever the clipping labels).
    let tol = 1e-8 * (rel.scale + reach);
    cand.merge_coincident(tol);
    if cand.c.len() <= 1 || !cand.normalise(total) {
        return false;
    }
    cand.reduce();
    let key_at_closest = pair_key(c.fa, c.fb);
    // The contact frame in world coordinates, once (one rotation matrix for the four vectors).
    let qm = DMat3::from_quat(rel.qa);
    let nw = qm * n;
    let ow = rel.pa + qm * (origin + n * (0.5 * (rb - ra)));
    let (t1w, t2w) = (qm * t1, qm * t2);
    for k in &cand.c {
        let idx = k.tag as usize;
        let s = k.y;
        // The point at the closest pair (the 2D origin) is named after the closest features:
        // there the clipping labels are decided by rounding (e.g. a vertex exactly over an edge).
        let feature = if s.length_squared() <= tol * tol {
            key_at_closest
        } else {
            poly[idx].key
        };
        let position = ow + t1w * s.x + t2w * s.y + nw * mids[idx];
        let cp = ContactPoint {
            position,
            normal: nw,
            overlap: k.w,
            feature,
        };
        push_finite(out, cp);
    }
    if out.is_empty() {
        return false;
    }
    sort_by_feature(out);
    true
}
