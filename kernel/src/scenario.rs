//! The paper's samples (Section 2.2, Table 1): particles of the paper's volume, created
//! non-contacting at random (seeded) positions in a column above the bottom wall.

use crate::cell::{CellDef, Probe, ShearCell};
use crate::contact::Manifold;
use crate::error::{Error, Result, non_negative, positive};
use crate::law::ContactLaw;
use crate::math::Rng;
use crate::particle::{PolyhedronDef, SPHERE, SphereDef};
use crate::protocol::ShearProtocol;
use crate::shape;
use crate::shape::polyhedron::ConvexPolyhedron;
use crate::storage::{Capacity, Storage};
use glam::{DQuat, DVec3};

/// Volume of the paper's particles, m³: a sharp regular tetrahedron of circumradius 0.5 cm
/// rounded by 0.05 cm inside its faces (core circumradius 0.35 cm), by the Steiner formula
/// `V_core + A r + M r² + 4/3 π r³` (see `docs/modelling-choices.md`).
pub fn paper_particle_volume() -> f64 {
    let rc = 0.35e-2;
    let r = 0.05e-2;
    let a = rc * libm::sqrt(8.0 / 3.0);
    let v_core = a * a * a / (6.0 * core::f64::consts::SQRT_2);
    let area = libm::sqrt(3.0) * a * a;
    let exterior = core::f64::consts::PI - libm::acos(1.0 / 3.0);
    let mean_width_term = 0.5 * 6.0 * a * exterior;
    v_core + area * r + mean_width_term * r * r + shape::sphere::volume(r)
}

/// Diameter of the sphere of the paper's particle volume (4.83 mm), m.
pub fn paper_sphere_diameter() -> f64 {
    2.0 * shape::sphere::radius_of_volume(paper_particle_volume())
}

/// Particles of the paper's samples.
pub const PAPER_PARTICLES: usize = 5000;

/// The paper's four samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Scenario {
    /// All spheres, dense preparation.
    SpheresDense = 0,
    /// All spheres, loose preparation.
    SpheresLoose = 1,
    /// Equal numbers of tetrahedra, octahedra and spheres, dense preparation.
    MixDense = 2,
    /// The mixture, loose preparation.
    MixLoose = 3,
}

impl Scenario {
    /// Whether the sample is the polyhedra mixture.
    pub fn is_mix(self) -> bool {
        matches!(self, Scenario::MixDense | Scenario::MixLoose)
    }
    /// Whether the preparation is dense.
    pub fn is_dense(self) -> bool {
        matches!(self, Scenario::SpheresDense | Scenario::MixDense)
    }
    /// Name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::SpheresDense => "spheres-dense",
            Scenario::SpheresLoose => "spheres-loose",
            Scenario::MixDense => "mix-dense",
            Scenario::MixLoose => "mix-loose",
        }
    }
    /// Parse a command-line name.
    pub fn from_name(name: &str) -> Option<Self> {
        [
            Scenario::SpheresDense,
            Scenario::SpheresLoose,
            Scenario::MixDense,
            Scenario::MixLoose,
        ]
        .into_iter()
        .find(|s| s.name() == name)
    }
}

/// Definition of a sample. Start from [`SampleDef::paper`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct SampleDef {
    /// Which of the paper's samples.
    pub scenario: Scenario,
    /// Number of particles.
    pub particles: usize,
    /// Cell side `L_x = L_y`, m (8 cm for spheres, 8.5 cm for the mixture in the paper).
    pub cell_length: f64,
    /// Seed of the random placement and size spread.
    pub seed: u64,
    /// Half-width of the uniform diameter spread of the all-spheres sample, as a fraction
    /// of the mean diameter (0.05: diameters within ±5 %); radii are then rescaled so that
    /// the total volume equals `particles ×` the paper's particle volume.
    pub size_spread: f64,
    /// Solid fraction of the column the particles are created in.
    pub initial_solid_fraction: f64,
    /// Particle solid density, kg/m³.
    pub density: f64,
    /// Neighbour-list skin as a fraction of the volume-equivalent diameter.
    pub skin_fraction: f64,
    /// Time step as a fraction of the shortest contact duration.
    pub time_step_fraction: f64,
    /// Contact law with friction on.
    pub law: ContactLaw,
}

