//! The cell's particles and shapes: adding, reordering, clearing and reading them.

use super::{Buffers, DEFAULT_FRACTION_OF_CONTACT_TIME, ShearCell};
use crate::contact::ManifoldMode;
use crate::error::{Error, Result, finite_vec, positive};
use crate::neighbour::{self, ShapePair, ShapeWallContact, SpherePair, SphereWallContact};
use crate::particle::{Body, BodyProps, PolyhedronDef, SPHERE, SphereDef, Wrench};
use crate::shape;
use crate::shape::polyhedron::ConvexPolyhedron;
use crate::storage::{Capacity, Storage};
use glam::{DQuat, DVec3};

impl<S: Storage> ShearCell<S> {
    /// Add a sphere; returns its index. Fails when the cell is full or the definition is
    /// invalid (the cell is then unchanged).
    pub fn add_sphere(&mut self, def: &SphereDef) -> Result<usize> {
        finite_vec(def.position, "sphere position")?;
        positive(def.radius, "sphere radius")?;
        positive(def.density, "sphere density")?;
        finite_vec(def.velocity, "sphere velocity")?;
        finite_vec(def.angular_velocity, "sphere angular velocity")?;
        self.check_inside(def.position)?;
        if self.state.n == self.buf.bodies.len() {
            return Err(Error::CapacityExceeded("particles"));
        }
        let volume = shape::sphere::volume(def.radius);
        let mass = def.density * volume;
        let inertia = shape::sphere::moment_of_inertia(mass, def.radius);
        if !(mass.is_finite() && mass > 0.0 && inertia > 0.0 && inertia.is_finite()) {
            return Err(Error::OutOfRange(
                "sphere mass (radius and density give no finite mass)",
            ));
        }
        let i = self.state.n;
        let mut position = def.position;
        position.x = neighbour::wrap_x(position.x, self.state.lx);
        self.buf.bodies[i] = Body::new(position, def.radius, def.velocity, def.angular_velocity);
        self.buf.props[i] = BodyProps {
            mass,
            inv_mass: 1.0 / mass,
            volume,
            inertia: DVec3::splat(inertia),
            inv_inertia: DVec3::splat(1.0 / inertia),
            shape: SPHERE,
        };
        self.buf.orientations[i] = DQuat::IDENTITY;
        self.buf.wrenches[i] = Wrench::default();
        self.buf.reference_positions[i] = position;
        self.buf.travel[i] = 0.0;
        self.state.n += 1;
        self.state.max_radius = self.state.max_radius.max(def.radius);
        self.state.min_radius = self.state.min_radius.min(def.radius);
        self.contact_scale = self.contact_scale.min(def.radius);
        self.motion_changed();
        self.state.min_mass = self.state.min_mass.min(mass);
        self.state.lists_valid = false;
        if self.state.auto_dt {
            self.state.dt = DEFAULT_FRACTION_OF_CONTACT_TIME * self.contact_time();
        }
        Ok(i)
    }

