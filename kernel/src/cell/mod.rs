//! The shear cell: it owns the particle storage ([`buffers`]) and the scalar state
//! ([`CellState`]), offers the public API (particles, walls, law and time: `particles.rs`,
//! `controls.rs`) and runs one step (`step.rs`, with the neighbour build in `rebuild.rs`).
//!
//! A step is one pass down one pipeline of phases: half kick and drift, neighbour-list check
//! (rebuild when needed), contact forces, half kick. Each phase is a set of work items; the
//! serial step runs them in order on the calling thread and the parallel step hands them to
//! the host's threads (see [`crate::parallel::Schedule`]), so both run the same code.
//! Measurements ([`crate::measure`]) read the state and never change it; they cost nothing
//! unless asked for.

mod bound;
mod buffers;
mod controls;
mod particles;
mod placement;
mod rebuild;
mod step;

pub(crate) use buffers::ChunkStats;
pub use buffers::{Buffers, FixedBuffers};
pub(crate) use placement::Probe;

use crate::blocks::BlockLayout;
use crate::contact::{ManifoldMode, Plane};
use crate::error::{Error, Result, finite, finite_vec, non_negative, positive};
use crate::law::ContactLaw;
use crate::neighbour::{RollingState, ShapePair, ShapeWallContact, SpherePair, SphereWallContact};
use crate::storage::Storage;
use crate::vector::VectorUnits;
use crate::wall::{WALL_COUNT, Wall};
use glam::{DMat3, DVec3};

/// Fraction of the smallest contact duration accepted as a time step: velocity Verlet is
/// unstable beyond `2/ω ≈ 0.64 t_c` for an isolated pair; many simultaneous contacts and
/// rotational coupling lower that, so steps above `0.2 t_c` are refused
/// (see `docs/modelling-choices.md`).
pub const STABLE_FRACTION_OF_CONTACT_TIME: f64 = 0.2;

/// Default time step as a fraction of the smallest contact duration (`t_c / 25`).
pub const DEFAULT_FRACTION_OF_CONTACT_TIME: f64 = 0.04;

/// Default admissible overlap, as a fraction of the contact scale (the smallest sphere radius
/// or polyhedron inscribed radius of the cell): a step that could take any overlap beyond it
/// is refused (see [`ShearCell::set_admissible_overlap`]).
pub const DEFAULT_ADMISSIBLE_OVERLAP: f64 = 0.5;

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

/// What the last step saw.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct StepDiagnostics {
    /// Particle–particle pairs in contact.
    pub pair_contacts: usize,
    /// Particle–wall contacts (spheres and polyhedra).
    pub wall_contacts: usize,
    /// Largest overlap of the step divided by the smallest particle radius (a conservative
    /// measure of how deep contacts go; a polyhedron counts with its bounding radius).
    pub max_overlap_ratio: f64,
    /// Whether the neighbour lists were rebuilt during the step.
    pub rebuilt: bool,
}

/// The scalar state of a cell: everything a step reads besides the arrays. It is saved to
/// and restored from snapshots whole (see [`crate::snapshot`]), field by field in the order
/// written here; the snapshot code destructures it without `..`, so a new field that is not
/// saved fails to compile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CellState {
    /// Particles.
    pub n: usize,
    /// Entries of the sphere-pair list.
    pub n_sphere_pairs: usize,
    /// Entries of the sphere–wall list.
    pub n_sphere_walls: usize,
    /// Entries of the polyhedron-pair list.
    pub n_shape_pairs: usize,
    /// Entries of the polyhedron–wall list.
    pub n_shape_walls: usize,
    /// Polyhedra among the particles.
    pub n_polyhedra: usize,
    /// How polyhedral contacts are represented.
    pub manifold: ManifoldMode,
    /// Periodic length, m.
    pub lx: f64,
    /// The walls.
    pub walls: [Wall; WALL_COUNT],
    /// Wall offsets at the last neighbour build, m.
    pub wall_offsets_at_build: [f64; WALL_COUNT],
    /// The contact law.
    pub law: ContactLaw,
    /// Neighbour skin, m.
    pub skin: f64,
    /// Time step, s.
    pub dt: f64,
    /// Whether the time step follows the particles added.
    pub auto_dt: bool,
    /// Body force per unit mass, m/s².
    pub gravity: DVec3,
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Neighbour builds.
    pub builds: u64,
    /// Whether the neighbour lists are valid for the current particles and settings.
    pub lists_valid: bool,
    /// Largest particle radius, m.
    pub max_radius: f64,
    /// Smallest particle radius, m.
    pub min_radius: f64,
    /// Smallest effective mass a contact sees, kg.
    pub min_mass: f64,
    /// What the last step saw.
    pub last: StepDiagnostics,
    /// `L_x` at the last neighbour build, m.
    pub lx_at_build: f64,
    /// Blocks of the pair lists at the last build.
    pub blocks: BlockLayout,
    /// Velocity gradient imposed on the walls and the periodic length, if any, 1/s.
    pub imposed_gradient: Option<DMat3>,
}

