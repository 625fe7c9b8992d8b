//! Deterministic generators of shapes and poses for the integration tests.
#![allow(dead_code)]

use glam::DVec3;
use shearcell_kernel::contact::Pose;
use shearcell_kernel::math::Rng;
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;

/// A random hull of `n` points in an ellipsoid of semi-axes `axes`, rounded by `r`.
pub fn random_hull(rng: &mut Rng, n: usize, axes: DVec3, r: f64) -> ConvexPolyhedron {
    loop {
        let pts: Vec<DVec3> = (0..n)
            .map(|_| rng.unit_vector() * rng.range(0.3, 1.0) * axes)
            .collect();
        if let Ok((p, _)) = ConvexPolyhedron::from_vertices(&pts, r) {
            return p;
        }
    }
}

/// The shapes the contact tests run over: the paper's particles, a cube, irregular hulls.
pub fn test_shapes() -> Vec<(&'static str, ConvexPolyhedron)> {
    let mut rng = Rng::new(42);
    vec![
        ("paper tetrahedron", ConvexPolyhedron::paper_tetrahedron()),
        ("paper octahedron", ConvexPolyhedron::paper_octahedron()),
        ("cube", ConvexPolyhedron::cube(0.002, 0.0004).unwrap()),
        (
            "hull 8",
            random_hull(&mut rng, 8, DVec3::new(0.004, 0.003, 0.002), 0.0003),
        ),
        (
            "hull 14",
            random_hull(&mut rng, 14, DVec3::new(0.003, 0.003, 0.003), 0.0006),
        ),
        (
            "flat hull",
            random_hull(&mut rng, 10, DVec3::new(0.005, 0.004, 0.0008), 0.0002),
        ),
    ]
}

/// A random rotation and a position within `spread` of the origin.
pub fn random_pose(rng: &mut Rng, spread: f64) -> Pose {
    Pose {
        position: DVec3::new(
            rng.range(-spread, spread),
            rng.range(-spread, spread),
            rng.range(-spread, spread),
        ),
        rotation: rng.rotation(),
    }
}

/// A pose of B near A: centre distance a uniform fraction `lo..hi` of the bounding radii sum.
pub fn pose_near(
    rng: &mut Rng,
    pa: &Pose,
    a: &ConvexPolyhedron,
    b: &ConvexPolyhedron,
    lo: f64,
    hi: f64,
) -> Pose {
    let dist = (a.bounding_radius() + b.bounding_radius()) * rng.range(lo, hi);
    Pose {
        position: pa.position + rng.unit_vector() * dist,
        rotation: rng.rotation(),
    }
}
