//! Sphere–polyhedron contact: the sphere centre against the core in the polyhedron's body
//! frame, cold ([`sphere_polyhedron`]) or warm-started from the Voronoi region of the last
//! closest feature ([`SphereCache`], [`sphere_polyhedron_cached`]). The general search takes the
//! largest face-plane distance (a separating face, or the exit face of a centre inside the
//! core), then a face whose prism holds the centre, else the nearest edge point.
//!
//! Calls the feature keys and the finite-point check of [`super`], the clamped ratio of
//! [`super::closest`] and [`super::frame::unit_quat`]; nothing of GJK or the manifold.

use super::closest::ratio;
use super::frame::unit_quat;
use super::{FeatureKind, TOUCH_REL, decode_feature, feature_key, is_finite_point};
use crate::contact::{ContactPoint, Pose};
use crate::shape::polyhedron::ConvexPolyhedron;
use glam::DVec3;

/// Contact of sphere A (`center`, `radius`, world frame) with rounded polyhedron B at `pose`.
/// `None` when apart, for a negative or non-finite radius and for non-finite input.
pub fn sphere_polyhedron(
    center: DVec3,
    radius: f64,
    poly: &ConvexPolyhedron,
    pose: &Pose,
) -> Option<ContactPoint> {
    let mut cold = SphereCache::COLD;
    sphere_polyhedron_cached(center, radius, poly, pose, &mut cold)
}

/// Warm-start data of one sphere–polyhedron pair: the core feature (face, edge or vertex) whose
/// Voronoi region held the sphere centre at the last call, or the face whose plane separated
/// them. Fits the spare `u32` of a pair entry ([`SphereCache::bits`], [`SphereCache::from_bits`]);
/// zero is cold, and any value is safe (an invalid or outdated feature only costs the general
/// search).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SphereCache(u32);

const SC_FACE: u32 = 1;
const SC_EDGE: u32 = 2;
const SC_VERTEX: u32 = 3;

impl SphereCache {
    /// A cold cache.
    pub const COLD: SphereCache = SphereCache(0);
    /// The cache as a `u32` (for a pair entry and snapshots).
    #[inline]
    pub fn bits(self) -> u32 {
        self.0
    }
    /// A cache from [`Self::bits`] output; any value is accepted.
    #[inline]
    pub fn from_bits(bits: u32) -> SphereCache {
        SphereCache(bits)
    }
    #[inline]
    fn set(&mut self, kind: u32, id: usize) {
        self.0 = (kind << 8) | id as u32;
    }
}

/// What the cached feature decides on its own.
enum Warm {
    /// Proven apart: the centre is beyond a face plane, or in the feature's Voronoi region
    /// farther than the reach.
    Apart,
    /// The centre is in the feature's Voronoi region: its closest core point, key, the
    /// offset `c − point` and its length.
    Closest(DVec3, u32, DVec3, f64),
}

/// Whether `c` projects into face `f` (inclusive), the prism test of the general search.
/// (The same test as [`super::closest::in_face`] on the body-frame vertices and normal, kept
/// apart: the shared function's extra arguments cost the hot sphere path about 2 % of its
/// instructions.)
#[inline]
fn face_contains(poly: &ConvexPolyhedron, f: usize, c: DVec3) -> bool {
    let verts = poly.vertices();
    let n = poly.face_normal(f);
    let fv = poly.face_vertices(f);
    let m = fv.len();
    (0..m).all(|k| {
        let p0 = verts[fv[k] as usize];
        let p1 = verts[fv[if k + 1 == m { 0 } else { k + 1 }] as usize];
        (p1 - p0).cross(c - p0).dot(n) >= 0.0
    })
}

/// Closest point of edge `e` to `c` and its key, exactly as the general search computes it.
#[inline]
fn edge_closest(poly: &ConvexPolyhedron, e: usize, c: DVec3) -> (DVec3, f64, u32) {
    let verts = poly.vertices();
    let ed = poly.edges()[e];
    let p0 = verts[ed.vertices[0] as usize];
    let p1 = verts[ed.vertices[1] as usize];
    let ab = p1 - p0;
    let t = ratio((c - p0).dot(ab), ab.dot(ab));
    let x = p0 + ab * t;
    let key = if t <= 0.0 {
        feature_key(FeatureKind::SphereVertex, 0, ed.vertices[0])
    } else if t >= 1.0 {
        feature_key(FeatureKind::SphereVertex, 0, ed.vertices[1])
    } else {
        feature_key(FeatureKind::SphereEdge, 0, e as u8)
    };
    (x, (c - x).length_squared(), key)
}

