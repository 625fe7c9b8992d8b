//! Pressure weights of a contact polygon in the contact plane: its positive-overlap part (the
//! overlap is linear over the polygon) and the vertex shares of its area from a fan about the
//! area centroid. The plane contact and the clipped region contact weight their points so.
//!
//! Calls nothing else in this module.

use crate::shape::polyhedron::MAX_VERTICES;
use glam::DVec2;

/// Most vertices of a clipped contact polygon (two faces of at most 32 vertices each).
pub(super) const POLY_CAP: usize = 2 * MAX_VERTICES + 4;
pub(super) const NO_TAG: u8 = u8::MAX;

/// A polygon vertex in the contact plane with its local overlap and a tag.
#[derive(Clone, Copy)]
pub(super) struct PV {
    pub(super) p: DVec2,
    pub(super) delta: f64,
    pub(super) tag: u8,
}

pub(super) type PolyBuf = heapless::Vec<PV, POLY_CAP>;
pub(super) type ShareBuf = heapless::Vec<f64, POLY_CAP>;

/// Parameter where a linear function with values `fa`, `fb` at 0 and 1 vanishes, in [0, 1].
#[inline]
pub(super) fn crossing(fa: f64, fb: f64) -> f64 {
    let den = fa - fb;
    if den != 0.0 {
        (fa / den).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The part of convex polygon `poly` where the (linear) overlap is positive; the new vertices
/// carry overlap 0 and no tag.
pub(super) fn positive_part(poly: &[PV], out: &mut PolyBuf) {
    out.clear();
    let n = poly.len();
    for k in 0..n {
        let a = poly[k];
        let b = poly[if k + 1 == n { 0 } else { k + 1 }];
        if a.delta > 0.0 {
            let _ = out.push(a);
        }
        if (a.delta > 0.0) != (b.delta > 0.0) {
            let t = crossing(a.delta, b.delta);
            let _ = out.push(PV {
                p: a.p + (b.p - a.p) * t,
                delta: 0.0,
                tag: NO_TAG,
            });
        }
    }
}

/// Vertex shares of a convex polygon's area: the fan about its area centroid, each triangle's
/// area split between its two polygon vertices. False for a polygon of (near) zero area.
pub(super) fn fan_shares(p: &[PV], shares: &mut ShareBuf) -> bool {
    shares.clear();
    let n = p.len();
    if n < 3 {
        return false;
    }
    let o = p[0].p;
    let mut area2 = 0.0;
    let mut c = DVec2::ZERO;
    let mut ext = 0.0f64;
    for k in 1..n - 1 {
        let a2 = (p[k].p - o).perp_dot(p[k + 1].p - o);
        area2 += a2;
        c += (p[k].p + p[k + 1].p - o * 2.0) * a2;
    }
    for x in p {
        ext = ext.max((x.p - o).length_squared());
    }
    if !(libm::fabs(area2) > 1e-14 * ext) {
        return false;
    }
    let c = o + c / (3.0 * area2);
    for _ in 0..n {
        let _ = shares.push(0.0);
    }
    for k in 0..n {
        let j = if k + 1 == n { 0 } else { k + 1 };
        let a = 0.25 * libm::fabs((p[k].p - c).perp_dot(p[j].p - c));
        shares[k] += a;
        shares[j] += a;
    }
    true
}
