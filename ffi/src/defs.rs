//! Definition structs of the C ABI (the `*Def`s, the contact law, the capacity, the sample
//! and the protocol) and their checked conversion to kernel types: enum-like fields are
//! checked here, values by the kernel's `validate` (the first bad field named).

use crate::status::FfiResult;
use crate::types::{
    SHEARCELL_MAX_PAIRS, SHEARCELL_MAX_PARTICLES, SHEARCELL_MAX_SHAPES, damping, damping_parts,
    flag, manifold, manifold_value, out_of_range, quat, scenario, scenario_value, vec3,
};
use shearcell_kernel::particle::PolyhedronDef;
use shearcell_kernel::protocol::ShearProtocol;
use shearcell_kernel::scenario::SampleDef;
use shearcell_kernel::{Capacity, CellDef, ContactLaw, SphereDef};

/// Contact law and materials (Table 1 of the paper by default; see `shearcell_contact_law_paper`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellContactLaw {
    /// Normal spring stiffness `k_n`, N/m (> 0), for particle-particle and particle-wall contacts.
    pub normal_stiffness: f64,
    /// Tangential stiffness as a fraction of `k_n` (>= 0; 2/7 by default).
    pub tangential_stiffness_ratio: f64,
    /// Kind of the particle-particle normal dashpot: a `ShearcellDamping` value.
    pub damping_kind: u32,
    /// Restitution (dimensionless) or rate (1/s), by `damping_kind`.
    pub damping_value: f64,
    /// Kind of the particle-wall normal dashpot: a `ShearcellDamping` value.
    pub wall_damping_kind: u32,
    /// Restitution (dimensionless) or rate (1/s), by `wall_damping_kind`.
    pub wall_damping_value: f64,
    /// Tangential dashpot rate `gamma_t`, 1/s (>= 0; 0 disables it).
    pub tangential_damping: f64,
    /// Coulomb friction coefficient between particles (>= 0).
    pub friction: f64,
    /// Coulomb friction coefficient particle - top/bottom wall (>= 0).
    pub wall_friction: f64,
    /// Coulomb friction coefficient particle - front/back wall (>= 0).
    pub side_wall_friction: f64,
    /// Rolling resistance coefficient `mu_r` (>= 0, dimensionless; 0 disables it).
    pub rolling_friction: f64,
    /// Rolling dashpot as a fraction of critical (>= 0).
    pub rolling_damping_ratio: f64,
    /// 1: the normal force is floored at zero (no attraction); 0: not (LAMMPS gran/hooke/history).
    pub clip_normal_force: u32,
}

/// Definition of an empty cell. Start from `shearcell_cell_def_default`.
///
/// Periodic in x, walls at `z = bottom_z`, `z = top_z`, `y = 0` and `y = length_y`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellCellDef {
    /// Periodic length in x, m (> 0).
    pub length_x: f64,
    /// Distance between the front (y = 0) and back (y = length_y) walls, m (> 0).
    pub length_y: f64,
    /// Initial height of the bottom wall, m.
    pub bottom_z: f64,
    /// Height of the top wall, m (> bottom_z).
    pub top_z: f64,
    /// Contact law.
    pub law: ShearcellContactLaw,
    /// Neighbour-list skin, m (> 0).
    pub skin: f64,
    /// Time step, s (>= 0; 0: 1/25 of the shortest contact duration, re-derived as particles come).
    pub time_step: f64,
    /// Body force per unit mass, m/s^2 (the paper has none).
    pub gravity: [f64; 3],
    /// 1: the front and back walls exist; 0: y is unbounded.
    pub side_walls: u32,
    /// How polyhedral contacts are represented: a `ShearcellManifold` value (default multi point).
    ///
    /// Spheres are unaffected.
    pub manifold: u32,
}

/// How many items of each kind a cell can hold; fixed at creation.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShearcellCapacity {
    /// Particles (1 ..= SHEARCELL_MAX_PARTICLES).
    pub particles: usize,
    /// Sphere-sphere neighbour-list entries (<= SHEARCELL_MAX_PAIRS).
    pub sphere_pairs: usize,
    /// Neighbour-list entries involving a polyhedron (<= SHEARCELL_MAX_PAIRS; 0 refuses polyhedra).
    pub shape_pairs: usize,
    /// Particle-wall candidate entries (<= SHEARCELL_MAX_PAIRS).
    pub wall_contacts: usize,
    /// Spatial bins of the neighbour search (3 ..= SHEARCELL_MAX_PAIRS).
    pub bins: usize,
    /// Shape-table entries (<= SHEARCELL_MAX_SHAPES): distinct polyhedral shapes.
    pub shapes: usize,
}

