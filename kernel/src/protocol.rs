//! The paper's shear-cell protocol (Section 2.2): preparation by normal compression of
//! initially non-contacting particles, an optional load change with friction switched on,
//! then simple shear by opposite tangential motion of the top and bottom walls.
//!
//! The protocol drives a [`ShearCell`] through its public controls only (wall load, wall
//! velocities, contact law); a host can drive a cell by hand the same way.

use crate::cell::ShearCell;
use crate::error::{Error, Result, non_negative, positive};
use crate::law::ContactLaw;
use crate::storage::Storage;
use crate::wall::{WallControl, WallId};
use glam::DVec3;

/// Parameters of the shear-cell protocol. All times are simulated seconds from creation.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct ShearProtocol {
    /// External normal stress on the bottom wall during preparation, Pa.
    pub preparation_stress: f64,
    /// External normal stress from `load_change_time` on, Pa.
    pub shear_stress: f64,
    /// Time at which the load changes from preparation to shear value, s.
    pub load_change_time: f64,
    /// Time at which particle (and wall) friction is switched on, s; 0 for friction
    /// throughout.
    pub friction_start_time: f64,
    /// Time at which shear starts, s.
    pub shear_start_time: f64,
    /// Nominal shear rate `γ̇ = (v_bottom − v_top) / gap`, 1/s.
    pub shear_rate: f64,
    /// Initial upward velocity of the bottom wall and of every particle, m/s. The wall keeps
    /// it until its contacts carry the external load, then moves freely under the load.
    pub approach_velocity: f64,
    /// Mass of the bottom wall as a multiple of the total particle mass (0.2 in the paper).
    pub wall_mass_ratio: f64,
    /// The contact law once friction is on. Before `friction_start_time` the same law is used
    /// with particle and wall friction (and rolling resistance) set to zero.
    pub law: ContactLaw,
}

impl ShearProtocol {
    /// Dense preparation: 15 kPa without friction until 2.5 s, then 5 kPa with friction;
    /// shear from 3.0 s at 0.1 s⁻¹.
    pub fn dense() -> Self {
        ShearProtocol {
            preparation_stress: 15.0e3,
            shear_stress: 5.0e3,
            load_change_time: 2.5,
            friction_start_time: 2.5,
            shear_start_time: 3.0,
            shear_rate: 0.1,
            approach_velocity: 0.1,
            wall_mass_ratio: 0.2,
            law: ContactLaw::PAPER,
        }
    }

    /// Loose preparation: 5 kPa with friction throughout; shear from 3.0 s at 0.1 s⁻¹.
    pub fn loose() -> Self {
        ShearProtocol {
            preparation_stress: 5.0e3,
            load_change_time: 0.0,
            friction_start_time: 0.0,
            ..Self::dense()
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        non_negative(self.preparation_stress, "preparation_stress")?;
        non_negative(self.shear_stress, "shear_stress")?;
        non_negative(self.load_change_time, "load_change_time")?;
        non_negative(self.friction_start_time, "friction_start_time")?;
        non_negative(self.shear_start_time, "shear_start_time")?;
        non_negative(self.shear_rate, "shear_rate")?;
        non_negative(self.approach_velocity, "approach_velocity")?;
        positive(self.wall_mass_ratio, "wall_mass_ratio")?;
        self.law.validate()
    }

    /// The law used before friction starts.
    pub fn frictionless_law(&self) -> ContactLaw {
        ContactLaw {
            friction: 0.0,
            wall_friction: 0.0,
            side_wall_friction: 0.0,
            rolling_friction: 0.0,
            ..self.law
        }
    }
}

impl Default for ShearProtocol {
    fn default() -> Self {
        Self::dense()
    }
}

/// Where a protocol run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Stage {
    /// The bottom wall rises at the approach velocity; its contacts do not yet carry the load.
    Approach = 0,
    /// Normal compression under the (preparation or shear) load, no shear.
    Compression = 1,
    /// Simple shear.
    Shear = 2,
}

/// A protocol being applied to a cell, step by step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProtocolRun {
    /// The protocol's parameters.
    pub(crate) protocol: ShearProtocol,
    /// Current stage.
    pub(crate) stage: Stage,
    /// Whether friction has been switched on.
    pub(crate) friction_on: bool,
    /// Mass of the bottom wall, kg.
    pub(crate) wall_mass: f64,
    /// Stress ratio σxx/σzz recorded by the host at shear start (K0), if any.
    pub(crate) k0: Option<f64>,
}

impl ProtocolRun {
    /// A run of the default protocol at its start, driving nothing (the snapshot code sizes
    /// records with it).
    pub(crate) fn placeholder() -> Self {
        ProtocolRun {
            protocol: ShearProtocol::dense(),
            stage: Stage::Approach,
            friction_on: false,
            wall_mass: 1.0,
            k0: None,
        }
    }

