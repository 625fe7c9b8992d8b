//! Per-particle records. Kinematic state that the contact loop reads for both bodies of a
//! pair is packed in one record ([`Body`]) so that a pair touches as few cache lines as
//! possible; mass properties and accumulators live in their own arrays.

use glam::DVec3;

/// The shape index of a sphere in [`BodyProps::shape`]. Polyhedra use `1 + index` into the
/// cell's shape table.
pub const SPHERE: u32 = 0;

/// Kinematic state of a particle: exactly two cache lines.
///
/// Between steps `velocity == half_velocity` (and likewise for rotation). During a step's
/// force computation `velocity` holds the velocity *predicted* for the end of the step
/// (`v(t) + a(t) dt`), which the dashpots use, while the spring histories advance with the
/// mid-step velocity `half_velocity` — this keeps both second-order accurate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct Body {
    /// Centre of mass, m. Between neighbour-list builds `x` may leave `[0, L_x)` by up to
    /// half the skin; read positions through the cell's accessors, which wrap them.
    pub position: DVec3,
    /// Sphere radius, or bounding radius of a polyhedron about its centre of mass, m.
    pub radius: f64,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Angular velocity in the world frame, rad/s.
    pub angular_velocity: DVec3,
    /// Mid-step velocity of the current (or last) step, m/s.
    pub half_velocity: DVec3,
    /// Mid-step angular velocity of the current (or last) step, rad/s.
    pub half_angular_velocity: DVec3,
}

impl Body {
    /// A body at rest in the sense of the integrator: both velocity sets equal.
    pub fn new(position: DVec3, radius: f64, velocity: DVec3, angular_velocity: DVec3) -> Self {
        Body {
            position,
            radius,
            velocity,
            angular_velocity,
            half_velocity: velocity,
            half_angular_velocity: angular_velocity,
        }
    }
}

/// Mass properties of a particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct BodyProps {
    /// Mass, kg.
    pub mass: f64,
    /// `1 / mass`, 1/kg.
    pub inv_mass: f64,
    /// Solid volume, m³.
    pub volume: f64,
    /// Principal moments of inertia in the body frame, kg·m².
    pub inertia: DVec3,
    /// Reciprocals of the principal moments, 1/(kg·m²).
    pub inv_inertia: DVec3,
    /// [`SPHERE`] or `1 + shape-table index`.
    pub shape: u32,
}

/// Force and torque accumulated on a particle during a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct Wrench {
    /// Force, N.
    pub force: DVec3,
    /// Torque about the centre of mass, N·m.
    pub torque: DVec3,
}

/// Definition of a sphere to add to a cell (Box2D-style: start from [`SphereDef::default`]
/// and set what you need).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct SphereDef {
    /// Centre, m.
    pub position: DVec3,
    /// Radius, m (> 0).
    pub radius: f64,
    /// Solid density, kg/m³ (> 0).
    pub density: f64,
    /// Initial velocity, m/s.
    pub velocity: DVec3,
    /// Initial angular velocity, rad/s.
    pub angular_velocity: DVec3,
}

impl Default for SphereDef {
    fn default() -> Self {
        SphereDef {
            position: DVec3::ZERO,
            radius: 2.415e-3,
            density: 2600.0,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
        }
    }
}

/// Definition of a rounded polyhedron to add to a cell. Start from
/// [`PolyhedronDef::default`] and set at least `shape` (an id returned by
/// [`crate::ShearCell::add_shape`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct PolyhedronDef {
    /// Shape id (≥ 1).
    pub shape: u32,
    /// Centre of mass, m.
    pub position: DVec3,
    /// Orientation, body to world (normalised on use).
    pub orientation: glam::DQuat,
    /// Solid density, kg/m³ (> 0).
    pub density: f64,
    /// Initial velocity, m/s.
    pub velocity: DVec3,
    /// Initial angular velocity, rad/s.
    pub angular_velocity: DVec3,
}

impl Default for PolyhedronDef {
    fn default() -> Self {
        PolyhedronDef {
            shape: 1,
            position: DVec3::ZERO,
            orientation: glam::DQuat::IDENTITY,
            density: 2600.0,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
        }
    }
}