/// Definition of a sphere to add. Start from `shearcell_sphere_def_default`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellSphereDef {
    /// Centre, m (inside the walls; x is wrapped into [0, length_x)).
    pub position: [f64; 3],
    /// Radius, m (> 0).
    pub radius: f64,
    /// Solid density, kg/m^3 (> 0).
    pub density: f64,
    /// Initial velocity, m/s.
    pub velocity: [f64; 3],
    /// Initial angular velocity, rad/s.
    pub angular_velocity: [f64; 3],
}

/// Definition of a rounded polyhedron to add. Start from `shearcell_polyhedron_def_default`.
///
/// Set at least `shape` (an id from `shearcell_cell_add_regular_shape` or
/// `shearcell_cell_add_convex_shape`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellPolyhedronDef {
    /// Shape id (>= 1; 0 is the sphere and is refused).
    pub shape: u32,
    /// Centre of mass, m (inside the walls; x is wrapped into [0, length_x)).
    pub position: [f64; 3],
    /// Orientation, body to world, quaternion `{x, y, z, w}` (normalised on use; not zero).
    pub orientation: [f64; 4],
    /// Solid density, kg/m^3 (> 0).
    pub density: f64,
    /// Initial velocity, m/s.
    pub velocity: [f64; 3],
    /// Initial angular velocity, rad/s (world frame).
    pub angular_velocity: [f64; 3],
}

/// Where a shape's body frame is in the caller's coordinates: p = translation + rotate(q, p_body).
///
/// The body origin is the centroid of the rounded body and its axes are the principal axes
/// of inertia.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellBodyFrame {
    /// The body origin in the caller's coordinates, m.
    pub translation: [f64; 3],
    /// Rotation from body to caller axes, quaternion `{x, y, z, w}`.
    pub rotation: [f64; 4],
}

/// One of the paper's samples (Section 2.2, Table 1). Start from `shearcell_sample_def_default`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellSampleDef {
    /// A `ShearcellScenario` value.
    pub scenario: u32,
    /// Number of particles (>= 1; 5000 in the paper).
    pub particles: usize,
    /// Cell side `L_x = L_y`, m (0.08 for spheres, 0.085 for the mixture).
    pub cell_length: f64,
    /// Seed of the random placement and size spread.
    pub seed: u64,
    /// Half-width of the uniform diameter spread, a fraction of the mean diameter (in [0, 0.5)).
    pub size_spread: f64,
    /// Solid fraction of the column the particles are created in (in (0, 0.35]).
    pub initial_solid_fraction: f64,
    /// Particle solid density, kg/m^3 (> 0).
    pub density: f64,
    /// Neighbour-list skin as a fraction of the volume-equivalent diameter (> 0).
    pub skin_fraction: f64,
    /// Time step as a fraction of the shortest contact duration (in (0, 0.2]).
    pub time_step_fraction: f64,
    /// Contact law with friction on.
    pub law: ShearcellContactLaw,
}

/// The paper's shear protocol. All times are simulated seconds from creation.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellProtocol {
    /// External normal stress on the bottom wall during preparation, Pa (>= 0; not N).
    pub preparation_stress: f64,
    /// External normal stress from `load_change_time` on, Pa (>= 0; not N).
    pub shear_stress: f64,
    /// Time at which the load changes from the preparation to the shear value, s.
    pub load_change_time: f64,
    /// Time at which particle and wall friction are switched on, s (0: throughout).
    pub friction_start_time: f64,
    /// Time at which shear starts, s.
    pub shear_start_time: f64,
    /// Nominal shear rate `(v_bottom - v_top) / gap`, 1/s (>= 0).
    pub shear_rate: f64,
    /// Initial upward velocity of the bottom wall and of every particle, m/s (>= 0).
    pub approach_velocity: f64,
    /// Mass of the bottom wall as a multiple of the total particle mass (> 0; 0.2).
    pub wall_mass_ratio: f64,
    /// Contact law once friction is on (before: the same without friction and rolling resistance).
    pub law: ShearcellContactLaw,
}

impl ShearcellContactLaw {
    /// The kernel law; enum-like fields checked here, values by the kernel's `validate`.
    pub(crate) fn to_kernel(self) -> FfiResult<ContactLaw> {
        let law = ContactLaw {
            normal_stiffness: self.normal_stiffness,
            tangential_stiffness_ratio: self.tangential_stiffness_ratio,
            damping: damping(self.damping_kind, self.damping_value, "law.damping_kind")?,
            wall_damping: damping(
                self.wall_damping_kind,
                self.wall_damping_value,
                "law.wall_damping_kind",
            )?,
            tangential_damping: self.tangential_damping,
            friction: self.friction,
            wall_friction: self.wall_friction,
            side_wall_friction: self.side_wall_friction,
            rolling_friction: self.rolling_friction,
            rolling_damping_ratio: self.rolling_damping_ratio,
            clip_normal_force: flag(self.clip_normal_force, "law.clip_normal_force")?,
        };
        law.validate()?;
        Ok(law)
    }

