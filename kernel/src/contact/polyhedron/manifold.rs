//! The manifold entry points. [`polyhedron_polyhedron`]: the bounding-sphere and cached-axis
//! rejections, the warm feature test, else the distance query, then the single closest-pair
//! point or the region contact. [`polyhedron_plane`]: per-vertex plane distances, the pressure
//! weights of the lower faces' positive parts, reduced to four points.
//!
//! Calls every other file of this module except [`super::sphere`], [`super::sat`] (reached
//! through the distance query) and [`super::clip`] (reached through the region contact).

use super::closest::{Closest, pair_key};
use super::distance::{Query, query};
use super::features::{PairCache, Warmed, feature_warm};
use super::frame::{Relative, lowest_two, max_dot, min_dot, unit_quat, with_relative};
use super::gjk::Simplex;
use super::pressure::{NO_TAG, PV, PolyBuf, ShareBuf, fan_shares, positive_part};
use super::reduce::{Candidates, push_finite, sort_by_feature};
use super::region::region_manifold;
use super::{FeatureKind, feature_key, is_finite_point};
use crate::contact::{ContactPoint, Manifold, ManifoldMode, Plane, Pose};
use crate::shape::polyhedron::{ConvexPolyhedron, MAX_VERTICES};
use glam::{DMat3, DVec2, DVec3};

/// Contact manifold of rounded polyhedra A and B (normal from B to A). `cache` is the pair's
/// warm-start data (see [`PairCache`]); `out` is cleared and filled with at most
/// [`MAX_MANIFOLD_POINTS`] points. In [`ManifoldMode::MultiPoint`] the point overlaps sum to the
/// pair overlap `r_A + r_B − core distance` (the single-point value).
///
/// [`MAX_MANIFOLD_POINTS`]: crate::contact::MAX_MANIFOLD_POINTS
pub fn polyhedron_polyhedron(
    a: &ConvexPolyhedron,
    pose_a: &Pose,
    b: &ConvexPolyhedron,
    pose_b: &Pose,
    mode: ManifoldMode,
    cache: &mut PairCache,
    out: &mut Manifold,
) {
    out.clear();
    let reach = a.rounding() + b.rounding();
    let delta = pose_b.position - pose_a.position;
    let br = a.bounding_radius() + b.bounding_radius();
    if !(delta.length_squared() < br * br) {
        return;
    }
    // Warm rejection along the cached axis: min_A − max_B ≥ r_A + r_B proves no contact.
    // (Skipped for a pair that touched at the last call: the warm GJK is the faster test there.)
    if let (Some(ax), false) = (cache.axis(), cache.was_touching()) {
        let aw = pose_a.rotation * ax;
        let ab = pose_b.rotation.conjugate() * aw;
        let min_a = min_dot(a.vertices(), ax);
        let max_b = max_dot(b.vertices(), ab);
        if min_a - max_b - aw.dot(delta) >= reach {
            return;
        }
    }
    with_relative(a, pose_a, b, pose_b, |rel| {
        // A pair in contact at the last call: its closest features, verified exactly, usually
        // still are the closest ones.
        if let Some((fa, fb)) = cache.contact_features(a, b) {
            match feature_warm(a, b, rel, fa, fb, reach) {
                Some(Warmed::Contact(c, near)) => {
                    cache.store_axis(c.n, true);
                    build_manifold(a, b, rel, &c, reach, mode, Some(near), out);
                    return;
                }
                Some(Warmed::Apart(n)) => {
                    cache.store_axis(n, false);
                    return;
                }
                None => {}
            }
        }
        let mut s = Simplex::default();
        let c = match query(a, b, rel, Some(cache), reach, &mut s) {
            None => {
                *cache = PairCache::COLD;
                return;
            }
            Some(Query::Apart(v)) => {
                cache.store(v.normalize_or_zero(), &s, false);
                return;
            }
            Some(Query::Contact(c)) => {
                cache.store(c.n, &s, true);
                cache.store_features(c.fa, c.fb);
                c
            }
        };
        build_manifold(a, b, rel, &c, reach, mode, None, out);
    });
}

/// The manifold of the contact `c`; `near` is the near-set test when the caller has done it
/// (whether both bodies have two vertices within the overlap of their extreme along n).
#[allow(clippy::too_many_arguments)]
fn build_manifold(
    a: &ConvexPolyhedron,
    b: &ConvexPolyhedron,
    rel: &Relative<'_>,
    c: &Closest,
    reach: f64,
    mode: ManifoldMode,
    near: Option<bool>,
    out: &mut Manifold,
) {
    let (ra, rb) = (a.rounding(), b.rounding());
    let total = reach - c.d;
    if !(total > 0.0) {
        return;
    }
    // Near sets: vertices that could carry positive overlap. One vertex: a point contact.
    let near = || {
        near.unwrap_or_else(|| {
            two_near(a.vertices(), c.n, 1.0, total) && two_near(rel.bverts(), c.n, -1.0, total)
        })
    };
    if mode == ManifoldMode::SinglePoint
        || !near()
        || !region_manifold(a, b, rel, c, reach, total, out)
    {
        push_single(rel, c, ra, rb, total, out);
    }
}

