//! The cell's controls and counters: geometry and walls, the imposed velocity gradient, the
//! contact law, the time step, the skin and gravity.

use super::{
    DEFAULT_FRACTION_OF_CONTACT_TIME, STABLE_FRACTION_OF_CONTACT_TIME, ShearCell, StepDiagnostics,
};
use crate::error::{Error, Result, finite, finite_vec, positive};
use crate::law::ContactLaw;
use crate::particle::{Body, SPHERE};
use crate::storage::Storage;
use crate::wall::{Wall, WallControl, WallId};
use glam::{DMat3, DVec3};

impl<S: Storage> ShearCell<S> {
    // ----- geometry and walls ----------------------------------------------------------

    /// Periodic length in `x`, m.
    #[inline]
    pub fn length_x(&self) -> f64 {
        self.state.lx
    }

    /// Distance between the front and back walls, m.
    #[inline]
    pub fn length_y(&self) -> f64 {
        -self.state.walls[WallId::Back as usize].plane.offset
    }

    /// Current height of the bottom wall, m.
    #[inline]
    pub fn bottom_z(&self) -> f64 {
        self.state.walls[WallId::Bottom as usize].plane.offset
    }

    /// Current height of the top wall, m.
    #[inline]
    pub fn top_z(&self) -> f64 {
        -self.state.walls[WallId::Top as usize].plane.offset
    }

    /// Gap between the bottom and top walls, m.
    #[inline]
    pub fn gap(&self) -> f64 {
        self.top_z() - self.bottom_z()
    }

    /// A wall.
    #[inline]
    pub fn wall(&self, id: WallId) -> &Wall {
        &self.state.walls[id as usize]
    }

    /// Set a wall's velocity, m/s. For a load-controlled wall only the tangential part is
    /// used; its normal velocity is integrated.
    pub fn set_wall_velocity(&mut self, id: WallId, velocity: DVec3) -> Result<()> {
        finite_vec(velocity, "wall velocity")?;
        let w = &mut self.state.walls[id as usize];
        if let WallControl::Load { .. } = w.control {
            let n = w.plane.normal;
            let vn = w.velocity.dot(n);
            w.velocity = velocity - n * velocity.dot(n) + n * vn;
        } else {
            w.velocity = velocity;
        }
        w.half_velocity = w.velocity;
        Ok(())
    }

    /// Set how a wall moves along its normal.
    pub fn set_wall_control(&mut self, id: WallId, control: WallControl) -> Result<()> {
        if let WallControl::Load { mass, load } = control {
            positive(mass, "wall mass")?;
            finite(load, "wall load")?;
        }
        self.state.walls[id as usize].control = control;
        Ok(())
    }

    /// Enable or disable a wall (only the front and back walls may be disabled).
    pub fn set_wall_enabled(&mut self, id: WallId, enabled: bool) -> Result<()> {
        if matches!(id, WallId::Bottom | WallId::Top) && !enabled {
            return Err(Error::InvalidState(
                "the bottom and top walls cannot be disabled",
            ));
        }
        self.state.walls[id as usize].enabled = enabled;
        self.state.lists_valid = false;
        Ok(())
    }

    /// Impose a macroscopic velocity gradient `L` (1/s, `L_ij = ∂v_i/∂x_j`, tension-positive
    /// kinematics) on the cell boundaries, as a representative volume under a continuum
    /// host's deformation: every wall becomes kinematic with the velocity `L (x − x_c)` of its
    /// centre `x_c` relative to the cell centre, and the periodic length changes at the rate
    /// `L_xx`. Walls are updated every step as the cell deforms, until
    /// [`ShearCell::release_velocity_gradient`]. The column `∂/∂x` other than `L_xx` cannot be
    /// imposed by walls normal to y and z and must be zero. With `affine`, particle
    /// velocities are also set to the affine field (a start without a velocity shock).
    pub fn impose_velocity_gradient(&mut self, l: DMat3, affine: bool) -> Result<()> {
        if !l.is_finite() {
            return Err(Error::NotFinite("velocity gradient"));
        }
        if l.col(0).y != 0.0 || l.col(0).z != 0.0 {
            return Err(Error::OutOfRange(
                "velocity gradient entry dv_y/dx or dv_z/dx (it must be 0: walls normal to y \
                 and z cannot impose it, only L_xx of the x column)",
            ));
        }
        for id in WallId::ALL {
            self.state.walls[id as usize].control = WallControl::Kinematic;
        }
        self.state.imposed_gradient = Some(l);
        self.apply_gradient_to_walls();
        if affine {
            self.motion_changed();
            let c = self.center();
            let lx = self.state.lx;
            for b in &mut self.buf.bodies[..self.state.n] {
                let mut d = b.position - c;
                d.x -= lx * libm::round(d.x / lx);
                *b = Body::new(b.position, b.radius, l * d, b.angular_velocity);
            }
        }
        Ok(())
    }

