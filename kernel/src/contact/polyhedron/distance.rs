//! The core distance query: GJK for separated cores, the separating-axis test when they touch
//! or intersect ([`query`], shared with the manifold), and the public cold signed distance
//! [`core_distance`].
//!
//! Calls [`super::gjk`] (handing it the [`PairCache`]), [`super::sat`], the relative frame and
//! the feature vocabulary.

use super::closest::{Closest, pair_key};
use super::features::PairCache;
use super::frame::{Relative, with_relative};
use super::gjk::{Gjk, Simplex, from_simplex, gjk};
use super::sat::sat;
use crate::contact::Pose;
use crate::shape::polyhedron::ConvexPolyhedron;
use glam::DVec3;

/// Exact signed distance between two cores.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoreDistance {
    /// Signed distance (m): positive when the cores are apart, minus the penetration depth
    /// (minimum translation distance) when they intersect.
    pub distance: f64,
    /// Closest (or deepest) point of core A, world frame.
    pub point_a: DVec3,
    /// Closest (or deepest) point of core B, world frame.
    pub point_b: DVec3,
    /// Unit normal from B towards A: `point_a − point_b = distance · normal`.
    pub normal: DVec3,
    /// The feature pair that realises the distance (as in [`ContactPoint::feature`]).
    ///
    /// [`ContactPoint::feature`]: crate::contact::ContactPoint::feature
    pub feature: u32,
}

/// Outcome of the core distance query in A's frame.
pub(super) enum Query {
    Contact(Closest),
    Apart(DVec3),
}

#[inline]
pub(super) fn query(
    a: &ConvexPolyhedron,
    b: &ConvexPolyhedron,
    rel: &Relative<'_>,
    cache: Option<&PairCache>,
    reject: f64,
    s: &mut Simplex,
) -> Option<Query> {
    match gjk(a, rel, cache, reject, s) {
        Gjk::Apart(v) => Some(Query::Apart(v)),
        Gjk::Separated(v) => {
            let c = from_simplex(a, b, rel, v, s)?;
            if c.d >= reject {
                Some(Query::Apart(v))
            } else {
                Some(Query::Contact(c))
            }
        }
        Gjk::Intersecting => sat(a, b, rel).map(Query::Contact),
    }
}

/// Exact signed distance between the cores of `a` and `b` and their closest points (world
/// frame), computed cold (no cache). `None` for non-finite poses.
pub fn core_distance(
    a: &ConvexPolyhedron,
    pose_a: &Pose,
    b: &ConvexPolyhedron,
    pose_b: &Pose,
) -> Option<CoreDistance> {
    with_relative(a, pose_a, b, pose_b, |rel| {
        let mut s = Simplex::default();
        let c = match query(a, b, rel, None, f64::INFINITY, &mut s)? {
            Query::Contact(c) => c,
            Query::Apart(..) => return None,
        };
        let out = CoreDistance {
            distance: c.d,
            point_a: rel.to_world(c.p),
            point_b: rel.to_world(c.q),
            normal: rel.dir_to_world(c.n),
            feature: pair_key(c.fa, c.fb),
        };
        if out.distance.is_finite()
            && out.point_a.is_finite()
            && out.point_b.is_finite()
            && out.normal.is_finite()
        {
            Some(out)
        } else {
            None
        }
    })?
}
