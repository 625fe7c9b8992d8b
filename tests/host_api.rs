//! What a host needs beyond stepping, on the kernel's side: the contact query, per-particle
//! edits, switching the automatic time step back on, and the sign conventions of the calls
//! that mix them (tension-positive kinematics in, compression-positive stress out; wall
//! loads in N, protocol loads in Pa).

use glam::{DMat3, DQuat, DVec3};
use shearcell_kernel::particle::PolyhedronDef;
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
use shearcell_kernel::{
    Capacity, CellDef, Contact, ContactPartner, Error, Heap, ProtocolRun, SampleDef, Scenario,
    Serial, ShearCell, ShearProtocol, SphereDef, WallControl, WallId,
};
use shearcell_tests::cell;

const R: f64 = 2e-3;

fn sphere_at(p: DVec3) -> SphereDef {
    SphereDef {
        position: p,
        radius: R,
        ..SphereDef::default()
    }
}

fn small_box() -> CellDef {
    CellDef {
        length_x: 0.02,
        length_y: 0.02,
        top_z: 0.02,
        ..CellDef::default()
    }
}

fn contacts_of(c: &ShearCell<Heap>) -> Vec<Contact> {
    let n = c.contacts(&mut []);
    let mut out = vec![
        Contact {
            particle: usize::MAX,
            partner: ContactPartner::Wall(WallId::Top),
            point: DVec3::NAN,
            normal: DVec3::NAN,
            overlap: f64::NAN,
            normal_force: f64::NAN,
            tangential_force: DVec3::NAN,
        };
        n
    ];
    assert_eq!(c.contacts(&mut out), n);
    out
}

/// Two overlapping spheres above the bottom wall, the lower one touching it.
fn two_spheres() -> ShearCell<Heap> {
    let mut c = cell(&small_box(), Capacity::spheres(8));
    let overlap = 1e-5;
    c.add_sphere(&sphere_at(DVec3::new(0.01, 0.01, R - 2e-6)))
        .unwrap();
    c.add_sphere(&sphere_at(DVec3::new(0.01, 0.01, 3.0 * R - 2e-6 - overlap)))
        .unwrap();
    c.rebuild().unwrap();
    c
}

#[test]
fn the_contact_query_gives_points_normals_overlaps_and_forces_with_their_signs() {
    let c = two_spheres();
    let contacts = contacts_of(&c);
    assert_eq!(contacts.len(), 2, "{contacts:?}");
    let pair = contacts
        .iter()
        .find(|k| k.partner == ContactPartner::Particle(1))
        .expect("the pair");
    assert_eq!(pair.particle, 0);
    // Normal from the partner (1, above) towards the particle (0, below): -z.
    assert!((pair.normal - DVec3::NEG_Z).length() < 1e-12, "{pair:?}");
    assert!((pair.overlap - 1e-5).abs() < 1e-12, "{pair:?}");
    // Repulsive: positive normal force, k_n times the overlap without friction history.
    let kn = c.law().normal_stiffness;
    assert!(pair.normal_force > 0.0, "{pair:?}");
    assert!(
        (pair.normal_force - kn * pair.overlap).abs() < 1e-9 * kn * pair.overlap,
        "{pair:?}"
    );
    assert!(pair.tangential_force.length() == 0.0, "{pair:?}");
    // The point is midway through the overlap.
    let b0 = c.bodies()[0].position;
    let mid = b0 + DVec3::Z * (R - 0.5 * pair.overlap);
    assert!((pair.point - mid).length() < 1e-12, "{pair:?}");
    let wall = contacts
        .iter()
        .find(|k| k.partner == ContactPartner::Wall(WallId::Bottom))
        .expect("the wall contact");
    assert_eq!(wall.particle, 0);
    assert!((wall.normal - DVec3::Z).length() < 1e-12, "{wall:?}");
    assert!((wall.overlap - 2e-6).abs() < 1e-12, "{wall:?}");
    assert!(wall.normal_force > 0.0, "{wall:?}");
    // Midway through the overlap, too.
    assert!(
        (wall.point.z + 0.5 * wall.overlap).abs() < 1e-12,
        "{wall:?}"
    );
    // The count alone with an empty buffer; a short buffer gets what fits.
    assert_eq!(c.contacts(&mut []), 2);
    let mut one = [contacts[1]];
    assert_eq!(c.contacts(&mut one), 2);
    assert_eq!(one[0], contacts[0]);
}

