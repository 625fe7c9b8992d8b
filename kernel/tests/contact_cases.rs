//! Contact geometry of rounded polyhedra in constructed configurations: the degenerate feature
//! pairs, resting faces, deep penetration, tiny cores, non-finite input, and the continuity of
//! the multi-point manifold as a resting face slides and spins.

#[path = "common/oracle.rs"]
mod oracle;
#[path = "common/shapes.rs"]
mod shapes;

use glam::{DQuat, DVec3};
use oracle::WorldCore;
use shearcell_kernel::contact::polyhedron::*;
use shearcell_kernel::contact::sphere::sphere_sphere;
use shearcell_kernel::contact::{Manifold, ManifoldMode, Plane, Pose};
use shearcell_kernel::math::Rng;
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
use std::f64::consts::{FRAC_PI_4, SQRT_2};

const MODES: [ManifoldMode; 2] = [ManifoldMode::SinglePoint, ManifoldMode::MultiPoint];

fn manifold(
    a: &ConvexPolyhedron,
    pa: &Pose,
    b: &ConvexPolyhedron,
    pb: &Pose,
    mode: ManifoldMode,
) -> Manifold {
    let mut m = Manifold::new();
    polyhedron_polyhedron(a, pa, b, pb, mode, &mut PairCache::default(), &mut m);
    m
}

fn total(m: &Manifold) -> f64 {
    m.iter().map(|c| c.overlap).sum()
}

fn centre(m: &Manifold) -> DVec3 {
    m.iter().map(|c| c.position * c.overlap).sum::<DVec3>() / total(m)
}

fn kind(key: u32) -> u8 {
    decode_feature(key).0
}

fn pose(p: DVec3, q: DQuat) -> Pose {
    Pose {
        position: p,
        rotation: q,
    }
}

#[test]
fn vertex_on_face() {
    let a = ConvexPolyhedron::tetrahedron(1.0, 0.1).unwrap();
    let b = ConvexPolyhedron::cube(1.0, 0.1).unwrap();
    let q = DQuat::from_rotation_arc(a.vertices()[0].normalize(), -DVec3::Z);
    let gap = 0.15;
    let pa = pose(DVec3::new(0.2, -0.3, 1.0 + gap + 1.0), q);
    for mode in MODES {
        let m = manifold(&a, &pa, &b, &Pose::at(DVec3::ZERO), mode);
        assert_eq!(m.len(), 1, "{mode:?}");
        let c = m[0];
        assert_eq!(kind(c.feature), FeatureKind::VertexFace as u8);
        assert!((c.overlap - 0.05).abs() < 1e-14);
        assert!((c.normal - DVec3::Z).length() < 1e-14);
        assert!(
            (c.position - DVec3::new(0.2, -0.3, 1.075)).length() < 1e-14,
            "{}",
            c.position
        );
    }
}

#[test]
fn vertex_on_edge_and_vertex_on_vertex() {
    let t = ConvexPolyhedron::tetrahedron(1.0, 0.1).unwrap();
    let c = ConvexPolyhedron::cube(1.0, 0.1).unwrap();
    let o = ConvexPolyhedron::octahedron(1.0, 0.1).unwrap();
    let down = DQuat::from_rotation_arc(t.vertices()[0].normalize(), -DVec3::Z);
    let gap = 0.13;
    // Vertex down onto the top edge (along y) of a cube turned 45° about y.
    let pb = pose(DVec3::ZERO, DQuat::from_rotation_y(FRAC_PI_4));
    let pa = pose(DVec3::new(0.0, 0.3, SQRT_2 + gap + 1.0), down);
    // Vertex down onto the top vertex of an octahedron.
    let po = Pose::at(DVec3::ZERO);
    let pv = pose(DVec3::new(0.0, 0.0, 1.0 + gap + 1.0), down);
    for mode in MODES {
        let m = manifold(&t, &pa, &c, &pb, mode);
        assert_eq!(m.len(), 1, "{mode:?}: {m:?}");
        assert_eq!(kind(m[0].feature), FeatureKind::VertexEdge as u8);
        assert!((m[0].overlap - (0.2 - gap)).abs() < 1e-13);
        assert!((m[0].normal - DVec3::Z).length() < 1e-12);
        assert!((m[0].position - DVec3::new(0.0, 0.3, SQRT_2 + gap / 2.0)).length() < 1e-12);
        let m = manifold(&t, &pv, &o, &po, mode);
        assert_eq!(m.len(), 1, "{mode:?}: {m:?}");
        assert_eq!(kind(m[0].feature), FeatureKind::VertexVertex as u8);
        assert!((m[0].overlap - (0.2 - gap)).abs() < 1e-13);
        assert!((m[0].normal - DVec3::Z).length() < 1e-12);
        // Swapped roles: the normal flips, the kinds mirror.
        let m = manifold(&c, &pb, &t, &pa, mode);
        assert_eq!(kind(m[0].feature), FeatureKind::EdgeVertex as u8);
        assert!((m[0].normal + DVec3::Z).length() < 1e-12);
    }
}

