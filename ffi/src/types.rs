//! `#[repr(C)]` definition and result structs owned by the C ABI, and their conversion to
//! and from kernel types. Every field that a host writes is a plain number (`double`,
//! `uint32_t`, `uint64_t`, `size_t`): any bit pattern is a valid value, and enum-like fields
//! are checked here rather than trusted.
//!
//! Matrices are 9 doubles in **row-major** order: `m[3*i + j]` is the entry of row `i`,
//! column `j` (0 = x, 1 = y, 2 = z). Vectors are 3 doubles `{x, y, z}`.

use crate::status::{Failure, FfiResult, ShearcellStatus};
use core::ffi::c_char;
use shearcell_kernel::contact::ManifoldMode;
use shearcell_kernel::measure::Measurement;
use shearcell_kernel::particle::PolyhedronDef;
use shearcell_kernel::protocol::{ProtocolRun, ShearProtocol, Stage};
use shearcell_kernel::scenario::{SampleDef, Scenario};
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
use shearcell_kernel::wall::{Wall, WallControl, WallId};
use shearcell_kernel::{
    Capacity, CellDef, ContactLaw, DMat3, DQuat, DVec3, NormalDamping, SphereDef,
};

/// Bytes in a `ShearcellMessage` (including the terminating NUL).
pub const SHEARCELL_MESSAGE_CAPACITY: usize = 256;

/// The shape id of a sphere (`shearcell_cell_shape_ids`). Polyhedra get `1 + index` into
/// the cell's shape table (the id `shearcell_cell_add_*_shape` returns).
pub const SHEARCELL_SHAPE_SPHERE: u32 = 0;

/// Largest particle capacity a cell accepts (2^26).
pub const SHEARCELL_MAX_PARTICLES: usize = 67108864;

/// Largest capacity of each neighbour or contact store (`sphere_pairs`, `shape_pairs`,
/// `wall_contacts`, `bins`): 2^31.
pub const SHEARCELL_MAX_PAIRS: usize = 2147483648;

/// Largest shape-table capacity (2^16).
pub const SHEARCELL_MAX_SHAPES: usize = 65536;

/// Most steps one call of `shearcell_cell_step`, `shearcell_cell_protocol_step` or
/// `shearcell_cell_apply_strain_increment` takes (a negative count cast to `size_t` lands
/// above it and is refused): 2^31 - 1.
pub const SHEARCELL_MAX_STEPS_PER_CALL: usize = 2147483647;

/// The four walls of the cell (values of the `wall` arguments).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShearcellWall {
    /// `z = z_bottom`, normal `+z`: the load-controlled wall of the paper's protocol.
    Bottom = 0,
    /// `z = z_top`, normal `-z`.
    Top = 1,
    /// `y = 0`, normal `+y`.
    Front = 2,
    /// `y = L_y`, normal `-y`.
    Back = 3,
}

/// How a wall moves along its normal (`ShearcellWallState.control`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShearcellWallControl {
    /// The wall moves with its prescribed velocity.
    Kinematic = 0,
    /// The wall is free along its normal under a constant external force (`load`, N) with a
    /// mass (`mass`, kg); its tangential velocity stays prescribed.
    Load = 1,
}

/// How the normal dashpot is specified (`ShearcellContactLaw.damping_kind`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShearcellDamping {
    /// `damping_value` is a coefficient of restitution in (0, 1] that every pair attains
    /// (above e^-2 when `clip_normal_force` is 1).
    Restitution = 0,
    /// `damping_value` is a rate `gamma_n` in 1/s: dashpot `c = m_eff * gamma_n`.
    Rate = 1,
}

/// The paper's four samples (`ShearcellSampleDef.scenario`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShearcellScenario {
    /// All spheres, dense preparation.
    SpheresDense = 0,
    /// All spheres, loose preparation.
    SpheresLoose = 1,
    /// Equal numbers of tetrahedra, octahedra and spheres, dense preparation.
    MixDense = 2,
    /// The mixture, loose preparation.
    MixLoose = 3,
}

/// How contacts involving a polyhedron are represented (`ShearcellCellDef.manifold`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShearcellManifold {
    /// One point per touching pair, at the largest overlap.
    SinglePoint = 0,
    /// One point per touching feature pair (vertex-face, edge-edge), each with its own
    /// tangential history: a resting face or edge is supported at several points (the
    /// kernel's default).
    MultiPoint = 1,
}