    pub(crate) fn from_kernel(law: &ContactLaw) -> Self {
        let (damping_kind, damping_value) = damping_parts(law.damping);
        let (wall_damping_kind, wall_damping_value) = damping_parts(law.wall_damping);
        ShearcellContactLaw {
            normal_stiffness: law.normal_stiffness,
            tangential_stiffness_ratio: law.tangential_stiffness_ratio,
            damping_kind,
            damping_value,
            wall_damping_kind,
            wall_damping_value,
            tangential_damping: law.tangential_damping,
            friction: law.friction,
            wall_friction: law.wall_friction,
            side_wall_friction: law.side_wall_friction,
            rolling_friction: law.rolling_friction,
            rolling_damping_ratio: law.rolling_damping_ratio,
            clip_normal_force: law.clip_normal_force as u32,
        }
    }
}

impl ShearcellCellDef {
    pub(crate) fn to_kernel(self) -> FfiResult<CellDef> {
        let def = CellDef {
            length_x: self.length_x,
            length_y: self.length_y,
            bottom_z: self.bottom_z,
            top_z: self.top_z,
            law: self.law.to_kernel()?,
            skin: self.skin,
            time_step: self.time_step,
            gravity: vec3(self.gravity),
            side_walls: flag(self.side_walls, "def.side_walls")?,
            manifold: manifold(self.manifold)?,
        };
        def.validate()?;
        Ok(def)
    }

    pub(crate) fn from_kernel(def: &CellDef) -> Self {
        ShearcellCellDef {
            length_x: def.length_x,
            length_y: def.length_y,
            bottom_z: def.bottom_z,
            top_z: def.top_z,
            law: ShearcellContactLaw::from_kernel(&def.law),
            skin: def.skin,
            time_step: def.time_step,
            gravity: def.gravity.to_array(),
            side_walls: def.side_walls as u32,
            manifold: manifold_value(def.manifold),
        }
    }
}

impl ShearcellCapacity {
    /// The kernel capacity, every count checked against its limit.
    pub(crate) fn to_kernel(self) -> FfiResult<Capacity> {
        let check = |value: usize, lo: usize, hi: usize, what: &str| -> FfiResult<()> {
            if value < lo || value > hi {
                Err(out_of_range(&format!(
                    "capacity.{what} = {value} is outside {lo} ..= {hi}"
                )))
            } else {
                Ok(())
            }
        };
        check(self.particles, 1, SHEARCELL_MAX_PARTICLES, "particles")?;
        check(self.sphere_pairs, 0, SHEARCELL_MAX_PAIRS, "sphere_pairs")?;
        check(self.shape_pairs, 0, SHEARCELL_MAX_PAIRS, "shape_pairs")?;
        check(self.wall_contacts, 0, SHEARCELL_MAX_PAIRS, "wall_contacts")?;
        check(self.bins, 3, SHEARCELL_MAX_PAIRS, "bins")?;
        check(self.shapes, 0, SHEARCELL_MAX_SHAPES, "shapes")?;
        Ok(Capacity {
            particles: self.particles,
            sphere_pairs: self.sphere_pairs,
            shape_pairs: self.shape_pairs,
            wall_contacts: self.wall_contacts,
            bins: self.bins,
            shapes: self.shapes,
        })
    }

    pub(crate) fn from_kernel(c: &Capacity) -> Self {
        ShearcellCapacity {
            particles: c.particles,
            sphere_pairs: c.sphere_pairs,
            shape_pairs: c.shape_pairs,
            wall_contacts: c.wall_contacts,
            bins: c.bins,
            shapes: c.shapes,
        }
    }
}

impl ShearcellSphereDef {
    pub(crate) fn to_kernel(self) -> SphereDef {
        SphereDef {
            position: vec3(self.position),
            radius: self.radius,
            density: self.density,
            velocity: vec3(self.velocity),
            angular_velocity: vec3(self.angular_velocity),
        }
    }

    pub(crate) fn from_kernel(d: &SphereDef) -> Self {
        ShearcellSphereDef {
            position: d.position.to_array(),
            radius: d.radius,
            density: d.density,
            velocity: d.velocity.to_array(),
            angular_velocity: d.angular_velocity.to_array(),
        }
    }
}

