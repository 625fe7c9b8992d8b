//! Contact geometry of rounded polyhedra against independent references: an exhaustive
//! brute-force search over all feature pairs (and SAT for penetration), and parry3d.

#[path = "common/oracle.rs"]
mod oracle;
#[path = "common/shapes.rs"]
mod shapes;

use glam::DVec3;
use oracle::WorldCore;
use shapes::*;
use shearcell_kernel::contact::polyhedron::{PairCache, core_distance, polyhedron_polyhedron};
use shearcell_kernel::contact::{Manifold, ManifoldMode, Pose};
use shearcell_kernel::math::Rng;
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;

fn scale_of(a: &ConvexPolyhedron, b: &ConvexPolyhedron) -> f64 {
    a.core_radius() + b.core_radius()
}

#[test]
fn core_distance_matches_brute_force() {
    let shapes = test_shapes();
    let mut rng = Rng::new(1);
    let (mut separated, mut penetrating) = (0, 0);
    for trial in 0..3000 {
        let (na, a) = &shapes[rng.below(shapes.len())];
        let (nb, b) = &shapes[rng.below(shapes.len())];
        let pa = random_pose(&mut rng, 0.01);
        let pb = pose_near(&mut rng, &pa, a, b, 0.2, 1.0);
        let cd = core_distance(a, &pa, b, &pb).expect("finite input");
        let (wa, wb) = (WorldCore::new(a, &pa), WorldCore::new(b, &pb));
        let (d_ref, n_ref) = oracle::signed_distance(&wa, &wb);
        let scale = scale_of(a, b);
        let tol = 1e-10 * scale;
        assert!(
            (cd.distance - d_ref).abs() <= tol,
            "trial {trial} {na}/{nb}: kernel {} oracle {}",
            cd.distance,
            d_ref
        );
        assert!((cd.normal.length() - 1.0).abs() < 1e-12);
        // The points realise the distance along the normal and lie on the cores.
        let gap = cd.point_a - cd.point_b - cd.normal * cd.distance;
        assert!(
            gap.length() <= tol,
            "trial {trial}: inconsistent points {gap}"
        );
        if d_ref > 0.0 {
            separated += 1;
            // p − q is unique for convex sets, so the normal is too (up to conditioning).
            assert!(
                (cd.normal - n_ref).length() <= 1e-7 * scale / d_ref.max(1e-3 * scale),
                "trial {trial}: normal {} vs {}",
                cd.normal,
                n_ref
            );
            assert!(oracle::point_distance(cd.point_a, &wa) <= tol);
            assert!(oracle::point_distance(cd.point_b, &wb) <= tol);
        } else {
            penetrating += 1;
            // The minimum translation along the normal separates the cores.
            let moved: Vec<DVec3> = wa
                .verts
                .iter()
                .map(|v| *v - cd.normal * cd.distance * 1.0000001)
                .collect();
            let wa2 = WorldCore {
                verts: moved.clone(),
                tris: wa
                    .tris
                    .iter()
                    .map(|t| t.map(|v| v - cd.normal * cd.distance * 1.0000001))
                    .collect(),
                edges: wa
                    .edges
                    .iter()
                    .map(|e| e.map(|v| v - cd.normal * cd.distance * 1.0000001))
                    .collect(),
                normals: wa.normals.clone(),
            };
            let (d2, _) = oracle::signed_distance(&wa2, &wb);
            assert!(
                d2 >= -tol,
                "trial {trial}: translating by the depth leaves {d2}"
            );
        }
    }
    assert!(
        separated > 1000 && penetrating > 100,
        "{separated} separated, {penetrating} penetrating"
    );
}

fn parry_core(p: &ConvexPolyhedron) -> parry3d_f64::shape::ConvexPolyhedron {
    let pts: Vec<_> = p
        .vertices()
        .iter()
        .map(|v| parry3d_f64::math::Vector::new(v.x, v.y, v.z))
        .collect();
    parry3d_f64::shape::ConvexPolyhedron::from_convex_hull(&pts).expect("parry hull")
}

