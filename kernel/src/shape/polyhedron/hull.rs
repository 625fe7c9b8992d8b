//! Construction of a rounded polyhedron from points: validation, the convex hull by plane
//! enumeration (every plane through three points with all points on one side is a face),
//! the topology (face loops, edges, adjacency), then the move to the body frame (centroid and
//! principal axes of the swept body) and the derived data.
//!
//! Calls the moments and principal axes of [`super::mass`].

use super::mass::{outer, principal_axes};
use super::{
    BodyFrame, ConvexPolyhedron, Edge, MAX_EDGES, MAX_FACES, MAX_INC, MAX_INPUT_POINTS,
    MAX_VERTICES, Tables,
};
use crate::error::{Error, Result};
use glam::{DMat3, DQuat, DVec3};

/// Coplanarity tolerance, relative to the size of the point set.
const PLANE_TOL: f64 = 1e-10;
/// Points closer than this (relative to the size) are duplicates.
const DUP_TOL: f64 = 1e-9;
/// Triangles of smaller doubled area (relative to size²) do not define face planes: their
/// normal would be less accurate than [`PLANE_TOL`].
const AREA_TOL: f64 = 1e-5;
/// Collinear / coplanar rejection threshold (relative to the size).
const FLAT_TOL: f64 = 1e-9;

impl ConvexPolyhedron {
    /// Builds the rounded polyhedron whose core is the convex hull of `points` (user
    /// coordinates; interior, duplicate and coplanar points are allowed and dropped), swept by a
    /// sphere of radius `rounding` (m, ≥ 0). Coplanar hull triangles are merged into one face.
    ///
    /// Returns the shape in its body frame and the [`BodyFrame`] that maps body to user
    /// coordinates. Tolerances are relative to the size of the point set (its largest distance
    /// from the mean): points within 1e-9 of it are duplicates, points within 1e-10 of a face
    /// plane lie on it.
    ///
    /// # Errors
    /// [`Error::NotFinite`] for a NaN/infinite coordinate or rounding,
    /// [`Error::OutOfRange`] for a negative rounding, [`Error::DegenerateShape`] for fewer than
    /// 4 distinct points, collinear or coplanar input or an ill-conditioned hull,
    /// [`Error::CapacityExceeded`] for more than [`MAX_INPUT_POINTS`] points or a hull with more
    /// than [`MAX_VERTICES`] vertices.
    pub fn from_vertices(points: &[DVec3], rounding: f64) -> Result<(ConvexPolyhedron, BodyFrame)> {
        crate::error::non_negative(rounding, "polyhedron rounding radius")?;
        for p in points {
            crate::error::finite_vec(*p, "polyhedron vertex")?;
        }
        if points.len() < 4 {
            return Err(Error::DegenerateShape(
                "a polyhedron needs at least 4 points",
            ));
        }
        if points.len() > MAX_INPUT_POINTS {
            return Err(Error::CapacityExceeded(
                "polyhedron input points (64 at most)",
            ));
        }
        // Centre on the mean for accuracy.
        let mut mean = DVec3::ZERO;
        for p in points {
            mean += *p;
        }
        mean /= points.len() as f64;
        let mut size = 0.0f64;
        for p in points {
            size = size.max((*p - mean).length());
        }
        if size.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) || !size.is_finite() {
            return Err(Error::DegenerateShape("all polyhedron points coincide"));
        }
        // Distinct points, centred.
        let mut pts = [DVec3::ZERO; MAX_INPUT_POINTS];
        let mut n = 0usize;
        for p in points {
            let q = *p - mean;
            if pts[..n].iter().all(|r| (*r - q).length() > DUP_TOL * size) {
                pts[n] = q;
                n += 1;
            }
        }
        if n < 4 {
            return Err(Error::DegenerateShape(
                "fewer than 4 distinct polyhedron points",
            ));
        }
        let pts = &pts[..n];
        check_full_dimensional(pts, size)?;
        let hull = Hull::build(pts, size)?;
        let mut poly = hull.into_polyhedron(pts, rounding, size)?;
        // Centroid and principal axes of the swept body.
        let m = poly.moments();
        if m.volume.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
            return Err(Error::DegenerateShape("polyhedron has no volume"));
        }
        let c = m.first / m.volume;
        let jc = m.second - outer(c, c) * m.volume;
        let rot = principal_axes(&jc);
        poly.transform(c, rot);
        poly.finish();
        let frame = BodyFrame {
            translation: mean + c,
            rotation: DQuat::from_mat3(&rot).normalize(),
        };
        Ok((poly, frame))
    }

    /// Fills the topology lookups from the face loops and edges.
    fn build_tables(&mut self) {
        let mut t = Tables::EMPTY;
        for (e, ed) in self.edges().iter().enumerate() {
            let [a, b] = ed.vertices;
            t.edge_of[a as usize][b as usize] = e as u8;
            t.edge_of[b as usize][a as usize] = e as u8;
        }
        for (f, m) in t.face_mask.iter_mut().enumerate().take(self.nf as usize) {
            *m = self
                .face_vertices(f)
                .iter()
                .fold(0u32, |m, &v| m | (1u32 << v));
        }
        self.tables = t;
    }

    /// Moves the shape to the frame whose origin is `c` and whose axes are the columns of `rot`.
    fn transform(&mut self, c: DVec3, rot: DMat3) {
        let rt = rot.transpose();
        for v in &mut self.vertices[..self.nv as usize] {
            *v = rt * (*v - c);
        }
        for f in 0..self.nf as usize {
            self.normals[f] = (rt * self.normals[f]).normalize();
        }
    }

    /// Recomputes the derived data (offsets, radius, mass properties, lookups) in the final
    /// frame.
    fn finish(&mut self) {
        self.build_tables();
        for f in 0..self.nf as usize {
            let n = self.normals[f];
            let mut o = f64::NEG_INFINITY;
            for &v in self.face_vertices(f) {
                o = o.max(n.dot(self.vertices[v as usize]));
            }
            self.offsets[f] = o;
        }
        self.core_radius = self
            .vertices()
            .iter()
            .map(|v| v.length())
            .fold(0.0, f64::max);
        let m = self.moments();
        self.volume = m.volume;
        self.core_volume = m.core_volume;
        self.core_area = m.core_area;
        self.mean_curvature = m.mean_curvature;
        let c = m.first / m.volume;
        let jc = m.second - outer(c, c) * m.volume;
        let tr = jc.x_axis.x + jc.y_axis.y + jc.z_axis.z;
        self.inertia_unit = DVec3::new(tr - jc.x_axis.x, tr - jc.y_axis.y, tr - jc.z_axis.z);
    }
}

