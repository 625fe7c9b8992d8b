//! Rounded polyhedra: hull construction, the paper's particles, exact mass properties against
//! an independent stratified Monte-Carlo integration of the membership test
//! "distance to core ≤ r", and parry3d's core mass properties.

#[path = "common/oracle.rs"]
mod oracle;
#[path = "common/shapes.rs"]
mod shapes;

use glam::{DMat3, DVec3};
use oracle::WorldCore;
use shearcell_kernel::Error;
use shearcell_kernel::contact::Pose;
use shearcell_kernel::math::Rng;
use shearcell_kernel::shape::polyhedron::*;
use std::f64::consts::PI;

fn check_topology(p: &ConvexPolyhedron) {
    let v = p.vertices();
    let c = v.iter().copied().sum::<DVec3>() / v.len() as f64;
    assert_eq!(v.len() + p.face_count(), p.edges().len() + 2, "Euler");
    let size = p.core_radius();
    for f in 0..p.face_count() {
        let fv = p.face_vertices(f);
        let n = p.face_normal(f);
        assert!((n.length() - 1.0).abs() < 1e-12);
        // Outward and counter-clockwise seen from outside.
        let fc = fv.iter().map(|&i| v[i as usize]).sum::<DVec3>() / fv.len() as f64;
        assert!(n.dot(fc - c) > 0.0);
        for k in 0..fv.len() {
            let (a, b, d) = (
                v[fv[k] as usize],
                v[fv[(k + 1) % fv.len()] as usize],
                v[fv[(k + 2) % fv.len()] as usize],
            );
            assert!((b - a).cross(d - b).dot(n) > 0.0, "convex CCW loop");
            assert!((n.dot(a) - p.face_offset(f)).abs() < 1e-12 * size, "planar");
            let e = p.face_edges(f)[k] as usize;
            let ed = p.edges()[e];
            let (x, y) = (fv[k], fv[(k + 1) % fv.len()]);
            if ed.faces[0] as usize == f {
                assert_eq!(ed.vertices, [x, y]);
            } else {
                assert_eq!(ed.faces[1] as usize, f);
                assert_eq!(ed.vertices, [y, x]);
            }
        }
        for w in v {
            assert!(n.dot(*w) <= p.face_offset(f) + 1e-12 * size, "convex");
        }
    }
}

#[test]
fn cube_with_extra_points_merges_coplanar_faces() {
    let mut pts = Vec::new();
    for i in 0..8 {
        pts.push(
            DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64) * 2.0
                + DVec3::splat(5.0),
        );
    }
    pts.push(pts[3]); // duplicate
    pts.push(DVec3::splat(6.0)); // interior
    pts.push(DVec3::new(6.0, 6.0, 7.0)); // face centre
    pts.push(DVec3::new(6.0, 5.0, 5.0)); // edge midpoint
    let q = glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
    let pts: Vec<DVec3> = pts.iter().map(|p| q * *p).collect();
    let (c, frame) = ConvexPolyhedron::from_vertices(&pts, 0.1).unwrap();
    assert_eq!(
        (c.vertices().len(), c.face_count(), c.edges().len()),
        (8, 6, 12)
    );
    for f in 0..6 {
        assert_eq!(c.face_vertices(f).len(), 4);
    }
    check_topology(&c);
    assert!((frame.translation - q * DVec3::splat(6.0)).length() < 1e-12);
    // Every body vertex maps back onto an input point.
    for v in c.vertices() {
        let u = frame.to_user(*v);
        assert!(pts.iter().any(|p| (*p - u).length() < 1e-12), "{u}");
        assert!((frame.to_body(u) - *v).length() < 1e-12);
    }
    assert!((c.bounding_radius() - (3f64.sqrt() + 0.1)).abs() < 1e-12);
}

