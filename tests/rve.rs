//! The kernel's host-driving calls (`kernel/src/rve.rs`, `ProtocolRun::run_steps`): the
//! transactional strain increment (equal to imposing `L = dh / (steps dt)` and stepping, all
//! or nothing, with the documented signs), counted runs of steps, and the step precondition
//! that every step and every host call share.

use glam::{DMat3, DVec3};
use shearcell_kernel::rve::{IncrementError, StepsError};
use shearcell_kernel::{
    Capacity, CellDef, Error, Heap, ParallelFor, ProtocolRun, SampleDef, Scenario, Serial,
    ShearCell, ShearProtocol, SphereDef, WallId,
};
use shearcell_tests::cell;

/// A small sample of the paper, compressed under its protocol (no shear) for `steps` steps.
fn compressed(particles: usize, steps: usize) -> (ShearCell<Heap>, ProtocolRun) {
    let mut def = SampleDef::scaled(Scenario::SpheresDense, particles);
    // A looser creation column than the paper's: small samples place without contact.
    def.initial_solid_fraction = 0.2;
    // Room for one more particle, and bins for the taller creation column.
    let sized = Capacity::for_sample(&def);
    let capacity = Capacity {
        particles: particles + 1,
        bins: 4 * sized.bins,
        ..sized
    };
    let mut c = cell(&def.cell_def(), capacity);
    def.populate(&mut c).unwrap();
    let protocol = ShearProtocol {
        load_change_time: 0.05,
        friction_start_time: 0.05,
        shear_start_time: 1.0e9,
        approach_velocity: 1.0,
        ..def.protocol()
    };
    let mut run = ProtocolRun::start(protocol, &mut c).unwrap();
    for _ in 0..steps {
        run.step(&mut c).unwrap();
    }
    (c, run)
}

/// A simple shear with a little vertical compression, tension positive:
/// `dh_xz = gamma`, `dh_zz = -gamma / 4`.
fn shear_increment(gamma: f64) -> DMat3 {
    DMat3::from_cols(
        DVec3::ZERO,
        DVec3::ZERO,
        DVec3::new(gamma, 0.0, -0.25 * gamma),
    )
}

/// The parallel step's decomposition on the calling thread, items in reverse order (a
/// `ParallelFor` may run them in any order): takes the kernel's parallel path.
struct Reversed;

impl ParallelFor for Reversed {
    fn run(&self, count: usize, task: &(dyn Fn(usize) + Sync)) {
        for k in (0..count).rev() {
            task(k);
        }
    }
    fn threads(&self) -> usize {
        2
    }
}

fn scratch(c: &ShearCell<Heap>) -> Vec<u8> {
    vec![0; c.snapshot_size()]
}

fn stress_bits(m: &shearcell_kernel::Measurement) -> Vec<u64> {
    m.stress.to_cols_array().map(f64::to_bits).to_vec()
}

#[test]
fn an_increment_is_the_imposed_gradient_stepped_then_measured_bit_for_bit() {
    let (mut a, _) = compressed(150, 1500);
    let (mut b, _) = compressed(150, 1500);
    assert_eq!(a.state_hash(), b.state_hash());
    let steps = 60;
    let dh = shear_increment(2e-4);
    let mut buf = scratch(&a);
    let m = a
        .apply_strain_increment(dh, steps, true, &mut buf, &Serial)
        .unwrap();
    // By hand: L = dh / (steps dt), entry by entry.
    let duration = steps as f64 * b.time_step();
    let l = DMat3::from_cols_array(&dh.to_cols_array().map(|x| x / duration));
    b.impose_velocity_gradient(l, true).unwrap();
    b.step_n(steps).unwrap();
    let want = b.measure_cell().unwrap();
    assert_eq!(stress_bits(&m), stress_bits(&want));
    assert_eq!(a.state_hash(), b.state_hash());
    assert_eq!(
        a.imposed_velocity_gradient(),
        Some(l),
        "the gradient stays imposed"
    );
    // On a pool: the same bits.
    let (mut p, _) = compressed(150, 1500);
    let on_pool = p
        .apply_strain_increment(dh, steps, true, &mut buf, &Reversed)
        .unwrap();
    assert_eq!(stress_bits(&on_pool), stress_bits(&m));
    assert_eq!(p.state_hash(), a.state_hash());
}