#[test]
fn edge_crossing_edge() {
    let c = ConvexPolyhedron::cube(1.0, 0.1).unwrap();
    let gap = 0.12;
    let pa = pose(
        DVec3::new(0.0, 0.0, 2.0 * SQRT_2 + gap),
        DQuat::from_rotation_x(FRAC_PI_4),
    );
    let pb = pose(DVec3::ZERO, DQuat::from_rotation_y(FRAC_PI_4));
    for mode in MODES {
        let m = manifold(&c, &pa, &c, &pb, mode);
        assert_eq!(m.len(), 1, "{mode:?}: {m:?}");
        assert_eq!(kind(m[0].feature), FeatureKind::EdgeEdge as u8);
        assert!((m[0].overlap - (0.2 - gap)).abs() < 1e-13);
        assert!((m[0].normal - DVec3::Z).length() < 1e-13);
        assert!((m[0].position - DVec3::new(0.0, 0.0, SQRT_2 + gap / 2.0)).length() < 1e-13);
    }
}

#[test]
fn parallel_edges_give_the_ends_of_their_overlap() {
    let c = ConvexPolyhedron::cube(1.0, 0.1).unwrap();
    let gap = 0.12;
    let rot = DQuat::from_rotation_x(FRAC_PI_4);
    let pa = pose(DVec3::new(0.5, 0.0, 2.0 * SQRT_2 + gap), rot);
    let pb = pose(DVec3::ZERO, rot);
    let m = manifold(&c, &pa, &c, &pb, ManifoldMode::MultiPoint);
    assert_eq!(m.len(), 2, "{m:?}");
    let mut xs: Vec<f64> = m.iter().map(|p| p.position.x).collect();
    xs.sort_by(f64::total_cmp);
    assert!(
        (xs[0] + 0.5).abs() < 1e-12 && (xs[1] - 1.0).abs() < 1e-12,
        "{xs:?}"
    );
    for p in &m {
        assert!((p.overlap - (0.2 - gap) / 2.0).abs() < 1e-12);
        assert!(p.position.y.abs() < 1e-12);
    }
    let s = manifold(&c, &pa, &c, &pb, ManifoldMode::SinglePoint);
    assert_eq!(s.len(), 1);
    assert!((s[0].overlap - (0.2 - gap)).abs() < 1e-13);
    assert!(s[0].position.x >= -0.5 - 1e-12 && s[0].position.x <= 1.0 + 1e-12);
}

