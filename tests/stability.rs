//! Numerical stability under stress: time steps up to the refusal limit, energy conservation
//! of an undamped frictionless assembly, energy decay with damping and friction, overlapping
//! starts, intersecting polyhedron cores, a particle pushed through a wall, extreme
//! parameters and size ratios.

use glam::DVec3;
use shearcell_kernel::law::{ContactLaw, NormalDamping};
use shearcell_kernel::math::Rng;
use shearcell_kernel::particle::{PolyhedronDef, SPHERE};
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
use shearcell_kernel::{Capacity, CellDef, Error, Heap, SampleDef, Scenario, ShearCell, SphereDef};
use shearcell_tests::cell;

fn closed_box(law: ContactLaw, l: f64, n: usize, r: f64, seed: u64) -> ShearCell<Heap> {
    let def = CellDef {
        length_x: l,
        length_y: l,
        bottom_z: 0.0,
        top_z: l,
        law,
        skin: 0.2 * r,
        ..CellDef::default()
    };
    let mut c = cell(&def, Capacity::spheres(n));
    let mut rng = Rng::new(seed);
    let mut placed = Vec::new();
    while placed.len() < n {
        let p = DVec3::new(rng.range(0.0, l), rng.range(r, l - r), rng.range(r, l - r));
        if placed.iter().all(|q: &DVec3| {
            let mut d = p - *q;
            d.x -= l * (d.x / l).round();
            d.length() > 2.05 * r
        }) {
            placed.push(p);
            c.add_sphere(&SphereDef {
                position: p,
                radius: r,
                velocity: rng.unit_vector() * 0.3,
                ..SphereDef::default()
            })
            .unwrap();
        }
    }
    c
}

fn elastic_law() -> ContactLaw {
    ContactLaw {
        damping: NormalDamping::Restitution(1.0),
        wall_damping: NormalDamping::Restitution(1.0),
        friction: 0.0,
        wall_friction: 0.0,
        side_wall_friction: 0.0,
        rolling_friction: 0.0,
        ..ContactLaw::PAPER
    }
}

fn energy(c: &ShearCell<Heap>) -> f64 {
    c.kinetic_energy() + c.elastic_energy()
}

#[test]
fn an_undamped_frictionless_gas_conserves_energy() {
    let mut c = closed_box(elastic_law(), 0.03, 300, 1.0e-3, 5);
    c.set_time_step(0.04 * c.contact_time()).unwrap();
    let e0 = energy(&c);
    let mut max_dev: f64 = 0.0;
    let steps = 100_000;
    for _ in 0..steps / 100 {
        c.step_n(100).unwrap();
        max_dev = max_dev.max((energy(&c) - e0).abs() / e0);
    }
    let drift = (energy(&c) - e0) / e0;
    eprintln!(
        "relative energy drift over {steps} steps: {drift:.2e} (max deviation {max_dev:.2e})"
    );
    assert!(max_dev < 1e-3, "energy deviation {max_dev}");
    assert!(c.neighbour_builds() > 10, "the gas moved and collided");
}

#[test]
fn with_damping_and_friction_energy_never_rises() {
    let mut c = closed_box(ContactLaw::PAPER, 0.03, 300, 1.0e-3, 6);
    c.set_time_step(0.04 * c.contact_time()).unwrap();
    let e0 = energy(&c);
    let mut previous = e0;
    for _ in 0..400 {
        c.step_n(50).unwrap();
        let e = energy(&c);
        // Springs exchange energy with motion within a step; allow rounding-level noise.
        assert!(e <= previous * (1.0 + 1e-9) + 1e-15, "{e} > {previous}");
        previous = e;
    }
    assert!(previous < 0.9 * e0, "the gas cools: {previous} vs {e0}");
}

