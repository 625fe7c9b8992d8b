//! The contact of one pair, for a host engine that owns the particles (LAMMPS, a custom MPI
//! code): pure functions in the style of parry's queries. Given two bodies' poses and
//! velocities, their shapes and the pair's history, they return the force and torques and
//! advance the history. The history is a fixed-size block of plain old data that the host
//! stores with its neighbour list, sends between MPI ranks and writes to restart files.
//!
//! These functions call the cell's own force code (`forces/`: the sphere pair, the
//! sphere–wall contact and the manifold law) and its public geometry
//! ([`crate::contact::polyhedron::polyhedron_polyhedron`],
//! [`crate::contact::polyhedron::sphere_polyhedron_cached`],
//! [`crate::contact::polyhedron::polyhedron_plane`]): the same inputs give the cell's bits
//! (checked against a cell step by the tests below).
//!
//! # Conventions
//! SI units. Body A and body B: the **normal points from B to A**, the returned force acts
//! on A (B receives its opposite), torques are about each body's centre of mass. B is given
//! at the periodic image that neighbours A. A pair is evaluated with the same A and B every
//! step (a host that may see the pair in either order picks one, e.g. the smaller global id
//! first): the history is A's view of the contact.
//!
//! # Velocities
//! The cell's integrator gives the dashpots the velocity predicted for the end of the step
//! (`velocity`) and advances the springs with the mid-step velocity (`half_velocity`); see
//! [`crate::particle::Body`]. A host with plain velocity Verlet (LAMMPS `nve/sphere`) has only
//! the mid-step velocity at force time: it passes it as both, as LAMMPS's granular styles
//! use it.

use crate::contact::polyhedron::{self, PairCache, SphereCache};
use crate::contact::{MAX_MANIFOLD_POINTS, Manifold, ManifoldMode, Plane, Pose};
use crate::error::{Error, Result};
use crate::forces::{self, LoopParams, Side};
use crate::law::{ContactLaw, PairConstants, ResolvedDamping};
use crate::neighbour::{PointHistory, RollingState, SpherePair, SphereWallContact};
use crate::particle::{Body, BodyProps, SPHERE};
use crate::shape::polyhedron::ConvexPolyhedron;
use crate::wall::{WALL_COUNT, Wall, WallId};
use glam::{DQuat, DVec3};

/// The contact law resolved for per-pair evaluation (dashpots from restitutions, the
/// friction of each wall), with the time step and the options. Build it once per run.
#[derive(Clone, Copy, Debug)]
pub struct PairParams {
    law: ContactLaw,
    loops: LoopParams,
    pair_damping: ResolvedDamping,
    wall_damping: ResolvedDamping,
    friction: bool,
    wall_friction: bool,
    rolling: bool,
    corrections: bool,
    manifold: ManifoldMode,
}

impl PairParams {
    /// Parameters of `law` for time step `dt` (s, > 0). `manifold` chooses how polyhedral
    /// contacts are represented. `corrections` turns on the cell's touch-down and release
    /// dashpot corrections of sphere contacts ([`crate::law::onset_dashpot_scale`],
    /// [`crate::law::release_dashpot_scale`]); off, a sphere contact is the plain linear
    /// spring–dashpot of LAMMPS `gran/hooke/history`. Errors name the first bad field.
    pub fn new(
        law: &ContactLaw,
        dt: f64,
        manifold: ManifoldMode,
        corrections: bool,
    ) -> Result<PairParams> {
        law.validate()?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::OutOfRange("time step (must be finite and > 0)"));
        }
        Ok(PairParams {
            law: *law,
            // Positions arrive at their periodic image: no periodic length.
            loops: LoopParams::new(law, dt, 0.0),
            pair_damping: law.damping.resolve(law.clip_normal_force),
            wall_damping: law.wall_damping.resolve(law.clip_normal_force),
            friction: law.has_friction(),
            wall_friction: law.has_wall_friction(),
            rolling: law.has_rolling(),
            corrections,
            manifold,
        })
    }

    /// The contact law.
    pub fn law(&self) -> &ContactLaw {
        &self.law
    }

    /// The time step, s.
    pub fn time_step(&self) -> f64 {
        self.loops.dt
    }

    /// Whether the touch-down and release dashpot corrections are on.
    pub fn corrections(&self) -> bool {
        self.corrections
    }

    /// How polyhedral contacts are represented.
    pub fn manifold(&self) -> ManifoldMode {
        self.manifold
    }
}

