//! The shear cell's walls: frictional planes. The bottom wall can be load-controlled (free
//! along its normal, with a mass, under a constant external force); the others move with
//! prescribed velocities (zero for a fixed wall).

use crate::contact::Plane;
use glam::DVec3;

/// The four walls of a shear cell (x is periodic).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum WallId {
    /// `z = z_bottom`, normal `+z`; the load-controlled wall.
    Bottom = 0,
    /// `z = z_top`, normal `−z`.
    Top = 1,
    /// `y = 0`, normal `+y`.
    Front = 2,
    /// `y = L_y`, normal `−y`.
    Back = 3,
}

/// Number of walls.
pub const WALL_COUNT: usize = 4;

impl WallId {
    /// All walls, in index order.
    pub const ALL: [WallId; WALL_COUNT] =
        [WallId::Bottom, WallId::Top, WallId::Front, WallId::Back];

    /// Wall from its index.
    pub fn from_index(i: usize) -> Option<WallId> {
        Self::ALL.get(i).copied()
    }
}

/// How a wall moves along its normal.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, u8)]
pub enum WallControl {
    /// The wall moves with its prescribed velocity.
    Kinematic,
    /// The wall is free along its normal: `mass · dv_n/dt = load + F_particles · n`,
    /// with `load` (N) pushing the wall into the particles. Its tangential velocity stays
    /// prescribed.
    Load {
        /// Wall mass, kg (> 0).
        mass: f64,
        /// External force along the wall normal, N (≥ 0 compresses the sample).
        load: f64,
    },
}

/// A wall: a plane, its velocity and control, and the force the particles exerted on it
/// during the last step.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Wall {
    /// Current plane; its normal points into the particles.
    pub plane: Plane,
    /// Velocity of the wall, m/s (its normal part is integrated into `plane.offset`). During
    /// a step's force computation, the velocity predicted for the end of the step.
    pub velocity: DVec3,
    /// Mid-step velocity of the current (or last) step, m/s.
    pub half_velocity: DVec3,
    /// Normal control.
    pub control: WallControl,
    /// Whether the wall exists (a disabled wall has no contacts).
    pub enabled: bool,
    /// Force exerted by the particles on the wall during the last step, N.
    pub force: DVec3,
    /// Total tangential displacement of the wall since creation, m (for output).
    pub displacement: DVec3,
}

impl Wall {
    /// A fixed, enabled wall on `plane`.
    pub fn fixed(plane: Plane) -> Self {
        Wall {
            plane,
            velocity: DVec3::ZERO,
            half_velocity: DVec3::ZERO,
            control: WallControl::Kinematic,
            enabled: true,
            force: DVec3::ZERO,
            displacement: DVec3::ZERO,
        }
    }

    /// Velocity of the wall along its normal, m/s.
    #[inline]
    pub fn normal_velocity(&self) -> f64 {
        self.velocity.dot(self.plane.normal)
    }
}
