//! The force loops of a step: sphere pairs and particle–wall contacts. Scene features
//! (friction, rolling resistance) are chosen once per step through const generics, so the
//! inner loops carry no branches on them.

use crate::law::{self, ContactLaw};
use crate::neighbour::{RollingState, SpherePair, WallContact};
use crate::particle::{Body, Wrench};
use crate::wall::{WALL_COUNT, Wall};
use glam::DVec3;

/// Scalars the force loops need.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LoopParams {
    pub dt: f64,
    pub kn: f64,
    pub kt: f64,
    pub gamma_t: f64,
    pub friction: f64,
    /// Friction of each wall, by wall index.
    pub wall_friction: [f64; WALL_COUNT],
    pub rolling_friction: f64,
    pub force_floor: f64,
    pub lx: f64,
}

impl LoopParams {
    pub(crate) fn new(law: &ContactLaw, dt: f64, lx: f64) -> Self {
        LoopParams {
            dt,
            kn: law.normal_stiffness,
            kt: law.tangential_stiffness(),
            gamma_t: law.tangential_damping,
            friction: law.friction,
            wall_friction: [
                law.wall_friction,
                law.wall_friction,
                law.side_wall_friction,
                law.side_wall_friction,
            ],
            rolling_friction: law.rolling_friction,
            force_floor: if law.clip_normal_force {
                0.0
            } else {
                f64::NEG_INFINITY
            },
            lx,
        }
    }
}

/// Per-step statistics of a force loop.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LoopStats {
    /// Pairs in contact.
    pub contacts: usize,
    /// Largest overlap divided by the smaller radius of its pair.
    pub max_overlap_ratio: f64,
}

/// One evaluated sphere contact.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SphereContactForce {
    /// Force on `i` (the opposite acts on `j`), N.
    pub force: DVec3,
    /// Torque on `i`, N·m.
    pub torque_i: DVec3,
    /// Torque on `j`, N·m.
    pub torque_j: DVec3,
    /// Unit normal from `j` to `i`.
    pub normal: DVec3,
    /// Overlap, m.
    pub overlap: f64,
}

/// Evaluate one sphere pair. With `COMMIT` the histories are advanced (a step); without it
/// they are only read (a measurement). Returns `None` when the spheres are apart, in which
/// case a committing call has erased the histories.
#[inline(always)]
pub(crate) fn sphere_pair<const FRICTION: bool, const ROLLING: bool, const COMMIT: bool>(
    pair: &mut SpherePair,
    rolling: &mut RollingState,
    bi: &Body,
    bj: &Body,
    p: &LoopParams,
) -> Option<SphereContactForce> {
    let d = DVec3::new(
        bi.position.x - (bj.position.x + pair.image * p.lx),
        bi.position.y - bj.position.y,
        bi.position.z - bj.position.z,
    );
    let reach = bi.radius + bj.radius;
    let dist2 = d.length_squared();
    if dist2 >= reach * reach || dist2 == 0.0 {
        // Histories are non-zero only while touching: erase them once, on release.
        if COMMIT && pair.touching != 0 {
            pair.touching = 0;
            if FRICTION {
                pair.tangential = DVec3::ZERO;
            }
            if ROLLING {
                rolling.torque = DVec3::ZERO;
            }
            let dv_half = bi.half_velocity - bj.half_velocity;
            return release_tail(
                d,
                dist2,
                reach,
                bi.velocity - bj.velocity,
                dv_half,
                pair.damping,
                p,
            );
        }
        return None;
    }
    let dist = libm::sqrt(dist2);
    let n = d * (1.0 / dist);
    let overlap = reach - dist;
    let dv = bi.velocity - bj.velocity;
    let vn = dv.dot(n);
    let mut damping = pair.damping;
    if COMMIT {
        if pair.touching == 0 {
            let vn_half = (bi.half_velocity - bj.half_velocity).dot(n);
            damping *= law::onset_dashpot_scale(overlap, vn_half, p.dt);
        }
        pair.touching = 1;
    }
    let fn_mag = law::normal_force(p.kn, damping, overlap, vn, p.force_floor);
    let mut force = n * fn_mag;
    let mut torque_i = DVec3::ZERO;
    let mut torque_j = DVec3::ZERO;
    if FRICTION {
        // Contact-point velocity of i relative to j (arms -r_i n and +r_j n).
        let (ri, rj) = (bi.radius, bj.radius);
        let dashpot = pair.effective_mass * p.gamma_t;
        // The end-of-step tangential velocity matters only to a tangential dashpot.
        let vt = if dashpot > 0.0 {
            let vrel = dv - (bi.angular_velocity * ri + bj.angular_velocity * rj).cross(n);
            vrel - n * vrel.dot(n)
        } else {
            DVec3::ZERO
        };
        let ft = if COMMIT {
            let slip = (bi.half_velocity - bj.half_velocity)
                - (bi.half_angular_velocity * ri + bj.half_angular_velocity * rj).cross(n);
            law::tangential_force(
                &mut pair.tangential,
                n,
                slip - n * slip.dot(n),
                vt,
                p.dt,
                p.kt,
                dashpot,
                p.friction,
                fn_mag,
            )
        } else {
            law::tangential_force_of_history(pair.tangential, vt, p.kt, dashpot, p.friction, fn_mag)
        };
        force += ft;
        let nxf = n.cross(ft);
        torque_i = nxf * -bi.radius;
        torque_j = nxf * -bj.radius;
    }
    if ROLLING {
        let c = rolling.constants();
        let w = bi.angular_velocity - bj.angular_velocity;
        let m = if COMMIT {
            let w_half = bi.half_angular_velocity - bj.half_angular_velocity;
            law::rolling_torque(
                &mut rolling.torque,
                n,
                w_half,
                w,
                p.dt,
                &c,
                p.rolling_friction,
                fn_mag,
            )
        } else {
            law::rolling_torque_of_history(rolling.torque, n, w, &c, p.rolling_friction, fn_mag)
        };
        torque_i += m;
        torque_j -= m;
    }
    Some(SphereContactForce {
        force,
        torque_i,
        torque_j,
        normal: n,
        overlap,
    })
}