    /// Renumber the particles in spatial order (bins of the neighbour cut-off, `z` slowest,
    /// then `y`, then `x`) so that neighbours sit close in memory: the contact loop then
    /// hits the cache far more often. Allowed only before the first step (particle indices
    /// change; nothing else does). Sorting is in place and allocation-free.
    pub fn reorder_for_locality(&mut self) -> Result<()> {
        if self.state.steps != 0 {
            return Err(Error::InvalidState(
                "particles can only be reordered before the first step",
            ));
        }
        let n = self.state.n;
        if n < 2 {
            return Ok(());
        }
        let bin = (2.0 * self.state.max_radius + self.state.skin).max(f64::MIN_POSITIVE);
        let (mut y0, mut z0) = (f64::MAX, f64::MAX);
        for b in &self.buf.bodies[..n] {
            y0 = y0.min(b.position.y);
            z0 = z0.min(b.position.z);
        }
        let lx = self.state.lx;
        let key = |b: &Body| -> u64 {
            let ix = (neighbour::wrap_x(b.position.x, lx) / bin) as u64;
            let iy = ((b.position.y - y0) / bin) as u64;
            let iz = ((b.position.z - z0) / bin) as u64;
            (iz.min(0x1F_FFFF) << 42) | (iy.min(0x1F_FFFF) << 21) | ix.min(0x1F_FFFF)
        };
        // Heapsort over the parallel per-particle arrays.
        let buf = &mut self.buf;
        let swap = |buf: &mut Buffers<S>, a: usize, b: usize| {
            buf.bodies.swap(a, b);
            buf.props.swap(a, b);
            buf.orientations.swap(a, b);
            buf.wrenches.swap(a, b);
            buf.reference_positions.swap(a, b);
            buf.travel.swap(a, b);
        };
        let sift_down = |buf: &mut Buffers<S>, mut root: usize, end: usize| loop {
            let mut child = 2 * root + 1;
            if child >= end {
                break;
            }
            if child + 1 < end && key(&buf.bodies[child]) < key(&buf.bodies[child + 1]) {
                child += 1;
            }
            if key(&buf.bodies[root]) < key(&buf.bodies[child]) {
                swap(buf, root, child);
                root = child;
            } else {
                break;
            }
        };
        for start in (0..n / 2).rev() {
            sift_down(buf, start, n);
        }
        for end in (1..n).rev() {
            swap(buf, 0, end);
            sift_down(buf, 0, end);
        }
        self.state.lists_valid = false;
        self.motion_changed();
        self.state.n_sphere_pairs = 0;
        self.state.n_sphere_walls = 0;
        self.state.n_shape_pairs = 0;
        self.state.n_shape_walls = 0;
        Ok(())
    }

    /// Add a rounded polyhedron to the shape table; returns its shape id (≥ 1; 0 is the
    /// sphere). Fails when the table is full.
    pub fn add_shape(&mut self, shape: ConvexPolyhedron) -> Result<u32> {
        let slot = self
            .buf
            .shapes
            .iter()
            .position(Option::is_none)
            .ok_or(Error::CapacityExceeded("shapes"))?;
        self.buf.shapes[slot] = Some(shape);
        Ok(slot as u32 + 1)
    }

    /// Remove shape `id` from the table if no particle uses it; returns whether it was
    /// removed.
    pub fn remove_shape(&mut self, id: u32) -> bool {
        if id == SPHERE || self.buf.props[..self.state.n].iter().any(|p| p.shape == id) {
            return false;
        }
        match self.buf.shapes.get_mut(id as usize - 1) {
            Some(slot) if slot.is_some() => {
                *slot = None;
                true
            }
            _ => false,
        }
    }

    /// The polyhedron of shape id `id` (≥ 1).
    pub fn shape(&self, id: u32) -> Option<&ConvexPolyhedron> {
        if id == SPHERE {
            return None;
        }
        self.buf
            .shapes
            .get(id as usize - 1)
            .and_then(Option::as_ref)
    }

    /// The shape table (`None` for free slots; shape id = index + 1).
    pub fn shapes(&self) -> &[Option<ConvexPolyhedron>] {
        &self.buf.shapes
    }