/// One body of a pair at the force evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairBody {
    /// Centre of mass, m (B at the periodic image that neighbours A).
    pub position: DVec3,
    /// Unit quaternion from the body frame of its shape to the world (ignored for a sphere).
    pub orientation: DQuat,
    /// Velocity the dashpots see, m/s.
    pub velocity: DVec3,
    /// Angular velocity the dashpots see (world frame), rad/s.
    pub angular_velocity: DVec3,
    /// Mid-step velocity, which advances the springs, m/s.
    pub half_velocity: DVec3,
    /// Mid-step angular velocity (world frame), rad/s.
    pub half_angular_velocity: DVec3,
    /// Radius of a sphere, m (ignored for a polyhedron: its bounding radius is used).
    pub radius: f64,
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Principal moments of inertia, kg·m² (a sphere's three are equal: `0.4 m r²` if solid).
    pub inertia: DVec3,
}

impl PairBody {
    /// A sphere at rest.
    pub fn sphere(position: DVec3, radius: f64, mass: f64, inertia: f64) -> PairBody {
        PairBody {
            position,
            orientation: DQuat::IDENTITY,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            half_velocity: DVec3::ZERO,
            half_angular_velocity: DVec3::ZERO,
            radius,
            mass,
            inertia: DVec3::splat(inertia),
        }
    }

    /// Checks a host's body: every number finite, mass and inertia positive, a sphere's
    /// radius positive (`sphere`), a polyhedron's orientation a unit quaternion (to 1e-6).
    /// Errors name the field.
    pub fn validate(&self, sphere: bool) -> Result<()> {
        let vectors = [
            (self.position, "body.position"),
            (self.velocity, "body.velocity"),
            (self.angular_velocity, "body.angular_velocity"),
            (self.half_velocity, "body.half_velocity"),
            (self.half_angular_velocity, "body.half_angular_velocity"),
            (self.inertia, "body.inertia"),
        ];
        for (v, what) in vectors {
            if !v.is_finite() {
                return Err(Error::NotFinite(what));
            }
        }
        if !self.orientation.is_finite() {
            return Err(Error::NotFinite("body.orientation"));
        }
        if !(self.mass.is_finite() && self.radius.is_finite()) {
            return Err(Error::NotFinite("body.mass or body.radius"));
        }
        if self.mass <= 0.0 || self.inertia.min_element() <= 0.0 {
            return Err(Error::OutOfRange(
                "body.mass and body.inertia (must be > 0)",
            ));
        }
        if sphere && self.radius <= 0.0 {
            return Err(Error::OutOfRange("body.radius of a sphere (must be > 0)"));
        }
        if !sphere && (self.orientation.length_squared() - 1.0).abs() > 1e-6 {
            return Err(Error::OutOfRange(
                "body.orientation (must be a unit quaternion)",
            ));
        }
        Ok(())
    }

    /// The kernel's particle records of this body (`shape` is `None` for a sphere).
    fn records(&self, shape: Option<&ConvexPolyhedron>) -> (Body, BodyProps) {
        let radius = shape.map_or(self.radius, ConvexPolyhedron::bounding_radius);
        let body = Body {
            position: self.position,
            radius,
            velocity: self.velocity,
            angular_velocity: self.angular_velocity,
            half_velocity: self.half_velocity,
            half_angular_velocity: self.half_angular_velocity,
        };
        let props = BodyProps {
            mass: self.mass,
            inv_mass: 1.0 / self.mass,
            volume: shape.map_or(crate::shape::sphere::volume(radius), |s| s.volume()),
            inertia: self.inertia,
            inv_inertia: DVec3::ONE / self.inertia,
            shape: if shape.is_some() { 1 } else { SPHERE },
        };
        (body, props)
    }
}

