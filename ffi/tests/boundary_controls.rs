//! The boundary discipline of driving a cell by hand: walls, the contact law, the time
//! step and gravity refuse bad values and leave the state unchanged.

// Tables of (field name, accessor) pairs read best with their types spelled out.
#![allow(clippy::type_complexity)]

mod common;

use common::boundary::*;
use shearcell::*;
use std::ptr::{null, null_mut};

#[test]
fn walls_law_and_time_step_refuse_bad_values() {
    let h = stepped_lattice();
    let v = vec3([0.1, 0.0, 0.0]);
    for wall in [4, 5, u32::MAX] {
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_wall_velocity",
            "wall",
            || unsafe { shearcell_cell_set_wall_velocity(h.ptr(), wall, v) },
        );
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_wall_load",
            "wall",
            || unsafe { shearcell_cell_set_wall_load(h.ptr(), wall, 1.0, 1.0) },
        );
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_wall_kinematic",
            "wall",
            || unsafe { shearcell_cell_set_wall_kinematic(h.ptr(), wall) },
        );
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_wall_enabled",
            "wall",
            || unsafe { shearcell_cell_set_wall_enabled(h.ptr(), wall, 1) },
        );
        let mut ws = unsafe { std::mem::zeroed::<ShearcellWallState>() };
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_wall_state",
            "wall",
            || unsafe { shearcell_cell_wall_state(h.ptr(), wall, &mut ws) },
        );
    }
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_wall_state",
        "out is NULL",
        || unsafe { shearcell_cell_wall_state(h.ptr(), 0, null_mut()) },
    );
    for (x, want) in BAD_FLOATS {
        for k in 0..3 {
            let bad = with_component(v, k, x);
            refused(
                &h,
                want,
                "shearcell_cell_set_wall_velocity",
                &format!("velocity.{}", ["x", "y", "z"][k]),
                || unsafe { shearcell_cell_set_wall_velocity(h.ptr(), 1, bad) },
            );
        }
        refused(
            &h,
            want,
            "shearcell_cell_set_wall_load",
            "mass",
            || unsafe { shearcell_cell_set_wall_load(h.ptr(), 0, x, 1.0) },
        );
        refused(
            &h,
            want,
            "shearcell_cell_set_wall_load",
            "load",
            || unsafe { shearcell_cell_set_wall_load(h.ptr(), 0, 1.0, x) },
        );
        refused(
            &h,
            want,
            "shearcell_cell_set_time_step",
            "time step",
            || unsafe { shearcell_cell_set_time_step(h.ptr(), x) },
        );
        refused(
            &h,
            want,
            "shearcell_cell_protocol_record_k0",
            "k0",
            || unsafe { shearcell_cell_protocol_record_k0(h.ptr(), x) },
        );
        for k in 0..3 {
            let g = with_component(vec3([0.0; 3]), k, x);
            refused(
                &h,
                want,
                "shearcell_cell_set_gravity",
                &format!("gravity.{}", ["x", "y", "z"][k]),
                || unsafe { shearcell_cell_set_gravity(h.ptr(), g) },
            );
        }
        refused(
            &h,
            want,
            "shearcell_cell_set_friction",
            "particle",
            || unsafe { shearcell_cell_set_friction(h.ptr(), x, 0.5, 0.5) },
        );
        refused(
            &h,
            want,
            "shearcell_cell_set_friction",
            "side_wall",
            || unsafe { shearcell_cell_set_friction(h.ptr(), 0.5, 0.5, x) },
        );
    }
    for mass in [0.0, -1.0] {
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_wall_load",
            "wall mass",
            || unsafe { shearcell_cell_set_wall_load(h.ptr(), 0, mass, 1.0) },
        );
    }
    refused(
        &h,
        S::OutOfRange,
        "shearcell_cell_set_wall_enabled",
        "enabled",
        || unsafe { shearcell_cell_set_wall_enabled(h.ptr(), 2, 2) },
    );
    refused(
        &h,
        S::InvalidState,
        "shearcell_cell_set_wall_enabled",
        "cannot be disabled",
        || unsafe { shearcell_cell_set_wall_enabled(h.ptr(), ShearcellWall::Top as u32, 0) },
    );
    for dt in [0.0, -1e-6] {
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_time_step",
            "time step",
            || unsafe { shearcell_cell_set_time_step(h.ptr(), dt) },
        );
    }
    refused(
        &h,
        S::UnstableTimeStep,
        "shearcell_cell_set_time_step",
        "exceeds the stable limit",
        || unsafe { shearcell_cell_set_time_step(h.ptr(), 1.0) },
    );
    refused(
        &h,
        S::OutOfRange,
        "shearcell_cell_set_friction",
        "wall_friction",
        || unsafe { shearcell_cell_set_friction(h.ptr(), 0.5, -0.5, 0.5) },
    );
    // The admissible overlap: a positive fraction of the smallest radius (infinity: off).
    for bad in [0.0, -1.0, f64::NAN] {
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_admissible_overlap",
            "admissible overlap",
            || unsafe { shearcell_cell_set_admissible_overlap(h.ptr(), bad) },
        );
    }
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_admissible_overlap",
        "out is NULL",
        || unsafe { shearcell_cell_admissible_overlap(h.ptr(), null_mut()) },
    );
    let mut limit = 0.0;
    assert_eq!(
        unsafe { shearcell_cell_admissible_overlap(h.ptr(), &mut limit) },
        S::Ok
    );
    assert_eq!(limit, 0.5 * RADIUS, "half the radius by default");
    assert_eq!(
        unsafe { shearcell_cell_set_admissible_overlap(h.ptr(), 0.25) },
        S::Ok
    );
    assert_eq!(
        unsafe { shearcell_cell_admissible_overlap(h.ptr(), &mut limit) },
        S::Ok
    );
    assert_eq!(limit, 0.25 * RADIUS);
    for f in [
        "shearcell_cell_time_step",
        "shearcell_cell_stable_time_step",
    ] {
        refused(&h, S::NullPointer, f, "out is NULL", || unsafe {
            if f == "shearcell_cell_time_step" {
                shearcell_cell_time_step(h.ptr(), null_mut())
            } else {
                shearcell_cell_stable_time_step(h.ptr(), null_mut())
            }
        });
    }
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_law",
        "out is NULL",
        || unsafe { shearcell_cell_law(h.ptr(), null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_set_law",
        "law is NULL",
        || unsafe { shearcell_cell_set_law(h.ptr(), null()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_info",
        "out is NULL",
        || unsafe { shearcell_cell_info(h.ptr(), null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_protocol_state",
        "out is NULL",
        || unsafe { shearcell_cell_protocol_state(h.ptr(), null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_protocol_start",
        "protocol is NULL",
        || unsafe { shearcell_cell_protocol_start(h.ptr(), null()) },
    );
    let mut law = unsafe { std::mem::zeroed::<ShearcellContactLaw>() };
    assert_eq!(unsafe { shearcell_cell_law(h.ptr(), &mut law) }, S::Ok);
    for (name, field) in law_fields() {
        for (x, want) in BAD_FLOATS {
            let mut l = law;
            *field(&mut l) = x;
            refused(&h, want, "shearcell_cell_set_law", name, || unsafe {
                shearcell_cell_set_law(h.ptr(), &l)
            });
        }
    }
    let mut l = law;
    l.damping_kind = 5;
    refused(
        &h,
        S::OutOfRange,
        "shearcell_cell_set_law",
        "damping_kind",
        || unsafe { shearcell_cell_set_law(h.ptr(), &l) },
    );
    let mut l = law;
    l.clip_normal_force = 2;
    refused(
        &h,
        S::OutOfRange,
        "shearcell_cell_set_law",
        "clip_normal_force",
        || unsafe { shearcell_cell_set_law(h.ptr(), &l) },
    );
    let s = sample(8);
    let mut p = protocol(&s);
    p.shear_rate = f64::NAN;
    refused(
        &h,
        S::NotFinite,
        "shearcell_cell_protocol_start",
        "shear_rate",
        || unsafe { shearcell_cell_protocol_start(h.ptr(), &p) },
    );
    // Accepted vectors arrive as {x, y, z}.
    let mut info = unsafe { std::mem::zeroed::<ShearcellCellInfo>() };
    let mut ws = unsafe { std::mem::zeroed::<ShearcellWallState>() };
    unsafe {
        assert_eq!(
            shearcell_cell_set_gravity(h.ptr(), vec3([0.5, -1.0, 2.0])),
            S::Ok
        );
        assert_eq!(shearcell_cell_info(h.ptr(), &mut info), S::Ok);
        assert_eq!(
            shearcell_cell_set_wall_velocity(h.ptr(), 1, vec3([0.25, -0.5, 0.0])),
            S::Ok
        );
        assert_eq!(shearcell_cell_wall_state(h.ptr(), 1, &mut ws), S::Ok);
    }
    assert_eq!(info.gravity, [0.5, -1.0, 2.0]);
    assert_eq!(ws.velocity, [0.25, -0.5, 0.0]);
}

#[test]
fn binding_to_the_walls_refuses_bad_values_and_counts_what_it_binds() {
    let h = stepped_lattice();
    let mut bound = usize::MAX;
    for (x, want) in [
        (f64::NAN, S::NotFinite),
        (f64::INFINITY, S::NotFinite),
        (-1e-3, S::OutOfRange),
    ] {
        refused(
            &h,
            want,
            "shearcell_cell_bind_to_walls",
            "within",
            || unsafe { shearcell_cell_bind_to_walls(h.ptr(), x, &mut bound) },
        );
    }
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_bind_to_walls",
        "bound is NULL",
        || unsafe { shearcell_cell_bind_to_walls(h.ptr(), 1.0, null_mut()) },
    );
    let mut count = usize::MAX;
    unsafe {
        assert_eq!(shearcell_cell_bound_count(h.ptr(), &mut count), S::Ok);
        assert_eq!(count, 0);
        // Everything within a cell height of a wall: every particle.
        assert_eq!(
            shearcell_cell_bind_to_walls(h.ptr(), 1.0, &mut bound),
            S::Ok
        );
        let mut info = std::mem::zeroed::<ShearcellCellInfo>();
        assert_eq!(shearcell_cell_info(h.ptr(), &mut info), S::Ok);
        assert_eq!(bound, info.particles);
        assert_eq!(shearcell_cell_bound_count(h.ptr(), &mut count), S::Ok);
        assert_eq!(count, bound);
        assert_eq!(
            shearcell_cell_bind_to_walls(h.ptr(), 1.0, &mut bound),
            S::Ok
        );
        assert_eq!(bound, 0, "binding again binds nothing new");
        assert_eq!(shearcell_cell_step(h.ptr(), 3, null_mut()), S::Ok);
        assert_eq!(
            shearcell_cell_bound_count(null(), &mut count),
            S::NullPointer
        );
    }
}