/// The dashpot impulse correction of a contact that opened during the last step (see
/// [`law::release_dashpot_scale`]); reported with a negative overlap.
#[cold]
fn release_tail(
    d: DVec3,
    dist2: f64,
    reach: f64,
    dv: DVec3,
    dv_half: DVec3,
    damping: f64,
    p: &LoopParams,
) -> Option<SphereContactForce> {
    if dist2 == 0.0 {
        return None;
    }
    let dist = libm::sqrt(dist2);
    let n = d * (1.0 / dist);
    let vn = dv.dot(n);
    // The drift moved the bodies with the mid-step velocity: it dates the opening exactly.
    let scale = law::release_dashpot_scale(dist - reach, dv_half.dot(n), p.dt);
    if scale == 0.0 {
        return None;
    }
    let f = (-damping * vn).max(p.force_floor) * scale;
    Some(SphereContactForce {
        force: n * f,
        torque_i: DVec3::ZERO,
        torque_j: DVec3::ZERO,
        normal: n,
        overlap: reach - dist,
    })
}

/// All sphere pairs of a step: forces and torques are added to `wrenches`.
pub(crate) fn sphere_pairs<const FRICTION: bool, const ROLLING: bool>(
    pairs: &mut [SpherePair],
    rolling: &mut [RollingState],
    bodies: &[Body],
    wrenches: &mut [Wrench],
    p: &LoopParams,
) -> LoopStats {
    let mut stats = LoopStats::default();
    let mut dummy = RollingState::default();
    for (k, pair) in pairs.iter_mut().enumerate() {
        let (i, j) = (pair.i as usize, pair.j as usize);
        let (bi, bj) = (&bodies[i], &bodies[j]);
        let roll = if ROLLING { &mut rolling[k] } else { &mut dummy };
        if let Some(c) = sphere_pair::<FRICTION, ROLLING, true>(pair, roll, bi, bj, p) {
            stats.contacts += usize::from(c.overlap > 0.0);
            let r_min = bi.radius.min(bj.radius);
            if c.overlap > stats.max_overlap_ratio * r_min {
                stats.max_overlap_ratio = c.overlap / r_min;
            }
            wrenches[i].force += c.force;
            wrenches[j].force -= c.force;
            if FRICTION || ROLLING {
                wrenches[i].torque += c.torque_i;
                wrenches[j].torque += c.torque_j;
            }
        }
    }
    stats
}

/// One evaluated particle–wall contact.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WallContactForce {
    /// Force on the particle, N.
    pub force: DVec3,
    /// Torque on the particle, N·m.
    pub torque: DVec3,
    /// Contact point, m.
    pub point: DVec3,
    /// Overlap, m.
    pub overlap: f64,
}

