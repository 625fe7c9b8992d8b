//! Time integration: velocity Verlet (kick–drift–kick) for translation and rotation.
//!
//! A step is: half kick with the forces of the previous step, drift, new forces, half kick.
//! Velocity-dependent forces (dashpots) see the velocity predicted for the end of the step,
//! `v(t) + a(t) dt`, rather than the mid-step velocity (as LAMMPS `nve/sphere` does): the
//! dashpot then lags by O(dt²) instead of O(dt), which is what makes the restitution of a
//! binary collision accurate to well under 1 % at `dt = t_c/50`. Spring histories advance
//! with the mid-step velocity.

use crate::particle::{Body, BodyProps, SPHERE, Wrench};
use glam::{DQuat, DVec3};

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
    let mut finite = true;
    for ((b, p), w) in bodies.iter_mut().zip(props).zip(wrenches) {
        b.velocity = b.half_velocity + (w.force * p.inv_mass + gravity) * half;
        b.angular_velocity = b.half_angular_velocity + w.torque * (p.inv_inertia.x * half);
        b.half_velocity = b.velocity;
        b.half_angular_velocity = b.angular_velocity;
        finite &= (b.velocity + b.angular_velocity).is_finite();
    }
    finite
}

/// Principal-frame inertia helpers for the rotation of a non-spherical body.
#[inline]
fn world_momentum(q: DQuat, inertia: DVec3, w: DVec3) -> DVec3 {
    q * (inertia * (q.conjugate() * w))
}

#[inline]
fn world_angular_velocity(q: DQuat, inv_inertia: DVec3, l: DVec3) -> DVec3 {
    q * (inv_inertia * (q.conjugate() * l))
}

/// Rotate `q` (and the body-frame angular momentum `pi`) about body axis `axis` (0, 1, 2)
/// for a time `h` of free rotation: the building block of the symplectic splitting of
/// Dullweber, Leimkuhler & McLachlan (1997).
#[inline]
fn rotate_about_body_axis(q: &mut DQuat, pi: &mut DVec3, inv_inertia: DVec3, axis: usize, h: f64) {
    let angle = pi[axis] * inv_inertia[axis] * h;
    let e = match axis {
        0 => DVec3::X,
        1 => DVec3::Y,
        _ => DVec3::Z,
    };
    let r = DQuat::from_axis_angle(e, angle);
    *q *= r;
    *pi = r.conjugate() * *pi;
}

/// Free rotation of a rigid body with constant world angular momentum `l` over `dt`.
/// Isotropic bodies rotate about a fixed axis exactly; others follow the second-order,
/// time-reversible splitting x(dt/2) y(dt/2) z(dt) y(dt/2) x(dt/2).
#[inline]
fn free_rotation(q: DQuat, l: DVec3, props: &BodyProps, dt: f64) -> DQuat {
    let inv = props.inv_inertia;
    let rotated = if inv.x == inv.y && inv.y == inv.z {
        let w = l * inv.x;
        let angle = w.length() * dt;
        if angle > 0.0 {
            DQuat::from_axis_angle(w / w.length(), angle) * q
        } else {
            q
        }
    } else {
        let mut q = q;
        let mut pi = q.conjugate() * l;
        rotate_about_body_axis(&mut q, &mut pi, inv, 0, 0.5 * dt);
        rotate_about_body_axis(&mut q, &mut pi, inv, 1, 0.5 * dt);
        rotate_about_body_axis(&mut q, &mut pi, inv, 2, dt);
        rotate_about_body_axis(&mut q, &mut pi, inv, 1, 0.5 * dt);
        rotate_about_body_axis(&mut q, &mut pi, inv, 0, 0.5 * dt);
        q
    };
    rotated.normalize()
}

/// First half kick and drift of a scene with polyhedra (orientations advance; a general
/// inertia tensor is handled in its principal frame). Returns the largest squared
/// displacement from `reference`.
#[inline]
pub(crate) fn kick_drift_mixed(
    bodies: &mut [Body],
    props: &[BodyProps],
    orientations: &mut [DQuat],
    wrenches: &[Wrench],
    reference: &[DVec3],
    dt: f64,
    gravity: DVec3,
) -> f64 {
    let half = 0.5 * dt;
    let mut max_disp2 = 0.0f64;
    for ((((b, p), q), w), r) in bodies
        .iter_mut()
        .zip(props)
        .zip(orientations.iter_mut())
        .zip(wrenches)
        .zip(reference)
    {
        let dv = (w.force * p.inv_mass + gravity) * half;
        b.half_velocity = b.velocity + dv;
        b.velocity = b.half_velocity + dv;
        b.position += b.half_velocity * dt;
        if p.shape == SPHERE {
            let dw = w.torque * (p.inv_inertia.x * half);
            b.half_angular_velocity = b.angular_velocity + dw;
            b.angular_velocity = b.half_angular_velocity + dw;
        } else {
            let l_half = world_momentum(*q, p.inertia, b.angular_velocity) + w.torque * half;
            *q = free_rotation(*q, l_half, p, dt);
            b.half_angular_velocity = world_angular_velocity(*q, p.inv_inertia, l_half);
            b.angular_velocity =
                world_angular_velocity(*q, p.inv_inertia, l_half + w.torque * half);
        }
        let d2 = (b.position - *r).length_squared();
        max_disp2 = max_disp2.max(d2);
    }
    max_disp2
}

/// Second half kick of a scene with polyhedra. Returns `false` if any velocity became
/// non-finite.
#[inline]
pub(crate) fn kick_mixed(
    bodies: &mut [Body],
    props: &[BodyProps],
    orientations: &[DQuat],
    wrenches: &[Wrench],
    dt: f64,
    gravity: DVec3,
) -> bool {
    let half = 0.5 * dt;
    let mut finite = true;
    for (((b, p), q), w) in bodies.iter_mut().zip(props).zip(orientations).zip(wrenches) {
        b.velocity = b.half_velocity + (w.force * p.inv_mass + gravity) * half;
        if p.shape == SPHERE {
            b.angular_velocity = b.half_angular_velocity + w.torque * (p.inv_inertia.x * half);
        } else {
            let l = world_momentum(*q, p.inertia, b.half_angular_velocity) + w.torque * half;
            b.angular_velocity = world_angular_velocity(*q, p.inv_inertia, l);
        }
        b.half_velocity = b.velocity;
        b.half_angular_velocity = b.angular_velocity;
        finite &= (b.velocity + b.angular_velocity).is_finite() && q.is_finite();
    }
    finite
}
