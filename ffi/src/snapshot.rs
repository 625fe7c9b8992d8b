//! Snapshots through the C ABI: the kernel's snapshot (the whole cell state, exact restore)
//! framed with what the handle adds, namely which protocol-run state drove the cell.
//!
//! Layout (little-endian), `HEADER` bytes then the kernel snapshot:
//!
//! | bytes  | content                                                            |
//! |--------|--------------------------------------------------------------------|
//! | 0..8   | magic `"SCFFISN\0"`                                                 |
//! | 8..12  | framing version (`FFI_SNAPSHOT_FORMAT`)                             |
//! | 12..16 | flags: bit 0 set when a protocol drove the cell                    |
//! | 16..24 | fingerprint of the protocol-run state (0 without a protocol)        |
//! | 24..32 | length of the kernel snapshot                                       |
//! | 32..40 | reserved (0)                                                        |
//!
//! The kernel cannot serialise a `ProtocolRun` (its fields are private). A handle therefore
//! remembers the distinct protocol-run states it has been in (a handful per run) and a
//! snapshot records the fingerprint of the current one: restoring finds it again, so a
//! rollback replays the protocol exactly. A snapshot taken under a protocol can be restored
//! into any handle that has been in that protocol-run state (the one that wrote it, or one
//! that ran the same sample and protocol that far); elsewhere it is refused with
//! `SHEARCELL_STATUS_INVALID_STATE`. A snapshot taken without a protocol restores anywhere the
//! capacity allows and leaves the handle without a protocol.

use crate::cell::{Inner, ShearcellCell, with_cell};
use crate::defaults::FFI_SNAPSHOT_FORMAT;
use crate::guard::{check_ptr, slice, slice_mut, write};
use crate::status::{Failure, ShearcellStatus};
use shearcell_kernel::ProtocolRun;

const MAGIC: [u8; 8] = *b"SCFFISN\0";
/// Bytes of the framing header.
pub(crate) const HEADER: usize = 40;
const FLAG_PROTOCOL: u32 = 1;

/// A 64-bit fingerprint of a protocol-run state: FNV-1a over its `Debug` text (which prints
/// every field, floats exactly), never 0.
pub(crate) fn fingerprint(run: &ProtocolRun) -> u64 {
    let text = format!("{run:?}");
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h.max(1)
}

fn size(c: &Inner) -> usize {
    HEADER + c.cell.snapshot_size()
}

fn bad(what: &str) -> Failure {
    Failure::new(ShearcellStatus::BadSnapshot, what.to_string())
}

fn word32(data: &[u8], at: usize) -> u32 {
    let mut b = [0u8; 4];
    b.copy_from_slice(&data[at..at + 4]);
    u32::from_le_bytes(b)
}

fn word(data: &[u8], at: usize) -> u64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&data[at..at + 8]);
    u64::from_le_bytes(b)
}

/// Bytes a snapshot of this cell takes now (it grows with particles and contacts).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_snapshot_size(
    cell: *const ShearcellCell,
    out: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_snapshot_size", |c| {
        check_ptr(out, "out")?;
        // SAFETY: checked.
        unsafe { write(out, size(c)) };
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
        let needed = size(c);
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
        let (flags, print) = match &c.protocol {
            Some(run) => (FLAG_PROTOCOL, fingerprint(run)),
            None => (0, 0),
        };
        let kernel_len = needed - HEADER;
        c.cell.write_snapshot(&mut out[HEADER..needed])?;
        out[0..8].copy_from_slice(&MAGIC);
        out[8..12].copy_from_slice(&FFI_SNAPSHOT_FORMAT.to_le_bytes());
        out[12..16].copy_from_slice(&flags.to_le_bytes());
        out[16..24].copy_from_slice(&print.to_le_bytes());
        out[24..32].copy_from_slice(&(kernel_len as u64).to_le_bytes());
        out[32..40].copy_from_slice(&0u64.to_le_bytes());
        // SAFETY: checked.
        unsafe { write(written, needed) };
        Ok(())
    })
}

/// Restore a snapshot of exactly `length` bytes: afterwards the cell steps as the original did.
///
/// The cell is then in exactly the state it was in when `shearcell_cell_write_snapshot`
/// took the snapshot, and stepping it gives the same bits as the original run did.
/// Everything is checked before anything changes: on failure (`SHEARCELL_STATUS_BAD_SNAPSHOT` for a
/// corrupted, truncated or foreign buffer, `SHEARCELL_STATUS_CAPACITY_EXCEEDED` when this
/// cell is too small, `SHEARCELL_STATUS_INVALID_STATE` for a protocol-run state this handle
/// has never been in) the cell is unchanged.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_restore_snapshot(
    cell: *mut ShearcellCell,
    buffer: *const u8,
    length: usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_restore_snapshot", |c| {
        // SAFETY: the caller's contract.
        let data = unsafe { slice(buffer, length, "buffer") }?;
        if data.len() < HEADER {
            return Err(bad("shorter than the snapshot header"));
        }
        if data[0..8] != MAGIC {
            return Err(bad("not a shearcell C-ABI snapshot (magic)"));
        }
        let version = word32(data, 8);
        if version != FFI_SNAPSHOT_FORMAT {
            return Err(bad(&format!(
                "snapshot framing version {version}, this library reads {FFI_SNAPSHOT_FORMAT}"
            )));
        }
        let flags = word32(data, 12);
        if flags & !FLAG_PROTOCOL != 0 {
            return Err(bad("unknown snapshot flags"));
        }
        let print = word(data, 16);
        let kernel_len = word(data, 24);
        if word(data, 32) != 0 {
            return Err(bad("reserved header field is not zero"));
        }
        if (data.len() - HEADER) as u64 != kernel_len {
            return Err(bad("length does not match its header"));
        }
        let protocol = if flags & FLAG_PROTOCOL != 0 {
            let run = c
                .seen_runs
                .iter()
                .rev()
                .find(|r| fingerprint(r) == print)
                .copied();
            match run {
                Some(run) => Some(run),
                None => {
                    return Err(Failure::new(
                        ShearcellStatus::InvalidState,
                        "the snapshot was taken while the paper's protocol drove the cell, in a \
                         protocol-run state this handle has never been in (restore it into the \
                         handle that wrote it)",
                    ));
                }
            }
        } else {
            None
        };
        c.cell.restore_snapshot(&data[HEADER..])?;
        c.protocol = protocol;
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
