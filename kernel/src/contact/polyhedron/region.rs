//! The region contact of a multi-point manifold: of the faces at the two closest features, the
//! contact faces (most aligned with the normal), both projected onto the contact plane with
//! the linear heights of their planes, the crossing-edge shortcut (crossing edges whose
//! overlap vanishes inside both faces touch at one point), then the clipping.
//!
//! Calls [`super::clip`], the relative frame and the feature vocabulary.

use super::clip::{ClipFaces, clipped_manifold};
use super::closest::{Closest, Feat};
use super::frame::Relative;
use crate::contact::Manifold;
use crate::shape::polyhedron::{ConvexPolyhedron, MAX_VERTICES};
use glam::{DVec2, DVec3};

/// Faces more oblique than this to the contact normal are not clipped (|cos| below).
const COS_MIN: f64 = 1e-3;

/// Of the faces at feature `f`, the one maximising `score` (the first on ties).
#[inline(always)]
fn pick_face(poly: &ConvexPolyhedron, f: Feat, score: impl Fn(usize) -> f64) -> Option<usize> {
    let mut best = None;
    let mut bs = f64::NEG_INFINITY;
    let mut visit = |g: u8| {
        let s = score(g as usize);
        if s > bs {
            bs = s;
            best = Some(g as usize);
        }
    };
    match f {
        Feat::V(v) => {
            for &g in poly.vertex_faces(v as usize) {
                visit(g);
            }
        }
        Feat::E(e) => {
            let [g0, g1] = poly.edges()[e as usize].faces;
            visit(g0);
            visit(g1);
        }
        Feat::F(x) => visit(x),
    }
    best
}

/// The crossing-edge shortcut of [`region_manifold`]: whether the zeros of the overlap
/// `d0 − gd · s` along both crossing edges lie in both projected faces (`la` with A's edge
/// `ea` in its loop `fea`, `lb` likewise).
#[allow(clippy::too_many_arguments)]
fn crossing_is_single(
    la: &[DVec2],
    fea: &[u8],
    ea: u8,
    lb: &[DVec2],
    feb: &[u8],
    eb: u8,
    gd: DVec2,
    d0: f64,
) -> bool {
    if !(d0 > 0.0) || la.len() < 3 || lb.len() < 3 {
        return false;
    }
    let (ma, mb) = (la.len(), lb.len());
    let ka = fea.iter().position(|&x| x == ea).unwrap_or(0);
    let kb = feb.iter().position(|&x| x == eb).unwrap_or(0);
    let next = |k: usize, m: usize| if k + 1 == m { 0 } else { k + 1 };
    let (a0, a1) = (la[ka], la[next(ka, ma)]);
    let (b0, b1) = (lb[kb], lb[next(kb, mb)]);
    // Any vertex off an edge is on its face's side (convex face).
    let (ia, ib) = (la[next(next(ka, ma), ma)], lb[next(next(kb, mb), mb)]);
    // The zero along edge p0 p1, going into the face whose edge is o0 o1 (inner point oi).
    let zero = |p0: DVec2, p1: DVec2, o0: DVec2, o1: DVec2, oi: DVec2| {
        let u = (p1 - p0).normalize_or_zero();
        let e = o1 - o0;
        let u = if e.perp_dot(u) * e.perp_dot(oi - o0) >= 0.0 {
            u
        } else {
            -u
        };
        let rate = gd.dot(u);
        (rate > 0.0).then(|| u * (d0 / rate))
    };
    // Within the edge p0 p1 (inclusive, relative tolerance), for a point on its line.
    let within = |x: DVec2, p0: DVec2, p1: DVec2| {
        let e = p1 - p0;
        let t = (x - p0).dot(e);
        let tol = 1e-12 * e.length_squared();
        t >= -tol && t <= e.length_squared() + tol
    };
    // Inside the sides of loop `l` other than side `skip` (either orientation).
    let inside_others = |l: &[DVec2], skip: usize, x: DVec2| {
        let m = l.len();
        let orient = (l[1] - l[0]).perp_dot(l[2] - l[0]).signum();
        (0..m).filter(|&k| k != skip).all(|k| {
            let (u, v) = (l[k], l[next(k, m)]);
            let e = v - u;
            e.perp_dot(x - u) * orient >= -1e-12 * e.length_squared()
        })
    };
    let Some(za) = zero(a0, a1, b0, b1, ib) else {
        return false;
    };
    let Some(zb) = zero(b0, b1, a0, a1, ia) else {
        return false;
    };
    within(za, a0, a1)
        && inside_others(lb, kb, za)
        && within(zb, b0, b1)
        && inside_others(la, ka, zb)
}

