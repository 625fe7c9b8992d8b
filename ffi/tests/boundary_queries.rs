//! The boundary discipline of the queries: measurements (bad regions and outputs, undefined
//! values as NaN with validity flags) and the particle buffers (`*count` in/out).

// Tables of (field name, accessor) pairs read best with their types spelled out.
#![allow(clippy::type_complexity)]

mod common;

use common::boundary::*;
use shearcell::*;
use std::ptr::{null, null_mut};

#[test]
fn measurements_refuse_bad_regions_and_outputs() {
    let h = stepped_lattice();
    let mut m = unsafe { std::mem::zeroed::<ShearcellMeasurement>() };
    let mut r = ShearcellRegion {
        center: [0.0; 3],
        radius: 0.0,
    };
    let good = ShearcellRegion {
        center: [SPACING, SPACING, SPACING],
        radius: SPACING,
    };
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_measure",
        "region is NULL",
        || unsafe { shearcell_cell_measure(h.ptr(), null(), &mut m) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_measure",
        "out is NULL",
        || unsafe { shearcell_cell_measure(h.ptr(), &good, null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_measure_cell",
        "out is NULL",
        || unsafe { shearcell_cell_measure_cell(h.ptr(), null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_measure_central",
        "out is NULL",
        || unsafe { shearcell_cell_measure_central(h.ptr(), 0.8, null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_central_region",
        "out is NULL",
        || unsafe { shearcell_cell_central_region(h.ptr(), 0.8, null_mut()) },
    );
    for (x, want) in BAD_FLOATS {
        for k in 0..3 {
            let mut bad = good;
            bad.center[k] = x;
            refused(
                &h,
                want,
                "shearcell_cell_measure",
                "region.center",
                || unsafe { shearcell_cell_measure(h.ptr(), &bad, &mut m) },
            );
        }
        let mut bad = good;
        bad.radius = x;
        refused(
            &h,
            want,
            "shearcell_cell_measure",
            "region.radius",
            || unsafe { shearcell_cell_measure(h.ptr(), &bad, &mut m) },
        );
        refused(
            &h,
            want,
            "shearcell_cell_measure_central",
            "fraction",
            || unsafe { shearcell_cell_measure_central(h.ptr(), x, &mut m) },
        );
        refused(
            &h,
            want,
            "shearcell_cell_central_region",
            "fraction",
            || unsafe { shearcell_cell_central_region(h.ptr(), x, &mut r) },
        );
    }
    for radius in [0.0, -1.0] {
        let mut bad = good;
        bad.radius = radius;
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_measure",
            "region radius",
            || unsafe { shearcell_cell_measure(h.ptr(), &bad, &mut m) },
        );
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_measure_central",
            "fraction",
            || unsafe { shearcell_cell_measure_central(h.ptr(), radius, &mut m) },
        );
    }
    // Strain rate from displacements.
    let f = "shearcell_cell_strain_rate_from_displacements";
    let mut n = 0;
    assert_eq!(
        unsafe { shearcell_cell_particle_count(h.ptr(), &mut n) },
        S::Ok
    );
    let mut before = vec![0.0; 3 * n];
    let mut count = n;
    assert_eq!(
        unsafe { shearcell_cell_positions(h.ptr(), before.as_mut_ptr(), &mut count) },
        S::Ok
    );
    let mut out = [0.0; 9];
    let mut valid = 9;
    refused(&h, S::NullPointer, f, "region is NULL", || unsafe {
        shearcell_cell_strain_rate_from_displacements(
            h.ptr(),
            null(),
            before.as_ptr(),
            n,
            1.0,
            out.as_mut_ptr(),
            &mut valid,
        )
    });
    refused(&h, S::NullPointer, f, "before is NULL", || unsafe {
        shearcell_cell_strain_rate_from_displacements(
            h.ptr(),
            &good,
            null(),
            n,
            1.0,
            out.as_mut_ptr(),
            &mut valid,
        )
    });
    refused(&h, S::NullPointer, f, "out is NULL", || unsafe {
        shearcell_cell_strain_rate_from_displacements(
            h.ptr(),
            &good,
            before.as_ptr(),
            n,
            1.0,
            null_mut(),
            &mut valid,
        )
    });
    refused(&h, S::NullPointer, f, "valid is NULL", || unsafe {
        shearcell_cell_strain_rate_from_displacements(
            h.ptr(),
            &good,
            before.as_ptr(),
            n,
            1.0,
            out.as_mut_ptr(),
            null_mut(),
        )
    });
    for wrong in [0, n - 1, n + 1, usize::MAX] {
        refused(&h, S::WrongBufferSize, f, "particles", || unsafe {
            shearcell_cell_strain_rate_from_displacements(
                h.ptr(),
                &good,
                before.as_ptr(),
                wrong,
                1.0,
                out.as_mut_ptr(),
                &mut valid,
            )
        });
    }
    for (x, want) in BAD_FLOATS {
        refused(&h, want, f, "interval", || unsafe {
            shearcell_cell_strain_rate_from_displacements(
                h.ptr(),
                &good,
                before.as_ptr(),
                n,
                x,
                out.as_mut_ptr(),
                &mut valid,
            )
        });
        let mut bad = before.clone();
        bad[4] = x;
        refused(&h, want, f, "before[4]", || unsafe {
            shearcell_cell_strain_rate_from_displacements(
                h.ptr(),
                &good,
                bad.as_ptr(),
                n,
                1.0,
                out.as_mut_ptr(),
                &mut valid,
            )
        });
    }
    for interval in [0.0, -1.0] {
        refused(&h, S::OutOfRange, f, "interval", || unsafe {
            shearcell_cell_strain_rate_from_displacements(
                h.ptr(),
                &good,
                before.as_ptr(),
                n,
                interval,
                out.as_mut_ptr(),
                &mut valid,
            )
        });
    }
    assert_eq!(valid, 9, "outputs untouched by refused calls");
    // And a good call: 16 particles, not coplanar: a defined fit.
    let status = unsafe {
        shearcell_cell_strain_rate_from_displacements(
            h.ptr(),
            &good,
            before.as_ptr(),
            n,
            1.0,
            out.as_mut_ptr(),
            &mut valid,
        )
    };
    assert_eq!(status, S::Ok);
    assert_eq!(valid, 1);
    assert!(
        out.iter().all(|x| *x == 0.0),
        "no displacement: zero rate {out:?}"
    );
}

#[test]
fn particle_buffers_report_the_needed_count_and_stay_untouched_when_too_small() {
    let h = stepped_lattice();
    let mut n = 0;
    assert_eq!(
        unsafe { shearcell_cell_particle_count(h.ptr(), &mut n) },
        S::Ok
    );
    assert_eq!(n, N);
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_particle_count",
        "out is NULL",
        || unsafe { shearcell_cell_particle_count(h.ptr(), null_mut()) },
    );
    type Getter = unsafe extern "C" fn(*const ShearcellCell, *mut f64, *mut usize) -> S;
    let getters: [(&str, Getter, usize); 6] = [
        ("shearcell_cell_positions", shearcell_cell_positions, 3),
        ("shearcell_cell_velocities", shearcell_cell_velocities, 3),
        (
            "shearcell_cell_angular_velocities",
            shearcell_cell_angular_velocities,
            3,
        ),
        (
            "shearcell_cell_orientations",
            shearcell_cell_orientations,
            4,
        ),
        ("shearcell_cell_radii", shearcell_cell_radii, 1),
        ("shearcell_cell_masses", shearcell_cell_masses, 1),
    ];
    for (name, get, width) in getters {
        let mut buf = vec![-7.0; width * n];
        // A NULL buffer is the size query: the count, OK, nothing else changes.
        let before = hash(&h);
        let mut asked = 0;
        assert_eq!(
            unsafe { get(h.ptr(), null_mut(), &mut asked) },
            S::Ok,
            "{name}"
        );
        assert_eq!(asked, n, "{name}");
        assert_eq!(hash(&h), before, "{name}");
        refused(&h, S::NullPointer, name, "count is NULL", || unsafe {
            get(h.ptr(), buf.as_mut_ptr(), null_mut())
        });
        refused(&h, S::NullPointer, name, "count is NULL", || unsafe {
            get(h.ptr(), null_mut(), null_mut())
        });
        for small in [0, n - 1] {
            let mut count = small;
            refused(&h, S::BufferTooSmall, name, "holds", || unsafe {
                get(h.ptr(), buf.as_mut_ptr(), &mut count)
            });
            assert_eq!(count, n, "{name}: the needed count");
            assert!(buf.iter().all(|x| *x == -7.0), "{name}: buffer untouched");
        }
        // A larger buffer: exactly n particles written, the rest untouched.
        let mut big = vec![-7.0; width * (n + 2)];
        let mut count = n + 2;
        assert_eq!(unsafe { get(h.ptr(), big.as_mut_ptr(), &mut count) }, S::Ok);
        assert_eq!(count, n);
        assert!(
            big[..width * n]
                .iter()
                .all(|x| x.is_finite() && *x != -7.0 || *x == 0.0)
        );
        assert!(
            big[width * n..].iter().all(|x| *x == -7.0),
            "{name}: only n written"
        );
    }
    let mut ids = [9u32; N];
    let mut count = 4;
    refused(
        &h,
        S::BufferTooSmall,
        "shearcell_cell_shape_ids",
        "holds",
        || unsafe { shearcell_cell_shape_ids(h.ptr(), ids.as_mut_ptr(), &mut count) },
    );
    assert_eq!(count, N);
    let mut count = N;
    assert_eq!(
        unsafe { shearcell_cell_shape_ids(h.ptr(), ids.as_mut_ptr(), &mut count) },
        S::Ok
    );
    assert_eq!(ids, [SHEARCELL_SHAPE_SPHERE; N]);
    let mut asked = 0;
    assert_eq!(
        unsafe { shearcell_cell_shape_ids(h.ptr(), null_mut(), &mut asked) },
        S::Ok
    );
    assert_eq!(asked, N, "the size query");
    // Values: wrapped positions inside the cell, unit quaternions, the lattice radii.
    let mut pos = vec![0.0; 3 * n];
    let mut q = vec![0.0; 4 * n];
    let mut radii = vec![0.0; n];
    let mut count = n;
    unsafe {
        assert_eq!(
            shearcell_cell_positions(h.ptr(), pos.as_mut_ptr(), &mut count),
            S::Ok
        );
        assert_eq!(
            shearcell_cell_orientations(h.ptr(), q.as_mut_ptr(), &mut count),
            S::Ok
        );
        assert_eq!(
            shearcell_cell_radii(h.ptr(), radii.as_mut_ptr(), &mut count),
            S::Ok
        );
    }
    for p in pos.chunks(3) {
        assert!((0.0..4.0 * SPACING).contains(&p[0]), "wrapped x {p:?}");
    }
    for qi in q.chunks(4) {
        let norm: f64 = qi.iter().map(|x| x * x).sum();
        assert!((norm - 1.0).abs() < 1e-12, "unit quaternion {qi:?}");
    }
    assert!(radii.iter().all(|r| *r == RADIUS));
}

#[test]
fn undefined_measurements_are_nan_with_validity_flags() {
    let def = cell_def(DIMS);
    let cap = capacity(4);
    let mut e = null_mut();
    assert_eq!(
        unsafe { shearcell_cell_create(&def, &cap, &mut e, null_mut()) },
        S::Ok
    );
    let e = Handle(e);
    let mut m = unsafe { std::mem::zeroed::<ShearcellMeasurement>() };
    assert_eq!(
        unsafe { shearcell_cell_measure_cell(e.ptr(), &mut m) },
        S::Ok
    );
    assert_eq!(m.strain_rate_valid, 0);
    assert!(m.strain_rate.iter().all(|x| x.is_nan()));
    assert_eq!(m.angle_stress_valid, 0);
    assert!(m.angle_stress_deg.is_nan());
    assert_eq!(m.ratios_valid, 0);
    assert!(m.ratio_xx_zz.is_nan() && m.ratio_yy_zz.is_nan() && m.ratio_xz_zz.is_nan());
    assert_eq!(m.inertial_number_valid, 0);
    assert!(m.inertial_number.is_nan());
    assert_eq!(m.particles_in_region, 0);
    let mut info = unsafe { std::mem::zeroed::<ShearcellCellInfo>() };
    assert_eq!(unsafe { shearcell_cell_info(e.ptr(), &mut info) }, S::Ok);
    assert_eq!(info.stable_time_step, f64::INFINITY);
    assert_eq!(info.time_step, 0.0);
    // A loaded cell has defined values.
    let h = scenario();
    assert_eq!(
        unsafe { shearcell_cell_measure_central(h.ptr(), 0.8, &mut m) },
        S::Ok
    );
    assert_eq!(m.ratios_valid as u8, m.ratio_xx_zz.is_finite() as u8);
}
