//! Contact geometry of rounded convex polyhedra (sphero-polyhedra): sphere–polyhedron,
//! polyhedron–polyhedron and polyhedron–plane, plus the exact signed core-to-core distance.
//!
//! The rounded bodies touch where their cores are closer than `r_A + r_B`, so everything
//! reduces to the distance between the convex cores:
//! - separated cores: GJK on the vertex sets in A's body frame, warm-started from the
//!   [`PairCache`] (last simplex), terminated on the exact finite-convergence test (the new
//!   support pair is already in the simplex) or on a 1e-13 relative duality gap;
//! - intersecting cores (overlap > `r_A + r_B`, a broken time step): separating-axis test
//!   over face normals and edge×edge axes, giving the minimum-translation axis and depth.
//!
//! Contacts come from core features. In [`ManifoldMode::SinglePoint`] a pair gives one point
//! at the closest core points (largest overlap, Mack et al. 2011). In
//! [`ManifoldMode::MultiPoint`] the contact faces are clipped against each other along the
//! contact normal and the pair overlap is **shared** among the vertices of the positive-overlap
//! region in proportion to their pressure weight (area share × local overlap), so that the
//! point overlaps sum to the single-point overlap: the summed force is continuous while the
//! centre of pressure follows the contact region (see `docs/polyhedra.md`).
//!
//! Conventions are those of [`crate::contact`]: the normal points from B to A, the overlap is
//! `r_A + r_B − core distance`, `position` is midway between the surface points.
//!
//! Input contract: poses must be finite with unit quaternions (they are renormalised on the
//! full path). Non-finite input gives no contact; no input makes these functions panic.

// `!(x < y)` is deliberate throughout: a NaN must take the rejecting branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{ContactPoint, MAX_MANIFOLD_POINTS, Manifold, ManifoldMode, Plane, Pose};
use crate::shape::polyhedron::{ConvexPolyhedron, MAX_VERTICES};
use glam::{DMat3, DQuat, DVec2, DVec3};

/// Relative duality-gap tolerance of GJK (on the squared distance).
const GJK_REL: f64 = 1e-13;
/// Most GJK iterations (a polytope pair converges in far fewer).
const GJK_MAX_ITER: usize = 64;
/// Below this distance (relative to the configuration size) the cores are treated as
/// touching and resolved by the separating-axis test.
const TOUCH_REL: f64 = 1e-11;
/// Faces more oblique than this to the contact normal are not clipped (|cos| below).
const COS_MIN: f64 = 1e-3;

/// Kinds of feature pairs encoded in [`ContactPoint::feature`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum FeatureKind {
    /// Vertex of A on face of B.
    VertexFace = 1,
    /// Face of A on vertex of B.
    FaceVertex = 2,
    /// Edge of A against edge of B.
    EdgeEdge = 3,
    /// Vertex of A against edge of B.
    VertexEdge = 4,
    /// Edge of A against vertex of B.
    EdgeVertex = 5,
    /// Vertex against vertex.
    VertexVertex = 6,
    /// Edge of A parallel to face of B (single-point mode).
    EdgeFace = 7,
    /// Face of A against edge of B (single-point mode).
    FaceEdge = 8,
    /// Parallel faces (single-point mode).
    FaceFace = 9,
    /// Vertex of the polyhedron against the plane.
    VertexPlane = 10,
    /// Sphere against a face of the polyhedron (id in the B byte).
    SphereFace = 11,
    /// Sphere against an edge.
    SphereEdge = 12,
    /// Sphere against a vertex.
    SphereVertex = 13,
}

/// Feature key `kind << 16 | id_A << 8 | id_B` (vertex, edge or face indices of the shapes).
#[inline]
pub fn feature_key(kind: FeatureKind, id_a: u8, id_b: u8) -> u32 {
    ((kind as u32) << 16) | ((id_a as u32) << 8) | id_b as u32
}

/// Splits a feature key into `(kind byte, id_A, id_B)`.
#[inline]
pub fn decode_feature(key: u32) -> (u8, u8, u8) {
    ((key >> 16) as u8, (key >> 8) as u8, key as u8)
}

/// Warm-start data of one polyhedron pair, kept by the caller in its persistent pair entry and
/// passed at every step (for the same A and B order). `PairCache::default()` (all zero) is cold.
/// Holds the last separating/closest direction in A's body frame, the last GJK simplex
/// (vertex index pairs) and the last closest feature pair. Any content is safe: invalid data
/// is ignored.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct PairCache {
    axis: [f64; 3],
    simplex: [[u8; 2]; 4],
    len: u8,
    flags: u8,
    /// Closest features of the last contact: (kind, id) of A's, then of B's.
    features: [u8; 4],
    _pad: [u8; 2],
}

