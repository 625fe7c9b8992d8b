//! What a host needs beyond stepping, through the C ABI: the contact query (size query,
//! small buffers, values), per-particle edits, the automatic time step switched back on,
//! and panics kept off the host's stderr.

mod common;

use common::boundary::*;
use shearcell::*;
use std::ptr::null_mut;

fn zero_contact() -> ShearcellContact {
    ShearcellContact {
        particle: 0,
        other: 0,
        wall: 0,
        point: [0.0; 3],
        normal: [0.0; 3],
        overlap: 0.0,
        normal_force: 0.0,
        tangential_force: [0.0; 3],
    }
}

/// Two spheres pressed together above the bottom wall, the lower one touching it.
fn pressed_pair() -> Handle {
    let def = cell_def(DIMS);
    let cap = capacity(4);
    let mut h = null_mut();
    assert_eq!(
        unsafe { shearcell_cell_create(&def, &cap, &mut h, null_mut()) },
        S::Ok
    );
    let h = Handle(h);
    let mut a = sphere_def();
    a.position = [SPACING, SPACING, RADIUS - 1e-6];
    let mut b = a;
    b.position[2] = 3.0 * RADIUS - 1e-6 - 1e-5;
    let mut i = 0;
    unsafe {
        assert_eq!(shearcell_cell_add_sphere(h.ptr(), &a, &mut i), S::Ok);
        assert_eq!(shearcell_cell_add_sphere(h.ptr(), &b, &mut i), S::Ok);
        assert_eq!(shearcell_cell_step(h.ptr(), 1, null_mut()), S::Ok);
    }
    h
}

fn contacts(h: &Handle) -> Vec<ShearcellContact> {
    let mut n = 0;
    assert_eq!(
        unsafe { shearcell_cell_contacts(h.ptr(), null_mut(), &mut n) },
        S::Ok
    );
    let mut out = vec![zero_contact(); n];
    let mut count = n;
    assert_eq!(
        unsafe { shearcell_cell_contacts(h.ptr(), out.as_mut_ptr(), &mut count) },
        S::Ok
    );
    assert_eq!(count, n);
    out
}

#[test]
fn the_contact_query_sizes_copies_and_refuses_small_buffers() {
    let h = pressed_pair();
    let before = hash(&h);
    let all = contacts(&h);
    assert_eq!(all.len(), 2, "{all:?}");
    assert_eq!(hash(&h), before, "querying changes nothing");
    let pair = all.iter().find(|c| c.wall == SHEARCELL_NO_WALL).unwrap();
    assert_eq!((pair.particle, pair.other), (0, 1));
    assert!(
        pair.normal[2] < -0.999 && pair.normal_force > 0.0,
        "{pair:?}"
    );
    assert!(pair.overlap > 0.0);
    let wall = all.iter().find(|c| c.wall != SHEARCELL_NO_WALL).unwrap();
    assert_eq!(wall.wall, ShearcellWall::Bottom as u32);
    assert_eq!(wall.other, SHEARCELL_MAX_PARTICLES);
    assert!(
        wall.normal[2] > 0.999 && wall.normal_force > 0.0,
        "{wall:?}"
    );
    let f = "shearcell_cell_contacts";
    let mut one = [zero_contact()];
    let mut room = 1;
    refused(&h, S::BufferTooSmall, f, "holds 1 contacts", || unsafe {
        shearcell_cell_contacts(h.ptr(), one.as_mut_ptr(), &mut room)
    });
    assert_eq!(room, 2, "the need");
    assert_eq!(one[0], zero_contact(), "nothing written");
    refused(&h, S::NullPointer, f, "count is NULL", || unsafe {
        shearcell_cell_contacts(h.ptr(), null_mut(), null_mut())
    });
    let misaligned = std::ptr::without_provenance_mut::<ShearcellContact>(4);
    let mut room = 2;
    refused(&h, S::Misaligned, f, "out", || unsafe {
        shearcell_cell_contacts(h.ptr(), misaligned, &mut room)
    });
}

