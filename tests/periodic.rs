//! Periodic boundary in x: a pair straddling x = 0 feels exactly the force it feels inside
//! the cell.

use glam::DVec3;
use shearcell_kernel::law::ContactLaw;
use shearcell_kernel::{Capacity, CellDef, ShearCell, SphereDef};
use shearcell_tests::cell;

const R: f64 = 1.0 / 512.0;

/// Two touching spheres with centres `x_a`, `x_b` and a relative velocity, after `steps`
/// steps of `dt`: velocities and angular velocities.
fn forces_after(x_a: f64, x_b: f64, steps: usize, dt: f64) -> (DVec3, DVec3, DVec3, DVec3) {
    let def = CellDef {
        length_x: 0.125,
        length_y: 0.0625,
        bottom_z: 0.0,
        top_z: 0.0625,
        law: ContactLaw::PAPER,
        skin: 1.0 / 2048.0,
        ..CellDef::default()
    };
    let mut c: ShearCell<_> = cell(&def, Capacity::spheres(8));
    // Binary velocities and time step: every product and sum below is exact.
    let v = 1.0 / 128.0;
    for (x, s) in [(x_a, 1.0), (x_b, -1.0)] {
        c.add_sphere(&SphereDef {
            position: DVec3::new(x, 0.03125, 0.03125),
            radius: R,
            velocity: DVec3::new(s * v, s * v / 4.0, -v / 8.0),
            angular_velocity: DVec3::new(1.0, -2.0, 4.0),
            ..SphereDef::default()
        })
        .unwrap();
    }
    c.set_time_step(dt).unwrap();
    c.step_n(steps).unwrap();
    let (a, b) = (c.body(0).unwrap(), c.body(1).unwrap());
    (
        a.velocity,
        b.velocity,
        a.angular_velocity,
        b.angular_velocity,
    )
}

#[test]
fn pair_across_the_periodic_boundary_matches_the_interior_pair() {
    // Positions on a binary grid so that the image shift is exact in floating point: one
    // force evaluation (normal, tangential and rolling) gives the same bits.
    let gap = 2.0 * R - 1.0 / 65536.0; // overlapping by 1/65536 m
    let dt = 1.0 / 1048576.0;
    let inside = forces_after(0.0625 - 0.5 * gap, 0.0625 + 0.5 * gap, 1, dt);
    let across = forces_after(0.125 - 0.5 * gap, 0.5 * gap, 1, dt);
    assert_eq!(inside, across, "bit-identical across x = 0");
    // The interaction really happened: normal and tangential forces and torques.
    let v = 1.0 / 128.0;
    assert!(inside.0.x < v && inside.0.y != v / 4.0 && inside.2.y != -2.0);
    // Over many steps positions leave the binary grid and differ by rounding only.
    let inside = forces_after(0.061234 - 0.5 * gap, 0.061234 + 0.5 * gap, 50, 1e-6);
    let across = forces_after(0.125 - 0.3 * gap, 0.7 * gap, 50, 1e-6);
    for (u, v) in [
        (inside.0, across.0),
        (inside.1, across.1),
        (inside.2, across.2),
        (inside.3, across.3),
    ] {
        assert!(
            (u - v).length() <= 1e-9 * u.length().max(1e-3),
            "{u} vs {v}"
        );
    }
}