#[test]
fn time_steps_up_to_the_limit_stay_stable_and_beyond_are_refused() {
    let base = closed_box(ContactLaw::PAPER, 0.03, 300, 1.0e-3, 7);
    let tc = base.contact_time();
    for fraction in [0.005, 0.02, 0.05, 0.1, 0.15, 0.2] {
        let mut c = closed_box(ContactLaw::PAPER, 0.03, 300, 1.0e-3, 7);
        c.set_time_step(fraction * tc).unwrap();
        let e0 = energy(&c);
        let steps = (0.02 / (fraction * tc)) as usize;
        c.step_n(steps).unwrap();
        assert!(
            energy(&c).is_finite() && energy(&c) <= e0 * 1.0001,
            "dt = {fraction} t_c"
        );
    }
    let mut c = closed_box(ContactLaw::PAPER, 0.03, 300, 1.0e-3, 7);
    for fraction in [0.21, 0.5, 1.0, 10.0] {
        assert!(matches!(
            c.set_time_step(fraction * tc),
            Err(Error::UnstableTimeStep { .. })
        ));
    }
}

#[test]
fn overlapping_starts_separate_with_bounded_velocities() {
    let law = ContactLaw::PAPER;
    let def = CellDef {
        length_x: 0.05,
        length_y: 0.05,
        top_z: 0.05,
        law,
        skin: 2e-4,
        ..CellDef::default()
    };
    let mut c = cell(&def, Capacity::spheres(8));
    let r = 1.0e-3;
    // Half a diameter of overlap, and a sphere whose centre is beyond the bottom wall.
    c.add_sphere(&SphereDef {
        position: DVec3::new(0.02, 0.025, 0.02),
        radius: r,
        ..SphereDef::default()
    })
    .unwrap();
    c.add_sphere(&SphereDef {
        position: DVec3::new(0.021, 0.025, 0.02),
        radius: r,
        ..SphereDef::default()
    })
    .unwrap();
    c.add_sphere(&SphereDef {
        position: DVec3::new(0.03, 0.025, 0.5 * r),
        radius: r,
        ..SphereDef::default()
    })
    .unwrap();
    c.set_time_step(0.04 * c.contact_time()).unwrap();
    // This start goes deep on purpose: no overlap limit.
    c.set_admissible_overlap(f64::INFINITY).unwrap();
    let m = c.props()[0].mass;
    // The stored elastic energy bounds the speeds: ½ k δ² = ½ m v².
    let v_max = (law.normal_stiffness / m).sqrt() * r * 1.5;
    for _ in 0..2000 {
        c.step().unwrap();
        for b in c.bodies() {
            assert!(
                b.velocity.is_finite() && b.velocity.length() <= v_max,
                "{:?}",
                b.velocity
            );
        }
    }
    assert!(c.bodies()[2].position.z > 0.5 * r, "pushed out of the wall");
    let (a, b) = (c.bodies()[0].position, c.bodies()[1].position);
    assert!((a - b).length() > 1.9 * r, "the pair separated");
}

#[test]
fn polyhedra_with_intersecting_cores_separate() {
    // The softer spring of the first default (1e4 N/m): the velocity bound below is set for
    // the elastic energy of these overlaps at that stiffness.
    let def = CellDef {
        length_x: 0.06,
        length_y: 0.06,
        top_z: 0.06,
        skin: 5e-4,
        law: ContactLaw {
            normal_stiffness: 1.0e4,
            ..ContactLaw::PAPER
        },
        ..CellDef::default()
    };
    let mut c = cell(&def, Capacity::mixed(8));
    let tetra = c.add_shape(ConvexPolyhedron::paper_tetrahedron()).unwrap();
    let octa = c.add_shape(ConvexPolyhedron::paper_octahedron()).unwrap();
    let mut rng = Rng::new(3);
    for (k, shape) in [tetra, octa, tetra].into_iter().enumerate() {
        c.add_polyhedron(&PolyhedronDef {
            shape,
            position: DVec3::new(0.03 + 1.5e-3 * k as f64, 0.03, 0.03),
            orientation: rng.rotation(),
            ..PolyhedronDef::default()
        })
        .unwrap();
    }
    c.set_time_step(0.1 * c.contact_time()).unwrap();
    // This start goes deep on purpose: no overlap limit.
    c.set_admissible_overlap(f64::INFINITY).unwrap();
    for _ in 0..5000 {
        c.step().unwrap();
        for b in c.bodies() {
            assert!(b.velocity.is_finite() && b.velocity.length() < 20.0);
            assert!(b.angular_velocity.is_finite());
        }
    }
    assert!(
        c.orientations()
            .iter()
            .all(|q| (q.length() - 1.0).abs() < 1e-9)
    );
    // They no longer overlap deeply: every pair's bounding spheres are at least apart by the
    // sum of their inradii (the cores were intersecting at the start).
    let b = c.bodies();
    for i in 0..b.len() {
        for j in i + 1..b.len() {
            assert!((b[i].position - b[j].position).length() > 3.0e-3, "{i} {j}");
        }
    }
}

