//! Particles bound to the shearing walls: rough platens made of the sample's own first layer.
//!
//! Flat walls shear a dense sample badly: the layer next to a wall rolls and slides on it, and
//! the interior hardly deforms (docs/reproduction.md, "Where the shear goes"). Laboratory
//! simple-shear cells use rough platens instead. [`ShearCell::bind_to_walls`] makes the
//! particles touching the top or bottom wall part of that wall: from then on each moves with
//! its wall's velocity and does not rotate, contact forces do not accelerate it (its inverse
//! mass and inverse inertia are zero; its mass stays, so a contact's effective mass and the
//! stable time step are unchanged), and the forces the other particles exert on it act on
//! the wall, so the wall stresses and the bottom wall's load control see them.
//!
//! A bound particle is stored as such (zero inverse mass and inertia), so snapshots keep it;
//! the count is derived. Each step pays one pass over the particles only when some are
//! bound.

use super::ShearCell;
use crate::error::{Result, non_negative};
use crate::particle::{BodyProps, SPHERE};
use crate::storage::Storage;
use crate::wall::WallId;
use glam::DVec3;

impl BodyProps {
    /// Whether the particle is bound to a wall (see [`ShearCell::bind_to_walls`]).
    #[inline]
    pub fn is_bound(&self) -> bool {
        self.inv_mass == 0.0
    }
}

impl<S: Storage> ShearCell<S> {
    /// Bind to the top or bottom wall every free particle whose surface is within `within`
    /// (m, ≥ 0; 0 binds the particles touching a wall) of that wall's plane; a particle near
    /// both goes to the nearer. A bound particle takes its wall's velocity, stops rotating and
    /// from then on moves with the wall; the forces on it act on the wall (see the module
    /// documentation). Returns how many particles were bound by this call. A negative or
    /// non-finite `within` is refused with the cell unchanged. Velocities a host later sets
    /// on a bound particle are replaced by its wall's at the next step.
    pub fn bind_to_walls(&mut self, within: f64) -> Result<usize> {
        non_negative(within, "bind_to_walls: within")?;
        let n = self.state.n;
        let walls = [WallId::Bottom, WallId::Top].map(|id| self.state.walls[id as usize]);
        let mut bound = 0;
        for i in 0..n {
            if self.buf.props[i].is_bound() {
                continue;
            }
            let clearance = walls.map(|w| self.clearance(i, &w.plane));
            let k = usize::from(clearance[1] < clearance[0]);
            // NaN clearance (a bad state) binds nothing.
            if clearance[k].partial_cmp(&within) == Some(core::cmp::Ordering::Greater)
                || clearance[k].is_nan()
            {
                continue;
            }
            let props = &mut self.buf.props[i];
            props.inv_mass = 0.0;
            props.inv_inertia = DVec3::ZERO;
            let body = &mut self.buf.bodies[i];
            body.velocity = walls[k].velocity;
            body.half_velocity = walls[k].velocity;
            body.angular_velocity = DVec3::ZERO;
            body.half_angular_velocity = DVec3::ZERO;
            bound += 1;
        }
        self.bound += bound;
        if bound > 0 {
            self.motion_changed();
        }
        Ok(bound)
    }

    /// Bind the layer touching each shearing wall: [`ShearCell::bind_to_walls`] with a tenth
    /// of the smallest particle radius (bounding radius for a polyhedron) as the distance,
    /// the rough platens of `shearcell run --rough-walls`. Returns how many were bound.
    pub fn bind_wall_layer(&mut self) -> Result<usize> {
        if self.state.n == 0 {
            return Ok(0);
        }
        self.bind_to_walls(0.1 * self.state.min_radius)
    }

    /// Particles bound to the walls.
    pub fn bound_count(&self) -> usize {
        self.bound
    }

    /// Count the bound particles (after a restore or a removal).
    pub(crate) fn count_bound(&self) -> usize {
        let n = self.state.n;
        self.buf.props[..n].iter().filter(|p| p.is_bound()).count()
    }

    /// Distance from particle `i`'s surface to `plane` (negative when it overlaps), m.
    fn clearance(&self, i: usize, plane: &crate::contact::Plane) -> f64 {
        let b = &self.buf.bodies[i];
        let shape = self.buf.props[i].shape;
        let poly = (shape != SPHERE)
            .then(|| {
                self.buf
                    .shapes
                    .get(shape as usize - 1)
                    .and_then(Option::as_ref)
            })
            .flatten();
        match poly {
            Some(poly) => {
                let q = self.buf.orientations[i];
                let lowest = poly
                    .vertices()
                    .iter()
                    .map(|&v| plane.signed_distance(b.position + q * v))
                    .fold(f64::INFINITY, f64::min);
                lowest - poly.rounding()
            }
            None => plane.signed_distance(b.position) - b.radius,
        }
    }

    /// Mid-height of the gap: a bound particle above it belongs to the top wall, below it to
    /// the bottom wall (each is bound to the nearer one).
    #[inline]
    fn mid_height(&self) -> f64 {
        0.5 * (self.bottom_z() + self.top_z())
    }

    /// Give every bound particle its wall's velocity for this step (after the walls' drift,
    /// before the particles'): the drift then moves it exactly with the wall. The half kick
    /// adds gravity even at zero inverse mass, so that is taken off first.
    pub(crate) fn follow_walls(&mut self) {
        if self.bound == 0 {
            return;
        }
        let mid = self.mid_height();
        let lead = self.state.gravity * (0.5 * self.state.dt);
        let v = [WallId::Bottom, WallId::Top]
            .map(|w| self.state.walls[w as usize].half_velocity - lead);
        let n = self.state.n;
        for (body, props) in self.buf.bodies[..n].iter_mut().zip(&self.buf.props[..n]) {
            if props.is_bound() {
                let v = v[usize::from(body.position.z > mid)];
                body.velocity = v;
                body.half_velocity = v;
                body.angular_velocity = DVec3::ZERO;
                body.half_angular_velocity = DVec3::ZERO;
            }
        }
    }

    /// Add the forces on the bound particles to their walls (after the force phase, before
    /// the walls' second half kick), in particle order.
    pub(crate) fn transfer_bound_forces(&mut self) {
        if self.bound == 0 {
            return;
        }
        let mid = self.mid_height();
        let n = self.state.n;
        let b = &self.buf;
        let walls = &mut self.state.walls;
        for ((body, props), w) in b.bodies[..n]
            .iter()
            .zip(&b.props[..n])
            .zip(&b.wrenches[..n])
        {
            if props.is_bound() {
                let wall = if body.position.z > mid {
                    WallId::Top
                } else {
                    WallId::Bottom
                };
                walls[wall as usize].force += w.force;
            }
        }
    }
}