    /// Stop imposing a velocity gradient: walls keep their current velocities and control.
    pub fn release_velocity_gradient(&mut self) {
        self.state.imposed_gradient = None;
    }

    /// The imposed velocity gradient, if any.
    pub fn imposed_velocity_gradient(&self) -> Option<DMat3> {
        self.state.imposed_gradient
    }

    /// Centre of the cell, m.
    pub fn center(&self) -> DVec3 {
        DVec3::new(
            0.5 * self.state.lx,
            0.5 * self.length_y(),
            0.5 * (self.bottom_z() + self.top_z()),
        )
    }

    pub(super) fn apply_gradient_to_walls(&mut self) {
        let Some(l) = self.state.imposed_gradient else {
            return;
        };
        let half_h = 0.5 * self.gap();
        let half_y = 0.5 * self.length_y();
        let offsets = [
            (WallId::Bottom, DVec3::new(0.0, 0.0, -half_h)),
            (WallId::Top, DVec3::new(0.0, 0.0, half_h)),
            (WallId::Front, DVec3::new(0.0, -half_y, 0.0)),
            (WallId::Back, DVec3::new(0.0, half_y, 0.0)),
        ];
        for (id, d) in offsets {
            let w = &mut self.state.walls[id as usize];
            w.velocity = l * d;
            w.half_velocity = w.velocity;
        }
    }

    // ----- law and time ----------------------------------------------------------------

    /// The contact law.
    #[inline]
    pub fn law(&self) -> &ContactLaw {
        &self.state.law
    }

    /// Replace the contact law (e.g. switch friction on). Histories of a mechanism that is
    /// switched on or off are erased, so it starts from rest.
    pub fn set_law(&mut self, law: ContactLaw) -> Result<()> {
        law.validate()?;
        let reset_t = law.has_friction() != self.state.law.has_friction();
        let reset_wt = law.has_wall_friction() != self.state.law.has_wall_friction();
        let reset_r = law.has_rolling() != self.state.law.has_rolling();
        self.state.law = law;
        if reset_t {
            for p in &mut self.buf.sphere_pairs[..self.state.n_sphere_pairs] {
                p.tangential = DVec3::ZERO;
            }
            for p in &mut self.buf.shape_pairs[..self.state.n_shape_pairs] {
                for h in &mut p.history {
                    h.tangential = DVec3::ZERO;
                }
            }
        }
        if reset_wt {
            for c in &mut self.buf.sphere_walls[..self.state.n_sphere_walls] {
                c.tangential = DVec3::ZERO;
            }
            for c in &mut self.buf.shape_walls[..self.state.n_shape_walls] {
                for h in &mut c.history {
                    h.tangential = DVec3::ZERO;
                }
            }
        }
        if reset_r {
            for r in &mut self.buf.rolling[..self.state.n_sphere_pairs] {
                r.torque = DVec3::ZERO;
            }
            for c in &mut self.buf.sphere_walls[..self.state.n_sphere_walls] {
                c.rolling.torque = DVec3::ZERO;
            }
            for p in &mut self.buf.shape_pairs[..self.state.n_shape_pairs] {
                p.rolling.torque = DVec3::ZERO;
            }
            for c in &mut self.buf.shape_walls[..self.state.n_shape_walls] {
                c.rolling.torque = DVec3::ZERO;
            }
        }
        // Pair constants depend on the law: rebuild at the next step.
        self.state.lists_valid = false;
        if self.state.auto_dt && self.state.n > 0 {
            self.state.dt = DEFAULT_FRACTION_OF_CONTACT_TIME * self.contact_time();
            self.motion_changed();
        }
        Ok(())
    }

