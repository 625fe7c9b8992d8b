//! The 2D Eulerian continuum model of the paper's Section 3 through the C ABI: a second
//! opaque handle, `ShearcellContinuum`, on the same guard as the cell handle. The kernel's
//! `ContinuumCell` owns a heap buffer allocated once at creation (the grid size is fixed
//! then); this file checks, converts and forwards.
//!
//! Rules of the family: those of the cell handles (one thread at a time, the last error,
//! poisoning, an optional `ShearcellMessage` at creation, `*count` in/out for the column
//! buffers); a column index outside the grid is `NO_SUCH_OBJECT`.

use crate::guard::{
    Guarded, Handle, check_optional, check_ptr, destroy, fill, finite, last_error, put, read,
    room_for, size_query, slice_mut, step_count, with_handle, with_message, write,
};
use crate::status::{Failure, FfiResult, ShearcellStatus};
use crate::types::{ShearcellMessage, flag, opt};
use core::ffi::c_char;
use shearcell_kernel::continuum::{
    ContinuumCell, ContinuumMeasurement, ContinuumParams, PaperCase, RowProfile, buffer_len,
};

/// The paper's two continuum fits (`shearcell_continuum_params_default`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShearcellContinuumCase {
    /// Fig. 9: mixture, dense (eta0 = 0.494, eta_c = 0.470, K0 = 1.4).
    Dense = 0,
    /// Fig. 10: mixture, loose (eta0 = 0.435, eta_c = 0.457, K0 = 0.66).
    Loose = 1,
}

/// Largest `columns * rows` a continuum grid may have (2^24 cells).
pub const SHEARCELL_MAX_CONTINUUM_CELLS: usize = 16777216;

/// Everything that defines a continuum run (Table 2 of the paper), SI units.
///
/// Stresses compression positive. Start from `shearcell_continuum_params_default`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellContinuumParams {
    /// Columns, periodic in x (>= 1; the state is uniform along x).
    pub columns: usize,
    /// Rows, bottom to top (>= 2 * boundary_rows + 1; 11 in the paper).
    pub rows: usize,
    /// Side of the square sub-cells, m (> 0; 0.1).
    pub cell_size: f64,
    /// Driven rows at the bottom and at the top (>= 1); the sample is every other row.
    pub boundary_rows: usize,
    /// External normal load on the top face, Pa (>= 0; 5 kPa).
    pub external_load: f64,
    /// Nominal shear rate of the sample rows, 1/s (any sign; 0.1).
    pub shear_rate: f64,
    /// Time at which the boundary rows start to move, s (>= 0; 3.0).
    pub shear_start: f64,
    /// 1: mass flows through the open top face to hold the load (the paper); 0: closed.
    pub mass_flux: u32,
    /// Young's modulus E of eq. 7, Pa (> 0; 50 kPa).
    pub youngs_modulus: f64,
    /// Poisson's ratio, in (-1, 0.5) (0.3).
    pub poisson_ratio: f64,
    /// Cohesion c of eq. 9, Pa (>= 0).
    pub cohesion: f64,
    /// Particle solid density, kg/m^3 (> 0; 2600).
    pub solid_density: f64,
    /// Internal friction coefficient mu0 = tan(phi) (>= 0; 0.4).
    pub friction: f64,
    /// Slope mu1 of the solid-fraction dependent friction (0: constant).
    pub friction_slope: f64,
    /// Lower clamp of mu(eta) (>= 0).
    pub friction_min: f64,
    /// Upper clamp of mu(eta) (>= friction_min).
    pub friction_max: f64,
    /// Damping proportional factor alpha (>= 0; 0.1).
    pub damping_factor: f64,
    /// Time scale of the damping viscosity, s (> 0; 1).
    pub damping_time: f64,
    /// Exponent n_str of eq. 7 (1.5).
    pub n_str: f64,
    /// Strain-rate factor chi_x of eq. 6 (0).
    pub chi_x: f64,
    /// Strain-rate factor chi_z of eq. 6 (9).
    pub chi_z: f64,
    /// Initial solid volume fraction, in (0, 1).
    pub eta0: f64,
    /// Critical solid volume fraction, in (0, 1).
    pub eta_c: f64,
    /// Initial stress ratio K0 = sigma_xx / sigma_zz (> 0).
    pub k0: f64,
    /// Initial vertical stress, Pa (>= 0).
    pub initial_sigma_zz: f64,
    /// Time weighting of the implicit step, in [0.5, 1] (0.5: the paper's mid-step scheme).
    pub theta: f64,
    /// Convergence tolerance of the implicit iteration (> 0; 1e-10).
    pub tolerance: f64,
    /// Iterations allowed per step (>= 1; 200).
    pub max_iterations: u32,
}

