//! The force loops of rounded polyhedra: the manifold's per-point law, polyhedron pairs
//! (skipped while their gap certificate holds) and polyhedron–wall contacts.

use super::{LoopParams, LoopStats, WrenchSink};
use crate::contact::polyhedron::{self, SphereCache};
use crate::contact::{MAX_MANIFOLD_POINTS, Manifold, ManifoldMode, Pose};
use crate::law;
use crate::neighbour::{PointHistory, RollingState, ShapePair, ShapeWallContact};
use crate::particle::{Body, BodyProps, SPHERE};
use crate::shape::polyhedron::ConvexPolyhedron;
use crate::wall::{WALL_COUNT, Wall};
use glam::{DQuat, DVec3};

/// Kinematics of one side of a contact, at its reference point (centre of mass).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Side {
    pub center: DVec3,
    pub velocity: DVec3,
    pub angular_velocity: DVec3,
    pub half_velocity: DVec3,
    pub half_angular_velocity: DVec3,
}

impl Side {
    /// A particle, with its centre moved to the periodic image `center`.
    #[inline]
    pub(crate) fn body(b: &Body, center: DVec3) -> Self {
        Side {
            center,
            velocity: b.velocity,
            angular_velocity: b.angular_velocity,
            half_velocity: b.half_velocity,
            half_angular_velocity: b.half_angular_velocity,
        }
    }

    /// A wall (translating, not rotating).
    #[inline]
    pub(crate) fn wall(w: &Wall) -> Self {
        Side {
            center: DVec3::ZERO,
            velocity: w.velocity,
            angular_velocity: DVec3::ZERO,
            half_velocity: w.half_velocity,
            half_angular_velocity: DVec3::ZERO,
        }
    }

    #[inline]
    fn point_velocity(&self, p: DVec3) -> DVec3 {
        self.velocity + self.angular_velocity.cross(p - self.center)
    }

    #[inline]
    fn point_half_velocity(&self, p: DVec3) -> DVec3 {
        self.half_velocity + self.half_angular_velocity.cross(p - self.center)
    }
}

/// Forces of a manifold contact on A (B receives the opposite force).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ManifoldForce {
    /// Force on A, N.
    pub force: DVec3,
    /// Torque on A about its centre, N·m.
    pub torque_a: DVec3,
    /// Torque on B about its centre, N·m.
    pub torque_b: DVec3,
    /// Overlap of the pair (the sum of its points' shares), m.
    pub max_overlap: f64,
}

/// Apply the contact law to every point of `manifold` (normals from B to A).
///
/// The points of a multi-point manifold share the pair's overlap (their overlaps sum to the
/// single-point overlap, see `docs/polyhedra.md`); each point takes the same share `w` of the
/// pair's dashpot and tangential stiffness, so that a face resting on several points is as
/// stiff and as damped as the same contact seen as one point. Each point's tangential history
/// follows its feature pair from step to step (in single-point mode, the pair's one history
/// is kept whatever feature carries the point). Rolling resistance acts once per pair about
/// the mean normal.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn manifold_contact<const FRICTION: bool, const ROLLING: bool, const COMMIT: bool>(
    manifold: &Manifold,
    history: &mut [PointHistory; MAX_MANIFOLD_POINTS],
    points: &mut u32,
    single_point: bool,
    rolling: &mut RollingState,
    a: &Side,
    b: &Side,
    damping: f64,
    effective_mass: f64,
    friction: f64,
    p: &LoopParams,
    point_forces: &mut [DVec3; MAX_MANIFOLD_POINTS],
) -> Option<ManifoldForce> {
    if manifold.is_empty() {
        if COMMIT && *points != 0 {
            *points = 0;
            *history = [PointHistory::default(); MAX_MANIFOLD_POINTS];
            rolling.torque = DVec3::ZERO;
        }
        return None;
    }
    let total: f64 = manifold.iter().map(|c| c.overlap.max(0.0)).sum();
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    let mut out = ManifoldForce::default();
    let mut new_history = [PointHistory::default(); MAX_MANIFOLD_POINTS];
    let mut normal_sum = DVec3::ZERO;
    let mut fn_sum = 0.0;
    for (k, cp) in manifold.iter().enumerate() {
        let w = cp.overlap.max(0.0) / total;
        let n = cp.normal;
        let vrel = a.point_velocity(cp.position) - b.point_velocity(cp.position);
        let vn = vrel.dot(n);
        let fn_mag = law::normal_force(p.kn, damping * w, cp.overlap, vn, p.force_floor);
        let mut f = n * fn_mag;
        if FRICTION {
            let old = if single_point {
                (*points > 0).then_some(history[0].tangential)
            } else {
                history[..*points as usize]
                    .iter()
                    .find(|h| h.feature == cp.feature)
                    .map(|h| h.tangential)
            };
            let mut xi = old.unwrap_or(DVec3::ZERO);
            let dashpot = effective_mass * p.gamma_t * w;
            let vt = vrel - n * vn;
            let kt = p.kt * w;
            let ft = if COMMIT {
                let slip = a.point_half_velocity(cp.position) - b.point_half_velocity(cp.position);
                law::tangential_force(
                    &mut xi,
                    n,
                    slip - n * slip.dot(n),
                    vt,
                    p.dt,
                    kt,
                    dashpot,
                    friction,
                    fn_mag,
                )
            } else {
                law::tangential_force_of_history(xi, vt, kt, dashpot, friction, fn_mag)
            };
            f += ft;
            new_history[k] = PointHistory {
                feature: cp.feature,
                reserved: 0,
                tangential: xi,
            };
        } else {
            new_history[k] = PointHistory {
                feature: cp.feature,
                reserved: 0,
                tangential: DVec3::ZERO,
            };
        }
        point_forces[k] = f;
        out.force += f;
        out.torque_a += (cp.position - a.center).cross(f);
        out.torque_b -= (cp.position - b.center).cross(f);
        normal_sum += n * w;
        fn_sum += fn_mag;
    }
    if ROLLING {
        let n = normal_sum.normalize_or_zero();
        let c = rolling.constants();
        let w = a.angular_velocity - b.angular_velocity;
        let m = if COMMIT {
            let w_half = a.half_angular_velocity - b.half_angular_velocity;
            law::rolling_torque(
                &mut rolling.torque,
                n,
                w_half,
                w,
                p.dt,
                &c,
                p.rolling_friction,
                fn_sum,
            )
        } else {
            law::rolling_torque_of_history(rolling.torque, n, w, &c, p.rolling_friction, fn_sum)
        };
        out.torque_a += m;
        out.torque_b -= m;
    }
    out.max_overlap = total;
    if COMMIT {
        *history = new_history;
        *points = manifold.len() as u32;
    }
    Some(out)
}

