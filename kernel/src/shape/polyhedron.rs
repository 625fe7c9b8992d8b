//! Rounded convex polyhedra (sphero-polyhedra): a convex core polyhedron swept by a sphere of
//! radius `rounding`. The swept body is the set of points within `rounding` of the core.
//!
//! Storage is fixed-capacity (no allocation): at most [`MAX_VERTICES`] core vertices, which by
//! Euler's formula bounds the faces by [`MAX_FACES`] and the edges by [`MAX_EDGES`].
//!
//! Mass properties are exact (closed form): the swept body is the disjoint union of the core,
//! one prism (slab) on each face, one cylindrical wedge on each edge and one spherical sector
//! (cap) at each vertex, and every piece has closed-form volume, first and second moments.
//! See `docs/polyhedra.md`.

use crate::contact::Pose;
use crate::error::{Error, Result};
use core::f64::consts::PI;
use glam::{DMat3, DQuat, DVec3};

/// Most core vertices a polyhedron may have.
pub const MAX_VERTICES: usize = 32;
/// Most faces (a convex polyhedron with `V` vertices has at most `2V − 4`).
pub const MAX_FACES: usize = 2 * MAX_VERTICES - 4;
/// Most edges (at most `3V − 6`).
pub const MAX_EDGES: usize = 3 * MAX_VERTICES - 6;
/// Most input points [`ConvexPolyhedron::from_vertices`] accepts (interior points included).
pub const MAX_INPUT_POINTS: usize = 64;
/// Vertex–face incidences (twice the edges).
const MAX_INC: usize = 2 * MAX_EDGES;

/// Coplanarity tolerance, relative to the size of the point set.
const PLANE_TOL: f64 = 1e-10;
/// Points closer than this (relative to the size) are duplicates.
const DUP_TOL: f64 = 1e-9;
/// Triangles of smaller doubled area (relative to size²) do not define face planes: their
/// normal would be less accurate than [`PLANE_TOL`].
const AREA_TOL: f64 = 1e-5;
/// Collinear / coplanar rejection threshold (relative to the size).
const FLAT_TOL: f64 = 1e-9;

/// An edge of the core: its two end vertices and the two faces that share it. The face
/// `faces[0]` traverses the edge from `vertices[0]` to `vertices[1]` in its counter-clockwise
/// loop (seen from outside); `faces[1]` traverses it the other way.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Edge {
    /// End vertices.
    pub vertices: [u8; 2],
    /// Adjacent faces (`faces[0]` runs `vertices[0] → vertices[1]`).
    pub faces: [u8; 2],
}

/// How user coordinates (those given to [`ConvexPolyhedron::from_vertices`]) map to body
/// coordinates: `p_user = translation + rotation * p_body`. The body origin is the centroid of
/// the swept (rounded) body and the body axes are its principal axes of inertia.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyFrame {
    /// The body origin (swept-body centroid) in user coordinates.
    pub translation: DVec3,
    /// Rotation from body axes to user axes (columns of its matrix: principal axes).
    pub rotation: DQuat,
}

impl BodyFrame {
    /// User coordinates of a body-frame point.
    #[inline]
    pub fn to_user(&self, p_body: DVec3) -> DVec3 {
        self.translation + self.rotation * p_body
    }
    /// Body coordinates of a user-frame point.
    #[inline]
    pub fn to_body(&self, p_user: DVec3) -> DVec3 {
        self.rotation.conjugate() * (p_user - self.translation)
    }
    /// The body pose of a particle whose *user* frame is placed at `user_pose` in the world.
    pub fn body_pose(&self, user_pose: &Pose) -> Pose {
        Pose {
            position: user_pose.transform_point(self.translation),
            rotation: (user_pose.rotation * self.rotation).normalize(),
        }
    }
}

