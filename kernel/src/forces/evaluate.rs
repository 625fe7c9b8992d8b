//! A polyhedral contact re-evaluated from the state without changing it: its manifold and
//! the force of each of its points, as the next force evaluation gives them. The one routine
//! behind what reads contacts between steps: the measurements (Love sums, fabric) and the
//! contact query.

use super::{
    LoopParams, ShapeScene, Side, manifold_contact, shape_pair_contact, shape_wall_manifold,
};
use crate::contact::{MAX_MANIFOLD_POINTS, Manifold};
use crate::neighbour::{ShapePair, ShapeWallContact};
use crate::wall::{WALL_COUNT, Wall};
use glam::DVec3;

/// The two sides of a contact evaluated now (their centres are the lever arms' origins; B's
/// at the periodic image the pair uses).
pub(crate) struct Evaluated {
    /// Particle A (or the particle of a wall contact).
    pub a: Side,
    /// Particle B at its image, or the wall.
    pub b: Side,
}

/// The manifold of `pair` into `manifold` and its point forces into `point_forces`; `None`
/// when the pair does not touch. `FRICTION` and `ROLLING` as in the force loops.
#[inline]
pub(crate) fn shape_pair_now<const FRICTION: bool, const ROLLING: bool>(
    pair: &ShapePair,
    scene: &ShapeScene<'_>,
    p: &LoopParams,
    manifold: &mut Manifold,
    point_forces: &mut [DVec3; MAX_MANIFOLD_POINTS],
) -> Option<Evaluated> {
    // The pair's warm-start cache moves on when the manifold is computed: work on a copy.
    let mut copy = *pair;
    shape_pair_contact::<FRICTION, ROLLING, false>(&mut copy, scene, p, manifold, point_forces)?;
    let (bi, bj) = (
        &scene.bodies[pair.i as usize],
        &scene.bodies[pair.j as usize],
    );
    let xj = DVec3::new(
        bj.position.x + pair.image * p.lx,
        bj.position.y,
        bj.position.z,
    );
    Some(Evaluated {
        a: Side::body(bi, bi.position),
        b: Side::body(bj, xj),
    })
}

/// The same for the polyhedron–wall contact `contact` (`FRICTION`: wall friction).
#[inline]
pub(crate) fn shape_wall_now<const FRICTION: bool, const ROLLING: bool>(
    contact: &ShapeWallContact,
    scene: &ShapeScene<'_>,
    walls: &[Wall; WALL_COUNT],
    p: &LoopParams,
    manifold: &mut Manifold,
    point_forces: &mut [DVec3; MAX_MANIFOLD_POINTS],
) -> Option<Evaluated> {
    let mut copy = *contact;
    let i = contact.particle as usize;
    let wall = &walls[contact.wall as usize];
    let body = &scene.bodies[i];
    shape_wall_manifold(
        body,
        scene.props[i].shape,
        scene.orientations[i],
        scene.shapes,
        wall,
        scene.mode,
        manifold,
    );
    let (a, b) = (Side::body(body, body.position), Side::wall(wall));
    manifold_contact::<FRICTION, ROLLING, false>(
        manifold,
        &mut copy.history,
        &mut copy.points,
        scene.mode == crate::contact::ManifoldMode::SinglePoint,
        &mut copy.rolling,
        &a,
        &b,
        contact.damping,
        contact.effective_mass,
        p.wall_friction[contact.wall as usize],
        p,
        point_forces,
    )?;
    Some(Evaluated { a, b })
}
