//! Neighbour search: spatial bins with periodic `x`, and persistent neighbour lists with a
//! skin. Lists are rebuilt when any particle has moved more than half the skin since the
//! last build (or a wall has moved enough to matter); tangential and rolling history live in
//! the list entries and are carried across rebuilds by merging the old and new sorted lists.

use crate::cell::ChunkStats;
use crate::contact::polyhedron::PairCache;
use crate::contact::{MAX_MANIFOLD_POINTS, Plane};
use crate::error::{Error, Result};
use crate::law::{ContactLaw, PairConstants};
use crate::parallel::{self, ParallelFor, Schedule, SharedSlice};
use crate::particle::{Body, BodyProps, SPHERE};
use crate::wall::{WALL_COUNT, Wall};
use glam::DVec3;

/// A neighbour-list entry between two spheres `i < j`. The tangential history is the
/// accumulated tangential displacement of the Coulomb spring (zero when not in contact).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct SpherePair {
    /// First particle (the smaller index).
    pub i: u32,
    /// Second particle.
    pub j: u32,
    /// Periodic image of `j` that neighbours `i`: its `x` is offset by `image × L_x`
    /// (`image` ∈ {−1, 0, 1}; stored as a multiple so that a changing `L_x` stays exact).
    pub image: f64,
    /// Normal dashpot coefficient, N·s/m.
    pub damping: f64,
    /// Effective mass, kg.
    pub effective_mass: f64,
    /// Tangential spring history ξ, m.
    pub tangential: DVec3,
    /// 1 while the pair is in contact (set after its first step in contact), else 0.
    pub touching: u32,
}

/// Rolling-resistance state of a contact (kept apart from [`SpherePair`] so that a scene
/// without rolling resistance never touches it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct RollingState {
    /// Spring torque history `M_k`, N·m.
    pub torque: DVec3,
    /// Rolling stiffness, N·m/rad.
    pub stiffness: f64,
    /// Rolling dashpot, N·m·s/rad.
    pub dashpot: f64,
    /// Rolling radius, m.
    pub radius: f64,
}

impl RollingState {
    /// Constants as [`PairConstants`] for the law functions.
    #[inline]
    pub fn constants(&self) -> PairConstants {
        PairConstants {
            effective_mass: 0.0,
            damping: 0.0,
            rolling_stiffness: self.stiffness,
            rolling_damping: self.dashpot,
            rolling_radius: self.radius,
        }
    }
}

/// A sphere–wall candidate entry (the sphere is within its radius plus the skin of the
/// wall at the last build).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct SphereWallContact {
    /// Particle index.
    pub particle: u32,
    /// Wall index ([`crate::wall::WallId`]).
    pub wall: u32,
    /// Normal dashpot coefficient, N·s/m.
    pub damping: f64,
    /// Effective mass (the particle's: walls are infinitely heavy), kg.
    pub effective_mass: f64,
    /// Tangential spring history ξ, m.
    pub tangential: DVec3,
    /// 1 while the particle touches the wall (after its first step in contact), else 0.
    pub touching: u32,
    /// Rolling resistance state.
    pub rolling: RollingState,
}

/// Tangential history of one point of a polyhedral contact, keyed by its feature pair.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct PointHistory {
    /// Feature key of the point ([`crate::contact::ContactPoint::feature`]).
    pub feature: u32,
    /// Padding (kept zero).
    pub reserved: u32,
    /// Tangential spring history ξ, m.
    pub tangential: DVec3,
}