/// The built-in rounded regular shapes (`shearcell_cell_add_regular_shape`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShearcellShapeKind {
    /// Regular tetrahedron; `core_size` is the core circumradius, m.
    Tetrahedron = 0,
    /// Regular octahedron (vertices on the axes); `core_size` is the core circumradius, m.
    Octahedron = 1,
    /// Axis-aligned cube; `core_size` is the core **half edge**, m (the kernel's parameter;
    /// the circumradius is `sqrt(3)` times it).
    Cube = 2,
}

/// Stage of a protocol run (`ShearcellProtocolState.stage`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShearcellStage {
    /// The bottom wall rises at the approach velocity; it does not yet carry the load.
    Approach = 0,
    /// Normal compression under the load, no shear.
    Compression = 1,
    /// Simple shear.
    Shear = 2,
}

/// A message for calls that fail before a handle exists (`shearcell_cell_create*`):
/// NUL-terminated ASCII text, empty on success.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct ShearcellMessage {
    /// The message, NUL-terminated (truncated to fit).
    pub text: [c_char; SHEARCELL_MESSAGE_CAPACITY],
}

/// Library version.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShearcellVersion {
    /// Major version.
    pub major: u32,
    /// Minor version.
    pub minor: u32,
    /// Patch version.
    pub patch: u32,
    /// Version of the kernel's snapshot format (inside a C-ABI snapshot).
    pub kernel_snapshot_format: u32,
    /// Version of the C-ABI snapshot framing written by `shearcell_cell_write_snapshot`.
    pub snapshot_format: u32,
}

/// Contact law and materials (Table 1 of the paper by default; see
/// `shearcell_contact_law_paper`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellContactLaw {
    /// Normal spring stiffness `k_n`, N/m (> 0), for particle-particle and particle-wall
    /// contacts.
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
    /// 1: the normal force is floored at zero (no attraction); 0: it is not (LAMMPS
    /// `gran/hooke/history`).
    pub clip_normal_force: u32,
}

/// Definition of an empty cell: periodic in x, walls at `z = bottom_z`, `z = top_z`,
/// `y = 0` and `y = length_y`. Start from `shearcell_cell_def_default`.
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
    /// Time step, s (>= 0); 0 picks 1/25 of the shortest contact duration whenever
    /// particles are added.
    pub time_step: f64,
    /// Body force per unit mass, m/s^2 (the paper has none).
    pub gravity: [f64; 3],
    /// 1: the front and back walls exist; 0: y is unbounded.
    pub side_walls: u32,
    /// How polyhedral contacts are represented: a `ShearcellManifold` value
    /// (`SHEARCELL_MANIFOLD_MULTI_POINT` by default). Spheres are unaffected.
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
    /// Neighbour-list entries involving a polyhedron (<= SHEARCELL_MAX_PAIRS; 0 refuses
    /// polyhedra).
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

/// Most points `shearcell_cell_add_convex_shape` accepts (interior points included).
pub const SHEARCELL_MAX_SHAPE_POINTS: usize = 64;

/// Most core vertices a polyhedron may have (after the convex hull).
pub const SHEARCELL_MAX_SHAPE_VERTICES: usize = 32;

const _: () = assert!(
    SHEARCELL_MAX_SHAPE_POINTS == shearcell_kernel::shape::polyhedron::MAX_INPUT_POINTS
        && SHEARCELL_MAX_SHAPE_VERTICES == shearcell_kernel::shape::polyhedron::MAX_VERTICES
);

/// Definition of a rounded polyhedron to add. Start from `shearcell_polyhedron_def_default`
/// and set at least `shape` (an id from `shearcell_cell_add_regular_shape` or
/// `shearcell_cell_add_convex_shape`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellPolyhedronDef {
    /// Shape id (>= 1; 0 is the sphere and is refused).
    pub shape: u32,
    /// Centre of mass, m (inside the walls; x is wrapped into [0, length_x)).
    pub position: [f64; 3],
    /// Orientation, body to world, as a quaternion `{x, y, z, w}` (w scalar); normalised on
    /// use, must not be zero.
    pub orientation: [f64; 4],
    /// Solid density, kg/m^3 (> 0).
    pub density: f64,
    /// Initial velocity, m/s.
    pub velocity: [f64; 3],
    /// Initial angular velocity, rad/s (world frame).
    pub angular_velocity: [f64; 3],
}

