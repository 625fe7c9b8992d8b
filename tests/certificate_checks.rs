//! The exactness of the force loop's skip of pairs certified apart, for the `gap_certificate`
//! fuzz target and its replay: decode two bodies (two polyhedra, or a sphere and a polyhedron)
//! near each other, let the warm contact routine find them apart as the force loop does,
//! take the gap certificate, then move both bodies through a sequence of random translations
//! and rotations (slow and fast). While the motion bound the cell accumulates (translation
//! plus core radius × rotation angle, per body) stays below the certificate, the cold exact
//! gap must stay above what is still proven; the certificate itself must never exceed the
//! cold gap.

use crate::contact_checks::{direction, rotation, shape, unit_range};
use arbitrary::{Result, Unstructured};
use glam::{DQuat, DVec3};
use shearcell_kernel::contact::polyhedron::{
    PairCache, SphereCache, core_distance, polyhedron_gap_bound, polyhedron_polyhedron,
    sphere_gap_bound, sphere_polyhedron_cached,
};
use shearcell_kernel::contact::{Manifold, ManifoldMode, Pose};
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;

/// Runs the check on arbitrary bytes; `true` when a certificate was checked against the cold
/// gap (and, when positive, through the motions).
pub fn check_gap_certificate(data: &[u8]) -> bool {
    try_gap_certificate(&mut Unstructured::new(data)).unwrap_or(false)
}

/// A moving body: its pose and the motion bound since the certificate.
struct Moving {
    pose: Pose,
    radius: f64,
}

impl Moving {
    /// A random motion of up to `reach` (translation) and `angle` (rad); returns its bound.
    fn step(&mut self, u: &mut Unstructured, reach: f64, angle: f64) -> Result<f64> {
        let dx = direction(u)? * (reach * unit_range(u, 0.0, 1.0)?);
        let theta = angle * unit_range(u, 0.0, 1.0)?;
        self.pose.position += dx;
        self.pose.rotation =
            (DQuat::from_axis_angle(direction(u)?, theta) * self.pose.rotation).normalize();
        Ok(dx.length() + theta * self.radius)
    }
}

/// Distance from `c` to the core of `poly` at `pose` (negative inside: the largest face
/// distance), by brute force over faces and edges.
pub fn point_core_distance(c: DVec3, poly: &ConvexPolyhedron, pose: &Pose) -> f64 {
    let p = pose.rotation.conjugate() * (c - pose.position);
    let verts = poly.vertices();
    let mut outside = f64::NEG_INFINITY;
    let mut best = f64::INFINITY;
    for f in 0..poly.face_count() {
        let n = poly.face_normal(f);
        let s = n.dot(p) - poly.face_offset(f);
        outside = outside.max(s);
        let fv = poly.face_vertices(f);
        let inside = (0..fv.len()).all(|k| {
            let a = verts[fv[k] as usize];
            let b = verts[fv[(k + 1) % fv.len()] as usize];
            (b - a).cross(p - a).dot(n) >= 0.0
        });
        if inside {
            best = best.min(s.abs());
        }
    }
    if outside <= 0.0 {
        return outside;
    }
    for e in poly.edges() {
        let (a, b) = (verts[e.vertices[0] as usize], verts[e.vertices[1] as usize]);
        let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
        best = best.min((p - (a + (b - a) * t)).length());
    }
    best
}

/// The cold exact surface gap (m) of a body pair; `None` when the distance query fails.
fn cold_gap(a: &Body<'_>, b: &Body<'_>) -> Option<f64> {
    match (a, b) {
        (Body::Poly(pa, ma), Body::Poly(pb, mb)) => core_distance(pa, &ma.pose, pb, &mb.pose)
            .map(|d| d.distance - pa.rounding() - pb.rounding()),
        (Body::Sphere(r, ms), Body::Poly(p, mp)) => {
            Some(point_core_distance(ms.pose.position, p, &mp.pose) - r - p.rounding())
        }
        _ => None,
    }
}

enum Body<'s> {
    Poly(&'s ConvexPolyhedron, Moving),
    Sphere(f64, Moving),
}

