//! The shear cell: owns the particle storage and runs one step.
//!
//! A step is one pass down the pipeline: half kick and drift, neighbour-list check (rebuild
//! when needed), contact forces, half kick. Measurements ([`crate::measure`]) read the state
//! and never change it; they cost nothing unless asked for.

use crate::blocks::{self, BlockLayout, COLOURS};
use crate::contact::ManifoldMode;
use crate::contact::Plane;
use crate::error::{Error, Result, finite, finite_vec, non_negative, positive};
use crate::forces::{self, LoopParams, LoopStats, ShapeScene, SharedWrenches, WrenchSink};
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
    /// Scratch of a neighbour build, one per sphere pair.
    pub sphere_order: S::Slab<u32>,
    /// Scratch of a neighbour build, one per polyhedron pair.
    pub shape_order: S::Slab<u32>,
    /// Scratch of a neighbour build, one per particle.
    pub particle_scratch: S::Slab<u32>,
    /// End of each block's sphere pairs (block order, see [`crate::blocks`]), one per bin.
    pub sphere_block_end: S::Slab<u32>,
    /// End of each block's polyhedron pairs, one per bin.
    pub shape_block_end: S::Slab<u32>,
    /// Buffers of the parallel step (`None`: the cell steps serially only).
    pub parallel: Option<ParallelBuffers<S>>,
}

/// Per-task results of a parallel phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct ChunkStats {
    /// Contacts counted by the task.
    pub contacts: usize,
    /// A maximum (displacement, overlap) or flag of the task.
    pub max: f64,
    /// Forces the task's contacts exert on each wall, N.
    pub wall_force: [DVec3; WALL_COUNT],
    /// Ranges of the wall-contact lists the task works on (sphere start, end, polyhedron
    /// start, end).
    pub entries: [u32; 4],
}

/// What the parallel step needs besides the serial buffers: one result slot per task of a
/// phase, at least [`ParallelBuffers::chunk_capacity`] of them.
pub struct ParallelBuffers<S: Storage> {
    /// Per-task results.
    pub chunk_stats: S::Slab<ChunkStats>,
}