/// How the caller's coordinates of a convex core map to the shape's body frame:
/// `p_user = translation + rotate(rotation, p_body)`. The body origin is the centroid of the
/// rounded body and its axes are the principal axes of inertia.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellBodyFrame {
    /// The body origin in the caller's coordinates, m.
    pub translation: [f64; 3],
    /// Rotation from body to caller axes, quaternion `{x, y, z, w}`.
    pub rotation: [f64; 4],
}

/// Geometry and mass properties of a registered shape (`shearcell_cell_shape_info`), in its
/// body frame.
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
    /// Radius of the smallest origin-centred sphere holding the rounded body, m (the
    /// particle radius reported by `shearcell_cell_radii`).
    pub bounding_radius: f64,
    /// Diameter of the sphere of the same volume, m.
    pub equivalent_sphere_diameter: f64,
    /// Principal moments of inertia per unit density about the body axes, m^5 (multiply by
    /// the density for kg m^2; `shearcell_cell_principal_inertias` gives each particle's).
    pub unit_principal_inertia: [f64; 3],
    /// Core vertices.
    pub vertex_count: usize,
    /// Core faces.
    pub face_count: usize,
    /// Core edges.
    pub edge_count: usize,
}

/// One of the paper's samples (Section 2.2, Table 1). Start from
/// `shearcell_sample_def_default`.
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
    /// Half-width of the uniform diameter spread of the spheres, as a fraction of the mean
    /// diameter (in [0, 0.5); 0.05 by default).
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
    /// External normal stress on the bottom wall during preparation, Pa (>= 0).
    pub preparation_stress: f64,
    /// External normal stress from `load_change_time` on, Pa (>= 0).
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
    /// Contact law once friction is on (before, the same law without friction and rolling
    /// resistance).
    pub law: ShearcellContactLaw,
}

/// Where a protocol run is.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellProtocolState {
    /// 1 if a protocol drives this cell (`shearcell_cell_protocol_step` is allowed), else 0
    /// and every other field is zero.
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
    /// Position of the wall along its axis, m: z for the bottom and top walls, y for the
    /// front and back walls.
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

/// Everything the paper reads off the cell at one instant. SI units; stresses and strain
/// rates **compression positive**. An undefined value is NaN and its `*_valid` flag is 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellMeasurement {
    /// Simulated time, s.
    pub time: f64,
    /// Stress tensor (eq. 2), Pa, compression positive, row-major:
    /// `stress[3*i + j] = -(1/V) sum_k sum_c (x_c - x_k)_i f_j`.
    pub stress: [f64; 9],
    /// Strain-rate tensor (eq. 3, symmetric part of the least-squares velocity gradient),
    /// 1/s, compression positive, row-major; NaN when `strain_rate_valid` is 0.
    pub strain_rate: [f64; 9],
    /// 1 if the strain-rate fit was well conditioned (>= 4 particles, not coplanar).
    pub strain_rate_valid: u32,
    /// Particles whose centre lies in the region.
    pub particles_in_region: usize,
    /// Solid volume of the particles in the region over its volume.
    pub solid_fraction_region: f64,
    /// Solid volume of all particles over `L_x L_y gap`.
    pub solid_fraction_cell: f64,
    /// Major principal stress direction in the x-z plane, degrees from +x towards +z, in
    /// [0, 180); NaN when `angle_stress_valid` is 0 (isotropic in x-z).
    pub angle_stress_deg: f64,
    /// 1 if `angle_stress_deg` is defined.
    pub angle_stress_valid: u32,
    /// Major principal strain-rate direction in the x-z plane, degrees; NaN when
    /// `angle_strain_rate_valid` is 0.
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
    /// Inertial number `I = gamma_dot d sqrt(rho_s / p)` (eq. 1, dimensionless); NaN when
    /// `inertial_number_valid` is 0 (no particles or mean stress <= 0).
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

// ----- helpers -----------------------------------------------------------------------------

fn out_of_range(what: &str) -> Failure {
    Failure::new(ShearcellStatus::OutOfRange, what.to_string())
}

