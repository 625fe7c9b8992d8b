//! The cell as a representative volume (RVE) of a continuum host: imposing a macroscopic
//! velocity gradient, and the transactional strain increment (the kernel's
//! `ShearCell::apply_strain_increment`; this file checks and forwards).
//!
//! Signs: what a host imposes is plain kinematics, **tension positive**
//! (`l[3*i + j] = dv_i/dx_j`, `dh[3*i + j] = d(du_i)/dx_j`); measured stresses are
//! **compression positive**. Matrices are 9 doubles, row-major; `l[3]` and `l[6]` (`dh[3]`,
//! `dh[6]`) must be 0: walls normal to y and z cannot impose `dv_y/dx` or `dv_z/dx`.

use crate::cell::{ShearcellCell, with_cell};
use crate::guard::{check_ptr, put, read_finite, step_count, write};
use crate::results::ShearcellMeasurement;
use crate::status::{Failure, ShearcellStatus, status_of};
use crate::types::{flag, mat3_row_major, row_major};
use shearcell_kernel::rve::IncrementError;
use shearcell_kernel::{ParallelFor, Serial};

/// Impose the velocity gradient `l` (9 doubles row-major, dv_i/dx_j, 1/s, tension positive).
///
/// Every wall becomes kinematic with the velocity `L (x - x_c)` of its centre relative to
/// the cell centre, updated every step as the cell deforms, and the periodic length changes
/// at the rate `L_xx`, until `shearcell_cell_release_velocity_gradient`. `affine` = 1 also
/// sets the particle velocities to the affine field (no velocity shock); 0 leaves them.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_impose_velocity_gradient(
    cell: *mut ShearcellCell,
    l: *const f64,
    affine: u32,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_impose_velocity_gradient", |c| {
        // SAFETY: the caller's contract.
        let l = unsafe { read_finite::<9>(l, "l") }?;
        let affine = flag(affine, "affine")?;
        c.cell
            .impose_velocity_gradient(mat3_row_major(&l), affine)?;
        Ok(())
    })
}

/// Stop imposing a velocity gradient: the walls keep their velocities (none imposed: no-op).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_release_velocity_gradient(
    cell: *mut ShearcellCell,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_release_velocity_gradient", |c| {
        c.cell.release_velocity_gradient();
        Ok(())
    })
}

/// The imposed velocity gradient, 1/s, row-major (`*active` 1), or zeros with `*active` 0.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_velocity_gradient(
    cell: *const ShearcellCell,
    out: *mut f64,
    active: *mut u32,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_velocity_gradient", |c| {
        check_ptr(out, "out")?;
        check_ptr(active, "active")?;
        let l = c.cell.imposed_velocity_gradient();
        let values = l.map_or([0.0; 9], |l| row_major(&l));
        // SAFETY: checked; 9 writable doubles by the caller's contract.
        unsafe {
            write(out.cast::<[f64; 9]>(), values);
            write(active, l.is_some() as u32);
        }
        Ok(())
    })
}

/// Impose dh (tension positive) over `steps` steps; `out`: the stress, compression positive.
///
/// `dh` is the displacement-gradient increment, 9 doubles row-major, dimensionless, tension
/// positive (for a symmetric small-strain increment, the strain increment); `affine` as for
/// `shearcell_cell_impose_velocity_gradient`; `steps` in 1 ..= SHEARCELL_MAX_STEPS_PER_CALL.
/// `out` receives `shearcell_cell_measure_cell` (stress compression positive). The gradient
/// stays imposed afterwards. On any failure, also part-way through the steps, the cell is
/// restored to its state before the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_apply_strain_increment(
    cell: *mut ShearcellCell,
    dh: *const f64,
    steps: usize,
    affine: u32,
    out: *mut ShearcellMeasurement,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_apply_strain_increment", |c| {
        // SAFETY: the caller's contract.
        let dh = unsafe { read_finite::<9>(dh, "dh") }?;
        let steps = step_count(steps, "steps")?;
        let affine = flag(affine, "affine")?;
        check_ptr(out, "out")?;
        c.scratch.resize(c.cell.snapshot_size(), 0);
        let pool: &dyn ParallelFor = match &c.pool {
            Some(p) => p,
            None => &Serial,
        };
        let m = c
            .cell
            .apply_strain_increment(mat3_row_major(&dh), steps, affine, &mut c.scratch, pool)
            .map_err(|e| match e {
                // The handle's state is undefined: PANIC poisons it.
                IncrementError::RollbackFailed { .. } => Failure::new(
                    ShearcellStatus::Panic,
                    format!("{e}: the handle is poisoned"),
                ),
                e => Failure::new(status_of(&e.error()), e.to_string()),
            })?;
        // SAFETY: the caller's contract.
        unsafe { put(out, ShearcellMeasurement::from_kernel(&m)) }
    })
}
