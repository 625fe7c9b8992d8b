//! The boundary discipline of the continuum handle: defaults, creation, every call with bad
//! arguments, and a NULL or misaligned handle.

// Tables of (field name, setter) pairs read best with their types spelled out.
#![allow(clippy::type_complexity)]

mod common;

use common::boundary::*;
use shearcell::*;
use std::ptr::{null, null_mut};

// ----- continuum ---------------------------------------------------------------------------

/// An owned continuum handle, destroyed on drop.
struct Continuum(*mut ShearcellContinuum);

impl Drop for Continuum {
    fn drop(&mut self) {
        assert_eq!(unsafe { shearcell_continuum_destroy(self.0) }, S::Ok);
    }
}

fn continuum_params(case: ShearcellContinuumCase) -> ShearcellContinuumParams {
    let mut p = unsafe { std::mem::zeroed::<ShearcellContinuumParams>() };
    assert_eq!(
        unsafe { shearcell_continuum_params_default(case as u32, &mut p) },
        S::Ok
    );
    p
}

fn continuum_create_status(p: &ShearcellContinuumParams) -> (S, String) {
    let sentinel = std::ptr::dangling_mut::<ShearcellContinuum>();
    let mut h = sentinel;
    let mut m = ShearcellMessage { text: [1; 256] };
    let s = unsafe { shearcell_continuum_create(p, &mut h, &mut m) };
    if s == S::Ok {
        drop(Continuum(h));
    } else {
        assert_eq!(h, sentinel, "out untouched on failure");
    }
    (s, message_text(&m))
}

/// A continuum cell stepped a little.
fn continuum() -> Continuum {
    let p = continuum_params(ShearcellContinuumCase::Dense);
    let mut h = null_mut();
    assert_eq!(
        unsafe { shearcell_continuum_create(&p, &mut h, null_mut()) },
        S::Ok
    );
    let c = Continuum(h);
    let mut done = 0;
    assert_eq!(
        unsafe { shearcell_continuum_step(c.0, 0.01, 3, &mut done) },
        S::Ok
    );
    assert_eq!(done, 3);
    c
}

fn continuum_error(c: &Continuum) -> String {
    error_text(|buf, len, written| unsafe {
        shearcell_continuum_last_error(c.0, buf, len, written)
    })
}

fn continuum_state(c: &Continuum) -> String {
    let mut hash = 0;
    let mut info = unsafe { std::mem::zeroed::<ShearcellContinuumInfo>() };
    unsafe {
        assert_eq!(shearcell_continuum_state_hash(c.0, &mut hash), S::Ok);
        assert_eq!(shearcell_continuum_info(c.0, &mut info), S::Ok);
    }
    format!("{hash:x} {info:?}")
}

/// As [`refused`], for a continuum handle.
fn continuum_refused(c: &Continuum, want: S, func: &str, needle: &str, call: impl FnOnce() -> S) {
    let before = continuum_state(c);
    let got = call();
    assert_eq!(got, want, "{func} ({needle})");
    assert_eq!(
        continuum_state(c),
        before,
        "{func} ({needle}) changed the state"
    );
    let msg = continuum_error(c);
    assert!(msg.starts_with(&format!("{func}: ")), "{func}: {msg:?}");
    assert!(
        msg.contains(needle),
        "{func}: message {msg:?} lacks {needle:?}"
    );
}

