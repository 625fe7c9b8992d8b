//! Measurements: the stress of a known static force network, the strain rate of an imposed
//! affine velocity field, the wall stresses and the error paths.

use glam::{DMat3, DVec3};
use shearcell_kernel::law::{ContactLaw, NormalDamping};
use shearcell_kernel::math::{Rng, entry};
use shearcell_kernel::measure::Region;
use shearcell_kernel::{Capacity, CellDef, Error, Heap, ShearCell, SphereDef};
use shearcell_tests::cell;

fn static_law() -> ContactLaw {
    ContactLaw {
        damping: NormalDamping::Restitution(0.5),
        wall_damping: NormalDamping::Restitution(0.5),
        friction: 0.6,
        rolling_friction: 0.005,
        ..ContactLaw::PAPER
    }
}

/// A simple cubic lattice of spheres whose neighbours overlap by `overlap`, at rest.
fn lattice(n: usize, r: f64, overlap: f64) -> ShearCell<Heap> {
    let a = 2.0 * r - overlap;
    let l = n as f64 * a;
    let def = CellDef {
        length_x: l,
        length_y: l + 2.0 * r,
        bottom_z: 0.0,
        top_z: l + 2.0 * r,
        law: static_law(),
        skin: 0.1 * r,
        ..CellDef::default()
    };
    let mut c = cell(&def, Capacity::spheres(n * n * n));
    for iz in 0..n {
        for iy in 0..n {
            for ix in 0..n {
                let p = DVec3::new((ix as f64 + 0.5) * a, r + iy as f64 * a, r + iz as f64 * a);
                c.add_sphere(&SphereDef {
                    position: p,
                    radius: r,
                    ..SphereDef::default()
                })
                .unwrap();
            }
        }
    }
    c.set_time_step(c.stable_time_step() * 0.1).unwrap();
    c.rebuild().unwrap();
    c
}

#[test]
fn stress_of_a_static_lattice_matches_an_independent_love_sum() {
    let (r, overlap) = (1.0e-3, 2.0e-6);
    let c = lattice(6, r, overlap);
    let a = 2.0 * r - overlap;
    let site = DVec3::new(2.5 * a, r + 2.0 * a, r + 2.0 * a);
    let region = Region {
        center: site,
        radius: 1.8 * a,
    };
    let m = c.measure(&region).unwrap();
    // Independent oracle: every overlapping pair, brute force, compression positive.
    let k = c.law().normal_stiffness;
    let bodies = c.bodies();
    let lx = c.length_x();
    let inside = |p: DVec3| {
        let mut d = p - region.center;
        d.x -= lx * (d.x / lx).round();
        d.length() <= region.radius
    };
    let mut moment = DMat3::ZERO;
    for i in 0..bodies.len() {
        for j in 0..bodies.len() {
            if i == j {
                continue;
            }
            let mut d = bodies[i].position - bodies[j].position;
            d.x -= lx * (d.x / lx).round();
            let dist = d.length();
            let delta = 2.0 * r - dist;
            if delta <= 0.0 || !inside(bodies[i].position) {
                continue;
            }
            let n = d / dist;
            let f = n * (k * delta);
            let branch = -n * (r - 0.5 * delta);
            moment += DMat3::from_cols(branch * f.x, branch * f.y, branch * f.z);
        }
    }
    let expected = moment * (-1.0 / region.volume());
    for row in 0..3 {
        for col in 0..3 {
            let (got, want) = (m.stress_entry(row, col), entry(&expected, row, col));
            assert!(
                (got - want).abs() <= 1e-9 * entry(&expected, 0, 0).abs(),
                "({row},{col}) {got} {want}"
            );
        }
    }
    // The lattice is isotropic: sigma = N a k delta / V on the diagonal, no shear.
    let analytic = m.particles_in_region as f64 * a * k * overlap / region.volume();
    assert!(m.particles_in_region >= 27);
    for d in 0..3 {
        assert!(
            (m.stress_entry(d, d) - analytic).abs() < 1e-9 * analytic,
            "{}",
            m.stress_entry(d, d)
        );
    }
    assert!(m.stress_entry(0, 2).abs() < 1e-9 * analytic);
    assert!(m.mean_stress > 0.0, "compression positive");
}

