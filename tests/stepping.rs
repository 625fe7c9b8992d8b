//! Determinism, time-step refusal, capacity and input errors, and a short shear-cell run.

use glam::DVec3;
use shearcell_kernel::{
    Capacity, CellDef, Error, Heap, ProtocolRun, SampleDef, Scenario, ShearCell, ShearProtocol,
    SphereDef, Stage, WallId,
};
use shearcell_tests::cell;

fn small_sample(n: usize, seed: u64) -> (SampleDef, ShearCell<Heap>) {
    let mut def = SampleDef::scaled(Scenario::SpheresDense, n);
    def.seed = seed;
    let mut c = cell(&def.cell_def(), def.capacity());
    def.populate(&mut c).unwrap();
    (def, c)
}

fn quick_protocol(def: &SampleDef) -> ShearProtocol {
    ShearProtocol {
        load_change_time: 0.25,
        friction_start_time: 0.25,
        shear_start_time: 0.35,
        approach_velocity: 0.5,
        ..def.protocol()
    }
}

fn state_bits(c: &ShearCell<Heap>) -> Vec<u64> {
    c.bodies()
        .iter()
        .flat_map(|b| {
            [b.position, b.velocity, b.angular_velocity]
                .into_iter()
                .flat_map(|v| v.to_array().map(f64::to_bits))
        })
        .chain([c.bottom_z().to_bits(), c.time().to_bits()])
        .collect()
}

#[test]
fn reruns_are_bit_identical() {
    let run = || {
        let (def, mut c) = small_sample(200, 7);
        let mut p = ProtocolRun::start(quick_protocol(&def), &mut c).unwrap();
        while c.time() < 0.4 {
            p.step(&mut c).unwrap();
        }
        state_bits(&c)
    };
    let a = run();
    assert_eq!(a, run());
    let (_, other) = small_sample(200, 8);
    assert_ne!(a.len(), 0);
    assert_ne!(
        state_bits(&other)[..10],
        a[..10],
        "a different seed gives a different sample"
    );
}

#[test]
fn an_unstable_time_step_is_refused_and_the_state_kept() {
    let (_, mut c) = small_sample(50, 1);
    let dt = c.time_step();
    let limit = c.stable_time_step();
    let err = c.set_time_step(limit * 1.01).unwrap_err();
    assert!(matches!(err, Error::UnstableTimeStep { .. }), "{err}");
    assert_eq!(c.time_step(), dt);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(c.set_time_step(bad).is_err());
        assert_eq!(c.time_step(), dt);
    }
    // A stiffer law makes the current step unstable: the next step is refused, state kept.
    let mut stiff = *c.law();
    stiff.normal_stiffness *= 1000.0;
    c.set_law(stiff).unwrap();
    let before = state_bits(&c);
    assert!(matches!(c.step(), Err(Error::UnstableTimeStep { .. })));
    assert_eq!(state_bits(&c), before);
}

#[test]
fn capacity_and_bad_particles_are_reported_and_leave_the_cell_unchanged() {
    let def = CellDef::default();
    let mut c = cell(&def, Capacity::spheres(2));
    let s = SphereDef {
        position: DVec3::splat(0.04),
        ..SphereDef::default()
    };
    c.add_sphere(&s).unwrap();
    c.add_sphere(&SphereDef {
        position: DVec3::splat(0.05),
        ..s
    })
    .unwrap();
    assert_eq!(c.add_sphere(&s), Err(Error::CapacityExceeded("particles")));
    assert_eq!(c.len(), 2);
    let mut c = cell(&def, Capacity::spheres(4));
    for bad in [
        SphereDef { radius: -1.0, ..s },
        SphereDef {
            radius: f64::NAN,
            ..s
        },
        SphereDef { density: 0.0, ..s },
        SphereDef {
            position: DVec3::new(0.01, -0.01, 0.04),
            ..s
        },
        SphereDef {
            position: DVec3::new(0.01, 0.01, 0.09),
            ..s
        },
        SphereDef {
            velocity: DVec3::new(f64::INFINITY, 0.0, 0.0),
            ..s
        },
    ] {
        assert!(c.add_sphere(&bad).is_err(), "{bad:?}");
        assert_eq!(c.len(), 0);
    }
    assert!(
        CellDef {
            length_x: -1.0,
            ..def
        }
        .validate()
        .is_err()
    );
    assert!(CellDef { top_z: -1.0, ..def }.validate().is_err());
    assert!(
        CellDef {
            skin: f64::NAN,
            ..def
        }
        .validate()
        .is_err()
    );
}

#[test]
fn a_short_shear_cell_run_is_finite_and_holds_the_imposed_load() {
    let (def, mut c) = small_sample(300, 3);
    let protocol = quick_protocol(&def);
    let mut p = ProtocolRun::start(protocol, &mut c).unwrap();
    let area = c.length_x() * c.length_y();
    let mut bottom = Vec::new();
    while c.time() < 0.5 {
        p.step(&mut c).unwrap();
        let t = c.time();
        if t > 0.15 && t < 0.25 {
            // Settled under the preparation load of 15 kPa.
            bottom.push(-c.wall(WallId::Bottom).force.z / area);
        }
    }
    assert_eq!(p.stage(), Stage::Shear);
    let mean = bottom.iter().sum::<f64>() / bottom.len() as f64;
    assert!(
        (mean - 15.0e3).abs() < 0.01 * 15.0e3,
        "bottom wall stress {mean} Pa"
    );
    let region = c.central_region(0.8).unwrap();
    let m = c.measure(&region).unwrap();
    assert!(m.stress.is_finite());
    assert!(
        m.mean_stress > 1.0e3 && m.mean_stress < 3.0e4,
        "{}",
        m.mean_stress
    );
    assert!(
        (m.wall_sigma_bottom - 5.0e3).abs() < 0.05 * 5.0e3,
        "{}",
        m.wall_sigma_bottom
    );
    assert!(
        m.stress_entry(0, 2) > 0.0,
        "shear stress has the sign of the imposed shear"
    );
    assert!(m.wall_tau_top > 0.0 && m.wall_tau_bottom > 0.0);
    assert!(m.kinetic_energy.is_finite());
    // The wall speed is set from the gap before each step: the nominal rate holds closely.
    assert!((m.shear_rate - 0.1).abs() < 1e-4 * 0.1, "{}", m.shear_rate);
}
