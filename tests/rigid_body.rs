//! Rigid-body rotation of polyhedra (free bodies, no contacts): a body with three different
//! principal moments conserves its world angular momentum and its kinetic energy, and an
//! isotropic body turns about a fixed axis at constant rate; momentum of the sample changes
//! exactly by the wall forces; a cell on statically sized storage steps like a heap one.

use glam::{DQuat, DVec3};
use shearcell_kernel::law::ContactLaw;
use shearcell_kernel::particle::PolyhedronDef;
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
use shearcell_kernel::{
    Capacity, CellDef, FixedBuffers, ProtocolRun, SampleDef, Scenario, ShearCell, SphereDef, WallId,
};
use shearcell_tests::cell;

fn free_cell() -> CellDef {
    CellDef {
        length_x: 0.2,
        length_y: 0.2,
        top_z: 0.2,
        skin: 1e-3,
        ..CellDef::default()
    }
}

fn world_momentum(c: &ShearCell<shearcell_kernel::Heap>, i: usize) -> DVec3 {
    let q = c.orientations()[i];
    let w = c.bodies()[i].angular_velocity;
    q * (c.props()[i].inertia * (q.conjugate() * w))
}

#[test]
fn an_anisotropic_free_body_conserves_angular_momentum_and_energy() {
    let mut c = cell(&free_cell(), Capacity::mixed(4));
    // A brick 1 x 2 x 3 mm: three distinct principal moments.
    let mut corners = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                corners.push(DVec3::new(0.5e-3 * sx, 1.0e-3 * sy, 1.5e-3 * sz));
            }
        }
    }
    let (brick, _) = ConvexPolyhedron::from_vertices(&corners, 0.1e-3).unwrap();
    let id = c.add_shape(brick).unwrap();
    c.add_polyhedron(&PolyhedronDef {
        shape: id,
        position: DVec3::splat(0.1),
        orientation: DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1),
        // Spin mostly about the intermediate axis: the unstable, tumbling case.
        angular_velocity: DVec3::new(0.05, 20.0, 0.05),
        ..PolyhedronDef::default()
    })
    .unwrap();
    let inertia = c.props()[0].inertia;
    assert!(
        inertia.x != inertia.y && inertia.y != inertia.z,
        "{inertia}"
    );
    let dt = 0.5 * c.stable_time_step();
    c.set_time_step(dt).unwrap();
    let l0 = world_momentum(&c, 0);
    let e0 = c.kinetic_energy();
    let mut max_e: f64 = 0.0;
    let mut min_w_y = f64::INFINITY;
    // About 1.5 s of free rotation.
    for _ in 0..(1.5 / dt) as usize {
        c.step().unwrap();
        let l = world_momentum(&c, 0);
        // Exact in exact arithmetic; in floating point the unit quaternion is unit only to a
        // few ulps, which biases each ω ↔ L conversion by that much: ~1e-10 over 2e5 steps.
        assert!((l - l0).length() <= 1e-9 * l0.length(), "{l} vs {l0}");
        max_e = max_e.max((c.kinetic_energy() - e0).abs() / e0);
        let q = c.orientations()[0];
        min_w_y = min_w_y.min((q.conjugate() * c.bodies()[0].angular_velocity).y);
    }
    assert!(max_e < 1e-4, "kinetic energy error {max_e}");
    // Intermediate-axis spin flips (Dzhanibekov effect): the body-frame y rate changes sign.
    assert!(min_w_y < 0.0, "the body tumbled");
}