/// A neighbour-list entry between particles `i < j` of which at least one is a polyhedron:
/// the geometry warm-start cache, the per-point histories of the last contact manifold and
/// the pair's rolling state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct ShapePair {
    /// First particle (the smaller index).
    pub i: u32,
    /// Second particle.
    pub j: u32,
    /// Periodic image of `j` (see [`SpherePair::image`]).
    pub image: f64,
    /// Gap certificate of a pair found apart, m: the force loop skips the pair while the
    /// running motion sums of its two particles (plus the periodic stretch seen by its
    /// image) stay below this value, because until then the surfaces cannot have met
    /// (see `crate::cell` "travel"). Zero (always evaluate) for a touching or new pair.
    pub gap_threshold: f64,
    /// Normal dashpot coefficient of the pair, N·s/m (shared by its points).
    pub damping: f64,
    /// Effective (translational) mass, kg.
    pub effective_mass: f64,
    /// Warm-start data of the polyhedron–polyhedron geometry.
    pub cache: PairCache,
    /// Points of the last manifold (0 when apart).
    pub points: u32,
    /// Warm-start data of a sphere–polyhedron pair
    /// ([`crate::contact::polyhedron::SphereCache::bits`]; zero when cold, unused for two
    /// polyhedra).
    pub sphere_cache: u32,
    /// Histories of those points.
    pub history: [PointHistory; MAX_MANIFOLD_POINTS],
    /// Rolling resistance of the pair.
    pub rolling: RollingState,
}

/// A polyhedron–wall candidate entry with the per-point histories of its last manifold.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct ShapeWallContact {
    /// Particle index.
    pub particle: u32,
    /// Wall index.
    pub wall: u32,
    /// Normal dashpot coefficient, N·s/m.
    pub damping: f64,
    /// Effective mass (the particle's), kg.
    pub effective_mass: f64,
    /// Points of the last manifold.
    pub points: u32,
    /// Padding (kept zero).
    pub reserved: u32,
    /// Histories of those points.
    pub history: [PointHistory; MAX_MANIFOLD_POINTS],
    /// Rolling resistance state.
    pub rolling: RollingState,
}

/// Most neighbour candidates of a single particle during a build.
pub const MAX_NEIGHBOURS_PER_PARTICLE: usize = 1024;

/// The bin grid of one build.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Grid {
    nx: usize,
    ny: usize,
    nz: usize,
    inv_x: f64,
    inv_y: f64,
    inv_z: f64,
    y0: f64,
    z0: f64,
}

impl Grid {
    /// Bins of edge at least `cutoff` over `[0, lx) × [0, ly] × [z0, z1]`, at most
    /// `max_bins` of them (bins grow when the capacity is short).
    pub(crate) fn new(
        lx: f64,
        (y0, y1): (f64, f64),
        (z0, z1): (f64, f64),
        cutoff: f64,
        max_bins: usize,
    ) -> Result<Grid> {
        let ly = (y1 - y0).max(cutoff);
        let hz = (z1 - z0).max(cutoff);
        let fit = |len: f64| libm::floor(len / cutoff).clamp(0.0, 1.0e6) as usize;
        let mut nx = fit(lx);
        if nx < 3 {
            return Err(Error::InvalidState(
                "periodic length L_x must be at least 3 neighbour cut-offs (2 r_max + skin)",
            ));
        }
        let mut ny = fit(ly).max(1);
        let mut nz = fit(hz).max(1);
        // Coarsen the longest dimension until the grid fits the bin capacity.
        while nx.saturating_mul(ny).saturating_mul(nz) > max_bins {
            let cx = if nx > 3 { nx } else { 0 };
            let cy = if ny > 1 { ny } else { 0 };
            let cz = if nz > 1 { nz } else { 0 };
            if cx == 0 && cy == 0 && cz == 0 {
                return Err(Error::CapacityExceeded("bins (need at least 3)"));
            }
            if cz >= cy && cz >= cx {
                nz -= 1;
            } else if cy >= cx {
                ny -= 1;
            } else {
                nx -= 1;
            }
        }
        Ok(Grid {
            nx,
            ny,
            nz,
            inv_x: nx as f64 / lx,
            inv_y: ny as f64 / ly,
            inv_z: nz as f64 / hz,
            y0,
            z0,
        })
    }