impl ShearcellContinuumParams {
    fn from_kernel(p: &ContinuumParams) -> Self {
        ShearcellContinuumParams {
            columns: p.columns,
            rows: p.rows,
            cell_size: p.cell_size,
            boundary_rows: p.boundary_rows,
            external_load: p.external_load,
            shear_rate: p.shear_rate,
            shear_start: p.shear_start,
            mass_flux: p.mass_flux as u32,
            youngs_modulus: p.youngs_modulus,
            poisson_ratio: p.poisson_ratio,
            cohesion: p.cohesion,
            solid_density: p.solid_density,
            friction: p.friction,
            friction_slope: p.friction_slope,
            friction_min: p.friction_min,
            friction_max: p.friction_max,
            damping_factor: p.damping_factor,
            damping_time: p.damping_time,
            n_str: p.n_str,
            chi_x: p.chi_x,
            chi_z: p.chi_z,
            eta0: p.eta0,
            eta_c: p.eta_c,
            k0: p.k0,
            initial_sigma_zz: p.initial_sigma_zz,
            theta: p.theta,
            tolerance: p.tolerance,
            max_iterations: p.max_iterations,
        }
    }

    /// The kernel parameters, checked by the kernel's `validate` (the first bad field is
    /// named) and against the grid-size limit.
    fn to_kernel(self) -> FfiResult<ContinuumParams> {
        let p = ContinuumParams {
            columns: self.columns,
            rows: self.rows,
            cell_size: self.cell_size,
            boundary_rows: self.boundary_rows,
            external_load: self.external_load,
            shear_rate: self.shear_rate,
            shear_start: self.shear_start,
            mass_flux: flag(self.mass_flux, "params.mass_flux")?,
            youngs_modulus: self.youngs_modulus,
            poisson_ratio: self.poisson_ratio,
            cohesion: self.cohesion,
            solid_density: self.solid_density,
            friction: self.friction,
            friction_slope: self.friction_slope,
            friction_min: self.friction_min,
            friction_max: self.friction_max,
            damping_factor: self.damping_factor,
            damping_time: self.damping_time,
            n_str: self.n_str,
            chi_x: self.chi_x,
            chi_z: self.chi_z,
            eta0: self.eta0,
            eta_c: self.eta_c,
            k0: self.k0,
            initial_sigma_zz: self.initial_sigma_zz,
            theta: self.theta,
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
        };
        p.validate()?;
        if p.columns
            .checked_mul(p.rows)
            .is_none_or(|n| n > SHEARCELL_MAX_CONTINUUM_CELLS)
        {
            return Err(Failure::new(
                ShearcellStatus::OutOfRange,
                format!(
                    "params.columns * params.rows ({} x {}) exceeds \
                     SHEARCELL_MAX_CONTINUUM_CELLS ({SHEARCELL_MAX_CONTINUUM_CELLS})",
                    p.columns, p.rows
                ),
            ));
        }
        Ok(p)
    }
}

