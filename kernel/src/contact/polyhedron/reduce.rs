//! From weighted candidate points to the manifold: the reduction of the candidates to at most
//! four points that keeps the summed weight and its first moment (so the summed force and
//! torque), and the output helpers that push finite points and order them by feature key.
//!
//! Calls nothing else in this module but the finite-point check of [`super`] and the polygon
//! capacity of [`super::pressure`].

use super::is_finite_point;
use super::pressure::POLY_CAP;
use crate::contact::{ContactPoint, MAX_MANIFOLD_POINTS, Manifold};
use glam::{DMat3, DVec2, DVec3};

/// Appends `cp` unless it has a non-finite field (overflowing input such as a huge or
/// non-unit plane normal) or a zero share (a weight that underflowed or was reduced to zero).
#[inline]
pub(super) fn push_finite(out: &mut Manifold, cp: ContactPoint) {
    if is_finite_point(&cp) && cp.overlap > 0.0 {
        let _ = out.push(cp);
    }
}

pub(super) fn sort_by_feature(out: &mut Manifold) {
    let s = out.as_mut_slice();
    for i in 1..s.len() {
        let mut j = i;
        while j > 0 && s[j - 1].feature > s[j].feature {
            s.swap(j - 1, j);
            j -= 1;
        }
    }
}

/// The first index in `0..n` outside `skip` maximising `f`.
#[inline]
fn first_max<F: Fn(usize) -> f64>(n: usize, f: F, skip: &[usize]) -> usize {
    let mut best = usize::MAX;
    let mut bv = f64::NEG_INFINITY;
    for i in 0..n {
        if skip.contains(&i) {
            continue;
        }
        let v = f(i);
        if best == usize::MAX || v > bv {
            best = i;
            bv = v;
        }
    }
    if best == usize::MAX { 0 } else { best }
}

/// A candidate manifold point: 2D position in the contact plane, weight, tag.
#[derive(Clone, Copy)]
pub(super) struct Cand {
    pub(super) y: DVec2,
    pub(super) w: f64,
    pub(super) tag: u32,
}

/// Candidate manifold points, reduced to four.
pub(super) struct Candidates {
    pub(super) c: heapless::Vec<Cand, POLY_CAP>,
}