#[test]
fn continuum_defaults_and_creation_refuse_bad_input() {
    let mut p = continuum_params(ShearcellContinuumCase::Loose);
    let loose = p;
    unsafe {
        assert_eq!(
            shearcell_continuum_params_default(0, null_mut()),
            S::NullPointer
        );
        for case in [2, 99, u32::MAX] {
            assert_eq!(
                shearcell_continuum_params_default(case, &mut p),
                S::OutOfRange
            );
            assert_eq!(p, loose, "output untouched on failure");
        }
    }
    let dense = continuum_params(ShearcellContinuumCase::Dense);
    assert_eq!((dense.eta0, loose.eta0), (0.494, 0.435));
    assert_eq!((dense.columns, dense.rows, dense.mass_flux), (4, 11, 1));
    let mut h = null_mut();
    let mut m = ShearcellMessage { text: [0; 256] };
    unsafe {
        assert_eq!(
            shearcell_continuum_create(null(), &mut h, &mut m),
            S::NullPointer
        );
        assert!(message_text(&m).contains("params is NULL"));
        assert_eq!(
            shearcell_continuum_create(&dense, null_mut(), &mut m),
            S::NullPointer
        );
        assert!(message_text(&m).contains("out is NULL"));
        assert_eq!(
            shearcell_continuum_create(null(), &mut h, null_mut()),
            S::NullPointer
        );
    }
    assert_eq!(continuum_create_status(&dense), (S::Ok, String::new()));
    type Field = (&'static str, fn(&mut ShearcellContinuumParams) -> &mut f64);
    let fields: Vec<Field> = vec![
        ("cell_size", |p| &mut p.cell_size),
        ("external_load", |p| &mut p.external_load),
        ("shear_rate", |p| &mut p.shear_rate),
        ("shear_start", |p| &mut p.shear_start),
        ("youngs_modulus", |p| &mut p.youngs_modulus),
        ("poisson_ratio", |p| &mut p.poisson_ratio),
        ("cohesion", |p| &mut p.cohesion),
        ("solid_density", |p| &mut p.solid_density),
        ("friction", |p| &mut p.friction),
        ("friction_slope", |p| &mut p.friction_slope),
        ("friction_min", |p| &mut p.friction_min),
        ("friction_max", |p| &mut p.friction_max),
        ("damping_factor", |p| &mut p.damping_factor),
        ("damping_time", |p| &mut p.damping_time),
        ("n_str", |p| &mut p.n_str),
        ("chi_x", |p| &mut p.chi_x),
        ("chi_z", |p| &mut p.chi_z),
        ("eta0", |p| &mut p.eta0),
        ("eta_c", |p| &mut p.eta_c),
        ("k0", |p| &mut p.k0),
        ("initial_sigma_zz", |p| &mut p.initial_sigma_zz),
        ("theta", |p| &mut p.theta),
        ("tolerance", |p| &mut p.tolerance),
    ];
    for (name, field) in &fields {
        for (x, want) in BAD_FLOATS {
            let mut p = dense;
            *field(&mut p) = x;
            let (s, msg) = continuum_create_status(&p);
            assert_eq!(s, want, "{name} = {x}: {msg}");
            assert!(
                msg.starts_with("shearcell_continuum_create: ") && msg.contains(name),
                "{name}: {msg}"
            );
        }
    }
    let cases: Vec<(&str, fn(&mut ShearcellContinuumParams))> = vec![
        ("columns", |p| p.columns = 0),
        ("rows", |p| p.rows = 2),
        ("boundary_rows", |p| p.boundary_rows = 0),
        ("rows", |p| p.boundary_rows = usize::MAX),
        ("mass_flux", |p| p.mass_flux = 2),
        ("theta", |p| p.theta = 0.4),
        ("max_iterations", |p| p.max_iterations = 0),
        ("poisson_ratio", |p| p.poisson_ratio = 0.5),
        ("eta0", |p| p.eta0 = 1.0),
        ("k0", |p| p.k0 = 3.0),
        ("cell_size", |p| p.cell_size = -0.1),
        ("SHEARCELL_MAX_CONTINUUM_CELLS", |p| p.rows = usize::MAX),
        ("SHEARCELL_MAX_CONTINUUM_CELLS", |p| {
            p.columns = 4096;
            p.rows = 4097
        }),
    ];
    for (name, change) in cases {
        let mut p = dense;
        change(&mut p);
        let (s, msg) = continuum_create_status(&p);
        assert_eq!(s, S::OutOfRange, "{name}: {msg}");
        assert!(msg.contains(name), "{name}: {msg}");
    }
}

#[test]
fn continuum_calls_refuse_bad_arguments_without_changing_the_state() {
    let c = continuum();
    let f = "shearcell_continuum_step";
    let mut done = 77;
    for (x, want) in BAD_FLOATS {
        continuum_refused(&c, want, f, "dt", || unsafe {
            shearcell_continuum_step(c.0, x, 1, &mut done)
        });
    }
    for dt in [0.0, -0.01] {
        continuum_refused(&c, S::OutOfRange, f, "dt", || unsafe {
            shearcell_continuum_step(c.0, dt, 1, &mut done)
        });
    }
    for n in [0, SHEARCELL_MAX_STEPS_PER_CALL + 1, -1isize as usize] {
        continuum_refused(&c, S::OutOfRange, f, "count", || unsafe {
            shearcell_continuum_step(c.0, 0.01, n, &mut done)
        });
    }
    continuum_refused(&c, S::Misaligned, f, "steps_done", || unsafe {
        shearcell_continuum_step(c.0, 0.01, 1, std::ptr::without_provenance_mut::<usize>(1))
    });
    assert_eq!(done, 77, "steps_done untouched when refused up front");
    let f = "shearcell_continuum_set_external_load";
    for (x, want) in BAD_FLOATS {
        continuum_refused(&c, want, f, "load", || unsafe {
            shearcell_continuum_set_external_load(c.0, x)
        });
    }
    continuum_refused(&c, S::OutOfRange, f, "external_load", || unsafe {
        shearcell_continuum_set_external_load(c.0, -1.0)
    });
    continuum_refused(
        &c,
        S::NullPointer,
        "shearcell_continuum_measure",
        "out is NULL",
        || unsafe { shearcell_continuum_measure(c.0, null_mut()) },
    );
    continuum_refused(
        &c,
        S::NullPointer,
        "shearcell_continuum_info",
        "out is NULL",
        || unsafe { shearcell_continuum_info(c.0, null_mut()) },
    );
    continuum_refused(
        &c,
        S::NullPointer,
        "shearcell_continuum_state_hash",
        "out is NULL",
        || unsafe { shearcell_continuum_state_hash(c.0, null_mut()) },
    );
    // Profiles.
    let f = "shearcell_continuum_profile";
    let mut rows = [ShearcellContinuumRow::default(); 11];
    let mut n = 11;
    continuum_refused(&c, S::NullPointer, f, "count is NULL", || unsafe {
        shearcell_continuum_profile(c.0, 0, rows.as_mut_ptr(), null_mut())
    });
    let mut asked = 0;
    assert_eq!(
        unsafe { shearcell_continuum_profile(c.0, 0, null_mut(), &mut asked) },
        S::Ok,
        "the size query"
    );
    assert_eq!(asked, 11);
    for col in [4, usize::MAX] {
        continuum_refused(&c, S::NoSuchObject, f, "column", || unsafe {
            shearcell_continuum_profile(c.0, col, rows.as_mut_ptr(), &mut n)
        });
    }
    let mut small = 10;
    continuum_refused(&c, S::BufferTooSmall, f, "holds 10 rows", || unsafe {
        shearcell_continuum_profile(c.0, 0, rows.as_mut_ptr(), &mut small)
    });
    assert_eq!(small, 11, "the needed count");
    assert_eq!(rows, [ShearcellContinuumRow::default(); 11], "untouched");
    assert_eq!(
        unsafe { shearcell_continuum_profile(c.0, 3, rows.as_mut_ptr(), &mut n) },
        S::Ok
    );
    assert!(
        rows.iter().all(|r| r.sigma_zz > 0.0 && r.eta > 0.4),
        "{rows:?}"
    );
    assert!((rows[10].z - 1.05).abs() < 1e-12);
    let f = "shearcell_continuum_face_velocities";
    let mut ux = [9.0; 12];
    let mut uz = [9.0; 12];
    let mut faces = 12;
    continuum_refused(&c, S::NullPointer, f, "count is NULL", || unsafe {
        shearcell_continuum_face_velocities(c.0, 0, ux.as_mut_ptr(), uz.as_mut_ptr(), null_mut())
    });
    continuum_refused(&c, S::NullPointer, f, "u_x is NULL", || unsafe {
        shearcell_continuum_face_velocities(c.0, 0, null_mut(), uz.as_mut_ptr(), &mut faces)
    });
    continuum_refused(&c, S::NullPointer, f, "u_z is NULL", || unsafe {
        shearcell_continuum_face_velocities(c.0, 0, ux.as_mut_ptr(), null_mut(), &mut faces)
    });
    let mut asked = 0;
    assert_eq!(
        unsafe { shearcell_continuum_face_velocities(c.0, 0, null_mut(), null_mut(), &mut asked) },
        S::Ok,
        "the size query"
    );
    assert_eq!(asked, 12);
    continuum_refused(&c, S::NoSuchObject, f, "column", || unsafe {
        shearcell_continuum_face_velocities(c.0, 4, ux.as_mut_ptr(), uz.as_mut_ptr(), &mut faces)
    });
    let mut eleven = 11;
    continuum_refused(&c, S::BufferTooSmall, f, "hold 11 faces", || unsafe {
        shearcell_continuum_face_velocities(c.0, 0, ux.as_mut_ptr(), uz.as_mut_ptr(), &mut eleven)
    });
    assert_eq!(eleven, 12);
    assert_eq!((ux, uz), ([9.0; 12], [9.0; 12]), "untouched");
    assert_eq!(
        unsafe {
            shearcell_continuum_face_velocities(
                c.0,
                0,
                ux.as_mut_ptr(),
                uz.as_mut_ptr(),
                &mut faces,
            )
        },
        S::Ok
    );
    assert!(ux.iter().chain(&uz).all(|v| v.is_finite()));
    // Last error: NULLs and truncation.
    let full = continuum_error(&c);
    let mut written = 0;
    let mut chars = [7 as std::ffi::c_char; 8];
    unsafe {
        assert_eq!(
            shearcell_continuum_last_error(c.0, null_mut(), 8, &mut written),
            S::NullPointer
        );
        assert_eq!(
            shearcell_continuum_last_error(c.0, chars.as_mut_ptr(), 8, null_mut()),
            S::NullPointer
        );
        assert_eq!(
            shearcell_continuum_last_error(c.0, chars.as_mut_ptr(), 8, &mut written),
            S::BufferTooSmall
        );
    }
    assert_eq!(written, full.len() + 1);
    // A measurement before shear: at rest, no principal strain-rate direction.
    let mut m = unsafe { std::mem::zeroed::<ShearcellContinuumMeasurement>() };
    assert_eq!(unsafe { shearcell_continuum_measure(c.0, &mut m) }, S::Ok);
    assert!(m.sigma_zz > 0.0 && m.stress_ratio_valid == 1, "{m:?}");
    assert!((m.time - 0.03).abs() < 1e-12);
}

#[test]
fn every_continuum_function_refuses_a_null_or_misaligned_handle() {
    for handle in [
        null_mut(),
        std::ptr::without_provenance_mut::<ShearcellContinuum>(4),
    ] {
        let want = if handle.is_null() {
            S::NullPointer
        } else {
            S::Misaligned
        };
        let mut n = 11usize;
        let mut h = 0u64;
        let mut d = [0.0f64; 12];
        let mut e = [0.0f64; 12];
        let mut rows = [ShearcellContinuumRow::default(); 11];
        let mut chars = [0 as std::ffi::c_char; 16];
        let mut m = unsafe { std::mem::zeroed::<ShearcellContinuumMeasurement>() };
        let mut info = unsafe { std::mem::zeroed::<ShearcellContinuumInfo>() };
        let results = unsafe {
            [
                shearcell_continuum_destroy(handle),
                shearcell_continuum_last_error(handle, chars.as_mut_ptr(), 16, &mut n),
                shearcell_continuum_step(handle, 0.01, 1, &mut n),
                shearcell_continuum_set_external_load(handle, 1.0),
                shearcell_continuum_measure(handle, &mut m),
                shearcell_continuum_info(handle, &mut info),
                shearcell_continuum_profile(handle, 0, rows.as_mut_ptr(), &mut n),
                shearcell_continuum_face_velocities(
                    handle,
                    0,
                    d.as_mut_ptr(),
                    e.as_mut_ptr(),
                    &mut n,
                ),
                shearcell_continuum_state_hash(handle, &mut h),
            ]
        };
        for (k, s) in results.iter().enumerate() {
            assert_eq!(*s, want, "continuum function {k}");
        }
    }
}