/// Rejects collinear and coplanar point sets.
fn check_full_dimensional(pts: &[DVec3], size: f64) -> Result<()> {
    let mut i1 = 0;
    let mut best = 0.0;
    for (i, p) in pts.iter().enumerate() {
        let d = (*p - pts[0]).length_squared();
        if d > best {
            best = d;
            i1 = i;
        }
    }
    let axis = (pts[i1] - pts[0]).normalize();
    let mut i2 = 0;
    best = 0.0;
    for (i, p) in pts.iter().enumerate() {
        let d = (*p - pts[0]).reject_from_normalized(axis).length();
        if d > best {
            best = d;
            i2 = i;
        }
    }
    if best <= FLAT_TOL * size {
        return Err(Error::DegenerateShape("polyhedron points are collinear"));
    }
    let nrm = (pts[i1] - pts[0]).cross(pts[i2] - pts[0]).normalize();
    let far = pts
        .iter()
        .map(|p| (*p - pts[0]).dot(nrm).abs())
        .fold(0.0, f64::max);
    if far <= FLAT_TOL * size {
        return Err(Error::DegenerateShape("polyhedron points are coplanar"));
    }
    Ok(())
}

/// Faces found by plane enumeration, as bit masks over the distinct input points.
struct Hull {
    nf: usize,
    normals: [DVec3; 2 * MAX_FACES],
    masks: [u64; 2 * MAX_FACES],
}