const HAS_AXIS: u8 = 1;
/// The last call found a contact: skip the rejection test, go straight to the warm features.
const IN_CONTACT: u8 = 2;
/// `features` holds the closest feature pair of the last contact found by GJK.
const HAS_FEATURES: u8 = 4;

/// A feature as two cache bytes.
#[inline]
fn feat_bytes(f: Feat) -> [u8; 2] {
    match f {
        Feat::V(i) => [1, i],
        Feat::E(i) => [2, i],
        Feat::F(i) => [3, i],
    }
}

/// A feature of `poly` from two cache bytes, if they name one.
#[inline]
fn feat_from_bytes(poly: &ConvexPolyhedron, k: u8, id: u8) -> Option<Feat> {
    let i = id as usize;
    match k {
        1 if i < poly.vertices().len() => Some(Feat::V(id)),
        2 if i < poly.edges().len() => Some(Feat::E(id)),
        3 if i < poly.face_count() => Some(Feat::F(id)),
        _ => None,
    }
}

#[inline]
fn is_unit(a: DVec3) -> bool {
    (a.length_squared() - 1.0).abs() <= 1e-9
}

impl PairCache {
    /// A cold cache.
    pub const COLD: PairCache = PairCache {
        axis: [0.0; 3],
        simplex: [[0; 2]; 4],
        len: 0,
        flags: 0,
        features: [0; 4],
        _pad: [0; 2],
    };

    /// The cached axis (A's body frame, from B towards A), if valid.
    #[inline]
    pub fn axis(&self) -> Option<DVec3> {
        // Validated when stored or loaded: the flag suffices.
        if self.flags & HAS_AXIS == 0 {
            None
        } else {
            Some(DVec3::from_array(self.axis))
        }
    }

    /// Whether the last call on this pair found a contact.
    #[inline]
    pub fn was_touching(&self) -> bool {
        self.flags & IN_CONTACT != 0
    }

    /// The cache as bytes (for snapshots of pair state), native endianness.
    pub fn to_bytes(&self) -> [u8; 40] {
        let mut b = [0u8; 40];
        for k in 0..3 {
            b[8 * k..8 * k + 8].copy_from_slice(&self.axis[k].to_ne_bytes());
        }
        for k in 0..4 {
            b[24 + 2 * k] = self.simplex[k][0];
            b[25 + 2 * k] = self.simplex[k][1];
        }
        b[32] = self.len;
        b[33] = self.flags;
        b[34..38].copy_from_slice(&self.features);
        b
    }

    /// A cache from [`Self::to_bytes`] output; any bytes are accepted (invalid content is
    /// ignored when used).
    pub fn from_bytes(b: &[u8; 40]) -> PairCache {
        let mut c = PairCache::COLD;
        for k in 0..3 {
            let mut x = [0u8; 8];
            x.copy_from_slice(&b[8 * k..8 * k + 8]);
            c.axis[k] = f64::from_ne_bytes(x);
        }
        for k in 0..4 {
            c.simplex[k] = [b[24 + 2 * k], b[25 + 2 * k]];
        }
        c.len = b[32];
        c.flags = b[33] & (HAS_AXIS | IN_CONTACT | HAS_FEATURES);
        c.features.copy_from_slice(&b[34..38]);
        if !is_unit(DVec3::from_array(c.axis)) {
            c.flags &= !HAS_AXIS;
        }
        c
    }

    fn store(&mut self, axis: DVec3, simplex: &Simplex, touching: bool) {
        self.flags = if touching { IN_CONTACT } else { 0 };
        if is_unit(axis) {
            self.axis = axis.to_array();
            self.flags |= HAS_AXIS;
        }
        self.len = simplex.n as u8;
        for k in 0..simplex.n {
            self.simplex[k] = [simplex.v[k].ia, simplex.v[k].ib];
        }
    }

    /// Records the closest features of a contact (after [`Self::store`]).
    fn store_features(&mut self, fa: Feat, fb: Feat) {
        let [ka, ia] = feat_bytes(fa);
        let [kb, ib] = feat_bytes(fb);
        self.features = [ka, ia, kb, ib];
        self.flags |= HAS_FEATURES;
    }

