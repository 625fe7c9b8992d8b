//! The shear cell: owns the particle storage and runs one step.
//!
//! A step is one pass down the pipeline: half kick and drift, neighbour-list check (rebuild
//! when needed), contact forces, half kick. Measurements ([`crate::measure`]) read the state
//! and never change it; they cost nothing unless asked for.

use crate::contact::ManifoldMode;
use crate::contact::Plane;
use crate::error::{Error, Result, finite, finite_vec, non_negative, positive};
use crate::forces::{self, Adjacency, ContactOutput, LoopParams, LoopStats, Outputs, ShapeScene};
use crate::integrate;
use crate::law::ContactLaw;
use crate::neighbour::{
    self, BuildInput, Lists, OldLists, RollingState, ShapePair, ShapeWallContact, SpherePair,
    WallContact,
};
use crate::parallel::{self, ParallelFor, SharedSlice};
use crate::particle::{Body, BodyProps, PolyhedronDef, SPHERE, SphereDef, Wrench};
use crate::shape;
use crate::shape::polyhedron::ConvexPolyhedron;
use crate::storage::{Borrowed, Capacity, Storage};
use crate::wall::{WALL_COUNT, Wall, WallControl, WallId};
use glam::{DMat3, DQuat, DVec3};

/// Fraction of the smallest contact duration accepted as a time step: velocity Verlet is
/// unstable beyond `2/ω ≈ 0.64 t_c` for an isolated pair; many simultaneous contacts and
/// rotational coupling lower that, so steps above `0.2 t_c` are refused
/// (see `docs/modelling-choices.md`).
pub const STABLE_FRACTION_OF_CONTACT_TIME: f64 = 0.2;

/// Default time step as a fraction of the smallest contact duration (`t_c / 25`).
pub const DEFAULT_FRACTION_OF_CONTACT_TIME: f64 = 0.04;

/// Definition of a shear cell. Start from [`CellDef::default`] (the paper's spheres cell,
/// 8 cm, walls at `z = 0` and `z = 8 cm`) and change what you need.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct CellDef {
    /// Periodic length in `x`, m.
    pub length_x: f64,
    /// Distance between the front (`y = 0`) and back (`y = L_y`) walls, m.
    pub length_y: f64,
    /// Initial height of the bottom wall, m.
    pub bottom_z: f64,
    /// Height of the top wall, m.
    pub top_z: f64,
    /// Contact law and materials.
    pub law: ContactLaw,
    /// Neighbour-list skin, m (> 0).
    pub skin: f64,
    /// Time step, s; 0 chooses [`DEFAULT_FRACTION_OF_CONTACT_TIME`] of the contact duration
    /// whenever particles are added.
    pub time_step: f64,
    /// Body force per unit mass, m/s² (the paper has none).
    pub gravity: DVec3,
    /// Whether the front and back walls exist.
    pub side_walls: bool,
    /// How polyhedral contacts are represented.
    pub manifold: ManifoldMode,
}

impl Default for CellDef {
    fn default() -> Self {
        CellDef {
            length_x: 0.08,
            length_y: 0.08,
            bottom_z: 0.0,
            top_z: 0.08,
            law: ContactLaw::PAPER,
            skin: 0.6e-3,
            time_step: 0.0,
            gravity: DVec3::ZERO,
            side_walls: true,
            manifold: ManifoldMode::MultiPoint,
        }
    }
}

impl CellDef {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        positive(self.length_x, "length_x")?;
        positive(self.length_y, "length_y")?;
        finite(self.bottom_z, "bottom_z")?;
        finite(self.top_z, "top_z")?;
        if self.top_z <= self.bottom_z {
            return Err(Error::OutOfRange("top_z (must be above bottom_z)"));
        }
        self.law.validate()?;
        positive(self.skin, "skin")?;
        non_negative(self.time_step, "time_step")?;
        finite_vec(self.gravity, "gravity")?;
        Ok(())
    }
}

/// Every array a cell uses. The slab lengths are the capacities; the `*_spare` slabs are the
/// second halves of double-buffered neighbour lists and must match their partners.
pub struct Buffers<S: Storage> {
    /// Kinematic state, one per particle.
    pub bodies: S::Slab<Body>,
    /// Mass properties, one per particle.
    pub props: S::Slab<BodyProps>,
    /// Orientations (body to world), one per particle.
    pub orientations: S::Slab<DQuat>,
    /// Force and torque accumulators, one per particle.
    pub wrenches: S::Slab<Wrench>,
    /// Positions at the last neighbour build, one per particle.
    pub reference_positions: S::Slab<DVec3>,
    /// Bin chains, one per particle.
    pub bin_next: S::Slab<u32>,
    /// Bin heads, one per bin.
    pub bin_head: S::Slab<u32>,
    /// Sphere-pair neighbour list.
    pub sphere_pairs: S::Slab<SpherePair>,
    /// Its spare half.
    pub sphere_pairs_spare: S::Slab<SpherePair>,
    /// Rolling state of each sphere pair.
    pub rolling: S::Slab<RollingState>,
    /// Its spare half.
    pub rolling_spare: S::Slab<RollingState>,
    /// Particle–wall candidates.
    pub wall_contacts: S::Slab<WallContact>,
    /// Their spare half.
    pub wall_contacts_spare: S::Slab<WallContact>,
    /// Neighbour-list entries involving a polyhedron.
    pub shape_pairs: S::Slab<ShapePair>,
    /// Their spare half.
    pub shape_pairs_spare: S::Slab<ShapePair>,
    /// Polyhedron–wall candidates.
    pub shape_walls: S::Slab<ShapeWallContact>,
    /// Their spare half.
    pub shape_walls_spare: S::Slab<ShapeWallContact>,
    /// The shape table (`None` = free slot).
    pub shapes: S::Slab<Option<ConvexPolyhedron>>,
    /// Buffers of the parallel step (`None`: the cell steps serially only).
    pub parallel: Option<ParallelBuffers<S>>,
}

/// Per-chunk results of a parallel phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct ChunkStats {
    /// Contacts counted by the chunk.
    pub contacts: usize,
    /// A maximum (displacement, overlap ratio) or flag of the chunk.
    pub max: f64,
}

/// What the parallel step needs besides the serial buffers: the stored force of every contact
/// entry, the per-particle index of its entries, and per-chunk results. Lengths: `*_out` and
/// `*_in` as their lists, `*_end` one per particle, `chunk_stats` at least the number of
/// chunks of a step ([`ParallelBuffers::chunk_capacity`]).
pub struct ParallelBuffers<S: Storage> {
    /// Stored forces of the sphere pairs.
    pub sphere_pairs_out: S::Slab<ContactOutput>,
    /// Stored forces of the sphere–wall contacts.
    pub sphere_walls_out: S::Slab<ContactOutput>,
    /// Stored forces of the polyhedron pairs.
    pub shape_pairs_out: S::Slab<ContactOutput>,
    /// Stored forces of the polyhedron–wall contacts.
    pub shape_walls_out: S::Slab<ContactOutput>,
    /// End of each particle's incoming sphere pairs in `sphere_in`.
    pub sphere_in_end: S::Slab<u32>,
    /// Sphere pairs by their second particle.
    pub sphere_in: S::Slab<u32>,
    /// End of each particle's outgoing sphere pairs.
    pub sphere_out_end: S::Slab<u32>,
    /// End of each particle's incoming polyhedron pairs in `shape_in`.
    pub shape_in_end: S::Slab<u32>,
    /// Polyhedron pairs by their second particle.
    pub shape_in: S::Slab<u32>,
    /// End of each particle's outgoing polyhedron pairs.
    pub shape_out_end: S::Slab<u32>,
    /// End of each particle's sphere–wall entries.
    pub wall_end: S::Slab<u32>,
    /// End of each particle's polyhedron–wall entries.
    pub shape_wall_end: S::Slab<u32>,
    /// Per-chunk results.
    pub chunk_stats: S::Slab<ChunkStats>,
}

