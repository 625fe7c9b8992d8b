//! The boundary discipline of the stepping calls and the protocol: bad counts, unstable or
//! unset time steps, a missing protocol, a failure part-way through a run, K0.

// Tables of (field name, accessor) pairs read best with their types spelled out.
#![allow(clippy::type_complexity)]

mod common;

use common::boundary::*;
use shearcell::*;
use std::ptr::null_mut;

#[test]
fn stepping_refuses_bad_counts_unstable_steps_and_missing_protocols() {
    let h = stepped_lattice();
    for f in ["shearcell_cell_step", "shearcell_cell_protocol_step"] {
        for n in [
            0,
            SHEARCELL_MAX_STEPS_PER_CALL + 1,
            usize::MAX,
            -1isize as usize,
        ] {
            let mut done = 77;
            refused(&h, S::OutOfRange, f, "count", || unsafe {
                if f == "shearcell_cell_step" {
                    shearcell_cell_step(h.ptr(), n, &mut done)
                } else {
                    shearcell_cell_protocol_step(h.ptr(), n, &mut done)
                }
            });
            assert_eq!(done, 77, "steps_done untouched when refused up front");
        }
    }
    refused(
        &h,
        S::Misaligned,
        "shearcell_cell_step",
        "steps_done",
        || unsafe { shearcell_cell_step(h.ptr(), 1, std::ptr::without_provenance_mut::<usize>(1)) },
    );
    refused(
        &h,
        S::InvalidState,
        "shearcell_cell_protocol_step",
        "no protocol",
        || unsafe { shearcell_cell_protocol_step(h.ptr(), 1, null_mut()) },
    );
    refused(
        &h,
        S::InvalidState,
        "shearcell_cell_protocol_record_k0",
        "no protocol",
        || unsafe { shearcell_cell_protocol_record_k0(h.ptr(), 0.5) },
    );
    // Unstable: the time step set at the limit, then a lighter particle lowers the limit.
    let h = lattice(
        DIMS,
        Some(ShearcellCapacity {
            particles: N + 1,
            ..capacity(N + 1)
        }),
    );
    let mut limit = 0.0;
    unsafe {
        assert_eq!(shearcell_cell_stable_time_step(h.ptr(), &mut limit), S::Ok);
        assert_eq!(shearcell_cell_set_time_step(h.ptr(), limit), S::Ok);
        let mut small = sphere_def();
        small.radius = 0.5e-3;
        small.position = [0.5 * SPACING, 0.5 * SPACING, 1.0 * SPACING];
        let mut i = 0;
        assert_eq!(shearcell_cell_add_sphere(h.ptr(), &small, &mut i), S::Ok);
    }
    let mut done = 77;
    refused(
        &h,
        S::UnstableTimeStep,
        "shearcell_cell_step",
        "exceeds the stable limit",
        || unsafe { shearcell_cell_step(h.ptr(), 5, &mut done) },
    );
    assert_eq!(done, 0, "steps_done is written on a stepping failure");
    // An empty cell has no time step.
    let def = cell_def(DIMS);
    let cap = capacity(4);
    let mut e = null_mut();
    assert_eq!(
        unsafe { shearcell_cell_create(&def, &cap, &mut e, null_mut()) },
        S::Ok
    );
    let e = Handle(e);
    refused(
        &e,
        S::UnstableTimeStep,
        "shearcell_cell_step",
        "no time step is set",
        || unsafe { shearcell_cell_step(e.ptr(), 1, null_mut()) },
    );
    let s = sample(8);
    let p = protocol(&s);
    refused(
        &e,
        S::InvalidState,
        "shearcell_cell_protocol_start",
        "particles",
        || unsafe { shearcell_cell_protocol_start(e.ptr(), &p) },
    );
}

#[test]
fn a_failure_part_way_through_a_run_reports_the_steps_done() {
    // No room for neighbour pairs: the first step's neighbour build fails.
    let cap = ShearcellCapacity {
        sphere_pairs: 0,
        ..capacity(N)
    };
    let h = lattice(DIMS, Some(cap));
    let mut done = 77;
    let s = unsafe { shearcell_cell_step(h.ptr(), 10, &mut done) };
    assert_eq!(s, S::CapacityExceeded);
    assert_eq!(done, 0);
    let msg = last_error(&h);
    assert!(msg.contains("after 0 of 10 steps"), "{msg}");
}

#[test]
fn k0_is_recorded_once_and_reported() {
    let h = scenario();
    let mut ps = unsafe { std::mem::zeroed::<ShearcellProtocolState>() };
    unsafe {
        assert_eq!(shearcell_cell_protocol_state(h.ptr(), &mut ps), S::Ok);
        assert_eq!((ps.active, ps.k0_valid), (1, 0));
        assert!(ps.k0.is_nan());
        assert!(ps.wall_mass > 0.0);
        assert_eq!(shearcell_cell_protocol_record_k0(h.ptr(), 0.45), S::Ok);
        assert_eq!(shearcell_cell_protocol_record_k0(h.ptr(), 0.9), S::Ok);
        assert_eq!(shearcell_cell_protocol_state(h.ptr(), &mut ps), S::Ok);
        assert_eq!((ps.k0_valid, ps.k0), (1, 0.45));
    }
}

/// Issue 18: an absurd body force once drove a sphere 159 radii through the bottom wall and
/// the step said OK. Now the step is refused before anything changes, naming the overlap
/// limit, and the cell steps on once the force is reasonable again.
#[test]
fn a_step_that_would_overrun_the_admissible_overlap_is_refused_unchanged() {
    let h = stepped_lattice();
    for g in [-1e8, -1e300] {
        let gravity = ShearcellVec3 {
            x: 0.0,
            y: 0.0,
            z: g,
        };
        assert_eq!(
            unsafe { shearcell_cell_set_gravity(h.ptr(), gravity) },
            S::Ok
        );
        let mut done = 77;
        refused(
            &h,
            S::NumericalInstability,
            "shearcell_cell_step",
            "admissible",
            || unsafe { shearcell_cell_step(h.ptr(), 1, &mut done) },
        );
        assert_eq!(done, 0);
    }
    let calm = ShearcellVec3 {
        x: 0.0,
        y: 0.0,
        z: -9.81,
    };
    assert_eq!(unsafe { shearcell_cell_set_gravity(h.ptr(), calm) }, S::Ok);
    assert_eq!(
        unsafe { shearcell_cell_step(h.ptr(), 10, null_mut()) },
        S::Ok
    );
}