    /// The undamped duration of the shortest contact, s: `π √(m_eff / k_n)` for the two
    /// lightest particles (`m_eff = m_min / 2`). Infinite when empty.
    pub fn contact_time(&self) -> f64 {
        if self.state.n == 0 {
            return f64::INFINITY;
        }
        core::f64::consts::PI
            * libm::sqrt(0.5 * self.state.min_mass / self.state.law.normal_stiffness)
    }

    /// Largest accepted time step, s ([`STABLE_FRACTION_OF_CONTACT_TIME`] of
    /// [`ShearCell::contact_time`]).
    pub fn stable_time_step(&self) -> f64 {
        STABLE_FRACTION_OF_CONTACT_TIME * self.contact_time()
    }

    /// Current time step, s.
    #[inline]
    pub fn time_step(&self) -> f64 {
        self.state.dt
    }

    /// Set the time step, s. Refused (and unchanged) when not finite, not positive or above
    /// [`ShearCell::stable_time_step`].
    pub fn set_time_step(&mut self, dt: f64) -> Result<()> {
        positive(dt, "time step")?;
        let limit = self.stable_time_step();
        if dt > limit {
            return Err(Error::UnstableTimeStep {
                requested: dt,
                limit,
            });
        }
        self.state.dt = dt;
        self.state.auto_dt = false;
        self.motion_changed();
        Ok(())
    }

    /// Switch the automatic time step back on (after [`ShearCell::set_time_step`]): the
    /// time step becomes [`DEFAULT_FRACTION_OF_CONTACT_TIME`] of
    /// [`ShearCell::contact_time`] now (unset for an empty cell) and follows the particles
    /// added or removed and the law set from then on, as for a cell created with time step 0.
    pub fn set_automatic_time_step(&mut self) {
        self.state.auto_dt = true;
        self.state.dt = if self.state.n == 0 {
            0.0
        } else {
            DEFAULT_FRACTION_OF_CONTACT_TIME * self.contact_time()
        };
        self.motion_changed();
    }

    /// Whether the time step is chosen automatically (see
    /// [`ShearCell::set_automatic_time_step`]).
    pub fn automatic_time_step(&self) -> bool {
        self.state.auto_dt
    }

    /// Simulated time, s.
    #[inline]
    pub fn time(&self) -> f64 {
        self.state.time
    }

    /// Steps taken.
    #[inline]
    pub fn steps(&self) -> u64 {
        self.state.steps
    }

    /// Neighbour-list builds so far.
    #[inline]
    pub fn neighbour_builds(&self) -> u64 {
        self.state.builds
    }

    /// Neighbour builds since creation whose pair search ran on the host's threads (the
    /// others ran serially: no pool, a small cell, or a chunk overflowing its share of the
    /// pair lists). A test and benchmark hook (feature `internals`).
    #[cfg(feature = "internals")]
    pub fn parallel_neighbour_searches(&self) -> u64 {
        self.parallel_searches
    }

