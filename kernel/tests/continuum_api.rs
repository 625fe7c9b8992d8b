//! Construction, storage variants and error handling of the continuum model.

use shearcell_kernel::Error;
use shearcell_kernel::continuum::{
    ContinuumCell, ContinuumCellArray, ContinuumParams, PaperCase, RowProfile, buffer_len,
    state_len,
};

fn bits(s: &[f64]) -> Vec<u64> {
    s.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn bad_parameters_are_rejected_with_the_field_named() {
    let base = ContinuumParams::paper_dense();
    let n = buffer_len(base.columns, base.rows);
    let try_new = |p: ContinuumParams| ContinuumCell::new(p, vec![0.0; n]).err();
    let mut p = base;
    p.cell_size = f64::NAN;
    assert_eq!(try_new(p), Some(Error::NotFinite("cell_size")));
    p.cell_size = -0.1;
    assert_eq!(try_new(p), Some(Error::OutOfRange("cell_size")));
    let mut p = base;
    p.rows = 2; // two boundary rows and no sample row
    assert_eq!(try_new(p), Some(Error::OutOfRange("rows")));
    let mut p = base;
    p.columns = 0;
    assert_eq!(try_new(p), Some(Error::OutOfRange("columns")));
    let mut p = base;
    p.youngs_modulus = -5.0e4;
    assert_eq!(try_new(p), Some(Error::OutOfRange("youngs_modulus")));
    let mut p = base;
    p.shear_rate = f64::INFINITY;
    assert_eq!(try_new(p), Some(Error::NotFinite("shear_rate")));
    let mut p = base;
    p.eta_c = 0.0;
    assert_eq!(try_new(p), Some(Error::OutOfRange("eta_c")));
    let mut p = base;
    p.tolerance = 0.0;
    assert_eq!(try_new(p), Some(Error::OutOfRange("tolerance")));
    // A huge grid fails cleanly instead of overflowing.
    let mut p = base;
    p.rows = usize::MAX / 2;
    p.columns = usize::MAX / 2;
    assert_eq!(try_new(p), Some(Error::OutOfRange("rows")));
}

#[test]
fn unknown_case_is_an_error() {
    assert_eq!(
        ContinuumParams::paper_case("sandy"),
        Err(Error::OutOfRange("case"))
    );
    assert_eq!(PaperCase::from_name(""), Err(Error::OutOfRange("case")));
    assert_eq!(PaperCase::from_index(7), Err(Error::OutOfRange("case")));
    assert_eq!(PaperCase::from_name("LOOSE"), Ok(PaperCase::Loose));
    assert_eq!(PaperCase::Dense.params(), ContinuumParams::default());
}

#[test]
fn a_short_buffer_is_reported_with_sizes() {
    let p = ContinuumParams::paper_dense();
    let needed = buffer_len(p.columns, p.rows);
    let mut buf = vec![0.0; needed - 1];
    assert_eq!(
        ContinuumCell::new(p, &mut buf[..]).err(),
        Some(Error::BufferSize {
            what: "continuum buffer",
            needed,
            given: needed - 1
        })
    );
    // A longer buffer is fine; only the first `needed` values are used.
    let mut long = vec![7.0; needed + 10];
    let c = ContinuumCell::new(p, &mut long[..]).unwrap();
    let back = c.into_storage();
    assert!(back[needed..].iter().all(|&x| x == 7.0));
    assert!(back[..needed].iter().all(|&x| x != 7.0));
}

#[test]
fn bad_time_steps_are_rejected_and_change_nothing() {
    let mut c =
        ContinuumCell::new(ContinuumParams::paper_dense(), vec![0.0; buffer_len(4, 11)]).unwrap();
    for _ in 0..310 {
        c.step(0.01).unwrap();
    }
    let before = bits(c.state());
    let (t, n) = (c.time(), c.steps());
    for (dt, err) in [
        (0.0, Error::OutOfRange("dt")),
        (-0.01, Error::OutOfRange("dt")),
        (f64::NAN, Error::NotFinite("dt")),
        (f64::INFINITY, Error::NotFinite("dt")),
        // Finite but absurd: the arithmetic overflows inside the step, which is reported.
        (
            f64::MAX,
            Error::NumericalInstability("continuum state went non-finite"),
        ),
    ] {
        assert_eq!(c.step(dt), Err(err), "dt = {dt}");
        assert_eq!(bits(c.state()), before);
        assert_eq!((c.time(), c.steps()), (t, n));
    }
    // Still usable afterwards.
    c.step(0.01).unwrap();
    assert_ne!(bits(c.state()), before);
}

#[test]
fn bad_load_changes_are_rejected() {
    let mut c =
        ContinuumCell::new(ContinuumParams::paper_loose(), vec![0.0; buffer_len(4, 11)]).unwrap();
    assert_eq!(
        c.set_external_load(f64::NAN),
        Err(Error::NotFinite("external_load"))
    );
    assert_eq!(
        c.set_external_load(-1.0),
        Err(Error::OutOfRange("external_load"))
    );
    assert_eq!(c.params().external_load, 5.0e3);
    c.set_external_load(6.0e3).unwrap();
    assert_eq!(c.params().external_load, 6.0e3);
    assert_eq!(c.step(0.01).unwrap().theta, 1.0); // start-up step after the jump
}

#[test]
fn profile_and_face_buffers_are_checked() {
    let p = ContinuumParams::paper_dense();
    let c = ContinuumCell::new(p, vec![0.0; buffer_len(p.columns, p.rows)]).unwrap();
    let mut rows = vec![RowProfile::default(); p.rows];
    assert_eq!(
        c.profile(p.columns, &mut rows),
        Err(Error::NoSuchObject("column"))
    );
    assert_eq!(
        c.profile(0, &mut rows[..5]),
        Err(Error::BufferSize {
            what: "row profile",
            needed: 11,
            given: 5
        })
    );
    c.profile(3, &mut rows).unwrap();
    assert!((rows[10].z - 1.05).abs() < 1e-12 && rows[0].sigma_zz == 5.0e3);
    let (mut ux, mut uz) = (vec![0.0; 12], vec![0.0; 11]);
    assert_eq!(
        c.face_velocities(0, &mut ux, &mut uz),
        Err(Error::BufferSize {
            what: "face u_z",
            needed: 12,
            given: 11
        })
    );
    let mut uz = vec![1.0; 12];
    c.face_velocities(0, &mut ux, &mut uz).unwrap();
    assert!(uz.iter().all(|&u| u == 0.0));
}

#[test]
fn storage_variants_give_the_same_bits() {
    const N: usize = buffer_len(4, 11);
    let p = ContinuumParams::paper_dense();
    let mut slice_buf = vec![0.0; N];
    let mut on_slice = ContinuumCell::new(p, &mut slice_buf[..]).unwrap();
    let mut on_vec = ContinuumCell::new(p, vec![0.0; N]).unwrap();
    let mut on_array: ContinuumCellArray<N> = ContinuumCell::new(p, [0.0; N]).unwrap();
    for _ in 0..400 {
        on_slice.step(0.01).unwrap();
        on_vec.step(0.01).unwrap();
        on_array.step(0.01).unwrap();
    }
    assert_eq!(bits(on_slice.state()), bits(on_vec.state()));
    assert_eq!(bits(on_slice.state()), bits(on_array.state()));
    assert_eq!(on_slice.state().len(), state_len(4, 11));
    #[cfg(feature = "alloc")]
    {
        let mut on_heap = ContinuumCell::new_heap(p).unwrap();
        for _ in 0..400 {
            on_heap.step(0.01).unwrap();
        }
        assert_eq!(bits(on_heap.state()), bits(on_vec.state()));
    }
    // The caller's buffer holds the state.
    let back = on_slice.into_storage();
    assert_eq!(bits(&back[..state_len(4, 11)]), bits(on_vec.state()));
}

#[test]
fn measurement_before_shear_is_the_initial_state() {
    let p = ContinuumParams::paper_dense();
    let c = ContinuumCell::new(p, vec![0.0; buffer_len(p.columns, p.rows)]).unwrap();
    let m = c.measure();
    assert_eq!((m.sigma_xx, m.sigma_zz, m.sigma_xz), (7.0e3, 5.0e3, 0.0));
    assert_eq!(m.principal_strain_rate_angle_deg, None); // at rest
    assert_eq!(m.principal_stress_angle_deg, Some(0.0));
    assert_eq!(m.nominal_shear_strain, 0.0);
    // Mass per metre of depth: ρs η0 over the 4 × 11 cells of 0.1 m.
    assert!((m.mass - 2600.0 * 0.494 * 44.0 * 0.01).abs() < 1e-9);
    assert!((m.sample_mass - 2600.0 * 0.494 * 36.0 * 0.01).abs() < 1e-9);
    assert!(c.explicit_time_step_limit() > 0.01 && c.explicit_time_step_limit() < 0.02);
}