/// A wall as one side of a contact: a plane that translates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairWall {
    /// The plane; its unit normal points into the particles (it is the contact normal).
    pub plane: Plane,
    /// Velocity the dashpots see, m/s.
    pub velocity: DVec3,
    /// Mid-step velocity, which advances the springs, m/s.
    pub half_velocity: DVec3,
    /// Which wall it is: top and bottom use [`ContactLaw::wall_friction`], front and back
    /// [`ContactLaw::side_wall_friction`].
    pub wall: WallId,
}

impl PairWall {
    /// Checks a host's wall: finite numbers and a unit normal (to 1e-9).
    pub fn validate(&self) -> Result<()> {
        if !(self.plane.normal.is_finite()
            && self.plane.offset.is_finite()
            && self.velocity.is_finite()
            && self.half_velocity.is_finite())
        {
            return Err(Error::NotFinite("wall"));
        }
        if (self.plane.normal.length_squared() - 1.0).abs() > 1e-9 {
            return Err(Error::OutOfRange("wall.normal (must be a unit vector)"));
        }
        Ok(())
    }

    fn kernel(&self) -> Wall {
        Wall {
            velocity: self.velocity,
            half_velocity: self.half_velocity,
            ..Wall::fixed(self.plane)
        }
    }
}

/// History of a contact involving only spheres (a sphere pair or a sphere on a wall): zero
/// (the default) when the bodies do not touch.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SphereHistory {
    /// Tangential spring displacement ξ of A's contact point relative to B's, m.
    pub tangential: DVec3,
    /// Rolling spring torque on A, N·m.
    pub rolling_torque: DVec3,
    /// Whether the bodies touched at the last advancing evaluation.
    pub touching: bool,
}

/// History of a contact involving a polyhedron (with a sphere, a polyhedron or a wall): the
/// geometry's warm-start data and the tangential history of each manifold point, keyed by
/// its feature pair. Zero (the default) is a cold pair out of contact. Store it as
/// [`ShapeHistory::BYTES`] bytes ([`ShapeHistory::to_bytes`]); any bytes read back are safe.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShapeHistory {
    cache: PairCache,
    sphere_cache: u32,
    points: u32,
    history: [PointHistory; MAX_MANIFOLD_POINTS],
    rolling_torque: DVec3,
}

impl ShapeHistory {
    /// Size of the stored form, bytes (25 doubles).
    pub const BYTES: usize = 200;

    /// Points of the manifold at the last advancing evaluation (0: not in contact).
    pub fn points(&self) -> usize {
        self.points as usize
    }

    /// Tangential spring displacement of point `k` (m) and its feature key, if it exists.
    pub fn point(&self, k: usize) -> Option<(u32, DVec3)> {
        (k < self.points()).then(|| (self.history[k].feature, self.history[k].tangential))
    }

    /// Rolling spring torque on A, N·m.
    pub fn rolling_torque(&self) -> DVec3 {
        self.rolling_torque
    }

    /// The stored form: native-endian bytes.
    pub fn to_bytes(&self) -> [u8; Self::BYTES] {
        let mut b = [0u8; Self::BYTES];
        b[..40].copy_from_slice(&self.cache.to_bytes());
        b[40..44].copy_from_slice(&self.sphere_cache.to_ne_bytes());
        b[44..48].copy_from_slice(&self.points.to_ne_bytes());
        let mut at = 48;
        for h in &self.history {
            b[at..at + 4].copy_from_slice(&h.feature.to_ne_bytes());
            put_vec(&mut b[at + 8..at + 32], h.tangential);
            at += 32;
        }
        put_vec(&mut b[at..at + 24], self.rolling_torque);
        b
    }

