//! GJK on the core vertex sets (Gilbert–Johnson–Keerthi, with Ericson's closest-point
//! sub-simplex solver): the distance of separated cores in A's body frame, warm-started from the
//! [`PairCache`] simplex, terminated on the exact finite-convergence test (the new support pair
//! is already in the simplex) or on a 1e-13 relative duality gap, with early rejection beyond
//! the contact reach. [`from_simplex`] turns the final simplex into the closest points and
//! features.
//!
//! Calls the relative frame and support queries ([`super::frame`]), the feature vocabulary
//! ([`super::closest`]) and reads the cached simplex of [`PairCache`].

use super::TOUCH_REL;
use super::closest::{Closest, feature_of, ratio};
use super::features::PairCache;
use super::frame::{Relative, argmax_dot, argmin_dot};
use crate::shape::polyhedron::ConvexPolyhedron;
use glam::DVec3;

/// Relative duality-gap tolerance of GJK (on the squared distance).
pub(super) const GJK_REL: f64 = 1e-13;
/// The duality gap's rounding relative to the squared scale of the pair (about 50 ulps):
/// a finite-convergence exit within it is accepted at any distance.
const GAP_ROUNDING: f64 = 1e-14;
/// Most GJK iterations (a polytope pair converges in far fewer).
const GJK_MAX_ITER: usize = 64;

#[derive(Clone, Copy, Default)]
pub(super) struct SV {
    pub(super) w: DVec3,
    pub(super) ia: u8,
    pub(super) ib: u8,
}

#[derive(Clone, Copy, Default)]
pub(super) struct Simplex {
    pub(super) v: [SV; 4],
    pub(super) lambda: [f64; 4],
    pub(super) n: usize,
}

impl Simplex {
    #[inline]
    fn keep(&mut self, idx: &[usize], lambda: &[f64]) {
        if idx.iter().enumerate().any(|(k, &i)| i != k) {
            let old = self.v;
            for (k, &i) in idx.iter().enumerate() {
                self.v[k] = old[i];
            }
        }
        self.lambda[..idx.len()].copy_from_slice(lambda);
        self.n = idx.len();
    }

    /// Keeps vertex `i` alone and returns it (the closest point in a vertex region).
    #[inline]
    fn at_vertex(&mut self, i: usize) -> DVec3 {
        let w = self.v[i].w;
        self.keep(&[i], &[1.0]);
        w
    }

    /// Keeps edge `(i, j)` with the weights `(1 − t, t)` and returns its point at `t` (the
    /// closest point in an edge region).
    #[inline]
    fn on_edge(&mut self, i: usize, j: usize, t: f64) -> DVec3 {
        let (a, b) = (self.v[i].w, self.v[j].w);
        self.keep(&[i, j], &[1.0 - t, t]);
        a + (b - a) * t
    }

    fn segment(&mut self, i: usize, j: usize) -> DVec3 {
        let (a, b) = (self.v[i].w, self.v[j].w);
        let ab = b - a;
        let num = -a.dot(ab);
        let den = ab.dot(ab);
        if num <= 0.0 {
            return self.at_vertex(i);
        }
        if num >= den {
            return self.at_vertex(j);
        }
        self.on_edge(i, j, ratio(num, den))
    }

    /// Closest point of triangle (i, j, k) to the origin (Ericson 2005, §5.1.5).
    fn triangle(&mut self, i: usize, j: usize, k: usize) -> DVec3 {
        let (a, b, c) = (self.v[i].w, self.v[j].w, self.v[k].w);
        let ab = b - a;
        let ac = c - a;
        let d1 = -ab.dot(a);
        let d2 = -ac.dot(a);
        if d1 <= 0.0 && d2 <= 0.0 {
            return self.at_vertex(i);
        }
        let d3 = -ab.dot(b);
        let d4 = -ac.dot(b);
        if d3 >= 0.0 && d4 <= d3 {
            return self.at_vertex(j);
        }
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 && d1 - d3 > 0.0 {
            return self.on_edge(i, j, ratio(d1, d1 - d3));
        }
        let d5 = -ab.dot(c);
        let d6 = -ac.dot(c);
        if d6 >= 0.0 && d5 <= d6 {
            return self.at_vertex(k);
        }
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 && d2 - d6 > 0.0 {
            return self.on_edge(i, k, ratio(d2, d2 - d6));
        }
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 && (d4 - d3) + (d5 - d6) > 0.0 {
            return self.on_edge(j, k, ratio(d4 - d3, (d4 - d3) + (d5 - d6)));
        }
        let sum = va + vb + vc;
        let nrm = ab.cross(ac);
        let nn = nrm.dot(nrm);
        if !(sum > 0.0 && nn > 0.0 && sum.is_finite()) {
            // Degenerate (collinear) triangle: best edge.
            let mut best = *self;
            let mut bp = best.segment(i, j);
            for (x, y) in [(i, k), (j, k)] {
                let mut s = *self;
                let p = s.segment(x, y);
                if p.length_squared() < bp.length_squared() {
                    best = s;
                    bp = p;
                }
            }
            *self = best;
            return bp;
        }
        let v = vb / sum;
        let w = vc / sum;
        self.keep(&[i, j, k], &[1.0 - v - w, v, w]);
        // Projection of the origin on the plane (more accurate than the barycentric sum).
        nrm * (nrm.dot(a) / nn)
    }