#[test]
fn bad_input_is_rejected_with_clear_errors() {
    let tet = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
    assert!(ConvexPolyhedron::from_vertices(&tet, 0.0).is_ok());
    assert_eq!(
        ConvexPolyhedron::from_vertices(&tet, -0.1).unwrap_err(),
        Error::OutOfRange("polyhedron rounding radius")
    );
    assert!(matches!(
        ConvexPolyhedron::from_vertices(&tet, f64::NAN),
        Err(Error::NotFinite(_))
    ));
    let mut bad = tet;
    bad[2].y = f64::INFINITY;
    assert!(matches!(
        ConvexPolyhedron::from_vertices(&bad, 0.1),
        Err(Error::NotFinite(_))
    ));
    bad[2].y = f64::NAN;
    assert!(matches!(
        ConvexPolyhedron::from_vertices(&bad, 0.1),
        Err(Error::NotFinite(_))
    ));
    assert!(matches!(
        ConvexPolyhedron::from_vertices(&tet[..3], 0.1),
        Err(Error::DegenerateShape(_))
    ));
    let dup = [DVec3::ONE; 6];
    assert!(matches!(
        ConvexPolyhedron::from_vertices(&dup, 0.1),
        Err(Error::DegenerateShape(_))
    ));
    let three = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Y, DVec3::X * 1e-12];
    assert!(matches!(
        ConvexPolyhedron::from_vertices(&three, 0.1),
        Err(Error::DegenerateShape(_))
    ));
    let line: Vec<DVec3> = (0..6)
        .map(|i| DVec3::new(1.0, 2.0, 3.0) * i as f64)
        .collect();
    assert_eq!(
        ConvexPolyhedron::from_vertices(&line, 0.1).unwrap_err(),
        Error::DegenerateShape("polyhedron points are collinear")
    );
    let plane: Vec<DVec3> = (0..6)
        .map(|i| DVec3::new((i as f64).cos(), (i as f64).sin(), 0.0))
        .collect();
    assert_eq!(
        ConvexPolyhedron::from_vertices(&plane, 0.1).unwrap_err(),
        Error::DegenerateShape("polyhedron points are coplanar")
    );
    // Relative tolerances: the same shapes at a micrometre scale behave alike.
    let small: Vec<DVec3> = plane.iter().map(|p| *p * 1e-6 + DVec3::Z * 1e-22).collect();
    assert!(matches!(
        ConvexPolyhedron::from_vertices(&small, 0.0),
        Err(Error::DegenerateShape(_))
    ));
    let tiny: Vec<DVec3> = tet.iter().map(|p| *p * 1e-9).collect();
    assert!(ConvexPolyhedron::from_vertices(&tiny, 1e-3).is_ok());
    // Capacity: 40 points on a sphere make a hull of 40 vertices; 65 points are too many.
    let mut rng = Rng::new(3);
    let sphere: Vec<DVec3> = (0..40).map(|_| rng.unit_vector()).collect();
    assert!(matches!(
        ConvexPolyhedron::from_vertices(&sphere, 0.1),
        Err(Error::CapacityExceeded(_))
    ));
    let many: Vec<DVec3> = (0..65).map(|_| rng.unit_vector()).collect();
    assert!(matches!(
        ConvexPolyhedron::from_vertices(&many, 0.1),
        Err(Error::CapacityExceeded(_))
    ));
    // 32 hull vertices plus interior points fit.
    let mut fit: Vec<DVec3> = (0..32).map(|_| rng.unit_vector()).collect();
    fit.extend((0..20).map(|_| rng.unit_vector() * 0.5));
    let (p, _) = ConvexPolyhedron::from_vertices(&fit, 0.1).unwrap();
    assert_eq!(p.vertices().len(), 32);
    check_topology(&p);
}