/// The nearest point over `edges` (first on ties), as the general search picks it.
#[inline]
fn nearest_on_edges(
    poly: &ConvexPolyhedron,
    edges: impl Iterator<Item = usize>,
    c: DVec3,
) -> (DVec3, u32) {
    let mut best = (
        poly.vertices()[0],
        feature_key(FeatureKind::SphereVertex, 0, 0),
    );
    let mut bd = f64::INFINITY;
    for e in edges {
        let (x, dd, key) = edge_closest(poly, e, c);
        if dd < bd {
            bd = dd;
            best = (x, key);
        }
    }
    best
}

/// Tests the cached feature: `None` when it decides nothing (cold, invalid, or the centre left
/// its Voronoi region). The regions are exact, so a decision equals the general search's.
#[inline]
fn sphere_warm(poly: &ConvexPolyhedron, c: DVec3, reach: f64, cache: SphereCache) -> Option<Warm> {
    let id = (cache.0 & 0xFF) as usize;
    let verts = poly.vertices();
    let found = match cache.0 >> 8 {
        SC_FACE if id < poly.face_count() => {
            // Any face plane farther than the reach separates the bodies.
            let n = poly.face_normal(id);
            let s = n.dot(c) - poly.face_offset(id);
            if !(s < reach) {
                return Some(Warm::Apart);
            }
            if !(s > 0.0 && face_contains(poly, id, c)) {
                return None;
            }
            (c - n * s, feature_key(FeatureKind::SphereFace, 0, id as u8))
        }
        SC_EDGE if id < poly.edges().len() => {
            // Edge region: the projection falls inside the edge and the centre is outside the
            // side planes of both faces at the edge (its normal cone).
            let ed = poly.edges()[id];
            let p0 = verts[ed.vertices[0] as usize];
            let p1 = verts[ed.vertices[1] as usize];
            let ab = p1 - p0;
            let num = (c - p0).dot(ab);
            if !(num > 0.0 && num < ab.dot(ab)) {
                return None;
            }
            let n0 = poly.face_normal(ed.faces[0] as usize);
            let n1 = poly.face_normal(ed.faces[1] as usize);
            // faces[0] runs p0 → p1 in its loop, faces[1] runs p1 → p0.
            if !(ab.cross(c - p0).dot(n0) < 0.0 && (-ab).cross(c - p1).dot(n1) < 0.0) {
                return None;
            }
            let (x, _, key) = edge_closest(poly, id, c);
            (x, key)
        }
        SC_VERTEX if id < verts.len() => {
            // Vertex region: the centre is behind the vertex along every edge leaving it.
            let v = verts[id];
            let d = c - v;
            let edges = poly.edges();
            for &e in poly.vertex_edges(id) {
                let ev = edges[e as usize].vertices;
                let w = verts[(if ev[0] as usize == id { ev[1] } else { ev[0] }) as usize];
                if !(d.dot(w - v) <= 0.0) {
                    return None;
                }
            }
            // The general search's nearest point is on one of these edges (vertex edges are in
            // increasing edge order, as the search visits them).
            nearest_on_edges(poly, poly.vertex_edges(id).iter().map(|&e| e as usize), c)
        }
        _ => return None,
    };
    let delta = c - found.0;
    let l = delta.length();
    if !(l < reach) {
        return Some(Warm::Apart);
    }
    Some(Warm::Closest(found.0, found.1, delta, l))
}