#[test]
fn a_sliding_contact_has_a_tangential_force_against_the_motion() {
    let mut c = two_spheres();
    // The upper sphere slides along +x over the lower one.
    c.set_velocity(1, DVec3::new(0.05, 0.0, 0.0), DVec3::ZERO)
        .unwrap();
    c.set_gravity(DVec3::ZERO).unwrap();
    for _ in 0..3 {
        c.step().unwrap();
    }
    let pair = contacts_of(&c)
        .into_iter()
        .find(|k| k.partner == ContactPartner::Particle(1))
        .expect("still touching");
    // On particle 0 (below), the partner's drag acts along +x.
    assert!(pair.tangential_force.x > 0.0, "{pair:?}");
    assert!(pair.tangential_force.dot(pair.normal).abs() < 1e-12 * pair.normal_force);
}

/// The Love sum of the contacts the query gives equals the stress of `measure_cell`: every
/// contact, with its force and point, as the measurement sees it.
fn love_sum_matches_the_measurement(c: &ShearCell<Heap>) {
    let lx = c.length_x();
    let bodies = c.bodies();
    let mut moment = DMat3::ZERO;
    let contacts = contacts_of(c);
    assert!(contacts.len() > 10, "{}", contacts.len());
    // Branch vectors to the nearest periodic image of each centre.
    let arm = |p: DVec3, x: DVec3| {
        let mut d = p - x;
        d.x -= lx * (d.x / lx).round();
        d
    };
    let outer = |a: DVec3, f: DVec3| DMat3::from_cols(a * f.x, a * f.y, a * f.z);
    for k in &contacts {
        let f = k.normal * k.normal_force + k.tangential_force;
        moment += outer(arm(k.point, bodies[k.particle].position), f);
        if let ContactPartner::Particle(j) = k.partner {
            assert!(j > k.particle && j < bodies.len());
            moment += outer(arm(k.point, bodies[j].position), -f);
        }
        assert!(k.overlap > 0.0, "{k:?}");
        assert!((k.normal.length() - 1.0).abs() < 1e-12, "{k:?}");
    }
    let m = c.measure_cell().unwrap();
    let volume = lx * c.length_y() * c.gap();
    let love = moment * (-1.0 / volume);
    let scale = m
        .stress
        .abs()
        .to_cols_array()
        .into_iter()
        .fold(0.0, f64::max);
    for (a, b) in love.to_cols_array().iter().zip(m.stress.to_cols_array()) {
        assert!((a - b).abs() <= 1e-9 * scale, "{love} vs {}", m.stress);
    }
}

fn loaded(scenario: Scenario, particles: usize, steps: usize) -> ShearCell<Heap> {
    let def = SampleDef::scaled(scenario, particles);
    let mut c = cell(&def.cell_def(), def.capacity());
    def.populate(&mut c).unwrap();
    let protocol = ShearProtocol {
        approach_velocity: 1.0,
        load_change_time: 0.05,
        friction_start_time: 0.02,
        shear_start_time: 0.05,
        ..def.protocol()
    };
    let mut run = ProtocolRun::start(protocol, &mut c).unwrap();
    for _ in 0..steps {
        run.step(&mut c).unwrap();
    }
    c
}

#[test]
fn the_contacts_of_a_loaded_sample_add_up_to_its_stress() {
    love_sum_matches_the_measurement(&loaded(Scenario::SpheresDense, 300, 2500));
}

#[test]
fn the_contacts_of_a_loaded_mixture_add_up_to_its_stress() {
    love_sum_matches_the_measurement(&loaded(Scenario::MixDense, 150, 1500));
}