    #[inline]
    fn count(&self) -> usize {
        self.nx * self.ny * self.nz
    }

    #[inline]
    fn coords(&self, p: DVec3) -> (usize, usize, usize) {
        let ix = ((p.x * self.inv_x) as isize).clamp(0, self.nx as isize - 1) as usize;
        let iy = (((p.y - self.y0) * self.inv_y) as isize).clamp(0, self.ny as isize - 1) as usize;
        let iz = (((p.z - self.z0) * self.inv_z) as isize).clamp(0, self.nz as isize - 1) as usize;
        (ix, iy, iz)
    }

    #[inline]
    fn index(&self, ix: usize, iy: usize, iz: usize) -> usize {
        (iz * self.ny + iy) * self.nx + ix
    }
}

/// `x` wrapped into `[0, lx)`.
#[inline]
pub(crate) fn wrap_x(x: f64, lx: f64) -> f64 {
    let mut w = x - lx * libm::floor(x / lx);
    if w >= lx {
        w -= lx;
    }
    if w < 0.0 {
        w = 0.0;
    }
    w
}

/// Inputs of a neighbour build that are not arrays.
pub(crate) struct BuildInput<'a> {
    pub lx: f64,
    pub skin: f64,
    pub max_radius: f64,
    pub law: &'a ContactLaw,
    pub walls: &'a [Wall; WALL_COUNT],
}

/// The lists of a cell (the current ones are read, the spare ones written).
pub(crate) struct Lists<'a> {
    pub sphere_pairs: &'a mut [SpherePair],
    pub rolling: &'a mut [RollingState],
    pub shape_pairs: &'a mut [ShapePair],
    pub walls: &'a mut [SphereWallContact],
    pub shape_walls: &'a mut [ShapeWallContact],
}

/// The current lists, read only (their valid prefixes). The pair lists are in block order
/// ([`crate::blocks`]); `*_order` lists their entries in `(i, j)` order.
pub(crate) struct OldLists<'a> {
    pub sphere_pairs: &'a [SpherePair],
    pub sphere_order: &'a [u32],
    pub rolling: &'a [RollingState],
    pub shape_pairs: &'a [ShapePair],
    pub shape_order: &'a [u32],
    pub walls: &'a [SphereWallContact],
    pub shape_walls: &'a [ShapeWallContact],
}

/// Rolling radius and moment of inertia about the contact point of a particle: the sphere
/// radius, or the volume-equivalent radius of a polyhedron with its mean principal moment.
#[inline]
pub(crate) fn rolling_props(b: &Body, p: &BodyProps) -> (f64, f64) {
    let r = if p.shape == SPHERE {
        b.radius
    } else {
        crate::shape::sphere::radius_of_volume(p.volume)
    };
    let i = if p.shape == SPHERE {
        p.inertia.x
    } else {
        p.inertia.element_sum() / 3.0
    };
    (r, i + p.mass * r * r)
}

/// Advance `cursor` through the `len` keys of an old list, in increasing order (`key_at`),
/// to the one equal to `key`, if any; returns that position in the order.
#[inline]
fn find_sorted(
    len: usize,
    cursor: &mut usize,
    key: (u32, u32),
    key_at: impl Fn(usize) -> (u32, u32),
) -> Option<usize> {
    while *cursor < len && key_at(*cursor) < key {
        *cursor += 1;
    }
    (*cursor < len && key_at(*cursor) == key).then_some(*cursor)
}