#[test]
fn particle_edits_refuse_bad_arguments_unchanged_and_apply_good_ones() {
    let h = pressed_pair();
    let before = hash(&h);
    let f = "shearcell_cell_set_particle_position";
    refused(&h, S::NoSuchObject, f, "particle index", || unsafe {
        shearcell_cell_set_particle_position(h.ptr(), 2, vec3([SPACING; 3]))
    });
    for (x, want) in BAD_FLOATS {
        for k in 0..3 {
            let p = with_component(vec3([SPACING; 3]), k, x);
            refused(&h, want, f, "position", || unsafe {
                shearcell_cell_set_particle_position(h.ptr(), 1, p)
            });
        }
    }
    refused(&h, S::OutOfRange, f, "outside the walls", || unsafe {
        shearcell_cell_set_particle_position(h.ptr(), 1, vec3([SPACING, SPACING, -1.0]))
    });
    let f = "shearcell_cell_set_particle_orientation";
    refused(&h, S::NullPointer, f, "orientation is NULL", || unsafe {
        shearcell_cell_set_particle_orientation(h.ptr(), 0, std::ptr::null())
    });
    refused(&h, S::NotFinite, f, "orientation[3]", || unsafe {
        shearcell_cell_set_particle_orientation(h.ptr(), 0, [0.0, 0.0, 0.0, f64::NAN].as_ptr())
    });
    refused(&h, S::OutOfRange, f, "zero quaternion", || unsafe {
        shearcell_cell_set_particle_orientation(h.ptr(), 0, [0.0; 4].as_ptr())
    });
    refused(&h, S::NoSuchObject, f, "particle index", || unsafe {
        shearcell_cell_set_particle_orientation(h.ptr(), 5, [0.0, 0.0, 0.0, 1.0].as_ptr())
    });
    refused(
        &h,
        S::NoSuchObject,
        "shearcell_cell_remove_particle",
        "particle index",
        || unsafe { shearcell_cell_remove_particle(h.ptr(), 2) },
    );
    assert_eq!(hash(&h), before, "every refusal left the cell unchanged");
    // Applied: the upper sphere lifted off, then removed.
    unsafe {
        let up = vec3([3.0 * SPACING, SPACING, 1.5 * SPACING]);
        assert_eq!(shearcell_cell_set_particle_position(h.ptr(), 1, up), S::Ok);
        let q = [0.0, 0.0, 2.0, 2.0];
        assert_eq!(
            shearcell_cell_set_particle_orientation(h.ptr(), 0, q.as_ptr()),
            S::Ok
        );
    }
    assert_eq!(contacts(&h).len(), 1, "only the wall contact is left");
    let mut q = [0.0; 8];
    let mut n = 2;
    unsafe {
        assert_eq!(
            shearcell_cell_orientations(h.ptr(), q.as_mut_ptr(), &mut n),
            S::Ok
        );
    }
    let s = std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        (q[2] - s).abs() < 1e-15 && (q[3] - s).abs() < 1e-15,
        "{q:?}"
    );
    unsafe {
        assert_eq!(shearcell_cell_remove_particle(h.ptr(), 0), S::Ok);
        let mut count = 0;
        assert_eq!(shearcell_cell_particle_count(h.ptr(), &mut count), S::Ok);
        assert_eq!(count, 1);
        assert_eq!(shearcell_cell_step(h.ptr(), 2, null_mut()), S::Ok);
    }
    assert_eq!(contacts(&h).len(), 0);
}

#[test]
fn the_automatic_time_step_comes_back_after_a_manual_one() {
    let h = pressed_pair();
    let mut auto = 0.0;
    let mut dt = 0.0;
    unsafe {
        assert_eq!(shearcell_cell_time_step(h.ptr(), &mut auto), S::Ok);
        assert_eq!(shearcell_cell_set_time_step(h.ptr(), 0.5 * auto), S::Ok);
        assert_eq!(shearcell_cell_time_step(h.ptr(), &mut dt), S::Ok);
        assert_eq!(dt, 0.5 * auto);
        assert_eq!(shearcell_cell_set_automatic_time_step(h.ptr()), S::Ok);
        assert_eq!(shearcell_cell_time_step(h.ptr(), &mut dt), S::Ok);
    }
    assert_eq!(dt, auto);
}

/// The environment variable that makes this test binary the child of
/// `panics_can_be_kept_off_stderr`.
const CHILD: &str = "SHEARCELL_QUIET_PANIC_CHILD";

#[test]
fn panics_can_be_kept_off_stderr() {
    if std::env::var_os(CHILD).is_some() {
        // The child: a host callback that breaks its contract panics inside the library.
        let quiet = std::env::var(CHILD).unwrap() == "1";
        assert_eq!(
            unsafe { shearcell_set_quiet_panics(u32::from(quiet)) },
            S::Ok
        );
        assert_eq!(unsafe { shearcell_set_quiet_panics(2) }, S::OutOfRange);
        let h = stepped_lattice();
        let pool = ShearcellParallelFor {
            run: Some(host_runs_nothing),
            threads: 2,
            user: null_mut(),
        };
        let s = unsafe { shearcell_cell_step_parallel(h.ptr(), 1, &pool, null_mut()) };
        assert_eq!(s, S::Panic);
        assert!(last_error(&h).contains("broke its contract"));
        return;
    }
    let exe = std::env::current_exe().unwrap();
    let run = |quiet: &str| {
        let out = std::process::Command::new(&exe)
            .args(["--exact", "panics_can_be_kept_off_stderr", "--nocapture"])
            .env(CHILD, quiet)
            .output()
            .unwrap();
        assert!(out.status.success(), "{out:?}");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let loud = run("0");
    assert!(loud.contains("panicked at"), "the default prints: {loud}");
    let quiet = run("1");
    assert!(!quiet.contains("panicked"), "quiet prints nothing: {quiet}");
}

unsafe extern "C" fn host_runs_nothing(
    _user: *mut std::ffi::c_void,
    _count: usize,
    _task: ShearcellTaskFn,
    _ctx: *mut std::ffi::c_void,
) {
}