#[test]
fn random_hulls_are_valid_and_framed() {
    let mut rng = Rng::new(11);
    for _ in 0..200 {
        let n = 4 + rng.below(28);
        let axes = DVec3::new(
            rng.range(0.2, 2.0),
            rng.range(0.2, 2.0),
            rng.range(0.2, 2.0),
        );
        let off = DVec3::new(
            rng.range(-5.0, 5.0),
            rng.range(-5.0, 5.0),
            rng.range(-5.0, 5.0),
        );
        let pts: Vec<DVec3> = (0..n)
            .map(|_| rng.unit_vector() * rng.range(0.2, 1.0) * axes + off)
            .collect();
        let r = rng.range(0.0, 0.3);
        let Ok((p, frame)) = ConvexPolyhedron::from_vertices(&pts, r) else {
            continue;
        };
        check_topology(&p);
        assert!(
            p.centroid().length() < 1e-12 * p.core_radius(),
            "centroid at the body origin"
        );
        let i = p.inertia_tensor_unit_density();
        let tr = i.x_axis.x + i.y_axis.y + i.z_axis.z;
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            assert!(
                i.col(a)[b].abs() < 1e-11 * tr,
                "principal axes: off-diagonal {}",
                i.col(a)[b]
            );
        }
        let pi = p.principal_inertia(1.0);
        assert!((pi - DVec3::new(i.x_axis.x, i.y_axis.y, i.z_axis.z)).length() < 1e-12 * tr);
        // Steiner's formula.
        let steiner = p.core_volume()
            + p.core_area() * r
            + p.core_mean_curvature() * r * r
            + 4.0 / 3.0 * PI * r * r * r;
        assert!((p.volume() - steiner).abs() < 1e-12 * p.volume());
        // The body frame maps body vertices onto input points, and is a proper rotation.
        assert!((frame.rotation.length() - 1.0).abs() < 1e-12);
        for v in p.vertices() {
            let u = frame.to_user(*v);
            assert!(
                pts.iter()
                    .any(|x| (*x - u).length() < 1e-9 * axes.max_element())
            );
        }
    }
}

#[test]
fn the_papers_particles() {
    let t = ConvexPolyhedron::paper_tetrahedron();
    let o = ConvexPolyhedron::paper_octahedron();
    // Core circumradius 0.35 cm, core edge 0.5715 cm, rounding 0.05 cm.
    assert!((t.core_radius() - 0.0035).abs() < 1e-15);
    let v = t.vertices();
    assert!(((v[0] - v[1]).length() - 0.005715).abs() < 1e-6);
    assert_eq!(t.rounding(), 0.0005);
    // The sharp envelope: circumradius 0.5 cm (core + 3 r), edge 0.8165 cm.
    let sharp_edge = (0.0035 + 3.0 * 0.0005) * (8.0f64 / 3.0).sqrt();
    assert!((sharp_edge - 0.008165).abs() < 1e-6);
    // Volume 0.0590 cm³, equivalent diameter 4.83 mm, mass 1.53e-4 kg at 2600 kg/m³.
    assert!(
        (t.volume() * 1e6 - 0.0590).abs() < 5e-5,
        "{} cm³",
        t.volume() * 1e6
    );
    assert!((t.equivalent_sphere_diameter() * 1e3 - 4.83).abs() < 5e-3);
    assert!((t.mass(2600.0) - 1.53e-4).abs() < 5e-7);
    // The octahedron: same volume and rounding, core edge 0.3817 cm, envelope edge 0.504 cm.
    assert!((o.volume() - t.volume()).abs() < 1e-12 * t.volume());
    let ov = o.vertices();
    let edge = o
        .edges()
        .iter()
        .map(|e| (ov[e.vertices[0] as usize] - ov[e.vertices[1] as usize]).length())
        .fold(0.0, f64::max);
    assert!((edge * 100.0 - 0.3817).abs() < 5e-5, "{edge}");
    assert!(((edge + 0.0005 * 6f64.sqrt()) * 100.0 - 0.504).abs() < 5e-4);
    assert_eq!(o.rounding(), 0.0005);
    // Regular bodies have isotropic inertia, above that of the equal-volume sphere.
    for p in [&t, &o] {
        let i = p.principal_inertia(2600.0);
        assert!((i.x - i.y).abs() < 1e-12 * i.x && (i.x - i.z).abs() < 1e-12 * i.x);
        let r = p.equivalent_sphere_diameter() / 2.0;
        let sphere = 0.4 * p.mass(2600.0) * r * r;
        assert!(
            i.x > sphere && i.x < 1.4 * sphere,
            "{} vs sphere {}",
            i.x,
            sphere
        );
    }
}

