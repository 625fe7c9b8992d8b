//! Result structs of the C ABI (measurements, wall and protocol state, the cell summary,
//! shape properties, regions) and their conversion from kernel types. An undefined value is
//! NaN with its `*_valid` flag 0.

use crate::defs::{ShearcellCapacity, ShearcellProtocol};
use crate::types::{ShearcellWallControl, opt, row_major, stage_value, vec3};
use shearcell_kernel::measure::Measurement;
use shearcell_kernel::protocol::{ProtocolRun, ShearProtocol};
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
use shearcell_kernel::wall::{Wall, WallControl, WallId};
use shearcell_kernel::{ContactLaw, NormalDamping};

/// Geometry and mass properties of a registered shape, in its body frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellShapeInfo {
    /// Volume of the rounded body, m^3.
    pub volume: f64,
    /// Volume of the core polyhedron, m^3.
    pub core_volume: f64,
    /// Surface area of the core, m^2.
    pub core_area: f64,
    /// Integrated mean curvature of the core, m.
    pub core_mean_curvature: f64,
    /// Rounding radius, m.
    pub rounding: f64,
    /// Largest distance of a core vertex from the body origin, m.
    pub core_radius: f64,
    /// Radius of the smallest origin-centred sphere holding the rounded body, m.
    ///
    /// The particle radius reported by `shearcell_cell_radii`.
    pub bounding_radius: f64,
    /// Diameter of the sphere of the same volume, m.
    pub equivalent_sphere_diameter: f64,
    /// Principal moments of inertia per unit density about the body axes, m^5.
    ///
    /// Multiply by the density for kg m^2; `shearcell_cell_principal_inertias` gives each
    /// particle's.
    pub unit_principal_inertia: [f64; 3],
    /// Core vertices.
    pub vertex_count: usize,
    /// Core faces.
    pub face_count: usize,
    /// Core edges.
    pub edge_count: usize,
}

/// Where a protocol run is.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellProtocolState {
    /// 1 if a protocol drives this cell; 0 and every other field zero otherwise.
    pub active: u32,
    /// A `ShearcellStage` value.
    pub stage: u32,
    /// 1 once K0 has been recorded (`shearcell_cell_protocol_record_k0`).
    pub k0_valid: u32,
    /// K0 = sigma_xx / sigma_zz at shear start (dimensionless); NaN until recorded.
    pub k0: f64,
    /// Mass of the load-controlled bottom wall, kg.
    pub wall_mass: f64,
    /// External normal stress the protocol applies now, Pa.
    pub applied_stress: f64,
    /// The protocol.
    pub protocol: ShearcellProtocol,
}

/// A spherical measurement region.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellRegion {
    /// Centre, m (x is taken modulo the periodic length).
    pub center: [f64; 3],
    /// Radius, m (> 0).
    pub radius: f64,
}

/// State of a wall.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellWallState {
    /// Unit normal, pointing into the particles.
    pub normal: [f64; 3],
    /// Position along the wall's axis, m: z for the bottom and top walls, y for the side walls.
    pub position: f64,
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Force the particles exerted on the wall during the last step, N.
    pub force: [f64; 3],
    /// Tangential displacement since creation, m.
    pub displacement: [f64; 3],
    /// A `ShearcellWallControl` value.
    pub control: u32,
    /// Wall mass, kg (0 for a kinematic wall).
    pub mass: f64,
    /// External force along the normal, N (0 for a kinematic wall).
    pub load: f64,
    /// 1 if the wall exists.
    pub enabled: u32,
}

/// A summary of the cell's state.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellCellInfo {
    /// Particles in the cell.
    pub particles: usize,
    /// The capacities fixed at creation.
    pub capacity: ShearcellCapacity,
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Time step, s (0 while unset: an empty cell with `time_step` 0 in its definition).
    pub time_step: f64,
    /// Largest accepted time step, s (+Inf for an empty cell).
    pub stable_time_step: f64,
    /// Undamped duration of the shortest contact, s (+Inf for an empty cell).
    pub contact_time: f64,
    /// Periodic length in x, m.
    pub length_x: f64,
    /// Distance between the front and back walls, m.
    pub length_y: f64,
    /// Current height of the bottom wall, m.
    pub bottom_z: f64,
    /// Current height of the top wall, m.
    pub top_z: f64,
    /// Gap between the bottom and top walls, m.
    pub gap: f64,
    /// Neighbour-list skin, m.
    pub skin: f64,
    /// Body force per unit mass, m/s^2.
    pub gravity: [f64; 3],
    /// Neighbour-list builds so far.
    pub neighbour_builds: u64,
    /// Particle-particle contacts during the last step.
    pub pair_contacts: usize,
    /// Particle-wall contacts during the last step.
    pub wall_contacts: usize,
    /// Largest overlap over the smaller radius during the last step (dimensionless).
    pub max_overlap_ratio: f64,
    /// 1 if the neighbour lists were rebuilt during the last step.
    pub rebuilt: u32,
    /// Translational plus rotational kinetic energy, J.
    pub kinetic_energy: f64,
    /// 1 while a velocity gradient is imposed (`shearcell_cell_impose_velocity_gradient`).
    pub velocity_gradient_imposed: u32,
    /// 1 if a protocol drives the cell.
    pub protocol_active: u32,
}