#[test]
fn strain_rate_of_an_affine_velocity_field_is_recovered_exactly() {
    let def = CellDef {
        length_x: 0.05,
        length_y: 0.05,
        top_z: 0.05,
        ..CellDef::default()
    };
    let mut c = cell(&def, Capacity::spheres(400));
    let mut rng = Rng::new(3);
    let l = DMat3::from_cols_array(&[0.01, -0.02, 0.03, 0.04, -0.05, 0.06, -0.1, 0.07, 0.02]);
    let center = DVec3::splat(0.025);
    for _ in 0..300 {
        let p = DVec3::new(
            rng.range(0.0, 0.05),
            rng.range(0.002, 0.048),
            rng.range(0.002, 0.048),
        );
        // Sparse enough that few spheres overlap; overlaps do not matter to the kinematics.
        let v = l * (p - center) + DVec3::new(0.3, -0.2, 0.1);
        c.add_sphere(&SphereDef {
            position: p,
            radius: 2.0e-4,
            velocity: v,
            ..SphereDef::default()
        })
        .unwrap();
    }
    let region = Region {
        center,
        radius: 0.02,
    };
    let m = c.measure(&region).unwrap();
    let e = m.strain_rate.expect("well-conditioned");
    let want = (l + l.transpose()) * -0.5;
    for row in 0..3 {
        for col in 0..3 {
            assert!(
                (entry(&e, row, col) - entry(&want, row, col)).abs() < 1e-12,
                "({row},{col})"
            );
        }
    }
    // Simple shear v_x = -g z: the compression-positive major strain-rate axis is at 45 deg.
    let g = 0.1;
    let shear = DMat3::from_cols_array(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -g, 0.0, 0.0]);
    for i in 0..c.len() {
        let p = c.position(i).unwrap();
        c.set_velocity(i, shear * (p - center), DVec3::ZERO)
            .unwrap();
    }
    let m = c.measure(&region).unwrap();
    assert!((m.angle_strain_rate_deg.unwrap() - 45.0).abs() < 1e-9);
}

#[test]
fn an_empty_or_flat_region_gives_no_strain_rate_not_garbage() {
    let c = lattice(4, 1.0e-3, 1.0e-6);
    let tiny = Region {
        center: DVec3::new(2e-3, 2e-3, 2e-3),
        radius: 1e-5,
    };
    let m = c.measure(&tiny).unwrap();
    assert_eq!(m.particles_in_region, 0);
    assert!(m.strain_rate.is_none());
    assert!(m.angle_strain_rate_deg.is_none());
    assert_eq!(
        c.measure(&Region {
            radius: -1.0,
            ..tiny
        }),
        Err(Error::OutOfRange("region radius"))
    );
    assert!(matches!(
        c.measure(&Region {
            center: DVec3::NAN,
            ..tiny
        }),
        Err(Error::NotFinite(_))
    ));
}

/// Columns of spheres along `z` on an `n × n` grid whose spheres overlap by `overlap` within
/// a column and are `2r + gap_xy` apart between columns (contacts along `z` only).
fn columns(n: usize, r: f64, overlap: f64, gap_xy: f64) -> ShearCell<Heap> {
    let (a, b) = (2.0 * r + gap_xy, 2.0 * r - overlap);
    let l = n as f64 * a;
    let def = CellDef {
        length_x: l,
        length_y: l + 2.0 * r,
        bottom_z: 0.0,
        top_z: n as f64 * b + 2.0 * r,
        law: static_law(),
        skin: 0.1 * r,
        ..CellDef::default()
    };
    let mut c = cell(&def, Capacity::spheres(n * n * n));
    for iz in 0..n {
        for iy in 0..n {
            for ix in 0..n {
                let p = DVec3::new((ix as f64 + 0.5) * a, r + iy as f64 * a, r + iz as f64 * b);
                c.add_sphere(&SphereDef {
                    position: p,
                    radius: r,
                    ..SphereDef::default()
                })
                .unwrap();
            }
        }
    }
    c.set_time_step(c.stable_time_step() * 0.1).unwrap();
    c.rebuild().unwrap();
    c
}

#[test]
fn fabric_of_a_cubic_lattice_is_isotropic_and_of_columns_is_ez_ez() {
    let (r, overlap) = (1.0e-3, 2.0e-6);
    let c = lattice(6, r, overlap);
    let a = 2.0 * r - overlap;
    let region = Region {
        center: DVec3::new(2.5 * a, r + 2.0 * a, r + 2.0 * a),
        radius: 1.8 * a,
    };
    let m = c.measure(&region).unwrap();
    // 27 sites within 1.8 a (offsets up to (1, 1, 1)); their contacts: 3 · 3 · 3 · 6 pair
    // ends, each contact between two inner sites counted once: 27 · 6 − 54 = 108.
    assert_eq!(m.particles_in_region, 27);
    assert_eq!(m.fabric.contacts, 108);
    let third = DMat3::IDENTITY / 3.0;
    for (name, t) in [
        ("normals", m.fabric.normals),
        ("force", m.fabric.force_weighted),
    ] {
        for row in 0..3 {
            for col in 0..3 {
                let (got, want) = (entry(&t, row, col), entry(&third, row, col));
                assert!((got - want).abs() < 1e-12, "{name} ({row},{col}) {got}");
            }
        }
    }
    // x–z orientations: half of the in-plane weight along x (bin 0), half along z.
    assert!((m.fabric.rose_xz[0] - 0.5).abs() < 1e-12);
    assert!((m.fabric.rose_xz[9] - 0.5).abs() < 1e-12);

    let c = columns(5, r, overlap, 0.2 * r);
    let m = c.measure_cell().unwrap();
    assert_eq!(m.fabric.contacts, 5 * 5 * 4);
    for t in [m.fabric.normals, m.fabric.force_weighted] {
        for row in 0..3 {
            for col in 0..3 {
                let want = if row == 2 && col == 2 { 1.0 } else { 0.0 };
                assert!((entry(&t, row, col) - want).abs() < 1e-12, "({row},{col})");
            }
        }
    }
    assert!((m.fabric.rose_xz[9] - 1.0).abs() < 1e-12);
}