impl<S: Storage> ParallelBuffers<S> {
    /// Chunks a step can need for the given capacity.
    pub fn chunk_capacity(c: &Capacity) -> usize {
        let k = parallel::CONTACT_CHUNK;
        parallel::chunks(c.particles, parallel::PARTICLE_CHUNK).max(
            parallel::chunks(c.sphere_pairs, k)
                + 2 * parallel::chunks(c.wall_contacts, k)
                + parallel::chunks(c.shape_pairs, k),
        ) + 4
    }
}

impl<S: Storage> Buffers<S> {
    /// The capacity these buffers provide; errors if partner slabs disagree in length.
    pub fn capacity(&self) -> Result<Capacity> {
        let n = self.bodies.len();
        if self.props.len() != n
            || self.orientations.len() != n
            || self.wrenches.len() != n
            || self.reference_positions.len() != n
            || self.bin_next.len() != n
        {
            return Err(Error::BufferSize {
                what: "per-particle slabs (must all equal bodies.len())",
                needed: n,
                given: self
                    .props
                    .len()
                    .min(self.orientations.len())
                    .min(self.wrenches.len()),
            });
        }
        let p = self.sphere_pairs.len();
        if self.sphere_pairs_spare.len() != p
            || self.rolling.len() != p
            || self.rolling_spare.len() != p
        {
            return Err(Error::BufferSize {
                what: "sphere-pair slabs (must all equal sphere_pairs.len())",
                needed: p,
                given: self.sphere_pairs_spare.len().min(self.rolling.len()),
            });
        }
        let w = self.wall_contacts.len();
        if self.wall_contacts_spare.len() != w {
            return Err(Error::BufferSize {
                what: "wall_contacts_spare (must equal wall_contacts.len())",
                needed: w,
                given: self.wall_contacts_spare.len(),
            });
        }
        let q = self.shape_pairs.len();
        if self.shape_pairs_spare.len() != q {
            return Err(Error::BufferSize {
                what: "shape_pairs_spare (must equal shape_pairs.len())",
                needed: q,
                given: self.shape_pairs_spare.len(),
            });
        }
        if self.shape_walls_spare.len() != self.shape_walls.len() {
            return Err(Error::BufferSize {
                what: "shape_walls_spare (must equal shape_walls.len())",
                needed: self.shape_walls.len(),
                given: self.shape_walls_spare.len(),
            });
        }
        if self.bin_head.len() < 3 {
            return Err(Error::BufferSize {
                what: "bin_head",
                needed: 3,
                given: self.bin_head.len(),
            });
        }
        Ok(Capacity {
            particles: n,
            sphere_pairs: p,
            shape_pairs: q,
            wall_contacts: w + self.shape_walls.len(),
            bins: self.bin_head.len(),
            shapes: self.shapes.len(),
        })
    }
}

#[cfg(feature = "alloc")]
impl Buffers<crate::storage::Heap> {
    /// Allocate buffers of the given capacity (the only allocation a cell ever makes).
    pub fn allocate(capacity: &Capacity) -> Self {
        use alloc::vec;
        let n = capacity.particles;
        let p = capacity.sphere_pairs;
        let q = capacity.shape_pairs;
        // Wall candidates are split between spheres and polyhedra in proportion to need.
        let (w, qw) = if capacity.shapes > 0 && q > 0 {
            (
                capacity.wall_contacts / 2,
                capacity.wall_contacts - capacity.wall_contacts / 2,
            )
        } else {
            (capacity.wall_contacts, 0)
        };
        Buffers {
            bodies: vec![Body::default(); n].into_boxed_slice(),
            props: vec![BodyProps::default(); n].into_boxed_slice(),
            orientations: vec![DQuat::IDENTITY; n].into_boxed_slice(),
            wrenches: vec![Wrench::default(); n].into_boxed_slice(),
            reference_positions: vec![DVec3::ZERO; n].into_boxed_slice(),
            bin_next: vec![0u32; n].into_boxed_slice(),
            bin_head: vec![0u32; capacity.bins.max(3)].into_boxed_slice(),
            sphere_pairs: vec![SpherePair::default(); p].into_boxed_slice(),
            sphere_pairs_spare: vec![SpherePair::default(); p].into_boxed_slice(),
            rolling: vec![RollingState::default(); p].into_boxed_slice(),
            rolling_spare: vec![RollingState::default(); p].into_boxed_slice(),
            wall_contacts: vec![WallContact::default(); w].into_boxed_slice(),
            wall_contacts_spare: vec![WallContact::default(); w].into_boxed_slice(),
            shape_pairs: vec![ShapePair::default(); q].into_boxed_slice(),
            shape_pairs_spare: vec![ShapePair::default(); q].into_boxed_slice(),
            shape_walls: vec![ShapeWallContact::default(); qw].into_boxed_slice(),
            shape_walls_spare: vec![ShapeWallContact::default(); qw].into_boxed_slice(),
            shapes: vec![None; capacity.shapes].into_boxed_slice(),
            parallel: Some(ParallelBuffers {
                sphere_pairs_out: vec![ContactOutput::default(); p].into_boxed_slice(),
                sphere_walls_out: vec![ContactOutput::default(); w].into_boxed_slice(),
                shape_pairs_out: vec![ContactOutput::default(); q].into_boxed_slice(),
                shape_walls_out: vec![ContactOutput::default(); qw].into_boxed_slice(),
                sphere_in_end: vec![0u32; n].into_boxed_slice(),
                sphere_in: vec![0u32; p].into_boxed_slice(),
                sphere_out_end: vec![0u32; n].into_boxed_slice(),
                shape_in_end: vec![0u32; n].into_boxed_slice(),
                shape_in: vec![0u32; q].into_boxed_slice(),
                shape_out_end: vec![0u32; n].into_boxed_slice(),
                wall_end: vec![0u32; n].into_boxed_slice(),
                shape_wall_end: vec![0u32; n].into_boxed_slice(),
                chunk_stats: vec![
                    ChunkStats::default();
                    ParallelBuffers::<crate::storage::Heap>::chunk_capacity(capacity)
                ]
                .into_boxed_slice(),
            }),
        }
    }
}

/// Statically sized storage for a cell of up to `N` particles, `P` sphere pairs, `W`
/// wall contacts, `B` bins, `Q` polyhedron pairs, `QW` polyhedron–wall contacts and `K`
/// shapes, for targets without a heap (`Q = QW = K = 0` for spheres only). Place it in a
/// `static` (or on a large enough stack) and hand [`FixedBuffers::buffers`] to
/// [`ShearCell::new`].
pub struct FixedBuffers<
    const N: usize,
    const P: usize,
    const W: usize,
    const B: usize,
    const Q: usize = 0,
    const QW: usize = 0,
    const K: usize = 0,
> {
    bodies: [Body; N],
    props: [BodyProps; N],
    orientations: [DQuat; N],
    wrenches: [Wrench; N],
    reference_positions: [DVec3; N],
    bin_next: [u32; N],
    bin_head: [u32; B],
    sphere_pairs: [SpherePair; P],
    sphere_pairs_spare: [SpherePair; P],
    rolling: [RollingState; P],
    rolling_spare: [RollingState; P],
    wall_contacts: [WallContact; W],
    wall_contacts_spare: [WallContact; W],
    shape_pairs: [ShapePair; Q],
    shape_pairs_spare: [ShapePair; Q],
    shape_walls: [ShapeWallContact; QW],
    shape_walls_spare: [ShapeWallContact; QW],
    shapes: [Option<ConvexPolyhedron>; K],
}

impl<
    const N: usize,
    const P: usize,
    const W: usize,
    const B: usize,
    const Q: usize,
    const QW: usize,
    const K: usize,
