//! The force loops of a step: sphere pairs and rounded polyhedra here, particle–wall contacts
//! in [`walls`]. Scene features (friction, rolling resistance) are chosen once per step
//! through const generics, so the inner loops carry no branches on them.

use crate::contact::polyhedron::{self, SphereCache};
use crate::contact::{MAX_MANIFOLD_POINTS, Manifold, ManifoldMode, Pose};
use crate::law::{self, ContactLaw};
use crate::neighbour::{
    PointHistory, RollingState, ShapePair, ShapeWallContact, SpherePair, SphereWallContact,
};
use crate::particle::{Body, BodyProps, SPHERE, Wrench};
use crate::shape::polyhedron::ConvexPolyhedron;
use crate::wall::{WALL_COUNT, Wall};
use glam::{DQuat, DVec3};

/// Evaluates `$body` with the const generics `$f` (friction) and `$r` (rolling resistance)
/// set to the scene's run-time choices: the one place where scene features become
/// compile-time constants, so the loops monomorphised for them carry no branches on them.
macro_rules! with_features {
    ($friction:expr, $rolling:expr, |$f:ident, $r:ident| $body:expr) => {
        match ($friction, $rolling) {
            (false, false) => {
                const $f: bool = false;
                const $r: bool = false;
                $body
            }
            (true, false) => {
                const $f: bool = true;
                const $r: bool = false;
                $body
            }
            (false, true) => {
                const $f: bool = false;
                const $r: bool = true;
                $body
            }
            (true, true) => {
                const $f: bool = true;
                const $r: bool = true;
                $body
            }
        }
    };
}
pub(crate) use with_features;

mod evaluate;
mod lanes;
mod walls;
pub(crate) use evaluate::*;
pub(crate) use walls::*;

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
    /// Largest overlap, m.
    pub max_overlap: f64,
}

/// Where the force loops add forces and torques, by particle index: a plain slice on one
/// thread, or [`SharedWrenches`] in a parallel phase.
pub(crate) trait WrenchSink {
    /// `force` of particle `i` += `f`.
    fn add_force(&mut self, i: usize, f: DVec3);
    /// `force` of particle `i` -= `f`.
    fn sub_force(&mut self, i: usize, f: DVec3);
    /// `torque` of particle `i` += `t`.
    fn add_torque(&mut self, i: usize, t: DVec3);
    /// The accumulators of particle `i` (for loops that add whole rows at once: the AVX2
    /// lanes, so unused where they are not built).
    #[cfg_attr(not(all(target_arch = "x86_64", not(miri))), allow(dead_code))]
    fn wrench(&mut self, i: usize) -> &mut Wrench;
}

impl WrenchSink for [Wrench] {
    #[inline(always)]
    fn add_force(&mut self, i: usize, f: DVec3) {
        self[i].force += f;
    }
    #[inline(always)]
    fn sub_force(&mut self, i: usize, f: DVec3) {
        self[i].force -= f;
    }
    #[inline(always)]
    fn add_torque(&mut self, i: usize, t: DVec3) {
        self[i].torque += t;
    }
    #[inline(always)]
    fn wrench(&mut self, i: usize) -> &mut Wrench {
        &mut self[i]
    }
}

/// The particles' accumulators, written by concurrent tasks of which no two touch the same
/// particle (the block colouring guarantees it; see [`crate::blocks`]).
#[derive(Clone, Copy)]
pub(crate) struct SharedWrenches<'a> {
    ptr: *mut Wrench,
    len: usize,
    _marker: core::marker::PhantomData<&'a mut [Wrench]>,
}

// SAFETY: access goes through `WrenchSink`, whose callers (by the contract of `new`) never
// touch one particle from two threads at once; `Wrench` is plain data.
unsafe impl Sync for SharedWrenches<'_> {}
// SAFETY: as above.
unsafe impl Send for SharedWrenches<'_> {}