    /// The history from its stored form. Any bytes are accepted: a point count above
    /// [`MAX_MANIFOLD_POINTS`] is clamped, invalid cache content is ignored when used.
    pub fn from_bytes(b: &[u8; Self::BYTES]) -> ShapeHistory {
        let mut cache = [0u8; 40];
        cache.copy_from_slice(&b[..40]);
        let word = |at: usize| u32::from_ne_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]);
        let mut h = ShapeHistory {
            cache: PairCache::from_bytes(&cache),
            sphere_cache: word(40),
            points: word(44).min(MAX_MANIFOLD_POINTS as u32),
            ..ShapeHistory::default()
        };
        let mut at = 48;
        for p in &mut h.history {
            p.feature = word(at);
            p.tangential = get_vec(&b[at + 8..at + 32]);
            at += 32;
        }
        h.rolling_torque = get_vec(&b[at..at + 24]);
        h
    }
}

fn put_vec(out: &mut [u8], v: DVec3) {
    for (k, x) in v.to_array().into_iter().enumerate() {
        out[8 * k..8 * k + 8].copy_from_slice(&x.to_ne_bytes());
    }
}

fn get_vec(b: &[u8]) -> DVec3 {
    let f = |k: usize| {
        let mut x = [0u8; 8];
        x.copy_from_slice(&b[8 * k..8 * k + 8]);
        f64::from_ne_bytes(x)
    };
    DVec3::new(f(0), f(1), f(2))
}

/// The forces of one contact evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairForce {
    /// Force on A, N (B, or the wall, receives the opposite).
    pub force: DVec3,
    /// Torque on A about its centre of mass, N·m.
    pub torque_a: DVec3,
    /// Torque on B about its centre of mass, N·m (zero for a wall).
    pub torque_b: DVec3,
    /// Overlap, m: of a sphere contact, or the sum of a manifold's point overlaps. Negative
    /// for the release correction of a sphere contact that opened during the step.
    pub overlap: f64,
    /// Contact points (0 for a release correction).
    pub points: u32,
}

/// The cell's per-pair constants of bodies A and B (`None` shape: a sphere); a wall is B
/// with infinite mass.
fn constants(
    params: &PairParams,
    a: (&Body, &BodyProps),
    b: Option<(&Body, &BodyProps)>,
) -> PairConstants {
    let (ra, ja) = crate::neighbour::rolling_props(a.0, a.1);
    match b {
        Some(b) => {
            let (rb, jb) = crate::neighbour::rolling_props(b.0, b.1);
            let d = &params.pair_damping;
            PairConstants::new(&params.law, d, a.1.mass, b.1.mass, ra, rb, ja, jb)
        }
        None => {
            let inf = f64::INFINITY;
            PairConstants::new(
                &params.law,
                &params.wall_damping,
                a.1.mass,
                inf,
                ra,
                inf,
                ja,
                inf,
            )
        }
    }
}

fn rolling_state(c: &PairConstants, torque: DVec3) -> RollingState {
    RollingState {
        torque,
        stiffness: c.rolling_stiffness,
        dashpot: c.rolling_damping,
        radius: c.rolling_radius,
    }
}

/// Contact of spheres A and B ([`PairBody::radius`]). With `advance` the history moves on
/// by one step (a step of the host); without it the force of the current history is
/// returned and the history is unchanged (a host's set-up or a measurement). `None` when
/// they exert no force.
pub fn sphere_sphere(
    params: &PairParams,
    a: &PairBody,
    b: &PairBody,
    history: &mut SphereHistory,
    advance: bool,
) -> Option<PairForce> {
    let (ba, pa) = a.records(None);
    let (bb, pb) = b.records(None);
    let c = constants(params, (&ba, &pa), Some((&bb, &pb)));
    let mut pair = SpherePair {
        i: 0,
        j: 1,
        image: 0.0,
        damping: c.damping,
        effective_mass: c.effective_mass,
        tangential: history.tangential,
        touching: u32::from(history.touching),
    };
    let mut rolling = rolling_state(&c, history.rolling_torque);
    if !params.corrections && advance {
        // Without corrections a contact is either touching (no touch-down scaling) or
        // released at once (no release impulse): the cell's test of apartness, unchanged.
        let d = ba.position - bb.position;
        let reach = ba.radius + bb.radius;
        let dist2 = d.length_squared();
        if dist2 >= reach * reach || dist2 == 0.0 {
            *history = SphereHistory::default();
            return None;
        }
        pair.touching = 1;
    }
    let p = &params.loops;
    let out = forces::with_features!(params.friction, params.rolling, |F, R| {
        if advance {
            forces::sphere_pair::<F, R, true>(&mut pair, &mut rolling, &ba, &bb, p)
        } else {
            forces::sphere_pair::<F, R, false>(&mut pair, &mut rolling, &ba, &bb, p)
        }
    });
    if advance {
        *history = SphereHistory {
            tangential: pair.tangential,
            rolling_torque: rolling.torque,
            touching: pair.touching != 0,
        };
    }
    out.map(|f| PairForce {
        force: f.force,
        torque_a: f.torque_i,
        torque_b: f.torque_j,
        overlap: f.overlap,
        points: u32::from(f.overlap > 0.0),
    })
}