> Default for FixedBuffers<N, P, W, B, Q, QW, K>
{
    fn default() -> Self {
        FixedBuffers {
            bodies: [Body::default(); N],
            props: [BodyProps::default(); N],
            orientations: [DQuat::IDENTITY; N],
            wrenches: [Wrench::default(); N],
            reference_positions: [DVec3::ZERO; N],
            bin_next: [0; N],
            bin_head: [0; B],
            sphere_pairs: [SpherePair::default(); P],
            sphere_pairs_spare: [SpherePair::default(); P],
            rolling: [RollingState::default(); P],
            rolling_spare: [RollingState::default(); P],
            wall_contacts: [WallContact::default(); W],
            wall_contacts_spare: [WallContact::default(); W],
            shape_pairs: [ShapePair::default(); Q],
            shape_pairs_spare: [ShapePair::default(); Q],
            shape_walls: [ShapeWallContact::default(); QW],
            shape_walls_spare: [ShapeWallContact::default(); QW],
            shapes: core::array::from_fn(|_| None),
        }
    }
}

impl<
    const N: usize,
    const P: usize,
    const W: usize,
    const B: usize,
    const Q: usize,
    const QW: usize,
    const K: usize,
> FixedBuffers<N, P, W, B, Q, QW, K>
{
    /// Borrow the arrays as cell buffers.
    pub fn buffers(&mut self) -> Buffers<Borrowed<'_>> {
        Buffers {
            bodies: &mut self.bodies,
            props: &mut self.props,
            orientations: &mut self.orientations,
            wrenches: &mut self.wrenches,
            reference_positions: &mut self.reference_positions,
            bin_next: &mut self.bin_next,
            bin_head: &mut self.bin_head,
            sphere_pairs: &mut self.sphere_pairs,
            sphere_pairs_spare: &mut self.sphere_pairs_spare,
            rolling: &mut self.rolling,
            rolling_spare: &mut self.rolling_spare,
            wall_contacts: &mut self.wall_contacts,
            wall_contacts_spare: &mut self.wall_contacts_spare,
            shape_pairs: &mut self.shape_pairs,
            shape_pairs_spare: &mut self.shape_pairs_spare,
            shape_walls: &mut self.shape_walls,
            shape_walls_spare: &mut self.shape_walls_spare,
            shapes: &mut self.shapes,
            parallel: None,
        }
    }
}

/// What the last step saw.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct StepDiagnostics {
    /// Particle–particle pairs in contact.
    pub pair_contacts: usize,
    /// Particle–wall contacts.
    pub wall_contacts: usize,
    /// Largest overlap of the step divided by the smallest particle radius (a conservative
    /// measure of how deep contacts go; a polyhedron counts with its bounding radius).
    pub max_overlap_ratio: f64,
    /// Whether the neighbour lists were rebuilt during the step.
    pub rebuilt: bool,
}

/// A granular simple-shear cell: particles between walls, periodic in `x`.
pub struct ShearCell<S: Storage> {
    pub(crate) buf: Buffers<S>,
    pub(crate) n: usize,
    pub(crate) n_sphere_pairs: usize,
    pub(crate) n_wall_contacts: usize,
    pub(crate) n_shape_pairs: usize,
    pub(crate) n_shape_walls: usize,
    /// Polyhedra among the particles.
    pub(crate) n_polyhedra: usize,
    pub(crate) manifold: ManifoldMode,
    pub(crate) lx: f64,
    pub(crate) walls: [Wall; WALL_COUNT],
    pub(crate) wall_offsets_at_build: [f64; WALL_COUNT],
    pub(crate) law: ContactLaw,
    pub(crate) skin: f64,
    pub(crate) dt: f64,
    pub(crate) auto_dt: bool,
    pub(crate) gravity: DVec3,
    pub(crate) time: f64,
    pub(crate) steps: u64,
    pub(crate) builds: u64,
    pub(crate) lists_valid: bool,
    pub(crate) max_radius: f64,
    pub(crate) min_radius: f64,
    pub(crate) min_mass: f64,
    pub(crate) last: StepDiagnostics,
    /// Velocity gradient imposed on the walls and the periodic length, if any.
    pub(crate) imposed_gradient: Option<DMat3>,
    /// `L_x` at the last neighbour build.
    pub(crate) lx_at_build: f64,
}

impl<S: Storage> ShearCell<S> {
    /// A cell with no particles, using `buffers` (whose lengths are the capacities).
    pub fn new(def: &CellDef, buffers: Buffers<S>) -> Result<Self> {
        def.validate()?;
        buffers.capacity()?;
        let walls = [
            Wall::fixed(Plane {
                normal: DVec3::Z,
                offset: def.bottom_z,
            }),
            Wall::fixed(Plane {
                normal: -DVec3::Z,
                offset: -def.top_z,
            }),
            Wall {
                enabled: def.side_walls,
                ..Wall::fixed(Plane {
                    normal: DVec3::Y,
                    offset: 0.0,
                })
            },
            Wall {
                enabled: def.side_walls,
                ..Wall::fixed(Plane {
                    normal: -DVec3::Y,
                    offset: -def.length_y,
                })
            },
        ];
        Ok(ShearCell {
            buf: buffers,
            n: 0,
            n_sphere_pairs: 0,
            n_wall_contacts: 0,
            n_shape_pairs: 0,
            n_shape_walls: 0,
            n_polyhedra: 0,
            manifold: def.manifold,
            lx: def.length_x,
            walls,
            wall_offsets_at_build: [0.0; WALL_COUNT],
            law: def.law,
            skin: def.skin,
            dt: def.time_step,
            auto_dt: def.time_step == 0.0,
            gravity: def.gravity,
            time: 0.0,
            steps: 0,
            builds: 0,
            lists_valid: false,
            max_radius: 0.0,
            min_radius: f64::INFINITY,
            min_mass: f64::INFINITY,
            last: StepDiagnostics::default(),
            imposed_gradient: None,
            lx_at_build: def.length_x,
        })
    }

    // ----- particles -------------------------------------------------------------------