impl<'a> SharedWrenches<'a> {
    /// Share `wrenches` for one parallel phase.
    ///
    /// # Safety
    /// While the result or a copy of it lives, `wrenches` is accessed only through them, and
    /// no particle index is used by two threads concurrently.
    pub(crate) unsafe fn new(wrenches: &'a mut [Wrench]) -> Self {
        SharedWrenches {
            ptr: wrenches.as_mut_ptr(),
            len: wrenches.len(),
            _marker: core::marker::PhantomData,
        }
    }

    #[inline(always)]
    fn at(&mut self, i: usize) -> &mut Wrench {
        assert!(i < self.len);
        // SAFETY: in bounds; exclusive for this thread by the contract of `new`.
        unsafe { &mut *self.ptr.add(i) }
    }
}

impl WrenchSink for SharedWrenches<'_> {
    #[inline(always)]
    fn add_force(&mut self, i: usize, f: DVec3) {
        self.at(i).force += f;
    }
    #[inline(always)]
    fn sub_force(&mut self, i: usize, f: DVec3) {
        self.at(i).force -= f;
    }
    #[inline(always)]
    fn add_torque(&mut self, i: usize, t: DVec3) {
        self.at(i).torque += t;
    }
    #[inline(always)]
    fn wrench(&mut self, i: usize) -> &mut Wrench {
        self.at(i)
    }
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

/// Add one evaluated sphere contact between `i` and `j` to the accumulators (torques only
/// `with_torques`, a constant at every call) and to the statistics: the one place the sphere loops, scalar or in lanes,
/// apply a contact.
#[inline(always)]
pub(crate) fn add_sphere_contact(
    wrenches: &mut (impl WrenchSink + ?Sized),
    (i, j): (usize, usize),
    c: &SphereContactForce,
    with_torques: bool,
    stats: &mut LoopStats,
) {
    stats.contacts += usize::from(c.overlap > 0.0);
    stats.max_overlap = stats.max_overlap.max(c.overlap);
    wrenches.add_force(i, c.force);
    wrenches.sub_force(j, c.force);
    if with_torques {
        wrenches.add_torque(i, c.torque_i);
        wrenches.add_torque(j, c.torque_j);
    }
}

/// All sphere pairs of a step: forces and torques are added to `wrenches`.
pub(crate) fn sphere_pairs<const FRICTION: bool, const ROLLING: bool>(
    pairs: &mut [SpherePair],
    rolling: &mut [RollingState],
    bodies: &[Body],
    wrenches: &mut (impl WrenchSink + ?Sized),
    p: &LoopParams,
) -> LoopStats {
    let mut stats = LoopStats::default();
    let mut dummy = RollingState::default();
    for (k, pair) in pairs.iter_mut().enumerate() {
        let (i, j) = (pair.i as usize, pair.j as usize);
        let (bi, bj) = (&bodies[i], &bodies[j]);
        let roll = if ROLLING { &mut rolling[k] } else { &mut dummy };
        if let Some(c) = sphere_pair::<FRICTION, ROLLING, true>(pair, roll, bi, bj, p) {
            add_sphere_contact(wrenches, (i, j), &c, FRICTION || ROLLING, &mut stats);
        }
    }
    stats
}