    /// Start `protocol` on `cell`, which holds the particles of a sample at rest in its own
    /// frame: gives every particle and the bottom wall the approach velocity and sets the
    /// preparation law. Fails (cell unchanged) on an invalid protocol or an empty cell.
    pub fn start<S: Storage>(protocol: ShearProtocol, cell: &mut ShearCell<S>) -> Result<Self> {
        protocol.validate()?;
        if cell.is_empty() {
            return Err(Error::InvalidState(
                "the protocol needs particles in the cell",
            ));
        }
        let total_mass: f64 = cell.props().iter().map(|p| p.mass).sum();
        let wall_mass = protocol.wall_mass_ratio * total_mass;
        let friction_on = protocol.friction_start_time <= 0.0;
        let law = if friction_on {
            protocol.law
        } else {
            protocol.frictionless_law()
        };
        cell.set_law(law)?;
        let up = DVec3::new(0.0, 0.0, protocol.approach_velocity);
        cell.add_velocity_to_all(up)?;
        cell.set_wall_control(WallId::Bottom, WallControl::Kinematic)?;
        cell.set_wall_velocity(WallId::Bottom, up)?;
        Ok(ProtocolRun {
            protocol,
            stage: Stage::Approach,
            friction_on,
            wall_mass,
            k0: None,
        })
    }

    /// The protocol.
    pub fn protocol(&self) -> &ShearProtocol {
        &self.protocol
    }

    /// Current stage.
    pub fn stage(&self) -> Stage {
        self.stage
    }

    /// Mass of the bottom wall, kg.
    pub fn wall_mass(&self) -> f64 {
        self.wall_mass
    }

    /// External normal stress at time `t`, Pa.
    pub fn stress_at(&self, t: f64) -> f64 {
        if t < self.protocol.load_change_time {
            self.protocol.preparation_stress
        } else {
            self.protocol.shear_stress
        }
    }

    /// Record K0 (σxx/σzz at shear start) once; later calls keep the first value.
    pub fn record_k0(&mut self, k0: f64) {
        if self.k0.is_none() && k0.is_finite() {
            self.k0 = Some(k0);
        }
    }

    /// K0, once recorded.
    pub fn k0(&self) -> Option<f64> {
        self.k0
    }

    /// Apply the protocol's controls for the cell's current time (call before each step).
    pub fn update<S: Storage>(&mut self, cell: &mut ShearCell<S>) -> Result<()> {
        let p = self.protocol;
        let t = cell.time();
        if !self.friction_on && t >= p.friction_start_time {
            cell.set_law(p.law)?;
            self.friction_on = true;
        }
        let area = cell.length_x() * cell.length_y();
        let load = self.stress_at(t) * area;
        if self.stage == Stage::Approach {
            // The particles push the wall along -n: -F.n is what its contacts carry.
            let carried = -cell.wall(WallId::Bottom).force.dot(DVec3::Z);
            if carried >= load {
                self.stage = Stage::Compression;
            }
        }
        if self.stage != Stage::Approach {
            cell.set_wall_control(
                WallId::Bottom,
                WallControl::Load {
                    mass: self.wall_mass,
                    load,
                },
            )?;
        }
        if t >= p.shear_start_time {
            self.stage = Stage::Shear;
            let v = 0.5 * p.shear_rate * cell.gap();
            cell.set_wall_velocity(WallId::Top, DVec3::new(-v, 0.0, 0.0))?;
            cell.set_wall_velocity(WallId::Bottom, DVec3::new(v, 0.0, 0.0))?;
        }
        Ok(())
    }

    /// Apply the controls and advance the cell one step.
    pub fn step<S: Storage>(&mut self, cell: &mut ShearCell<S>) -> Result<()> {
        self.update(cell)?;
        cell.step()
    }
}

// ----- runs of steps (the stepping loop every host shares) -----------------------------------

impl ProtocolRun {
    /// Advance `count` steps under the protocol on `pool` ([`crate::Serial`] for the serial
    /// step; any pool gives the serial bits): before each step [`ProtocolRun::update`] sets
    /// the wall load, friction and shear velocities for the current time.
    ///
    /// Refused before anything changes (no update, `done` 0) when a velocity gradient is
    /// imposed (the protocol drives the walls itself: release it first) or a step cannot be
    /// taken ([`ShearCell::check_time_step`]), so that an update never moves a wall for a
    /// step that will not be taken. A failure during a step leaves the state reached at
    /// detection; [`crate::rve::StepsError::done`] says how many steps were completed.
    pub fn run_steps<S: Storage>(
        &mut self,
        cell: &mut ShearCell<S>,
        count: usize,
        pool: &dyn crate::parallel::ParallelFor,
    ) -> core::result::Result<(), crate::rve::StepsError> {
        if cell.imposed_velocity_gradient().is_some() {
            return Err(crate::rve::StepsError {
                error: Error::InvalidState(
                    "a velocity gradient is imposed: release it before stepping the protocol",
                ),
                done: 0,
                requested: count,
            });
        }
        cell.run_steps_with(count, pool, |cell| self.update(cell))
    }
}