impl Body<'_> {
    fn moving(&mut self) -> &mut Moving {
        match self {
            Body::Poly(_, m) | Body::Sphere(_, m) => m,
        }
    }
}

fn try_gap_certificate(u: &mut Unstructured) -> Result<bool> {
    let scale = 10f64.powi(u.int_in_range(-4i32..=0)?);
    let Some(b) = shape(u, scale)? else {
        return Ok(false);
    };
    let a_shape = if u.arbitrary::<bool>()? {
        shape(u, scale)?
    } else {
        None
    };
    let radius_a = match &a_shape {
        Some(p) => p.core_radius(),
        None => scale * unit_range(u, 0.01, 1.0)?,
    };
    let bounding_a = match &a_shape {
        Some(p) => p.bounding_radius(),
        None => radius_a,
    };
    let pose_a = Pose {
        position: DVec3::ZERO,
        rotation: rotation(u)?,
    };
    let dist = (bounding_a + b.bounding_radius()) * unit_range(u, 0.6, 1.3)?;
    let pose_b = Pose {
        position: direction(u)? * dist,
        rotation: rotation(u)?,
    };
    let mut a = match &a_shape {
        Some(p) => Body::Poly(
            p,
            Moving {
                pose: pose_a,
                radius: radius_a,
            },
        ),
        None => Body::Sphere(
            radius_a,
            Moving {
                pose: pose_a,
                radius: 0.0,
            },
        ),
    };
    let mut bb = Body::Poly(
        &b,
        Moving {
            pose: pose_b,
            radius: b.core_radius(),
        },
    );
    // Warm the caches over a few slow moves, as steps of the cell would.
    let mut cache = PairCache::default();
    let mut sphere_cache = SphereCache::default();
    let mut manifold = Manifold::new();
    let warm_moves = u.int_in_range(0u8..=3)?;
    let slow = 1e-3 * scale;
    let mut certificate = f64::NEG_INFINITY;
    for k in 0..=warm_moves {
        if k > 0 {
            a.moving().step(u, slow, 1e-3)?;
            bb.moving().step(u, slow, 1e-3)?;
        }
        let (Body::Poly(_, mb), pb) = (&bb, &b) else {
            unreachable!()
        };
        certificate = match &a {
            Body::Poly(pa, ma) => {
                polyhedron_polyhedron(
                    pa,
                    &ma.pose,
                    pb,
                    &mb.pose,
                    ManifoldMode::MultiPoint,
                    &mut cache,
                    &mut manifold,
                );
                if !manifold.is_empty() {
                    return Ok(false);
                }
                polyhedron_gap_bound(pa, &ma.pose, pb, &mb.pose, &cache)
            }
            Body::Sphere(r, ms) => {
                if sphere_polyhedron_cached(ms.pose.position, *r, pb, &mb.pose, &mut sphere_cache)
                    .is_some()
                {
                    return Ok(false);
                }
                sphere_gap_bound(ms.pose.position, *r, pb, &mb.pose)
            }
        };
    }
    let size = bounding_a + b.bounding_radius();
    let tol = 1e-9 * size;
    let Some(gap) = cold_gap(&a, &bb) else {
        return Ok(false);
    };
    assert!(
        certificate <= gap + tol,
        "certificate {certificate:e} above the true gap {gap:e}"
    );
    if certificate.is_nan() || certificate <= 0.0 {
        // Nothing proven: the pair would be evaluated every step (the bound was checked).
        return Ok(true);
    }
    // Move until the motion bound uses the certificate up.
    let mut travel = 0.0;
    let fast = u.arbitrary::<bool>()?;
    let (reach, angle) = if fast {
        (0.5 * certificate, 0.5)
    } else {
        (0.05 * certificate, 0.05)
    };
    for _ in 0..16 {
        travel += a.moving().step(u, reach, angle)? + bb.moving().step(u, reach, angle)?;
        if travel.is_nan() || travel >= certificate {
            break;
        }
        let Some(gap) = cold_gap(&a, &bb) else {
            return Ok(false);
        };
        assert!(
            gap >= certificate - travel - tol,
            "skipped pair touched: gap {gap:e} < certificate {certificate:e} - travel {travel:e}"
        );
    }
    Ok(true)
}