impl SampleDef {
    /// The paper's sample for `scenario`, with this project's defaults for what it leaves
    /// open.
    pub fn paper(scenario: Scenario) -> Self {
        SampleDef {
            scenario,
            particles: PAPER_PARTICLES,
            cell_length: if scenario.is_mix() { 0.085 } else { 0.08 },
            seed: 1,
            size_spread: 0.05,
            initial_solid_fraction: if scenario.is_mix() { 0.25 } else { 0.3 },
            density: 2600.0,
            skin_fraction: 0.125,
            // The contact time of polyhedra counts the lever arm of a vertex contact (about
            // 3x shorter than the translational one). 0.15 of it puts the mix at 0.30 of the
            // stability limit of its contact network, the spheres' 0.12 puts them at 0.34
            // (docs/performance.md); the 1000-particle sweep (docs/accuracy.md) finds its
            // errors no larger than at 0.1.
            time_step_fraction: if scenario.is_mix() {
                0.15
            } else {
                // The accuracy sweep (docs/accuracy.md): with k_n = 4e4 N/m, 0.12 t_c is
                // within the sample-to-sample scatter of a run at 0.02 t_c.
                0.12
            },
            law: ContactLaw::PAPER,
        }
    }

    /// The paper's sample for `scenario` with `particles` particles in a cell scaled from the
    /// paper's by the cube root of the count (`L = L_paper (n / 5000)^(1/3)`), so that the
    /// creation column and the compressed sample keep the paper's proportions.
    pub fn scaled(scenario: Scenario, particles: usize) -> Self {
        let mut def = Self::paper(scenario);
        def.particles = particles;
        def.cell_length *= libm::cbrt(particles as f64 / PAPER_PARTICLES as f64);
        def
    }

    /// The storage a cell of this sample needs ([`Capacity::for_sample`]).
    pub fn capacity(&self) -> Capacity {
        Capacity::for_sample(self)
    }