#[test]
fn face_on_face() {
    let c = ConvexPolyhedron::cube(1.0, 0.1).unwrap();
    let gap = 0.16;
    let pa = pose(DVec3::new(0.5, 0.3, 2.0 + gap), DQuat::IDENTITY);
    let m = manifold(
        &c,
        &pa,
        &c,
        &Pose::at(DVec3::ZERO),
        ManifoldMode::MultiPoint,
    );
    assert_eq!(m.len(), 4);
    let mut corners: Vec<(f64, f64)> = m.iter().map(|p| (p.position.x, p.position.y)).collect();
    corners.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let want = [(-0.5, -0.7), (-0.5, 1.0), (1.0, -0.7), (1.0, 1.0)];
    for (g, w) in corners.iter().zip(want.iter()) {
        assert!(
            (g.0 - w.0).abs() < 1e-12 && (g.1 - w.1).abs() < 1e-12,
            "{corners:?}"
        );
    }
    for p in &m {
        assert!((p.overlap - 0.01).abs() < 1e-12);
        assert!(
            (p.position.z - 1.08).abs() < 1e-12,
            "midway between the surfaces"
        );
        let k = kind(p.feature);
        assert!(
            k == FeatureKind::VertexFace as u8
                || k == FeatureKind::FaceVertex as u8
                || k == FeatureKind::EdgeEdge as u8
        );
    }
    // Spun by 30°: an octagon, reduced to four points that keep the total and the centre.
    let pa = pose(
        DVec3::new(0.0, 0.0, 2.0 + gap),
        DQuat::from_rotation_z(30f64.to_radians()),
    );
    let m = manifold(
        &c,
        &pa,
        &c,
        &Pose::at(DVec3::ZERO),
        ManifoldMode::MultiPoint,
    );
    assert_eq!(m.len(), 4);
    assert!((total(&m) - 0.04).abs() < 1e-13);
    let cp = centre(&m);
    assert!(cp.x.abs() < 1e-3 && cp.y.abs() < 1e-3, "{cp}");
}

/// The rotation that puts face `f` of `p` down (outward normal −z).
fn face_down(p: &ConvexPolyhedron, f: usize) -> DQuat {
    DQuat::from_rotation_arc(p.face_normal(f), -DVec3::Z)
}

#[test]
fn resting_faces_on_a_plane() {
    let floor = Plane {
        normal: DVec3::Z,
        offset: 0.0,
    };
    for (p, n) in [
        (ConvexPolyhedron::paper_tetrahedron(), 3),
        (ConvexPolyhedron::paper_octahedron(), 3),
        (ConvexPolyhedron::cube(0.002, 0.0004).unwrap(), 4),
    ] {
        let q = face_down(&p, 0);
        let drop = p.face_offset(0); // centroid height above the face plane
        let overlap = 2e-5;
        let pos = DVec3::new(0.01, -0.02, drop + p.rounding() - overlap);
        let mut m = Manifold::new();
        polyhedron_plane(&p, &pose(pos, q), &floor, ManifoldMode::MultiPoint, &mut m);
        assert_eq!(m.len(), n);
        assert!((total(&m) - overlap).abs() < 1e-15);
        for c in &m {
            assert!((c.overlap - overlap / n as f64).abs() < 1e-15);
            assert_eq!(c.normal, DVec3::Z);
            assert_eq!(kind(c.feature), FeatureKind::VertexPlane as u8);
            assert!(
                (c.position.z + overlap / 2.0).abs() < 1e-15,
                "midway between the surfaces"
            );
        }
        // The force-weighted centre is under the centroid.
        let cp = centre(&m);
        assert!(
            (cp.x - pos.x).abs() < 1e-15 && (cp.y - pos.y).abs() < 1e-15,
            "{cp} {pos}"
        );
        // Tilted a little about x: the total is the deepest overlap, the centre moves downhill.
        let tilt = DQuat::from_rotation_x(0.01) * q;
        let mut t = Manifold::new();
        polyhedron_plane(
            &p,
            &pose(pos, tilt),
            &floor,
            ManifoldMode::MultiPoint,
            &mut t,
        );
        let smin = p
            .vertices()
            .iter()
            .map(|v| (tilt * *v + pos).z)
            .fold(f64::INFINITY, f64::min);
        assert!((total(&t) - (p.rounding() - smin)).abs() < 1e-15);
        let ct = centre(&t);
        let low = p
            .vertices()
            .iter()
            .map(|v| tilt * *v + pos)
            .min_by(|a, b| a.z.total_cmp(&b.z))
            .unwrap();
        assert!(
            (ct - pos).truncate().dot((low - pos).truncate()) > 0.0,
            "centre moves towards the low side"
        );
        // Single-point mode: one point at the deepest vertex.
        let mut s = Manifold::new();
        polyhedron_plane(
            &p,
            &pose(pos, tilt),
            &floor,
            ManifoldMode::SinglePoint,
            &mut s,
        );
        assert_eq!(s.len(), 1);
        assert!((s[0].position.truncate() - low.truncate()).length() < 1e-15);
    }
}

