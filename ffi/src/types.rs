//! The C ABI's constants, enums and small value types (`ShearcellVec3`, the message and
//! the version), and the checked conversions of plain numbers the other files share. The
//! definition structs are in `defs.rs`, the result structs in `results.rs`.
//!
//! Every field or argument a host writes is a plain number (`double`, `uint32_t`,
//! `uint64_t`, `size_t`): any bit pattern is a valid value, and enum-like values are checked
//! here rather than trusted. Matrices are 9 doubles in **row-major** order: `m[3*i + j]` is
//! the entry of row `i`, column `j` (0 = x, 1 = y, 2 = z). Vectors are `{x, y, z}`: 3
//! doubles in a struct, a `ShearcellVec3` by value as an argument.

use crate::status::{Failure, FfiResult, ShearcellStatus};
use core::ffi::c_char;
use shearcell_kernel::contact::ManifoldMode;
use shearcell_kernel::protocol::Stage;
use shearcell_kernel::scenario::Scenario;
use shearcell_kernel::wall::WallId;
use shearcell_kernel::{DMat3, DQuat, DVec3, NormalDamping};

/// Bytes in a `ShearcellMessage` (including the terminating NUL).
pub const SHEARCELL_MESSAGE_CAPACITY: usize = 256;

/// The shape id of a sphere; a polyhedron's id is 1 + its index in the cell's shape table.
///
/// See `shearcell_cell_shape_ids`; `shearcell_cell_add_*_shape` return the ids.
pub const SHEARCELL_SHAPE_SPHERE: u32 = 0;

/// Largest particle capacity a cell accepts (2^26).
pub const SHEARCELL_MAX_PARTICLES: usize = 67108864;

/// Largest capacity of each neighbour or contact store (2^31).
///
/// `sphere_pairs`, `shape_pairs`, `wall_contacts`, `bins`.
pub const SHEARCELL_MAX_PAIRS: usize = 2147483648;

/// Largest shape-table capacity (2^16).
pub const SHEARCELL_MAX_SHAPES: usize = 65536;

/// Most steps one stepping call takes (2^31 - 1; a negative count cast to size_t is above it).
///
/// `shearcell_cell_step`, `shearcell_cell_protocol_step`, their `_parallel` forms,
/// `shearcell_cell_apply_strain_increment` and `shearcell_continuum_step`.
pub const SHEARCELL_MAX_STEPS_PER_CALL: usize = 2147483647;

/// The `wall` of a `ShearcellContact` between two particles (no wall).
pub const SHEARCELL_NO_WALL: u32 = 4;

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
    /// Free along its normal under the force `load` (N) with the mass `mass` (kg).
    ///
    /// Its tangential velocity stays prescribed.
    Load = 1,
}

/// How the normal dashpot is specified (`ShearcellContactLaw.damping_kind`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShearcellDamping {
    /// `damping_value` is a coefficient of restitution in (0, 1] that every pair attains.
    ///
    /// Above e^-2 when `clip_normal_force` is 1.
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
    /// One point per touching feature pair (vertex-face, edge-edge): the kernel's default.
    ///
    /// Each point has its own tangential history: a resting face or edge is supported at
    /// several points.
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
    /// Axis-aligned cube; `core_size` is the core **half edge**, m (circumradius sqrt(3) times it).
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

/// The message of a creation call: NUL-terminated ASCII text, empty on success.
///
/// For the calls that fail before a handle exists (`shearcell_cell_create*`,
/// `shearcell_continuum_create`).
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
    /// Version of the snapshots `shearcell_cell_write_snapshot` writes (the kernel's format).
    pub snapshot_format: u32,
}

/// A vector `{x, y, z}` passed by value (its unit is the argument's).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShearcellVec3 {
    /// The x component.
    pub x: f64,
    /// The y component.
    pub y: f64,
    /// The z component.
    pub z: f64,
}

impl ShearcellVec3 {
    /// The kernel vector; `NOT_FINITE` naming the component (`"{what}.x"`, ...).
    pub(crate) fn to_kernel(self, what: &str) -> FfiResult<DVec3> {
        for (x, axis) in [(self.x, "x"), (self.y, "y"), (self.z, "z")] {
            if !x.is_finite() {
                return Err(Failure::new(
                    ShearcellStatus::NotFinite,
                    format!("{what}.{axis} is {x} (must be finite)"),
                ));
            }
        }
        Ok(DVec3::new(self.x, self.y, self.z))
    }
}

/// Most points `shearcell_cell_add_convex_shape` accepts (interior points included).
pub const SHEARCELL_MAX_SHAPE_POINTS: usize = 64;

