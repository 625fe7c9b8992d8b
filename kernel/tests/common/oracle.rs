//! Brute-force reference geometry for rounded polyhedra, independent of the kernel's contact
//! code: distances by exhaustive search over all feature pairs (faces triangulated), the
//! intersection test and penetration depth by the separating-axis theorem over every face
//! normal and edge×edge axis. Slow and simple on purpose.
//!
//! Shared (by `#[path]`) by the kernel integration tests and the workspace's fuzz checks.
#![allow(dead_code)]

use glam::DVec3;
use shearcell_kernel::contact::Pose;
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;

/// A core in world coordinates.
pub struct WorldCore {
    pub verts: Vec<DVec3>,
    pub tris: Vec<[DVec3; 3]>,
    pub edges: Vec<[DVec3; 2]>,
    pub normals: Vec<DVec3>,
}

impl WorldCore {
    pub fn new(p: &ConvexPolyhedron, pose: &Pose) -> Self {
        let verts: Vec<DVec3> = p
            .vertices()
            .iter()
            .map(|v| pose.transform_point(*v))
            .collect();
        let mut tris = Vec::new();
        let mut normals = Vec::new();
        for f in 0..p.face_count() {
            let fv = p.face_vertices(f);
            for k in 1..fv.len() - 1 {
                tris.push([
                    verts[fv[0] as usize],
                    verts[fv[k] as usize],
                    verts[fv[k + 1] as usize],
                ]);
            }
            normals.push(pose.rotation * p.face_normal(f));
        }
        let edges = p
            .edges()
            .iter()
            .map(|e| [verts[e.vertices[0] as usize], verts[e.vertices[1] as usize]])
            .collect();
        WorldCore {
            verts,
            tris,
            edges,
            normals,
        }
    }

    /// A single point (a sphere's centre) as a degenerate core.
    pub fn point(c: DVec3) -> Self {
        WorldCore {
            verts: vec![c],
            tris: vec![],
            edges: vec![],
            normals: vec![],
        }
    }

    pub fn size(&self) -> f64 {
        let c = self.verts.iter().copied().sum::<DVec3>() / self.verts.len() as f64;
        self.verts
            .iter()
            .map(|v| (*v - c).length())
            .fold(0.0, f64::max)
    }
}

/// Closest point of triangle `t` to `p`: the plane projection if it falls inside, else the
/// nearest point of the three edges.
pub fn closest_on_triangle(p: DVec3, t: &[DVec3; 3]) -> DVec3 {
    let n = (t[1] - t[0]).cross(t[2] - t[0]);
    let nn = n.length_squared();
    if nn > 0.0 {
        let x = p - n * ((p - t[0]).dot(n) / nn);
        let inside = (0..3).all(|k| (t[(k + 1) % 3] - t[k]).cross(x - t[k]).dot(n) >= 0.0);
        if inside {
            return x;
        }
    }
    let mut best = t[0];
    for k in 0..3 {
        let x = closest_on_segment(p, t[k], t[(k + 1) % 3]);
        if (x - p).length_squared() < (best - p).length_squared() {
            best = x;
        }
    }
    best
}

pub fn closest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    let l2 = ab.length_squared();
    if l2 == 0.0 {
        return a;
    }
    a + ab * ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
}

/// Closest points of two segments: the interior stationary point when it lies in the unit
/// square, else the best of the four endpoint projections.
pub fn segment_pair(a0: DVec3, a1: DVec3, b0: DVec3, b1: DVec3) -> (DVec3, DVec3) {
    let mut cands: Vec<(DVec3, DVec3)> = vec![
        (a0, closest_on_segment(a0, b0, b1)),
        (a1, closest_on_segment(a1, b0, b1)),
        (closest_on_segment(b0, a0, a1), b0),
        (closest_on_segment(b1, a0, a1), b1),
    ];
    let d1 = a1 - a0;
    let d2 = b1 - b0;
    let r = a0 - b0;
    let (a, b, c, e, f) = (d1.dot(d1), d1.dot(d2), d1.dot(r), d2.dot(d2), d2.dot(r));
    let den = a * e - b * b;
    if den > 1e-12 * a * e {
        let s = (b * f - c * e) / den;
        let t = (a * f - b * c) / den;
        if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t) {
            cands.push((a0 + d1 * s, b0 + d2 * t));
        }
    }
    cands
        .into_iter()
        .min_by(|x, y| {
            (x.0 - x.1)
                .length_squared()
                .total_cmp(&(y.0 - y.1).length_squared())
        })
        .unwrap()
}