/// Sample-region averages of a continuum cell, SI units, compression positive.
///
/// The rows that are not boundary rows, all columns. Stresses are bulk (static + viscous);
/// angles in degrees from x towards z, in [0, 180). An undefined value is NaN with its
/// `*_valid` flag 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellContinuumMeasurement {
    /// Time, s.
    pub time: f64,
    /// Nominal shear strain `shear_rate * (t - shear_start)` once shear has started, else 0.
    pub nominal_shear_strain: f64,
    /// Bulk sigma_xx, Pa.
    pub sigma_xx: f64,
    /// Bulk sigma_zz, Pa.
    pub sigma_zz: f64,
    /// Bulk sigma_xz, Pa.
    pub sigma_xz: f64,
    /// Static (elastic-plastic) sigma_xx, Pa.
    pub static_sigma_xx: f64,
    /// Static sigma_zz, Pa.
    pub static_sigma_zz: f64,
    /// Static sigma_xz, Pa.
    pub static_sigma_xz: f64,
    /// Strain rate xx, 1/s.
    pub strain_rate_xx: f64,
    /// Strain rate zz, 1/s.
    pub strain_rate_zz: f64,
    /// Strain rate xz (tensor component), 1/s.
    pub strain_rate_xz: f64,
    /// sigma_xz / sigma_zz (NaN if sigma_zz = 0).
    pub stress_ratio: f64,
    /// 1 if `stress_ratio` is defined.
    pub stress_ratio_valid: u32,
    /// sigma_xx / sigma_zz (NaN if sigma_zz = 0).
    pub lateral_ratio: f64,
    /// 1 if `lateral_ratio` is defined.
    pub lateral_ratio_valid: u32,
    /// Major principal stress direction, degrees (NaN if isotropic).
    pub principal_stress_angle_deg: f64,
    /// 1 if `principal_stress_angle_deg` is defined.
    pub principal_stress_angle_valid: u32,
    /// Major principal strain-rate direction, degrees (NaN if isotropic, e.g. at rest).
    pub principal_strain_rate_angle_deg: f64,
    /// 1 if `principal_strain_rate_angle_deg` is defined.
    pub principal_strain_rate_angle_valid: u32,
    /// Mean solid volume fraction eta of the sample.
    pub eta: f64,
    /// Mass of the whole grid per metre of depth, kg/m.
    pub mass: f64,
    /// Mass of the sample region per metre of depth, kg/m.
    pub sample_mass: f64,
}

impl ShearcellContinuumMeasurement {
    fn from_kernel(m: &ContinuumMeasurement) -> Self {
        let (stress_ratio, stress_ratio_valid) = opt(m.stress_ratio);
        let (lateral_ratio, lateral_ratio_valid) = opt(m.lateral_ratio);
        let (principal_stress_angle_deg, principal_stress_angle_valid) =
            opt(m.principal_stress_angle_deg);
        let (principal_strain_rate_angle_deg, principal_strain_rate_angle_valid) =
            opt(m.principal_strain_rate_angle_deg);
        ShearcellContinuumMeasurement {
            time: m.time,
            nominal_shear_strain: m.nominal_shear_strain,
            sigma_xx: m.sigma_xx,
            sigma_zz: m.sigma_zz,
            sigma_xz: m.sigma_xz,
            static_sigma_xx: m.static_sigma_xx,
            static_sigma_zz: m.static_sigma_zz,
            static_sigma_xz: m.static_sigma_xz,
            strain_rate_xx: m.strain_rate_xx,
            strain_rate_zz: m.strain_rate_zz,
            strain_rate_xz: m.strain_rate_xz,
            stress_ratio,
            stress_ratio_valid,
            lateral_ratio,
            lateral_ratio_valid,
            principal_stress_angle_deg,
            principal_stress_angle_valid,
            principal_strain_rate_angle_deg,
            principal_strain_rate_angle_valid,
            eta: m.eta,
            mass: m.mass,
            sample_mass: m.sample_mass,
        }
    }
}

/// One row of a column profile (`shearcell_continuum_profile`); static stresses.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShearcellContinuumRow {
    /// Height of the row centre above the bottom of the grid, m.
    pub z: f64,
    /// Solid volume fraction.
    pub eta: f64,
    /// u_x at the row centre (mean of its faces), m/s.
    pub u_x: f64,
    /// u_z at the row centre, m/s.
    pub u_z: f64,
    /// sigma_xx, Pa.
    pub sigma_xx: f64,
    /// sigma_zz, Pa.
    pub sigma_zz: f64,
    /// sigma_xz, Pa.
    pub sigma_xz: f64,
    /// Accumulated strain xx.
    pub strain_xx: f64,
    /// Accumulated strain zz.
    pub strain_zz: f64,
    /// Accumulated tensor shear strain xz.
    pub strain_xz: f64,
}