/// Geometry of a shape pair: the manifold between `i` and the image of `j` (normals from `j`
/// to `i`), using and updating the pair's warm-start cache.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn shape_pair_manifold(
    pair: &mut ShapePair,
    bi: &Body,
    bj: &Body,
    shape_i: u32,
    shape_j: u32,
    qi: DQuat,
    qj: DQuat,
    shapes: &[Option<ConvexPolyhedron>],
    mode: ManifoldMode,
    lx: f64,
    out: &mut Manifold,
) {
    out.clear();
    let xj = DVec3::new(
        bj.position.x + pair.image * lx,
        bj.position.y,
        bj.position.z,
    );
    let d = bi.position - xj;
    let reach = bi.radius + bj.radius;
    if d.length_squared() >= reach * reach {
        return;
    }
    let poly = |s: u32| shapes.get(s as usize - 1).and_then(Option::as_ref);
    match (shape_i, shape_j) {
        (SPHERE, _) => {
            let Some(pj) = poly(shape_j) else { return };
            let pose_j = Pose {
                position: xj,
                rotation: qj,
            };
            let mut cache = SphereCache::from_bits(pair.sphere_cache);
            let c = polyhedron::sphere_polyhedron_cached(
                bi.position,
                bi.radius,
                pj,
                &pose_j,
                &mut cache,
            );
            pair.sphere_cache = cache.bits();
            if let Some(c) = c {
                let _ = out.push(c);
            }
        }
        (_, SPHERE) => {
            let Some(pi) = poly(shape_i) else { return };
            let pose_i = Pose {
                position: bi.position,
                rotation: qi,
            };
            let mut cache = SphereCache::from_bits(pair.sphere_cache);
            let c = polyhedron::sphere_polyhedron_cached(xj, bj.radius, pi, &pose_i, &mut cache);
            pair.sphere_cache = cache.bits();
            if let Some(mut c) = c {
                c.normal = -c.normal;
                let _ = out.push(c);
            }
        }
        _ => {
            let (Some(pi), Some(pj)) = (poly(shape_i), poly(shape_j)) else {
                return;
            };
            let pose_i = Pose {
                position: bi.position,
                rotation: qi,
            };
            let pose_j = Pose {
                position: xj,
                rotation: qj,
            };
            polyhedron::polyhedron_polyhedron(pi, &pose_i, pj, &pose_j, mode, &mut pair.cache, out);
        }
    }
}

/// Everything the shape loops read besides the lists.
pub(crate) struct ShapeScene<'a> {
    pub bodies: &'a [Body],
    pub props: &'a [BodyProps],
    pub orientations: &'a [DQuat],
    pub shapes: &'a [Option<ConvexPolyhedron>],
    pub mode: ManifoldMode,
    /// Running motion sums of the particles (see [`ShapePair::gap_threshold`]), m.
    pub travel: &'a [f64],
}

