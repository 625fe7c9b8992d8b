//! Driving a cell by hand: the walls, the contact law, the time step, gravity, and the
//! summary of the cell. Each call checks its arguments (a wall is a `ShearcellWall` value, a
//! flag 0 or 1, every double finite) and forwards to the kernel; a refused call changes
//! nothing.

use crate::cell::{ShearcellCell, with_cell};
use crate::defs::{ShearcellCapacity, ShearcellContactLaw};
use crate::guard::{check_ptr, finite, put, read};
use crate::results::{ShearcellCellInfo, ShearcellWallState};
use crate::status::ShearcellStatus;
use crate::types::{ShearcellVec3, flag, wall_id};
use shearcell_kernel::WallControl;

/// Set a wall's velocity, m/s (a load-controlled wall uses only the tangential part).
///
/// `wall` is a `ShearcellWall` value; the normal velocity of a load-controlled wall is
/// integrated from its load.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_wall_velocity(
    cell: *mut ShearcellCell,
    wall: u32,
    velocity: ShearcellVec3,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_wall_velocity", |c| {
        let id = wall_id(wall)?;
        let v = velocity.to_kernel("velocity")?;
        c.cell.set_wall_velocity(id, v)?;
        Ok(())
    })
}

/// Make a wall load-controlled: mass (kg, > 0), a force `load` in N (not Pa) into the particles.
///
/// The wall is free along its normal; its tangential velocity stays prescribed. The
/// protocol's loads are stresses (Pa, `ShearcellProtocol`); it sets `stress * L_x * L_y`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_wall_load(
    cell: *mut ShearcellCell,
    wall: u32,
    mass: f64,
    load: f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_wall_load", |c| {
        let id = wall_id(wall)?;
        finite(mass, "mass")?;
        finite(load, "load")?;
        c.cell
            .set_wall_control(id, WallControl::Load { mass, load })?;
        Ok(())
    })
}

/// Make a wall kinematic: it moves with its prescribed velocity.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_wall_kinematic(
    cell: *mut ShearcellCell,
    wall: u32,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_wall_kinematic", |c| {
        let id = wall_id(wall)?;
        c.cell.set_wall_control(id, WallControl::Kinematic)?;
        Ok(())
    })
}

/// Enable (1) or disable (0) a wall; only the front and back walls may be disabled.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_wall_enabled(
    cell: *mut ShearcellCell,
    wall: u32,
    enabled: u32,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_wall_enabled", |c| {
        let id = wall_id(wall)?;
        let on = flag(enabled, "enabled")?;
        c.cell.set_wall_enabled(id, on)?;
        Ok(())
    })
}

/// A wall's position (m), velocity (m/s), force of the last step (N), displacement (m) and control.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_wall_state(
    cell: *const ShearcellCell,
    wall: u32,
    out: *mut ShearcellWallState,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_wall_state", |c| {
        let id = wall_id(wall)?;
        let s = ShearcellWallState::from_kernel(id, c.cell.wall(id));
        // SAFETY: the caller's contract.
        unsafe { put(out, s) }
    })
}

/// The current contact law.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_law(
    cell: *const ShearcellCell,
    out: *mut ShearcellContactLaw,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_law", |c| {
        // SAFETY: the caller's contract.
        unsafe { put(out, ShearcellContactLaw::from_kernel(c.cell.law())) }
    })
}

/// Replace the contact law (checked; a mechanism switched on or off starts from rest).
///
/// The history of friction, wall friction or rolling resistance switched on or off is
/// erased. With an automatic time step (0 in the definition) the step is re-derived.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_law(
    cell: *mut ShearcellCell,
    law: *const ShearcellContactLaw,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_law", |c| {
        // SAFETY: the caller's contract.
        let law = unsafe { read(law, "law") }?.to_kernel()?;
        c.cell.set_law(law)?;
        Ok(())
    })
}

/// Set the friction coefficients (>= 0): between particles, with top/bottom and with side walls.
///
/// The rest of the law is kept; 0 switches a kind of friction off (its history is erased).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_friction(
    cell: *mut ShearcellCell,
    particle: f64,
    wall: f64,
    side_wall: f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_friction", |c| {
        finite(particle, "particle")?;
        finite(wall, "wall")?;
        finite(side_wall, "side_wall")?;
        let law = shearcell_kernel::ContactLaw {
            friction: particle,
            wall_friction: wall,
            side_wall_friction: side_wall,
            ..*c.cell.law()
        };
        c.cell.set_law(law)?;
        Ok(())
    })
}

/// The current time step, s (0 while unset).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_time_step(
    cell: *const ShearcellCell,
    out: *mut f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_time_step", |c| {
        // SAFETY: the caller's contract.
        unsafe { put(out, c.cell.time_step()) }
    })
}