#[test]
fn a_moved_particle_starts_its_contacts_afresh_and_the_lists_follow() {
    let mut c = two_spheres();
    assert_eq!(contacts_of(&c).len(), 2);
    let before = c.state_hash();
    // Refusals change nothing.
    assert_eq!(
        c.set_position(2, DVec3::splat(0.01)),
        Err(Error::NoSuchObject("particle index"))
    );
    assert!(matches!(
        c.set_position(1, DVec3::new(0.01, 0.01, -1.0)),
        Err(Error::OutOfRange(_))
    ));
    assert!(matches!(
        c.set_position(1, DVec3::new(f64::NAN, 0.0, 0.0)),
        Err(Error::NotFinite(_))
    ));
    assert_eq!(c.state_hash(), before);
    // Away from the other: only the wall contact is left; x wraps.
    c.set_position(1, DVec3::new(0.025, 0.01, 0.01)).unwrap();
    assert!((c.position(1).unwrap().x - 0.005).abs() < 1e-15);
    assert_eq!(contacts_of(&c).len(), 1);
    c.step().unwrap();
    assert_eq!(contacts_of(&c).len(), 1);
    // Back onto it: the next step's rebuild finds the pair.
    c.set_position(1, DVec3::new(0.01, 0.01, 3.0 * R - 1e-5))
        .unwrap();
    c.step().unwrap();
    assert!(
        contacts_of(&c)
            .iter()
            .any(|k| k.partner == ContactPartner::Particle(1))
    );
}

#[test]
fn turning_a_polyhedron_changes_its_contacts() {
    let mut c = cell(&small_box(), Capacity::mixed(4));
    let cube = c
        .add_shape(ConvexPolyhedron::cube(1.5e-3, 0.2e-3).unwrap())
        .unwrap();
    // A cube resting flat on the bottom wall, slightly pressed in.
    let half = 1.7e-3;
    let i = c
        .add_polyhedron(&PolyhedronDef {
            shape: cube,
            position: DVec3::new(0.01, 0.01, half - 1e-6),
            ..PolyhedronDef::default()
        })
        .unwrap();
    c.rebuild().unwrap();
    let flat = contacts_of(&c);
    assert!(!flat.is_empty());
    assert!(
        c.set_orientation(i, DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0))
            .is_err()
    );
    // Turned 45 degrees about x: an edge would reach below the wall, far beyond the face.
    c.set_orientation(
        i,
        DQuat::from_rotation_x(core::f64::consts::FRAC_PI_4) * 3.0,
    )
    .unwrap();
    assert!(
        (c.orientations()[i].length() - 1.0).abs() < 1e-15,
        "normalised"
    );
    c.step().unwrap_or_else(|e| panic!("{e}"));
    let turned = contacts_of(&c);
    let deepest = |v: &[Contact]| v.iter().map(|k| k.overlap).fold(0.0, f64::max);
    assert!(deepest(&turned) > 10.0 * deepest(&flat), "{turned:?}");
}

#[test]
fn removing_a_particle_renumbers_the_rest_and_keeps_their_histories() {
    let mut c = loaded(Scenario::SpheresDense, 200, 2000);
    let n = c.len();
    let before = contacts_of(&c);
    let k = n / 2;
    let hash = c.state_hash();
    assert_eq!(
        c.remove_particle(n),
        Err(Error::NoSuchObject("particle index"))
    );
    assert_eq!(c.state_hash(), hash);
    let positions: Vec<DVec3> = c.bodies().iter().map(|b| b.position).collect();
    c.remove_particle(k).unwrap();
    assert_eq!(c.len(), n - 1);
    let after_positions: Vec<DVec3> = c.bodies().iter().map(|b| b.position).collect();
    assert_eq!(after_positions[..k], positions[..k]);
    assert_eq!(after_positions[k..], positions[k + 1..]);
    // The same contacts minus those of k, renumbered, with the same forces (tangential
    // histories included).
    let renumber = |i: usize| if i > k { i - 1 } else { i };
    let expected: Vec<Contact> = before
        .iter()
        .filter(|x| x.particle != k && x.partner != ContactPartner::Particle(k))
        .map(|x| Contact {
            particle: renumber(x.particle),
            partner: match x.partner {
                ContactPartner::Particle(j) => ContactPartner::Particle(renumber(j)),
                w => w,
            },
            ..*x
        })
        .collect();
    assert!(expected.len() < before.len());
    assert_eq!(contacts_of(&c), expected);
    // Steps on, rebuilding its lists.
    let builds = c.neighbour_builds();
    c.step().unwrap();
    assert_eq!(c.neighbour_builds(), builds + 1);
    // Down to empty: the sample's time step was set by hand, so it stays.
    let dt = c.time_step();
    while !c.is_empty() {
        c.remove_particle(c.len() - 1).unwrap();
    }
    assert_eq!(c.contacts(&mut []), 0);
    assert_eq!(c.time_step(), dt);
    c.step().unwrap();
}