    /// Updates the axis and contact flag, keeping the simplex and features.
    fn store_axis(&mut self, axis: DVec3, touching: bool) {
        self.flags &= HAS_FEATURES;
        if touching {
            self.flags |= IN_CONTACT;
        }
        if is_unit(axis) {
            self.axis = axis.to_array();
            self.flags |= HAS_AXIS;
        }
    }

    /// The closest features of the last contact, if the pair touched at the last call.
    #[inline]
    fn contact_features(&self, a: &ConvexPolyhedron, b: &ConvexPolyhedron) -> Option<(Feat, Feat)> {
        if self.flags & (IN_CONTACT | HAS_FEATURES) != IN_CONTACT | HAS_FEATURES {
            return None;
        }
        let [ka, ia, kb, ib] = self.features;
        Some((feat_from_bytes(a, ka, ia)?, feat_from_bytes(b, kb, ib)?))
    }
}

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
    pub feature: u32,
}

// ---------------------------------------------------------------------------------------------
// Relative frame
// ---------------------------------------------------------------------------------------------

/// B expressed in A's body frame (B's vertices live in a buffer of the caller: see
/// [`with_relative`]).
struct Relative<'v> {
    qa: DQuat,
    pa: DVec3,
    rot: DMat3,
    t: DVec3,
    bv: &'v [DVec3],
    scale: f64,
}