/// A granular simple-shear cell: particles between walls, periodic in `x`.
pub struct ShearCell<S: Storage> {
    pub(crate) buf: Buffers<S>,
    pub(crate) state: CellState,
    /// How far any point of a particle can move in the next step (m), as the last step's
    /// second half kick found it; `None` after anything that changes the motion (then the
    /// step computes it first). Not in snapshots: it is derived.
    pub(crate) next_motion: Option<f64>,
    /// Steps since the host last changed the motion (creation, a restore, an edit): the
    /// deepest overlap of a step is the step's own from the second step on.
    pub(crate) steps_since_change: u32,
    /// The deepest overlap the last growth check saw (of the step before the last), m.
    pub(crate) overlap_before: f64,
    /// The admissible overlap as a fraction of the contact scale (a setting, not in
    /// snapshots; see [`ShearCell::admissible_overlap`]).
    pub(crate) overlap_fraction: f64,
    /// The contact scale: the smallest sphere radius or polyhedron inscribed radius, m
    /// (derived, not in snapshots).
    pub(crate) contact_scale: f64,
    /// Particles bound to the walls (derived from the zero inverse masses, not in snapshots;
    /// see [`ShearCell::bind_to_walls`]).
    pub(crate) bound: usize,
    /// Builds whose pair search ran on the host's threads (diagnostic; not in snapshots).
    #[cfg_attr(not(feature = "internals"), allow(dead_code))]
    parallel_searches: u64,
    /// The vector units the loops use (a setting, not in snapshots: it never changes the
    /// state, only the speed; see [`crate::vector`]).
    pub(crate) vector_units: VectorUnits,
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
            state: CellState {
                n: 0,
                n_sphere_pairs: 0,
                n_sphere_walls: 0,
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
                lx_at_build: def.length_x,
                blocks: BlockLayout::SINGLE,
                imposed_gradient: None,
            },
            next_motion: None,
            steps_since_change: 0,
            overlap_before: 0.0,
            overlap_fraction: DEFAULT_ADMISSIBLE_OVERLAP,
            contact_scale: f64::INFINITY,
            bound: 0,
            parallel_searches: 0,
            vector_units: VectorUnits::best(),
        })
    }

    /// The vector units the loops use: [`VectorUnits::best`] for a new cell.
    pub fn vector_units(&self) -> VectorUnits {
        self.vector_units
    }

    /// Choose the vector units the loops use. Every choice gives the same bits (see
    /// [`crate::vector`]); [`VectorUnits::Scalar`] forces the portable loops (to compare, or
    /// to measure them). Refused, with nothing changed, for units this processor lacks.
    pub fn set_vector_units(&mut self, units: VectorUnits) -> Result<()> {
        if !units.available() {
            return Err(Error::OutOfRange(
                "vector units (not available on this processor)",
            ));
        }
        self.vector_units = units;
        Ok(())
    }

    // ----- crate-internal views for measurement and snapshots -------------------------------

    pub(crate) fn sphere_pairs(&self) -> (&[SpherePair], &[RollingState]) {
        (
            &self.buf.sphere_pairs[..self.state.n_sphere_pairs],
            &self.buf.rolling[..self.state.n_sphere_pairs],
        )
    }

    pub(crate) fn sphere_wall_list(&self) -> &[SphereWallContact] {
        &self.buf.sphere_walls[..self.state.n_sphere_walls]
    }

    pub(crate) fn shape_pair_list(&self) -> &[ShapePair] {
        &self.buf.shape_pairs[..self.state.n_shape_pairs]
    }

    pub(crate) fn shape_wall_list(&self) -> &[ShapeWallContact] {
        &self.buf.shape_walls[..self.state.n_shape_walls]
    }

    pub(crate) fn walls(&self) -> &[Wall; WALL_COUNT] {
        &self.state.walls
    }

    /// What the polyhedral loops read (for the evaluations between steps).
    pub(crate) fn shape_scene(&self) -> crate::forces::ShapeScene<'_> {
        let n = self.state.n;
        crate::forces::ShapeScene {
            bodies: &self.buf.bodies[..n],
            props: &self.buf.props[..n],
            orientations: &self.buf.orientations[..n],
            shapes: &self.buf.shapes,
            mode: self.state.manifold,
            travel: &self.buf.travel[..n],
        }
    }
}
