//! Time integration: velocity Verlet (kick–drift–kick) for translation and rotation.
//!
//! A step is: half kick with the forces of the previous step, drift, new forces, half kick.
//! Velocity-dependent forces (dashpots) see the velocity predicted for the end of the step,
//! `v(t) + a(t) dt`, rather than the mid-step velocity (as LAMMPS `nve/sphere` does): the
//! dashpot then lags by O(dt²) instead of O(dt), which is what makes the restitution of a
//! binary collision accurate to well under 1 % at `dt = t_c/50`. Spring histories advance
//! with the mid-step velocity.

use crate::particle::{Body, BodyProps, SPHERE, Wrench};
use crate::vector::VectorUnits;
use glam::{DQuat, DVec3};

/// First half kick and drift of spheres, clearing each accumulator once read (for this
/// step's forces). Returns the largest squared displacement from `reference` (the positions
/// at the last neighbour build). `units` only changes how the loop is compiled, never its
/// bits (see [`kick_drift_spheres_in`]).
#[inline]
pub(crate) fn kick_drift_spheres(
    units: VectorUnits,
    bodies: &mut [Body],
    props: &[BodyProps],
    wrenches: &mut [Wrench],
    reference: &[DVec3],
    dt: f64,
    gravity: DVec3,
) -> f64 {
    #[cfg(all(target_arch = "x86_64", not(miri)))]
    if units == VectorUnits::Avx2 {
        assert!(units.available(), "AVX2 is not available");
        // SAFETY: AVX2 is available (asserted).
        return unsafe {
            avx2::kick_drift_spheres(bodies, props, wrenches, reference, dt, gravity)
        };
    }
    let _ = units;
    kick_drift_spheres_in(bodies, props, wrenches, reference, dt, gravity)
}

/// The loop of [`kick_drift_spheres`], compiled once for each set of vector units. The
/// units change the instructions only (VEX encodings, wider registers), never an
/// operation: Rust contracts no multiply-add, so the bits are the scalar ones.
#[inline(always)]
fn kick_drift_spheres_in(
    bodies: &mut [Body],
    props: &[BodyProps],
    wrenches: &mut [Wrench],
    reference: &[DVec3],
    dt: f64,
    gravity: DVec3,
) -> f64 {
    let half = 0.5 * dt;
    let mut max_disp2 = 0.0f64;
    for (((b, p), w), r) in bodies.iter_mut().zip(props).zip(wrenches).zip(reference) {
        let dv = (w.force * p.inv_mass + gravity) * half;
        let dw = w.torque * (p.inv_inertia.x * half);
        *w = Wrench::default();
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

/// Second half kick of spheres. Returns whether every velocity stayed finite, and the
/// largest distance a sphere's centre will move in the next step if the forces stay as
/// they are ([`motion_bound`]): the next drift uses `v + a dt/2` with the same `a`.
/// `units` as for [`kick_drift_spheres`].
#[inline]
pub(crate) fn kick_spheres(
    units: VectorUnits,
    bodies: &mut [Body],
    props: &[BodyProps],
    wrenches: &[Wrench],
    dt: f64,
    gravity: DVec3,
) -> (bool, f64) {
    #[cfg(all(target_arch = "x86_64", not(miri)))]
    if units == VectorUnits::Avx2 {
        assert!(units.available(), "AVX2 is not available");
        // SAFETY: AVX2 is available (asserted).
        return unsafe { avx2::kick_spheres(bodies, props, wrenches, dt, gravity) };
    }
    let _ = units;
    kick_spheres_in(bodies, props, wrenches, dt, gravity)
}

/// The loop of [`kick_spheres`] (see [`kick_drift_spheres_in`]).
#[inline(always)]
fn kick_spheres_in(
    bodies: &mut [Body],
    props: &[BodyProps],
    wrenches: &[Wrench],
    dt: f64,
    gravity: DVec3,
) -> (bool, f64) {
    let half = 0.5 * dt;
    let mut finite = true;
    let mut next2 = 0.0f64;
    for ((b, p), w) in bodies.iter_mut().zip(props).zip(wrenches) {
        let dv = (w.force * p.inv_mass + gravity) * half;
        b.velocity = b.half_velocity + dv;
        b.angular_velocity = b.half_angular_velocity + w.torque * (p.inv_inertia.x * half);
        b.half_velocity = b.velocity;
        b.half_angular_velocity = b.angular_velocity;
        finite &= (b.velocity + b.angular_velocity).is_finite();
        next2 = max_or_nan(next2, (b.velocity + dv).length_squared());
    }
    (finite, libm::sqrt(next2) * dt)
}

/// The sphere loops compiled for AVX2.
#[cfg(all(target_arch = "x86_64", not(miri)))]
mod avx2 {
    use super::*;

    /// [`kick_drift_spheres_in`] for AVX2.
    ///
    /// # Safety
    /// AVX2 is available.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn kick_drift_spheres(
        bodies: &mut [Body],
        props: &[BodyProps],
        wrenches: &mut [Wrench],
        reference: &[DVec3],
        dt: f64,
        gravity: DVec3,
    ) -> f64 {
        kick_drift_spheres_in(bodies, props, wrenches, reference, dt, gravity)
    }

    /// [`kick_spheres_in`] for AVX2.
    ///
    /// # Safety
    /// AVX2 is available.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn kick_spheres(
        bodies: &mut [Body],
        props: &[BodyProps],
        wrenches: &[Wrench],
        dt: f64,
        gravity: DVec3,
    ) -> (bool, f64) {
        kick_spheres_in(bodies, props, wrenches, dt, gravity)
    }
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

/// The running motion sums a drift adds to (see [`kick_drift_mixed`]).
pub(crate) struct Travel<'a> {
    /// One sum per particle, m.
    pub sums: &'a mut [f64],
    /// Added to every sum this step: the change of the periodic length, m.
    pub stretch: f64,
}