/// Most core vertices a polyhedron may have (after the convex hull).
pub const SHEARCELL_MAX_SHAPE_VERTICES: usize = 32;

const _: () = assert!(
    SHEARCELL_MAX_SHAPE_POINTS == shearcell_kernel::shape::polyhedron::MAX_INPUT_POINTS
        && SHEARCELL_MAX_SHAPE_VERTICES == shearcell_kernel::shape::polyhedron::MAX_VERTICES
);

// ----- helpers -----------------------------------------------------------------------------

/// An `OUT_OF_RANGE` failure.
pub(crate) fn out_of_range(what: &str) -> Failure {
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

/// A kernel vector from a struct field of 3 doubles.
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

/// A `ShearcellWall` value.
pub(crate) fn wall_id(wall: u32) -> FfiResult<WallId> {
    WallId::from_index(wall as usize).ok_or_else(|| {
        out_of_range(&format!(
            "wall {wall} is not a ShearcellWall (0 = bottom, 1 = top, 2 = front, 3 = back)"
        ))
    })
}

/// A `ShearcellScenario` value.
pub(crate) fn scenario(value: u32) -> FfiResult<Scenario> {
    Ok(match value {
        0 => Scenario::SpheresDense,
        1 => Scenario::SpheresLoose,
        2 => Scenario::MixDense,
        3 => Scenario::MixLoose,
        _ => {
            return Err(out_of_range(&format!(
                "scenario {value} is not a ShearcellScenario (0 = spheres dense, 1 = spheres \
                 loose, 2 = mix dense, 3 = mix loose)"
            )));
        }
    })
}

/// The `ShearcellScenario` value of a scenario.
pub(crate) fn scenario_value(s: Scenario) -> u32 {
    s as u32
}

/// The `ShearcellStage` value of a stage.
pub(crate) fn stage_value(s: Stage) -> u32 {
    match s {
        Stage::Approach => ShearcellStage::Approach as u32,
        Stage::Compression => ShearcellStage::Compression as u32,
        Stage::Shear => ShearcellStage::Shear as u32,
    }
}

/// A `ShearcellManifold` value.
pub(crate) fn manifold(value: u32) -> FfiResult<ManifoldMode> {
    match value {
        0 => Ok(ManifoldMode::SinglePoint),
        1 => Ok(ManifoldMode::MultiPoint),
        _ => Err(out_of_range(&format!(
            "def.manifold {value} is not a ShearcellManifold (0 = single point, 1 = multi point)"
        ))),
    }
}

/// The `ShearcellManifold` value of a manifold mode.
pub(crate) fn manifold_value(m: ManifoldMode) -> u32 {
    match m {
        ManifoldMode::SinglePoint => ShearcellManifold::SinglePoint as u32,
        ManifoldMode::MultiPoint => ShearcellManifold::MultiPoint as u32,
    }
}

/// A normal dashpot from a `ShearcellDamping` kind and its value.
pub(crate) fn damping(kind: u32, value: f64, what: &str) -> FfiResult<NormalDamping> {
    match kind {
        0 => Ok(NormalDamping::Restitution(value)),
        1 => Ok(NormalDamping::Rate(value)),
        _ => Err(out_of_range(&format!(
            "{what} {kind} is not a ShearcellDamping (0 = restitution, 1 = rate)"
        ))),
    }
}

/// The `ShearcellDamping` kind and value of a normal dashpot.
pub(crate) fn damping_parts(d: NormalDamping) -> (u32, f64) {
    match d {
        NormalDamping::Restitution(e) => (ShearcellDamping::Restitution as u32, e),
        NormalDamping::Rate(g) => (ShearcellDamping::Rate as u32, g),
    }
}

/// A kernel quaternion from a struct field `{x, y, z, w}`.
pub(crate) fn quat(q: [f64; 4]) -> DQuat {
    DQuat::from_xyzw(q[0], q[1], q[2], q[3])
}

/// `(value, valid)` from an optional value: NaN and 0 when absent.
pub(crate) fn opt(v: Option<f64>) -> (f64, u32) {
    match v {
        Some(x) => (x, 1),
        None => (f64::NAN, 0),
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
    fn vectors_name_the_bad_component() {
        let v = ShearcellVec3 {
            x: 1.0,
            y: f64::NAN,
            z: 3.0,
        };
        let e = v.to_kernel("velocity").unwrap_err();
        assert_eq!(e.status, ShearcellStatus::NotFinite);
        assert_eq!(e.message, "velocity.y is NaN (must be finite)");
        let ok = ShearcellVec3 { y: -2.0, ..v };
        assert_eq!(ok.to_kernel("v").unwrap(), DVec3::new(1.0, -2.0, 3.0));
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