/// A 0/1 flag.
pub(crate) fn flag(value: u32, what: &str) -> FfiResult<bool> {
    match value {
        0 => Ok(false),
        1 => Ok(true),
        _ => Err(out_of_range(&format!("{what} must be 0 or 1, got {value}"))),
    }
}

pub(crate) fn vec3(v: [f64; 3]) -> DVec3 {
    DVec3::from_array(v)
}

/// A matrix from 9 row-major doubles.
pub(crate) fn mat3_row_major(m: &[f64; 9]) -> DMat3 {
    DMat3::from_cols_array(m).transpose()
}

/// 9 row-major doubles from a matrix.
pub(crate) fn row_major(m: &DMat3) -> [f64; 9] {
    m.transpose().to_cols_array()
}

pub(crate) fn wall_id(wall: u32) -> FfiResult<WallId> {
    WallId::from_index(wall as usize).ok_or_else(|| {
        out_of_range(&format!(
            "wall {wall} is not a ShearcellWall (0 = bottom, 1 = top, 2 = front, 3 = back)"
        ))
    })
}

pub(crate) fn scenario(value: u32) -> FfiResult<Scenario> {
    Ok(match value {
        0 => Scenario::SpheresDense,
        1 => Scenario::SpheresLoose,
        2 => Scenario::MixDense,
        3 => Scenario::MixLoose,
        _ => {
            return Err(out_of_range(&format!(
                "scenario {value} is not a ShearcellScenario (0 ..= 3)"
            )));
        }
    })
}

fn scenario_value(s: Scenario) -> u32 {
    s as u32
}

pub(crate) fn stage_value(s: Stage) -> u32 {
    match s {
        Stage::Approach => ShearcellStage::Approach as u32,
        Stage::Compression => ShearcellStage::Compression as u32,
        Stage::Shear => ShearcellStage::Shear as u32,
    }
}

pub(crate) fn manifold(value: u32) -> FfiResult<ManifoldMode> {
    match value {
        0 => Ok(ManifoldMode::SinglePoint),
        1 => Ok(ManifoldMode::MultiPoint),
        _ => Err(out_of_range(&format!(
            "def.manifold {value} is not a ShearcellManifold (0 = single point, 1 = multi point)"
        ))),
    }
}

pub(crate) fn manifold_value(m: ManifoldMode) -> u32 {
    match m {
        ManifoldMode::SinglePoint => ShearcellManifold::SinglePoint as u32,
        ManifoldMode::MultiPoint => ShearcellManifold::MultiPoint as u32,
    }
}

fn damping(kind: u32, value: f64, what: &str) -> FfiResult<NormalDamping> {
    match kind {
        0 => Ok(NormalDamping::Restitution(value)),
        1 => Ok(NormalDamping::Rate(value)),
        _ => Err(out_of_range(&format!(
            "{what} {kind} is not a ShearcellDamping (0 = restitution, 1 = rate)"
        ))),
    }
}

fn damping_parts(d: NormalDamping) -> (u32, f64) {
    match d {
        NormalDamping::Restitution(e) => (ShearcellDamping::Restitution as u32, e),
        NormalDamping::Rate(g) => (ShearcellDamping::Rate as u32, g),
    }
}

// ----- conversions -------------------------------------------------------------------------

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

pub(crate) fn quat(q: [f64; 4]) -> DQuat {
    DQuat::from_xyzw(q[0], q[1], q[2], q[3])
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

/// `(value, valid)` from an optional value: NaN and 0 when absent.
fn opt(v: Option<f64>) -> (f64, u32) {
    match v {
        Some(x) => (x, 1),
        None => (f64::NAN, 0),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_major_round_trip_and_orientation() {
        let m: [f64; 9] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
        let k = mat3_row_major(&m);
        // Row 0, column 1 is m[1]; glam stores columns, so col(1).x.
        assert_eq!(k.col(1).x, 2.0);
        assert_eq!(k.col(0).y, 4.0);
        assert_eq!(row_major(&k), m);
    }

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

    #[test]
    fn flags_are_strict() {
        assert_eq!(flag(0, "f"), Ok(false));
        assert_eq!(flag(1, "f"), Ok(true));
        assert_eq!(
            flag(2, "f").unwrap_err().status,
            ShearcellStatus::OutOfRange
        );
    }
}