#[inline]
fn unit_quat(q: DQuat) -> Option<DQuat> {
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
fn with_relative<R>(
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
    fn bverts(&self) -> &[DVec3] {
        self.bv
    }
    #[inline]
    fn to_world(&self, x: DVec3) -> DVec3 {
        self.pa + self.qa * x
    }
    #[inline]
    fn dir_to_world(&self, x: DVec3) -> DVec3 {
        self.qa * x
    }
    /// Normal of B's face `g` in A's frame, and its offset.
    #[inline]
    fn bface(&self, b: &ConvexPolyhedron, g: usize) -> (DVec3, f64) {
        let n = self.rot * b.face_normal(g);
        (n, b.face_offset(g) + n.dot(self.t))
    }
}

/// Smallest `v · d` over `vs` (no index: the rejection path; NaN products are skipped).
#[inline]
fn min_dot(vs: &[DVec3], d: DVec3) -> f64 {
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
fn max_dot(vs: &[DVec3], d: DVec3) -> f64 {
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
fn argmin_dot(vs: &[DVec3], d: DVec3) -> (usize, f64) {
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
fn argmax_dot(vs: &[DVec3], d: DVec3) -> (usize, f64) {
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

// ---------------------------------------------------------------------------------------------
// GJK
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Default)]
struct SV {
    w: DVec3,
    ia: u8,
    ib: u8,
}

#[derive(Clone, Copy, Default)]
struct Simplex {
    v: [SV; 4],
    lambda: [f64; 4],
    n: usize,
}

/// Parameter where a linear function with values `fa`, `fb` at 0 and 1 vanishes, in [0, 1].
#[inline]
fn crossing(fa: f64, fb: f64) -> f64 {
    let den = fa - fb;
    if den != 0.0 {
        (fa / den).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

#[inline]
fn ratio(num: f64, den: f64) -> f64 {
    if den > 0.0 {
        (num / den).clamp(0.0, 1.0)
    } else {
        0.0
    }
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

    fn segment(&mut self, i: usize, j: usize) -> DVec3 {
        let (a, b) = (self.v[i].w, self.v[j].w);
        let ab = b - a;
        let num = -a.dot(ab);
        let den = ab.dot(ab);
        if num <= 0.0 {
            self.keep(&[i], &[1.0]);
            return a;
        }
        if num >= den {
            self.keep(&[j], &[1.0]);
            return b;
        }
        let t = ratio(num, den);
        self.keep(&[i, j], &[1.0 - t, t]);
        a + ab * t
    }

    /// Closest point of triangle (i, j, k) to the origin (Ericson 2005, §5.1.5).
    fn triangle(&mut self, i: usize, j: usize, k: usize) -> DVec3 {
        let (a, b, c) = (self.v[i].w, self.v[j].w, self.v[k].w);
        let ab = b - a;
        let ac = c - a;
        let d1 = -ab.dot(a);
        let d2 = -ac.dot(a);
        if d1 <= 0.0 && d2 <= 0.0 {
            self.keep(&[i], &[1.0]);
            return a;
        }
        let d3 = -ab.dot(b);
        let d4 = -ac.dot(b);
        if d3 >= 0.0 && d4 <= d3 {
            self.keep(&[j], &[1.0]);
            return b;
        }
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 && d1 - d3 > 0.0 {
            let t = ratio(d1, d1 - d3);
            self.keep(&[i, j], &[1.0 - t, t]);
            return a + ab * t;
        }
        let d5 = -ab.dot(c);
        let d6 = -ac.dot(c);
        if d6 >= 0.0 && d5 <= d6 {
            self.keep(&[k], &[1.0]);
            return c;
        }
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 && d2 - d6 > 0.0 {
            let t = ratio(d2, d2 - d6);
            self.keep(&[i, k], &[1.0 - t, t]);
            return a + ac * t;
        }
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 && (d4 - d3) + (d5 - d6) > 0.0 {
            let t = ratio(d4 - d3, (d4 - d3) + (d5 - d6));
            self.keep(&[j, k], &[1.0 - t, t]);
            return b + (c - b) * t;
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

enum Gjk {
    /// Cores apart: closest direction `v` (A−B); the simplex holds the barycentric weights.
    Separated(DVec3),
    /// Proven farther apart than the rejection distance.
    Apart(DVec3),
    /// Cores touch or intersect.
    Intersecting,
}

fn gjk(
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
    let mut vv = v.length_squared();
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
            // small duality gap; otherwise the simplex was degenerate: restart from w.
            if vv - vw <= 1e-9 * vv {
                return Gjk::Separated(v);
            }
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
            }
        }
    }
    Gjk::Separated(v)
}

// ---------------------------------------------------------------------------------------------
// Features
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Feat {
    V(u8),
    E(u8),
    F(u8),
}

/// The feature of `poly` spanned by the distinct vertex indices `ids`.
fn feature_of(poly: &ConvexPolyhedron, ids: &[u8]) -> Feat {
    match ids.len() {
        0 => Feat::V(0),
        1 => Feat::V(ids[0]),
        2 => match poly.edge_between(ids[0] as usize, ids[1] as usize) {
            Some(e) => Feat::E(e as u8),
            None => face_with(poly, ids).map_or(Feat::V(ids[0]), Feat::F),
        },
        _ => face_with(poly, ids).map_or(Feat::V(ids[0]), Feat::F),
    }
}

/// The first face around `ids[0]` that holds every vertex of `ids`.
fn face_with(poly: &ConvexPolyhedron, ids: &[u8]) -> Option<u8> {
    let m = ids.iter().fold(0u32, |m, &v| m | (1u32 << v));
    poly.vertex_faces(ids[0] as usize)
        .iter()
        .copied()
        .find(|&f| poly.face_vertex_mask(f as usize) & m == m)
}

fn pair_key(fa: Feat, fb: Feat) -> u32 {
    use FeatureKind as K;
    let (kind, x, y) = match (fa, fb) {
        (Feat::V(x), Feat::F(y)) => (K::VertexFace, x, y),
        (Feat::F(x), Feat::V(y)) => (K::FaceVertex, x, y),
        (Feat::E(x), Feat::E(y)) => (K::EdgeEdge, x, y),
        (Feat::V(x), Feat::E(y)) => (K::VertexEdge, x, y),
        (Feat::E(x), Feat::V(y)) => (K::EdgeVertex, x, y),
        (Feat::V(x), Feat::V(y)) => (K::VertexVertex, x, y),
        (Feat::E(x), Feat::F(y)) => (K::EdgeFace, x, y),
        (Feat::F(x), Feat::E(y)) => (K::FaceEdge, x, y),
        (Feat::F(x), Feat::F(y)) => (K::FaceFace, x, y),
    };
    feature_key(kind, x, y)
}

/// Closest (or deepest) points of the cores, A's frame.
#[derive(Clone, Copy, Debug)]
struct Closest {
    d: f64,
    n: DVec3,
    p: DVec3,
    q: DVec3,
    fa: Feat,
    fb: Feat,
}

fn from_simplex(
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
    let mid = 0.5 * (p + q);
    let p2 = mid + n * (0.5 * d);
    let q2 = mid - n * (0.5 * d);
    Some(Closest {
        d,
        n,
        p: p2,
        q: q2,
        fa: feature_of(a, &ida[..na]),
        fb: feature_of(b, &idb[..nb]),
    })
}

/// Closest points of two segments `p1 + s (q1 − p1)`, `p2 + t (q2 − p2)` (Ericson §5.1.9).
fn segment_segment(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> (DVec3, DVec3, f64, f64) {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.dot(d1);
    let e = d2.dot(d2);
    let f = d2.dot(r);
    let (s, t);
    if a <= 0.0 && e <= 0.0 {
        return (p1, p2, 0.0, 0.0);
    }
    if a <= 0.0 {
        s = 0.0;
        t = ratio(f, e);
    } else {
        let c = d1.dot(r);
        if e <= 0.0 {
            t = 0.0;
            s = ratio(-c, a);
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > 1e-14 * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = ratio(-c, a);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ratio(b - c, a);
            }
            s = s0;
            t = t0;
        }
    }
    (p1 + d1 * s, p2 + d2 * t, s, t)
}

/// Separating-axis test: the minimum-translation axis of intersecting (or barely separated)
/// cores, with the deepest features. Signed distance = −depth.
fn sat(a: &ConvexPolyhedron, b: &ConvexPolyhedron, rel: &Relative<'_>) -> Option<Closest> {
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

/// Outcome of the core distance query in A's frame.
enum Query {
    Contact(Closest),
    Apart(DVec3),
}

fn query(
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

/// Outcome of the warm feature test.
enum Warmed {
    /// The cached features are the closest pair and the bodies touch; with the near-set test.
    Contact(Closest, bool),
    /// The cached features are the closest pair and the bodies are apart (axis in A's frame).
    Apart(DVec3),
}

/// Whether `x` (on the plane of face `f` of `poly`, vertices `vs` in the same frame, normal
/// `nf`) lies in the face (inclusive).
#[inline]
fn in_face(poly: &ConvexPolyhedron, f: usize, vs: &[DVec3], nf: DVec3, x: DVec3) -> bool {
    let fv = poly.face_vertices(f);
    let m = fv.len();
    (0..m).all(|k| {
        let p0 = vs[fv[k] as usize];
        let p1 = vs[fv[if k + 1 == m { 0 } else { k + 1 }] as usize];
        (p1 - p0).cross(x - p0).dot(nf) >= 0.0
    })
}

/// The closest points of the cached feature pair `(fa, fb)` (A's frame), accepted when they
/// are interior to their features and pass GJK's own optimality test: the supporting planes of
/// both cores along the normal are within the duality-gap tolerance of the two points (for
/// convex cores this makes them the closest pair). `None`: the features changed (or touch,
/// or are parallel): the caller runs GJK. The same pass gives the near-set test.
fn feature_warm(
    a: &ConvexPolyhedron,
    b: &ConvexPolyhedron,
    rel: &Relative<'_>,
    fa: Feat,
    fb: Feat,
    reach: f64,
) -> Option<Warmed> {
    let av = a.vertices();
    let bv = rel.bverts();
    let edge = |poly: &ConvexPolyhedron, vs: &[DVec3], e: u8| {
        let ev = poly.edges()[e as usize].vertices;
        (vs[ev[0] as usize], vs[ev[1] as usize])
    };
    // Point `x` against segment `p0 p1`: the interior closest point.
    let on_segment = |x: DVec3, p0: DVec3, p1: DVec3| {
        let ab = p1 - p0;
        let num = (x - p0).dot(ab);
        let den = ab.dot(ab);
        (num > 0.0 && num < den).then(|| p0 + ab * (num / den))
    };
    let (p, q) = match (fa, fb) {
        (Feat::V(i), Feat::F(g)) => {
            let p = av[i as usize];
            let (nb, ob) = rel.bface(b, g as usize);
            let s = nb.dot(p) - ob;
            let q = p - nb * s;
            if !(s > 0.0 && in_face(b, g as usize, bv, nb, q)) {
                return None;
            }
            (p, q)
        }
        (Feat::F(f), Feat::V(j)) => {
            let q = bv[j as usize];
            let na = a.face_normal(f as usize);
            let s = na.dot(q) - a.face_offset(f as usize);
            let p = q - na * s;
            if !(s > 0.0 && in_face(a, f as usize, av, na, p)) {
                return None;
            }
            (p, q)
        }
        (Feat::E(e), Feat::E(h)) => {
            let (a0, a1) = edge(a, av, e);
            let (b0, b1) = edge(b, bv, h);
            let (p, q, s, t) = segment_segment(a0, a1, b0, b1);
            if !(s > 0.0 && s < 1.0 && t > 0.0 && t < 1.0) {
                return None;
            }
            (p, q)
        }
        (Feat::V(i), Feat::E(h)) => {
            let p = av[i as usize];
            let (b0, b1) = edge(b, bv, h);
            (p, on_segment(p, b0, b1)?)
        }
        (Feat::E(e), Feat::V(j)) => {
            let q = bv[j as usize];
            let (a0, a1) = edge(a, av, e);
            (on_segment(q, a0, a1)?, q)
        }
        (Feat::V(i), Feat::V(j)) => (av[i as usize], bv[j as usize]),
        _ => return None,
    };
    let v = p - q;
    let d = v.length();
    if !(d > TOUCH_REL * rel.scale && d.is_finite()) {
        return None;
    }
    let n = v / d;
    // Heights along n: the lowest two of A, the highest two of B.
    let (mut lo, mut lo2) = (f64::INFINITY, f64::INFINITY);
    for x in av {
        let h = x.dot(n);
        if h < lo2 {
            if h < lo {
                lo2 = lo;
                lo = h;
            } else {
                lo2 = h;
            }
        }
    }
    let (mut hi, mut hi2) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for y in bv {
        let h = y.dot(n);
        if h > hi2 {
            if h > hi {
                hi2 = hi;
                hi = h;
            } else {
                hi2 = h;
            }
        }
    }
    // GJK's termination test: the duality gap (the cores' supporting planes along n versus the
    // two points) within the relative tolerance.
    let gap = (n.dot(p) - lo) + (hi - n.dot(q));
    if !(gap <= GJK_REL * d) {
        return None;
    }
    if d >= reach {
        return Some(Warmed::Apart(n));
    }
    // Consistent points, as from the simplex: midway, d apart along n.
    let mid = 0.5 * (p + q);
    let total = reach - d;
    let near = lo2 - lo < total && hi - hi2 < total;
    Some(Warmed::Contact(
        Closest {
            d,
            n,
            p: mid + n * (0.5 * d),
            q: mid - n * (0.5 * d),
            fa,
            fb,
        },
        near,
    ))
}

// ---------------------------------------------------------------------------------------------
// Public API
// ---------------------------------------------------------------------------------------------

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
    if out.position.is_finite() && out.normal.is_finite() && out.overlap.is_finite() {
        Some(out)
    } else {
        None
    }
}

/// Contact manifold of rounded polyhedra A and B (normal from B to A). `cache` is the pair's
/// warm-start data (see [`PairCache`]); `out` is cleared and filled with at most
/// [`MAX_MANIFOLD_POINTS`] points. In [`ManifoldMode::MultiPoint`] the point overlaps sum to the
/// pair overlap `r_A + r_B − core distance` (the single-point value).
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

/// Contact manifold of rounded polyhedron A with the plane (body B; the normal of every point
/// is the plane normal). `out` is cleared and filled with at most [`MAX_MANIFOLD_POINTS`]
/// points; in [`ManifoldMode::MultiPoint`] their overlaps sum to `rounding − core distance`.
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

// ---------------------------------------------------------------------------------------------
// Manifold construction
// ---------------------------------------------------------------------------------------------

/// Appends `cp` unless it has a non-finite field (overflowing input such as a huge or
/// non-unit plane normal) or a zero share (a weight that underflowed or was reduced to zero).
#[inline]
fn push_finite(out: &mut Manifold, cp: ContactPoint) {
    if cp.position.is_finite()
        && cp.normal.is_finite()
        && cp.overlap.is_finite()
        && cp.overlap > 0.0
    {
        let _ = out.push(cp);
    }
}

fn sort_by_feature(out: &mut Manifold) {
    let s = out.as_mut_slice();
    for i in 1..s.len() {
        let mut j = i;
        while j > 0 && s[j - 1].feature > s[j].feature {
            s.swap(j - 1, j);
            j -= 1;
        }
    }
}

/// Most vertices of a clipped contact polygon (two faces of at most 32 vertices each).
const POLY_CAP: usize = 2 * MAX_VERTICES + 4;
const NO_TAG: u8 = u8::MAX;

/// A polygon vertex in the contact plane with its local overlap and a tag.
#[derive(Clone, Copy)]
struct PV {
    p: DVec2,
    delta: f64,
    tag: u8,
}

type PolyBuf = heapless::Vec<PV, POLY_CAP>;
type ShareBuf = heapless::Vec<f64, POLY_CAP>;

/// The part of convex polygon `poly` where the (linear) overlap is positive; the new vertices
/// carry overlap 0 and no tag.
fn positive_part(poly: &[PV], out: &mut PolyBuf) {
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
fn fan_shares(p: &[PV], shares: &mut ShareBuf) -> bool {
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
struct Cand {
    y: DVec2,
    w: f64,
    tag: u32,
}

/// Candidate manifold points, reduced to four.
struct Candidates {
    c: heapless::Vec<Cand, POLY_CAP>,
}

impl Candidates {
    fn new() -> Self {
        Candidates {
            c: heapless::Vec::new(),
        }
    }
    fn push(&mut self, y: DVec2, w: f64, tag: u32) {
        if w > 0.0 {
            let _ = self.c.push(Cand { y, w, tag });
        }
    }
    /// Merges points closer than `tol` into the first of them (coincident clipping vertices,
    /// e.g. a vertex exactly over an edge), adding their weights.
    fn merge_coincident(&mut self, tol: f64) {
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
    fn normalise(&mut self, total: f64) -> bool {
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
    fn reduce(&mut self) {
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
            if corrected.iter().all(|&x| x >= 0.0 && x.is_finite()) {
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

/// A vertex of the clipped contact polygon.
#[derive(Clone, Copy)]
struct CVert {
    s: DVec2,
    /// Feature key of the point.
    key: u32,
    /// What the polygon edge from this vertex to the next lies on: A edge (`< 256`) or
    /// B edge (`256 +`).
    on: u16,
}

type ClipBuf = heapless::Vec<CVert, POLY_CAP>;

/// The shared vertex of two edges of `poly`.
fn common_vertex(poly: &ConvexPolyhedron, e1: usize, e2: usize) -> u8 {
    let a = poly.edges()[e1].vertices;
    let b = poly.edges()[e2].vertices;
    if a[0] == b[0] || a[0] == b[1] {
        a[0]
    } else {
        a[1]
    }
}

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

/// Whether at least two vertices of `vs` are within `total` of the extreme along `sign · n`
/// (otherwise the contact is a point contact).
#[inline(always)]
fn two_near(vs: &[DVec3], n: DVec3, sign: f64, total: f64) -> bool {
    // The smallest two heights (NaN heights are skipped): the second is within `total` of
    // the first exactly when two vertices are.
    let (mut lo, mut lo2) = (f64::INFINITY, f64::INFINITY);
    for v in vs {
        let x = sign * v.dot(n);
        if x < lo2 {
            if x < lo {
                lo2 = lo;
                lo = x;
            } else {
                lo2 = x;
            }
        }
    }
    lo2 - lo < total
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
    if cp.position.is_finite() && cp.normal.is_finite() && cp.overlap.is_finite() {
        let _ = out.push(cp);
    }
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
fn region_manifold(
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

/// The two contact faces of a region contact, projected onto the contact plane.
struct ClipFaces<'f> {
    fa: usize,
    fb: usize,
    la: &'f [DVec2],
    lb: &'f [DVec2],
    fva: &'f [u8],
    fea: &'f [u8],
    fvb: &'f [u8],
    feb: &'f [u8],
    /// Heights of A's and B's face planes above the contact plane at its origin...
    heights: [f64; 2],
    /// ... and their gradients: height = h0 + g · s.
    slopes: [DVec2; 2],
    /// Origin and axes of the contact plane (A's frame).
    frame: [DVec3; 3],
}

/// Clips the two contact faces against each other and shares the overlap among the vertices
/// of the positive-overlap region (see `docs/polyhedra.md`); false when the region is a
/// single point.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn clipped_manifold(
    b: &ConvexPolyhedron,
    rel: &Relative<'_>,
    c: &Closest,
    faces: &ClipFaces<'_>,
    [ra, rb]: [f64; 2],
    reach: f64,
    total: f64,
    out: &mut Manifold,
) -> bool {
    let ClipFaces {
        fa,
        fb,
        la,
        lb,
        fva,
        fea,
        fvb,
        feb,
        heights: [ha0, hb0],
        slopes: [ga, gb],
        frame: [origin, t1, t2],
    } = *faces;
    let n = c.n;
    // Subject: A's face, reversed so that it runs counter-clockwise about n.
    let mut buf0: ClipBuf = heapless::Vec::new();
    let mut buf1: ClipBuf = heapless::Vec::new();
    {
        let m = fva.len();
        for k in 0..m {
            let i = m - 1 - k;
            // The reversed edge from fv[i] to fv[i-1] is A edge fe[i-1].
            let e = fea[if i == 0 { m - 1 } else { i - 1 }];
            let _ = buf0.push(CVert {
                s: la[i],
                key: feature_key(FeatureKind::VertexFace, fva[i], fb as u8),
                on: e as u16,
            });
        }
    }
    // Clip by each edge of B's face (counter-clockwise about n), Sutherland–Hodgman.
    let (mut src, mut dst) = (&mut buf0, &mut buf1);
    {
        let m = fvb.len();
        for k in 0..m {
            if src.is_empty() {
                break;
            }
            dst.clear();
            let c0 = lb[k];
            let c1 = lb[if k + 1 == m { 0 } else { k + 1 }];
            let eb = feb[k];
            let dir = c1 - c0;
            let side = |s: DVec2| dir.perp_dot(s - c0);
            let np = src.len();
            let mut sn = side(src[0].s);
            for i in 0..np {
                let cv = src[i];
                let nx = src[if i + 1 == np { 0 } else { i + 1 }];
                let sc = sn;
                sn = side(nx.s);
                if sc >= 0.0 {
                    let _ = dst.push(cv);
                }
                if (sc >= 0.0) != (sn >= 0.0) {
                    let t = crossing(sc, sn);
                    let key = if cv.on < 256 {
                        feature_key(FeatureKind::EdgeEdge, cv.on as u8, eb)
                    } else {
                        let vb = common_vertex(b, (cv.on - 256) as usize, eb as usize);
                        feature_key(FeatureKind::FaceVertex, fa as u8, vb)
                    };
                    let on = if sc >= 0.0 { 256 + eb as u16 } else { cv.on };
                    let _ = dst.push(CVert {
                        s: cv.s + (nx.s - cv.s) * t,
                        key,
                        on,
                    });
                }
            }
            core::mem::swap(&mut src, &mut dst);
        }
    }
    let poly: &ClipBuf = src;
    if poly.is_empty() {
        return false;
    }
    // Local overlap at each vertex.
    let mut p2: PolyBuf = heapless::Vec::new();
    let mut mids: heapless::Vec<f64, POLY_CAP> = heapless::Vec::new();
    let mut positive = 0;
    for (k, v) in poly.iter().enumerate() {
        let ta = ha0 + ga.dot(v.s);
        let tb = hb0 + gb.dot(v.s);
        let delta = reach - (ta - tb);
        positive += (delta > 0.0) as usize;
        let _ = mids.push(0.5 * (ta + tb));
        let _ = p2.push(PV {
            p: v.s,
            delta,
            tag: k as u8,
        });
    }
    // Only one vertex with positive overlap: a point contact after all (e.g. crossing edges).
    if positive <= 1 {
        return false;
    }
    let mut part: PolyBuf = heapless::Vec::new();
    positive_part(&p2, &mut part);
    let mut shares: ShareBuf = heapless::Vec::new();
    let area_ok = fan_shares(&part, &mut shares);
    let mut cand = Candidates::new();
    for (k, pv) in part.iter().enumerate() {
        if pv.tag == NO_TAG {
            continue;
        }
        let wgt = if area_ok { shares[k] } else { 1.0 };
        cand.push(pv.p, wgt * pv.delta, pv.tag as u32);
    }
    // A region that collapses to one point is the single closest-pair contact (its key names
    // the true feature pair, e.g. vertex–edge, whatever the clipping labels).
    let tol = 1e-8 * (rel.scale + reach);
    cand.merge_coincident(tol);
    if cand.c.len() <= 1 || !cand.normalise(total) {
        return false;
    }
    cand.reduce();
    let key_at_closest = pair_key(c.fa, c.fb);
    // The contact frame in world coordinates, once (one rotation matrix for the four vectors).
    let qm = DMat3::from_quat(rel.qa);
    let nw = qm * n;
    let ow = rel.pa + qm * (origin + n * (0.5 * (rb - ra)));
    let (t1w, t2w) = (qm * t1, qm * t2);
    for k in &cand.c {
        let idx = k.tag as usize;
        let s = k.y;
        // The point at the closest pair (the 2D origin) is named after the closest features:
        // there the clipping labels are decided by rounding (e.g. a vertex exactly over an edge).
        let feature = if s.length_squared() <= tol * tol {
            key_at_closest
        } else {
            poly[idx].key
        };
        let position = ow + t1w * s.x + t2w * s.y + nw * mids[idx];
        let cp = ContactPoint {
            position,
            normal: nw,
            overlap: k.w,
            feature,
        };
        push_finite(out, cp);
    }
    if out.is_empty() {
        return false;
    }
    sort_by_feature(out);
    true
}