#[test]
fn the_automatic_time_step_can_be_switched_back_on() {
    let mut c = cell(&small_box(), Capacity::spheres(8));
    assert!(c.automatic_time_step());
    assert_eq!(c.step(), Err(Error::TimeStepNotSet));
    c.add_sphere(&sphere_at(DVec3::splat(0.01))).unwrap();
    let auto = c.time_step();
    assert!(auto > 0.0 && auto < c.stable_time_step());
    c.set_time_step(0.5 * auto).unwrap();
    assert!(!c.automatic_time_step());
    c.add_sphere(&SphereDef {
        radius: 0.5 * R,
        ..sphere_at(DVec3::new(0.005, 0.005, 0.005))
    })
    .unwrap();
    assert_eq!(c.time_step(), 0.5 * auto, "a manual step stays");
    c.set_automatic_time_step();
    assert!(c.automatic_time_step());
    // Follows the lighter particle now, as if it had been automatic throughout.
    let mut fresh = cell(&small_box(), Capacity::spheres(8));
    fresh.add_sphere(&sphere_at(DVec3::splat(0.01))).unwrap();
    fresh
        .add_sphere(&SphereDef {
            radius: 0.5 * R,
            ..sphere_at(DVec3::new(0.005, 0.005, 0.005))
        })
        .unwrap();
    assert_eq!(c.time_step(), fresh.time_step());
    assert!(c.time_step() < auto);
    c.remove_particle(1).unwrap();
    assert_eq!(c.time_step(), auto, "and the particles removed");
    c.step().unwrap();
}

#[test]
fn a_compressive_strain_increment_gives_a_positive_stress() {
    // Tension-positive kinematics in: dh_zz < 0 shortens z. Compression-positive stress
    // out: sigma_zz > 0.
    let mut c = loaded(Scenario::SpheresDense, 200, 2000);
    c.set_gravity(DVec3::ZERO).unwrap();
    let mut scratch = vec![0u8; c.snapshot_size() * 2];
    let dh = DMat3::from_cols(DVec3::ZERO, DVec3::ZERO, DVec3::new(0.0, 0.0, -1e-3));
    let m = c
        .apply_strain_increment(dh, 200, false, &mut scratch, &Serial)
        .unwrap();
    assert!(m.stress.z_axis.z > 0.0, "{}", m.stress);
    // The imposed gradient is the increment over the time: negative L_zz, the top wall
    // moving down (towards the particles).
    let l = c.imposed_velocity_gradient().unwrap();
    assert!(l.z_axis.z < 0.0);
    assert!(c.wall(WallId::Top).velocity.z < 0.0);
    assert!(c.wall(WallId::Bottom).velocity.z > 0.0);
}

#[test]
fn a_wall_load_is_a_force_in_newtons_and_the_protocol_takes_pascals() {
    let def = SampleDef::scaled(Scenario::SpheresDense, 100);
    let mut c = cell(&def.cell_def(), def.capacity());
    def.populate(&mut c).unwrap();
    let protocol = ShearProtocol {
        approach_velocity: 1.0,
        load_change_time: 10.0,
        ..def.protocol()
    };
    let mut run = ProtocolRun::start(protocol, &mut c).unwrap();
    while run.stage() == shearcell_kernel::Stage::Approach {
        run.step(&mut c).unwrap();
    }
    run.step(&mut c).unwrap();
    let area = c.length_x() * c.length_y();
    match c.wall(WallId::Bottom).control {
        WallControl::Load { load, .. } => {
            // Pa times m^2: N; positive pushes the bottom wall into the particles (+z).
            assert_eq!(load, protocol.preparation_stress * area);
            assert!(load > 0.0);
        }
        other => panic!("{other:?}"),
    }
    // By hand: a positive load in N on an empty cell's bottom wall accelerates it along its
    // normal (+z), at load / mass.
    let mut empty = cell(&small_box(), Capacity::spheres(2));
    empty.add_sphere(&sphere_at(DVec3::splat(0.01))).unwrap();
    empty
        .set_wall_control(
            WallId::Bottom,
            WallControl::Load {
                mass: 1.0,
                load: 2.0,
            },
        )
        .unwrap();
    let z0 = empty.bottom_z();
    empty.step().unwrap();
    let dt = empty.time_step();
    let v = empty.wall(WallId::Bottom).velocity.z;
    assert!((v - 2.0 * dt).abs() < 1e-12 * 2.0 * dt + 1e-18, "{v}");
    assert!(empty.bottom_z() > z0);
}