/// Exhaustive distance between the boundaries of two cores (closest points on A, on B).
pub fn boundary_distance(a: &WorldCore, b: &WorldCore) -> (f64, DVec3, DVec3) {
    let mut best = (f64::INFINITY, DVec3::ZERO, DVec3::ZERO);
    let mut consider = |pa: DVec3, pb: DVec3| {
        let d = (pa - pb).length();
        if d < best.0 {
            best = (d, pa, pb);
        }
    };
    for v in &a.verts {
        for t in &b.tris {
            consider(*v, closest_on_triangle(*v, t));
        }
        if b.tris.is_empty() {
            for w in &b.verts {
                consider(*v, *w);
            }
        }
    }
    for v in &b.verts {
        for t in &a.tris {
            consider(closest_on_triangle(*v, t), *v);
        }
    }
    for ea in &a.edges {
        for eb in &b.edges {
            let (x, y) = segment_pair(ea[0], ea[1], eb[0], eb[1]);
            consider(x, y);
        }
    }
    best
}

/// Candidate separating axes: face normals of both and all edge×edge directions.
pub fn sat_axes(a: &WorldCore, b: &WorldCore) -> Vec<DVec3> {
    let mut axes: Vec<DVec3> = a.normals.iter().chain(b.normals.iter()).copied().collect();
    for ea in &a.edges {
        for eb in &b.edges {
            let c = (ea[1] - ea[0]).cross(eb[1] - eb[0]);
            if c.length_squared()
                > 1e-12 * (ea[1] - ea[0]).length_squared() * (eb[1] - eb[0]).length_squared()
            {
                axes.push(c.normalize());
            }
        }
    }
    axes
}

fn extent(vs: &[DVec3], u: DVec3) -> (f64, f64) {
    vs.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v.dot(u)), hi.max(v.dot(u)))
        })
}

/// Signed core distance: the exhaustive boundary distance when some axis separates the cores,
/// else minus the smallest overlap over all candidate axes (the penetration depth).
/// Returns (distance, unit normal from B to A).
pub fn signed_distance(a: &WorldCore, b: &WorldCore) -> (f64, DVec3) {
    let axes = sat_axes(a, b);
    let mut max_sep = f64::NEG_INFINITY;
    let mut min_pen = (f64::INFINITY, DVec3::ZERO);
    for u in &axes {
        let (alo, ahi) = extent(&a.verts, *u);
        let (blo, bhi) = extent(&b.verts, *u);
        // A on the + side: separation alo − bhi; A on the − side: blo − ahi.
        max_sep = max_sep.max(alo - bhi).max(blo - ahi);
        if bhi - alo < min_pen.0 {
            min_pen = (bhi - alo, *u);
        }
        if ahi - blo < min_pen.0 {
            min_pen = (ahi - blo, -*u);
        }
    }
    if max_sep > 0.0 || axes.is_empty() {
        let (d, pa, pb) = boundary_distance(a, b);
        (d, (pa - pb) / d)
    } else {
        (-min_pen.0, min_pen.1)
    }
}

/// Distance from `p` to core `c` (0 inside).
pub fn point_distance(p: DVec3, c: &WorldCore) -> f64 {
    let inside = c
        .tris
        .iter()
        .all(|t| (t[1] - t[0]).cross(t[2] - t[0]).dot(p - t[0]) <= 0.0);
    if inside {
        return 0.0;
    }
    c.tris
        .iter()
        .map(|t| (closest_on_triangle(p, t) - p).length())
        .fold(f64::INFINITY, f64::min)
}

/// Signed distance from `p` to core `c` (negative inside: minus the depth below the nearest face).
pub fn point_signed_distance(p: DVec3, c: &WorldCore, poly: &ConvexPolyhedron, pose: &Pose) -> f64 {
    let d = point_distance(p, c);
    if d > 0.0 {
        return d;
    }
    let local = pose.inverse_transform_point(p);
    (0..poly.face_count())
        .map(|f| poly.face_normal(f).dot(local) - poly.face_offset(f))
        .fold(f64::NEG_INFINITY, f64::max)
}