    /// Add a rounded polyhedron of a registered shape; returns its particle index. Fails with
    /// the cell unchanged when it is full or the definition is invalid.
    pub fn add_polyhedron(&mut self, def: &PolyhedronDef) -> Result<usize> {
        finite_vec(def.position, "polyhedron position")?;
        positive(def.density, "polyhedron density")?;
        finite_vec(def.velocity, "polyhedron velocity")?;
        finite_vec(def.angular_velocity, "polyhedron angular velocity")?;
        if !def.orientation.is_finite() || def.orientation.length_squared() == 0.0 {
            return Err(Error::NotFinite("polyhedron orientation"));
        }
        let shape = self
            .shape(def.shape)
            .ok_or(Error::NoSuchObject("shape id"))?;
        if self.shape_pairs_capacity() == 0 {
            return Err(Error::CapacityExceeded(
                "polyhedron pairs (this cell has none)",
            ));
        }
        self.check_inside(def.position)?;
        if self.state.n == self.buf.bodies.len() {
            return Err(Error::CapacityExceeded("particles"));
        }
        let volume = shape.volume();
        let mass = shape.mass(def.density);
        let mut inertia = shape.principal_inertia(def.density);
        let radius = shape.bounding_radius();
        let inscribed = shape.inscribed_radius();
        let mean = inertia.element_sum() / 3.0;
        if (inertia - DVec3::splat(mean)).abs().max_element() <= 1e-9 * mean {
            // Regular shapes are isotropic: make it exact so rotation takes the fixed-axis path.
            inertia = DVec3::splat(mean);
        }
        if !(mass.is_finite() && mass > 0.0 && inertia.min_element() > 0.0) {
            return Err(Error::OutOfRange(
                "polyhedron mass (density and shape give no finite mass)",
            ));
        }
        let i = self.state.n;
        let mut position = def.position;
        position.x = neighbour::wrap_x(position.x, self.state.lx);
        self.buf.bodies[i] = Body::new(position, radius, def.velocity, def.angular_velocity);
        self.buf.props[i] = BodyProps {
            mass,
            inv_mass: 1.0 / mass,
            volume,
            inertia,
            inv_inertia: DVec3::ONE / inertia,
            shape: def.shape,
        };
        self.buf.orientations[i] = def.orientation.normalize();
        self.buf.wrenches[i] = Wrench::default();
        self.buf.reference_positions[i] = position;
        self.buf.travel[i] = 0.0;
        self.state.n += 1;
        self.state.n_polyhedra += 1;
        self.state.max_radius = self.state.max_radius.max(radius);
        self.state.min_radius = self.state.min_radius.min(radius);
        self.contact_scale = self.contact_scale.min(inscribed);
        self.motion_changed();
        // Contacts at a vertex act with a lever arm: the lightest "mass" a contact sees is
        // 1 / (1/m + R²/I_min).
        let rotational = 1.0 / (1.0 / mass + radius * radius / inertia.min_element());
        self.state.min_mass = self.state.min_mass.min(rotational);
        self.state.lists_valid = false;
        if self.state.auto_dt {
            self.state.dt = DEFAULT_FRACTION_OF_CONTACT_TIME * self.contact_time();
        }
        Ok(i)
    }

    fn shape_pairs_capacity(&self) -> usize {
        self.buf.shape_pairs.len()
    }

    /// Number of polyhedra among the particles.
    pub fn polyhedra(&self) -> usize {
        self.state.n_polyhedra
    }

    /// How polyhedral contacts are represented.
    pub fn manifold_mode(&self) -> ManifoldMode {
        self.state.manifold
    }

    /// Choose how polyhedral contacts are represented (tangential histories are erased).
    pub fn set_manifold_mode(&mut self, mode: ManifoldMode) {
        if mode != self.state.manifold {
            for p in &mut self.buf.shape_pairs[..self.state.n_shape_pairs] {
                p.points = 0;
                p.history = Default::default();
            }
            for c in &mut self.buf.shape_walls[..self.state.n_shape_walls] {
                c.points = 0;
                c.history = Default::default();
            }
        }
        self.state.manifold = mode;
    }

    /// Remove every particle (time, walls and law are kept).
    pub fn clear(&mut self) {
        self.state.n = 0;
        self.state.n_sphere_pairs = 0;
        self.state.n_sphere_walls = 0;
        self.state.n_shape_pairs = 0;
        self.state.n_shape_walls = 0;
        self.state.n_polyhedra = 0;
        self.state.max_radius = 0.0;
        self.state.min_radius = f64::INFINITY;
        self.state.min_mass = f64::INFINITY;
        self.state.lists_valid = false;
        self.contact_scale = f64::INFINITY;
        self.bound = 0;
        self.motion_changed();
    }

    fn check_inside(&self, p: DVec3) -> Result<()> {
        for w in &self.state.walls {
            if w.enabled && w.plane.signed_distance(p) < 0.0 {
                return Err(Error::OutOfRange("particle position (outside the walls)"));
            }
        }
        Ok(())
    }

    /// Number of particles.
    #[inline]
    pub fn len(&self) -> usize {
        self.state.n
    }