/// The multi-point manifold of the contact region; false when the region is a single point
/// (the caller then pushes the single closest-pair contact).
#[inline]
pub(super) fn region_manifold(
    a: &ConvexPolyhedron,
    b: &ConvexPolyhedron,
    rel: &Relative<'_>,
    c: &Closest,
    reach: f64,
    total: f64,
    out: &mut Manifold,
) -> bool {
    let (ra, rb) = (a.rounding(), b.rounding());
    let n = c.n;
    let av = a.vertices();
    let bv = rel.bverts();
    // Contact faces: of the faces at each closest feature, the most (anti-)aligned with n
    // (B's scored in B's frame: one rotation of n instead of one per candidate face).
    let nbb = rel.rot.transpose() * n;
    let fa = pick_face(a, c.fa, |f| -a.face_normal(f).dot(n));
    let fb = pick_face(b, c.fb, |g| b.face_normal(g).dot(nbb));
    let (Some(fa), Some(fb)) = (fa, fb) else {
        return false;
    };
    let (na, oa) = (a.face_normal(fa), a.face_offset(fa));
    let (nb, ob) = rel.bface(b, fb);
    let (ca, cb) = (na.dot(n), nb.dot(n));
    if !(ca < -COS_MIN && cb > COS_MIN) {
        return false;
    }
    let origin = 0.5 * (c.p + c.q);
    let t1 = n.any_orthonormal_vector();
    let t2 = n.cross(t1);
    let to2 = |x: DVec3| {
        let d = x - origin;
        DVec2::new(d.dot(t1), d.dot(t2))
    };
    // Local overlap at each vertex: gap between the two face planes along n. The height of a
    // plane `nf·x = o` above the contact plane at 2D point s is linear: h0 + g·s.
    let linear = |nf: DVec3, o: f64, cf: f64| {
        let r = 1.0 / cf;
        (
            (o - nf.dot(origin)) * r,
            DVec2::new(-nf.dot(t1) * r, -nf.dot(t2) * r),
        )
    };
    let (ha0, ga) = linear(na, oa, ca);
    let (hb0, gb) = linear(nb, ob, cb);
    // Both contact faces in the contact plane, in their own loop order (computed once).
    let (fva, fea) = (a.face_vertices(fa), a.face_edges(fa));
    let (fvb, feb) = (b.face_vertices(fb), b.face_edges(fb));
    let mut la: heapless::Vec<DVec2, MAX_VERTICES> = heapless::Vec::new();
    let mut lb: heapless::Vec<DVec2, MAX_VERTICES> = heapless::Vec::new();
    for &v in fva {
        let _ = la.push(to2(av[v as usize]));
    }
    for &v in fvb {
        let _ = lb.push(to2(bv[v as usize]));
    }
    // Crossing edges: the clipped polygon's two boundary edges at the crossing point X (the 2D
    // origin) run along the two edges, and the polygon lies in the wedge they span. The overlap
    // is linear and largest at X, so if it reaches zero on both boundary edges (at za, zb)
    // before they leave the polygon, its positive part is the triangle X za zb and X is the
    // only positive vertex (the full clipping would end in the single point too). A zero point
    // on one edge is in the polygon when it is within that edge (its own face's other sides
    // cut the edge line at the edge's ends) and inside the other face's other sides.
    if let (Feat::E(ea), Feat::E(eb)) = (c.fa, c.fb)
        && crossing_is_single(&la, fea, ea, &lb, feb, eb, ga - gb, reach - (ha0 - hb0))
    {
        return false;
    }
    let faces = ClipFaces {
        fa,
        fb,
        la: &la,
        lb: &lb,
        fva,
        fea,
        fvb,
        feb,
        heights: [ha0, hb0],
        slopes: [ga, gb],
        frame: [origin, t1, t2],
    };
    clipped_manifold(b, rel, c, &faces, [ra, rb], reach, total, out)
}