impl ShearcellContinuumRow {
    fn from_kernel(r: &RowProfile) -> Self {
        ShearcellContinuumRow {
            z: r.z,
            eta: r.eta,
            u_x: r.u_x,
            u_z: r.u_z,
            sigma_xx: r.sigma_xx,
            sigma_zz: r.sigma_zz,
            sigma_xz: r.sigma_xz,
            strain_xx: r.strain_xx,
            strain_zz: r.strain_zz,
            strain_xz: r.strain_xz,
        }
    }
}

/// A summary of a continuum cell.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellContinuumInfo {
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Speed of the driven bottom rows now (top rows: the opposite), m/s.
    pub driven_speed: f64,
    /// The explicit (wave-speed) stability limit, s; for reference only (the step is implicit).
    pub explicit_time_step_limit: f64,
    /// Velocity corrections the last step needed (0 before the first step).
    pub last_iterations: u32,
    /// Final scaled momentum residual of the last step (0 before the first step).
    pub last_residual: f64,
    /// Time weighting the last step used (0 before the first step).
    pub last_theta: f64,
    /// The parameters (the external load as last set).
    pub params: ShearcellContinuumParams,
}

/// An opaque continuum-model handle, used by one thread at a time (as `ShearcellCell`).
///
/// Create it with `shearcell_continuum_create`, destroy it with
/// `shearcell_continuum_destroy`.
pub struct ShearcellContinuum(Guarded<ContinuumInner>);

impl Handle for ShearcellContinuum {
    type State = ContinuumInner;
    fn guarded(&self) -> &Guarded<ContinuumInner> {
        &self.0
    }
}

/// Everything a continuum handle owns.
pub(crate) struct ContinuumInner {
    cell: ContinuumCell<Vec<f64>>,
    /// The last step's report (`None` before the first step).
    last: Option<shearcell_kernel::continuum::StepReport>,
}

fn with<F>(c: *const ShearcellContinuum, func: &'static str, f: F) -> ShearcellStatus
where
    F: FnOnce(&mut ContinuumInner) -> FfiResult,
{
    with_handle(c, func, f)
}

/// `NO_SUCH_OBJECT` unless `column` is a column of the grid.
fn column_exists(c: &ContinuumInner, column: usize) -> FfiResult {
    let columns = c.cell.params().columns;
    if column >= columns {
        return Err(Failure::new(
            ShearcellStatus::NoSuchObject,
            format!("column {column} does not exist (the grid has {columns})"),
        ));
    }
    Ok(())
}

/// The parameters of one of the paper's continuum fits (`paper_case` a ShearcellContinuumCase).
///
/// Table 2 with a 4 x 11 grid of 0.1 m cells, 5 kPa load, shear from 3 s at 0.1 1/s.
/// `OUT_OF_RANGE` for an unknown case.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_continuum_params_default(
    paper_case: u32,
    out: *mut ShearcellContinuumParams,
) -> ShearcellStatus {
    fill("shearcell_continuum_params_default", out, || {
        let case = PaperCase::from_index(paper_case).map_err(|_| {
            Failure::new(
                ShearcellStatus::OutOfRange,
                format!(
                    "paper_case {paper_case} is not a ShearcellContinuumCase (0 = dense, 1 = loose)"
                ),
            )
        })?;
        Ok(ShearcellContinuumParams::from_kernel(&case.params()))
    })
}

