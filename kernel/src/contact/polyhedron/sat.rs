//! The separating-axis test (SAT) for intersecting (or barely separated) cores, where GJK has
//! no distance to give: face normals of both cores and the edge×edge axes of edge pairs whose
//! Gauss-map arcs cross (Gregorius 2013), giving the minimum-translation axis, the depth and
//! the deepest features.
//!
//! Calls the relative frame and support queries ([`super::frame`]) and the feature vocabulary
//! ([`super::closest`]).

use super::closest::{Closest, Feat, segment_segment};
use super::frame::{Relative, argmax_dot, argmin_dot};
use crate::shape::polyhedron::ConvexPolyhedron;

/// Separating-axis test: the minimum-translation axis of intersecting (or barely separated)
/// cores, with the deepest features. Signed distance = −depth.
#[inline]
pub(super) fn sat(
    a: &ConvexPolyhedron,
    b: &ConvexPolyhedron,
    rel: &Relative<'_>,
) -> Option<Closest> {
    let av = a.vertices();
    let bv = rel.bverts();
    let mut best_depth = f64::INFINITY;
    let mut best: Option<Closest> = None;
    for f in 0..a.face_count() {
        let nf = a.face_normal(f);
        let (j, h) = argmin_dot(bv, nf);
        let depth = a.face_offset(f) - h;
        if depth < best_depth {
            best_depth = depth;
            let q = bv[j];
            let p = q + nf * depth;
            best = Some(Closest {
                d: -depth,
                n: -nf,
                p,
                q,
                fa: Feat::F(f as u8),
                fb: Feat::V(j as u8),
            });
        }
    }
    for g in 0..b.face_count() {
        let (ng, og) = rel.bface(b, g);
        let (i, h) = argmin_dot(av, ng);
        let depth = og - h;
        if depth < best_depth {
            best_depth = depth;
            let p = av[i];
            let q = p + ng * depth;
            best = Some(Closest {
                d: -depth,
                n: ng,
                p,
                q,
                fa: Feat::V(i as u8),
                fb: Feat::F(g as u8),
            });
        }
    }
    // Edge pairs: only those whose Gauss-map arcs cross (Gregorius 2013), i.e. that build a face
    // of the Minkowski difference — the only edge×edge axes that can give the minimum; the others
    // would cost a support query each for nothing.
    for (ea, eda) in a.edges().iter().enumerate() {
        let a0 = av[eda.vertices[0] as usize];
        let a1 = av[eda.vertices[1] as usize];
        let da = a1 - a0;
        let (na0, na1) = (
            a.face_normal(eda.faces[0] as usize),
            a.face_normal(eda.faces[1] as usize),
        );
        let bxa = na1.cross(na0);
        for (eb, edb) in b.edges().iter().enumerate() {
            // Arcs (na0, na1) and (−nb0, −nb1) on the unit sphere.
            let nc = -(rel.rot * b.face_normal(edb.faces[0] as usize));
            let nd = -(rel.rot * b.face_normal(edb.faces[1] as usize));
            let (cba, dba) = (nc.dot(bxa), nd.dot(bxa));
            let dxc = nd.cross(nc);
            let (adc, bdc) = (na0.dot(dxc), na1.dot(dxc));
            if !(cba * dba < 0.0 && adc * bdc < 0.0 && cba * bdc > 0.0) {
                continue;
            }
            let b0 = bv[edb.vertices[0] as usize];
            let b1 = bv[edb.vertices[1] as usize];
            let db = b1 - b0;
            let c = da.cross(db);
            let cl2 = c.length_squared();
            if !(cl2 > 1e-12 * da.length_squared() * db.length_squared()) {
                continue;
            }
            let u = c / libm::sqrt(cl2);
            let (_, mina) = argmin_dot(av, u);
            let (_, maxa) = argmax_dot(av, u);
            let (_, minb) = argmin_dot(bv, u);
            let (_, maxb) = argmax_dot(bv, u);
            for (depth, axis) in [(maxb - mina, u), (maxa - minb, -u)] {
                if depth < best_depth {
                    // Only a genuine edge pair if the edges are the extremes along the axis.
                    let ha = a0.dot(axis).min(a1.dot(axis));
                    let hb = b0.dot(axis).max(b1.dot(axis));
                    let tol = 1e-9 * rel.scale;
                    let mina_ax = if axis == u { mina } else { -maxa };
                    let maxb_ax = if axis == u { maxb } else { -minb };
                    if ha > mina_ax + tol || hb < maxb_ax - tol {
                        continue;
                    }
                    best_depth = depth;
                    let (p, q, _, _) = segment_segment(a0, a1, b0, b1);
                    let mid = 0.5 * (p + q);
                    best = Some(Closest {
                        d: -depth,
                        n: axis,
                        p: mid - axis * (0.5 * depth),
                        q: mid + axis * (0.5 * depth),
                        fa: Feat::E(ea as u8),
                        fb: Feat::E(eb as u8),
                    });
                }
            }
        }
    }
    best.filter(|c| c.d.is_finite() && c.n.is_finite())
}