    /// Closest point of the tetrahedron to the origin; `None` when it contains the origin.
    fn tetrahedron(&mut self) -> Option<DVec3> {
        const FACES: [(usize, usize, usize, usize); 4] =
            [(0, 1, 2, 3), (0, 2, 3, 1), (0, 3, 1, 2), (1, 3, 2, 0)];
        let w: [DVec3; 4] = [self.v[0].w, self.v[1].w, self.v[2].w, self.v[3].w];
        let mut l = 0.0f64;
        for x in &w[1..] {
            l = l.max((*x - w[0]).length());
        }
        let vol = (w[1] - w[0]).cross(w[2] - w[0]).dot(w[3] - w[0]).abs();
        let degenerate = !(vol > 1e-12 * l * l * l);
        let mut best: Option<(Simplex, DVec3)> = None;
        for &(i, j, k, o) in &FACES {
            let nrm = (w[j] - w[i]).cross(w[k] - w[i]);
            let so = -w[i].dot(nrm);
            let sd = (w[o] - w[i]).dot(nrm);
            if !degenerate && so * sd >= 0.0 {
                continue;
            }
            let mut s = *self;
            let p = s.triangle(i, j, k);
            if best
                .as_ref()
                .is_none_or(|(_, bp)| p.length_squared() < bp.length_squared())
            {
                best = Some((s, p));
            }
        }
        let (s, p) = best?;
        *self = s;
        Some(p)
    }

    /// Reduces the simplex to the sub-simplex supporting its closest point to the origin and
    /// returns that point; `None` when the simplex (a tetrahedron) contains the origin.
    fn solve(&mut self) -> Option<DVec3> {
        match self.n {
            1 => {
                self.lambda[0] = 1.0;
                Some(self.v[0].w)
            }
            2 => Some(self.segment(0, 1)),
            3 => Some(self.triangle(0, 1, 2)),
            _ => self.tetrahedron(),
        }
    }

    fn contains(&self, ia: u8, ib: u8) -> bool {
        self.v[..self.n].iter().any(|s| s.ia == ia && s.ib == ib)
    }
}

pub(super) enum Gjk {
    /// Cores apart: closest direction `v` (A−B); the simplex holds the barycentric weights.
    Separated(DVec3),
    /// Proven farther apart than the rejection distance.
    Apart(DVec3),
    /// Cores touch or intersect.
    Intersecting,
}