/// First half kick and drift of a scene with polyhedra (orientations advance; a general
/// inertia tensor is handled in its principal frame). Returns the largest squared
/// displacement from `reference`. Each particle's motion sum grows by a bound on how far
/// any point of it moved: the drift `|v_half| dt`, plus for a polyhedron its bounding radius
/// times [`rotation_bound`] of the turn (a rotation by θ moves a point at distance ρ by
/// `2 ρ sin(θ/2) ≤ ρ θ`), plus the stretch.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn kick_drift_mixed(
    bodies: &mut [Body],
    props: &[BodyProps],
    orientations: &mut [DQuat],
    wrenches: &[Wrench],
    reference: &[DVec3],
    travel: Travel<'_>,
    dt: f64,
    gravity: DVec3,
) -> f64 {
    let half = 0.5 * dt;
    let mut max_disp2 = 0.0f64;
    for (((((b, p), q), w), r), moved) in bodies
        .iter_mut()
        .zip(props)
        .zip(orientations.iter_mut())
        .zip(wrenches)
        .zip(reference)
        .zip(travel.sums.iter_mut())
    {
        let dv = (w.force * p.inv_mass + gravity) * half;
        b.half_velocity = b.velocity + dv;
        b.velocity = b.half_velocity + dv;
        b.position += b.half_velocity * dt;
        let mut step = b.half_velocity.length() * dt + travel.stretch;
        if p.shape == SPHERE {
            let dw = w.torque * (p.inv_inertia.x * half);
            b.half_angular_velocity = b.angular_velocity + dw;
            b.angular_velocity = b.half_angular_velocity + dw;
        } else if is_isotropic(p) {
            // An isotropic body (the regular polyhedra): L = I ω in any frame, and the free
            // rotation turns about the fixed axis of ω_half by |ω_half| dt.
            let dw = w.torque * (p.inv_inertia.x * half);
            b.half_angular_velocity = b.angular_velocity + dw;
            b.angular_velocity = b.half_angular_velocity + dw;
            let rate = b.half_angular_velocity.length();
            let turn = rate * dt;
            if turn > 0.0 {
                *q = DQuat::from_axis_angle(b.half_angular_velocity / rate, turn) * *q;
            }
            *q = q.normalize();
            // |ρ θ|: the sum never falls, even for a state a host or a failed step left bad.
            step += libm::fabs(turn * b.radius);
        } else {
            let l_half = world_momentum(*q, p.inertia, b.angular_velocity) + w.torque * half;
            *q = free_rotation(*q, l_half, p, dt);
            step += libm::fabs(rotation_bound(l_half, p, dt) * b.radius);
            b.half_angular_velocity = world_angular_velocity(*q, p.inv_inertia, l_half);
            b.angular_velocity =
                world_angular_velocity(*q, p.inv_inertia, l_half + w.torque * half);
        }
        *moved += step;
        let d2 = (b.position - *r).length_squared();
        max_disp2 = max_disp2.max(d2);
    }
    max_disp2
}

