//! Sphere–sphere and sphere–plane contact geometry (the fast path of the kernel inlines the
//! same formulas).

use super::{ContactPoint, Plane};
use glam::DVec3;

/// Contact of sphere A (`center_a`, `radius_a`) with sphere B. `None` when apart or when the
/// centres coincide (no defined normal).
#[inline]
pub fn sphere_sphere(
    center_a: DVec3,
    radius_a: f64,
    center_b: DVec3,
    radius_b: f64,
) -> Option<ContactPoint> {
    let d = center_a - center_b;
    let dist2 = d.length_squared();
    let reach = radius_a + radius_b;
    if dist2 >= reach * reach || dist2 == 0.0 {
        return None;
    }
    let dist = libm::sqrt(dist2);
    let normal = d / dist;
    let overlap = reach - dist;
    // Midway between the two surface points.
    let position = center_b + normal * (radius_b - 0.5 * overlap);
    Some(ContactPoint {
        position,
        normal,
        overlap,
        feature: 0,
    })
}

/// Contact of a sphere with a plane (the plane is body B).
#[inline]
pub fn sphere_plane(center: DVec3, radius: f64, plane: &Plane) -> Option<ContactPoint> {
    let s = plane.signed_distance(center);
    if s >= radius {
        return None;
    }
    let overlap = radius - s;
    let position = center - plane.normal * (s + 0.5 * overlap);
    Some(ContactPoint {
        position,
        normal: plane.normal,
        overlap,
        feature: 0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_pair_geometry() {
        let c = sphere_sphere(DVec3::new(0.9, 0.0, 0.0), 0.5, DVec3::ZERO, 0.5).unwrap();
        assert!((c.overlap - 0.1).abs() < 1e-15);
        assert_eq!(c.normal, DVec3::X);
        assert!((c.position.x - 0.45).abs() < 1e-15);
        assert!(sphere_sphere(DVec3::new(1.1, 0.0, 0.0), 0.5, DVec3::ZERO, 0.5).is_none());
        let p = Plane {
            normal: DVec3::Z,
            offset: 0.0,
        };
        let w = sphere_plane(DVec3::new(0.0, 0.0, 0.4), 0.5, &p).unwrap();
        assert!((w.overlap - 0.1).abs() < 1e-15);
        assert!((w.position.z + 0.05).abs() < 1e-15);
    }
}