/// Lay the particles into the bins of a grid over the current bounds (positions wrapped
/// into `[0, L_x)`): `bin_head` and `bin_next` become linked lists, each bin listing its
/// particles in increasing index order.
fn bin(
    input: &BuildInput<'_>,
    bodies: &[Body],
    bin_head: &mut [u32],
    bin_next: &mut [u32],
) -> Result<Grid> {
    let n = bodies.len();
    let lx = input.lx;
    let cutoff = 2.0 * input.max_radius + input.skin;
    let (mut y0, mut y1, mut z0, mut z1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for b in bodies {
        y0 = y0.min(b.position.y);
        y1 = y1.max(b.position.y);
        z0 = z0.min(b.position.z);
        z1 = z1.max(b.position.z);
    }
    if n == 0 {
        (y0, y1, z0, z1) = (0.0, 1.0, 0.0, 1.0);
    }
    let grid = Grid::new(lx, (y0, y1), (z0, z1), cutoff, bin_head.len())?;
    if bin_next.len() < n {
        return Err(Error::CapacityExceeded("bin links (one per particle)"));
    }
    let head = &mut bin_head[..grid.count()];
    head.fill(u32::MAX);
    // Insert in reverse so that each bin lists its particles in increasing index order.
    for i in (0..n).rev() {
        let p = bodies[i].position;
        let w = DVec3::new(wrap_x(p.x, lx), p.y, p.z);
        let (ix, iy, iz) = grid.coords(w);
        let b = grid.index(ix, iy, iz);
        bin_next[i] = head[b];
        head[b] = i as u32;
    }
    Ok(grid)
}

/// Where the pair search of a range of particles writes: its entries go to the fronts of
/// these slices, in `(i, j)` order.
pub(crate) struct PairOut<'a> {
    pub sphere_pairs: &'a mut [SpherePair],
    pub rolling: &'a mut [RollingState],
    pub shape_pairs: &'a mut [ShapePair],
}