    /// The gap certificates of the polyhedron pairs, as `(i, j, image, left)` for each pair
    /// certified apart: `left` (m) is the gap still proven now, the certificate less the
    /// motion of its two particles since it was issued (the pair is skipped while it is
    /// positive). A test hook (feature `internals`).
    #[cfg(feature = "internals")]
    pub fn gap_certificates(&self) -> impl Iterator<Item = (usize, usize, f64, f64)> + '_ {
        let travel = &self.buf.travel;
        self.buf.shape_pairs[..self.state.n_shape_pairs]
            .iter()
            .filter(|p| p.gap_threshold > 0.0)
            .map(move |p| {
                let (i, j) = (p.i as usize, p.j as usize);
                (i, j, p.image, p.gap_threshold - travel[i] - travel[j])
            })
    }

    /// Every polyhedral pair entry that touched at its last evaluation: (i, j, image of j
    /// along x). For diagnostics (outside the supported API).
    #[cfg(feature = "internals")]
    pub fn touching_shape_pairs(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        self.buf.shape_pairs[..self.state.n_shape_pairs]
            .iter()
            .filter(|p| p.points > 0)
            .map(|p| (p.i as usize, p.j as usize, p.image))
    }

    /// Entries in the sphere-pair neighbour list.
    #[inline]
    pub fn sphere_pair_count(&self) -> usize {
        self.state.n_sphere_pairs
    }

    /// Entries in the polyhedron-pair neighbour list, and how many of them touch (by the last
    /// step's manifold): (polyhedron–polyhedron, sphere–polyhedron) each as (entries, touching).
    pub fn shape_pair_counts(&self) -> ((usize, usize), (usize, usize)) {
        let mut pp = (0, 0);
        let mut sp = (0, 0);
        for p in &self.buf.shape_pairs[..self.state.n_shape_pairs] {
            let both = self.buf.props[p.i as usize].shape != SPHERE
                && self.buf.props[p.j as usize].shape != SPHERE;
            let t = if both { &mut pp } else { &mut sp };
            t.0 += 1;
            t.1 += usize::from(p.points > 0);
        }
        (pp, sp)
    }

    /// Neighbour-list skin, m.
    #[inline]
    pub fn skin(&self) -> f64 {
        self.state.skin
    }

    /// Set the neighbour-list skin, m (> 0); the lists are rebuilt at the next step.
    pub fn set_skin(&mut self, skin: f64) -> Result<()> {
        positive(skin, "skin")?;
        self.state.skin = skin;
        self.state.lists_valid = false;
        Ok(())
    }

    /// What the last step saw.
    #[inline]
    pub fn diagnostics(&self) -> &StepDiagnostics {
        &self.state.last
    }

    /// Body force per unit mass, m/s².
    #[inline]
    pub fn gravity(&self) -> DVec3 {
        self.state.gravity
    }

    /// Set the body force per unit mass, m/s².
    pub fn set_gravity(&mut self, g: DVec3) -> Result<()> {
        self.state.gravity = finite_vec(g, "gravity")?;
        self.motion_changed();
        Ok(())
    }

    /// The admissible overlap, m: [`ShearCell::admissible_overlap_fraction`] of the contact
    /// scale (the smallest sphere radius or polyhedron inscribed radius of the cell, see
    /// [`crate::shape::polyhedron::ConvexPolyhedron::inscribed_radius`]; infinite for an
    /// empty cell). A step that could take any contact's overlap beyond it is refused with
    /// [`Error::NumericalInstability`] before anything changes: the overlap of a contact grows
    /// in one step by at most the motion of its two bodies, which the step bounds first
    /// (translation and, for a polyhedron, rotation times its bounding radius).
    pub fn admissible_overlap(&self) -> f64 {
        self.overlap_fraction * self.contact_scale
    }

    /// The admissible overlap as a fraction of the contact scale (default
    /// [`super::DEFAULT_ADMISSIBLE_OVERLAP`]).
    pub fn admissible_overlap_fraction(&self) -> f64 {
        self.overlap_fraction
    }

    /// Set the admissible overlap as a fraction of the contact scale: any positive value,
    /// `f64::INFINITY` to switch the check off (a host that creates deep overlaps on
    /// purpose). A setting of the cell, like its capacity: snapshots do not carry it.
    pub fn set_admissible_overlap(&mut self, fraction: f64) -> Result<()> {
        if fraction.is_nan() || fraction <= 0.0 {
            return Err(Error::OutOfRange(
                "admissible overlap fraction (must be positive; infinity switches the check off)",
            ));
        }
        self.overlap_fraction = fraction;
        Ok(())
    }
}