#[test]
fn extreme_parameters_run_or_are_refused_clearly() {
    // Stiffness over six orders of magnitude, densities over four, size ratio ten.
    for (k, rho, ratio) in [
        (1.0e2, 2600.0, 1.0),
        (1.0e8, 2600.0, 1.0),
        (1.0e4, 1.0, 10.0),
        (1.0e4, 1.0e4, 10.0),
    ] {
        let law = ContactLaw {
            normal_stiffness: k,
            ..ContactLaw::PAPER
        };
        let def = CellDef {
            length_x: 0.1,
            length_y: 0.1,
            top_z: 0.1,
            law,
            skin: 5e-4,
            ..CellDef::default()
        };
        let mut c = cell(&def, Capacity::spheres(64));
        let big = 5.0e-3;
        c.add_sphere(&SphereDef {
            position: DVec3::splat(0.05),
            radius: big,
            density: rho,
            ..SphereDef::default()
        })
        .unwrap();
        let small = big / ratio;
        let mut rng = Rng::new(1);
        for _ in 0..30 {
            let dir = rng.unit_vector();
            let p = DVec3::splat(0.05) + dir * (big + small * 0.98);
            c.add_sphere(&SphereDef {
                position: p,
                radius: small,
                density: rho,
                velocity: -dir * 0.1,
                ..SphereDef::default()
            })
            .unwrap();
        }
        c.set_time_step(0.04 * c.contact_time()).unwrap();
        // These starts go deep on purpose: no overlap limit.
        c.set_admissible_overlap(f64::INFINITY).unwrap();
        c.step_n(500).unwrap();
        let m = c.measure(&c.central_region(0.8).unwrap()).unwrap();
        assert!(
            m.stress.is_finite(),
            "k = {k}, rho = {rho}, ratio = {ratio}"
        );
        assert!(
            c.bodies()
                .iter()
                .all(|b| b.position.is_finite() && b.velocity.is_finite())
        );
    }
    // Nonsense parameters are refused by name.
    let bad = ContactLaw {
        normal_stiffness: -1.0,
        ..ContactLaw::PAPER
    };
    assert_eq!(bad.validate(), Err(Error::OutOfRange("normal_stiffness")));
    let bad = ContactLaw {
        friction: f64::NAN,
        ..ContactLaw::PAPER
    };
    assert_eq!(bad.validate(), Err(Error::NotFinite("friction")));
}