#[test]
fn an_isotropic_body_turns_about_a_fixed_axis() {
    let mut c = cell(&free_cell(), Capacity::mixed(4));
    let id = c.add_shape(ConvexPolyhedron::paper_octahedron()).unwrap();
    let w = DVec3::new(3.0, -4.0, 12.0);
    c.add_polyhedron(&PolyhedronDef {
        shape: id,
        position: DVec3::splat(0.1),
        angular_velocity: w,
        ..PolyhedronDef::default()
    })
    .unwrap();
    c.set_time_step(0.5 * c.stable_time_step()).unwrap();
    c.step_n(4000).unwrap();
    let t = c.time();
    let expected = DQuat::from_axis_angle(w.normalize(), w.length() * t);
    let q = c.orientations()[0];
    assert!(q.dot(expected).abs() > 1.0 - 1e-12, "{q} vs {expected}");
    assert!((c.bodies()[0].angular_velocity - w).length() < 1e-10 * w.length());
}

#[test]
fn the_sample_momentum_changes_by_the_wall_forces_exactly() {
    let def = SampleDef::scaled(Scenario::SpheresLoose, 200);
    let mut c = cell(&def.cell_def(), def.capacity());
    def.populate(&mut c).unwrap();
    let mut run = ProtocolRun::start(
        shearcell_kernel::ShearProtocol {
            shear_start_time: 0.2,
            approach_velocity: 0.5,
            ..def.protocol()
        },
        &mut c,
    )
    .unwrap();
    while c.time() < 0.25 {
        run.step(&mut c).unwrap();
    }
    let momentum = |c: &ShearCell<shearcell_kernel::Heap>| -> DVec3 {
        c.bodies()
            .iter()
            .zip(c.props())
            .map(|(b, p)| b.velocity * p.mass)
            .sum()
    };
    // Velocity Verlet changes the momentum by dt/2 (F(t) + F(t + dt)); pair forces cancel,
    // so the sums of forces on the particles are minus the wall forces.
    let on_particles = |c: &ShearCell<shearcell_kernel::Heap>| -> DVec3 {
        WallId::ALL.iter().map(|&w| -c.wall(w).force).sum()
    };
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        let (p0, f0) = (momentum(&c), on_particles(&c));
        run.step(&mut c).unwrap();
        let expected = (f0 + on_particles(&c)) * (0.5 * c.time_step());
        let dp = momentum(&c) - p0;
        worst = worst.max((dp - expected).length() / expected.length());
    }
    assert!(worst < 1e-6, "momentum change vs wall impulse: {worst}");
}

#[test]
fn a_cell_on_fixed_buffers_steps_like_a_heap_cell() {
    let def = CellDef {
        length_x: 0.02,
        length_y: 0.02,
        top_z: 0.02,
        skin: 2e-4,
        law: ContactLaw::PAPER,
        ..CellDef::default()
    };
    let mut fixed: Box<FixedBuffers<16, 128, 64, 64>> = Box::default();
    let mut a = ShearCell::new(&def, fixed.buffers()).unwrap();
    let cap = Capacity {
        particles: 16,
        sphere_pairs: 128,
        shape_pairs: 0,
        wall_contacts: 64,
        bins: 64,
        shapes: 0,
    };
    let mut b = cell(&def, cap);
    for k in 0..12 {
        let s = SphereDef {
            position: DVec3::new(
                0.003 + 0.0035 * (k % 4) as f64,
                0.01,
                0.0011 + 0.0025 * (k / 4) as f64,
            ),
            radius: 1e-3,
            velocity: DVec3::new(0.01 * k as f64, -0.02, 0.005),
            ..SphereDef::default()
        };
        a.add_sphere(&s).unwrap();
        b.add_sphere(&s).unwrap();
    }
    a.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
    b.set_gravity(DVec3::new(0.0, 0.0, -9.81)).unwrap();
    let mut touched = 0;
    let steps = (0.05 / a.time_step()) as usize;
    for _ in 0..steps {
        a.step().unwrap();
        b.step().unwrap();
        touched = touched.max(a.diagnostics().wall_contacts);
    }
    assert_eq!(a.state_hash(), b.state_hash());
    assert!(touched > 0, "the spheres reached the floor");
    assert_eq!(
        a.add_sphere(&SphereDef {
            position: DVec3::splat(0.01),
            ..SphereDef::default()
        })
        .map(|_| ()),
        Ok(())
    );
}
