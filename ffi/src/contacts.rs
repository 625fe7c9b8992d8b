//! The contact network: every current contact copied into a caller buffer (the kernel's
//! `ShearCell::for_each_contact`), with the usual `count` in/out, `BUFFER_TOO_SMALL` and the
//! size query (NULL `out`: `*count` receives the number of contacts).

use crate::cell::{ShearcellCell, with_cell};
use crate::guard::{room_for, size_query, slice_mut, write};
use crate::status::ShearcellStatus;
use crate::types::{SHEARCELL_MAX_PARTICLES, SHEARCELL_NO_WALL};
use shearcell_kernel::{Contact, ContactPartner};

/// One contact point: particle `particle` touching particle `other` or wall `wall`.
///
/// Signs: `normal` points from the partner (the other particle or the wall) towards
/// `particle`; `normal_force` and `tangential_force` are the force **on `particle`** (the
/// partner feels the opposite): `normal_force > 0` pushes them apart.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellContact {
    /// The particle (of a pair, the lower index).
    pub particle: usize,
    /// The other particle of a pair; SHEARCELL_MAX_PARTICLES (no particle) for a wall contact.
    pub other: usize,
    /// The wall (a `ShearcellWall`) of a wall contact; SHEARCELL_NO_WALL for a pair.
    pub wall: u32,
    /// Contact point, m (of a sphere: midway through its overlap).
    pub point: [f64; 3],
    /// Unit normal from the partner towards `particle`.
    pub normal: [f64; 3],
    /// Overlap along the normal, m (of a multi-point polyhedral contact: this point's share).
    pub overlap: f64,
    /// Normal force on `particle`, N (positive: repulsive).
    pub normal_force: f64,
    /// Tangential force on `particle`, N (normal to `normal`).
    pub tangential_force: [f64; 3],
}

impl ShearcellContact {
    fn from_kernel(c: &Contact) -> Self {
        let (other, wall) = match c.partner {
            ContactPartner::Particle(j) => (j, SHEARCELL_NO_WALL),
            ContactPartner::Wall(w) => (SHEARCELL_MAX_PARTICLES, w as u32),
        };
        ShearcellContact {
            particle: c.particle,
            other,
            wall,
            point: c.point.to_array(),
            normal: c.normal.to_array(),
            overlap: c.overlap,
            normal_force: c.normal_force,
            tangential_force: c.tangential_force.to_array(),
        }
    }
}

/// Copy the current contacts into `out` (`*count` in/out; NULL `out`: the count alone).
///
/// One entry per contact point (sphere pairs, sphere-wall, polyhedral pairs, polyhedron-wall),
/// with the forces the measurements use: re-evaluated from the current state, which does not
/// change. `*count` as for the particle buffers, in contacts.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_contacts(
    cell: *const ShearcellCell,
    out: *mut ShearcellContact,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_contacts", |c| {
        let n = c.cell.contacts(&mut []);
        // SAFETY: the caller's contract.
        if unsafe { size_query(out, count, || Ok(n), "out") }? {
            return Ok(());
        }
        // SAFETY: the caller's contract.
        unsafe { room_for(count, n, "the buffer holds", "contacts", "the cell") }?;
        // SAFETY: the caller's contract: room for at least `n` contacts.
        let buf = unsafe { slice_mut(out, n, "out") }?;
        let mut k = 0;
        c.cell.for_each_contact(|contact| {
            if let Some(slot) = buf.get_mut(k) {
                *slot = ShearcellContact::from_kernel(contact);
            }
            k += 1;
        });
        // SAFETY: checked.
        unsafe { write(count, n) };
        Ok(())
    })
}
