//! Contact geometry: where two bodies (or a body and a wall) touch, along which normal, and
//! by how much they overlap. Geometry knows no forces: the contact law ([`crate::law`]) turns
//! these quantities into forces.
//!
//! Conventions shared by every routine here:
//! - the **normal points from B to A**: a repulsive force on A acts along `+normal`;
//! - `overlap = r_A + r_B − distance(core_A, core_B)` (for spheres the cores are points),
//!   positive when the bodies interpenetrate;
//! - `position` is the contact point, midway between the two surface points along the normal;
//! - `feature` identifies the pair of core features (vertex–face, edge–edge, ...) that produced
//!   the point, so that per-point tangential history can follow it from step to step.

pub mod sphere;

use glam::{DQuat, DVec3};

/// Position and orientation of a rigid body: body-frame point `p` is at
/// `position + rotation * p` in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// World position of the body-frame origin (the body's centre of mass), m.
    pub position: DVec3,
    /// Unit quaternion from body to world frame.
    pub rotation: DQuat,
}

impl Pose {
    /// The identity pose at `position`.
    pub fn at(position: DVec3) -> Self {
        Pose {
            position,
            rotation: DQuat::IDENTITY,
        }
    }
    /// World coordinates of a body-frame point.
    #[inline]
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.position + self.rotation * p
    }
    /// Body-frame coordinates of a world point.
    #[inline]
    pub fn inverse_transform_point(&self, p: DVec3) -> DVec3 {
        self.rotation.conjugate() * (p - self.position)
    }
}

/// An infinite plane `normal · x = offset`. The normal is a unit vector pointing into the
/// half-space where particles are allowed (`normal · x > offset`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal pointing into the particle side.
    pub normal: DVec3,
    /// Signed distance of the plane from the origin along `normal`, m.
    pub offset: f64,
}

impl Plane {
    /// Signed distance of `p` from the plane, positive on the particle side, m.
    #[inline]
    pub fn signed_distance(&self, p: DVec3) -> f64 {
        self.normal.dot(p) - self.offset
    }
}

/// One point of contact between body A and body B.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPoint {
    /// World position of the contact point, m.
    pub position: DVec3,
    /// Unit normal from B towards A.
    pub normal: DVec3,
    /// Overlap (interpenetration depth along the normal), m; positive in contact.
    pub overlap: f64,
    /// Identifier of the pair of core features that produced this point.
    pub feature: u32,
}

/// Most points a manifold holds.
pub const MAX_MANIFOLD_POINTS: usize = 4;

/// The contact points between two bodies, at most [`MAX_MANIFOLD_POINTS`].
pub type Manifold = heapless::Vec<ContactPoint, MAX_MANIFOLD_POINTS>;

/// How a polyhedral contact is represented.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum ManifoldMode {
    /// One point per touching pair, at the largest overlap (Mack et al. 2011).
    SinglePoint = 0,
    /// One point per touching feature pair (vertex–face, edge–edge), so that a resting face or
    /// edge is supported at several points, each with its own tangential history.
    #[default]
    MultiPoint = 1,
}
