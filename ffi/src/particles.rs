//! Particle data into caller buffers.
//!
//! Rules of the family: `*count` is, on entry, the number of particles `out` has room for
//! (`W * *count` values of W per particle) and, on return, the number of particles in the
//! cell. When the buffer is too small nothing is written to it, `*count` receives the
//! particle count and the status is `SHEARCELL_STATUS_BUFFER_TOO_SMALL`. A NULL `out` is the
//! size query: `*count` receives the particle count and the status is OK.

use crate::cell::{Inner, ShearcellCell, with_cell};
use crate::guard::{put, room_for, size_query, slice_mut, write};
use crate::status::{FfiResult, ShearcellStatus};
use shearcell_kernel::{Heap, ShearCell};

/// Copy `W` values per particle into the caller's buffer of `*count` particles.
///
/// # Safety
/// `count` is NULL or points to a readable and writable `size_t`; `out` is NULL or points to
/// `W * *count` writable values.
unsafe fn copy_out<T: Copy, const W: usize>(
    c: &Inner,
    out: *mut T,
    count: *mut usize,
    value: impl Fn(&ShearCell<Heap>, usize) -> FfiResult<[T; W]>,
) -> FfiResult {
    let n = c.cell.len();
    // SAFETY: the caller's contract.
    if unsafe { size_query(out, count, || Ok(n), "out") }? {
        return Ok(());
    }
    // SAFETY: the caller's contract.
    unsafe { room_for(count, n, "the buffer holds", "particles", "the cell") }?;
    // SAFETY: the caller's contract: room for at least `n` particles of `W` values.
    let buf = unsafe { slice_mut(out, n * W, "out") }?;
    for (i, chunk) in buf.chunks_exact_mut(W).enumerate() {
        chunk.copy_from_slice(&value(&c.cell, i)?);
    }
    // SAFETY: checked.
    unsafe { write(count, n) };
    Ok(())
}

/// The number of particles in the cell.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_particle_count(
    cell: *const ShearcellCell,
    out: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_particle_count", |c| {
        // SAFETY: the caller's contract.
        unsafe { put(out, c.cell.len()) }
    })
}

/// Particle centres, m, x wrapped into [0, L_x): 3 doubles `{x, y, z}` per particle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_positions(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_positions", |c| {
        // SAFETY: the caller's contract.
        unsafe { copy_out::<f64, 3>(c, out, count, |k, i| Ok(k.position(i)?.to_array())) }
    })
}

/// Particle velocities, m/s: 3 doubles per particle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_velocities(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_velocities", |c| {
        // SAFETY: the caller's contract.
        unsafe { copy_out::<f64, 3>(c, out, count, |k, i| Ok(k.bodies()[i].velocity.to_array())) }
    })
}

/// Particle angular velocities in the world frame, rad/s: 3 doubles per particle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_angular_velocities(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_angular_velocities", |c| {
        // SAFETY: the caller's contract.
        unsafe {
            copy_out::<f64, 3>(c, out, count, |k, i| {
                Ok(k.bodies()[i].angular_velocity.to_array())
            })
        }
    })
}

/// Particle orientations, body to world, as unit quaternions `{x, y, z, w}`: 4 doubles each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_orientations(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_orientations", |c| {
        // SAFETY: the caller's contract.
        unsafe { copy_out::<f64, 4>(c, out, count, |k, i| Ok(k.orientations()[i].to_array())) }
    })
}

/// Particle radii, m (a polyhedron's bounding radius about its centre of mass): 1 double each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_radii(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_radii", |c| {
        // SAFETY: the caller's contract.
        unsafe { copy_out::<f64, 1>(c, out, count, |k, i| Ok([k.bodies()[i].radius])) }
    })
}

/// Particle masses, kg: 1 double per particle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_masses(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_masses", |c| {
        // SAFETY: the caller's contract.
        unsafe { copy_out::<f64, 1>(c, out, count, |k, i| Ok([k.props()[i].mass])) }
    })
}

/// Principal moments of inertia about each particle's body axes, kg m^2: 3 doubles each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_principal_inertias(
    cell: *const ShearcellCell,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_principal_inertias", |c| {
        // SAFETY: the caller's contract.
        unsafe { copy_out::<f64, 3>(c, out, count, |k, i| Ok(k.props()[i].inertia.to_array())) }
    })
}

/// Particle shape ids (0 a sphere, 1 + table index a polyhedron): 1 uint32_t each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_shape_ids(
    cell: *const ShearcellCell,
    out: *mut u32,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_shape_ids", |c| {
        // SAFETY: the caller's contract.
        unsafe { copy_out::<u32, 1>(c, out, count, |k, i| Ok([k.props()[i].shape])) }
    })
}