impl ShearcellPolyhedronDef {
    pub(crate) fn to_kernel(self) -> PolyhedronDef {
        PolyhedronDef {
            shape: self.shape,
            position: vec3(self.position),
            orientation: quat(self.orientation),
            density: self.density,
            velocity: vec3(self.velocity),
            angular_velocity: vec3(self.angular_velocity),
        }
    }

    pub(crate) fn from_kernel(d: &PolyhedronDef) -> Self {
        ShearcellPolyhedronDef {
            shape: d.shape,
            position: d.position.to_array(),
            orientation: d.orientation.to_array(),
            density: d.density,
            velocity: d.velocity.to_array(),
            angular_velocity: d.angular_velocity.to_array(),
        }
    }
}

impl ShearcellSampleDef {
    pub(crate) fn to_kernel(self) -> FfiResult<SampleDef> {
        let def = SampleDef {
            scenario: scenario(self.scenario)?,
            particles: self.particles,
            cell_length: self.cell_length,
            seed: self.seed,
            size_spread: self.size_spread,
            initial_solid_fraction: self.initial_solid_fraction,
            density: self.density,
            skin_fraction: self.skin_fraction,
            time_step_fraction: self.time_step_fraction,
            law: self.law.to_kernel()?,
        };
        if def.particles > SHEARCELL_MAX_PARTICLES {
            return Err(out_of_range(&format!(
                "sample.particles = {} exceeds SHEARCELL_MAX_PARTICLES ({SHEARCELL_MAX_PARTICLES})",
                def.particles
            )));
        }
        def.validate()?;
        Ok(def)
    }

    pub(crate) fn from_kernel(d: &SampleDef) -> Self {
        ShearcellSampleDef {
            scenario: scenario_value(d.scenario),
            particles: d.particles,
            cell_length: d.cell_length,
            seed: d.seed,
            size_spread: d.size_spread,
            initial_solid_fraction: d.initial_solid_fraction,
            density: d.density,
            skin_fraction: d.skin_fraction,
            time_step_fraction: d.time_step_fraction,
            law: ShearcellContactLaw::from_kernel(&d.law),
        }
    }
}

impl ShearcellProtocol {
    pub(crate) fn to_kernel(self) -> FfiResult<ShearProtocol> {
        let p = ShearProtocol {
            preparation_stress: self.preparation_stress,
            shear_stress: self.shear_stress,
            load_change_time: self.load_change_time,
            friction_start_time: self.friction_start_time,
            shear_start_time: self.shear_start_time,
            shear_rate: self.shear_rate,
            approach_velocity: self.approach_velocity,
            wall_mass_ratio: self.wall_mass_ratio,
            law: self.law.to_kernel()?,
        };
        p.validate()?;
        Ok(p)
    }

    pub(crate) fn from_kernel(p: &ShearProtocol) -> Self {
        ShearcellProtocol {
            preparation_stress: p.preparation_stress,
            shear_stress: p.shear_stress,
            load_change_time: p.load_change_time,
            friction_start_time: p.friction_start_time,
            shear_start_time: p.shear_start_time,
            shear_rate: p.shear_rate,
            approach_velocity: p.approach_velocity,
            wall_mass_ratio: p.wall_mass_ratio,
            law: ShearcellContactLaw::from_kernel(&p.law),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::status::ShearcellStatus;
    use crate::types::{ShearcellManifold, manifold_value};
    use shearcell_kernel::contact::ManifoldMode;

    #[test]
    fn laws_round_trip() {
        for law in [ContactLaw::PAPER, ContactLaw::PEER_SCENE] {
            let c = ShearcellContactLaw::from_kernel(&law);
            assert_eq!(c.to_kernel().unwrap(), law);
        }
    }

    #[test]
    fn cell_defs_round_trip_with_both_manifold_modes() {
        for mode in [ManifoldMode::SinglePoint, ManifoldMode::MultiPoint] {
            let def = CellDef {
                manifold: mode,
                ..CellDef::default()
            };
            let c = ShearcellCellDef::from_kernel(&def);
            assert_eq!(c.manifold, manifold_value(mode));
            assert_eq!(c.to_kernel().unwrap(), def);
        }
        let c = ShearcellCellDef::from_kernel(&CellDef::default());
        assert_eq!(c.manifold, ShearcellManifold::MultiPoint as u32);
        let bad = ShearcellCellDef { manifold: 2, ..c };
        assert_eq!(
            bad.to_kernel().unwrap_err().status,
            ShearcellStatus::OutOfRange
        );
    }
}
