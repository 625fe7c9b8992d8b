//! Time integration: velocity Verlet (kick–drift–kick) for translation and rotation.
//!
//! A step is: half kick with the forces of the previous step, drift, new forces, half kick.
//! Velocity-dependent forces (dashpots) see the velocity predicted for the end of the step,
//! `v(t) + a(t) dt`, rather than the mid-step velocity (as LAMMPS `nve/sphere` does): the
//! dashpot then lags by O(dt²) instead of O(dt), which is what makes the restitution of a
//! binary collision accurate to well under 1 % at `dt = t_c/50`. Spring histories advance
//! with the mid-step velocity.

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
        let dv = (w.force * p.inv_mass + gravity) * half;
        let dw = w.torque * (p.inv_inertia.x * half);
        b.half_velocity = b.velocity + dv;
        b.half_angular_velocity = b.angular_velocity + dw;
        b.velocity = b.half_velocity + dv;
        b.angular_velocity = b.half_angular_velocity + dw;
        b.position += b.half_velocity * dt;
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
        b.velocity = b.half_velocity + (w.force * p.inv_mass + gravity) * half;
        b.angular_velocity = b.half_angular_velocity + w.torque * (p.inv_inertia.x * half);
        b.half_velocity = b.velocity;
        b.half_angular_velocity = b.angular_velocity;
        sum += b.velocity.element_sum() + b.angular_velocity.element_sum();
    }
    sum.is_finite()
}