/// Contact of sphere A with a wall (see [`sphere_sphere`] for `advance`).
pub fn sphere_wall(
    params: &PairParams,
    a: &PairBody,
    wall: &PairWall,
    history: &mut SphereHistory,
    advance: bool,
) -> Option<PairForce> {
    let (ba, pa) = a.records(None);
    let c = constants(params, (&ba, &pa), None);
    let w = wall.kernel();
    let mut contact = SphereWallContact {
        particle: 0,
        wall: wall.wall as u32,
        damping: c.damping,
        effective_mass: c.effective_mass,
        tangential: history.tangential,
        touching: u32::from(history.touching),
        rolling: rolling_state(&c, history.rolling_torque),
    };
    if !params.corrections && advance {
        if w.plane.signed_distance(ba.position) >= ba.radius {
            *history = SphereHistory::default();
            return None;
        }
        contact.touching = 1;
    }
    let p = &params.loops;
    let out = forces::with_features!(params.wall_friction, params.rolling, |F, R| {
        if advance {
            forces::sphere_wall::<F, R, true>(&mut contact, &ba, &w, p)
        } else {
            forces::sphere_wall::<F, R, false>(&mut contact, &ba, &w, p)
        }
    });
    if advance {
        *history = SphereHistory {
            tangential: contact.tangential,
            rolling_torque: contact.rolling.torque,
            touching: contact.touching != 0,
        };
    }
    out.map(|f| PairForce {
        force: f.force,
        torque_a: f.torque,
        torque_b: DVec3::ZERO,
        overlap: f.overlap,
        points: u32::from(f.overlap > 0.0),
    })
}

/// Contact of A and B of which at least one is a rounded polyhedron (`shape_a`, `shape_b`;
/// `None` is a sphere of [`PairBody::radius`]): the manifold of the cell's geometry, then the
/// law at each point with its own tangential history (see [`sphere_sphere`] for `advance`).
/// Two spheres are [`sphere_sphere`]'s: here they exert no force.
pub fn shape_pair(
    params: &PairParams,
    a: &PairBody,
    shape_a: Option<&ConvexPolyhedron>,
    b: &PairBody,
    shape_b: Option<&ConvexPolyhedron>,
    history: &mut ShapeHistory,
    advance: bool,
) -> Option<PairForce> {
    let (ba, pa) = a.records(shape_a);
    let (bb, pb) = b.records(shape_b);
    let mut manifold = Manifold::new();
    let mut cache = history.cache;
    let mut sphere_cache = SphereCache::from_bits(history.sphere_cache);
    let d = ba.position - bb.position;
    let reach = ba.radius + bb.radius;
    if d.length_squared() < reach * reach {
        let pose = |body: &PairBody| Pose {
            position: body.position,
            rotation: body.orientation,
        };
        match (shape_a, shape_b) {
            (None, Some(sb)) => {
                let c = polyhedron::sphere_polyhedron_cached(
                    ba.position,
                    ba.radius,
                    sb,
                    &pose(b),
                    &mut sphere_cache,
                );
                if let Some(c) = c {
                    let _ = manifold.push(c);
                }
            }
            (Some(sa), None) => {
                let c = polyhedron::sphere_polyhedron_cached(
                    bb.position,
                    bb.radius,
                    sa,
                    &pose(a),
                    &mut sphere_cache,
                );
                if let Some(mut c) = c {
                    c.normal = -c.normal;
                    let _ = manifold.push(c);
                }
            }
            (Some(sa), Some(sb)) => polyhedron::polyhedron_polyhedron(
                sa,
                &pose(a),
                sb,
                &pose(b),
                params.manifold,
                &mut cache,
                &mut manifold,
            ),
            (None, None) => {}
        }
    }
    let c = constants(params, (&ba, &pa), Some((&bb, &pb)));
    let (sa, sb) = (Side::body(&ba, ba.position), Side::body(&bb, bb.position));
    let out = manifold_law(
        params,
        &manifold,
        history,
        &c,
        (&sa, &sb),
        params.friction,
        params.loops.friction,
        advance,
    );
    if advance {
        history.cache = cache;
        history.sphere_cache = sphere_cache.bits();
    }
    out
}