impl Candidates {
    #[inline]
    pub(super) fn new() -> Self {
        Candidates {
            c: heapless::Vec::new(),
        }
    }
    #[inline]
    pub(super) fn push(&mut self, y: DVec2, w: f64, tag: u32) {
        if w > 0.0 {
            let _ = self.c.push(Cand { y, w, tag });
        }
    }
    /// Merges points closer than `tol` into the first of them (coincident clipping vertices,
    /// e.g. a vertex exactly over an edge), adding their weights.
    #[inline]
    pub(super) fn merge_coincident(&mut self, tol: f64) {
        let mut k = 0;
        for i in 0..self.c.len() {
            let ci = self.c[i];
            match (0..k).find(|&j| (self.c[j].y - ci.y).length_squared() <= tol * tol) {
                Some(j) => self.c[j].w += ci.w,
                None => {
                    self.c[k] = ci;
                    k += 1;
                }
            }
        }
        self.c.truncate(k);
    }
    /// Scales the weights to sum to `total`. False when there is nothing to scale.
    #[inline]
    pub(super) fn normalise(&mut self, total: f64) -> bool {
        let sum: f64 = self.c.iter().map(|c| c.w).sum();
        if !(sum > 0.0 && sum.is_finite()) {
            return false;
        }
        let k = total / sum;
        for c in &mut self.c {
            c.w *= k;
        }
        true
    }
    /// Keeps at most four points spanning the set (largest weight, farthest from it, largest
    /// triangle, largest added area) and hands each dropped point's weight to the kept points
    /// by its barycentric coordinates in the kept polygon, then corrects the kept weights by
    /// the least change that restores the total and first moment of all points (when that
    /// stays non-negative): the summed force and torque are preserved.
    pub(super) fn reduce(&mut self) {
        let n = self.c.len();
        if n <= MAX_MANIFOLD_POINTS {
            return;
        }
        let c = &self.c;
        let y = |i: usize| c[i].y;

        // Ties go to the first candidate (the clipping order is deterministic).
        let k1 = first_max(n, |i| c[i].w, &[]);
        let k2 = first_max(n, |i| (y(i) - y(k1)).length_squared(), &[k1]);
        let e = y(k2) - y(k1);
        let k3 = first_max(n, |i| libm::fabs(e.perp_dot(y(i) - y(k1))), &[k1, k2]);
        // Orient (k1, k2, k3) counter-clockwise.
        let (k2, k3) = if e.perp_dot(y(k3) - y(k1)) >= 0.0 {
            (k2, k3)
        } else {
            (k3, k2)
        };
        let tri = [k1, k2, k3];
        let outside = |i: usize, s: usize| {
            let (a, b) = (y(tri[s]), y(tri[(s + 1) % 3]));
            -(b - a).perp_dot(y(i) - a)
        };
        let k4 = first_max(
            n,
            |i| outside(i, 0).max(outside(i, 1)).max(outside(i, 2)).max(0.0),
            &tri,
        );
        // Kept polygon in counter-clockwise order: insert k4 after the edge it lies beyond.
        let mut beyond = 0;
        for s in 1..3 {
            if outside(k4, s) > outside(k4, beyond) {
                beyond = s;
            }
        }
        let mut ring = [k1, k2, k3, k4];
        let mut r = 0;
        for (s, &t) in tri.iter().enumerate() {
            ring[r] = t;
            r += 1;
            if s == beyond {
                ring[r] = k4;
                r += 1;
            }
        }
        let ky = ring.map(y);
        let mut nw = ring.map(|k| c[k].w);
        for i in 0..n {
            if ring.contains(&i) {
                continue;
            }
            let wi = c[i].w;
            // Barycentric coordinates in the fan triangles (ring[0], ring[s], ring[s+1]).
            let mut best: Option<(f64, usize, [f64; 3])> = None;
            for s in 1..3 {
                let (a, b, d) = (ky[0], ky[s], ky[s + 1]);
                let den = (b - a).perp_dot(d - a);
                if !(libm::fabs(den) > 0.0) {
                    continue;
                }
                let lb = (y(i) - a).perp_dot(d - a) / den;
                let lc = (b - a).perp_dot(y(i) - a) / den;
                let la = 1.0 - lb - lc;
                let worst = la.min(lb).min(lc);
                if best.is_none_or(|(bw, _, _)| worst > bw) {
                    best = Some((worst, s, [la, lb, lc]));
                }
            }
            match best {
                Some((_, s, l)) => {
                    let l = [l[0].max(0.0), l[1].max(0.0), l[2].max(0.0)];
                    let sum = l[0] + l[1] + l[2];
                    let l = if sum > 0.0 {
                        [l[0] / sum, l[1] / sum, l[2] / sum]
                    } else {
                        [1.0, 0.0, 0.0]
                    };
                    nw[0] += wi * l[0];
                    nw[s] += wi * l[1];
                    nw[s + 1] += wi * l[2];
                }
                None => {
                    // Degenerate kept set (collinear): the nearest kept point takes it.
                    let mut bs = 0;
                    for s in 1..4 {
                        if (ky[s] - y(i)).length_squared() < (ky[bs] - y(i)).length_squared() {
                            bs = s;
                        }
                    }
                    nw[bs] += wi;
                }
            }
        }
        // Exact moment preservation: the least change of these weights that restores the
        // total and the first moment of all points (kept if it stays non-negative).
        let (mut tot, mut mom) = (0.0, DVec2::ZERO);
        for ci in c.iter() {
            tot += ci.w;
            mom += ci.y * ci.w;
        }
        let rows = |s: usize| DVec3::new(1.0, ky[s].x, ky[s].y);
        let mut aat = DMat3::ZERO;
        let mut res = DVec3::new(tot, mom.x, mom.y);
        for (s, &x) in nw.iter().enumerate() {
            let r = rows(s);
            aat += DMat3::from_cols(r * r.x, r * r.y, r * r.z);
            res -= r * x;
        }
        let spread = aat.y_axis.y + aat.z_axis.z;
        if aat.determinant().abs() > 1e-12 * 4.0 * spread * spread {
            let lam = aat.inverse() * res;
            let corrected = [0, 1, 2, 3].map(|s| nw[s] + rows(s).dot(lam));
            // The solve is checked, not trusted: a nearly collinear kept set makes the system
            // ill-conditioned, and a correction that misses the total or the moment by more
            // than rounding would break the summed force it exists to keep.
            let (mut t2, mut m2) = (0.0, DVec2::ZERO);
            for (s, &x) in corrected.iter().enumerate() {
                t2 += x;
                m2 += ky[s] * x;
            }
            let extent = libm::sqrt(spread);
            let tol = 1e-12 * tot;
            let exact = libm::fabs(t2 - tot) <= tol && (m2 - mom).length() <= tol * extent;
            if exact && corrected.iter().all(|&x| x >= 0.0 && x.is_finite()) {
                nw = corrected;
            }
        }
        let kept = ring.map(|k| c[k]);
        self.c.clear();
        for (s, mut k) in kept.into_iter().enumerate() {
            k.w = nw[s];
            let _ = self.c.push(k);
        }
    }
}