    /// The mixture: equal numbers of tetrahedra, octahedra and spheres (particle `k` is a
    /// tetrahedron, an octahedron or a sphere as `k mod 3` is 0, 1 or 2), all of the paper's
    /// volume, at random positions and orientations.
    fn populate_mix<S: Storage>(&self, cell: &mut ShearCell<S>, rng: &mut Rng) -> Result<()> {
        let tetra = ConvexPolyhedron::paper_tetrahedron();
        let octa = ConvexPolyhedron::paper_octahedron();
        let r_max = tetra.bounding_radius().max(octa.bounding_radius());
        let sphere_r = 0.5 * paper_sphere_diameter();
        let before = cell.shapes().iter().filter(|s| s.is_some()).count();
        let t_id = cell.add_shape(tetra)?;
        let o_id = match cell.add_shape(octa) {
            Ok(id) => id,
            Err(e) => {
                cell.remove_shape(t_id);
                return Err(e);
            }
        };
        let result = place(cell, self, rng, r_max, |k| match k % 3 {
            0 => Kind::Polyhedron(t_id),
            1 => Kind::Polyhedron(o_id),
            _ => Kind::Sphere(sphere_r),
        });
        if let Err(e) = result {
            cell.remove_shape(o_id);
            cell.remove_shape(t_id);
            debug_assert_eq!(cell.shapes().iter().filter(|s| s.is_some()).count(), before);
            return Err(e);
        }
        cell.reorder_for_locality()?;
        let dt = self.time_step_fraction * cell.contact_time();
        cell.set_time_step(dt)
    }

    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        if self.particles == 0 {
            return Err(Error::OutOfRange("particles (must be at least 1)"));
        }
        positive(self.cell_length, "cell_length")?;
        non_negative(self.size_spread, "size_spread")?;
        if self.size_spread >= 0.5 {
            return Err(Error::OutOfRange("size_spread (must be below 0.5)"));
        }
        positive(self.initial_solid_fraction, "initial_solid_fraction")?;
        if self.initial_solid_fraction > 0.35 {
            return Err(Error::OutOfRange("initial_solid_fraction (at most 0.35)"));
        }
        positive(self.density, "density")?;
        positive(self.skin_fraction, "skin_fraction")?;
        positive(self.time_step_fraction, "time_step_fraction")?;
        if self.time_step_fraction > crate::cell::STABLE_FRACTION_OF_CONTACT_TIME {
            return Err(Error::OutOfRange(
                "time_step_fraction (at most 0.2 of the shortest contact duration)",
            ));
        }
        self.law.validate()
    }

    /// The protocol of this scenario.
    pub fn protocol(&self) -> ShearProtocol {
        let base = if self.scenario.is_dense() {
            ShearProtocol::dense()
        } else {
            ShearProtocol::loose()
        };
        ShearProtocol {
            law: self.law,
            ..base
        }
    }

    /// A short version of [`Self::protocol`] for benchmarks, profiles and tests: the bottom
    /// wall approaches at 0.5 m/s, the load change and friction come at 0.3 s and shear at
    /// the paper's rate starts at 0.35 s (a loaded, sheared sample in about 0.4 s of
    /// simulated time instead of 3 s).
    pub fn quick_protocol(&self) -> ShearProtocol {
        ShearProtocol {
            approach_velocity: 0.5,
            load_change_time: 0.3,
            friction_start_time: 0.3,
            shear_start_time: 0.35,
            ..self.protocol()
        }
    }

    /// Height of the creation column, m.
    pub fn column_height(&self) -> f64 {
        self.particles as f64 * paper_particle_volume()
            / (self.initial_solid_fraction * self.cell_length * self.cell_length)
    }

    /// The cell this sample is created in: bottom wall at `z = 0`, top wall at the column
    /// height (it stays there; the bottom wall rises under the load).
    pub fn cell_def(&self) -> CellDef {
        CellDef {
            length_x: self.cell_length,
            length_y: self.cell_length,
            bottom_z: 0.0,
            top_z: self.column_height(),
            law: self.law,
            skin: self.skin_fraction * paper_sphere_diameter(),
            time_step: 0.0,
            ..CellDef::default()
        }
    }

    /// Fill `cell` (created from [`SampleDef::cell_def`], empty) with the sample and set the
    /// time step. Fails with the cell unchanged when it is not empty or too small.
    pub fn populate<S: Storage>(&self, cell: &mut ShearCell<S>) -> Result<()> {
        self.validate()?;
        if !cell.is_empty() {
            return Err(Error::InvalidState("populate needs an empty cell"));
        }
        if cell.capacity().particles < self.particles {
            return Err(Error::CapacityExceeded("particles (for this sample)"));
        }
        let mut rng = Rng::new(self.seed);
        if self.scenario.is_mix() {
            return self.populate_mix(cell, &mut rng);
        }
        let d0 = paper_sphere_diameter();
        let target_volume = self.particles as f64 * paper_particle_volume();
        // Radii: uniform diameters within the spread (each from its own seeded stream, so a
        // radius does not depend on placement attempts), rescaled to the target volume.
        let radius_of = |k: u64| -> f64 {
            let mut r = Rng::new(self.seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15));
            0.5 * d0 * (1.0 + self.size_spread * r.range(-1.0, 1.0))
        };
        let mut volume = 0.0;
        for k in 0..self.particles as u64 {
            volume += shape::sphere::volume(radius_of(k));
        }
        let scale = libm::cbrt(target_volume / volume);
        let r_max = 0.5 * d0 * (1.0 + self.size_spread) * scale;
        place(cell, self, &mut rng, r_max, |k| {
            Kind::Sphere(radius_of(k as u64) * scale)
        })?;
        cell.reorder_for_locality()?;
        let dt = self.time_step_fraction * cell.contact_time();
        cell.set_time_step(dt)
    }
}