#[test]
fn compression_in_tension_positive_kinematics_raises_the_compression_positive_stress() {
    let (mut c, run) = compressed(150, 10000);
    assert_ne!(
        run.stage(),
        shearcell_kernel::Stage::Approach,
        "the sample carries its load"
    );
    let before = c.measure_cell().unwrap();
    assert!(
        before.stress.z_axis.z > 1000.0,
        "a loaded sample is in compression: {}",
        before.stress.z_axis.z
    );
    let dh = DMat3::from_diagonal(DVec3::new(0.0, 0.0, -2e-3));
    let mut buf = scratch(&c);
    let after = c
        .apply_strain_increment(dh, 100, true, &mut buf, &Serial)
        .unwrap();
    assert!(
        after.stress.z_axis.z > before.stress.z_axis.z,
        "sigma_zz {} -> {}",
        before.stress.z_axis.z,
        after.stress.z_axis.z
    );
    assert!(c.gap() < before.gap, "dh_zz < 0 shortens the cell");
}

#[test]
fn a_failure_after_the_snapshot_restores_the_cell_bit_for_bit() {
    let (mut c, _) = compressed(100, 800);
    let hash = c.state_hash();
    let mut buf = scratch(&c);
    // dv_y/dx cannot be imposed: refused by the kernel once the rollback snapshot exists.
    let mut dh = shear_increment(1e-4);
    dh.x_axis.y = 1e-4;
    let e = c
        .apply_strain_increment(dh, 10, true, &mut buf, &Serial)
        .unwrap_err();
    assert!(
        matches!(
            e,
            IncrementError::RolledBack {
                error: Error::OutOfRange(_),
                done: 0,
                requested: 10
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("restored to its state before the call"),
        "{e}"
    );
    assert_eq!(c.state_hash(), hash);
    assert_eq!(c.imposed_velocity_gradient(), None);

    // A neighbour list that overflows at the first build of the increment.
    let def = CellDef {
        length_x: 0.02,
        length_y: 0.01,
        bottom_z: 0.0,
        top_z: 0.01,
        ..CellDef::default()
    };
    let tight = Capacity {
        sphere_pairs: 0,
        ..Capacity::spheres(8)
    };
    let mut t = cell(&def, tight);
    for i in 0..4 {
        t.add_sphere(&SphereDef {
            position: DVec3::new(0.0025 + 0.0048 * i as f64, 0.005, 0.005),
            radius: 2.4e-3,
            ..SphereDef::default()
        })
        .unwrap();
    }
    let hash = t.state_hash();
    let mut buf = scratch(&t);
    let e = t
        .apply_strain_increment(shear_increment(1e-4), 5, true, &mut buf, &Serial)
        .unwrap_err();
    assert!(
        matches!(
            e,
            IncrementError::RolledBack {
                error: Error::CapacityExceeded(_),
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(
        e.error(),
        t.step().unwrap_err(),
        "the same failure as a plain step"
    );
    t.restore_snapshot(&buf[..t.snapshot_size()]).unwrap();
    assert_eq!(
        t.state_hash(),
        hash,
        "the increment left the state it found"
    );
}

#[test]
fn refused_increments_change_nothing() {
    let (mut c, _) = compressed(60, 300);
    let hash = c.state_hash();
    let mut buf = scratch(&c);
    let mut nan = shear_increment(1e-4);
    nan.z_axis.x = f64::NAN;
    let cases = [
        (nan, 10, buf.len()),
        (shear_increment(1e-4), 0, buf.len()),
        (shear_increment(f64::MAX), 1, buf.len()),
        (shear_increment(1e-4), 10, buf.len() - 1),
    ];
    for (dh, steps, len) in cases {
        let e = c
            .apply_strain_increment(dh, steps, false, &mut buf[..len], &Serial)
            .unwrap_err();
        assert!(matches!(e, IncrementError::Refused(_)), "{e:?}");
        assert_eq!(c.state_hash(), hash, "{e}");
    }
    // An empty cell has no time step: refused with the step's own error.
    let mut empty = cell(&CellDef::default(), Capacity::spheres(4));
    let mut buf = scratch(&empty);
    let e = empty
        .apply_strain_increment(shear_increment(1e-4), 1, false, &mut buf, &Serial)
        .unwrap_err();
    assert_eq!(e, IncrementError::Refused(empty.step().unwrap_err()));
}

#[test]
fn the_step_precondition_is_the_one_every_step_makes() {
    let mut empty = cell(&CellDef::default(), Capacity::spheres(4));
    let e = empty.check_time_step().unwrap_err();
    assert_eq!(e, Error::TimeStepNotSet, "{e}");
    assert_eq!(empty.step().unwrap_err(), e);
    // At the limit, then a lighter particle lowers the limit: unstable, for both.
    let (mut c, _) = compressed(60, 10);
    c.set_time_step(c.stable_time_step()).unwrap();
    assert_eq!(c.check_time_step(), Ok(()));
    c.add_sphere(&SphereDef {
        position: DVec3::new(0.5 * c.length_x(), 0.5 * c.length_y(), c.top_z() - 1e-3),
        radius: 0.4e-3,
        ..SphereDef::default()
    })
    .unwrap();
    let e = c.check_time_step().unwrap_err();
    assert!(matches!(e, Error::UnstableTimeStep { .. }), "{e}");
    assert_eq!(c.step().unwrap_err(), e);
}

#[test]
fn counted_runs_match_single_steps_and_say_how_far_they_got() {
    let (mut a, mut ra) = compressed(80, 100);
    let (mut b, mut rb) = compressed(80, 100);
    a.run_steps(25, &Serial).unwrap();
    a.run_steps(25, &Reversed).unwrap();
    b.step_n(50).unwrap();
    assert_eq!(a.state_hash(), b.state_hash());
    // Under the protocol.
    ra.run_steps(&mut a, 200, &Serial).unwrap();
    for _ in 0..200 {
        rb.step(&mut b).unwrap();
    }
    assert_eq!(a.state_hash(), b.state_hash());
    assert_eq!(ra, rb);

    // A run that stops at the first build: 0 of 10 steps done.
    let def = CellDef {
        length_x: 0.02,
        length_y: 0.01,
        bottom_z: 0.0,
        top_z: 0.01,
        ..CellDef::default()
    };
    let mut t = cell(
        &def,
        Capacity {
            sphere_pairs: 0,
            ..Capacity::spheres(4)
        },
    );
    for i in 0..2 {
        t.add_sphere(&SphereDef {
            position: DVec3::new(0.005 + 0.0048 * i as f64, 0.005, 0.005),
            radius: 2.4e-3,
            ..SphereDef::default()
        })
        .unwrap();
    }
    let e: StepsError = t.run_steps(10, &Serial).unwrap_err();
    assert_eq!((e.done, e.requested), (0, 10), "{e}");
    assert!(matches!(e.error, Error::CapacityExceeded(_)));
    assert!(e.to_string().ends_with("(after 0 of 10 steps)"), "{e}");
}

#[test]
fn a_protocol_run_is_refused_up_front_without_moving_a_wall() {
    let (mut c, mut run) = compressed(60, 200);
    let bottom = *c.wall(WallId::Bottom);
    let hash = c.state_hash();
    let saved = run;
    // An imposed velocity gradient: the protocol would fight it.
    c.impose_velocity_gradient(DMat3::ZERO, false).unwrap();
    let hash_imposed = c.state_hash();
    let e = run.run_steps(&mut c, 5, &Serial).unwrap_err();
    assert!(matches!(e.error, Error::InvalidState(_)), "{e}");
    assert_eq!((e.done, run), (0, saved));
    assert_eq!(c.state_hash(), hash_imposed);
    c.release_velocity_gradient();
    // A time step above the limit: refused before the update sets the wall load.
    let mut stiff = *c.law();
    stiff.normal_stiffness *= 1000.0;
    c.set_law(stiff).unwrap();
    let hash_stiff = c.state_hash();
    let e = run.run_steps(&mut c, 5, &Serial).unwrap_err();
    assert!(matches!(e.error, Error::UnstableTimeStep { .. }), "{e}");
    assert_eq!((e.done, run), (0, saved));
    assert_eq!(c.state_hash(), hash_stiff);
    assert_eq!(c.wall(WallId::Bottom).control, bottom.control);
    assert_ne!(hash, hash_stiff, "the law is part of the state");
}