/// Evaluate one sphere–wall contact (see [`sphere_pair`] for `COMMIT`).
#[inline(always)]
pub(crate) fn sphere_wall<const FRICTION: bool, const ROLLING: bool, const COMMIT: bool>(
    contact: &mut WallContact,
    b: &Body,
    wall: &Wall,
    p: &LoopParams,
) -> Option<WallContactForce> {
    let n = wall.plane.normal;
    let s = wall.plane.signed_distance(b.position);
    if s >= b.radius {
        if COMMIT && contact.touching != 0 {
            contact.touching = 0;
            if FRICTION {
                contact.tangential = DVec3::ZERO;
            }
            if ROLLING {
                contact.rolling.torque = DVec3::ZERO;
            }
            {
                let vn = (b.velocity - wall.velocity).dot(n);
                let vn_half = (b.half_velocity - wall.half_velocity).dot(n);
                let scale = law::release_dashpot_scale(s - b.radius, vn_half, p.dt);
                if scale != 0.0 {
                    let f = (-contact.damping * vn).max(p.force_floor) * scale;
                    return Some(WallContactForce {
                        force: n * f,
                        torque: DVec3::ZERO,
                        point: b.position - n * b.radius,
                        overlap: b.radius - s,
                    });
                }
            }
        }
        return None;
    }
    let overlap = b.radius - s;
    let dv = b.velocity - wall.velocity;
    let vn = dv.dot(n);
    let mut damping = contact.damping;
    if COMMIT {
        if contact.touching == 0 {
            let vn_half = (b.half_velocity - wall.half_velocity).dot(n);
            damping *= law::onset_dashpot_scale(overlap, vn_half, p.dt);
        }
        contact.touching = 1;
    }
    let fn_mag = law::normal_force(p.kn, damping, overlap, vn, p.force_floor);
    let mut force = n * fn_mag;
    let mut torque = DVec3::ZERO;
    if FRICTION {
        let dashpot = contact.effective_mass * p.gamma_t;
        let vt = if dashpot > 0.0 {
            let vrel = dv - (b.angular_velocity * b.radius).cross(n);
            vrel - n * vrel.dot(n)
        } else {
            DVec3::ZERO
        };
        let ft = if COMMIT {
            let slip = (b.half_velocity - wall.half_velocity)
                - (b.half_angular_velocity * b.radius).cross(n);
            law::tangential_force(
                &mut contact.tangential,
                n,
                slip - n * slip.dot(n),
                vt,
                p.dt,
                p.kt,
                dashpot,
                p.wall_friction[contact.wall as usize],
                fn_mag,
            )
        } else {
            law::tangential_force_of_history(
                contact.tangential,
                vt,
                p.kt,
                dashpot,
                p.wall_friction[contact.wall as usize],
                fn_mag,
            )
        };
        force += ft;
        torque = n.cross(ft) * -b.radius;
    }
    if ROLLING {
        let c = contact.rolling.constants();
        let m = if COMMIT {
            law::rolling_torque(
                &mut contact.rolling.torque,
                n,
                b.half_angular_velocity,
                b.angular_velocity,
                p.dt,
                &c,
                p.rolling_friction,
                fn_mag,
            )
        } else {
            law::rolling_torque_of_history(
                contact.rolling.torque,
                n,
                b.angular_velocity,
                &c,
                p.rolling_friction,
                fn_mag,
            )
        };
        torque += m;
    }
    let point = b.position - n * (s + 0.5 * overlap);
    Some(WallContactForce {
        force,
        torque,
        point,
        overlap,
    })
}

/// All particle–wall contacts of a step. Returns the force the particles exert on each wall.
pub(crate) fn sphere_walls<const FRICTION: bool, const ROLLING: bool>(
    contacts: &mut [WallContact],
    bodies: &[Body],
    walls: &[Wall; WALL_COUNT],
    wrenches: &mut [Wrench],
    p: &LoopParams,
) -> ([DVec3; WALL_COUNT], LoopStats) {
    let mut on_walls = [DVec3::ZERO; WALL_COUNT];
    let mut stats = LoopStats::default();
    for c in contacts.iter_mut() {
        let i = c.particle as usize;
        let w = c.wall as usize;
        if let Some(f) = sphere_wall::<FRICTION, ROLLING, true>(c, &bodies[i], &walls[w], p) {
            stats.contacts += usize::from(f.overlap > 0.0);
            let ratio = f.overlap / bodies[i].radius;
            if ratio > stats.max_overlap_ratio {
                stats.max_overlap_ratio = ratio;
            }
            wrenches[i].force += f.force;
            if FRICTION || ROLLING {
                wrenches[i].torque += f.torque;
            }
            on_walls[w] -= f.force;
        }
    }
    (on_walls, stats)
}
