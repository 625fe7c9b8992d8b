//! The relative frame of a polyhedron pair and the support queries every algorithm here runs:
//! body B's vertices expressed in A's body frame ([`Relative`], built once per call by
//! [`with_relative`]), and the lowest or highest vertex of a set along a direction.
//!
//! Calls nothing else in this module: the shapes and glam only.

use crate::contact::Pose;
use crate::shape::polyhedron::{ConvexPolyhedron, MAX_VERTICES};
use glam::{DMat3, DQuat, DVec3};

/// B expressed in A's body frame (B's vertices live in a buffer of the caller: see
/// [`with_relative`]).
pub(super) struct Relative<'v> {
    pub(super) qa: DQuat,
    pub(super) pa: DVec3,
    pub(super) rot: DMat3,
    pub(super) t: DVec3,
    bv: &'v [DVec3],
    pub(super) scale: f64,
}

#[inline]
pub(super) fn unit_quat(q: DQuat) -> Option<DQuat> {
    let l2 = q.length_squared();
    if (l2 - 1.0).abs() <= 1e-15 {
        return Some(q);
    }
    if !(l2.is_finite() && l2 > 1e-200) {
        return None;
    }
    Some(q * (1.0 / libm::sqrt(l2)))
}

/// Runs `f` with B in A's frame; `None` for non-finite poses. (B's vertices go to a local
/// buffer that is never moved or zeroed.)
#[inline(always)]
pub(super) fn with_relative<R>(
    a: &ConvexPolyhedron,
    pose_a: &Pose,
    b: &ConvexPolyhedron,
    pose_b: &Pose,
    f: impl FnOnce(&Relative<'_>) -> R,
) -> Option<R> {
    if !(pose_a.position.is_finite() && pose_b.position.is_finite()) {
        return None;
    }
    let qa = unit_quat(pose_a.rotation)?;
    let qb = unit_quat(pose_b.rotation)?;
    let rot = DMat3::from_quat(qa.conjugate() * qb);
    let t = qa.conjugate() * (pose_b.position - pose_a.position);
    if !t.is_finite() {
        return None;
    }
    let mut bv: heapless::Vec<DVec3, MAX_VERTICES> = heapless::Vec::new();
    for v in b.vertices() {
        let _ = bv.push(rot * *v + t);
    }
    let rel = Relative {
        qa,
        pa: pose_a.position,
        rot,
        t,
        bv: &bv,
        // A size for relative tolerances (the 1-norm: no square root needed).
        scale: a.core_radius() + b.core_radius() + t.x.abs() + t.y.abs() + t.z.abs(),
    };
    Some(f(&rel))
}

impl Relative<'_> {
    #[inline]
    pub(super) fn bverts(&self) -> &[DVec3] {
        self.bv
    }
    #[inline]
    pub(super) fn to_world(&self, x: DVec3) -> DVec3 {
        self.pa + self.qa * x
    }
    #[inline]
    pub(super) fn dir_to_world(&self, x: DVec3) -> DVec3 {
        self.qa * x
    }
    /// Normal of B's face `g` in A's frame, and its offset.
    #[inline]
    pub(super) fn bface(&self, b: &ConvexPolyhedron, g: usize) -> (DVec3, f64) {
        let n = self.rot * b.face_normal(g);
        (n, b.face_offset(g) + n.dot(self.t))
    }
}

/// Smallest `v · d` over `vs` (no index: the rejection path; NaN products are skipped).
#[inline]
pub(super) fn min_dot(vs: &[DVec3], d: DVec3) -> f64 {
    let mut m = f64::INFINITY;
    for v in vs {
        let x = v.dot(d);
        if x < m {
            m = x;
        }
    }
    m
}

/// Largest `v · d` over `vs` (NaN products are skipped).
#[inline]
pub(super) fn max_dot(vs: &[DVec3], d: DVec3) -> f64 {
    let mut m = f64::NEG_INFINITY;
    for v in vs {
        let x = v.dot(d);
        if x > m {
            m = x;
        }
    }
    m
}

#[inline]
pub(super) fn argmin_dot(vs: &[DVec3], d: DVec3) -> (usize, f64) {
    let mut best = 0;
    let mut h = vs[0].dot(d);
    for (i, v) in vs.iter().enumerate().skip(1) {
        let x = v.dot(d);
        if x < h {
            h = x;
            best = i;
        }
    }
    (best, h)
}

#[inline]
pub(super) fn argmax_dot(vs: &[DVec3], d: DVec3) -> (usize, f64) {
    let mut best = 0;
    let mut h = vs[0].dot(d);
    for (i, v) in vs.iter().enumerate().skip(1) {
        let x = v.dot(d);
        if x > h {
            h = x;
            best = i;
        }
    }
    (best, h)
}

/// The two most extreme of `heights` by `beyond` (`beyond(x, y)`: `x` lies beyond `y`), from
/// `init`: `(extreme, runner-up)`. NaN heights are skipped (no comparison holds for them).
#[inline(always)]
fn extreme_two(
    heights: impl Iterator<Item = f64>,
    init: f64,
    beyond: impl Fn(f64, f64) -> bool,
) -> (f64, f64) {
    let (mut e, mut e2) = (init, init);
    for h in heights {
        if beyond(h, e2) {
            if beyond(h, e) {
                e2 = e;
                e = h;
            } else {
                e2 = h;
            }
        }
    }
    (e, e2)
}

/// The lowest and the second-lowest of `heights` (`+∞` when missing; NaN skipped).
#[inline(always)]
pub(super) fn lowest_two(heights: impl Iterator<Item = f64>) -> (f64, f64) {
    extreme_two(heights, f64::INFINITY, |x, y| x < y)
}

/// The highest and the second-highest of `heights` (`−∞` when missing; NaN skipped).
#[inline(always)]
pub(super) fn highest_two(heights: impl Iterator<Item = f64>) -> (f64, f64) {
    extreme_two(heights, f64::NEG_INFINITY, |x, y| x > y)
}
