//! Gap certificates: a proven lower bound on the distance between the rounded surfaces of
//! a pair found apart, cheap enough to compute once when the pair is found apart and exact
//! enough that the force loop can skip the pair until its bodies have moved that far.
//!
//! Both bounds are projections. For any unit axis `u`, the cores are at least
//! `min_A(u) − max_B(u)` apart (the gap between their shadows on `u`), so the rounded
//! surfaces are at least that minus `r_A + r_B` apart: the cached separating axis of a
//! polyhedron pair (the last warm rejection, warm feature test or GJK direction) gives the
//! polyhedron bound. For a sphere, every face plane of the core is such an axis with the
//! sphere's centre as a point: the largest face-plane distance of the centre, minus the two
//! radii, bounds the gap.
//!
//! Calls [`super::frame`]'s support queries and the pair cache of [`super::features`].

use super::features::PairCache;
use super::frame::{max_dot, min_dot};
use crate::contact::Pose;
use crate::shape::polyhedron::ConvexPolyhedron;
use glam::DVec3;

/// A lower bound on the gap (m) between the surfaces of polyhedra A and B along the pair's
/// cached axis; `-∞` when the cache holds none. Any axis gives a valid bound (a stale one a
/// weak, possibly negative bound); it is positive only when the axis separates them.
#[inline]
pub fn polyhedron_gap_bound(
    a: &ConvexPolyhedron,
    pose_a: &Pose,
    b: &ConvexPolyhedron,
    pose_b: &Pose,
    cache: &PairCache,
) -> f64 {
    let Some(ax) = cache.axis() else {
        return f64::NEG_INFINITY;
    };
    let len = ax.length();
    if !(len > 0.0) {
        return f64::NEG_INFINITY;
    }
    let ax = ax / len;
    let aw = pose_a.rotation * ax;
    let ab = pose_b.rotation.conjugate() * aw;
    let delta = pose_b.position - pose_a.position;
    min_dot(a.vertices(), ax)
        - max_dot(b.vertices(), ab)
        - aw.dot(delta)
        - (a.rounding() + b.rounding())
}

/// A lower bound on the gap (m) between a sphere (centre `center`, radius `radius`) and the
/// rounded polyhedron `poly` at `pose`: the largest face-plane distance of the centre minus
/// the sphere radius and the rounding.
#[inline]
pub fn sphere_gap_bound(center: DVec3, radius: f64, poly: &ConvexPolyhedron, pose: &Pose) -> f64 {
    let c = pose.rotation.conjugate() * (center - pose.position);
    let mut s = f64::NEG_INFINITY;
    for f in 0..poly.face_count() {
        let d = poly.face_normal(f).dot(c) - poly.face_offset(f);
        if d > s {
            s = d;
        }
    }
    s - radius - poly.rounding()
}