#[test]
fn face_on_face_of_the_papers_particles_is_centred() {
    // A tetrahedron resting on an octahedron face: three points, centre under the tetrahedron.
    let t = ConvexPolyhedron::paper_tetrahedron();
    let o = ConvexPolyhedron::paper_octahedron();
    let qo = DQuat::from_rotation_arc(o.face_normal(0), DVec3::Z);
    let qt = face_down(&t, 0);
    let overlap = 1e-5;
    let h = o.face_offset(0) + t.face_offset(0) + 2.0 * 0.0005 - overlap;
    let pt = pose(DVec3::new(0.0, 0.0, h), qt);
    let m = manifold(
        &t,
        &pt,
        &o,
        &pose(DVec3::ZERO, qo),
        ManifoldMode::MultiPoint,
    );
    assert!((total(&m) - overlap).abs() < 1e-15);
    assert!(m.len() >= 3, "{m:?}");
    let cp = centre(&m);
    // The octahedron face (edge 0.38 cm) is smaller than the tetrahedron's (0.57 cm): the contact
    // region is their intersection, centred on the common axis.
    assert!(cp.truncate().length() < 1e-4 * 0.005, "{cp}");
}

#[test]
fn intersecting_cores_use_the_minimum_translation_axis() {
    let c = ConvexPolyhedron::cube(1.0, 0.1).unwrap();
    let mut rng = Rng::new(9);
    for _ in 0..300 {
        let pa = pose(
            DVec3::new(
                rng.range(-0.3, 0.3),
                rng.range(-0.3, 0.3),
                rng.range(1.5, 1.95),
            ),
            DQuat::from_rotation_z(rng.range(-0.2, 0.2)),
        );
        let pb = Pose::at(DVec3::ZERO);
        let d_ref = oracle::signed_distance(&WorldCore::new(&c, &pa), &WorldCore::new(&c, &pb)).0;
        assert!(d_ref < 0.0);
        for mode in MODES {
            let m = manifold(&c, &pa, &c, &pb, mode);
            assert!(!m.is_empty());
            assert!(
                (total(&m) - (0.2 - d_ref)).abs() < 1e-12,
                "{} vs {}",
                total(&m),
                0.2 - d_ref
            );
            assert!(m[0].normal.z > 0.99, "A is above B: normal {}", m[0].normal);
        }
    }
}

#[test]
fn sphere_polyhedron_matches_the_brute_force_distance() {
    let shapes = shapes::test_shapes();
    let mut rng = Rng::new(10);
    let mut hits = 0;
    for trial in 0..5000 {
        let (_, p) = &shapes[rng.below(shapes.len())];
        let pose = shapes::random_pose(&mut rng, 0.01);
        let radius = rng.range(0.0005, 0.004);
        let c = pose.position
            + rng.unit_vector() * (p.bounding_radius() + radius) * rng.range(0.0, 1.05);
        let core = WorldCore::new(p, &pose);
        let d = oracle::point_signed_distance(c, &core, p, &pose);
        let reach = radius + p.rounding();
        let scale = p.core_radius() + radius;
        match sphere_polyhedron(c, radius, p, &pose) {
            Some(k) => {
                hits += 1;
                assert!(
                    (k.overlap - (reach - d)).abs() < 1e-12 * scale,
                    "trial {trial}: {} vs {}",
                    k.overlap,
                    reach - d
                );
                assert!((k.normal.length() - 1.0).abs() < 1e-12);
                // The normal points from the polyhedron to the sphere centre (outward).
                let surface_a = c - k.normal * radius;
                let surface_b = surface_a + k.normal * k.overlap;
                assert!((k.position - 0.5 * (surface_a + surface_b)).length() < 1e-12 * scale);
                if d > 1e-9 * scale {
                    let q = c - k.normal * d;
                    assert!(
                        oracle::point_distance(q, &core) < 1e-12 * scale,
                        "closest point on the core"
                    );
                }
            }
            None => assert!(
                reach - d <= 1e-12 * scale,
                "trial {trial}: missed overlap {}",
                reach - d
            ),
        }
    }
    assert!(hits > 2000, "{hits}");
}