/// Contact of rounded polyhedron A (`shape`) with a wall (see [`sphere_sphere`] for
/// `advance`).
pub fn shape_wall(
    params: &PairParams,
    a: &PairBody,
    shape: &ConvexPolyhedron,
    wall: &PairWall,
    history: &mut ShapeHistory,
    advance: bool,
) -> Option<PairForce> {
    let (ba, pa) = a.records(Some(shape));
    let w = wall.kernel();
    let mut manifold = Manifold::new();
    // The cell's test: the bounding sphere reaches the plane.
    if w.plane.signed_distance(ba.position) < ba.radius {
        let pose = Pose {
            position: ba.position,
            rotation: a.orientation,
        };
        polyhedron::polyhedron_plane(shape, &pose, &w.plane, params.manifold, &mut manifold);
    }
    let c = constants(params, (&ba, &pa), None);
    let (sa, sw) = (Side::body(&ba, ba.position), Side::wall(&w));
    let friction = params.loops.wall_friction[wall.wall as usize % WALL_COUNT];
    manifold_law(
        params,
        &manifold,
        history,
        &c,
        (&sa, &sw),
        params.wall_friction,
        friction,
        advance,
    )
}

/// The cell's manifold law over `manifold` with the pair's constants, on `history`.
#[allow(clippy::too_many_arguments)]
fn manifold_law(
    params: &PairParams,
    manifold: &Manifold,
    history: &mut ShapeHistory,
    c: &PairConstants,
    (a, b): (&Side, &Side),
    friction_on: bool,
    friction: f64,
    advance: bool,
) -> Option<PairForce> {
    let single = params.manifold == ManifoldMode::SinglePoint;
    let mut points = history.points;
    let mut point_history = history.history;
    let mut rolling = rolling_state(c, history.rolling_torque);
    let mut point_forces = [DVec3::ZERO; MAX_MANIFOLD_POINTS];
    let p = &params.loops;
    let out = forces::with_features!(friction_on, params.rolling, |F, R| {
        if advance {
            forces::manifold_contact::<F, R, true>(
                manifold,
                &mut point_history,
                &mut points,
                single,
                &mut rolling,
                a,
                b,
                c.damping,
                c.effective_mass,
                friction,
                p,
                &mut point_forces,
            )
        } else {
            forces::manifold_contact::<F, R, false>(
                manifold,
                &mut point_history,
                &mut points,
                single,
                &mut rolling,
                a,
                b,
                c.damping,
                c.effective_mass,
                friction,
                p,
                &mut point_forces,
            )
        }
    });
    if advance {
        history.points = points;
        history.history = point_history;
        history.rolling_torque = rolling.torque;
    }
    out.map(|f| PairForce {
        force: f.force,
        torque_a: f.torque_a,
        torque_b: f.torque_b,
        overlap: f.max_overlap,
        points: manifold.len() as u32,
    })
}

#[cfg(all(test, feature = "alloc"))]
mod tests;