impl Hull {
    /// Every plane through three input points with all points on one side (within the
    /// tolerance) is a supporting plane; the points on it form one face.
    fn build(pts: &[DVec3], size: f64) -> Result<Hull> {
        let n = pts.len();
        let eps = PLANE_TOL * size;
        let mut h = Hull {
            nf: 0,
            normals: [DVec3::ZERO; 2 * MAX_FACES],
            masks: [0; 2 * MAX_FACES],
        };
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    let tri = (1u64 << i) | (1u64 << j) | (1u64 << k);
                    if h.masks[..h.nf].iter().any(|m| m & tri == tri) {
                        continue;
                    }
                    let c = (pts[j] - pts[i]).cross(pts[k] - pts[i]);
                    let cl = c.length();
                    if cl <= AREA_TOL * size * size {
                        continue;
                    }
                    let mut nrm = c / cl;
                    let o = nrm.dot(pts[i]);
                    let (mut lo, mut hi) = (0.0f64, 0.0f64);
                    for p in pts {
                        let s = nrm.dot(*p) - o;
                        lo = lo.min(s);
                        hi = hi.max(s);
                    }
                    let sign = if hi <= eps {
                        1.0
                    } else if lo >= -eps {
                        -1.0
                    } else {
                        continue;
                    };
                    nrm *= sign;
                    let mut mask = 0u64;
                    for (m, p) in pts.iter().enumerate() {
                        if (nrm.dot(*p - pts[i])).abs() <= eps {
                            mask |= 1u64 << m;
                        }
                    }
                    // Merge with an existing face sharing three points (tolerance gray zone).
                    if let Some(f) = (0..h.nf).find(|&f| {
                        (h.masks[f] & mask).count_ones() >= 3 && h.normals[f].dot(nrm) > 1.0 - 1e-6
                    }) {
                        h.masks[f] |= mask;
                        continue;
                    }
                    if h.nf == h.masks.len() {
                        return Err(Error::CapacityExceeded("polyhedron faces"));
                    }
                    h.normals[h.nf] = nrm;
                    h.masks[h.nf] = mask;
                    h.nf += 1;
                }
            }
        }
        Ok(h)
    }

    /// Vertices are the points on three or more faces; each face loop is ordered by angle.
    fn into_polyhedron(self, pts: &[DVec3], rounding: f64, size: f64) -> Result<ConvexPolyhedron> {
        let n = pts.len();
        // Vertex classification.
        let mut vid = [u8::MAX; MAX_INPUT_POINTS];
        let mut nv = 0usize;
        let mut vmask = 0u64;
        for (m, slot) in vid.iter_mut().enumerate().take(n) {
            let count = self.masks[..self.nf]
                .iter()
                .filter(|&&k| k & (1u64 << m) != 0)
                .count();
            if count >= 3 {
                if nv == MAX_VERTICES {
                    return Err(Error::CapacityExceeded("polyhedron vertices (32 at most)"));
                }
                *slot = nv as u8;
                vmask |= 1u64 << m;
                nv += 1;
            }
        }
        let mut poly = ConvexPolyhedron {
            rounding,
            nv: nv as u8,
            nf: 0,
            ne: 0,
            vertices: [DVec3::ZERO; MAX_VERTICES],
            normals: [DVec3::ZERO; MAX_FACES],
            offsets: [0.0; MAX_FACES],
            face_start: [0; MAX_FACES + 1],
            face_verts: [0; MAX_INC],
            face_edges: [0; MAX_INC],
            edges: [Edge::default(); MAX_EDGES],
            vert_start: [0; MAX_VERTICES + 1],
            vert_faces: [0; MAX_INC],
            vert_edges: [0; MAX_INC],
            tables: Tables::EMPTY,
            core_radius: 0.0,
            volume: 0.0,
            core_volume: 0.0,
            core_area: 0.0,
            mean_curvature: 0.0,
            inertia_unit: DVec3::ZERO,
        };
        for m in 0..n {
            if vid[m] != u8::MAX {
                poly.vertices[vid[m] as usize] = pts[m];
            }
        }
        let ill = Error::DegenerateShape("ill-conditioned polyhedron hull");
        let mut nf = 0usize;
        let mut inc = 0usize;
        for f in 0..self.nf {
            let mask = self.masks[f] & vmask;
            let count = mask.count_ones() as usize;
            if count < 3 {
                continue;
            }
            if nf == MAX_FACES || inc + count > MAX_INC {
                return Err(ill);
            }
            let nrm = self.normals[f];
            let mut loop_ids = [0u8; MAX_VERTICES];
            let mut angles = [0.0f64; MAX_VERTICES];
            let mut c = DVec3::ZERO;
            let mut k = 0;
            for m in 0..n {
                if mask & (1u64 << m) != 0 {
                    loop_ids[k] = vid[m];
                    c += pts[m];
                    k += 1;
                }
            }
            c /= k as f64;
            let t1 = nrm.any_orthonormal_vector();
            let t2 = nrm.cross(t1);
            for i in 0..k {
                let d = poly.vertices[loop_ids[i] as usize] - c;
                angles[i] = libm::atan2(d.dot(t2), d.dot(t1));
            }
            // Insertion sort by angle: counter-clockwise about the outward normal.
            for i in 1..k {
                let mut j = i;
                while j > 0 && angles[j - 1] > angles[j] {
                    angles.swap(j - 1, j);
                    loop_ids.swap(j - 1, j);
                    j -= 1;
                }
            }
            // Newell normal of the ordered loop.
            let mut newell = DVec3::ZERO;
            for i in 0..k {
                let a = poly.vertices[loop_ids[i] as usize];
                let b = poly.vertices[loop_ids[(i + 1) % k] as usize];
                newell += a.cross(b);
            }
            let newell = newell.normalize_or_zero();
            if newell.dot(nrm) < 0.99 {
                return Err(ill);
            }
            poly.normals[nf] = newell;
            poly.face_start[nf] = inc as u8;
            poly.face_verts[inc..inc + k].copy_from_slice(&loop_ids[..k]);
            inc += k;
            nf += 1;
            poly.face_start[nf] = inc as u8;
        }
        poly.nf = nf as u8;
        // Edges from the face loops; each must be used once in each direction.
        let mut ne = 0usize;
        for f in 0..nf {
            let (s, e) = (poly.face_start[f] as usize, poly.face_start[f + 1] as usize);
            for i in s..e {
                let a = poly.face_verts[i];
                let b = poly.face_verts[if i + 1 == e { s } else { i + 1 }];
                let found = poly.edges[..ne].iter().position(|ed| {
                    (ed.vertices[0] == a && ed.vertices[1] == b)
                        || (ed.vertices[0] == b && ed.vertices[1] == a)
                });
                match found {
                    Some(x) => {
                        let ed = &mut poly.edges[x];
                        if ed.vertices[0] != b || ed.faces[1] != u8::MAX {
                            return Err(ill);
                        }
                        ed.faces[1] = f as u8;
                        poly.face_edges[i] = x as u8;
                    }
                    None => {
                        if ne == MAX_EDGES {
                            return Err(ill);
                        }
                        poly.edges[ne] = Edge {
                            vertices: [a, b],
                            faces: [f as u8, u8::MAX],
                        };
                        poly.face_edges[i] = ne as u8;
                        ne += 1;
                    }
                }
            }
        }
        if poly.edges[..ne].iter().any(|e| e.faces[1] == u8::MAX) {
            return Err(ill);
        }
        poly.ne = ne as u8;
        if nv + nf != ne + 2 {
            return Err(ill);
        }
        // Vertex adjacency.
        let mut at = 0usize;
        for v in 0..nv {
            poly.vert_start[v] = at as u8;
            let mut deg = 0;
            for (x, e) in poly.edges[..ne].iter().enumerate() {
                if e.vertices[0] as usize == v || e.vertices[1] as usize == v {
                    poly.vert_edges[at + deg] = x as u8;
                    deg += 1;
                }
            }
            let mut fdeg = 0;
            for f in 0..nf {
                if poly.face_vertices(f).iter().any(|&x| x as usize == v) {
                    if fdeg == deg {
                        return Err(ill);
                    }
                    poly.vert_faces[at + fdeg] = f as u8;
                    fdeg += 1;
                }
            }
            if deg < 3 || fdeg != deg {
                return Err(ill);
            }
            at += deg;
        }
        poly.vert_start[nv] = at as u8;
        // Convexity: every input point on the inner side of every face plane.
        let tol = 1e-9 * size;
        for f in 0..nf {
            let nrm = poly.normals[f];
            let o = poly
                .face_vertices(f)
                .iter()
                .map(|&v| nrm.dot(poly.vertices[v as usize]))
                .fold(f64::NEG_INFINITY, f64::max);
            let lo = poly
                .face_vertices(f)
                .iter()
                .map(|&v| nrm.dot(poly.vertices[v as usize]))
                .fold(f64::INFINITY, f64::min);
            if o - lo > tol || pts.iter().any(|p| nrm.dot(*p) - o > tol) {
                return Err(ill);
            }
            poly.offsets[f] = o;
        }
        Ok(poly)
    }
}
