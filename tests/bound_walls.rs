//! Rough walls: particles bound to the top and bottom walls move with them exactly, pass
//! their forces to them, survive a snapshot, give the serial bits on any thread count, and a
//! bad distance is refused with the state kept.

use glam::DVec3;
use shearcell_kernel::{
    CellDef, Heap, ProtocolRun, SampleDef, Scenario, ShearCell, SphereDef, WallId,
};
use shearcell_tests::{ScopedPool, cell, fast_sheared};

/// A small sample compressed and about to shear (shear starts at 0.14 s).
fn loaded(scenario: Scenario, n: usize) -> (ShearCell<Heap>, ProtocolRun) {
    fast_sheared(&SampleDef::scaled(scenario, n), 0.14)
}

fn bind(c: &mut ShearCell<Heap>) -> usize {
    c.bind_wall_layer().unwrap()
}

/// Bound particles keep their offsets from their wall while it shears and moves, do not
/// turn, and the count is what the masses say.
fn follows(scenario: Scenario) {
    let (mut c, mut run) = loaded(scenario, 150);
    let bound = bind(&mut c);
    assert!(bound >= 10, "{bound} particles bound");
    assert_eq!(c.bound_count(), bound);
    assert_eq!(bind(&mut c), 0, "binding again binds nothing new");
    let members: Vec<usize> = (0..c.len()).filter(|&i| c.props()[i].is_bound()).collect();
    assert_eq!(members.len(), bound);
    let start: Vec<DVec3> = members.iter().map(|&i| c.bodies()[i].position).collect();
    let orient: Vec<_> = members.iter().map(|&i| c.orientations()[i]).collect();
    let mid = 0.5 * (c.bottom_z() + c.top_z());
    let walls0 =
        [WallId::Bottom, WallId::Top].map(|w| (c.wall(w).displacement, c.wall(w).plane.offset));
    for _ in 0..400 {
        run.step(&mut c).unwrap();
    }
    let walls1 =
        [WallId::Bottom, WallId::Top].map(|w| (c.wall(w).displacement, c.wall(w).plane.offset));
    let mut moved = [0usize; 2];
    for (k, &i) in members.iter().enumerate() {
        let b = c.bodies()[i];
        let w = usize::from(start[k].z > mid);
        let mut shift = walls1[w].0 - walls0[w].0;
        // The plane offset is n·x: +z for the bottom wall, -z for the top.
        let dz = (walls1[w].1 - walls0[w].1) * if w == 0 { 1.0 } else { -1.0 };
        shift.z += dz;
        let err = (b.position - start[k] - shift).length();
        assert!(err < 1e-12, "particle {i}: {err:e} m off its wall's motion");
        assert_eq!(b.angular_velocity, DVec3::ZERO);
        assert_eq!(
            c.orientations()[i],
            orient[k],
            "a bound particle does not turn"
        );
        moved[w] += usize::from(shift.x.abs() > 1e-6);
    }
    assert!(
        moved[0] > 0 && moved[1] > 0,
        "both walls sheared their particles: {moved:?}"
    );
}

#[test]
fn bound_spheres_move_with_their_walls() {
    follows(Scenario::SpheresDense);
}

#[test]
fn bound_polyhedra_move_with_their_walls() {
    follows(Scenario::MixDense);
}

/// A free sphere resting on a bound one: its weight reaches the bottom wall through it.
#[test]
fn the_forces_on_a_bound_particle_act_on_its_wall() {
    let def = CellDef {
        length_x: 0.02,
        length_y: 0.02,
        top_z: 0.05,
        gravity: DVec3::new(0.0, 0.0, -9.81),
        ..CellDef::default()
    };
    let mut c = cell(&def, shearcell_kernel::Capacity::spheres(4));
    let r = 0.002;
    let sphere = |z: f64| SphereDef {
        position: DVec3::new(0.01, 0.01, z),
        radius: r,
        ..SphereDef::default()
    };
    c.add_sphere(&sphere(r * 0.999)).unwrap();
    let free = c.add_sphere(&sphere(3.0 * r)).unwrap();
    assert_eq!(
        c.bind_to_walls(0.0).unwrap(),
        1,
        "only the sphere touching the wall"
    );
    let weight = c.props()[free].mass * 9.81;
    for _ in 0..200_000 {
        c.step().unwrap();
    }
    let on_wall = c.wall(WallId::Bottom).force.z;
    assert!(
        (on_wall + weight).abs() < 1e-3 * weight,
        "wall force {on_wall} N against the free sphere's weight {weight} N"
    );
    // The bound sphere stayed where it was bound despite gravity and the load.
    assert!((c.bodies()[0].position.z - r * 0.999).abs() < 1e-12);
}

#[test]
fn a_snapshot_keeps_the_bound_particles_and_replays_the_bits() {
    let (mut c, mut run) = loaded(Scenario::MixDense, 150);
    let bound = bind(&mut c);
    let mut buf = vec![0u8; c.snapshot_size()];
    c.write_snapshot(&mut buf).unwrap();
    let saved = run;
    for _ in 0..300 {
        run.step(&mut c).unwrap();
    }
    let after = c.state_hash();
    let (mut other, _) = loaded(Scenario::MixDense, 150);
    other.restore_snapshot(&buf).unwrap();
    assert_eq!(other.bound_count(), bound);
    let mut run = saved;
    for _ in 0..300 {
        run.step(&mut other).unwrap();
    }
    assert_eq!(other.state_hash(), after);
}

#[test]
fn bound_particles_give_the_serial_bits_on_any_thread_count() {
    let (mut c, run) = loaded(Scenario::MixDense, 150);
    bind(&mut c);
    let mut buf = vec![0u8; c.snapshot_size()];
    c.write_snapshot(&mut buf).unwrap();
    let mut hashes = Vec::new();
    for threads in [1usize, 2, 3] {
        c.restore_snapshot(&buf).unwrap();
        let mut run = run;
        let pool = ScopedPool { threads };
        for _ in 0..200 {
            run.update(&mut c).unwrap();
            c.step_parallel(&pool).unwrap();
        }
        hashes.push(c.state_hash());
    }
    assert!(hashes.windows(2).all(|w| w[0] == w[1]), "{hashes:x?}");
}

#[test]
fn a_bad_distance_is_refused_and_changes_nothing() {
    let (mut c, _) = loaded(Scenario::SpheresDense, 100);
    let h = c.state_hash();
    for bad in [-1e-3, f64::NAN, f64::INFINITY] {
        let e = c.bind_to_walls(bad).unwrap_err();
        assert!(e.to_string().contains("bind_to_walls"), "{e}");
        assert_eq!(c.state_hash(), h);
        assert_eq!(c.bound_count(), 0);
    }
}