    /// Whether the cell has no particles.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.state.n == 0
    }

    /// The capacities of this cell.
    pub fn capacity(&self) -> Capacity {
        // Validated at creation.
        self.buf.capacity().unwrap_or(Capacity::spheres(0))
    }

    /// Kinematic records of all particles (positions may lie up to half a skin outside
    /// `[0, L_x)`; use [`ShearCell::position`] for wrapped values).
    #[inline]
    pub fn bodies(&self) -> &[Body] {
        &self.buf.bodies[..self.state.n]
    }

    /// Mass properties of all particles.
    #[inline]
    pub fn props(&self) -> &[BodyProps] {
        &self.buf.props[..self.state.n]
    }

    /// Orientations (body to world) of all particles.
    #[inline]
    pub fn orientations(&self) -> &[DQuat] {
        &self.buf.orientations[..self.state.n]
    }

    /// Position of particle `i` with `x` wrapped into `[0, L_x)`, m.
    pub fn position(&self, i: usize) -> Result<DVec3> {
        let b = self.body(i)?;
        Ok(DVec3::new(
            neighbour::wrap_x(b.position.x, self.state.lx),
            b.position.y,
            b.position.z,
        ))
    }

    /// Kinematic record of particle `i`.
    pub fn body(&self, i: usize) -> Result<&Body> {
        self.buf.bodies[..self.state.n]
            .get(i)
            .ok_or(Error::NoSuchObject("particle index"))
    }

    /// Set the velocity and angular velocity of particle `i`.
    pub fn set_velocity(
        &mut self,
        i: usize,
        velocity: DVec3,
        angular_velocity: DVec3,
    ) -> Result<()> {
        finite_vec(velocity, "velocity")?;
        finite_vec(angular_velocity, "angular velocity")?;
        let b = self.buf.bodies[..self.state.n]
            .get_mut(i)
            .ok_or(Error::NoSuchObject("particle index"))?;
        *b = Body::new(b.position, b.radius, velocity, angular_velocity);
        self.motion_changed();
        Ok(())
    }

    /// Add `dv` to the velocity of every particle (e.g. the initial upward velocity).
    pub fn add_velocity_to_all(&mut self, dv: DVec3) -> Result<()> {
        finite_vec(dv, "velocity increment")?;
        for b in &mut self.buf.bodies[..self.state.n] {
            b.velocity += dv;
            b.half_velocity = b.velocity;
        }
        self.motion_changed();
        Ok(())
    }

    /// Move particle `i` to `position` (m; `x` is wrapped into `[0, L_x)`), keeping its
    /// velocities. Refused (cell unchanged) for an unknown index, a non-finite position or
    /// one outside the walls. Its contacts start afresh: their histories are erased, and the
    /// neighbour lists are rebuilt at the next step (the other contacts keep theirs).
    pub fn set_position(&mut self, i: usize, position: DVec3) -> Result<()> {
        finite_vec(position, "particle position")?;
        self.body(i)?;
        self.check_inside(position)?;
        self.buf.bodies[i].position = DVec3::new(
            neighbour::wrap_x(position.x, self.state.lx),
            position.y,
            position.z,
        );
        self.forget_contacts_of(i, false);
        Ok(())
    }

    /// Turn particle `i` to `orientation` (body to world; normalised here). Refused (cell
    /// unchanged) for an unknown index or a quaternion that is not finite or is zero
    /// (`OutOfRange`). The
    /// contacts of a polyhedron start afresh as for [`ShearCell::set_position`]; a sphere's
    /// contacts do not depend on its orientation and keep their histories.
    pub fn set_orientation(&mut self, i: usize, orientation: DQuat) -> Result<()> {
        if !orientation.is_finite() {
            return Err(Error::NotFinite("particle orientation"));
        }
        if orientation.length_squared() == 0.0 {
            return Err(Error::OutOfRange(
                "particle orientation (a zero quaternion)",
            ));
        }
        self.body(i)?;
        self.buf.orientations[i] = orientation.normalize();
        if self.buf.props[i].shape != SPHERE {
            self.forget_contacts_of(i, false);
        } else {
            self.motion_changed();
        }
        Ok(())
    }

    /// Remove particle `i`: the particles after it move down one index (their order is
    /// kept), its contacts go, the others keep their histories, and the neighbour lists are
    /// rebuilt at the next step. The radius range, the smallest contact mass, the contact
    /// scale and an automatic time step follow the remaining particles.
    pub fn remove_particle(&mut self, i: usize) -> Result<()> {
        self.body(i)?;
        let n = self.state.n;
        let b = &mut self.buf;
        b.bodies[i..n].rotate_left(1);
        b.props[i..n].rotate_left(1);
        b.orientations[i..n].rotate_left(1);
        b.wrenches[i..n].rotate_left(1);
        b.reference_positions[i..n].rotate_left(1);
        // The lists are cleaned while `i` still names the removed particle.
        self.state.n = n - 1;
        self.forget_contacts_of(i, true);
        let n = self.state.n;
        let (mut max_radius, mut min_radius, mut min_mass) = (0.0f64, f64::INFINITY, f64::INFINITY);
        let mut polyhedra = 0;
        for (p, body) in self.buf.props[..n].iter().zip(&self.buf.bodies[..n]) {
            max_radius = max_radius.max(body.radius);
            min_radius = min_radius.min(body.radius);
            let mass = if p.shape == SPHERE {
                p.mass
            } else {
                polyhedra += 1;
                1.0 / (1.0 / p.mass + body.radius * body.radius / p.inertia.min_element())
            };
            min_mass = min_mass.min(mass);
        }
        let st = &mut self.state;
        st.max_radius = max_radius;
        st.min_radius = min_radius;
        st.min_mass = min_mass;
        st.n_polyhedra = polyhedra;
        self.contact_scale = self.compute_contact_scale();
        self.bound = self.count_bound();
        if self.state.auto_dt {
            self.state.dt = if n == 0 {
                0.0
            } else {
                DEFAULT_FRACTION_OF_CONTACT_TIME * self.contact_time()
            };
        }
        Ok(())
    }

    /// Drop every neighbour-list entry of particle `k` (its pairs and wall candidates, with
    /// their histories), keeping the order of the others, and mark the lists for a rebuild
    /// at the next step. With `removed`, particle `k` has left the cell: the indices above
    /// it move down one.
    fn forget_contacts_of(&mut self, k: usize, removed: bool) {
        let k = k as u32;
        let renumber = |x: u32| if removed && x > k { x - 1 } else { x };
        let st = &mut self.state;
        let b = &mut self.buf;
        let mut kept = 0;
        for e in 0..st.n_sphere_pairs {
            let p = b.sphere_pairs[e];
            if p.i != k && p.j != k {
                b.sphere_pairs[kept] = SpherePair {
                    i: renumber(p.i),
                    j: renumber(p.j),
                    ..p
                };
                b.rolling[kept] = b.rolling[e];
                kept += 1;
            }
        }
        st.n_sphere_pairs = kept;
        let mut kept = 0;
        for e in 0..st.n_shape_pairs {
            let p = b.shape_pairs[e];
            if p.i != k && p.j != k {
                b.shape_pairs[kept] = ShapePair {
                    i: renumber(p.i),
                    j: renumber(p.j),
                    ..p
                };
                kept += 1;
            }
        }
        st.n_shape_pairs = kept;
        let mut kept = 0;
        for e in 0..st.n_sphere_walls {
            let c = b.sphere_walls[e];
            if c.particle != k {
                b.sphere_walls[kept] = SphereWallContact {
                    particle: renumber(c.particle),
                    ..c
                };
                kept += 1;
            }
        }
        st.n_sphere_walls = kept;
        let mut kept = 0;
        for e in 0..st.n_shape_walls {
            let c = b.shape_walls[e];
            if c.particle != k {
                b.shape_walls[kept] = ShapeWallContact {
                    particle: renumber(c.particle),
                    ..c
                };
                kept += 1;
            }
        }
        st.n_shape_walls = kept;
        // The kept entries are still in block order: recount the block ends so that
        // anything reading the lists before the next step sees consistent ranges.
        self.recount_blocks();
        self.state.lists_valid = false;
        self.motion_changed();
    }

    /// The contact scale of the particles: the smallest sphere radius or polyhedron inscribed
    /// radius (infinite for an empty cell), m.
    pub(crate) fn compute_contact_scale(&self) -> f64 {
        let n = self.state.n;
        self.buf.props[..n]
            .iter()
            .zip(&self.buf.bodies[..n])
            .map(|(p, b)| match self.shape(p.shape) {
                Some(poly) => poly.inscribed_radius(),
                None => b.radius,
            })
            .fold(f64::INFINITY, f64::min)
    }
}