impl<S: Storage> ParallelBuffers<S> {
    /// Tasks a phase can need for the given capacity (particle chunks or pair blocks).
    pub fn chunk_capacity(c: &Capacity) -> usize {
        parallel::chunks(c.particles, parallel::PARTICLE_CHUNK).max(c.bins.max(3)) + 4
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
        if self.sphere_order.len() != p || self.shape_order.len() != q {
            return Err(Error::BufferSize {
                what: "sphere_order / shape_order (must equal their pair lists)",
                needed: p,
                given: self.sphere_order.len(),
            });
        }
        if self.particle_scratch.len() != n {
            return Err(Error::BufferSize {
                what: "particle_scratch (must equal bodies.len())",
                needed: n,
                given: self.particle_scratch.len(),
            });
        }
        let bins = self.bin_head.len();
        if self.sphere_block_end.len() != bins || self.shape_block_end.len() != bins {
            return Err(Error::BufferSize {
                what: "sphere_block_end / shape_block_end (must equal bin_head.len())",
                needed: bins,
                given: self.sphere_block_end.len().min(self.shape_block_end.len()),
            });
        }
        if let Some(par) = &self.parallel {
            let need = parallel::chunks(n, parallel::PARTICLE_CHUNK).max(bins.max(3)) + 4;
            if par.chunk_stats.len() < need {
                return Err(Error::BufferSize {
                    what: "parallel chunk_stats",
                    needed: need,
                    given: par.chunk_stats.len(),
                });
            }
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
            sphere_order: vec![0u32; p].into_boxed_slice(),
            shape_order: vec![0u32; q].into_boxed_slice(),
            particle_scratch: vec![0u32; n].into_boxed_slice(),
            sphere_block_end: vec![0u32; capacity.bins.max(3)].into_boxed_slice(),
            shape_block_end: vec![0u32; capacity.bins.max(3)].into_boxed_slice(),
            parallel: Some(ParallelBuffers {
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
    sphere_order: [u32; P],
    shape_order: [u32; Q],
    particle_scratch: [u32; N],
    sphere_block_end: [u32; B],
    shape_block_end: [u32; B],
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
            sphere_order: [0; P],
            shape_order: [0; Q],
            particle_scratch: [0; N],
            sphere_block_end: [0; B],
            shape_block_end: [0; B],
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
            sphere_order: &mut self.sphere_order,
            shape_order: &mut self.shape_order,
            particle_scratch: &mut self.particle_scratch,
            sphere_block_end: &mut self.sphere_block_end,
            shape_block_end: &mut self.shape_block_end,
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
    /// Builds whose pair search ran on the host's threads (diagnostic; not in snapshots).
    parallel_searches: u64,
    pub(crate) lists_valid: bool,
    pub(crate) max_radius: f64,
    pub(crate) min_radius: f64,
    pub(crate) min_mass: f64,
    pub(crate) last: StepDiagnostics,
    /// Velocity gradient imposed on the walls and the periodic length, if any.
    pub(crate) imposed_gradient: Option<DMat3>,
    /// `L_x` at the last neighbour build.
    pub(crate) lx_at_build: f64,
    /// Blocks of the pair lists at the last build.
    pub(crate) blocks: BlockLayout,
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
            parallel_searches: 0,
            lists_valid: false,
            max_radius: 0.0,
            min_radius: f64::INFINITY,
            min_mass: f64::INFINITY,
            last: StepDiagnostics::default(),
            imposed_gradient: None,
            lx_at_build: def.length_x,
            blocks: BlockLayout::SINGLE,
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

    /// Neighbour builds since creation whose pair search ran on the host's threads (the
    /// others ran serially: no pool, a small cell, or a chunk overflowing its share of the
    /// pair lists). For tests and benchmarks.
    #[doc(hidden)]
    pub fn parallel_neighbour_searches(&self) -> u64 {
        self.parallel_searches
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
            self.rebuild_impl(pool)?;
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
        let wrenches = SharedSlice::new(&mut b.wrenches[..n]);
        let (props, reference) = (&b.props[..n], &b.reference_positions[..n]);
        pool.run(tasks, &|k| {
            let r = parallel::chunk_range(k, n, parallel::PARTICLE_CHUNK);
            // SAFETY: chunk ranges (and the one-element stats range k) are disjoint.
            let (bodies, wrenches, stat) = unsafe {
                (
                    bodies.range(r.clone()),
                    wrenches.range(r.clone()),
                    &mut stats.range(k..k + 1)[0],
                )
            };
            stat.max = if mixed {
                // SAFETY: as above.
                let q = unsafe { orientations.range(r.clone()) };
                integrate::kick_drift_mixed(
                    bodies,
                    &props[r.clone()],
                    q,
                    wrenches,
                    &reference[r],
                    dt,
                    g,
                )
            } else {
                integrate::kick_drift_spheres(
                    bodies,
                    &props[r.clone()],
                    wrenches,
                    &reference[r],
                    dt,
                    g,
                )
            };
            // The accumulators are read; clear them for this step's forces.
            wrenches.fill(Wrench::default());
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

    /// The scene the force tasks read and the lists they write (valid prefixes), borrowed
    /// apart.
    fn split_for_forces(&mut self) -> (ForceScene<'_>, ForceLists<'_, S>) {
        let n = self.n;
        let Buffers {
            bodies,
            props,
            orientations,
            shapes,
            wrenches,
            sphere_pairs,
            rolling,
            shape_pairs,
            wall_contacts,
            shape_walls,
            sphere_block_end,
            shape_block_end,
            parallel,
            ..
        } = &mut self.buf;
        let scene = ForceScene {
            shapes: ShapeScene {
                bodies: &bodies[..n],
                props: &props[..n],
                orientations: &orientations[..n],
                shapes,
                mode: self.manifold,
            },
            walls: &self.walls,
            p: LoopParams::new(&self.law, self.dt, self.lx),
            friction: self.law.has_friction(),
            wall_friction: self.law.has_wall_friction(),
            rolling: self.law.has_rolling(),
            polyhedra: self.n_polyhedra > 0,
        };
        let lists = ForceLists {
            wrenches: &mut wrenches[..n],
            sphere_pairs: &mut sphere_pairs[..self.n_sphere_pairs],
            rolling: &mut rolling[..self.n_sphere_pairs],
            shape_pairs: &mut shape_pairs[..self.n_shape_pairs],
            wall_contacts: &mut wall_contacts[..self.n_wall_contacts],
            shape_walls: &mut shape_walls[..self.n_shape_walls],
            sphere_block_end,
            shape_block_end,
            parallel: parallel.as_mut(),
        };
        (scene, lists)
    }

    /// The force phase on the host's threads: one colour of blocks at a time, the blocks of
    /// a colour concurrently (they touch disjoint particles), then the wall contacts by
    /// particle chunk. Every particle receives its forces in the order of the serial step.
    fn compute_forces_parallel(
        &mut self,
        pool: &dyn ParallelFor,
    ) -> (LoopStats, LoopStats, [DVec3; WALL_COUNT]) {
        let (n, layout) = (self.n, self.blocks);
        let (
            scene,
            ForceLists {
                wrenches,
                sphere_pairs,
                rolling,
                shape_pairs,
                wall_contacts,
                shape_walls,
                sphere_block_end,
                shape_block_end,
                parallel,
            },
        ) = self.split_for_forces();
        let par = parallel.expect("checked by step_parallel");
        let mut pair_stats = LoopStats::default();
        {
            let (sphere_ends, shape_ends) = (sphere_block_end, shape_block_end);
            let sphere_pairs = SharedSlice::new(sphere_pairs);
            let rolling = SharedSlice::new(rolling);
            let shape_pairs = SharedSlice::new(shape_pairs);
            // SAFETY: during these phases the accumulators are reached only through `sink`,
            // and concurrent tasks touch disjoint particles: the blocks of one colour have
            // disjoint footprints (see `crate::blocks`).
            let sink = unsafe { SharedWrenches::new(wrenches) };
            for colour in 0..COLOURS {
                let slots = layout.colour_slots(colour);
                if slots.is_empty() {
                    continue;
                }
                let stats = SharedSlice::new(&mut par.chunk_stats[..slots.len()]);
                pool.run(slots.len(), &|t| {
                    let slot = slots.start + t;
                    let (rs, rq) = (
                        blocks::slot_range(sphere_ends, slot),
                        blocks::slot_range(shape_ends, slot),
                    );
                    // SAFETY: slots are disjoint ranges of the lists; one stats slot per task.
                    let (pairs, roll, shapes, stat) = unsafe {
                        (
                            sphere_pairs.range(rs.clone()),
                            rolling.range(rs),
                            shape_pairs.range(rq),
                            &mut stats.range(t..t + 1)[0],
                        )
                    };
                    let mut sink = sink;
                    let s = scene.pair_block(pairs, roll, shapes, &mut sink);
                    stat.contacts = s.contacts;
                    stat.max = s.max_overlap;
                });
                for st in &par.chunk_stats[..slots.len()] {
                    pair_stats.contacts += st.contacts;
                    pair_stats.max_overlap = pair_stats.max_overlap.max(st.max);
                }
            }
        }
        // Wall contacts by particle chunk; their lists are sorted by particle.
        let tasks = parallel::chunks(n, parallel::PARTICLE_CHUNK);
        for (k, st) in par.chunk_stats[..tasks].iter_mut().enumerate() {
            let r = parallel::chunk_range(k, n, parallel::PARTICLE_CHUNK);
            let rw = particle_span(wall_contacts, r.clone(), |c| c.particle);
            let rq = particle_span(shape_walls, r, |c| c.particle);
            st.entries = [rw.start, rw.end, rq.start, rq.end].map(|v| v as u32);
        }
        {
            let walls_list = SharedSlice::new(wall_contacts);
            let shape_walls = SharedSlice::new(shape_walls);
            // SAFETY: as above; chunks own disjoint particle ranges.
            let sink = unsafe { SharedWrenches::new(wrenches) };
            let stats = SharedSlice::new(&mut par.chunk_stats[..tasks]);
            pool.run(tasks, &|k| {
                // SAFETY: one stats slot per task; chunks own disjoint particle ranges, hence
                // disjoint ranges of the lists.
                let stat = unsafe { &mut stats.range(k..k + 1)[0] };
                let [a, b, c, d] = stat.entries.map(|v| v as usize);
                // SAFETY: as above.
                let (list, shape_list) =
                    unsafe { (walls_list.range(a..b), shape_walls.range(c..d)) };
                let mut sink = sink;
                let (on, s) = scene.wall_chunk(list, shape_list, &mut sink);
                stat.contacts = s.contacts;
                stat.max = s.max_overlap;
                stat.wall_force = on;
            });
        }
        let mut wall_stats = LoopStats::default();
        let mut on_walls = [DVec3::ZERO; WALL_COUNT];
        for st in &par.chunk_stats[..tasks] {
            wall_stats.contacts += st.contacts;
            wall_stats.max_overlap = wall_stats.max_overlap.max(st.max);
            for (w, f) in on_walls.iter_mut().zip(st.wall_force) {
                *w += f;
            }
        }
        (pair_stats, wall_stats, on_walls)
    }

    /// Zero the accumulators and run the force loops, block by block in colour order, then
    /// the wall contacts chunk by chunk (the order the parallel step uses).
    fn compute_forces(&mut self) -> (LoopStats, LoopStats, [DVec3; WALL_COUNT]) {
        let (n, layout) = (self.n, self.blocks);
        let (
            scene,
            ForceLists {
                wrenches,
                sphere_pairs,
                rolling,
                shape_pairs,
                wall_contacts,
                shape_walls,
                sphere_block_end,
                shape_block_end,
                ..
            },
        ) = self.split_for_forces();
        wrenches.fill(Wrench::default());
        let mut pair_stats = LoopStats::default();
        for colour in 0..COLOURS {
            for slot in layout.colour_slots(colour) {
                let rs = blocks::slot_range(sphere_block_end, slot);
                let rq = blocks::slot_range(shape_block_end, slot);
                let s = scene.pair_block(
                    &mut sphere_pairs[rs.clone()],
                    &mut rolling[rs],
                    &mut shape_pairs[rq],
                    wrenches,
                );
                pair_stats.contacts += s.contacts;
                pair_stats.max_overlap = pair_stats.max_overlap.max(s.max_overlap);
            }
        }
        let mut wall_stats = LoopStats::default();
        let mut on_walls = [DVec3::ZERO; WALL_COUNT];
        let (list, shape_list) = (wall_contacts, shape_walls);
        for k in 0..parallel::chunks(n, parallel::PARTICLE_CHUNK) {
            let r = parallel::chunk_range(k, n, parallel::PARTICLE_CHUNK);
            let rw = particle_span(list, r.clone(), |c| c.particle);
            let rq = particle_span(shape_list, r, |c| c.particle);
            let (on, s) = scene.wall_chunk(&mut list[rw], &mut shape_list[rq], wrenches);
            wall_stats.contacts += s.contacts;
            wall_stats.max_overlap = wall_stats.max_overlap.max(s.max_overlap);
            for (w, f) in on_walls.iter_mut().zip(on) {
                *w += f;
            }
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
        self.rebuild_impl(None)
    }

    /// The neighbour build, its pair search and its scatter into block order in parallel
    /// when `pool` is given (the same lists either way).
    fn rebuild_impl(&mut self, pool: Option<&dyn ParallelFor>) -> Result<()> {
        let n = self.n;
        let (np, nq) = (self.n_sphere_pairs, self.n_shape_pairs);
        let input = BuildInput {
            lx: self.lx,
            skin: self.skin,
            max_radius: self.max_radius,
            law: &self.law,
            walls: &self.walls,
        };
        let b = &mut self.buf;
        // The current pair lists are in block order: index them in (i, j) order for the
        // merge of histories.
        {
            let pairs = &b.sphere_pairs[..np];
            let key = |k: usize| (pairs[k].i, pairs[k].j);
            blocks::sort_by_key(key, np, n, &mut b.particle_scratch, &mut b.sphere_order);
            let pairs = &b.shape_pairs[..nq];
            let key = |k: usize| (pairs[k].i, pairs[k].j);
            blocks::sort_by_key(key, nq, n, &mut b.particle_scratch, &mut b.shape_order);
        }
        let old = OldLists {
            sphere_pairs: &b.sphere_pairs[..np],
            sphere_order: &b.sphere_order[..np],
            rolling: &b.rolling[..np],
            shape_pairs: &b.shape_pairs[..nq],
            shape_order: &b.shape_order[..nq],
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
        let searched = match (pool, &mut b.parallel) {
            (Some(pool), Some(par)) => search_pairs_parallel(
                pool,
                &input,
                &b.bodies[..n],
                &b.props[..n],
                &mut b.bin_head,
                &mut b.bin_next,
                &old,
                &mut new,
                &mut par.chunk_stats,
            )?,
            _ => None,
        };
        let out = match searched {
            Some((sphere_pairs, shape_pairs)) => {
                self.parallel_searches += 1;
                let (wall_contacts, shape_wall_contacts) = neighbour::wall_candidates(
                    &input,
                    &b.bodies[..n],
                    &b.props[..n],
                    &old,
                    new.walls,
                    new.shape_walls,
                )?;
                neighbour::BuildOutput {
                    sphere_pairs,
                    shape_pairs,
                    wall_contacts,
                    shape_wall_contacts,
                }
            }
            None => neighbour::build(
                &input,
                &b.bodies[..n],
                &b.props[..n],
                &mut b.bin_head,
                &mut b.bin_next,
                &old,
                &mut new,
            )?,
        };
        core::mem::swap(&mut b.wall_contacts, &mut b.wall_contacts_spare);
        core::mem::swap(&mut b.shape_walls, &mut b.shape_walls_spare);
        self.n_sphere_pairs = out.sphere_pairs;
        self.n_shape_pairs = out.shape_pairs;
        self.n_wall_contacts = out.wall_contacts;
        self.n_shape_walls = out.shape_wall_contacts;
        let (mut y0, mut y1, mut z0, mut z1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (body, r) in b.bodies[..n]
            .iter_mut()
            .zip(b.reference_positions[..n].iter_mut())
        {
            body.position.x = neighbour::wrap_x(body.position.x, self.lx);
            *r = body.position;
            y0 = y0.min(r.y);
            y1 = y1.max(r.y);
            z0 = z0.min(r.z);
            z1 = z1.max(r.z);
        }
        // Block order of the new pair lists (built in (i, j) order into the spare halves).
        let cutoff = 2.0 * self.max_radius + self.skin;
        let mut layout = if n == 0 {
            BlockLayout::SINGLE
        } else {
            BlockLayout::new(
                self.lx,
                (y0, y1),
                (z0, z1),
                cutoff,
                b.sphere_block_end.len(),
            )
        };
        let refs = &b.reference_positions[..n];
        let (np, nq) = (out.sphere_pairs, out.shape_pairs);
        loop {
            let spare = &b.sphere_pairs_spare[..np];
            let ok = blocks::block_order(
                &layout,
                refs,
                |k| (spare[k].i, spare[k].j),
                np,
                &mut b.sphere_block_end,
                &mut b.sphere_order,
            ) && {
                let spare = &b.shape_pairs_spare[..nq];
                blocks::block_order(
                    &layout,
                    refs,
                    |k| (spare[k].i, spare[k].j),
                    nq,
                    &mut b.shape_block_end,
                    &mut b.shape_order,
                )
            };
            if ok {
                break;
            }
            // A pair reaching across more than one block (cannot happen for pairs within
            // the cut-off; kept as a guard): one block is always valid.
            layout = BlockLayout::SINGLE;
        }
        match pool {
            Some(pool) => {
                let sphere_pairs = SharedSlice::new(&mut b.sphere_pairs[..np]);
                let rolling = SharedSlice::new(&mut b.rolling[..np]);
                let shape_pairs = SharedSlice::new(&mut b.shape_pairs[..nq]);
                let (order, spare, rolling_spare) = (
                    &b.sphere_order[..np],
                    &b.sphere_pairs_spare[..np],
                    &b.rolling_spare[..np],
                );
                let (shape_order, shape_spare) = (&b.shape_order[..nq], &b.shape_pairs_spare[..nq]);
                let (ts, tq) = (
                    parallel::chunks(np, SCATTER_CHUNK),
                    parallel::chunks(nq, SCATTER_CHUNK),
                );
                pool.run(ts + tq, &|t| {
                    if t < ts {
                        for k in parallel::chunk_range(t, np, SCATTER_CHUNK) {
                            let to = order[k] as usize;
                            // SAFETY: `order` is a permutation of `0..np` (block_order), so
                            // no two items write the same entry.
                            unsafe {
                                sphere_pairs.range(to..to + 1)[0] = spare[k];
                                rolling.range(to..to + 1)[0] = rolling_spare[k];
                            }
                        }
                    } else {
                        for k in parallel::chunk_range(t - ts, nq, SCATTER_CHUNK) {
                            let to = shape_order[k] as usize;
                            // SAFETY: as above, a permutation of `0..nq`.
                            unsafe { shape_pairs.range(to..to + 1)[0] = shape_spare[k] };
                        }
                    }
                });
            }
            None => {
                for k in 0..np {
                    let to = b.sphere_order[k] as usize;
                    b.sphere_pairs[to] = b.sphere_pairs_spare[k];
                    b.rolling[to] = b.rolling_spare[k];
                }
                for k in 0..nq {
                    let to = b.shape_order[k] as usize;
                    b.shape_pairs[to] = b.shape_pairs_spare[k];
                }
            }
        }
        self.blocks = layout;
        for (o, w) in self.wall_offsets_at_build.iter_mut().zip(&self.walls) {
            *o = w.plane.offset;
        }
        self.lx_at_build = self.lx;
        self.builds += 1;
        self.lists_valid = true;
        Ok(())
    }

    /// The blocks the pair lists are ordered by since the last build (see [`crate::blocks`]).
    pub fn block_layout(&self) -> BlockLayout {
        self.blocks
    }

    /// Self-check of the block colouring: the number of particles that two blocks of one
    /// colour would both touch (0 for a valid layout; a non-zero count would be a data race
    /// in the parallel step). For tests.
    #[cfg(feature = "alloc")]
    #[doc(hidden)]
    pub fn block_colouring_conflicts(&self) -> usize {
        let mut owner = alloc::vec![usize::MAX; self.n];
        let mut conflicts = 0;
        for colour in 0..COLOURS {
            owner.fill(usize::MAX);
            for slot in self.blocks.colour_slots(colour) {
                let rs = blocks::slot_range(&self.buf.sphere_block_end, slot);
                let rq = blocks::slot_range(&self.buf.shape_block_end, slot);
                let sphere = self.buf.sphere_pairs[rs].iter().map(|p| (p.i, p.j));
                let shape = self.buf.shape_pairs[rq].iter().map(|p| (p.i, p.j));
                for (i, j) in sphere.chain(shape) {
                    for p in [i as usize, j as usize] {
                        if owner[p] != usize::MAX && owner[p] != slot {
                            conflicts += 1;
                        }
                        owner[p] = slot;
                    }
                }
            }
        }
        conflicts
    }

    /// Recount the block ends of the pair lists (stored in block order) from the positions
    /// at the last build, e.g. after restoring a snapshot.
    pub(crate) fn recount_blocks(&mut self) {
        let n = self.n;
        let b = &mut self.buf;
        let refs = &b.reference_positions[..n];
        let layout = self.blocks;
        let valid = layout.is_valid(b.sphere_block_end.len());
        let pairs = &b.sphere_pairs[..self.n_sphere_pairs];
        let ok = valid
            && blocks::count_blocks(
                &layout,
                refs,
                |k| (pairs[k].i, pairs[k].j),
                pairs.len(),
                &mut b.sphere_block_end,
            );
        let shapes = &b.shape_pairs[..self.n_shape_pairs];
        let ok = ok
            && blocks::count_blocks(
                &layout,
                refs,
                |k| (shapes[k].i, shapes[k].j),
                shapes.len(),
                &mut b.shape_block_end,
            );
        if !ok {
            // Not in block order: rebuild before the next step.
            self.lists_valid = false;
            self.blocks = BlockLayout::SINGLE;
            b.sphere_block_end[0] = self.n_sphere_pairs as u32;
            b.shape_block_end[0] = self.n_shape_pairs as u32;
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

/// What the force tasks of a step write: accumulators and lists (valid prefixes).
struct ForceLists<'a, S: Storage> {
    wrenches: &'a mut [Wrench],
    sphere_pairs: &'a mut [SpherePair],
    rolling: &'a mut [RollingState],
    shape_pairs: &'a mut [ShapePair],
    wall_contacts: &'a mut [WallContact],
    shape_walls: &'a mut [ShapeWallContact],
    sphere_block_end: &'a [u32],
    shape_block_end: &'a [u32],
    parallel: Option<&'a mut ParallelBuffers<S>>,
}

/// What every force task of a step reads, and the feature choices hoisted out of its loops.
struct ForceScene<'a> {
    shapes: ShapeScene<'a>,
    walls: &'a [Wall; WALL_COUNT],
    p: LoopParams,
    friction: bool,
    wall_friction: bool,
    rolling: bool,
    polyhedra: bool,
}

impl ForceScene<'_> {
    /// The pairs of one block: sphere pairs, then polyhedron pairs.
    fn pair_block(
        &self,
        pairs: &mut [SpherePair],
        rolling: &mut [RollingState],
        shapes: &mut [ShapePair],
        sink: &mut (impl WrenchSink + ?Sized),
    ) -> LoopStats {
        let (bodies, p) = (self.shapes.bodies, &self.p);
        let mut stats = match (self.friction, self.rolling) {
            (false, false) => forces::sphere_pairs::<false, false>(pairs, rolling, bodies, sink, p),
            (true, false) => forces::sphere_pairs::<true, false>(pairs, rolling, bodies, sink, p),
            (false, true) => forces::sphere_pairs::<false, true>(pairs, rolling, bodies, sink, p),
            (true, true) => forces::sphere_pairs::<true, true>(pairs, rolling, bodies, sink, p),
        };
        if self.polyhedra && !shapes.is_empty() {
            let scene = &self.shapes;
            let s = match (self.friction, self.rolling) {
                (false, false) => forces::shape_pairs::<false, false>(shapes, scene, sink, p),
                (true, false) => forces::shape_pairs::<true, false>(shapes, scene, sink, p),
                (false, true) => forces::shape_pairs::<false, true>(shapes, scene, sink, p),
                (true, true) => forces::shape_pairs::<true, true>(shapes, scene, sink, p),
            };
            stats.contacts += s.contacts;
            stats.max_overlap = stats.max_overlap.max(s.max_overlap);
        }
        stats
    }

    /// The wall contacts of one chunk of particles: sphere contacts, then polyhedron
    /// contacts; returns the force on each wall and the statistics.
    fn wall_chunk(
        &self,
        list: &mut [WallContact],
        shape_list: &mut [ShapeWallContact],
        sink: &mut (impl WrenchSink + ?Sized),
    ) -> ([DVec3; WALL_COUNT], LoopStats) {
        let (bodies, walls, p) = (self.shapes.bodies, self.walls, &self.p);
        let (mut on, mut stats) = match (self.wall_friction, self.rolling) {
            (false, false) => forces::sphere_walls::<false, false>(list, bodies, walls, sink, p),
            (true, false) => forces::sphere_walls::<true, false>(list, bodies, walls, sink, p),
            (false, true) => forces::sphere_walls::<false, true>(list, bodies, walls, sink, p),
            (true, true) => forces::sphere_walls::<true, true>(list, bodies, walls, sink, p),
        };
        if self.polyhedra && !shape_list.is_empty() {
            let scene = &self.shapes;
            let (q_on, s) = match (self.wall_friction, self.rolling) {
                (false, false) => {
                    forces::shape_walls::<false, false>(shape_list, scene, walls, sink, p)
                }
                (true, false) => {
                    forces::shape_walls::<true, false>(shape_list, scene, walls, sink, p)
                }
                (false, true) => {
                    forces::shape_walls::<false, true>(shape_list, scene, walls, sink, p)
                }
                (true, true) => {
                    forces::shape_walls::<true, true>(shape_list, scene, walls, sink, p)
                }
            };
            for (w, f) in on.iter_mut().zip(q_on) {
                *w += f;
            }
            stats.contacts += s.contacts;
            stats.max_overlap = stats.max_overlap.max(s.max_overlap);
        }
        (on, stats)
    }
}

/// Pair entries per work item of the parallel scatter into block order.
const SCATTER_CHUNK: usize = 2048;

/// The pair search of a neighbour build on the host's threads: particle chunks search into
/// equal regions of the spare lists, which are then closed up in chunk order. The lists are
/// the serial search's, entry for entry. `Ok(None)` when a region overflowed or a chunk
/// failed (the caller then runs the serial build, which gives the serial error, if any);
/// an error only from binning.
#[allow(clippy::too_many_arguments)]
fn search_pairs_parallel(
    pool: &dyn ParallelFor,
    input: &neighbour::BuildInput<'_>,
    bodies: &[Body],
    props: &[BodyProps],
    bin_head: &mut [u32],
    bin_next: &mut [u32],
    old: &neighbour::OldLists<'_>,
    new: &mut neighbour::Lists<'_>,
    chunk_stats: &mut [ChunkStats],
) -> Result<Option<(usize, usize)>> {
    let n = bodies.len();
    let tasks = parallel::chunks(n, parallel::PARTICLE_CHUNK);
    if tasks < 2 || chunk_stats.len() < tasks {
        return Ok(None);
    }
    let grid = neighbour::bin(input, bodies, bin_head, bin_next)?;
    let (head, next) = (&*bin_head, &*bin_next);
    let (region, shape_region) = (
        new.sphere_pairs.len() / tasks,
        new.shape_pairs.len() / tasks,
    );
    {
        let sphere_pairs = SharedSlice::new(&mut new.sphere_pairs[..region * tasks]);
        let rolling = SharedSlice::new(&mut new.rolling[..region * tasks]);
        let shape_pairs = SharedSlice::new(&mut new.shape_pairs[..shape_region * tasks]);
        let stats = SharedSlice::new(&mut chunk_stats[..tasks]);
        pool.run(tasks, &|k| {
            let r = parallel::chunk_range(k, n, parallel::PARTICLE_CHUNK);
            // SAFETY: each task has its own region of each list and its own stats slot.
            let (out, stat) = unsafe {
                (
                    neighbour::PairOut {
                        sphere_pairs: sphere_pairs.range(k * region..(k + 1) * region),
                        rolling: rolling.range(k * region..(k + 1) * region),
                        shape_pairs: shape_pairs.range(k * shape_region..(k + 1) * shape_region),
                    },
                    &mut stats.range(k..k + 1)[0],
                )
            };
            let found =
                neighbour::search_pairs(input, &grid, head, next, bodies, props, old, r, out);
            (stat.max, stat.entries) = match found {
                Ok((s, q)) => (0.0, [s as u32, q as u32, 0, 0]),
                Err(_) => (1.0, [0; 4]),
            };
        });
    }
    let stats = &chunk_stats[..tasks];
    if stats.iter().any(|s| s.max != 0.0) {
        return Ok(None);
    }
    // Close the regions up, in chunk order (each moves down or stays).
    let (mut ns, mut nq) = (0usize, 0usize);
    for (k, st) in stats.iter().enumerate() {
        let (s, q) = (st.entries[0] as usize, st.entries[1] as usize);
        let (from, shape_from) = (k * region, k * shape_region);
        new.sphere_pairs.copy_within(from..from + s, ns);
        new.rolling.copy_within(from..from + s, ns);
        new.shape_pairs.copy_within(shape_from..shape_from + q, nq);
        ns += s;
        nq += q;
    }
    Ok(Some((ns, nq)))
}

/// Range of the entries of particles `r` in a list sorted by particle.
fn particle_span<T>(
    list: &[T],
    r: core::ops::Range<usize>,
    particle: impl Fn(&T) -> u32,
) -> core::ops::Range<usize> {
    let start = list.partition_point(|e| (particle(e) as usize) < r.start);
    let end = start + list[start..].partition_point(|e| (particle(e) as usize) < r.end);
    start..end
}
