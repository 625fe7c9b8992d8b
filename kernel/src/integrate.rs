//! Time integration: velocity Verlet (kick–drift–kick) for translation and rotation.
//!
//! A step is: half kick with the forces of the previous step, drift, new forces, half kick.
//! Velocity-dependent forces (dashpots) see the half-step velocity, as in LAMMPS `nve/sphere`.

use crate::particle::{Body, BodyProps, Wrench};
use glam::DVec3;

/// First half kick and drift of spheres. Returns the largest squared displacement from
/// `reference` (the positions at the last neighbour build).
#[inline]
pub(crate) fn kick_drift_spheres(
    bodies: &mut [Body],
    props: &[BodyProps],
    wrenches: &[Wrench],
    reference: &[DVec3],
    dt: f64,
    gravity: DVec3,
) -> f64 {
    let half = 0.5 * dt;
    let mut max_disp2 = 0.0f64;
    for (((b, p), w), r) in bodies.iter_mut().zip(props).zip(wrenches).zip(reference) {
        b.velocity += (w.force * p.inv_mass + gravity) * half;
        b.angular_velocity += w.torque * (p.inv_inertia.x * half);
        b.position += b.velocity * dt;
        let d2 = (b.position - *r).length_squared();
        max_disp2 = max_disp2.max(d2);
    }
    max_disp2
}

/// Second half kick of spheres. Returns `false` if any velocity became non-finite.
#[inline]
pub(crate) fn kick_spheres(
    bodies: &mut [Body],
    props: &[BodyProps],
    wrenches: &[Wrench],
    dt: f64,
    gravity: DVec3,
) -> bool {
    let half = 0.5 * dt;
    let mut sum = 0.0;
    for ((b, p), w) in bodies.iter_mut().zip(props).zip(wrenches) {
        b.velocity += (w.force * p.inv_mass + gravity) * half;
        b.angular_velocity += w.torque * (p.inv_inertia.x * half);
        sum += b.velocity.element_sum() + b.angular_velocity.element_sum();
    }
    sum.is_finite()
}