    /// Add a sphere; returns its index. Fails when the cell is full or the definition is
    /// invalid (the cell is then unchanged).
    pub fn add_sphere(&mut self, def: &SphereDef) -> Result<usize> {
        finite_vec(def.position, "sphere position")?;
        positive(def.radius, "sphere radius")?;
        positive(def.density, "sphere density")?;
        finite_vec(def.velocity, "sphere velocity")?;
        finite_vec(def.angular_velocity, "sphere angular velocity")?;
        self.check_inside(def.position)?;
        if self.n == self.buf.bodies.len() {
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
        let i = self.n;
        let mut position = def.position;
        position.x = neighbour::wrap_x(position.x, self.lx);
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
        self.n += 1;
        self.max_radius = self.max_radius.max(def.radius);
        self.min_radius = self.min_radius.min(def.radius);
        self.min_mass = self.min_mass.min(mass);
        self.lists_valid = false;
        if self.auto_dt {
            self.dt = DEFAULT_FRACTION_OF_CONTACT_TIME * self.contact_time();
        }
        Ok(i)
    }

    /// Renumber the particles in spatial order (bins of the neighbour cut-off, `z` slowest,
    /// then `y`, then `x`) so that neighbours sit close in memory: the contact loop then
    /// hits the cache far more often. Allowed only before the first step (particle indices
    /// change; nothing else does). Sorting is in place and allocation-free.
    pub fn reorder_for_locality(&mut self) -> Result<()> {
        if self.steps != 0 {
            return Err(Error::InvalidState(
                "particles can only be reordered before the first step",
            ));
        }
        let n = self.n;
        if n < 2 {
            return Ok(());
        }
        let bin = (2.0 * self.max_radius + self.skin).max(f64::MIN_POSITIVE);
        let (mut y0, mut z0) = (f64::MAX, f64::MAX);
        for b in &self.buf.bodies[..n] {
            y0 = y0.min(b.position.y);
            z0 = z0.min(b.position.z);
        }
        let lx = self.lx;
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
        self.lists_valid = false;
        self.n_sphere_pairs = 0;
        self.n_wall_contacts = 0;
        self.n_shape_pairs = 0;
        self.n_shape_walls = 0;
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
        if id == SPHERE || self.buf.props[..self.n].iter().any(|p| p.shape == id) {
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
        if self.n == self.buf.bodies.len() {
            return Err(Error::CapacityExceeded("particles"));
        }
        let volume = shape.volume();
        let mass = shape.mass(def.density);
        let mut inertia = shape.principal_inertia(def.density);
        let radius = shape.bounding_radius();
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
        let i = self.n;
        let mut position = def.position;
        position.x = neighbour::wrap_x(position.x, self.lx);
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
        self.n += 1;
        self.n_polyhedra += 1;
        self.max_radius = self.max_radius.max(radius);
        self.min_radius = self.min_radius.min(radius);
        // Contacts at a vertex act with a lever arm: the lightest "mass" a contact sees is
        // 1 / (1/m + R²/I_min).
        let rotational = 1.0 / (1.0 / mass + radius * radius / inertia.min_element());
        self.min_mass = self.min_mass.min(rotational);
        self.lists_valid = false;
        if self.auto_dt {
            self.dt = DEFAULT_FRACTION_OF_CONTACT_TIME * self.contact_time();
        }
        Ok(i)
    }

    fn shape_pairs_capacity(&self) -> usize {
        self.buf.shape_pairs.len()
    }

    /// Number of polyhedra among the particles.
    pub fn polyhedra(&self) -> usize {
        self.n_polyhedra
    }

    /// How polyhedral contacts are represented.
    pub fn manifold_mode(&self) -> ManifoldMode {
        self.manifold
    }

    /// Choose how polyhedral contacts are represented (tangential histories are erased).
    pub fn set_manifold_mode(&mut self, mode: ManifoldMode) {
        if mode != self.manifold {
            for p in &mut self.buf.shape_pairs[..self.n_shape_pairs] {
                p.points = 0;
                p.history = Default::default();
            }
            for c in &mut self.buf.shape_walls[..self.n_shape_walls] {
                c.points = 0;
                c.history = Default::default();
            }
        }
        self.manifold = mode;
    }

    /// Remove every particle (time, walls and law are kept).
    pub fn clear(&mut self) {
        self.n = 0;
        self.n_sphere_pairs = 0;
        self.n_wall_contacts = 0;
        self.n_shape_pairs = 0;
        self.n_shape_walls = 0;
        self.n_polyhedra = 0;
        self.max_radius = 0.0;
        self.min_radius = f64::INFINITY;
        self.min_mass = f64::INFINITY;
        self.lists_valid = false;
    }

    fn check_inside(&self, p: DVec3) -> Result<()> {
        for w in &self.walls {
            if w.enabled && w.plane.signed_distance(p) < 0.0 {
                return Err(Error::OutOfRange("particle position (outside the walls)"));
            }
        }
        Ok(())
    }

    /// Number of particles.
    #[inline]
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the cell has no particles.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.n == 0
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
        &self.buf.bodies[..self.n]
    }

    /// Mass properties of all particles.
    #[inline]
    pub fn props(&self) -> &[BodyProps] {
        &self.buf.props[..self.n]
    }

    /// Orientations (body to world) of all particles.
    #[inline]
    pub fn orientations(&self) -> &[DQuat] {
        &self.buf.orientations[..self.n]
    }

    /// Position of particle `i` with `x` wrapped into `[0, L_x)`, m.
    pub fn position(&self, i: usize) -> Result<DVec3> {
        let b = self.body(i)?;
        Ok(DVec3::new(
            neighbour::wrap_x(b.position.x, self.lx),
            b.position.y,
            b.position.z,
        ))
    }

    /// Kinematic record of particle `i`.
    pub fn body(&self, i: usize) -> Result<&Body> {
        self.buf.bodies[..self.n]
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
        let b = self.buf.bodies[..self.n]
            .get_mut(i)
            .ok_or(Error::NoSuchObject("particle index"))?;
        *b = Body::new(b.position, b.radius, velocity, angular_velocity);
        Ok(())
    }

    /// Add `dv` to the velocity of every particle (e.g. the initial upward velocity).
    pub fn add_velocity_to_all(&mut self, dv: DVec3) -> Result<()> {
        finite_vec(dv, "velocity increment")?;
        for b in &mut self.buf.bodies[..self.n] {
            b.velocity += dv;
            b.half_velocity = b.velocity;
        }
        Ok(())
    }

    // ----- geometry and walls ----------------------------------------------------------

    /// Periodic length in `x`, m.
    #[inline]
    pub fn length_x(&self) -> f64 {
        self.lx
    }

    /// Distance between the front and back walls, m.
    #[inline]
    pub fn length_y(&self) -> f64 {
        -self.walls[WallId::Back as usize].plane.offset
    }

    /// Current height of the bottom wall, m.
    #[inline]
    pub fn bottom_z(&self) -> f64 {
        self.walls[WallId::Bottom as usize].plane.offset
    }

    /// Current height of the top wall, m.
    #[inline]
    pub fn top_z(&self) -> f64 {
        -self.walls[WallId::Top as usize].plane.offset
    }

    /// Gap between the bottom and top walls, m.
    #[inline]
    pub fn gap(&self) -> f64 {
        self.top_z() - self.bottom_z()
    }

    /// A wall.
    #[inline]
    pub fn wall(&self, id: WallId) -> &Wall {
        &self.walls[id as usize]
    }

    /// Set a wall's velocity, m/s. For a load-controlled wall only the tangential part is
    /// used; its normal velocity is integrated.
    pub fn set_wall_velocity(&mut self, id: WallId, velocity: DVec3) -> Result<()> {
        finite_vec(velocity, "wall velocity")?;
        let w = &mut self.walls[id as usize];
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
        self.walls[id as usize].control = control;
        Ok(())
    }

    /// Enable or disable a wall (only the front and back walls may be disabled).
    pub fn set_wall_enabled(&mut self, id: WallId, enabled: bool) -> Result<()> {
        if matches!(id, WallId::Bottom | WallId::Top) && !enabled {
            return Err(Error::InvalidState(
                "the bottom and top walls cannot be disabled",
            ));
        }
        self.walls[id as usize].enabled = enabled;
        self.lists_valid = false;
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
                "velocity gradient: dv_y/dx and dv_z/dx need a sheared periodic cell; only L_xx \
                 of the x column can be imposed",
            ));
        }
        for id in WallId::ALL {
            self.walls[id as usize].control = WallControl::Kinematic;
        }
        self.imposed_gradient = Some(l);
        self.apply_gradient_to_walls();
        if affine {
            let c = self.center();
            let lx = self.lx;
            for b in &mut self.buf.bodies[..self.n] {
                let mut d = b.position - c;
                d.x -= lx * libm::round(d.x / lx);
                *b = Body::new(b.position, b.radius, l * d, b.angular_velocity);
            }
        }
        Ok(())
    }

    /// Stop imposing a velocity gradient: walls keep their current velocities and control.
    pub fn release_velocity_gradient(&mut self) {
        self.imposed_gradient = None;
    }

    /// The imposed velocity gradient, if any.
    pub fn imposed_velocity_gradient(&self) -> Option<DMat3> {
        self.imposed_gradient
    }

    /// Centre of the cell, m.
    pub fn center(&self) -> DVec3 {
        DVec3::new(
            0.5 * self.lx,
            0.5 * self.length_y(),
            0.5 * (self.bottom_z() + self.top_z()),
        )
    }

    fn apply_gradient_to_walls(&mut self) {
        let Some(l) = self.imposed_gradient else {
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
            let w = &mut self.walls[id as usize];
            w.velocity = l * d;
            w.half_velocity = w.velocity;
        }
    }

    // ----- law and time ----------------------------------------------------------------

    /// The contact law.
    #[inline]
    pub fn law(&self) -> &ContactLaw {
        &self.law
    }

    /// Replace the contact law (e.g. switch friction on). Histories of a mechanism that is
    /// switched on or off are erased, so it starts from rest.
    pub fn set_law(&mut self, law: ContactLaw) -> Result<()> {
        law.validate()?;
        let reset_t = law.has_friction() != self.law.has_friction();
        let reset_wt = law.has_wall_friction() != self.law.has_wall_friction();
        let reset_r = law.has_rolling() != self.law.has_rolling();
        self.law = law;
        if reset_t {
            for p in &mut self.buf.sphere_pairs[..self.n_sphere_pairs] {
                p.tangential = DVec3::ZERO;
            }
            for p in &mut self.buf.shape_pairs[..self.n_shape_pairs] {
                for h in &mut p.history {
                    h.tangential = DVec3::ZERO;
                }
            }
        }
        if reset_wt {
            for c in &mut self.buf.wall_contacts[..self.n_wall_contacts] {
                c.tangential = DVec3::ZERO;
            }
            for c in &mut self.buf.shape_walls[..self.n_shape_walls] {
                for h in &mut c.history {
                    h.tangential = DVec3::ZERO;
                }
            }
        }
        if reset_r {
            for r in &mut self.buf.rolling[..self.n_sphere_pairs] {
                r.torque = DVec3::ZERO;
            }
            for c in &mut self.buf.wall_contacts[..self.n_wall_contacts] {
                c.rolling.torque = DVec3::ZERO;
            }
            for p in &mut self.buf.shape_pairs[..self.n_shape_pairs] {
                p.rolling.torque = DVec3::ZERO;
            }
            for c in &mut self.buf.shape_walls[..self.n_shape_walls] {
                c.rolling.torque = DVec3::ZERO;
            }
        }
        // Pair constants depend on the law: rebuild at the next step.
        self.lists_valid = false;
        if self.auto_dt && self.n > 0 {
            self.dt = DEFAULT_FRACTION_OF_CONTACT_TIME * self.contact_time();
        }
        Ok(())
    }

    /// The undamped duration of the shortest contact, s: `π √(m_eff / k_n)` for the two
    /// lightest particles (`m_eff = m_min / 2`). Infinite when empty.
    pub fn contact_time(&self) -> f64 {
        if self.n == 0 {
            return f64::INFINITY;
        }
        core::f64::consts::PI * libm::sqrt(0.5 * self.min_mass / self.law.normal_stiffness)
    }

    /// Largest accepted time step, s ([`STABLE_FRACTION_OF_CONTACT_TIME`] of
    /// [`ShearCell::contact_time`]).
    pub fn stable_time_step(&self) -> f64 {
        STABLE_FRACTION_OF_CONTACT_TIME * self.contact_time()
    }

    /// Current time step, s.
    #[inline]
    pub fn time_step(&self) -> f64 {
        self.dt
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
        self.dt = dt;
        self.auto_dt = false;
        Ok(())
    }

    /// Simulated time, s.
    #[inline]
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    #[inline]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Neighbour-list builds so far.
    #[inline]
    pub fn neighbour_builds(&self) -> u64 {
        self.builds
    }

    /// Entries in the sphere-pair neighbour list.
    #[inline]
    pub fn sphere_pair_count(&self) -> usize {
        self.n_sphere_pairs
    }

    /// Entries in the polyhedron-pair neighbour list, and how many of them touch (by the last
    /// step's manifold): (polyhedron–polyhedron, sphere–polyhedron) each as (entries, touching).
    pub fn shape_pair_counts(&self) -> ((usize, usize), (usize, usize)) {
        let mut pp = (0, 0);
        let mut sp = (0, 0);
        for p in &self.buf.shape_pairs[..self.n_shape_pairs] {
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
        self.skin
    }

    /// Set the neighbour-list skin, m (> 0); the lists are rebuilt at the next step.
    pub fn set_skin(&mut self, skin: f64) -> Result<()> {
        positive(skin, "skin")?;
        self.skin = skin;
        self.lists_valid = false;
        Ok(())
    }

    /// What the last step saw.
    #[inline]
    pub fn diagnostics(&self) -> &StepDiagnostics {
        &self.last
    }

    /// Body force per unit mass, m/s².
    #[inline]
    pub fn gravity(&self) -> DVec3 {
        self.gravity
    }

    /// Set the body force per unit mass, m/s².
    pub fn set_gravity(&mut self, g: DVec3) -> Result<()> {
        self.gravity = finite_vec(g, "gravity")?;
        Ok(())
    }

    // ----- stepping --------------------------------------------------------------------

    /// Advance `count` steps.
    pub fn step_n(&mut self, count: usize) -> Result<()> {
        for _ in 0..count {
            self.step()?;
        }
        Ok(())
    }

    /// Advance one time step.
    ///
    /// Refused before anything changes when the time step is above the stable limit. A
    /// failure detected during the step (non-finite state, a full neighbour list) is
    /// reported with the state as it was at detection.
    pub fn step(&mut self) -> Result<()> {
        self.step_impl(None)
    }

    /// Advance one time step using the host's threads (see [`crate::parallel`]). The result
    /// is bit-identical to [`ShearCell::step`] whatever the number of threads. Falls back to
    /// the serial step for a one-thread pool or a cell without parallel buffers (e.g.
    /// [`FixedBuffers`]).
    pub fn step_parallel(&mut self, pool: &dyn ParallelFor) -> Result<()> {
        if pool.threads() > 1 && self.buf.parallel.is_some() {
            self.step_impl(Some(pool))
        } else {
            self.step_impl(None)
        }
    }

    /// Advance `count` steps with the host's threads.
    pub fn step_n_parallel(&mut self, count: usize, pool: &dyn ParallelFor) -> Result<()> {
        for _ in 0..count {
            self.step_parallel(pool)?;
        }
        Ok(())
    }

    fn step_impl(&mut self, pool: Option<&dyn ParallelFor>) -> Result<()> {
        let limit = self.stable_time_step();
        if self.dt.is_nan() || self.dt <= 0.0 {
            return Err(Error::OutOfRange(
                "time step (not set: add particles or set it)",
            ));
        }
        if self.dt > limit {
            return Err(Error::UnstableTimeStep {
                requested: self.dt,
                limit,
            });
        }
        let dt = self.dt;
        let n = self.n;
        if let Some(l) = self.imposed_gradient {
            self.apply_gradient_to_walls();
            // The periodic length stretches at L_xx (exponential over the step).
            self.lx *= libm::exp(l.col(0).x * dt);
        }
        self.walls_half_kick_and_drift(dt);
        let max_disp2 = match pool {
            None => self.kick_drift(0..n),
            Some(pool) => self.kick_drift_parallel(pool),
        };
        let max_disp = libm::sqrt(max_disp2);
        let mut wall_drift = 0.0f64;
        for (w, o) in self.walls.iter().zip(&self.wall_offsets_at_build) {
            wall_drift = wall_drift.max(libm::fabs(w.plane.offset - o));
        }
        // A changing periodic length moves the images like a wall.
        wall_drift = wall_drift.max(libm::fabs(self.lx - self.lx_at_build));
        let rebuilt =
            !self.lists_valid || 2.0 * max_disp > self.skin || max_disp + wall_drift > self.skin;
        if rebuilt {
            self.rebuild()?;
        }
        let (pair_stats, wall_stats, on_walls) = match pool {
            None => self.compute_forces(),
            Some(pool) => self.compute_forces_parallel(pool),
        };
        for (w, f) in self.walls.iter_mut().zip(on_walls) {
            w.force = f;
        }
        let finite_state = match pool {
            None => self.kick(0..n),
            Some(pool) => self.kick_parallel(pool),
        };
        self.walls_half_kick(dt);
        self.time += dt;
        self.steps += 1;
        self.last = StepDiagnostics {
            pair_contacts: pair_stats.contacts,
            wall_contacts: wall_stats.contacts,
            max_overlap_ratio: pair_stats.max_overlap.max(wall_stats.max_overlap) / self.min_radius,
            rebuilt,
        };
        if !finite_state {
            return Err(Error::NumericalInstability(
                "a particle velocity became non-finite",
            ));
        }
        for w in &self.walls {
            if !(w.plane.offset.is_finite() && w.velocity.is_finite()) {
                return Err(Error::NumericalInstability(
                    "a wall state became non-finite",
                ));
            }
        }
        Ok(())
    }

    /// First half kick and drift of particles `r`; the largest squared displacement.
    fn kick_drift(&mut self, r: core::ops::Range<usize>) -> f64 {
        let (dt, g) = (self.dt, self.gravity);
        let b = &mut self.buf;
        if self.n_polyhedra == 0 {
            integrate::kick_drift_spheres(
                &mut b.bodies[r.clone()],
                &b.props[r.clone()],
                &b.wrenches[r.clone()],
                &b.reference_positions[r],
                dt,
                g,
            )
        } else {
            integrate::kick_drift_mixed(
                &mut b.bodies[r.clone()],
                &b.props[r.clone()],
                &mut b.orientations[r.clone()],
                &b.wrenches[r.clone()],
                &b.reference_positions[r],
                dt,
                g,
            )
        }
    }

    /// Second half kick of particles `r`; whether every velocity stayed finite.
    fn kick(&mut self, r: core::ops::Range<usize>) -> bool {
        let (dt, g) = (self.dt, self.gravity);
        let b = &mut self.buf;
        if self.n_polyhedra == 0 {
            integrate::kick_spheres(
                &mut b.bodies[r.clone()],
                &b.props[r.clone()],
                &b.wrenches[r],
                dt,
                g,
            )
        } else {
            integrate::kick_mixed(
                &mut b.bodies[r.clone()],
                &b.props[r.clone()],
                &b.orientations[r.clone()],
                &b.wrenches[r],
                dt,
                g,
            )
        }
    }

    fn kick_drift_parallel(&mut self, pool: &dyn ParallelFor) -> f64 {
        let n = self.n;
        let (dt, g, mixed) = (self.dt, self.gravity, self.n_polyhedra > 0);
        let b = &mut self.buf;
        let par = b.parallel.as_mut().expect("checked by step_parallel");
        let tasks = parallel::chunks(n, parallel::PARTICLE_CHUNK);
        let stats = SharedSlice::new(&mut par.chunk_stats[..tasks]);
        let bodies = SharedSlice::new(&mut b.bodies[..n]);
        let orientations = SharedSlice::new(&mut b.orientations[..n]);
        let (props, wrenches, reference) =
            (&b.props[..n], &b.wrenches[..n], &b.reference_positions[..n]);
        pool.run(tasks, &|k| {
            let r = parallel::chunk_range(k, n, parallel::PARTICLE_CHUNK);
            // SAFETY: chunk ranges (and the one-element stats range k) are disjoint.
            let (bodies, stat) =
                unsafe { (bodies.range(r.clone()), &mut stats.range(k..k + 1)[0]) };
            stat.max = if mixed {
                // SAFETY: as above.
                let q = unsafe { orientations.range(r.clone()) };
                integrate::kick_drift_mixed(
                    bodies,
                    &props[r.clone()],
                    q,
                    &wrenches[r.clone()],
                    &reference[r],
                    dt,
                    g,
                )
            } else {
                integrate::kick_drift_spheres(
                    bodies,
                    &props[r.clone()],
                    &wrenches[r.clone()],
                    &reference[r],
                    dt,
                    g,
                )
            };
        });
        par.chunk_stats[..tasks]
            .iter()
            .fold(0.0, |m, s| m.max(s.max))
    }

    fn kick_parallel(&mut self, pool: &dyn ParallelFor) -> bool {
        let n = self.n;
        let (dt, g, mixed) = (self.dt, self.gravity, self.n_polyhedra > 0);
        let b = &mut self.buf;
        let par = b.parallel.as_mut().expect("checked by step_parallel");
        let tasks = parallel::chunks(n, parallel::PARTICLE_CHUNK);
        let stats = SharedSlice::new(&mut par.chunk_stats[..tasks]);
        let bodies = SharedSlice::new(&mut b.bodies[..n]);
        let (props, wrenches, q) = (&b.props[..n], &b.wrenches[..n], &b.orientations[..n]);
        pool.run(tasks, &|k| {
            let r = parallel::chunk_range(k, n, parallel::PARTICLE_CHUNK);
            // SAFETY: chunk ranges (and the one-element stats range k) are disjoint.
            let (bodies, stat) =
                unsafe { (bodies.range(r.clone()), &mut stats.range(k..k + 1)[0]) };
            let ok = if mixed {
                integrate::kick_mixed(
                    bodies,
                    &props[r.clone()],
                    &q[r.clone()],
                    &wrenches[r],
                    dt,
                    g,
                )
            } else {
                integrate::kick_spheres(bodies, &props[r.clone()], &wrenches[r], dt, g)
            };
            stat.max = if ok { 0.0 } else { 1.0 };
        });
        par.chunk_stats[..tasks].iter().all(|s| s.max == 0.0)
    }

    /// The force phase on the host's threads: every contact entry stores its force, then
    /// every particle sums its entries in list order (bit-identical to the serial loops).
    fn compute_forces_parallel(
        &mut self,
        pool: &dyn ParallelFor,
    ) -> (LoopStats, LoopStats, [DVec3; WALL_COUNT]) {
        let n = self.n;
        let p = LoopParams::new(&self.law, self.dt, self.lx);
        let friction = self.law.has_friction();
        let wall_friction = self.law.has_wall_friction();
        let rolling = self.law.has_rolling();
        let (np, nw, nq, nqw) = (
            self.n_sphere_pairs,
            self.n_wall_contacts,
            self.n_shape_pairs,
            self.n_shape_walls,
        );
        let b = &mut self.buf;
        let par = b.parallel.as_mut().expect("checked by step_parallel");
        let c = parallel::CONTACT_CHUNK;
        let (t1, t2, t3, t4) = (
            parallel::chunks(np, c),
            parallel::chunks(nw, c),
            parallel::chunks(nq, c),
            parallel::chunks(nqw, c),
        );
        let tasks = t1 + t2 + t3 + t4;
        {
            let stats = SharedSlice::new(&mut par.chunk_stats[..tasks]);
            let sphere_pairs = SharedSlice::new(&mut b.sphere_pairs[..np]);
            let rolling_state = SharedSlice::new(&mut b.rolling[..np]);
            let walls_list = SharedSlice::new(&mut b.wall_contacts[..nw]);
            let shape_pairs = SharedSlice::new(&mut b.shape_pairs[..nq]);
            let shape_walls = SharedSlice::new(&mut b.shape_walls[..nqw]);
            let out_sp = SharedSlice::new(&mut par.sphere_pairs_out[..np]);
            let out_w = SharedSlice::new(&mut par.sphere_walls_out[..nw]);
            let out_q = SharedSlice::new(&mut par.shape_pairs_out[..nq]);
            let out_qw = SharedSlice::new(&mut par.shape_walls_out[..nqw]);
            let bodies = &b.bodies[..n];
            let scene = ShapeScene {
                bodies,
                props: &b.props[..n],
                orientations: &b.orientations[..n],
                shapes: &b.shapes,
                mode: self.manifold,
            };
            let walls = &self.walls;
            pool.run(tasks, &|task| {
                // SAFETY (every range below): chunks of one list are disjoint, each task owns
                // one chunk of one list and one stats slot.
                let stat = unsafe { &mut stats.range(task..task + 1)[0] };
                let s = if task < t1 {
                    let r = parallel::chunk_range(task, np, c);
                    let (pairs, roll, out) = unsafe {
                        (
                            sphere_pairs.range(r.clone()),
                            rolling_state.range(r.clone()),
                            out_sp.range(r),
                        )
                    };
                    match (friction, rolling) {
                        (false, false) => {
                            forces::sphere_pairs_store::<false, false>(pairs, roll, bodies, out, &p)
                        }
                        (true, false) => {
                            forces::sphere_pairs_store::<true, false>(pairs, roll, bodies, out, &p)
                        }
                        (false, true) => {
                            forces::sphere_pairs_store::<false, true>(pairs, roll, bodies, out, &p)
                        }
                        (true, true) => {
                            forces::sphere_pairs_store::<true, true>(pairs, roll, bodies, out, &p)
                        }
                    }
                } else if task < t1 + t2 {
                    let r = parallel::chunk_range(task - t1, nw, c);
                    let (list, out) = unsafe { (walls_list.range(r.clone()), out_w.range(r)) };
                    match (wall_friction, rolling) {
                        (false, false) => {
                            forces::sphere_walls_store::<false, false>(list, bodies, walls, out, &p)
                        }
                        (true, false) => {
                            forces::sphere_walls_store::<true, false>(list, bodies, walls, out, &p)
                        }
                        (false, true) => {
                            forces::sphere_walls_store::<false, true>(list, bodies, walls, out, &p)
                        }
                        (true, true) => {
                            forces::sphere_walls_store::<true, true>(list, bodies, walls, out, &p)
                        }
                    }
                } else if task < t1 + t2 + t3 {
                    let r = parallel::chunk_range(task - t1 - t2, nq, c);
                    let (list, out) = unsafe { (shape_pairs.range(r.clone()), out_q.range(r)) };
                    match (friction, rolling) {
                        (false, false) => {
                            forces::shape_pairs_store::<false, false>(list, &scene, out, &p)
                        }
                        (true, false) => {
                            forces::shape_pairs_store::<true, false>(list, &scene, out, &p)
                        }
                        (false, true) => {
                            forces::shape_pairs_store::<false, true>(list, &scene, out, &p)
                        }
                        (true, true) => {
                            forces::shape_pairs_store::<true, true>(list, &scene, out, &p)
                        }
                    }
                } else {
                    let r = parallel::chunk_range(task - t1 - t2 - t3, nqw, c);
                    let (list, out) = unsafe { (shape_walls.range(r.clone()), out_qw.range(r)) };
                    match (wall_friction, rolling) {
                        (false, false) => {
                            forces::shape_walls_store::<false, false>(list, &scene, walls, out, &p)
                        }
                        (true, false) => {
                            forces::shape_walls_store::<true, false>(list, &scene, walls, out, &p)
                        }
                        (false, true) => {
                            forces::shape_walls_store::<false, true>(list, &scene, walls, out, &p)
                        }
                        (true, true) => {
                            forces::shape_walls_store::<true, true>(list, &scene, walls, out, &p)
                        }
                    }
                };
                stat.contacts = s.contacts;
                stat.max = s.max_overlap;
            });
        }
        let mut pair_stats = LoopStats::default();
        let mut wall_stats = LoopStats::default();
        for (k, st) in par.chunk_stats[..tasks].iter().enumerate() {
            let target = if k < t1 || (t1 + t2..t1 + t2 + t3).contains(&k) {
                &mut pair_stats
            } else {
                &mut wall_stats
            };
            target.contacts += st.contacts;
            target.max_overlap = target.max_overlap.max(st.max);
        }
        // Sum per particle.
        {
            let adj = Adjacency {
                sphere_in_end: &par.sphere_in_end[..n],
                sphere_in: &par.sphere_in[..np],
                sphere_out_end: &par.sphere_out_end[..n],
                shape_in_end: &par.shape_in_end[..n],
                shape_in: &par.shape_in[..nq],
                shape_out_end: &par.shape_out_end[..n],
                wall_end: &par.wall_end[..n],
                shape_wall_end: &par.shape_wall_end[..n],
            };
            let outs = Outputs {
                sphere_pairs: &par.sphere_pairs_out[..np],
                sphere_walls: &par.sphere_walls_out[..nw],
                shape_pairs: &par.shape_pairs_out[..nq],
                shape_walls: &par.shape_walls_out[..nqw],
            };
            let wrenches = SharedSlice::new(&mut b.wrenches[..n]);
            let (st, wt) = (friction || rolling, wall_friction || rolling);
            pool.run(parallel::chunks(n, parallel::PARTICLE_CHUNK), &|k| {
                let r = parallel::chunk_range(k, n, parallel::PARTICLE_CHUNK);
                // SAFETY: chunk ranges are disjoint.
                let w = unsafe { wrenches.range(r.clone()) };
                forces::gather(r.start, w, &adj, &outs, st, wt);
            });
        }
        // Forces on the walls, in list order as the serial loops sum them.
        let mut on_walls = [DVec3::ZERO; WALL_COUNT];
        for (c, o) in b.wall_contacts[..nw]
            .iter()
            .zip(&par.sphere_walls_out[..nw])
        {
            if o.active != 0 {
                on_walls[c.wall as usize] -= o.force;
            }
        }
        if self.n_polyhedra > 0 {
            let mut shape_on = [DVec3::ZERO; WALL_COUNT];
            for (c, o) in b.shape_walls[..nqw].iter().zip(&par.shape_walls_out[..nqw]) {
                if o.active != 0 {
                    shape_on[c.wall as usize] -= o.force;
                }
            }
            for (w, f) in on_walls.iter_mut().zip(shape_on) {
                *w += f;
            }
        }
        (pair_stats, wall_stats, on_walls)
    }

    /// Zero the accumulators and run the force loops chosen for this scene.
    fn compute_forces(&mut self) -> (LoopStats, LoopStats, [DVec3; WALL_COUNT]) {
        let n = self.n;
        let p = LoopParams::new(&self.law, self.dt, self.lx);
        let b = &mut self.buf;
        b.wrenches[..n].fill(Wrench::default());
        let pairs = &mut b.sphere_pairs[..self.n_sphere_pairs];
        let rolling = &mut b.rolling[..self.n_sphere_pairs];
        let bodies = &b.bodies[..n];
        let wrenches = &mut b.wrenches[..n];
        let friction = self.law.has_friction();
        let rolling_on = self.law.has_rolling();
        let pair_stats = match (friction, rolling_on) {
            (false, false) => {
                forces::sphere_pairs::<false, false>(pairs, rolling, bodies, wrenches, &p)
            }
            (true, false) => {
                forces::sphere_pairs::<true, false>(pairs, rolling, bodies, wrenches, &p)
            }
            (false, true) => {
                forces::sphere_pairs::<false, true>(pairs, rolling, bodies, wrenches, &p)
            }
            (true, true) => {
                forces::sphere_pairs::<true, true>(pairs, rolling, bodies, wrenches, &p)
            }
        };
        let contacts = &mut b.wall_contacts[..self.n_wall_contacts];
        let wall_friction = self.law.has_wall_friction();
        let walls = &self.walls;
        let (mut on_walls, mut wall_stats) = match (wall_friction, rolling_on) {
            (false, false) => {
                forces::sphere_walls::<false, false>(contacts, bodies, walls, wrenches, &p)
            }
            (true, false) => {
                forces::sphere_walls::<true, false>(contacts, bodies, walls, wrenches, &p)
            }
            (false, true) => {
                forces::sphere_walls::<false, true>(contacts, bodies, walls, wrenches, &p)
            }
            (true, true) => {
                forces::sphere_walls::<true, true>(contacts, bodies, walls, wrenches, &p)
            }
        };
        let mut pair_stats = pair_stats;
        if self.n_polyhedra > 0 {
            let scene = ShapeScene {
                bodies,
                props: &b.props[..n],
                orientations: &b.orientations[..n],
                shapes: &b.shapes,
                mode: self.manifold,
            };
            let pairs = &mut b.shape_pairs[..self.n_shape_pairs];
            let s = match (friction, rolling_on) {
                (false, false) => forces::shape_pairs::<false, false>(pairs, &scene, wrenches, &p),
                (true, false) => forces::shape_pairs::<true, false>(pairs, &scene, wrenches, &p),
                (false, true) => forces::shape_pairs::<false, true>(pairs, &scene, wrenches, &p),
                (true, true) => forces::shape_pairs::<true, true>(pairs, &scene, wrenches, &p),
            };
            pair_stats.contacts += s.contacts;
            pair_stats.max_overlap = pair_stats.max_overlap.max(s.max_overlap);
            let contacts = &mut b.shape_walls[..self.n_shape_walls];
            let (forces_on, s) = match (wall_friction, rolling_on) {
                (false, false) => {
                    forces::shape_walls::<false, false>(contacts, &scene, walls, wrenches, &p)
                }
                (true, false) => {
                    forces::shape_walls::<true, false>(contacts, &scene, walls, wrenches, &p)
                }
                (false, true) => {
                    forces::shape_walls::<false, true>(contacts, &scene, walls, wrenches, &p)
                }
                (true, true) => {
                    forces::shape_walls::<true, true>(contacts, &scene, walls, wrenches, &p)
                }
            };
            for (w, f) in on_walls.iter_mut().zip(forces_on) {
                *w += f;
            }
            wall_stats.contacts += s.contacts;
            wall_stats.max_overlap = wall_stats.max_overlap.max(s.max_overlap);
        }
        (pair_stats, wall_stats, on_walls)
    }

    /// First half kick and drift of the walls; `velocity` becomes the end-of-step prediction.
    fn walls_half_kick_and_drift(&mut self, dt: f64) {
        for w in &mut self.walls {
            let n = w.plane.normal;
            let dv = match w.control {
                WallControl::Load { mass, load } => n * ((load + w.force.dot(n)) / mass * 0.5 * dt),
                WallControl::Kinematic => DVec3::ZERO,
            };
            w.half_velocity = w.velocity + dv;
            w.velocity = w.half_velocity + dv;
            w.plane.offset += w.half_velocity.dot(n) * dt;
            w.displacement += (w.half_velocity - n * w.half_velocity.dot(n)) * dt;
        }
    }

    /// Second half kick of the walls with the forces of this step.
    fn walls_half_kick(&mut self, dt: f64) {
        for w in &mut self.walls {
            if let WallControl::Load { mass, load } = w.control {
                let n = w.plane.normal;
                let accel = (load + w.force.dot(n)) / mass;
                w.velocity = w.half_velocity + n * (accel * 0.5 * dt);
            }
            w.half_velocity = w.velocity;
        }
    }

    /// Rebuild the neighbour lists now (also done automatically by [`ShearCell::step`]).
    /// On failure the previous lists and positions are kept.
    pub fn rebuild(&mut self) -> Result<()> {
        let n = self.n;
        let input = BuildInput {
            lx: self.lx,
            skin: self.skin,
            max_radius: self.max_radius,
            law: &self.law,
            walls: &self.walls,
        };
        let b = &mut self.buf;
        let old = OldLists {
            sphere_pairs: &b.sphere_pairs[..self.n_sphere_pairs],
            rolling: &b.rolling[..self.n_sphere_pairs],
            shape_pairs: &b.shape_pairs[..self.n_shape_pairs],
            walls: &b.wall_contacts[..self.n_wall_contacts],
            shape_walls: &b.shape_walls[..self.n_shape_walls],
        };
        let mut new = Lists {
            sphere_pairs: &mut b.sphere_pairs_spare,
            rolling: &mut b.rolling_spare,
            shape_pairs: &mut b.shape_pairs_spare,
            walls: &mut b.wall_contacts_spare,
            shape_walls: &mut b.shape_walls_spare,
        };
        let out = neighbour::build(
            &input,
            &b.bodies[..n],
            &b.props[..n],
            &mut b.bin_head,
            &mut b.bin_next,
            &old,
            &mut new,
        )?;
        core::mem::swap(&mut b.sphere_pairs, &mut b.sphere_pairs_spare);
        core::mem::swap(&mut b.rolling, &mut b.rolling_spare);
        core::mem::swap(&mut b.shape_pairs, &mut b.shape_pairs_spare);
        core::mem::swap(&mut b.wall_contacts, &mut b.wall_contacts_spare);
        core::mem::swap(&mut b.shape_walls, &mut b.shape_walls_spare);
        self.n_sphere_pairs = out.sphere_pairs;
        self.n_shape_pairs = out.shape_pairs;
        self.n_wall_contacts = out.wall_contacts;
        self.n_shape_walls = out.shape_wall_contacts;
        for (body, r) in b.bodies[..n]
            .iter_mut()
            .zip(b.reference_positions[..n].iter_mut())
        {
            body.position.x = neighbour::wrap_x(body.position.x, self.lx);
            *r = body.position;
        }
        self.index_lists();
        for (o, w) in self.wall_offsets_at_build.iter_mut().zip(&self.walls) {
            *o = w.plane.offset;
        }
        self.lx_at_build = self.lx;
        self.builds += 1;
        self.lists_valid = true;
        Ok(())
    }

    /// Rebuild the per-particle index of the lists the parallel step sums by.
    pub(crate) fn index_lists(&mut self) {
        let n = self.n;
        let b = &mut self.buf;
        if let Some(par) = b.parallel.as_mut() {
            let sp = &b.sphere_pairs[..self.n_sphere_pairs];
            let sp = sp.iter().map(|p| (p.i, p.j));
            index_pairs(
                sp,
                n,
                &mut par.sphere_in_end,
                &mut par.sphere_in,
                &mut par.sphere_out_end,
            );
            let qp = b.shape_pairs[..self.n_shape_pairs]
                .iter()
                .map(|p| (p.i, p.j));
            index_pairs(
                qp,
                n,
                &mut par.shape_in_end,
                &mut par.shape_in,
                &mut par.shape_out_end,
            );
            let w = b.wall_contacts[..self.n_wall_contacts]
                .iter()
                .map(|c| c.particle);
            index_entries(w, n, &mut par.wall_end);
            let qw = b.shape_walls[..self.n_shape_walls]
                .iter()
                .map(|c| c.particle);
            index_entries(qw, n, &mut par.shape_wall_end);
        }
    }

    // ----- crate-internal views for measurement ----------------------------------------

    pub(crate) fn sphere_pairs(&self) -> (&[SpherePair], &[RollingState]) {
        (
            &self.buf.sphere_pairs[..self.n_sphere_pairs],
            &self.buf.rolling[..self.n_sphere_pairs],
        )
    }

    pub(crate) fn wall_contact_list(&self) -> &[WallContact] {
        &self.buf.wall_contacts[..self.n_wall_contacts]
    }

    pub(crate) fn shape_pair_list(&self) -> &[ShapePair] {
        &self.buf.shape_pairs[..self.n_shape_pairs]
    }

    pub(crate) fn shape_wall_list(&self) -> &[ShapeWallContact] {
        &self.buf.shape_walls[..self.n_shape_walls]
    }

    pub(crate) fn walls(&self) -> &[Wall; WALL_COUNT] {
        &self.walls
    }
}

