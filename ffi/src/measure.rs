//! Measurements of a cell: the paper's central region, the stress and strain rate over a
//! region or the whole sample, and the strain rate from displacements. Measurements never
//! change the state; an undefined value is NaN with its `*_valid` flag 0. Stresses and
//! strain rates are compression positive, 9 doubles row-major.

use crate::cell::{ShearcellCell, with_cell};
use crate::guard::{check_ptr, finite, finite_all, put, read, slice, write};
use crate::results::{ShearcellMeasurement, ShearcellRegion};
use crate::status::{Failure, FfiResult, ShearcellStatus};
use crate::types::row_major;
use shearcell_kernel::DVec3;

/// A measurement region from the caller, checked.
///
/// # Safety
/// `region` is NULL or points to a readable `ShearcellRegion`.
unsafe fn region_arg(region: *const ShearcellRegion) -> FfiResult<shearcell_kernel::Region> {
    // SAFETY: the caller's contract.
    let region = unsafe { read(region, "region") }?;
    finite_all(&region.center, "region.center")?;
    finite(region.radius, "region.radius")?;
    Ok(region.to_kernel())
}

/// The paper's region: a sphere at the cell centre of diameter `fraction` x the smallest side.
///
/// `fraction` is 0.8 in the paper (finite, > 0).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_central_region(
    cell: *const ShearcellCell,
    fraction: f64,
    out: *mut ShearcellRegion,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_central_region", |c| {
        check_ptr(out, "out")?;
        let r = c.cell.central_region(fraction)?;
        // SAFETY: the caller's contract.
        unsafe { put(out, ShearcellRegion::from_kernel(&r)) }
    })
}

/// Measure over `region`: stress (Pa), strain rate (1/s), fractions, angles (deg), wall stresses.
///
/// The stress of eq. 2 over the region's volume, the strain rate of eq. 3, solid fractions,
/// principal directions, inertial number, wall stresses, contacts, overlaps, kinetic energy.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_measure(
    cell: *const ShearcellCell,
    region: *const ShearcellRegion,
    out: *mut ShearcellMeasurement,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_measure", |c| {
        // SAFETY: the caller's contract.
        let region = unsafe { region_arg(region) }?;
        check_ptr(out, "out")?;
        let m = c.cell.measure(&region)?;
        // SAFETY: the caller's contract.
        unsafe { put(out, ShearcellMeasurement::from_kernel(&m)) }
    })
}

/// Measure over the central region of diameter `fraction` x the smallest cell dimension.
///
/// `shearcell_cell_central_region` then `shearcell_cell_measure`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_measure_central(
    cell: *const ShearcellCell,
    fraction: f64,
    out: *mut ShearcellMeasurement,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_measure_central", |c| {
        check_ptr(out, "out")?;
        let region = c.cell.central_region(fraction)?;
        let m = c.cell.measure(&region)?;
        // SAFETY: the caller's contract.
        unsafe { put(out, ShearcellMeasurement::from_kernel(&m)) }
    })
}

/// Measure the whole sample over the cell volume L_x L_y gap: the stress an RVE returns (Pa).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_measure_cell(
    cell: *const ShearcellCell,
    out: *mut ShearcellMeasurement,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_measure_cell", |c| {
        check_ptr(out, "out")?;
        let m = c.cell.measure_cell()?;
        // SAFETY: the caller's contract.
        unsafe { put(out, ShearcellMeasurement::from_kernel(&m)) }
    })
}

/// The strain rate of `region` (1/s, row-major) fitted to displacements over `interval` s.
///
/// The least-squares fit of eq. 3 to the mean velocities `(x_now - x_before) / interval`
/// (minimum image in x). `before` holds `count` x 3 doubles, every particle's position
/// `interval` seconds (finite, > 0) earlier, e.g. from `shearcell_cell_positions`; `count`
/// must equal the particle count (`WRONG_BUFFER_SIZE`). `*valid` receives 1, or 0 with
/// `out` NaN when the fit is ill-conditioned.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_strain_rate_from_displacements(
    cell: *const ShearcellCell,
    region: *const ShearcellRegion,
    before: *const f64,
    count: usize,
    interval: f64,
    out: *mut f64,
    valid: *mut u32,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_strain_rate_from_displacements", |c| {
        // SAFETY: the caller's contract.
        let region = unsafe { region_arg(region) }?;
        finite(interval, "interval")?;
        check_ptr(out, "out")?;
        check_ptr(valid, "valid")?;
        let n = c.cell.len();
        if count != n {
            return Err(Failure::new(
                ShearcellStatus::WrongBufferSize,
                format!("count = {count} but the cell has {n} particles"),
            ));
        }
        let len = count
            .checked_mul(3)
            .ok_or_else(|| Failure::new(ShearcellStatus::OutOfRange, "count is too large"))?;
        // SAFETY: the caller's contract.
        let xs = unsafe { slice(before, len, "before") }?;
        finite_all(xs, "before")?;
        let positions: Vec<DVec3> = xs
            .chunks_exact(3)
            .map(|p| DVec3::new(p[0], p[1], p[2]))
            .collect();
        let rate = c
            .cell
            .strain_rate_from_displacements(&region, &positions, interval)?;
        let (values, ok) = match rate {
            Some(e) => (row_major(&e), 1),
            None => ([f64::NAN; 9], 0),
        };
        // SAFETY: checked; 9 writable doubles by the caller's contract.
        unsafe {
            write(out.cast::<[f64; 9]>(), values);
            write(valid, ok);
        }
        Ok(())
    })
}
