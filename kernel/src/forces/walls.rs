//! The particle–wall force loops: sphere–wall contacts (the law with its histories) and
//! polyhedron–wall manifolds, one loop per particle chunk.

use super::*;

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
    contact: &mut SphereWallContact,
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
    contacts: &mut [SphereWallContact],
    bodies: &[Body],
    walls: &[Wall; WALL_COUNT],
    wrenches: &mut (impl WrenchSink + ?Sized),
    p: &LoopParams,
) -> ([DVec3; WALL_COUNT], LoopStats) {
    let mut on_walls = [DVec3::ZERO; WALL_COUNT];
    let mut stats = LoopStats::default();
    for c in contacts.iter_mut() {
        let i = c.particle as usize;
        let w = c.wall as usize;
        if let Some(f) = sphere_wall::<FRICTION, ROLLING, true>(c, &bodies[i], &walls[w], p) {
            stats.contacts += usize::from(f.overlap > 0.0);
            stats.max_overlap = stats.max_overlap.max(f.overlap);
            wrenches.add_force(i, f.force);
            if FRICTION || ROLLING {
                wrenches.add_torque(i, f.torque);
            }
            on_walls[w] -= f.force;
        }
    }
    (on_walls, stats)
}

// ----- rounded polyhedra on walls ------------------------------------------------------------

/// Manifold of a polyhedron with a wall.
#[inline]
pub(crate) fn shape_wall_manifold(
    b: &Body,
    shape: u32,
    q: DQuat,
    shapes: &[Option<ConvexPolyhedron>],
    wall: &Wall,
    mode: ManifoldMode,
    out: &mut Manifold,
) {
    out.clear();
    if wall.plane.signed_distance(b.position) >= b.radius {
        return;
    }
    let Some(poly) = shapes.get(shape as usize - 1).and_then(Option::as_ref) else {
        return;
    };
    let pose = Pose {
        position: b.position,
        rotation: q,
    };
    polyhedron::polyhedron_plane(poly, &pose, &wall.plane, mode, out);
}

/// All polyhedron–wall contacts of a step. Returns the force the particles exert on each wall.
pub(crate) fn shape_walls<const FRICTION: bool, const ROLLING: bool>(
    contacts: &mut [ShapeWallContact],
    scene: &ShapeScene<'_>,
    walls: &[Wall; WALL_COUNT],
    wrenches: &mut (impl WrenchSink + ?Sized),
    p: &LoopParams,
) -> ([DVec3; WALL_COUNT], LoopStats) {
    let mut on_walls = [DVec3::ZERO; WALL_COUNT];
    let mut stats = LoopStats::default();
    let mut manifold = Manifold::new();
    let mut point_forces = [DVec3::ZERO; MAX_MANIFOLD_POINTS];
    let single = scene.mode == ManifoldMode::SinglePoint;
    for c in contacts.iter_mut() {
        let i = c.particle as usize;
        let w = c.wall as usize;
        let b = &scene.bodies[i];
        shape_wall_manifold(
            b,
            scene.props[i].shape,
            scene.orientations[i],
            scene.shapes,
            &walls[w],
            scene.mode,
            &mut manifold,
        );
        let (a, wall_side) = (Side::body(b, b.position), Side::wall(&walls[w]));
        if let Some(f) = manifold_contact::<FRICTION, ROLLING, true>(
            &manifold,
            &mut c.history,
            &mut c.points,
            single,
            &mut c.rolling,
            &a,
            &wall_side,
            c.damping,
            c.effective_mass,
            p.wall_friction[w],
            p,
            &mut point_forces,
        ) {
            stats.contacts += 1;
            stats.max_overlap = stats.max_overlap.max(f.max_overlap);
            wrenches.add_force(i, f.force);
            wrenches.add_torque(i, f.torque_a);
            on_walls[w] -= f.force;
        }
    }
    (on_walls, stats)
}