/// The single-point contact at the closest pair.
#[inline(never)]
fn push_single(rel: &Relative<'_>, c: &Closest, ra: f64, rb: f64, total: f64, out: &mut Manifold) {
    let n = c.n;
    let pos = 0.5 * (c.p - n * ra + c.q + n * rb);
    let qm = DMat3::from_quat(rel.qa);
    let cp = ContactPoint {
        position: rel.pa + qm * pos,
        normal: qm * n,
        overlap: total,
        feature: pair_key(c.fa, c.fb),
    };
    if is_finite_point(&cp) {
        let _ = out.push(cp);
    }
}

/// Whether at least two vertices of `vs` are within `total` of the extreme along `sign · n`
/// (otherwise the contact is a point contact).
#[inline(always)]
fn two_near(vs: &[DVec3], n: DVec3, sign: f64, total: f64) -> bool {
    // The smallest two heights (NaN heights are skipped): the second is within `total` of
    // the first exactly when two vertices are.
    let (lo, lo2) = lowest_two(vs.iter().map(|v| sign * v.dot(n)));
    lo2 - lo < total
}

/// Contact manifold of rounded polyhedron A with the plane (body B; the normal of every point
/// is the plane normal). `out` is cleared and filled with at most [`MAX_MANIFOLD_POINTS`]
/// points; in [`ManifoldMode::MultiPoint`] their overlaps sum to `rounding − core distance`.
///
/// [`MAX_MANIFOLD_POINTS`]: crate::contact::MAX_MANIFOLD_POINTS
pub fn polyhedron_plane(
    poly: &ConvexPolyhedron,
    pose: &Pose,
    plane: &Plane,
    mode: ManifoldMode,
    out: &mut Manifold,
) {
    out.clear();
    let r = poly.rounding();
    let s0 = plane.signed_distance(pose.position);
    if !(s0 < poly.bounding_radius()) {
        return;
    }
    let Some(q) = unit_quat(pose.rotation) else {
        return;
    };
    if !(plane.normal.is_finite() && pose.position.is_finite()) {
        return;
    }
    let nb = q.conjugate() * plane.normal;
    let verts = poly.vertices();
    let mut s = [0.0f64; MAX_VERTICES];
    let mut imin = 0;
    let mut positive = 0;
    for (i, v) in verts.iter().enumerate() {
        s[i] = nb.dot(*v) + s0;
        if s[i] < s[imin] {
            imin = i;
        }
        positive += (s[i] < r) as usize;
    }
    let total = r - s[imin];
    if !(total > 0.0 && total.is_finite()) {
        return;
    }
    let point = |i: usize, overlap: f64| ContactPoint {
        position: pose.position + q * (verts[i] - nb * (0.5 * (r + s[i]))),
        normal: plane.normal,
        overlap,
        feature: feature_key(FeatureKind::VertexPlane, i as u8, 0),
    };
    if mode == ManifoldMode::SinglePoint || positive == 1 {
        push_finite(out, point(imin, total));
        return;
    }
    // Pressure weights: each lower face clipped to its positive-overlap part, vertex weights from
    // a fan about the part's centroid, times the local overlap.
    let t1 = nb.any_orthonormal_vector();
    let t2 = nb.cross(t1);
    let mut pi = [0.0f64; MAX_VERTICES];
    let mut face: PolyBuf = heapless::Vec::new();
    let mut part: PolyBuf = heapless::Vec::new();
    let mut shares: ShareBuf = heapless::Vec::new();
    for f in 0..poly.face_count() {
        if poly.face_normal(f).dot(nb) >= 0.0 {
            continue;
        }
        let fv = poly.face_vertices(f);
        if !fv.iter().any(|&v| s[v as usize] < r) {
            continue;
        }
        face.clear();
        for &v in fv {
            let x = verts[v as usize];
            let _ = face.push(PV {
                p: DVec2::new(x.dot(t1), x.dot(t2)),
                delta: r - s[v as usize],
                tag: v,
            });
        }
        positive_part(&face, &mut part);
        if fan_shares(&part, &mut shares) {
            for (k, pv) in part.iter().enumerate() {
                if pv.tag != NO_TAG {
                    pi[pv.tag as usize] += shares[k];
                }
            }
        }
    }
    let mut cand = Candidates::new();
    for (i, x) in verts.iter().enumerate() {
        if pi[i] > 0.0 && s[i] < r {
            cand.push(
                DVec2::new(x.dot(t1), x.dot(t2)),
                pi[i] * (r - s[i]),
                i as u32,
            );
        }
    }
    if !cand.normalise(total) {
        push_finite(out, point(imin, total));
        return;
    }
    cand.reduce();
    for c in &cand.c {
        push_finite(out, point(c.tag as usize, c.w));
    }
    if out.is_empty() {
        push_finite(out, point(imin, total));
    }
    sort_by_feature(out);
}
