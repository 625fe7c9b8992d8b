//! The contact network as a host reads it: every current contact (particle pair or
//! particle–wall, one entry per contact point of a polyhedral manifold) with its point,
//! normal, overlap and force, re-evaluated from the state without changing it (as the
//! measurements of [`crate::measure`] do), so it costs nothing unless called.

use crate::cell::ShearCell;
use crate::contact::{MAX_MANIFOLD_POINTS, Manifold};
use crate::forces::{self, LoopParams};
use crate::storage::Storage;
use crate::wall::WallId;
use glam::DVec3;

/// What a contact's particle `particle` touches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactPartner {
    /// Another particle (its index, greater than `particle`).
    Particle(usize),
    /// A wall.
    Wall(WallId),
}

/// One contact point between particle `particle` and its partner.
///
/// Sign conventions: `normal` is the unit normal from the partner towards `particle`;
/// `normal_force` and `tangential_force` make up the force the partner exerts **on
/// `particle`** (the partner feels the opposite), so a repulsive contact has
/// `normal_force > 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// The particle (for a pair, the lower index).
    pub particle: usize,
    /// The other particle or the wall.
    pub partner: ContactPartner,
    /// Contact point, m (for a sphere, midway through its overlap; `x` may lie up to half a
    /// skin outside `[0, L_x)`, like the positions the particles carry).
    pub point: DVec3,
    /// Unit normal from the partner towards `particle`.
    pub normal: DVec3,
    /// Overlap along the normal, m (for a multi-point polyhedral contact, this point's share:
    /// the shares sum to the pair's overlap).
    pub overlap: f64,
    /// Normal force on `particle`, N: `force · normal`, positive when the contact pushes
    /// `particle` away from the partner.
    pub normal_force: f64,
    /// Tangential force on `particle`, N: the part of the force normal to `normal`.
    pub tangential_force: DVec3,
}

impl Contact {
    fn new(particle: usize, partner: ContactPartner, point: DVec3, normal: DVec3) -> Self {
        Contact {
            particle,
            partner,
            point,
            normal,
            overlap: 0.0,
            normal_force: 0.0,
            tangential_force: DVec3::ZERO,
        }
    }

    /// The contact with `force` (on `particle`, N) and `overlap` (m).
    fn with_force(mut self, overlap: f64, force: DVec3) -> Self {
        let normal_force = force.dot(self.normal);
        self.overlap = overlap;
        self.normal_force = normal_force;
        self.tangential_force = force - self.normal * normal_force;
        self
    }
}

impl<S: Storage> ShearCell<S> {
    /// Visit every current contact, in the order of the neighbour lists (sphere pairs,
    /// sphere–wall, polyhedral pairs, polyhedron–wall; a polyhedral contact once per point),
    /// with the forces the next force evaluation of the current state gives (the forces the
    /// measurements use). Nothing changes; nothing is allocated.
    pub fn for_each_contact(&self, mut visit: impl FnMut(&Contact)) {
        let bodies = self.bodies();
        let law = self.law();
        let p = LoopParams::new(law, self.time_step(), self.length_x());
        let (friction, wall_friction, rolling) = (
            law.has_friction(),
            law.has_wall_friction(),
            law.has_rolling(),
        );
        let (pairs, rolls) = self.sphere_pairs();
        for (pair, roll) in pairs.iter().zip(rolls) {
            let (i, j) = (pair.i as usize, pair.j as usize);
            let (mut pair_copy, mut roll_copy) = (*pair, *roll);
            let c = forces::with_features!(friction, rolling, |F, R| {
                forces::sphere_pair::<F, R, false>(
                    &mut pair_copy,
                    &mut roll_copy,
                    &bodies[i],
                    &bodies[j],
                    &p,
                )
            });
            let Some(c) = c else { continue };
            let point = bodies[i].position - c.normal * (bodies[i].radius - 0.5 * c.overlap);
            let contact = Contact::new(i, ContactPartner::Particle(j), point, c.normal);
            visit(&contact.with_force(c.overlap, c.force));
        }
        let walls = self.walls();
        for contact in self.sphere_wall_list() {
            let i = contact.particle as usize;
            let mut copy = *contact;
            let wall = &walls[contact.wall as usize];
            let f = forces::with_features!(wall_friction, rolling, |F, R| {
                forces::sphere_wall::<F, R, false>(&mut copy, &bodies[i], wall, &p)
            });
            let (Some(f), Some(id)) = (f, WallId::from_index(contact.wall as usize)) else {
                continue;
            };
            let c = Contact::new(i, ContactPartner::Wall(id), f.point, wall.plane.normal);
            visit(&c.with_force(f.overlap, f.force));
        }
        if self.polyhedra() == 0 {
            return;
        }
        let scene = self.shape_scene();
        let mut manifold = Manifold::new();
        let mut point_forces = [DVec3::ZERO; MAX_MANIFOLD_POINTS];
        for pair in self.shape_pair_list() {
            let (i, j) = (pair.i as usize, pair.j as usize);
            let now = forces::with_features!(friction, rolling, |F, R| {
                forces::shape_pair_now::<F, R>(pair, &scene, &p, &mut manifold, &mut point_forces)
            });
            if now.is_none() {
                continue;
            }
            for (cp, f) in manifold.iter().zip(&point_forces) {
                let c = Contact::new(i, ContactPartner::Particle(j), cp.position, cp.normal);
                visit(&c.with_force(cp.overlap, *f));
            }
        }
        for contact in self.shape_wall_list() {
            let i = contact.particle as usize;
            let Some(id) = WallId::from_index(contact.wall as usize) else {
                continue;
            };
            let now = forces::with_features!(wall_friction, rolling, |F, R| {
                forces::shape_wall_now::<F, R>(
                    contact,
                    &scene,
                    walls,
                    &p,
                    &mut manifold,
                    &mut point_forces,
                )
            });
            if now.is_none() {
                continue;
            }
            for (cp, f) in manifold.iter().zip(&point_forces) {
                let c = Contact::new(i, ContactPartner::Wall(id), cp.position, cp.normal);
                visit(&c.with_force(cp.overlap, *f));
            }
        }
    }

    /// The current contacts into `out` (see [`ShearCell::for_each_contact`]); returns how
    /// many there are. When `out` is shorter than that, only its length is written: call
    /// with an empty slice for the count alone.
    pub fn contacts(&self, out: &mut [Contact]) -> usize {
        let mut count = 0;
        self.for_each_contact(|c| {
            if let Some(slot) = out.get_mut(count) {
                *slot = *c;
            }
            count += 1;
        });
        count
    }
}