/// Create a continuum cell in the paper's initial state into `*out` (the grid is fixed here).
///
/// At rest, sigma_zz = initial_sigma_zz, sigma_xx = K0 sigma_zz, eta = eta0, t = 0. The
/// grid's buffer (`columns` x `rows`, at most SHEARCELL_MAX_CONTINUUM_CELLS cells) is
/// allocated once: stepping never allocates. `params` is checked field by field (the first
/// bad one named). The caller owns the handle (`shearcell_continuum_destroy`); `message` is
/// optional.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_continuum_create(
    params: *const ShearcellContinuumParams,
    out: *mut *mut ShearcellContinuum,
    message: *mut ShearcellMessage,
) -> ShearcellStatus {
    with_message("shearcell_continuum_create", message, || {
        // SAFETY: the caller's contract.
        let p = unsafe { read(params, "params") }?.to_kernel()?;
        check_ptr(out, "out")?;
        let n = buffer_len(p.columns, p.rows);
        let mut storage: Vec<f64> = Vec::new();
        storage.try_reserve_exact(n).map_err(|_| {
            Failure::new(
                ShearcellStatus::OutOfMemory,
                format!("cannot allocate {n} doubles for the continuum grid"),
            )
        })?;
        storage.resize(n, 0.0);
        let cell = ContinuumCell::new(p, storage)?;
        let handle = Box::new(ShearcellContinuum(Guarded::new(ContinuumInner {
            cell,
            last: None,
        })));
        // SAFETY: checked.
        unsafe { write(out, Box::into_raw(handle)) };
        Ok(())
    })
}

/// Destroy a continuum handle (a busy handle is refused with BUSY; NULL harmlessly).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_continuum_destroy(
    continuum: *mut ShearcellContinuum,
) -> ShearcellStatus {
    // SAFETY: the caller's contract.
    unsafe { destroy(continuum) }
}

/// Copy the message of this handle's last failed call into `buffer` (as shearcell_cell_last_error).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_continuum_last_error(
    continuum: *const ShearcellContinuum,
    buffer: *mut c_char,
    length: usize,
    written: *mut usize,
) -> ShearcellStatus {
    // SAFETY: the caller's contract.
    unsafe { last_error(continuum, buffer, length, written) }
}

/// Advance `count` implicit steps of `dt` s; `*steps_done` (optional) receives the steps taken.
///
/// `count` in 1 ..= SHEARCELL_MAX_STEPS_PER_CALL; `dt` > 0, any size (the step is
/// implicit). Each step is all or nothing: a step that does not converge
/// (`NUMERICAL_INSTABILITY`) leaves the state of the step before it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_continuum_step(
    continuum: *mut ShearcellContinuum,
    dt: f64,
    count: usize,
    steps_done: *mut usize,
) -> ShearcellStatus {
    with(continuum, "shearcell_continuum_step", |c| {
        check_optional(steps_done, "steps_done")?;
        finite(dt, "dt")?;
        if dt <= 0.0 {
            return Err(Failure::new(
                ShearcellStatus::OutOfRange,
                format!("dt = {dt} s (must be positive)"),
            ));
        }
        let count = step_count(count, "count")?;
        let mut done = 0;
        let mut result = Ok(());
        while done < count {
            match c.cell.step(dt) {
                Ok(report) => c.last = Some(report),
                Err(e) => {
                    result = Err(Failure::from(e));
                    break;
                }
            }
            done += 1;
        }
        if !steps_done.is_null() {
            // SAFETY: checked.
            unsafe { write(steps_done, done) };
        }
        result.map_err(|f| {
            Failure::new(
                f.status,
                format!(
                    "{} (after {done} of {count} steps, at t = {} s)",
                    f.message,
                    c.cell.time()
                ),
            )
        })
    })
}

/// Change the external load on the top face, Pa (finite, >= 0), from the next step.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_continuum_set_external_load(
    continuum: *mut ShearcellContinuum,
    load: f64,
) -> ShearcellStatus {
    with(continuum, "shearcell_continuum_set_external_load", |c| {
        finite(load, "load")?;
        c.cell.set_external_load(load)?;
        Ok(())
    })
}

/// Sample-region averages: stresses (Pa), strain rates (1/s), ratios, angles (deg), eta, masses.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_continuum_measure(
    continuum: *const ShearcellContinuum,
    out: *mut ShearcellContinuumMeasurement,
) -> ShearcellStatus {
    with(continuum, "shearcell_continuum_measure", |c| {
        let m = ShearcellContinuumMeasurement::from_kernel(&c.cell.measure());
        // SAFETY: the caller's contract.
        unsafe { put(out, m) }
    })
}