#[test]
fn tiny_cores_reduce_to_spheres() {
    let r = 1e-3;
    let tiny = ConvexPolyhedron::tetrahedron(1e-12, r).unwrap();
    let mut rng = Rng::new(12);
    for _ in 0..500 {
        let pa = shapes::random_pose(&mut rng, 1e-3);
        let pb = Pose {
            position: pa.position + rng.unit_vector() * rng.range(0.0, 2.1e-3),
            rotation: rng.rotation(),
        };
        let want = sphere_sphere(pa.position, r, pb.position, r);
        for mode in MODES {
            let m = manifold(&tiny, &pa, &tiny, &pb, mode);
            match want {
                Some(w) if w.overlap > 1e-9 => {
                    assert_eq!(m.len(), 1, "{m:?}");
                    assert!(
                        (m[0].overlap - w.overlap).abs() < 1e-11,
                        "{} {}",
                        m[0].overlap,
                        w.overlap
                    );
                    assert!((m[0].normal - w.normal).length() < 1e-6);
                    assert!((m[0].position - w.position).length() < 1e-11);
                }
                Some(_) => {}
                None => assert!(m.is_empty() || m[0].overlap < 1e-11),
            }
        }
        let s = sphere_polyhedron(pb.position, 1.5e-3, &tiny, &pa);
        match sphere_sphere(pb.position, 1.5e-3, pa.position, r) {
            Some(w) if w.overlap > 1e-9 => {
                let s = s.unwrap();
                assert!((s.overlap - w.overlap).abs() < 1e-11);
                assert!((s.normal - w.normal).length() < 1e-6);
            }
            _ => {}
        }
        let floor = Plane {
            normal: DVec3::Z,
            offset: pa.position.z - rng.range(0.0, 0.99e-3),
        };
        let mut m = Manifold::new();
        polyhedron_plane(&tiny, &pa, &floor, ManifoldMode::MultiPoint, &mut m);
        let w = shearcell_kernel::contact::sphere::sphere_plane(pa.position, r, &floor).unwrap();
        assert!((total(&m) - w.overlap).abs() < 1e-11);
    }
}

#[test]
fn non_finite_input_gives_no_contact() {
    let t = ConvexPolyhedron::paper_tetrahedron();
    let good = Pose::at(DVec3::ZERO);
    let near = Pose::at(DVec3::new(0.004, 0.0, 0.0));
    let bads = [
        Pose::at(DVec3::new(f64::NAN, 0.0, 0.0)),
        Pose::at(DVec3::new(f64::INFINITY, 0.0, 0.0)),
        Pose {
            position: near.position,
            rotation: DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0),
        },
        Pose {
            position: near.position,
            rotation: DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0),
        },
        Pose {
            position: near.position,
            rotation: DQuat::from_xyzw(f64::INFINITY, 0.0, 0.0, 1.0),
        },
    ];
    let mut m = Manifold::new();
    polyhedron_polyhedron(
        &t,
        &good,
        &t,
        &near,
        ManifoldMode::MultiPoint,
        &mut PairCache::default(),
        &mut m,
    );
    assert!(!m.is_empty());
    for bad in &bads {
        for mode in MODES {
            let mut cache = PairCache::default();
            polyhedron_polyhedron(&t, &good, &t, bad, mode, &mut cache, &mut m);
            assert!(m.is_empty());
            polyhedron_polyhedron(&t, bad, &t, &good, mode, &mut cache, &mut m);
            assert!(m.is_empty());
            polyhedron_plane(
                &t,
                bad,
                &Plane {
                    normal: DVec3::Z,
                    offset: 0.0,
                },
                mode,
                &mut m,
            );
            assert!(m.is_empty());
        }
        assert!(
            sphere_polyhedron(bad.position, 0.002, &t, &good).is_none() || bad.position.is_finite()
        );
        assert!(sphere_polyhedron(DVec3::new(0.003, 0.0, 0.0), 0.002, &t, bad).is_none());
        assert!(core_distance(&t, &good, &t, bad).is_none());
    }
    assert!(sphere_polyhedron(DVec3::ZERO, f64::NAN, &t, &good).is_none());
    assert!(sphere_polyhedron(DVec3::ZERO, -1.0, &t, &good).is_none());
    let mut m = Manifold::new();
    polyhedron_plane(
        &t,
        &good,
        &Plane {
            normal: DVec3::new(f64::NAN, 0.0, 1.0),
            offset: 0.0,
        },
        ManifoldMode::MultiPoint,
        &mut m,
    );
    assert!(m.is_empty());
    polyhedron_plane(
        &t,
        &good,
        &Plane {
            normal: DVec3::Z,
            offset: f64::NAN,
        },
        ManifoldMode::MultiPoint,
        &mut m,
    );
    assert!(m.is_empty());
}