// ----- rounded polyhedra ---------------------------------------------------------------------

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
/// follows its feature pair from step to step; a contact of one point that stays one point
/// keeps its history whatever feature carries it (always so in single-point mode). Rolling resistance acts once per pair about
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
            // A one-point contact that stays one point is the same contact whatever feature
            // pair carries it (a sphere sliding from a face onto the rounded edge, a vertex
            // passing onto an edge): the surface and its normal are continuous there, so its
            // spring is kept, as in single-point mode.
            let old = if single_point || (manifold.len() == 1 && *points == 1) {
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
/// (shared by every force loop and, without `COMMIT`, by the evaluations between steps).
#[inline(always)]
pub(crate) fn shape_pair_contact<const FRICTION: bool, const ROLLING: bool, const COMMIT: bool>(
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
    manifold_contact::<FRICTION, ROLLING, COMMIT>(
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
        if let Some(c) = shape_pair_contact::<FRICTION, ROLLING, true>(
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
        pair.gap_threshold = if manifold.is_empty() {
            // Kept only when finite: a non-finite state (a failed step) must not leave a
            // pair skipped for ever.
            let certified = moved + shape_pair_gap(pair, scene, p.lx);
            if certified.is_finite() {
                certified
            } else {
                0.0
            }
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

// ----- the force phase of a step ---------------------------------------------------------------

/// What every force task of a step reads, and the feature choices hoisted out of its loops.
pub(crate) struct ForceScene<'a> {
    /// Particles, orientations and shapes.
    pub shapes: ShapeScene<'a>,
    /// The walls.
    pub walls: &'a [Wall; WALL_COUNT],
    /// Scalars of the loops.
    pub p: LoopParams,
    /// Whether particle friction is on.
    pub friction: bool,
    /// Whether wall friction is on.
    pub wall_friction: bool,
    /// Whether rolling resistance is on.
    pub rolling: bool,
    /// Whether the cell holds polyhedra.
    pub polyhedra: bool,
    /// The vector units the cell chose ([`crate::ShearCell::set_vector_units`]).
    pub units: crate::vector::VectorUnits,
}

impl ForceScene<'_> {
    /// The pairs of one block: sphere pairs, then polyhedron pairs.
    pub(crate) fn pair_block(
        &self,
        pairs: &mut [SpherePair],
        rolling: &mut [RollingState],
        shapes: &mut [ShapePair],
        sink: &mut (impl WrenchSink + ?Sized),
    ) -> LoopStats {
        let (bodies, p) = (self.shapes.bodies, &self.p);
        let mut stats = if lanes::applicable(self.units, self.friction, p) {
            if self.rolling {
                lanes::sphere_pairs::<true>(pairs, rolling, bodies, sink, p)
            } else {
                lanes::sphere_pairs::<false>(pairs, rolling, bodies, sink, p)
            }
        } else {
            with_features!(self.friction, self.rolling, |F, R| {
                sphere_pairs::<F, R>(pairs, rolling, bodies, sink, p)
            })
        };
        if self.polyhedra && !shapes.is_empty() {
            let scene = &self.shapes;
            let s = with_features!(self.friction, self.rolling, |F, R| {
                shape_pairs::<F, R>(shapes, scene, sink, p)
            });
            stats.contacts += s.contacts;
            stats.max_overlap = stats.max_overlap.max(s.max_overlap);
        }
        stats
    }

    /// The wall contacts of one chunk of particles: sphere contacts, then polyhedron
    /// contacts; returns the force on each wall and the statistics.
    pub(crate) fn wall_chunk(
        &self,
        list: &mut [SphereWallContact],
        shape_list: &mut [ShapeWallContact],
        sink: &mut (impl WrenchSink + ?Sized),
    ) -> ([DVec3; WALL_COUNT], LoopStats) {
        let (bodies, walls, p) = (self.shapes.bodies, self.walls, &self.p);
        let (mut on, mut stats) = with_features!(self.wall_friction, self.rolling, |F, R| {
            sphere_walls::<F, R>(list, bodies, walls, sink, p)
        });
        if self.polyhedra && !shape_list.is_empty() {
            let scene = &self.shapes;
            let (q_on, s) = with_features!(self.wall_friction, self.rolling, |F, R| {
                shape_walls::<F, R>(shape_list, scene, walls, sink, p)
            });
            for (w, f) in on.iter_mut().zip(q_on) {
                *w += f;
            }
            stats.contacts += s.contacts;
            stats.max_overlap = stats.max_overlap.max(s.max_overlap);
        }
        (on, stats)
    }
}
