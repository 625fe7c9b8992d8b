//! The boundary discipline of snapshots: small buffers and bad bytes are refused without
//! changing the state; a rollback replays the same bits and protocol stage; a snapshot
//! continues in a fresh handle.

// Tables of (field name, accessor) pairs read best with their types spelled out.
#![allow(clippy::type_complexity)]

mod common;

use common::boundary::*;
use shearcell::*;
use std::ptr::{null, null_mut};

#[test]
fn snapshots_refuse_small_buffers_and_bad_bytes_without_changing_the_state() {
    let h = scenario();
    let mut size = 0;
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_snapshot_size",
        "out is NULL",
        || unsafe { shearcell_cell_snapshot_size(h.ptr(), null_mut()) },
    );
    assert_eq!(
        unsafe { shearcell_cell_snapshot_size(h.ptr(), &mut size) },
        S::Ok
    );
    let mut buf = vec![0xAAu8; size];
    let mut written = 0;
    let w = "shearcell_cell_write_snapshot";
    refused(&h, S::NullPointer, w, "buffer is NULL", || unsafe {
        shearcell_cell_write_snapshot(h.ptr(), null_mut(), size, &mut written)
    });
    refused(&h, S::NullPointer, w, "written is NULL", || unsafe {
        shearcell_cell_write_snapshot(h.ptr(), buf.as_mut_ptr(), size, null_mut())
    });
    for small in [0, 39, size - 1] {
        refused(&h, S::BufferTooSmall, w, "needs", || unsafe {
            shearcell_cell_write_snapshot(h.ptr(), buf.as_mut_ptr(), small, &mut written)
        });
        assert_eq!(written, size, "the size needed");
        assert!(buf.iter().all(|b| *b == 0xAA), "nothing written");
    }
    assert_eq!(
        unsafe { shearcell_cell_write_snapshot(h.ptr(), buf.as_mut_ptr(), size, &mut written) },
        S::Ok
    );
    assert_eq!(written, size);
    // Step on, so that a restore would be visible.
    assert_eq!(
        unsafe { shearcell_cell_protocol_step(h.ptr(), 2, null_mut()) },
        S::Ok
    );
    let r = "shearcell_cell_restore_snapshot";
    refused(&h, S::NullPointer, r, "buffer is NULL", || unsafe {
        shearcell_cell_restore_snapshot(h.ptr(), null(), size)
    });
    let corrupt = |at: usize| {
        let mut b = buf.clone();
        b[at] ^= 0x20;
        b
    };
    // Every header word is covered by the checksum: a flipped count, flag, length or
    // fingerprint is refused as corrupted (issue 18: bytes 87 and 95 of a snapshot once made
    // the restore panic), never as a capacity problem or a panic.
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (Vec::new(), "shorter than its header"),
        (buf[..20].to_vec(), "shorter than its header"),
        (buf[..size - 8].to_vec(), "length does not match"),
        ([buf.clone(), vec![0; 8]].concat(), "length does not match"),
        (corrupt(0), "magic"),
        (corrupt(8), "format version"),
        (corrupt(16), "layout tag"),
        (corrupt(24), "checksum"),
        (corrupt(47), "checksum"),
        (corrupt(64), "checksum"),
        (corrupt(80), "checksum"),
        (corrupt(87), "checksum"),
        (corrupt(95), "checksum"),
        (corrupt(size / 2 + 40), "checksum"),
        (corrupt(size - 1), "checksum"),
    ];
    for (bytes, needle) in &cases {
        refused(&h, S::BadSnapshot, r, needle, || unsafe {
            shearcell_cell_restore_snapshot(h.ptr(), bytes.as_ptr(), bytes.len())
        });
    }
    // Every single byte of the header, flipped, is refused as bad and changes nothing.
    for at in 0..96 {
        let bytes = corrupt(at);
        let before = state(&h);
        let st = unsafe { shearcell_cell_restore_snapshot(h.ptr(), bytes.as_ptr(), bytes.len()) };
        assert_eq!(st, S::BadSnapshot, "byte {at}");
        assert_eq!(state(&h), before, "byte {at}");
    }
    // A snapshot without a protocol into a cell that is too small.
    let small = lattice([1, 1, 1], None);
    let plain = snapshot(&stepped_lattice());
    refused(
        &small,
        S::CapacityExceeded,
        r,
        "to restore the snapshot",
        || unsafe { shearcell_cell_restore_snapshot(small.ptr(), plain.as_ptr(), plain.len()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_state_hash",
        "out is NULL",
        || unsafe { shearcell_cell_state_hash(h.ptr(), null_mut()) },
    );
}

#[test]
fn a_protocol_rollback_replays_the_same_bits_and_stage() {
    let h = scenario();
    let snap = snapshot(&h);
    let before = state(&h);
    let steps = if cfg!(miri) { 3 } else { 400 };
    assert_eq!(
        unsafe { shearcell_cell_protocol_step(h.ptr(), steps, null_mut()) },
        S::Ok
    );
    let first = state(&h);
    assert_ne!(first, before);
    assert_eq!(
        unsafe { shearcell_cell_restore_snapshot(h.ptr(), snap.as_ptr(), snap.len()) },
        S::Ok
    );
    assert_eq!(state(&h), before, "restored: hash, info and protocol stage");
    assert_eq!(
        unsafe { shearcell_cell_protocol_step(h.ptr(), steps, null_mut()) },
        S::Ok
    );
    assert_eq!(state(&h), first, "the replay is bit-identical");

    // Another handle that ran the same sample and protocol as far can take the snapshot.
    let other = scenario();
    assert_eq!(
        unsafe { shearcell_cell_restore_snapshot(other.ptr(), snap.as_ptr(), snap.len()) },
        S::Ok
    );
    assert_eq!(state(&other), before);
    // So can a fresh, empty handle of enough capacity: the snapshot holds the protocol run,
    // and the fresh handle continues it bit for bit.
    let mut fresh = null_mut();
    let def = cell_def([4, 2, 2]);
    let cap = capacity(SCENARIO_PARTICLES);
    assert_eq!(
        unsafe { shearcell_cell_create(&def, &cap, &mut fresh, null_mut()) },
        S::Ok
    );
    let fresh = Handle(fresh);
    assert_eq!(
        unsafe { shearcell_cell_restore_snapshot(fresh.ptr(), snap.as_ptr(), snap.len()) },
        S::Ok
    );
    assert_eq!(state(&fresh), before, "hash, info and protocol stage");
    assert_eq!(
        unsafe { shearcell_cell_protocol_step(fresh.ptr(), steps, null_mut()) },
        S::Ok
    );
    assert_eq!(
        state(&fresh),
        first,
        "the fresh handle continues bit for bit"
    );
    // A cell too small for it refuses it by name, unchanged.
    let hand = lattice([5, 2, 2], None);
    let r = "shearcell_cell_restore_snapshot";
    refused(
        &hand,
        S::CapacityExceeded,
        r,
        "to restore the snapshot",
        || unsafe { shearcell_cell_restore_snapshot(hand.ptr(), snap.as_ptr(), snap.len()) },
    );
    // A snapshot without a protocol restores anywhere it fits and leaves no protocol.
    let plain = lattice([4, 1, 1], None);
    assert_eq!(
        unsafe { shearcell_cell_step(plain.ptr(), 2, null_mut()) },
        S::Ok
    );
    let plain_snap = snapshot(&plain);
    assert_eq!(
        unsafe { shearcell_cell_restore_snapshot(h.ptr(), plain_snap.as_ptr(), plain_snap.len()) },
        S::Ok
    );
    assert_eq!(hash(&h), hash(&plain));
    let mut ps = unsafe { std::mem::zeroed::<ShearcellProtocolState>() };
    assert_eq!(
        unsafe { shearcell_cell_protocol_state(h.ptr(), &mut ps) },
        S::Ok
    );
    assert_eq!(ps.active, 0);
    // ... and the protocol state can be restored again afterwards.
    assert_eq!(
        unsafe { shearcell_cell_restore_snapshot(h.ptr(), snap.as_ptr(), snap.len()) },
        S::Ok
    );
    assert_eq!(state(&h), before);
}