/// Everything the paper reads off the cell at one instant, SI units, compression positive.
///
/// An undefined value is NaN and its `*_valid` flag is 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellMeasurement {
    /// Simulated time, s.
    pub time: f64,
    /// Stress tensor (eq. 2), Pa, compression positive, row-major.
    ///
    /// `stress[3*i + j] = -(1/V) sum_k sum_c (x_c - x_k)_i f_j`.
    pub stress: [f64; 9],
    /// Strain-rate tensor (eq. 3), 1/s, compression positive, row-major; NaN when not valid.
    ///
    /// The symmetric part of the least-squares velocity gradient.
    pub strain_rate: [f64; 9],
    /// 1 if the strain-rate fit was well conditioned (>= 4 particles, not coplanar).
    pub strain_rate_valid: u32,
    /// Particles whose centre lies in the region.
    pub particles_in_region: usize,
    /// Solid volume of the particles in the region over its volume.
    pub solid_fraction_region: f64,
    /// Solid volume of all particles over `L_x L_y gap`.
    pub solid_fraction_cell: f64,
    /// Major principal stress direction in x-z, degrees from +x towards +z, in [0, 180).
    ///
    /// NaN when `angle_stress_valid` is 0 (isotropic in x-z).
    pub angle_stress_deg: f64,
    /// 1 if `angle_stress_deg` is defined.
    pub angle_stress_valid: u32,
    /// Major principal strain-rate direction in x-z, degrees; NaN when not valid.
    pub angle_strain_rate_deg: f64,
    /// 1 if `angle_strain_rate_deg` is defined.
    pub angle_strain_rate_valid: u32,
    /// Mean stress `tr(sigma)/3`, Pa.
    pub mean_stress: f64,
    /// `sigma_xx / sigma_zz`; NaN when `ratios_valid` is 0.
    pub ratio_xx_zz: f64,
    /// `sigma_yy / sigma_zz`; NaN when `ratios_valid` is 0.
    pub ratio_yy_zz: f64,
    /// `sym(sigma)_xz / sigma_zz`; NaN when `ratios_valid` is 0.
    pub ratio_xz_zz: f64,
    /// 1 if the three ratios are finite (sigma_zz != 0).
    pub ratios_valid: u32,
    /// Inertial number `I = gamma_dot d sqrt(rho_s / p)` (eq. 1); NaN when not valid.
    ///
    /// Not valid without particles or with a mean stress <= 0.
    pub inertial_number: f64,
    /// 1 if `inertial_number` is defined.
    pub inertial_number_valid: u32,
    /// Nominal shear rate `|v_top,x - v_bottom,x| / gap`, 1/s.
    pub shear_rate: f64,
    /// Normal stress on the top wall (force of the particles / wall area), Pa.
    pub wall_sigma_top: f64,
    /// Normal stress on the bottom wall, Pa.
    pub wall_sigma_bottom: f64,
    /// Shear stress on the top wall, Pa, with the sign of sigma_xz.
    pub wall_tau_top: f64,
    /// Shear stress on the bottom wall, Pa, with the sign of sigma_xz.
    pub wall_tau_bottom: f64,
    /// Particle-particle contacts per particle (each contact counted on both).
    pub contacts_per_particle: f64,
    /// Mean overlap of particle-particle contacts over the pair's mean diameter.
    pub mean_overlap_ratio: f64,
    /// Largest such overlap ratio.
    pub max_overlap_ratio: f64,
    /// Translational plus rotational kinetic energy, J.
    pub kinetic_energy: f64,
    /// Gap between the bottom and top walls, m.
    pub gap: f64,
}

impl ShearcellShapeInfo {
    pub(crate) fn from_kernel(p: &ConvexPolyhedron) -> Self {
        ShearcellShapeInfo {
            volume: p.volume(),
            core_volume: p.core_volume(),
            core_area: p.core_area(),
            core_mean_curvature: p.core_mean_curvature(),
            rounding: p.rounding(),
            core_radius: p.core_radius(),
            bounding_radius: p.bounding_radius(),
            equivalent_sphere_diameter: p.equivalent_sphere_diameter(),
            unit_principal_inertia: p.principal_inertia(1.0).to_array(),
            vertex_count: p.vertices().len(),
            face_count: p.face_count(),
            edge_count: p.edges().len(),
        }
    }
}