/// Stratified (jittered) Monte-Carlo moments of the swept body: `reps` independent replicates
/// of one jittered point per cell of an `n³` grid over the bounding box. Returns the mean and
/// the standard error of (volume, first moment, second moment about the origin).
fn monte_carlo(p: &ConvexPolyhedron, n: usize, reps: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let core = WorldCore::new(p, &Pose::at(DVec3::ZERO));
    let r = p.rounding();
    let (lo, hi) = core.verts.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(a, b), v| (a.min(*v), b.max(*v)),
    );
    let (lo, hi) = (lo - DVec3::splat(r), hi + DVec3::splat(r));
    let h = (hi - lo) / n as f64;
    let cell = h.x * h.y * h.z;
    let mut rng = Rng::new(seed);
    let mut samples: Vec<[f64; 10]> = Vec::new();
    for _ in 0..reps {
        let mut m = [0.0; 10];
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let x = lo
                        + DVec3::new(
                            (i as f64 + rng.uniform()) * h.x,
                            (j as f64 + rng.uniform()) * h.y,
                            (k as f64 + rng.uniform()) * h.z,
                        );
                    if oracle::point_distance(x, &core) <= r {
                        let v = [
                            1.0,
                            x.x,
                            x.y,
                            x.z,
                            x.x * x.x,
                            x.y * x.y,
                            x.z * x.z,
                            x.x * x.y,
                            x.x * x.z,
                            x.y * x.z,
                        ];
                        for q in 0..10 {
                            m[q] += v[q] * cell;
                        }
                    }
                }
            }
        }
        samples.push(m);
    }
    let mean: Vec<f64> = (0..10)
        .map(|q| samples.iter().map(|s| s[q]).sum::<f64>() / reps as f64)
        .collect();
    let se: Vec<f64> = (0..10)
        .map(|q| {
            (samples
                .iter()
                .map(|s| (s[q] - mean[q]).powi(2))
                .sum::<f64>()
                / ((reps - 1) * reps) as f64)
                .sqrt()
        })
        .collect();
    (mean, se)
}

fn exact_moments(p: &ConvexPolyhedron) -> Vec<f64> {
    // Volume, centroid × volume, and ∫x xᵀ about the centroid (the body origin).
    let v = p.volume();
    let c = p.centroid();
    let i = p.inertia_tensor_unit_density();
    let tr = (i.x_axis.x + i.y_axis.y + i.z_axis.z) / 2.0;
    let j = DMat3::from_diagonal(DVec3::splat(tr)) - i; // ∫ x xᵀ
    vec![
        v,
        c.x * v,
        c.y * v,
        c.z * v,
        j.x_axis.x,
        j.y_axis.y,
        j.z_axis.z,
        j.y_axis.x,
        j.z_axis.x,
        j.z_axis.y,
    ]
}