#[inline]
pub(super) fn gjk(
    a: &ConvexPolyhedron,
    rel: &Relative<'_>,
    cache: Option<&PairCache>,
    reject: f64,
    s: &mut Simplex,
) -> Gjk {
    let av = a.vertices();
    let bv = rel.bverts();
    s.n = 0;
    if let Some(c) = cache {
        let n = (c.len as usize).min(3);
        let mut ok = n > 0;
        for k in 0..n {
            let [ia, ib] = c.simplex[k];
            // Indices must exist and be distinct (any bytes may be in a cache).
            if ia as usize >= av.len()
                || ib as usize >= bv.len()
                || c.simplex[..k].contains(&[ia, ib])
            {
                ok = false;
                break;
            }
            s.v[k] = SV {
                w: av[ia as usize] - bv[ib as usize],
                ia,
                ib,
            };
        }
        s.n = if ok { n } else { 0 };
    }
    if s.n == 0 {
        let (ia, _) = argmax_dot(av, rel.t);
        let (ib, _) = argmin_dot(bv, rel.t);
        s.v[0] = SV {
            w: av[ia] - bv[ib],
            ia: ia as u8,
            ib: ib as u8,
        };
        s.n = 1;
    }
    let mut v = match s.solve() {
        Some(v) => v,
        None => return Gjk::Intersecting,
    };
    let touch2 = (TOUCH_REL * rel.scale) * (TOUCH_REL * rel.scale);
    // The rounding of the duality gap: v carries an absolute error of a few ulps of the
    // support points (|w| ≤ scale), so vv − v·w is only known to about eps·scale·|w|.
    let gap_rounding = GAP_ROUNDING * rel.scale * rel.scale;
    let mut vv = v.length_squared();
    // The closest simplex seen: what a restart that cycles falls back to.
    let mut best = (*s, v, vv);
    let mut restarted = false;
    for _ in 0..GJK_MAX_ITER {
        if !(vv > touch2) {
            return Gjk::Intersecting;
        }
        let (ia, _) = argmin_dot(av, v);
        let (ib, _) = argmax_dot(bv, v);
        let w = av[ia] - bv[ib];
        let vw = v.dot(w);
        if vw > 0.0 && vw * vw > reject * reject * vv {
            return Gjk::Apart(v);
        }
        if vv - vw <= GJK_REL * vv {
            return Gjk::Separated(v);
        }
        if s.contains(ia as u8, ib as u8) {
            // Finite convergence: the support is already in the simplex. Only trustworthy with a
            // small duality gap (relative, or at the rounding of a tiny distance between large
            // cores); otherwise the simplex was degenerate: restart from w, once, then take the
            // closest simplex seen.
            if vv - vw <= 1e-9 * vv + gap_rounding {
                return Gjk::Separated(v);
            }
            if restarted {
                let (bs, bv, _) = best;
                *s = bs;
                return Gjk::Separated(bv);
            }
            restarted = true;
            s.v[0] = SV {
                w,
                ia: ia as u8,
                ib: ib as u8,
            };
            s.n = 1;
            s.lambda[0] = 1.0;
            v = w;
            vv = w.length_squared();
            continue;
        }
        let prev = *s;
        s.v[s.n] = SV {
            w,
            ia: ia as u8,
            ib: ib as u8,
        };
        s.n += 1;
        match s.solve() {
            None => return Gjk::Intersecting,
            Some(nv) => {
                let nvv = nv.length_squared();
                if !(nvv < vv) {
                    // No progress (rounding): the previous simplex is the answer.
                    *s = prev;
                    return Gjk::Separated(v);
                }
                v = nv;
                vv = nvv;
                if vv < best.2 {
                    best = (*s, v, vv);
                }
            }
        }
    }
    // Out of iterations (a cycling degenerate simplex): the closest simplex seen.
    let (bs, bv, _) = best;
    *s = bs;
    Gjk::Separated(bv)
}

#[inline]
pub(super) fn from_simplex(
    a: &ConvexPolyhedron,
    b: &ConvexPolyhedron,
    rel: &Relative<'_>,
    v: DVec3,
    s: &Simplex,
) -> Option<Closest> {
    let av = a.vertices();
    let bv = rel.bverts();
    let mut p = DVec3::ZERO;
    let mut q = DVec3::ZERO;
    let mut ida = [0u8; 4];
    let mut idb = [0u8; 4];
    let (mut na, mut nb) = (0, 0);
    for k in 0..s.n {
        let sv = s.v[k];
        let l = s.lambda[k];
        p += av[sv.ia as usize] * l;
        q += bv[sv.ib as usize] * l;
        if l > 0.0 {
            if !ida[..na].contains(&sv.ia) {
                ida[na] = sv.ia;
                na += 1;
            }
            if !idb[..nb].contains(&sv.ib) {
                idb[nb] = sv.ib;
                nb += 1;
            }
        }
    }
    let d = v.length();
    if !(d > 0.0 && d.is_finite()) {
        return None;
    }
    let n = v / d;
    // Make the points consistent with the exact direction: q stays, p = q + d n is within
    // rounding of the barycentric point.
    Some(Closest::midway(
        p,
        q,
        d,
        n,
        feature_of(a, &ida[..na]),
        feature_of(b, &idb[..nb]),
    ))
}
