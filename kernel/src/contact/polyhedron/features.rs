//! The warm closest-feature test and the pair's warm-start data [`PairCache`] (last axis, last
//! GJK simplex, last closest feature pair, and its byte form for snapshots). A pair that
//! touched at the last call first tries its cached feature pair: the closest points of those
//! two features are accepted when they are interior to the features and pass GJK's own
//! duality-gap test, which for convex cores proves them the closest pair.
//!
//! Calls the relative frame ([`super::frame`]), the feature vocabulary ([`super::closest`]) and
//! GJK's tolerance and simplex ([`super::gjk`]).

use super::TOUCH_REL;
use super::closest::{Closest, Feat, in_face, segment_segment};
use super::frame::{Relative, highest_two, lowest_two};
use super::gjk::{GJK_REL, Simplex};
use crate::shape::polyhedron::ConvexPolyhedron;
use glam::DVec3;

/// Warm-start data of one polyhedron pair, kept by the caller in its persistent pair entry and
/// passed at every step (for the same A and B order). `PairCache::default()` (all zero) is cold.
/// Holds the last separating/closest direction in A's body frame, the last GJK simplex
/// (vertex index pairs) and the last closest feature pair. Any content is safe: invalid data
/// is ignored.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct PairCache {
    axis: [f64; 3],
    pub(super) simplex: [[u8; 2]; 4],
    pub(super) len: u8,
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

    #[inline]
    pub(super) fn store(&mut self, axis: DVec3, simplex: &Simplex, touching: bool) {
        self.flags = if touching { IN_CONTACT } else { 0 };
        self.set_axis(axis);
        self.len = simplex.n as u8;
        for k in 0..simplex.n {
            self.simplex[k] = [simplex.v[k].ia, simplex.v[k].ib];
        }
    }

    /// Records the closest features of a contact (after [`Self::store`]).
    #[inline]
    pub(super) fn store_features(&mut self, fa: Feat, fb: Feat) {
        let [ka, ia] = feat_bytes(fa);
        let [kb, ib] = feat_bytes(fb);
        self.features = [ka, ia, kb, ib];
        self.flags |= HAS_FEATURES;
    }

    /// Updates the axis and contact flag, keeping the simplex and features.
    #[inline]
    pub(super) fn store_axis(&mut self, axis: DVec3, touching: bool) {
        self.flags &= HAS_FEATURES;
        if touching {
            self.flags |= IN_CONTACT;
        }
        self.set_axis(axis);
    }

    /// Stores `axis` and sets its flag when it is a unit vector (else keeps the old one, its
    /// flag cleared by the caller).
    #[inline]
    fn set_axis(&mut self, axis: DVec3) {
        if is_unit(axis) {
            self.axis = axis.to_array();
            self.flags |= HAS_AXIS;
        }
    }

    /// The closest features of the last contact, if the pair touched at the last call.
    #[inline]
    pub(super) fn contact_features(
        &self,
        a: &ConvexPolyhedron,
        b: &ConvexPolyhedron,
    ) -> Option<(Feat, Feat)> {
        if self.flags & (IN_CONTACT | HAS_FEATURES) != IN_CONTACT | HAS_FEATURES {
            return None;
        }
        let [ka, ia, kb, ib] = self.features;
        Some((feat_from_bytes(a, ka, ia)?, feat_from_bytes(b, kb, ib)?))
    }
}

/// Outcome of the warm feature test.
pub(super) enum Warmed {
    /// The cached features are the closest pair and the bodies touch; with the near-set test.
    Contact(Closest, bool),
    /// The cached features are the closest pair and the bodies are apart (axis in A's frame).
    Apart(DVec3),
}

/// The closest points of the cached feature pair `(fa, fb)` (A's frame), accepted when they
/// are interior to their features and pass GJK's own optimality test: the supporting planes of
/// both cores along the normal are within the duality-gap tolerance of the two points (for
/// convex cores this makes them the closest pair). `None`: the features changed (or touch,
/// or are parallel): the caller runs GJK. The same pass gives the near-set test.
#[inline]
pub(super) fn feature_warm(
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
    let (lo, lo2) = lowest_two(av.iter().map(|x| x.dot(n)));
    let (hi, hi2) = highest_two(bv.iter().map(|y| y.dot(n)));
    // GJK's termination test: the duality gap (the cores' supporting planes along n versus the
    // two points) within the relative tolerance.
    let gap = (n.dot(p) - lo) + (hi - n.dot(q));
    if !(gap <= GJK_REL * d) {
        return None;
    }
    if d >= reach {
        return Some(Warmed::Apart(n));
    }
    let total = reach - d;
    let near = lo2 - lo < total && hi - hi2 < total;
    // Consistent points, as from the simplex: midway, d apart along n.
    Some(Warmed::Contact(Closest::midway(p, q, d, n, fa, fb), near))
}