impl ShearcellProtocolState {
    pub(crate) fn inactive() -> Self {
        ShearcellProtocolState {
            active: 0,
            stage: 0,
            k0_valid: 0,
            k0: f64::NAN,
            wall_mass: 0.0,
            applied_stress: 0.0,
            protocol: ShearcellProtocol::from_kernel(&ShearProtocol {
                preparation_stress: 0.0,
                shear_stress: 0.0,
                load_change_time: 0.0,
                friction_start_time: 0.0,
                shear_start_time: 0.0,
                shear_rate: 0.0,
                approach_velocity: 0.0,
                wall_mass_ratio: 0.0,
                law: ContactLaw {
                    normal_stiffness: 0.0,
                    tangential_stiffness_ratio: 0.0,
                    damping: NormalDamping::Restitution(0.0),
                    wall_damping: NormalDamping::Restitution(0.0),
                    tangential_damping: 0.0,
                    friction: 0.0,
                    wall_friction: 0.0,
                    side_wall_friction: 0.0,
                    rolling_friction: 0.0,
                    rolling_damping_ratio: 0.0,
                    clip_normal_force: false,
                },
            }),
        }
    }

    pub(crate) fn from_run(run: &ProtocolRun, time: f64) -> Self {
        ShearcellProtocolState {
            active: 1,
            stage: stage_value(run.stage()),
            k0_valid: run.k0().is_some() as u32,
            k0: run.k0().unwrap_or(f64::NAN),
            wall_mass: run.wall_mass(),
            applied_stress: run.stress_at(time),
            protocol: ShearcellProtocol::from_kernel(run.protocol()),
        }
    }
}

impl ShearcellRegion {
    pub(crate) fn to_kernel(self) -> shearcell_kernel::Region {
        shearcell_kernel::Region {
            center: vec3(self.center),
            radius: self.radius,
        }
    }

    pub(crate) fn from_kernel(r: &shearcell_kernel::Region) -> Self {
        ShearcellRegion {
            center: r.center.to_array(),
            radius: r.radius,
        }
    }
}

impl ShearcellWallState {
    pub(crate) fn from_kernel(id: WallId, w: &Wall) -> Self {
        let position = match id {
            WallId::Bottom | WallId::Front => w.plane.offset,
            WallId::Top | WallId::Back => -w.plane.offset,
        };
        let (control, mass, load) = match w.control {
            WallControl::Kinematic => (ShearcellWallControl::Kinematic as u32, 0.0, 0.0),
            WallControl::Load { mass, load } => (ShearcellWallControl::Load as u32, mass, load),
        };
        ShearcellWallState {
            normal: w.plane.normal.to_array(),
            position,
            velocity: w.velocity.to_array(),
            force: w.force.to_array(),
            displacement: w.displacement.to_array(),
            control,
            mass,
            load,
            enabled: w.enabled as u32,
        }
    }
}

impl ShearcellMeasurement {
    pub(crate) fn from_kernel(m: &Measurement) -> Self {
        let (strain_rate, strain_rate_valid) = match m.strain_rate {
            Some(e) => (row_major(&e), 1),
            None => ([f64::NAN; 9], 0),
        };
        let (angle_stress_deg, angle_stress_valid) = opt(m.angle_stress_deg);
        let (angle_strain_rate_deg, angle_strain_rate_valid) = opt(m.angle_strain_rate_deg);
        let ratios = [m.ratio_xx_zz, m.ratio_yy_zz, m.ratio_xz_zz];
        let ratios_ok = ratios.iter().all(|r| r.is_finite());
        let ratio = |r: f64| if ratios_ok { r } else { f64::NAN };
        let (inertial_number, inertial_number_valid) =
            opt(m.inertial_number.is_finite().then_some(m.inertial_number));
        ShearcellMeasurement {
            time: m.time,
            stress: row_major(&m.stress),
            strain_rate,
            strain_rate_valid,
            particles_in_region: m.particles_in_region,
            solid_fraction_region: m.solid_fraction_region,
            solid_fraction_cell: m.solid_fraction_cell,
            angle_stress_deg,
            angle_stress_valid,
            angle_strain_rate_deg,
            angle_strain_rate_valid,
            mean_stress: m.mean_stress,
            ratio_xx_zz: ratio(m.ratio_xx_zz),
            ratio_yy_zz: ratio(m.ratio_yy_zz),
            ratio_xz_zz: ratio(m.ratio_xz_zz),
            ratios_valid: ratios_ok as u32,
            inertial_number,
            inertial_number_valid,
            shear_rate: m.shear_rate,
            wall_sigma_top: m.wall_sigma_top,
            wall_sigma_bottom: m.wall_sigma_bottom,
            wall_tau_top: m.wall_tau_top,
            wall_tau_bottom: m.wall_tau_bottom,
            contacts_per_particle: m.contacts_per_particle,
            mean_overlap_ratio: m.mean_overlap_ratio,
            max_overlap_ratio: m.max_overlap_ratio,
            kinetic_energy: m.kinetic_energy,
            gap: m.gap,
        }
    }
}
