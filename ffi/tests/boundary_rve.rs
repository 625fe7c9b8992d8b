//! The boundary discipline of the representative-volume calls: bad gradients are refused,
//! and a failed strain increment is rolled back to the state before the call.

// Tables of (field name, accessor) pairs read best with their types spelled out.
#![allow(clippy::type_complexity)]

mod common;

use common::boundary::*;
use shearcell::*;
use std::ptr::{null, null_mut};

#[test]
fn rve_controls_refuse_bad_gradients_and_roll_back_a_failed_increment() {
    let h = stepped_lattice();
    let mut l = [0.0; 9];
    l[2] = 0.1;
    let mut m = unsafe { std::mem::zeroed::<ShearcellMeasurement>() };
    let f = "shearcell_cell_impose_velocity_gradient";
    refused(&h, S::NullPointer, f, "l is NULL", || unsafe {
        shearcell_cell_impose_velocity_gradient(h.ptr(), null(), 0)
    });
    refused(&h, S::OutOfRange, f, "affine", || unsafe {
        shearcell_cell_impose_velocity_gradient(h.ptr(), l.as_ptr(), 2)
    });
    for k in [3, 6] {
        let mut bad = l;
        bad[k] = 0.1;
        refused(&h, S::OutOfRange, f, "dv_y/dx", || unsafe {
            shearcell_cell_impose_velocity_gradient(h.ptr(), bad.as_ptr(), 0)
        });
    }
    let g = "shearcell_cell_apply_strain_increment";
    refused(&h, S::NullPointer, g, "dh is NULL", || unsafe {
        shearcell_cell_apply_strain_increment(h.ptr(), null(), 5, 0, &mut m)
    });
    refused(&h, S::NullPointer, g, "out is NULL", || unsafe {
        shearcell_cell_apply_strain_increment(h.ptr(), l.as_ptr(), 5, 0, null_mut())
    });
    refused(&h, S::OutOfRange, g, "affine", || unsafe {
        shearcell_cell_apply_strain_increment(h.ptr(), l.as_ptr(), 5, 3, &mut m)
    });
    for n in [0, SHEARCELL_MAX_STEPS_PER_CALL + 1, usize::MAX] {
        refused(&h, S::OutOfRange, g, "steps", || unsafe {
            shearcell_cell_apply_strain_increment(h.ptr(), l.as_ptr(), n, 0, &mut m)
        });
    }
    for (x, want) in BAD_FLOATS {
        for k in 0..9 {
            let mut bad = l;
            bad[k] = x;
            refused(&h, want, f, &format!("l[{k}]"), || unsafe {
                shearcell_cell_impose_velocity_gradient(h.ptr(), bad.as_ptr(), 0)
            });
            refused(&h, want, g, &format!("dh[{k}]"), || unsafe {
                shearcell_cell_apply_strain_increment(h.ptr(), bad.as_ptr(), 5, 0, &mut m)
            });
        }
    }
    // Finite dh whose rate overflows.
    let mut huge = [0.0; 9];
    huge[2] = 1e308;
    refused(
        &h,
        S::NotFinite,
        g,
        "dh / (steps * time_step) is NaN or infinite",
        || unsafe { shearcell_cell_apply_strain_increment(h.ptr(), huge.as_ptr(), 5, 0, &mut m) },
    );
    // The kernel refuses dv_y/dx after the rollback snapshot was taken: rolled back.
    let mut bad = l;
    bad[3] = 1e-3;
    refused(
        &h,
        S::OutOfRange,
        g,
        "restored to its state before the call",
        || unsafe { shearcell_cell_apply_strain_increment(h.ptr(), bad.as_ptr(), 5, 0, &mut m) },
    );
    let mut out = [0.0; 9];
    let mut active = 0;
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_velocity_gradient",
        "out is NULL",
        || unsafe { shearcell_cell_velocity_gradient(h.ptr(), null_mut(), &mut active) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_velocity_gradient",
        "active is NULL",
        || unsafe { shearcell_cell_velocity_gradient(h.ptr(), out.as_mut_ptr(), null_mut()) },
    );

    // A failure during the steps (the neighbour list overflows at the first build) is rolled
    // back: the state is the one before the call, bit for bit.
    let cap = ShearcellCapacity {
        sphere_pairs: 0,
        ..capacity(N)
    };
    let tight = lattice(DIMS, Some(cap));
    let mut dt = 0.0;
    assert_eq!(
        unsafe { shearcell_cell_time_step(tight.ptr(), &mut dt) },
        S::Ok
    );
    refused(&tight, S::CapacityExceeded, g, "restored", || unsafe {
        shearcell_cell_apply_strain_increment(tight.ptr(), l.as_ptr(), 3, 1, &mut m)
    });

    // The good path: the gradient is imposed, reported, and released.
    let steps = if cfg!(miri) { 2 } else { 20 };
    assert_eq!(
        unsafe { shearcell_cell_apply_strain_increment(h.ptr(), l.as_ptr(), steps, 1, &mut m) },
        S::Ok
    );
    assert!(m.stress.iter().all(|x| x.is_finite()));
    unsafe {
        assert_eq!(
            shearcell_cell_velocity_gradient(h.ptr(), out.as_mut_ptr(), &mut active),
            S::Ok
        );
        assert_eq!(active, 1);
        let mut dt = 0.0;
        shearcell_cell_time_step(h.ptr(), &mut dt);
        assert_eq!(out[2], l[2] / (steps as f64 * dt), "L = dh / (steps dt)");
        assert_eq!(out[0], 0.0);
        // A protocol step is refused while a gradient is imposed (this cell has none anyway).
        assert_eq!(shearcell_cell_release_velocity_gradient(h.ptr()), S::Ok);
        assert_eq!(
            shearcell_cell_velocity_gradient(h.ptr(), out.as_mut_ptr(), &mut active),
            S::Ok
        );
        assert_eq!(active, 0);
        assert_eq!(out, [0.0; 9]);
    }
}