#[test]
fn mass_properties_match_monte_carlo_integration() {
    let mut rng = Rng::new(5);
    let shapes = vec![
        (
            "tetrahedron",
            ConvexPolyhedron::tetrahedron(1.0, 0.35).unwrap(),
        ),
        (
            "octahedron",
            ConvexPolyhedron::octahedron(1.0, 0.3).unwrap(),
        ),
        ("cube", ConvexPolyhedron::cube(0.7, 0.3).unwrap()),
        (
            "irregular",
            shapes::random_hull(&mut rng, 9, DVec3::new(1.2, 0.8, 0.5), 0.3),
        ),
    ];
    for (name, p) in &shapes {
        let exact = exact_moments(p);
        let (mc, se) = monte_carlo(p, 48, 8, 99);
        for q in 0..10 {
            let err = (exact[q] - mc[q]).abs();
            // Within 5 standard errors, and the estimate is sharp enough to see every piece:
            // the corner caps alone hold 4/3 π r³ of the volume.
            assert!(
                err <= 5.0 * se[q] + 1e-12,
                "{name} moment {q}: exact {} MC {} ± {}",
                exact[q],
                mc[q],
                se[q]
            );
        }
        let caps = 4.0 / 3.0 * PI * p.rounding().powi(3);
        assert!(
            5.0 * se[0] < 0.1 * caps,
            "{name}: MC too coarse ({} vs caps {caps})",
            se[0]
        );
        assert!(
            5.0 * se[4] < 0.02 * exact[4],
            "{name}: MC too coarse for inertia"
        );
    }
}

#[test]
fn core_mass_properties_match_parry() {
    let mut rng = Rng::new(8);
    for _ in 0..20 {
        let p = shapes::random_hull(&mut rng, 12, DVec3::new(1.0, 0.7, 0.4), 0.0);
        let pts: Vec<_> = p
            .vertices()
            .iter()
            .map(|v| parry3d_f64::math::Vector::new(v.x, v.y, v.z))
            .collect();
        let hull = parry3d_f64::shape::ConvexPolyhedron::from_convex_hull(&pts).unwrap();
        use parry3d_f64::shape::Shape;
        let mp = hull.mass_properties(1.0);
        assert!((mp.mass() - p.volume()).abs() < 1e-12 * p.volume());
        let com = mp.local_com;
        assert!(DVec3::new(com.x, com.y, com.z).length() < 1e-12);
        let mut a = mp.principal_inertia().to_array();
        let mut b = p.principal_inertia(1.0).to_array();
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-10 * b[2], "{a:?} {b:?}");
        }
    }
}

#[test]
fn support_and_accessors() {
    let c = ConvexPolyhedron::cube(1.0, 0.2).unwrap();
    let s = c.support(DVec3::new(1.0, 2.0, 3.0));
    let d = DVec3::new(1.0, 2.0, 3.0).normalize();
    assert!((s - (DVec3::ONE + d * 0.2)).length() < 1e-12);
    assert_eq!(
        c.support_index(DVec3::new(-1.0, -1.0, 1.0)),
        c.vertices()
            .iter()
            .position(|v| *v == DVec3::new(-1.0, -1.0, 1.0))
            .unwrap()
    );
    for v in 0..8 {
        assert_eq!(c.vertex_faces(v).len(), 3);
        assert_eq!(c.vertex_edges(v).len(), 3);
        for &f in c.vertex_faces(v) {
            assert!(c.face_vertices(f as usize).contains(&(v as u8)));
        }
    }
    // Mass properties of a rounded cube by hand: Steiner volume and the mass/density scaling.
    let r: f64 = 0.2;
    let vol = 8.0 + 24.0 * r + 6.0 * PI * r * r + 4.0 / 3.0 * PI * r.powi(3);
    assert!((c.volume() - vol).abs() < 1e-12);
    assert!((c.mass(2.0) - 2.0 * vol).abs() < 1e-12);
    assert!((c.principal_inertia(3.0) - c.principal_inertia(1.0) * 3.0).length() < 1e-12);
    // The sharp cube's inertia: m (a² + a²) / 12 with a = 2.
    let sharp = ConvexPolyhedron::cube(1.0, 0.0).unwrap();
    assert!((sharp.principal_inertia(1.0) - DVec3::splat(8.0 * 8.0 / 12.0)).length() < 1e-12);
}