/// The largest accepted time step, s: 0.2 of the shortest contact duration (+Inf when empty).
///
/// The shortest undamped contact duration is `pi sqrt(m_min / (2 k_n))`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_stable_time_step(
    cell: *const ShearcellCell,
    out: *mut f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_stable_time_step", |c| {
        // SAFETY: the caller's contract.
        unsafe { put(out, c.cell.stable_time_step()) }
    })
}

/// Set the time step, s (finite, > 0, at most the stable limit); turns the automatic step off.
///
/// Above the limit: `UNSTABLE_TIME_STEP` with the limit in the message.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_time_step(
    cell: *mut ShearcellCell,
    time_step: f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_time_step", |c| {
        c.cell.set_time_step(time_step)?;
        Ok(())
    })
}

/// Switch the automatic time step back on: 1/25 of the shortest contact duration, from now on.
///
/// As for a cell created with time step 0: it follows the particles added or removed and the
/// law set (unset while the cell is empty), until `shearcell_cell_set_time_step`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_automatic_time_step(
    cell: *mut ShearcellCell,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_automatic_time_step", |c| {
        c.cell.set_automatic_time_step();
        Ok(())
    })
}

/// The admissible overlap, m: its fraction times the smallest sphere or inscribed radius.
///
/// A polyhedron's inscribed radius is its rounding plus the core's nearest face plane from
/// its centre.
///
/// A step that could take any overlap past it returns `NUMERICAL_INSTABILITY` before anything
/// changes, so the cell stays in its last good state (+Inf when empty or switched off).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_admissible_overlap(
    cell: *const ShearcellCell,
    out: *mut f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_admissible_overlap", |c| {
        // SAFETY: the caller's contract.
        unsafe { put(out, c.cell.admissible_overlap()) }
    })
}

/// Set the admissible overlap as a fraction of the contact scale (default 0.5; +Inf: off).
///
/// The contact scale is the smallest sphere radius or polyhedron inscribed radius of the cell. The
/// setting belongs to the handle: snapshots do not carry it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_admissible_overlap(
    cell: *mut ShearcellCell,
    fraction: f64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_admissible_overlap", |c| {
        c.cell.set_admissible_overlap(fraction)?;
        Ok(())
    })
}

/// Set the body force per unit mass, m/s^2.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_set_gravity(
    cell: *mut ShearcellCell,
    gravity: ShearcellVec3,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_set_gravity", |c| {
        let g = gravity.to_kernel("gravity")?;
        c.cell.set_gravity(g)?;
        Ok(())
    })
}

/// Bind the particles within `within` m of the top or bottom wall to it (rough platens).
///
/// `within` is finite and >= 0 (0: the particles touching a wall). A bound particle moves
/// with its wall from now on, without turning, and the forces on it act on the wall. Writes how many particles this call bound to `*bound`. Bound particles are kept in
/// snapshots; velocities set on them later are replaced by their wall's at the next step.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_bind_to_walls(
    cell: *mut ShearcellCell,
    within: f64,
    bound: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_bind_to_walls", |c| {
        check_ptr(bound, "bound")?;
        let count = c.cell.bind_to_walls(finite(within, "within")?)?;
        // SAFETY: the caller's contract.
        unsafe { put(bound, count) }
    })
}

/// The number of particles bound to the walls (see `shearcell_cell_bind_to_walls`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_bound_count(
    cell: *const ShearcellCell,
    out: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_bound_count", |c| {
        // SAFETY: the caller's contract.
        unsafe { put(out, c.cell.bound_count()) }
    })
}

/// A summary: counts, capacity, time (s), time steps (s), geometry (m), last step, energy (J).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_info(
    cell: *const ShearcellCell,
    out: *mut ShearcellCellInfo,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_info", |c| {
        let k = &c.cell;
        let d = k.diagnostics();
        let info = ShearcellCellInfo {
            particles: k.len(),
            capacity: ShearcellCapacity::from_kernel(&k.capacity()),
            time: k.time(),
            steps: k.steps(),
            time_step: k.time_step(),
            stable_time_step: k.stable_time_step(),
            contact_time: k.contact_time(),
            length_x: k.length_x(),
            length_y: k.length_y(),
            bottom_z: k.bottom_z(),
            top_z: k.top_z(),
            gap: k.gap(),
            skin: k.skin(),
            gravity: k.gravity().to_array(),
            neighbour_builds: k.neighbour_builds(),
            pair_contacts: d.pair_contacts,
            wall_contacts: d.wall_contacts,
            max_overlap_ratio: d.max_overlap_ratio,
            rebuilt: d.rebuilt as u32,
            kinetic_energy: k.kinetic_energy(),
            velocity_gradient_imposed: k.imposed_velocity_gradient().is_some() as u32,
            protocol_active: c.protocol.is_some() as u32,
        };
        // SAFETY: the caller's contract.
        unsafe { put(out, info) }
    })
}