/// Force and torque about A's centre of a manifold with unit stiffness: F = Σ overlap·n.
fn wrench(m: &Manifold, ca: DVec3) -> (DVec3, DVec3) {
    let mut f = DVec3::ZERO;
    let mut t = DVec3::ZERO;
    for c in m {
        f += c.normal * c.overlap;
        t += (c.position - ca).cross(c.normal * c.overlap);
    }
    (f, t)
}

/// Largest step-to-step change of force and torque along a path of poses of A.
fn max_jumps(
    a: &ConvexPolyhedron,
    b: &ConvexPolyhedron,
    pb: &Pose,
    path: &[Pose],
) -> (f64, f64, f64) {
    let mut cache = PairCache::default();
    let mut prev: Option<(DVec3, DVec3)> = None;
    let (mut jf, mut jt, mut fmax) = (0.0f64, 0.0f64, 0.0f64);
    for pa in path {
        let mut m = Manifold::new();
        polyhedron_polyhedron(a, pa, b, pb, ManifoldMode::MultiPoint, &mut cache, &mut m);
        let w = wrench(&m, pa.position);
        fmax = fmax.max(w.0.length());
        if let Some(p) = prev {
            jf = jf.max((w.0 - p.0).length());
            jt = jt.max((w.1 - p.1).length());
        }
        prev = Some(w);
    }
    (jf, jt, fmax)
}

#[test]
fn sliding_and_spinning_a_resting_face_changes_the_force_smoothly() {
    let t = ConvexPolyhedron::tetrahedron(1.0, 0.1).unwrap();
    let slab = ConvexPolyhedron::cube(1.5, 0.1).unwrap();
    let qt = face_down(&t, 0);
    let overlap = 0.02;
    let z = 1.5 + t.face_offset(0) + 0.2 - overlap;
    let step = 1e-3;
    // Slide across the slab's edge while the face stays supported: the contact polygon goes
    // from a triangle to a quadrilateral and back as vertices pass the edge, but the pair
    // overlap (hence the force) does not change at all.
    let slide: Vec<Pose> = (0..1350)
        .map(|i| pose(DVec3::new(0.5 + i as f64 * step, 0.1, z), qt))
        .collect();
    let (jf, jt, fmax) = max_jumps(&t, &slab, &Pose::at(DVec3::ZERO), &slide);
    assert!(jf <= 1e-12, "force jump {jf} (F {fmax})");
    // The centre of pressure moves by about one step per step: no torque jumps either.
    assert!(jt <= 1.5 * step * fmax, "torque jump {jt}");
    // On until the last vertex rolls off the rounded edge: the normal then turns at a rate of
    // 1/(core distance) per unit slide, so the force is Lipschitz with that constant.
    let slide: Vec<Pose> = (0..2000)
        .map(|i| pose(DVec3::new(0.5 + i as f64 * step, 0.1, z), qt))
        .collect();
    let (jf, _, fmax) = max_jumps(&t, &slab, &Pose::at(DVec3::ZERO), &slide);
    let d = 0.2 - overlap;
    assert!(
        jf <= 2.0 * step * (fmax / d + 1.0),
        "force jump {jf} (F {fmax})"
    );
    // Spin about the vertical on the middle of the slab: the contact polygon changes shape.
    let spin: Vec<Pose> = (0..1200)
        .map(|i| {
            pose(
                DVec3::new(0.3, 0.2, z),
                DQuat::from_rotation_z(i as f64 * 0.002) * qt,
            )
        })
        .collect();
    let (jf, jt, _) = max_jumps(&t, &slab, &Pose::at(DVec3::ZERO), &spin);
    assert!(
        jf <= 1e-12,
        "force constant while the face rests: jump {jf}"
    );
    assert!(
        jt <= 1e-12,
        "the face stays inside the slab's: no torque about the centre ({jt})"
    );
    // Spin a tetrahedron on a tetrahedron: the hexagon/triangle intersection changes topology.
    let qb = DQuat::from_rotation_arc(t.face_normal(0), DVec3::Z);
    let zt = 2.0 * t.face_offset(0) + 0.2 - overlap;
    let spin: Vec<Pose> = (0..1600)
        .map(|i| {
            pose(
                DVec3::new(0.05, 0.0, zt),
                DQuat::from_rotation_z(i as f64 * 0.002) * qt,
            )
        })
        .collect();
    let (jf, jt, fmax) = max_jumps(&t, &t, &pose(DVec3::ZERO, qb), &spin);
    assert!(jf <= 1e-12, "jump {jf}");
    // Rotation steps of 0.002 rad with a lever below the unit size.
    assert!(jt <= 0.002 * fmax, "torque jump {jt} (F {fmax})");
}

