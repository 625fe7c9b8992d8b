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
//!
//! One concern per file: this one holds the type and its queries (topology, planes, support);
//! `hull` builds a shape from points (convex hull, topology, body frame), `mass` the exact
//! mass properties and principal axes, `regular` the regular cores and the paper's particles.

mod hull;
mod mass;
mod regular;

pub use regular::{PAPER_ROUNDING, PAPER_TETRA_CORE_CIRCUMRADIUS, paper_octahedron_core_edge_for};

use crate::contact::Pose;
use core::f64::consts::PI;
use glam::{DQuat, DVec3};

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

impl ConvexPolyhedron {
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
    /// Radius of the largest body-origin-centred sphere inside the swept body: the nearest
    /// face plane of the core from the origin plus the rounding (m). The contact scale of
    /// the admissible overlap (a sphere's is its radius).
    #[inline]
    pub fn inscribed_radius(&self) -> f64 {
        let core = self.offsets[..self.nf as usize]
            .iter()
            .fold(f64::INFINITY, |m, &o| m.min(o));
        core.max(0.0) + self.rounding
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
}