/// Second half kick of a scene with polyhedra. Returns whether every velocity stayed
/// finite, and the largest distance a point of a particle will move in the next step if the
/// forces stay as they are ([`motion_bound`]).
#[inline]
pub(crate) fn kick_mixed(
    bodies: &mut [Body],
    props: &[BodyProps],
    orientations: &[DQuat],
    wrenches: &[Wrench],
    dt: f64,
    gravity: DVec3,
) -> (bool, f64) {
    let half = 0.5 * dt;
    let mut finite = true;
    let mut next = 0.0f64;
    for (((b, p), q), w) in bodies.iter_mut().zip(props).zip(orientations).zip(wrenches) {
        let dv = (w.force * p.inv_mass + gravity) * half;
        b.velocity = b.half_velocity + dv;
        let turn = if p.shape == SPHERE {
            b.angular_velocity = b.half_angular_velocity + w.torque * (p.inv_inertia.x * half);
            0.0
        } else if is_isotropic(p) {
            let dw = w.torque * (p.inv_inertia.x * half);
            b.angular_velocity = b.half_angular_velocity + dw;
            (b.angular_velocity + dw).length() * dt
        } else {
            let l = world_momentum(*q, p.inertia, b.half_angular_velocity) + w.torque * half;
            b.angular_velocity = world_angular_velocity(*q, p.inv_inertia, l);
            rotation_bound(l + w.torque * half, p, dt)
        };
        b.half_velocity = b.velocity;
        b.half_angular_velocity = b.angular_velocity;
        finite &= (b.velocity + b.angular_velocity).is_finite() && q.is_finite();
        next = max_or_nan(next, (b.velocity + dv).length() * dt + turn * b.radius);
    }
    (finite, next)
}

/// Whether a body's principal moments are equal (spheres, the regular polyhedra): its
/// angular momentum is then `I ω` in any frame.
#[inline]
fn is_isotropic(p: &BodyProps) -> bool {
    let inv = p.inv_inertia;
    inv.x == inv.y && inv.y == inv.z
}

/// The larger of `a` and `b`, NaN if either is NaN (a NaN bound must refuse the step).
#[inline]
fn max_or_nan(a: f64, b: f64) -> f64 {
    if b > a || b.is_nan() { b } else { a }
}

/// An upper bound on the angle (rad) a polyhedron turns in a free rotation of `dt` with
/// world angular momentum `l`: exact for an isotropic body; for the splitting of
/// [`free_rotation`], the sum of its five sub-rotation angles.
#[inline]
fn rotation_bound(l: DVec3, p: &BodyProps, dt: f64) -> f64 {
    let inv = p.inv_inertia;
    let scale = if inv.x == inv.y && inv.y == inv.z {
        inv.x
    } else {
        inv.x + inv.y + inv.z
    };
    l.length() * scale * dt
}

/// The largest distance a point of any particle (a sphere's centre, any point of a
/// polyhedron within its bounding radius) will move in the next step from the current
/// state, as the second half kick computes it: the translation `|v + a dt/2| dt` plus, for a
/// polyhedron, its bounding radius times [`rotation_bound`]. A contact's overlap can grow in
/// one step by at most the motion of its two bodies, so this bounds the next step before it
/// is taken.
pub(crate) fn motion_bound(
    bodies: &[Body],
    props: &[BodyProps],
    orientations: &[DQuat],
    wrenches: &[Wrench],
    dt: f64,
    gravity: DVec3,
) -> f64 {
    let half = 0.5 * dt;
    let mut next = 0.0f64;
    for (((b, p), q), w) in bodies.iter().zip(props).zip(orientations).zip(wrenches) {
        let dv = (w.force * p.inv_mass + gravity) * half;
        let turn = if p.shape == SPHERE {
            0.0
        } else {
            let l = world_momentum(*q, p.inertia, b.angular_velocity) + w.torque * half;
            rotation_bound(l, p, dt) * b.radius
        };
        next = max_or_nan(next, (b.velocity + dv).length() * dt + turn);
    }
    next
}