#[test]
fn pair_cache_is_small_plain_data() {
    assert!(std::mem::size_of::<PairCache>() <= 40);
    let t = ConvexPolyhedron::paper_tetrahedron();
    let o = ConvexPolyhedron::paper_octahedron();
    let pa = Pose::at(DVec3::ZERO);
    let pb = pose(DVec3::new(0.0052, 0.001, 0.0), DQuat::from_rotation_z(0.3));
    let mut cache = PairCache::default();
    assert_eq!(cache, PairCache::COLD);
    let mut m = Manifold::new();
    polyhedron_polyhedron(
        &t,
        &pa,
        &o,
        &pb,
        ManifoldMode::MultiPoint,
        &mut cache,
        &mut m,
    );
    assert_ne!(cache, PairCache::COLD, "the call leaves warm-start data");
    assert!(!m.is_empty(), "the pair touches");
    let bytes = cache.to_bytes();
    assert_eq!(PairCache::from_bytes(&bytes), cache);
    // Garbage bytes load as a usable cache that gives the cold answer.
    let mut m2 = Manifold::new();
    let mut junk = PairCache::from_bytes(&[0xAB; 40]);
    polyhedron_polyhedron(
        &t,
        &pa,
        &o,
        &pb,
        ManifoldMode::MultiPoint,
        &mut junk,
        &mut m2,
    );
    assert_eq!(m.len(), m2.len());
    for (x, y) in m.iter().zip(m2.iter()) {
        assert!(
            (x.overlap - y.overlap).abs() < 1e-15 && (x.position - y.position).length() < 1e-12
        );
    }
}

#[test]
fn body_frame_places_user_shapes() {
    let mut rng = Rng::new(21);
    let pts: Vec<DVec3> = (0..9)
        .map(|_| {
            rng.unit_vector() * rng.range(0.5, 1.0) * DVec3::new(0.003, 0.002, 0.001)
                + DVec3::new(0.01, -0.02, 0.005)
        })
        .collect();
    let (p, frame) = ConvexPolyhedron::from_vertices(&pts, 2e-4).unwrap();
    let user_pose = shapes::random_pose(&mut rng, 0.1);
    let body = frame.body_pose(&user_pose);
    // Each body vertex lands where the user's point lands under the user pose.
    for v in p.vertices() {
        let world = body.transform_point(*v);
        assert!(
            pts.iter()
                .any(|u| (user_pose.transform_point(*u) - world).length() < 1e-12)
        );
    }
    // The body pose position is the swept centroid.
    assert!((body.position - user_pose.transform_point(frame.translation)).length() < 1e-15);
}