/// The general sphere–core search (body frame): `(closest core point, key, distance, normal)`,
/// or `None` when a face plane separates them beyond the reach. Leaves the deciding feature in
/// `cache`.
fn sphere_general(
    poly: &ConvexPolyhedron,
    c: DVec3,
    radius: f64,
    reach: f64,
    cache: &mut SphereCache,
) -> Option<(DVec3, u32, f64, DVec3)> {
    // Largest face-plane distance: a separating axis and, inside, the penetration face.
    let mut smax = f64::NEG_INFINITY;
    let mut fmax = 0usize;
    for f in 0..poly.face_count() {
        let s = poly.face_normal(f).dot(c) - poly.face_offset(f);
        if s > smax {
            smax = s;
            fmax = f;
        }
    }
    if !(smax < reach) {
        cache.set(SC_FACE, fmax);
        return None;
    }
    if smax <= 0.0 {
        // Centre inside the core: out through the nearest face.
        *cache = SphereCache::COLD;
        let n = poly.face_normal(fmax);
        return Some((
            c - n * smax,
            feature_key(FeatureKind::SphereFace, 0, fmax as u8),
            smax,
            n,
        ));
    }
    let mut found: Option<(DVec3, u32)> = None;
    for f in 0..poly.face_count() {
        let n = poly.face_normal(f);
        let s = n.dot(c) - poly.face_offset(f);
        if s <= 0.0 {
            continue;
        }
        if face_contains(poly, f, c) {
            found = Some((c - n * s, feature_key(FeatureKind::SphereFace, 0, f as u8)));
            cache.set(SC_FACE, f);
            break;
        }
    }
    let (pt, key) = found.unwrap_or_else(|| {
        let best = nearest_on_edges(poly, 0..poly.edges().len(), c);
        let (kind, _, id) = decode_feature(best.1);
        if kind == FeatureKind::SphereEdge as u8 {
            cache.set(SC_EDGE, id as usize);
        } else {
            cache.set(SC_VERTEX, id as usize);
        }
        best
    });
    let delta = c - pt;
    let l = delta.length();
    let normal = if l > touch_tolerance(poly, radius, c) {
        delta / l
    } else {
        poly.face_normal(fmax)
    };
    Some((pt, key, l, normal))
}

/// Below this distance from the core the direction to the sphere centre `c` is not trusted.
#[inline]
fn touch_tolerance(poly: &ConvexPolyhedron, radius: f64, c: DVec3) -> f64 {
    TOUCH_REL * (poly.core_radius() + radius + c.length())
}

/// [`sphere_polyhedron`] warm-started from the pair's [`SphereCache`] (updated): the cached
/// feature's Voronoi region is tested first, so a pair that stays near the same face, edge or
/// vertex (or behind the same separating face) costs one rotation and a few dot products.
/// Gives the same contact as the cold call (up to the choice between equally close features on
/// a region boundary).
pub fn sphere_polyhedron_cached(
    center: DVec3,
    radius: f64,
    poly: &ConvexPolyhedron,
    pose: &Pose,
    cache: &mut SphereCache,
) -> Option<ContactPoint> {
    if !(0.0..f64::INFINITY).contains(&radius) {
        return None;
    }
    let reach = radius + poly.rounding();
    let d = center - pose.position;
    let br = reach + poly.core_radius();
    if !(d.length_squared() < br * br) {
        return None;
    }
    let q = unit_quat(pose.rotation)?;
    let c = q.conjugate() * d;
    let warm = match sphere_warm(poly, c, reach, *cache) {
        Some(Warm::Apart) => return None,
        Some(Warm::Closest(pt, key, delta, l)) => {
            // |c| < 2 br, so the first test (monotone rounding) implies the exact one.
            let trusted = l > TOUCH_REL * (poly.core_radius() + radius + 2.0 * br)
                || l > touch_tolerance(poly, radius, c);
            trusted.then(|| (pt, key, l, delta / l))
        }
        None => None,
    };
    let (closest, feature, dist, normal) = match warm {
        Some(w) => w,
        None => sphere_general(poly, c, radius, reach, cache)?,
    };
    if !(dist < reach) {
        return None;
    }
    let overlap = reach - dist;
    // Midway between the sphere's surface point and the polyhedron's.
    let local = closest + normal * (poly.rounding() - 0.5 * overlap);
    let out = ContactPoint {
        position: pose.position + q * local,
        normal: q * normal,
        overlap,
        feature,
    };
    is_finite_point(&out).then_some(out)
}
