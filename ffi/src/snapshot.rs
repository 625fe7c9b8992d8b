//! Snapshots through the C ABI: the kernel's snapshot of the whole cell state and of the
//! protocol run that drives it (see the kernel's `snapshot` module for the format and what a
//! restore checks). A snapshot restores into any handle of enough capacity and the same shape
//! table — the one that wrote it, a fresh one, one in another process or on another MPI rank —
//! and continues bit for bit, the protocol included.

use crate::cell::{ShearcellCell, with_cell};
use crate::guard::{check_ptr, slice, slice_mut, write};
use crate::status::{Failure, ShearcellStatus};

/// Bytes a snapshot of this cell takes now (it grows with particles and contacts).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_snapshot_size(
    cell: *const ShearcellCell,
    out: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_snapshot_size", |c| {
        check_ptr(out, "out")?;
        // SAFETY: checked.
        unsafe { write(out, c.cell.snapshot_size_with_protocol(c.protocol.as_ref())) };
        Ok(())
    })
}

/// Write a snapshot of the whole state into `buffer` (`length` bytes; `*written`: bytes written).
///
/// Particles, contacts with their histories, walls, law, time step, counters, and the
/// protocol-run state. When `length` is too small nothing is written to `buffer`,
/// `*written` receives the size needed and the status is `SHEARCELL_STATUS_BUFFER_TOO_SMALL`.
/// The snapshot is plain bytes: copy it, store it, hand it to
/// `shearcell_cell_restore_snapshot`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_write_snapshot(
    cell: *const ShearcellCell,
    buffer: *mut u8,
    length: usize,
    written: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_write_snapshot", |c| {
        check_ptr(written, "written")?;
        check_ptr(buffer, "buffer")?;
        let needed = c.cell.snapshot_size_with_protocol(c.protocol.as_ref());
        if length < needed {
            // SAFETY: checked.
            unsafe { write(written, needed) };
            return Err(Failure::new(
                ShearcellStatus::BufferTooSmall,
                format!(
                    "the buffer holds {length} bytes, the snapshot needs {needed} (now in *written)"
                ),
            ));
        }
        // SAFETY: the caller's contract.
        let out = unsafe { slice_mut(buffer, length, "buffer") }?;
        c.cell
            .write_snapshot_with_protocol(c.protocol.as_ref(), &mut out[..needed])?;
        // SAFETY: checked.
        unsafe { write(written, needed) };
        Ok(())
    })
}

/// Restore a snapshot of exactly `length` bytes: afterwards the cell steps as the original did.
///
/// The cell is then in exactly the state it was in when `shearcell_cell_write_snapshot`
/// took the snapshot, and stepping it gives the same bits as the original run did.
/// The protocol run the snapshot holds, if any, drives the handle afterwards (a snapshot taken
/// without one leaves the handle without a protocol). It restores into any handle of enough
/// capacity and the same shape table: a fresh one, in another process, on another rank.
/// Everything is checked before anything changes: on failure (`SHEARCELL_STATUS_BAD_SNAPSHOT`
/// for a corrupted, truncated or foreign buffer, naming what is wrong;
/// `SHEARCELL_STATUS_CAPACITY_EXCEEDED` when this cell is too small) the cell is unchanged.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_restore_snapshot(
    cell: *mut ShearcellCell,
    buffer: *const u8,
    length: usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_restore_snapshot", |c| {
        // SAFETY: the caller's contract.
        let data = unsafe { slice(buffer, length, "buffer") }?;
        c.protocol = c.cell.restore_snapshot(data)?;
        Ok(())
    })
}

/// A 64-bit hash of the kernel state: equal states give equal hashes.
///
/// Positions, velocities, orientations, forces, contact histories, walls, law, time: two
/// runs (or a run and its replay after a rollback) can be compared bit for bit without
/// copying the state. The protocol-run state is not part of it (see
/// `shearcell_cell_protocol_state`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_state_hash(
    cell: *const ShearcellCell,
    out: *mut u64,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_state_hash", |c| {
        check_ptr(out, "out")?;
        // SAFETY: checked.
        unsafe { write(out, c.cell.state_hash()) };
        Ok(())
    })
}