/// A rounded convex polyhedron in its body frame (origin at the swept-body centroid, axes along
/// its principal axes of inertia).
#[derive(Clone, Debug)]
pub struct ConvexPolyhedron {
    rounding: f64,
    nv: u8,
    nf: u8,
    ne: u8,
    vertices: [DVec3; MAX_VERTICES],
    normals: [DVec3; MAX_FACES],
    offsets: [f64; MAX_FACES],
    face_start: [u8; MAX_FACES + 1],
    face_verts: [u8; MAX_INC],
    face_edges: [u8; MAX_INC],
    edges: [Edge; MAX_EDGES],
    vert_start: [u8; MAX_VERTICES + 1],
    vert_faces: [u8; MAX_INC],
    vert_edges: [u8; MAX_INC],
    /// Derived lookup tables of the contact code (topology only).
    tables: Tables,
    core_radius: f64,
    volume: f64,
    core_volume: f64,
    core_area: f64,
    mean_curvature: f64,
    inertia_unit: DVec3,
}

/// Topology lookups for the contact code, derived from the face loops and edges.
#[derive(Clone, Debug)]
struct Tables {
    /// `edge_of[a][b]`: the edge joining vertices `a` and `b`, or `u8::MAX`.
    edge_of: [[u8; MAX_VERTICES]; MAX_VERTICES],
    /// Bit `v` set when vertex `v` is on the face.
    face_mask: [u32; MAX_FACES],
}

impl Tables {
    const EMPTY: Tables = Tables {
        edge_of: [[u8::MAX; MAX_VERTICES]; MAX_VERTICES],
        face_mask: [0; MAX_FACES],
    };
}

/// Zeroth, first and second moments of a body: `∫dV`, `∫x dV`, `∫x xᵀ dV`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Moments {
    pub volume: f64,
    pub first: DVec3,
    pub second: DMat3,
    pub core_volume: f64,
    pub core_area: f64,
    pub mean_curvature: f64,
}

#[inline]
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