fn parry_pose(p: &Pose) -> parry3d_f64::math::Pose {
    let q = p.rotation;
    parry3d_f64::math::Pose::from_parts(
        parry3d_f64::math::Vector::new(p.position.x, p.position.y, p.position.z),
        parry3d_f64::math::Rotation::from_xyzw(q.x, q.y, q.z, q.w),
    )
}

#[test]
fn core_distance_matches_parry() {
    let shapes = test_shapes();
    let cores: Vec<_> = shapes.iter().map(|(_, s)| parry_core(s)).collect();
    let mut rng = Rng::new(2);
    let mut checked = 0;
    for trial in 0..3000 {
        let ia = rng.below(shapes.len());
        let ib = rng.below(shapes.len());
        let (a, b) = (&shapes[ia].1, &shapes[ib].1);
        let pa = random_pose(&mut rng, 0.01);
        let pb = pose_near(&mut rng, &pa, a, b, 0.2, 1.0);
        let cd = core_distance(a, &pa, b, &pb).unwrap();
        let scale = scale_of(a, b);
        let c = parry3d_f64::query::contact(
            &parry_pose(&pa),
            &cores[ia],
            &parry_pose(&pb),
            &cores[ib],
            10.0 * scale,
        )
        .expect("supported")
        .expect("within prediction");
        // parry's EPA is iterative: a looser tolerance when the cores intersect.
        let tol = if c.dist > 0.0 {
            1e-9 * scale
        } else {
            1e-6 * scale
        };
        assert!(
            (c.dist - cd.distance).abs() <= tol,
            "trial {trial}: parry {} kernel {}",
            c.dist,
            cd.distance
        );
        if c.dist > 1e-3 * scale {
            // parry's normal1 points from A to B.
            let n = DVec3::new(-c.normal1.x, -c.normal1.y, -c.normal1.z);
            assert!(
                (n - cd.normal).length() < 1e-6,
                "trial {trial}: normal {n} vs {}",
                cd.normal
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 3000);
}

fn sum_overlap(m: &Manifold) -> f64 {
    m.iter().map(|c| c.overlap).sum()
}

/// Centre of pressure: overlap-weighted mean of the point positions.
fn centre(m: &Manifold) -> DVec3 {
    m.iter().map(|c| c.position * c.overlap).sum::<DVec3>() / sum_overlap(m)
}

#[test]
fn manifold_overlap_is_reach_minus_distance_in_both_modes() {
    let shapes = test_shapes();
    let mut rng = Rng::new(3);
    let mut touching = 0;
    for trial in 0..4000 {
        let (_, a) = &shapes[rng.below(shapes.len())];
        let (_, b) = &shapes[rng.below(shapes.len())];
        let pa = random_pose(&mut rng, 0.01);
        let pb = pose_near(&mut rng, &pa, a, b, 0.3, 1.0);
        let d = oracle::signed_distance(&WorldCore::new(a, &pa), &WorldCore::new(b, &pb)).0;
        let reach = a.rounding() + b.rounding();
        let scale = scale_of(a, b);
        for mode in [ManifoldMode::SinglePoint, ManifoldMode::MultiPoint] {
            let mut cache = PairCache::default();
            let mut m = Manifold::new();
            polyhedron_polyhedron(a, &pa, b, &pb, mode, &mut cache, &mut m);
            if reach - d > 1e-9 * scale {
                assert!(
                    !m.is_empty(),
                    "trial {trial}: missed contact, overlap {}",
                    reach - d
                );
                assert!(
                    (sum_overlap(&m) - (reach - d)).abs() <= 1e-10 * scale,
                    "trial {trial} {mode:?}: {} vs {}",
                    sum_overlap(&m),
                    reach - d
                );
                let n0 = m[0].normal;
                for c in &m {
                    assert!(c.overlap > 0.0 && c.position.is_finite());
                    assert!((c.normal.length() - 1.0).abs() < 1e-12);
                    assert!((c.normal - n0).length() < 1e-14, "one normal per pair");
                }
                if mode == ManifoldMode::MultiPoint {
                    touching += 1;
                    // Distinct feature keys.
                    for i in 0..m.len() {
                        for j in 0..i {
                            assert_ne!(m[i].feature, m[j].feature, "trial {trial}: duplicate key");
                        }
                    }
                }
            } else if reach - d < -1e-9 * scale {
                assert!(
                    m.is_empty(),
                    "trial {trial}: phantom contact at overlap {}",
                    reach - d
                );
            }
        }
    }
    assert!(touching > 500, "{touching}");
}

#[test]
fn swapping_bodies_negates_the_normal_and_keeps_the_overlap() {
    let shapes = test_shapes();
    let mut rng = Rng::new(4);
    let mut n_checked = 0;
    for trial in 0..3000 {
        let (_, a) = &shapes[rng.below(shapes.len())];
        let (_, b) = &shapes[rng.below(shapes.len())];
        let pa = random_pose(&mut rng, 0.01);
        let pb = pose_near(&mut rng, &pa, a, b, 0.3, 0.9);
        let scale = scale_of(a, b);
        for mode in [ManifoldMode::SinglePoint, ManifoldMode::MultiPoint] {
            let (mut m1, mut m2) = (Manifold::new(), Manifold::new());
            polyhedron_polyhedron(a, &pa, b, &pb, mode, &mut PairCache::default(), &mut m1);
            polyhedron_polyhedron(b, &pb, a, &pa, mode, &mut PairCache::default(), &mut m2);
            assert_eq!(m1.is_empty(), m2.is_empty(), "trial {trial}");
            if m1.is_empty() {
                continue;
            }
            n_checked += 1;
            assert!(
                (sum_overlap(&m1) - sum_overlap(&m2)).abs() <= 1e-10 * scale,
                "trial {trial}"
            );
            assert!(
                (m1[0].normal + m2[0].normal).length() < 1e-7,
                "trial {trial}: {} {}",
                m1[0].normal,
                m2[0].normal
            );
            if mode == ManifoldMode::SinglePoint {
                continue;
            }
            // Same contact region up to the role swap (near-degenerate face choices aside).
            let (c1, c2) = (centre(&m1), centre(&m2));
            assert!(
                (c1 - c2).length() <= 0.5 * sum_overlap(&m1).max(1e-9 * scale) + 1e-9 * scale,
                "trial {trial}: centres {c1} {c2}"
            );
        }
    }
    assert!(n_checked > 1000, "{n_checked}");
}

#[test]
fn rigid_motion_of_both_leaves_the_contact_unchanged() {
    let shapes = test_shapes();
    let mut rng = Rng::new(5);
    for trial in 0..2000 {
        let (_, a) = &shapes[rng.below(shapes.len())];
        let (_, b) = &shapes[rng.below(shapes.len())];
        let pa = random_pose(&mut rng, 0.01);
        let pb = pose_near(&mut rng, &pa, a, b, 0.3, 0.9);
        let g = random_pose(&mut rng, 0.05);
        let mv = |p: &Pose| Pose {
            position: g.transform_point(p.position),
            rotation: (g.rotation * p.rotation).normalize(),
        };
        let scale = scale_of(a, b);
        for mode in [ManifoldMode::SinglePoint, ManifoldMode::MultiPoint] {
            let (mut m1, mut m2) = (Manifold::new(), Manifold::new());
            polyhedron_polyhedron(a, &pa, b, &pb, mode, &mut PairCache::default(), &mut m1);
            polyhedron_polyhedron(
                a,
                &mv(&pa),
                b,
                &mv(&pb),
                mode,
                &mut PairCache::default(),
                &mut m2,
            );
            assert_eq!(m1.len(), m2.len(), "trial {trial} {mode:?}");
            for (x, y) in m1.iter().zip(m2.iter()) {
                assert_eq!(x.feature, y.feature, "trial {trial}");
                assert!((x.overlap - y.overlap).abs() <= 1e-10 * scale);
                assert!((g.rotation * x.normal - y.normal).length() < 1e-8);
                assert!((g.transform_point(x.position) - y.position).length() <= 1e-9 * scale);
            }
        }
    }
}

#[test]
fn warm_started_results_equal_cold_ones_along_trajectories() {
    let shapes = test_shapes();
    let mut rng = Rng::new(6);
    let mut contacts = 0;
    for traj in 0..60 {
        let (_, a) = &shapes[rng.below(shapes.len())];
        let (_, b) = &shapes[rng.below(shapes.len())];
        let mut pa = random_pose(&mut rng, 0.001);
        let mut pb = pose_near(&mut rng, &pa, a, b, 0.5, 1.0);
        // B approaches A, both spin slowly.
        let towards = (pa.position - pb.position).normalize()
            * (a.bounding_radius() + b.bounding_radius())
            * 0.004;
        let wa = glam::DQuat::from_axis_angle(rng.unit_vector(), 0.01);
        let wb = glam::DQuat::from_axis_angle(rng.unit_vector(), 0.01);
        let mut cache = PairCache::default();
        let scale = scale_of(a, b);
        for step in 0..200 {
            pb.position += towards;
            pa.rotation = (wa * pa.rotation).normalize();
            pb.rotation = (wb * pb.rotation).normalize();
            for mode in [ManifoldMode::MultiPoint] {
                let (mut warm, mut cold) = (Manifold::new(), Manifold::new());
                polyhedron_polyhedron(a, &pa, b, &pb, mode, &mut cache, &mut warm);
                polyhedron_polyhedron(a, &pa, b, &pb, mode, &mut PairCache::default(), &mut cold);
                assert_eq!(warm.is_empty(), cold.is_empty(), "traj {traj} step {step}");
                if warm.is_empty() {
                    continue;
                }
                contacts += 1;
                assert!((sum_overlap(&warm) - sum_overlap(&cold)).abs() <= 1e-10 * scale);
                assert!((warm[0].normal - cold[0].normal).length() < 1e-8);
                assert!(
                    (centre(&warm) - centre(&cold)).length() <= 1e-6 * scale,
                    "traj {traj} step {step}"
                );
            }
        }
    }
    assert!(contacts > 1000, "{contacts}");
}

#[test]
fn same_inputs_give_the_same_bits() {
    let shapes = test_shapes();
    let mut rng = Rng::new(7);
    for _ in 0..500 {
        let (_, a) = &shapes[rng.below(shapes.len())];
        let (_, b) = &shapes[rng.below(shapes.len())];
        let pa = random_pose(&mut rng, 0.01);
        let pb = pose_near(&mut rng, &pa, a, b, 0.3, 0.9);
        let mut c0 = PairCache::default();
        let mut m = Manifold::new();
        polyhedron_polyhedron(a, &pa, b, &pb, ManifoldMode::MultiPoint, &mut c0, &mut m);
        let (mut c1, mut c2) = (c0, c0);
        let (mut m1, mut m2) = (Manifold::new(), Manifold::new());
        polyhedron_polyhedron(a, &pa, b, &pb, ManifoldMode::MultiPoint, &mut c1, &mut m1);
        polyhedron_polyhedron(a, &pa, b, &pb, ManifoldMode::MultiPoint, &mut c2, &mut m2);
        assert_eq!(c1, c2);
        assert_eq!(m1.len(), m2.len());
        for (x, y) in m1.iter().zip(m2.iter()) {
            assert_eq!(
                x.position.to_array().map(f64::to_bits),
                y.position.to_array().map(f64::to_bits)
            );
            assert_eq!(x.overlap.to_bits(), y.overlap.to_bits());
            assert_eq!(
                x.normal.to_array().map(f64::to_bits),
                y.normal.to_array().map(f64::to_bits)
            );
            assert_eq!(x.feature, y.feature);
        }
    }
}