/// Time (s), steps, driven speed (m/s), the last step's report and the parameters.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_continuum_info(
    continuum: *const ShearcellContinuum,
    out: *mut ShearcellContinuumInfo,
) -> ShearcellStatus {
    with(continuum, "shearcell_continuum_info", |c| {
        let (last_iterations, last_residual, last_theta) = c
            .last
            .map_or((0, 0.0, 0.0), |r| (r.iterations, r.residual, r.theta));
        let info = ShearcellContinuumInfo {
            time: c.cell.time(),
            steps: c.cell.steps(),
            driven_speed: c.cell.driven_speed(),
            explicit_time_step_limit: c.cell.explicit_time_step_limit(),
            last_iterations,
            last_residual,
            last_theta,
            params: ShearcellContinuumParams::from_kernel(c.cell.params()),
        };
        // SAFETY: the caller's contract.
        unsafe { put(out, info) }
    })
}

/// The rows of column `column`, bottom first: z (m), eta, velocities (m/s), stresses (Pa), strains.
///
/// `column` is 0-based (< columns; else `NO_SUCH_OBJECT`). `*count` in/out as for the
/// particle buffers, in rows.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_continuum_profile(
    continuum: *const ShearcellContinuum,
    column: usize,
    out: *mut ShearcellContinuumRow,
    count: *mut usize,
) -> ShearcellStatus {
    with(continuum, "shearcell_continuum_profile", |c| {
        column_exists(c, column)?;
        let rows = c.cell.params().rows;
        // SAFETY: the caller's contract.
        if unsafe { size_query(out, count, || Ok(rows), "out") }? {
            return Ok(());
        }
        // SAFETY: the caller's contract.
        unsafe { room_for(count, rows, "the buffer holds", "rows", "the grid") }?;
        let mut profile = vec![RowProfile::default(); rows];
        c.cell.profile(column, &mut profile)?;
        // SAFETY: the caller's contract: room for `given >= rows` rows.
        let buf = unsafe { slice_mut(out, rows, "out") }?;
        for (o, r) in buf.iter_mut().zip(&profile) {
            *o = ShearcellContinuumRow::from_kernel(r);
        }
        // SAFETY: checked.
        unsafe { write(count, rows) };
        Ok(())
    })
}

/// u_x and u_z (m/s) on the rows + 1 faces of column `column`, bottom first (`*count` in/out).
///
/// `*count` as for `shearcell_continuum_profile`, in faces (both buffers hold `*count`
/// doubles).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_continuum_face_velocities(
    continuum: *const ShearcellContinuum,
    column: usize,
    u_x: *mut f64,
    u_z: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with(continuum, "shearcell_continuum_face_velocities", |c| {
        column_exists(c, column)?;
        let faces = c.cell.params().rows + 1;
        // SAFETY: the caller's contract.
        if u_x.is_null() && unsafe { size_query(u_z, count, || Ok(faces), "u_z") }? {
            return Ok(()); // both NULL: the size query
        }
        check_ptr(u_x, "u_x")?;
        check_ptr(u_z, "u_z")?;
        // SAFETY: the caller's contract.
        unsafe { room_for(count, faces, "the buffers hold", "faces", "the grid") }?;
        // SAFETY: the caller's contract: `given >= faces` doubles each, not aliased.
        let (ux, uz) = unsafe { (slice_mut(u_x, faces, "u_x")?, slice_mut(u_z, faces, "u_z")?) };
        c.cell.face_velocities(column, ux, uz)?;
        // SAFETY: checked.
        unsafe { write(count, faces) };
        Ok(())
    })
}

/// A 64-bit hash of the continuum state: equal states give equal hashes.
///
/// The kernel's `ContinuumCell::state_hash`: the stored fields (solid fraction, stresses,
/// strains and face velocities), time, steps, driven speed and load.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_continuum_state_hash(
    continuum: *const ShearcellContinuum,
    out: *mut u64,
) -> ShearcellStatus {
    with(continuum, "shearcell_continuum_state_hash", |c| {
        // SAFETY: the caller's contract.
        unsafe { put(out, c.cell.state_hash()) }
    })
}