/// Per-particle index of a pair list sorted by `(i, j)`: for each particle the end of its
/// incoming pairs (as `j`) in `in_list`, the pair indices grouped by particle in increasing
/// order, and the end of its outgoing pairs (as `i`) in the list itself.
fn index_pairs(
    pairs: impl Iterator<Item = (u32, u32)> + Clone,
    n: usize,
    in_end: &mut [u32],
    in_list: &mut [u32],
    out_end: &mut [u32],
) {
    in_end[..n].fill(0);
    out_end[..n].fill(0);
    for (i, j) in pairs.clone() {
        in_end[j as usize] += 1;
        out_end[i as usize] += 1;
    }
    let (mut a, mut b) = (0u32, 0u32);
    for p in 0..n {
        a += in_end[p];
        in_end[p] = a - in_end[p]; // start, for filling
        b += out_end[p];
        out_end[p] = b;
    }
    for (k, (_, j)) in pairs.enumerate() {
        let slot = &mut in_end[j as usize];
        in_list[*slot as usize] = k as u32;
        *slot += 1; // ends up at the end of the group
    }
}

/// Per-particle end of the entries of a list sorted by particle.
fn index_entries(particles: impl Iterator<Item = u32>, n: usize, end: &mut [u32]) {
    end[..n].fill(0);
    for p in particles {
        end[p as usize] += 1;
    }
    let mut a = 0u32;
    for e in &mut end[..n] {
        a += *e;
        *e = a;
    }
}