/// What the placement creates for particle `k`.
#[derive(Clone, Copy, Debug)]
enum Kind {
    Sphere(f64),
    Polyhedron(u32),
}

/// Random sequential addition of `def.particles` particles without contact (true shapes:
/// bounding spheres first, then the exact contact geometry), at random orientations, through
/// the cell's placement index. On failure the particles are removed again.
fn place<S: Storage>(
    cell: &mut ShearCell<S>,
    def: &SampleDef,
    rng: &mut Rng,
    r_max: f64,
    kind: impl Fn(usize) -> Kind,
) -> Result<()> {
    let l = def.cell_length;
    let (z0, z1) = (cell.bottom_z(), cell.top_z());
    let grid = cell.placement_grid(l, r_max)?;
    const ATTEMPTS: usize = 50_000;
    let mut manifold = Manifold::new();
    for k in 0..def.particles {
        let this = kind(k);
        let (radius, shape) = match this {
            Kind::Sphere(r) => (r, SPHERE),
            Kind::Polyhedron(id) => match cell.shape(id) {
                Some(s) => (s.bounding_radius(), id),
                None => return Err(Error::NoSuchObject("shape id")),
            },
        };
        let mut placed = None;
        for _ in 0..ATTEMPTS {
            let probe = Probe {
                shape,
                radius,
                position: DVec3::new(
                    rng.range(0.0, l),
                    rng.range(radius, l - radius),
                    rng.range(z0 + radius, z1 - radius),
                ),
                orientation: if shape == SPHERE {
                    DQuat::IDENTITY
                } else {
                    rng.rotation()
                },
            };
            if !cell.overlaps_placed(&grid, &probe, &mut manifold) {
                placed = Some((probe.position, probe.orientation));
                break;
            }
        }
        let Some((p, q)) = placed else {
            // Random addition jams in a small cell, where the walls exclude a large part of
            // the column from the centres: place on a lattice instead.
            cell.clear();
            return place_on_lattice(cell, def, rng, r_max, kind);
        };
        match add(cell, def, this, p, q) {
            Ok(i) => cell.index_placed(&grid, i),
            Err(e) => {
                cell.clear();
                return Err(e);
            }
        }
    }
    Ok(())
}

/// Add particle `kind` at `p` with orientation `q` (ignored for a sphere).
fn add<S: Storage>(
    cell: &mut ShearCell<S>,
    def: &SampleDef,
    kind: Kind,
    p: DVec3,
    q: DQuat,
) -> Result<usize> {
    match kind {
        Kind::Sphere(r) => cell.add_sphere(&SphereDef {
            position: p,
            radius: r,
            density: def.density,
            ..SphereDef::default()
        }),
        Kind::Polyhedron(id) => cell.add_polyhedron(&PolyhedronDef {
            shape: id,
            position: p,
            orientation: q,
            density: def.density,
            ..PolyhedronDef::default()
        }),
    }
}