/// First position in `0..len` whose key (`key_at`, increasing) is not below `key`.
#[inline]
fn lower_bound(len: usize, key: (u32, u32), key_at: impl Fn(usize) -> (u32, u32)) -> usize {
    let (mut lo, mut hi) = (0usize, len);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if key_at(mid) < key {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The pair entries of the particles `range` (each with the partners of higher index within
/// its reach), history carried over from `old`: sphere pairs and polyhedron pairs written to
/// the fronts of `out`, in `(i, j)` order. Returns how many of each. The entries of a range
/// do not depend on the other ranges, so ranges can be searched concurrently; a full `out`
/// is an error (the whole list's capacity when `out` is the whole list).
#[allow(clippy::too_many_arguments)]
pub(crate) fn search_pairs(
    input: &BuildInput<'_>,
    grid: &Grid,
    head: &[u32],
    next: &[u32],
    bodies: &[Body],
    props: &[BodyProps],
    old: &OldLists<'_>,
    range: core::ops::Range<usize>,
    out: PairOut<'_>,
) -> Result<(usize, usize)> {
    let lx = input.lx;
    let half_lx = 0.5 * lx;
    let law = input.law;
    let pair_damping = law.damping.resolve(law.clip_normal_force);
    let (mut n_sphere, mut n_shape) = (0usize, 0usize);
    let sphere_key = |k: usize| {
        let p = &old.sphere_pairs[old.sphere_order[k] as usize];
        (p.i, p.j)
    };
    let shape_key = |k: usize| {
        let p = &old.shape_pairs[old.shape_order[k] as usize];
        (p.i, p.j)
    };
    // The old entries of this range start at its first particle.
    let first = (range.start as u32, 0u32);
    let mut sphere_cursor = lower_bound(old.sphere_pairs.len(), first, sphere_key);
    let mut shape_cursor = lower_bound(old.shape_pairs.len(), first, shape_key);
    let mut candidates = [(0u32, 0.0f64); MAX_NEIGHBOURS_PER_PARTICLE];
    for i in range {
        let bi = &bodies[i];
        let pi = DVec3::new(wrap_x(bi.position.x, lx), bi.position.y, bi.position.z);
        let (ix, iy, iz) = grid.coords(pi);
        let mut found = 0usize;
        for dz in -1isize..=1 {
            let z = iz as isize + dz;
            if z < 0 || z >= grid.nz as isize {
                continue;
            }
            for dy in -1isize..=1 {
                let y = iy as isize + dy;
                if y < 0 || y >= grid.ny as isize {
                    continue;
                }
                for dx in -1isize..=1 {
                    let x = (ix as isize + dx).rem_euclid(grid.nx as isize);
                    let mut j = head[grid.index(x as usize, y as usize, z as usize)];
                    while j != u32::MAX {
                        let ju = j as usize;
                        if ju > i {
                            let bj = &bodies[ju];
                            let xj = wrap_x(bj.position.x, lx);
                            let mut dxp = pi.x - xj;
                            let image = if dxp > half_lx {
                                1.0
                            } else if dxp < -half_lx {
                                -1.0
                            } else {
                                0.0
                            };
                            dxp -= image * lx;
                            let d = DVec3::new(dxp, pi.y - bj.position.y, pi.z - bj.position.z);
                            let reach = bi.radius + bj.radius + input.skin;
                            if d.length_squared() < reach * reach {
                                if found == MAX_NEIGHBOURS_PER_PARTICLE {
                                    return Err(Error::CapacityExceeded(
                                        "neighbour candidates of one particle",
                                    ));
                                }
                                candidates[found] = (j, image);
                                found += 1;
                            }
                        }
                        j = next[ju];
                    }
                }
            }
        }
        // Sort this particle's neighbours by index (insertion sort: lists are short).
        let list = &mut candidates[..found];
        for a in 1..list.len() {
            let mut b = a;
            while b > 0 && list[b - 1].0 > list[b].0 {
                list.swap(b - 1, b);
                b -= 1;
            }
        }
        for &(j, image) in list.iter() {
            let ju = j as usize;
            let (pa, pb) = (&props[i], &props[ju]);
            let (ra, ja) = rolling_props(bi, pa);
            let (rb, jb) = rolling_props(&bodies[ju], pb);
            let c = PairConstants::new(law, &pair_damping, pa.mass, pb.mass, ra, rb, ja, jb);
            let rolling = RollingState {
                torque: DVec3::ZERO,
                stiffness: c.rolling_stiffness,
                dashpot: c.rolling_damping,
                radius: c.rolling_radius,
            };
            let key = (i as u32, j);
            if pa.shape == SPHERE && pb.shape == SPHERE {
                if n_sphere == out.sphere_pairs.len() {
                    return Err(Error::CapacityExceeded(
                        "sphere pairs of the neighbour list",
                    ));
                }
                let mut entry = SpherePair {
                    i: i as u32,
                    j,
                    image,
                    damping: c.damping,
                    effective_mass: c.effective_mass,
                    tangential: DVec3::ZERO,
                    touching: 0,
                };
                let mut rolling = rolling;
                let len = old.sphere_pairs.len();
                if let Some(k) = find_sorted(len, &mut sphere_cursor, key, sphere_key)
                    .map(|k| old.sphere_order[k] as usize)
                {
                    entry.tangential = old.sphere_pairs[k].tangential;
                    entry.touching = old.sphere_pairs[k].touching;
                    rolling.torque = old.rolling[k].torque;
                }
                out.sphere_pairs[n_sphere] = entry;
                out.rolling[n_sphere] = rolling;
                n_sphere += 1;
            } else {
                if n_shape == out.shape_pairs.len() {
                    return Err(Error::CapacityExceeded(
                        "polyhedron pairs of the neighbour list",
                    ));
                }
                let mut entry = ShapePair {
                    i: i as u32,
                    j,
                    image,
                    damping: c.damping,
                    effective_mass: c.effective_mass,
                    rolling,
                    ..ShapePair::default()
                };
                let len = old.shape_pairs.len();
                if let Some(k) = find_sorted(len, &mut shape_cursor, key, shape_key)
                    .map(|k| old.shape_order[k] as usize)
                {
                    let o = &old.shape_pairs[k];
                    entry.gap_threshold = o.gap_threshold;
                    entry.cache = o.cache;
                    entry.sphere_cache = o.sphere_cache;
                    entry.points = o.points;
                    entry.history = o.history;
                    entry.rolling.torque = o.rolling.torque;
                }
                out.shape_pairs[n_shape] = entry;
                n_shape += 1;
            }
        }
    }
    Ok((n_sphere, n_shape))
}

/// The pair lists a build searched, and where.
pub(crate) struct SearchOutput {
    /// Entries of the new sphere-pair list.
    pub sphere_pairs: usize,
    /// Entries of the new polyhedron-pair list.
    pub shape_pairs: usize,
    /// Whether the search ran on the host's threads.
    pub on_threads: bool,
}

/// Particles per work item of the pair search.
const SEARCH_CHUNK: usize = crate::parallel::PARTICLE_CHUNK;

/// Bin the particles and search every pair within reach into the fronts of `new`'s pair
/// lists, in `(i, j)` order, history carried over from `old`. Positions are read wrapped into
/// `[0, L_x)` without modifying `bodies`. On error nothing the caller keeps has been touched
/// (bins are scratch).
///
/// On the host's threads, particle chunks search concurrently into equal regions of the
/// lists, which are then closed up in chunk order: the lists are the serial search's, entry
/// for entry. A chunk that overflows its region or fails sends the search back to the serial
/// one, which then gives the serial error, if any.
#[allow(clippy::too_many_arguments)]
pub(crate) fn search_all_pairs(
    schedule: &mut Schedule<'_>,
    input: &BuildInput<'_>,
    bodies: &[Body],
    props: &[BodyProps],
    bin_head: &mut [u32],
    bin_next: &mut [u32],
    old: &OldLists<'_>,
    new: &mut Lists<'_>,
) -> Result<SearchOutput> {
    if let Schedule::Pool { pool, slots } = schedule {
        let found = search_on_threads(
            *pool, input, bodies, props, bin_head, bin_next, old, new, slots,
        )?;
        if let Some((sphere_pairs, shape_pairs)) = found {
            return Ok(SearchOutput {
                sphere_pairs,
                shape_pairs,
                on_threads: true,
            });
        }
    }
    let grid = bin(input, bodies, bin_head, bin_next)?;
    let out = PairOut {
        sphere_pairs: new.sphere_pairs,
        rolling: new.rolling,
        shape_pairs: new.shape_pairs,
    };
    let (sphere_pairs, shape_pairs) = search_pairs(
        input,
        &grid,
        bin_head,
        bin_next,
        bodies,
        props,
        old,
        0..bodies.len(),
        out,
    )?;
    Ok(SearchOutput {
        sphere_pairs,
        shape_pairs,
        on_threads: false,
    })
}

/// The parallel search of [`search_all_pairs`]: `Ok(None)` when a region overflowed, a
/// chunk failed or the cell is too small to split; an error only from binning.
#[allow(clippy::too_many_arguments)]
fn search_on_threads(
    pool: &dyn ParallelFor,
    input: &BuildInput<'_>,
    bodies: &[Body],
    props: &[BodyProps],
    bin_head: &mut [u32],
    bin_next: &mut [u32],
    old: &OldLists<'_>,
    new: &mut Lists<'_>,
    chunk_stats: &mut [ChunkStats],
) -> Result<Option<(usize, usize)>> {
    let n = bodies.len();
    let tasks = parallel::chunks(n, SEARCH_CHUNK);
    if tasks < 2 || chunk_stats.len() < tasks {
        return Ok(None);
    }
    let grid = bin(input, bodies, bin_head, bin_next)?;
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
            let r = parallel::chunk_range(k, n, SEARCH_CHUNK);
            // SAFETY: each task has its own region of each list and its own stats slot.
            let (out, stat) = unsafe {
                (
                    PairOut {
                        sphere_pairs: sphere_pairs.range(k * region..(k + 1) * region),
                        rolling: rolling.range(k * region..(k + 1) * region),
                        shape_pairs: shape_pairs.range(k * shape_region..(k + 1) * shape_region),
                    },
                    &mut stats.range(k..k + 1)[0],
                )
            };
            let found = search_pairs(input, &grid, head, next, bodies, props, old, r, out);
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

/// The particle–wall candidates (within the skin of an enabled wall), sorted by (particle,
/// wall), history carried over from `old`: sphere contacts to `walls`, polyhedron contacts
/// to `shape_walls`. Returns how many of each.
pub(crate) fn wall_candidates(
    input: &BuildInput<'_>,
    bodies: &[Body],
    props: &[BodyProps],
    old: &OldLists<'_>,
    walls: &mut [SphereWallContact],
    shape_walls: &mut [ShapeWallContact],
) -> Result<(usize, usize)> {
    let law = input.law;
    let wall_damping = law.wall_damping.resolve(law.clip_normal_force);
    // Wall candidates, sorted by (particle, wall).
    let (mut n_walls, mut n_shape_walls) = (0usize, 0usize);
    let (mut wall_cursor, mut shape_wall_cursor) = (0usize, 0usize);
    for (i, b) in bodies.iter().enumerate() {
        for (w, wall) in input.walls.iter().enumerate() {
            if !wall.enabled {
                continue;
            }
            let plane: &Plane = &wall.plane;
            if plane.signed_distance(b.position) >= b.radius + input.skin {
                continue;
            }
            let p = &props[i];
            let (r, j) = rolling_props(b, p);
            let c = PairConstants::new(
                law,
                &wall_damping,
                p.mass,
                f64::INFINITY,
                r,
                f64::INFINITY,
                j,
                f64::INFINITY,
            );
            let rolling = RollingState {
                torque: DVec3::ZERO,
                stiffness: c.rolling_stiffness,
                dashpot: c.rolling_damping,
                radius: c.rolling_radius,
            };
            let key = (i as u32, w as u32);
            if p.shape == SPHERE {
                if n_walls == walls.len() {
                    return Err(Error::CapacityExceeded(
                        "wall contacts of the neighbour list",
                    ));
                }
                let mut entry = SphereWallContact {
                    particle: i as u32,
                    wall: w as u32,
                    damping: c.damping,
                    effective_mass: c.effective_mass,
                    tangential: DVec3::ZERO,
                    touching: 0,
                    rolling,
                };
                let wall_key = |k: usize| (old.walls[k].particle, old.walls[k].wall);
                if let Some(k) = find_sorted(old.walls.len(), &mut wall_cursor, key, wall_key) {
                    let o = &old.walls[k];
                    entry.tangential = o.tangential;
                    entry.touching = o.touching;
                    entry.rolling.torque = o.rolling.torque;
                }
                walls[n_walls] = entry;
                n_walls += 1;
            } else {
                if n_shape_walls == shape_walls.len() {
                    return Err(Error::CapacityExceeded(
                        "polyhedron wall contacts of the neighbour list",
                    ));
                }
                let mut entry = ShapeWallContact {
                    particle: i as u32,
                    wall: w as u32,
                    damping: c.damping,
                    effective_mass: c.effective_mass,
                    rolling,
                    ..ShapeWallContact::default()
                };
                let shape_wall_key =
                    |k: usize| (old.shape_walls[k].particle, old.shape_walls[k].wall);
                let len = old.shape_walls.len();
                if let Some(k) = find_sorted(len, &mut shape_wall_cursor, key, shape_wall_key) {
                    let o = &old.shape_walls[k];
                    entry.points = o.points;
                    entry.history = o.history;
                    entry.rolling.torque = o.rolling.torque;
                }
                shape_walls[n_shape_walls] = entry;
                n_shape_walls += 1;
            }
        }
    }
    Ok((n_walls, n_shape_walls))
}