/// One polyhedron pair's contact this step: its manifold, then the law over its points
/// (shared by every force loop).
#[inline(always)]
fn shape_pair_contact<const FRICTION: bool, const ROLLING: bool>(
    pair: &mut ShapePair,
    scene: &ShapeScene<'_>,
    p: &LoopParams,
    manifold: &mut Manifold,
    point_forces: &mut [DVec3; MAX_MANIFOLD_POINTS],
) -> Option<ManifoldForce> {
    let single = scene.mode == ManifoldMode::SinglePoint;
    let (i, j) = (pair.i as usize, pair.j as usize);
    let (bi, bj) = (&scene.bodies[i], &scene.bodies[j]);
    shape_pair_manifold(
        pair,
        bi,
        bj,
        scene.props[i].shape,
        scene.props[j].shape,
        scene.orientations[i],
        scene.orientations[j],
        scene.shapes,
        scene.mode,
        p.lx,
        manifold,
    );
    let xj = DVec3::new(
        bj.position.x + pair.image * p.lx,
        bj.position.y,
        bj.position.z,
    );
    let (a, b) = (Side::body(bi, bi.position), Side::body(bj, xj));
    manifold_contact::<FRICTION, ROLLING, true>(
        manifold,
        &mut pair.history,
        &mut pair.points,
        single,
        &mut pair.rolling,
        &a,
        &b,
        pair.damping,
        pair.effective_mass,
        p.friction,
        p,
        point_forces,
    )
}

/// All shape pairs of a step; forces and torques are added to `wrenches`.
pub(crate) fn shape_pairs<const FRICTION: bool, const ROLLING: bool>(
    pairs: &mut [ShapePair],
    scene: &ShapeScene<'_>,
    wrenches: &mut (impl WrenchSink + ?Sized),
    p: &LoopParams,
) -> LoopStats {
    let mut stats = LoopStats::default();
    let mut manifold = Manifold::new();
    let mut point_forces = [DVec3::ZERO; MAX_MANIFOLD_POINTS];
    for pair in pairs.iter_mut() {
        let (i, j) = (pair.i as usize, pair.j as usize);
        // A pair certified apart stays apart until its bodies have moved by its gap.
        let moved = scene.travel[i] + scene.travel[j];
        if moved < pair.gap_threshold {
            continue;
        }
        if let Some(c) = shape_pair_contact::<FRICTION, ROLLING>(
            pair,
            scene,
            p,
            &mut manifold,
            &mut point_forces,
        ) {
            stats.contacts += 1;
            stats.max_overlap = stats.max_overlap.max(c.max_overlap);
            wrenches.add_force(i, c.force);
            wrenches.sub_force(j, c.force);
            wrenches.add_torque(i, c.torque_a);
            wrenches.add_torque(j, c.torque_b);
        }
        // A certificate is kept only when finite: a non-finite state (a failed step) must
        // not leave a pair skipped for ever.
        let certified = moved + shape_pair_gap(pair, scene, p.lx);
        pair.gap_threshold = if manifold.is_empty() && certified.is_finite() {
            certified
        } else {
            0.0
        };
    }
    stats
}

/// Relative safety margin of a gap certificate (of the pair's bounding radii): far above
/// the rounding of the projections and of the running motion sums, far below any gap that
/// matters.
const GAP_MARGIN: f64 = 1e-9;

/// A proven lower bound (m) on the gap between the surfaces of a pair the manifold found
/// apart: the best of the bounding spheres and the projection bounds of
/// [`polyhedron::polyhedron_gap_bound`] / [`polyhedron::sphere_gap_bound`], less a margin
/// for rounding. Not positive when nothing is proven.
#[inline]
fn shape_pair_gap(pair: &ShapePair, scene: &ShapeScene<'_>, lx: f64) -> f64 {
    let (i, j) = (pair.i as usize, pair.j as usize);
    let (bi, bj) = (&scene.bodies[i], &scene.bodies[j]);
    let xj = DVec3::new(
        bj.position.x + pair.image * lx,
        bj.position.y,
        bj.position.z,
    );
    let bounding = bi.radius + bj.radius;
    let centres = (bi.position - xj).length();
    let spheres = centres - bounding;
    let poly = |s: u32| scene.shapes.get(s as usize - 1).and_then(Option::as_ref);
    let pose = |x: DVec3, q: DQuat| Pose {
        position: x,
        rotation: q,
    };
    let (qi, qj) = (scene.orientations[i], scene.orientations[j]);
    let projected = match (scene.props[i].shape, scene.props[j].shape) {
        (SPHERE, sj) => poly(sj)
            .map(|pj| polyhedron::sphere_gap_bound(bi.position, bi.radius, pj, &pose(xj, qj))),
        (si, SPHERE) => poly(si)
            .map(|pi| polyhedron::sphere_gap_bound(xj, bj.radius, pi, &pose(bi.position, qi))),
        (si, sj) => poly(si).zip(poly(sj)).map(|(pi, pj)| {
            polyhedron::polyhedron_gap_bound(
                pi,
                &pose(bi.position, qi),
                pj,
                &pose(xj, qj),
                &pair.cache,
            )
        }),
    };
    let gap = projected.map_or(spheres, |g| g.max(spheres));
    // Never more than the centre distance (what a restore checks): equal for any state with
    // non-negative radii, a bound even for one a host edited badly.
    (gap - GAP_MARGIN * bounding).min(centres)
}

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

// ----- the force phase of a step ---------------------------------------------------------------