/// The fallback of [`place`] when random addition jams (small cells, where the walls keep
/// the centres out of a large part of the column): the particles go to the sites of a
/// lattice of staggered layers whose sites lie at least the largest bounding diameter
/// `d = 2 r_max` apart (so no two bounding spheres meet). A layer is a grid of `n_x` sites
/// along the periodic `x` (spacing `s_x = L / n_x >= d`) by `n_y` between the side walls
/// (spacing `s_y >= d`); every other layer is shifted by half a spacing in `x` and `y`, so the
/// layers can be closer than `d` (the densest packing of this kind that fits). The sites are
/// taken in a seeded random order, each moved by a random jitter that keeps the distance, at
/// random orientations. It succeeds whenever the lattice has `def.particles` sites; on
/// failure the cell is left empty.
fn place_on_lattice<S: Storage>(
    cell: &mut ShearCell<S>,
    def: &SampleDef,
    rng: &mut Rng,
    r_max: f64,
    kind: impl Fn(usize) -> Kind,
) -> Result<()> {
    let jammed = Error::InvalidState(
        "could not place the particles without contact (not even on a lattice): lower the \
         initial solid fraction",
    );
    let l = def.cell_length;
    let (z0, z1) = (cell.bottom_z(), cell.top_z());
    let d = 2.0 * r_max;
    let (room_y, room_z) = (l - d, z1 - z0 - d);
    if !(room_y >= 0.0 && room_z >= 0.0 && l >= d) {
        return Err(jammed);
    }
    let nx = libm::floor(l / d) as usize;
    let sx = l / nx as f64;
    let ny = libm::floor(room_y / d) as usize + 1;
    let sy = if ny > 1 {
        room_y / (ny - 1) as f64
    } else {
        0.0
    };
    // The shifted layers: half a spacing along x and (with two or more rows) along y.
    let (ny_odd, oy) = if ny > 1 { (ny - 1, 0.5 * sy) } else { (1, 0.0) };
    let lateral = (0.5 * sx) * (0.5 * sx) + oy * oy;
    let sz = libm::sqrt((d * d - lateral).max(0.0)).max(0.5 * d);
    let nz = libm::floor(room_z / sz) as usize + 1;
    let (even, odd) = (nx * ny, nx * ny_odd);
    let sites = (nz.div_ceil(2))
        .checked_mul(even)
        .and_then(|e| (nz / 2).checked_mul(odd).and_then(|o| e.checked_add(o)));
    let Some(sites) = sites.filter(|s| *s >= def.particles) else {
        return Err(jammed);
    };
    // The smallest distance between sites, and the jitter that keeps it at least d.
    let mut nearest = sx.min(2.0 * sz).min(libm::sqrt(lateral + sz * sz));
    if ny > 1 {
        nearest = nearest.min(sy);
    }
    let jitter = 0.5 * (nearest - d).max(0.0) / libm::sqrt(3.0);
    // A seeded random order of the sites: k -> (a k + b) mod sites with a coprime to sites.
    let gcd = |mut a: usize, mut b: usize| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let mut stride = 1 + rng.below(sites);
    while gcd(stride, sites) != 1 {
        stride = stride % sites + 1;
    }
    let offset = rng.below(sites);
    for k in 0..def.particles {
        let site = ((stride as u128 * k as u128 + offset as u128) % sites as u128) as usize;
        let (pair, rest) = (site / (even + odd), site % (even + odd));
        let (layer, index, shift) = if rest < even {
            (2 * pair, rest, 0.0)
        } else {
            (2 * pair + 1, rest - even, 1.0)
        };
        let (ix, iy) = (index % nx, index / nx);
        let mut p = DVec3::new(
            sx * (ix as f64 + 0.5 * shift),
            r_max + sy * iy as f64 + oy * shift,
            z0 + r_max + sz * layer as f64,
        );
        p += DVec3::new(
            rng.range(-jitter, jitter),
            rng.range(-jitter, jitter),
            rng.range(-jitter, jitter),
        );
        // Walls: keep the centres a bounding radius inside (moving a centre back towards
        // its site never brings it closer to another).
        p.y = p.y.clamp(r_max, l - r_max);
        p.z = p.z.clamp(z0 + r_max, z1 - r_max);
        let kind = kind(k);
        let q = match kind {
            Kind::Sphere(_) => DQuat::IDENTITY,
            Kind::Polyhedron(_) => rng.rotation(),
        };
        if let Err(e) = add(cell, def, kind, p, q) {
            cell.clear();
            return Err(e);
        }
    }
    Ok(())
}