/// Overlaps have a limit: a step that could take any overlap past the admissible overlap
/// (half the smallest radius by default) is refused before anything changes, so the cell
/// stays in its last good state and steps on once the cause is removed.
#[test]
fn a_step_that_could_exceed_the_admissible_overlap_is_refused_in_the_last_good_state() {
    let r = 2.5e-3;
    let mut c = closed_box(elastic_law(), 0.04, 20, r, 3);
    c.step_n(20).unwrap();
    assert_eq!(c.admissible_overlap(), 0.5 * r);
    for g in [-1e8, -1e300] {
        c.set_gravity(DVec3::new(0.0, 0.0, g)).unwrap();
        let before = c.state_hash();
        let (t, steps) = (c.time(), c.steps());
        match c.step() {
            Err(Error::NumericalInstability(m)) => assert!(m.contains("admissible"), "{m}"),
            other => panic!("gravity {g}: {other:?}"),
        }
        assert_eq!(c.state_hash(), before, "the refused step changed nothing");
        assert_eq!((c.time(), c.steps()), (t, steps));
        c.set_gravity(DVec3::ZERO).unwrap();
    }
    c.step_n(20).unwrap();
    // Ordinary gravity is fine, and the limit is a setting in (0, 1].
    c.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
    c.step_n(200).unwrap();
    for bad in [0.0, -0.1, f64::NAN] {
        assert!(matches!(
            c.set_admissible_overlap(bad),
            Err(Error::OutOfRange(_))
        ));
    }
    c.set_admissible_overlap(0.2).unwrap();
    assert!((c.admissible_overlap() - 0.2 * r).abs() < 1e-18);
}

/// A particle shot at a wall fast enough to pass half its radius in a step is refused before
/// the step; slower, it bounces.
#[test]
fn a_fast_particle_is_refused_before_it_tunnels() {
    let r = 2.5e-3;
    let mut c = closed_box(elastic_law(), 0.04, 1, r, 9);
    let dt = c.time_step();
    // Half a radius per step: the bound says the overlap could reach the limit.
    c.set_velocity(0, DVec3::new(0.0, 0.0, -0.6 * r / dt), DVec3::ZERO)
        .unwrap();
    let before = c.state_hash();
    assert!(matches!(c.step(), Err(Error::NumericalInstability(_))));
    assert_eq!(c.state_hash(), before);
    // Slower: its wall contact (deepest about 0.23 r) stays within the limit.
    c.set_velocity(0, DVec3::new(0.0, 0.0, -0.02 * r / dt), DVec3::ZERO)
        .unwrap();
    let v0 = 0.02 * r / dt;
    let mut bounced = false;
    for _ in 0..3000 {
        c.step().unwrap();
        bounced |= c.bodies()[0].velocity.z > 0.0;
    }
    assert!(bounced, "it bounced");
    let v = c.bodies()[0].velocity.length();
    assert!((v / v0 - 1.0).abs() < 0.01, "elastic: {v} vs {v0}");
}

/// A rounded polyhedron's contact scale is its inscribed radius (the nearest core face plane
/// from its centre plus the rounding), as a sphere's is its radius: the paper's mix under its
/// corner loads reaches overlaps of 40 % of the 0.5 mm rounding with the cores still apart,
/// which a limit of half the rounding refused in the middle of a 5000-particle run.
#[test]
fn a_polyhedron_admits_half_its_inscribed_radius() {
    let tetra = ConvexPolyhedron::paper_tetrahedron();
    let octa = ConvexPolyhedron::paper_octahedron();
    // Regular solids: the inradius of the core is a third (tetrahedron) or 1/√3 (octahedron)
    // of its circumradius.
    for (p, ratio) in [(&tetra, 1.0 / 3.0), (&octa, 1.0 / 3f64.sqrt())] {
        let expected = p.rounding() + ratio * p.core_radius();
        assert!((p.inscribed_radius() - expected).abs() < 1e-12 * expected);
        assert!(p.inscribed_radius() > 3.0 * p.rounding());
    }
    let def = SampleDef::scaled(Scenario::MixDense, 150);
    let mut c = shearcell_tests::cell(&def.cell_def(), def.capacity());
    def.populate(&mut c).unwrap();
    let spheres = c
        .bodies()
        .iter()
        .zip(c.props())
        .filter(|(_, p)| p.shape == SPHERE)
        .map(|(b, _)| b.radius)
        .fold(f64::INFINITY, f64::min);
    let scale = spheres.min(tetra.inscribed_radius());
    assert!((c.admissible_overlap() - 0.5 * scale).abs() < 1e-15);
    assert!(c.admissible_overlap() > 0.5 * tetra.rounding());
}