#[inline]
fn sym_outer(a: DVec3, b: DVec3) -> DMat3 {
    outer(a, b) + outer(b, a)
}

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

    /// A regular tetrahedron core with circumradius `core_circumradius` (m), rounded by
    /// `rounding` (m). Its body frame is the user frame: vertices at
    /// `(1,1,1), (1,−1,−1), (−1,1,−1), (−1,−1,1)` × `core_circumradius/√3`.
    pub fn tetrahedron(core_circumradius: f64, rounding: f64) -> Result<ConvexPolyhedron> {
        crate::error::positive(core_circumradius, "tetrahedron core circumradius")?;
        let s = core_circumradius / libm::sqrt(3.0);
        let v = [
            DVec3::new(s, s, s),
            DVec3::new(s, -s, -s),
            DVec3::new(-s, s, -s),
            DVec3::new(-s, -s, s),
        ];
        Self::from_vertices(&v, rounding).map(|(p, _)| p)
    }

    /// A regular octahedron core with circumradius `core_circumradius` (m, vertices on the
    /// axes), rounded by `rounding` (m). Core edge = circumradius·√2.
    pub fn octahedron(core_circumradius: f64, rounding: f64) -> Result<ConvexPolyhedron> {
        crate::error::positive(core_circumradius, "octahedron core circumradius")?;
        let a = core_circumradius;
        let v = [
            DVec3::X * a,
            -DVec3::X * a,
            DVec3::Y * a,
            -DVec3::Y * a,
            DVec3::Z * a,
            -DVec3::Z * a,
        ];
        Self::from_vertices(&v, rounding).map(|(p, _)| p)
    }

    /// A cube core of half edge `core_half_edge` (m), axis-aligned, rounded by `rounding` (m).
    pub fn cube(core_half_edge: f64, rounding: f64) -> Result<ConvexPolyhedron> {
        crate::error::positive(core_half_edge, "cube core half edge")?;
        let h = core_half_edge;
        let mut v = [DVec3::ZERO; 8];
        for (i, p) in v.iter_mut().enumerate() {
            *p = DVec3::new(
                if i & 1 == 0 { -h } else { h },
                if i & 2 == 0 { -h } else { h },
                if i & 4 == 0 { -h } else { h },
            );
        }
        Self::from_vertices(&v, rounding).map(|(p, _)| p)
    }

    /// The paper's tetrahedron (Langston, Ai & Yu 2013, Table 1), read as a sharp regular
    /// tetrahedron of circumradius 0.5 cm whose edges and corners are rounded by 0.05 cm inside
    /// its faces: core circumradius [`PAPER_TETRA_CORE_CIRCUMRADIUS`] = 0.35 cm, rounding
    /// [`PAPER_ROUNDING`] = 0.05 cm, volume 0.0590 cm³.
    pub fn paper_tetrahedron() -> ConvexPolyhedron {
        Self::tetrahedron(PAPER_TETRA_CORE_CIRCUMRADIUS, PAPER_ROUNDING)
            .expect("the paper's tetrahedron is a fixed valid shape")
    }

    /// The paper's octahedron: regular, same rounding (0.05 cm) and same volume as
    /// [`Self::paper_tetrahedron`]; its core edge (≈ 0.3817 cm) is solved for here.
    pub fn paper_octahedron() -> ConvexPolyhedron {
        let target = steiner_tetra(PAPER_TETRA_CORE_CIRCUMRADIUS, PAPER_ROUNDING);
        let a = paper_octahedron_core_edge_for(target, PAPER_ROUNDING);
        Self::octahedron(a / libm::sqrt(2.0), PAPER_ROUNDING)
            .expect("the paper's octahedron is a fixed valid shape")
    }

    /// Rounding radius (m).
    #[inline]
    pub fn rounding(&self) -> f64 {
        self.rounding
    }
    /// Radius of the smallest body-origin-centred sphere containing the swept body:
    /// max |vertex| + rounding (m).
    #[inline]
    pub fn bounding_radius(&self) -> f64 {
        self.core_radius + self.rounding
    }
    /// Max |vertex| (m): the core's radius about the body origin.
    #[inline]
    pub fn core_radius(&self) -> f64 {
        self.core_radius
    }
    /// Volume of the swept body (m³), by exact decomposition; equal to Steiner's formula
    /// `V_core + A·r + M·r² + 4/3·π·r³`.
    #[inline]
    pub fn volume(&self) -> f64 {
        self.volume
    }
    /// Volume of the core polyhedron (m³).
    #[inline]
    pub fn core_volume(&self) -> f64 {
        self.core_volume
    }
    /// Surface area of the core polyhedron (m²).
    #[inline]
    pub fn core_area(&self) -> f64 {
        self.core_area
    }
    /// Integrated mean curvature of the core, `M = ½ Σ edge length × exterior dihedral angle` (m).
    #[inline]
    pub fn core_mean_curvature(&self) -> f64 {
        self.mean_curvature
    }
    /// Diameter of the sphere of the same volume (m).
    #[inline]
    pub fn equivalent_sphere_diameter(&self) -> f64 {
        libm::cbrt(6.0 * self.volume / PI)
    }
    /// Mass (kg) at `density` (kg/m³).
    #[inline]
    pub fn mass(&self, density: f64) -> f64 {
        self.volume * density
    }
    /// Principal moments of inertia (kg·m²) about the body axes through the centroid, at
    /// `density` (kg/m³).
    #[inline]
    pub fn principal_inertia(&self, density: f64) -> DVec3 {
        self.inertia_unit * density
    }
    /// Core vertices, body frame (m).
    #[inline]
    pub fn vertices(&self) -> &[DVec3] {
        &self.vertices[..self.nv as usize]
    }
    /// Number of faces.
    #[inline]
    pub fn face_count(&self) -> usize {
        self.nf as usize
    }
    /// Vertex indices of face `f`, counter-clockwise seen from outside.
    #[inline]
    pub fn face_vertices(&self, f: usize) -> &[u8] {
        &self.face_verts[self.face_start[f] as usize..self.face_start[f + 1] as usize]
    }
    /// Edge indices of face `f`: entry `k` joins `face_vertices(f)[k]` to the next one.
    #[inline]
    pub fn face_edges(&self, f: usize) -> &[u8] {
        &self.face_edges[self.face_start[f] as usize..self.face_start[f + 1] as usize]
    }
    /// Outward unit normal of face `f`, body frame.
    #[inline]
    pub fn face_normal(&self, f: usize) -> DVec3 {
        self.normals[f]
    }
    /// Plane offset of face `f`: `normal · x = offset` on the face (m).
    #[inline]
    pub fn face_offset(&self, f: usize) -> f64 {
        self.offsets[f]
    }
    /// Edges of the core.
    #[inline]
    pub fn edges(&self) -> &[Edge] {
        &self.edges[..self.ne as usize]
    }
    /// Faces around vertex `v`.
    #[inline]
    pub fn vertex_faces(&self, v: usize) -> &[u8] {
        &self.vert_faces[self.vert_start[v] as usize..self.vert_start[v + 1] as usize]
    }
    /// Edges at vertex `v`.
    #[inline]
    pub fn vertex_edges(&self, v: usize) -> &[u8] {
        &self.vert_edges[self.vert_start[v] as usize..self.vert_start[v + 1] as usize]
    }
    /// Index of the core vertex furthest along `dir` (the first one on ties).
    #[inline]
    pub fn support_index(&self, dir: DVec3) -> usize {
        let mut best = 0;
        let mut h = self.vertices[0].dot(dir);
        for i in 1..self.nv as usize {
            let d = self.vertices[i].dot(dir);
            if d > h {
                h = d;
                best = i;
            }
        }
        best
    }
    /// Support point of the swept body along `dir` (body frame, `dir` need not be unit):
    /// the furthest core vertex plus `rounding · dir/|dir|`.
    pub fn support(&self, dir: DVec3) -> DVec3 {
        let v = self.vertices[self.support_index(dir)];
        let l = dir.length();
        if l > 0.0 {
            v + dir * (self.rounding / l)
        } else {
            v
        }
    }
    /// Edge index joining vertices `a` and `b`, if any.
    #[inline]
    pub fn edge_between(&self, a: usize, b: usize) -> Option<usize> {
        match self.tables.edge_of.get(a).and_then(|row| row.get(b)) {
            Some(&e) if e != u8::MAX => Some(e as usize),
            _ => None,
        }
    }
    /// Bit mask of the vertices of face `f` (bit `v` for vertex `v`).
    #[inline]
    pub fn face_vertex_mask(&self, f: usize) -> u32 {
        self.tables.face_mask[f]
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

    /// Exact moments of the swept body in its current coordinates.
    pub(crate) fn moments(&self) -> Moments {
        let r = self.rounding;
        let verts = self.vertices();
        let mut vol = 0.0;
        let mut first = DVec3::ZERO;
        let mut second = DMat3::ZERO;
        // Core: fan tetrahedra from the origin.
        let mut core_volume = 0.0;
        let mut core_area = 0.0;
        for f in 0..self.face_count() {
            let fv = self.face_vertices(f);
            let p0 = verts[fv[0] as usize];
            let nrm = self.normals[f];
            let mut area = 0.0;
            let mut pf = DVec3::ZERO;
            let mut qf = DMat3::ZERO;
            for k in 1..fv.len() - 1 {
                let p1 = verts[fv[k] as usize];
                let p2 = verts[fv[k + 1] as usize];
                let v6 = p0.dot(p1.cross(p2));
                let tv = v6 / 6.0;
                let s = p0 + p1 + p2;
                core_volume += tv;
                first += s * (tv / 4.0);
                second +=
                    (outer(p0, p0) + outer(p1, p1) + outer(p2, p2) + outer(s, s)) * (tv / 20.0);
                // Face polygon integrals (for the slab).
                let a = 0.5 * (p1 - p0).cross(p2 - p0).dot(nrm);
                area += a;
                pf += s * (a / 3.0);
                qf += (outer(p0, p0) + outer(p1, p1) + outer(p2, p2) + outer(s, s)) * (a / 12.0);
            }
            core_area += area;
            // Face slab: x = y + t n, t ∈ [0, r].
            vol += area * r;
            first += pf * r + nrm * (area * r * r / 2.0);
            second += qf * r
                + sym_outer(pf, nrm) * (r * r / 2.0)
                + outer(nrm, nrm) * (area * r * r * r / 3.0);
        }
        vol += core_volume;
        // Edge wedges.
        let mut phis = [0.0f64; MAX_EDGES];
        let mut c1s = [DVec3::ZERO; MAX_EDGES];
        let mut mean_curvature = 0.0;
        for (i, e) in self.edges().iter().enumerate() {
            let a = verts[e.vertices[0] as usize];
            let b = verts[e.vertices[1] as usize];
            let d = b - a;
            let l = d.length();
            let u = d / l;
            let e1 = self.normals[e.faces[0] as usize];
            let n2 = self.normals[e.faces[1] as usize];
            let e2 = u.cross(e1);
            let phi = libm::atan2(n2.dot(e2), n2.dot(e1)).max(0.0);
            let (s, c) = (libm::sin(phi), libm::cos(phi));
            let c1 = e1 * s + e2 * (1.0 - c);
            phis[i] = phi;
            c1s[i] = c1;
            mean_curvature += 0.5 * l * phi;
            let s2 = libm::sin(2.0 * phi);
            let c2 = outer(e1, e1) * (phi / 2.0 + s2 / 4.0)
                + outer(e2, e2) * (phi / 2.0 - s2 / 4.0)
                + sym_outer(e1, e2) * (s * s / 2.0);
            let y1 = a * l + u * (l * l / 2.0);
            let y2 =
                outer(a, a) * l + sym_outer(a, u) * (l * l / 2.0) + outer(u, u) * (l * l * l / 3.0);
            let w = phi * r * r / 2.0;
            vol += w * l;
            first += y1 * w + c1 * (l * r * r * r / 3.0);
            second +=
                y2 * w + sym_outer(y1, c1) * (r * r * r / 3.0) + c2 * (l * r * r * r * r / 4.0);
        }
        // Vertex caps.
        for v in 0..self.nv as usize {
            let p = verts[v];
            // Solid angle of the normal cone: 2π − Σ face angles at v.
            let mut omega = 2.0 * PI;
            for &f in self.vertex_faces(v) {
                let fv = self.face_vertices(f as usize);
                let k = fv.iter().position(|&x| x as usize == v).unwrap_or(0);
                let prev = verts[fv[(k + fv.len() - 1) % fv.len()] as usize];
                let next = verts[fv[(k + 1) % fv.len()] as usize];
                let (x, y) = (prev - p, next - p);
                omega -= libm::atan2(x.cross(y).length(), x.dot(y));
            }
            let mut d1 = DVec3::ZERO;
            let mut d2 = DMat3::from_diagonal(DVec3::splat(omega / 3.0));
            for &e in self.vertex_edges(v) {
                let ed = self.edges[e as usize];
                let other = if ed.vertices[0] as usize == v {
                    ed.vertices[1]
                } else {
                    ed.vertices[0]
                };
                let u = (verts[other as usize] - p).normalize();
                d1 -= u * (phis[e as usize] / 2.0);
                d2 -= outer(c1s[e as usize] / 3.0, u);
            }
            let d2 = (d2 + d2.transpose()) * 0.5;
            let w = omega * r * r * r / 3.0;
            vol += w;
            first += p * w + d1 * (r * r * r * r / 4.0);
            second += outer(p, p) * w
                + sym_outer(p, d1) * (r * r * r * r / 4.0)
                + d2 * (r * r * r * r * r / 5.0);
        }
        Moments {
            volume: vol,
            first,
            second,
            core_volume,
            core_area,
            mean_curvature,
        }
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

    /// Full inertia tensor per unit density about the body origin (for tests), m⁵.
    pub fn inertia_tensor_unit_density(&self) -> DMat3 {
        let m = self.moments();
        let c = m.first / m.volume;
        let jc = m.second - outer(c, c) * m.volume;
        let tr = jc.x_axis.x + jc.y_axis.y + jc.z_axis.z;
        DMat3::from_diagonal(DVec3::splat(tr)) - jc
    }

    /// Centroid of the swept body in the body frame (zero up to rounding; for tests).
    pub fn centroid(&self) -> DVec3 {
        let m = self.moments();
        m.first / m.volume
    }
}

/// Core circumradius of the paper's tetrahedron, m (0.35 cm): the sharp 0.5 cm tetrahedron
/// shrunk by the rounding inside its faces (circumradius = 3 × inradius).
pub const PAPER_TETRA_CORE_CIRCUMRADIUS: f64 = 0.005 - 3.0 * PAPER_ROUNDING;
/// The paper's rounding radius, m (0.05 cm).
pub const PAPER_ROUNDING: f64 = 0.0005;

/// Steiner volume of a rounded regular tetrahedron of core circumradius `rc`.
fn steiner_tetra(rc: f64, r: f64) -> f64 {
    let a = rc * libm::sqrt(8.0 / 3.0);
    let v = a * a * a / (6.0 * libm::sqrt(2.0));
    let area = libm::sqrt(3.0) * a * a;
    let phi = PI - libm::acos(1.0 / 3.0);
    let m = 0.5 * 6.0 * a * phi;
    v + area * r + m * r * r + 4.0 / 3.0 * PI * r * r * r
}

/// Steiner volume of a rounded regular octahedron of core edge `a`.
fn steiner_octa(a: f64, r: f64) -> f64 {
    let v = libm::sqrt(2.0) / 3.0 * a * a * a;
    let area = 2.0 * libm::sqrt(3.0) * a * a;
    let phi = PI - libm::acos(-1.0 / 3.0);
    let m = 0.5 * 12.0 * a * phi;
    v + area * r + m * r * r + 4.0 / 3.0 * PI * r * r * r
}

/// Core edge of the regular octahedron of rounding `r` and volume `target` (bisection).
pub fn paper_octahedron_core_edge_for(target: f64, r: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, libm::cbrt(target) * 2.0 + r);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if steiner_octa(mid, r) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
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

/// Rotation whose columns are the principal axes of the symmetric tensor `j` (cyclic Jacobi).
/// A tensor already diagonal to 1e-13 of its trace keeps the identity (isotropic bodies such as
/// the regular tetrahedron keep their construction axes).
fn principal_axes(j: &DMat3) -> DMat3 {
    let mut a = [[0.0f64; 3]; 3];
    for (r, row) in a.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = 0.5 * (j.col(c)[r] + j.col(r)[c]);
        }
    }
    let scale = libm::fabs(a[0][0]) + libm::fabs(a[1][1]) + libm::fabs(a[2][2]);
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..64 {
        let off = libm::fabs(a[0][1]) + libm::fabs(a[0][2]) + libm::fabs(a[1][2]);
        if off <= 1e-13 * scale {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            if libm::fabs(a[p][q]) <= 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (libm::fabs(theta) + libm::sqrt(theta * theta + 1.0));
            let c = 1.0 / libm::sqrt(t * t + 1.0);
            let s = t * c;
            for row in a.iter_mut() {
                let akp = row[p];
                let akq = row[q];
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * rp[k] - s * rq[k];
                a[q][k] = s * rp[k] + c * rq[k];
            }
            for row in v.iter_mut() {
                let vp = row[p];
                let vq = row[q];
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    // v[row][col]: columns are eigenvectors.
    DMat3::from_cols(
        DVec3::new(v[0][0], v[1][0], v[2][0]),
        DVec3::new(v[0][1], v[1][1], v[2][1]),
        DVec3::new(v[0][2], v[1][2], v[2][2]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_topology_and_volume() {
        let c = ConvexPolyhedron::cube(1.0, 0.0).unwrap();
        assert_eq!(c.vertices().len(), 8);
        assert_eq!(c.face_count(), 6);
        assert_eq!(c.edges().len(), 12);
        assert!((c.volume() - 8.0).abs() < 1e-12);
        let r = 0.1;
        let c = ConvexPolyhedron::cube(1.0, r).unwrap();
        let steiner =
            8.0 + 24.0 * r + 0.5 * 12.0 * 2.0 * (PI / 2.0) * r * r + 4.0 / 3.0 * PI * r * r * r;
        assert!(
            (c.volume() - steiner).abs() < 1e-12,
            "{} {}",
            c.volume(),
            steiner
        );
    }
}
