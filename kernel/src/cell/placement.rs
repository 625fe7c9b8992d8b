//! Placing particles without contact: an incremental spatial index over the particles placed
//! so far (in the neighbour search's bins, used as scratch before the first step) and an exact
//! overlap query against it (bounding spheres first, then the true contact geometry).

use super::ShearCell;
use crate::contact::polyhedron::{self, PairCache};
use crate::contact::{Manifold, ManifoldMode, Pose};
use crate::error::{Error, Result};
use crate::particle::SPHERE;
use crate::storage::Storage;
use glam::{DQuat, DVec3};

/// A body that is about to be placed.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Probe {
    /// Shape id ([`SPHERE`] or a shape-table id).
    pub shape: u32,
    /// Radius of a sphere, bounding radius of a polyhedron, m.
    pub radius: f64,
    /// Centre, m.
    pub position: DVec3,
    /// Orientation (body to world).
    pub orientation: DQuat,
}

/// The bins of a placement index over `[0, L) × [0, L) × [z0, z1]`, at least the largest
/// bounding diameter wide.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PlacementGrid {
    length: f64,
    z0: f64,
    z1: f64,
    nx: usize,
    nz: usize,
}

impl PlacementGrid {
    /// The bin of a position.
    fn bin(&self, p: DVec3) -> usize {
        let (l, nx, nz) = (self.length, self.nx, self.nz);
        let ix = ((p.x / l * nx as f64) as usize).min(nx - 1);
        let iy = ((p.y / l * nx as f64) as usize).min(nx - 1);
        let iz = (((p.z - self.z0) / (self.z1 - self.z0) * nz as f64) as usize).min(nz - 1);
        (iz * nx + iy) * nx + ix
    }
}

impl<S: Storage> ShearCell<S> {
    /// Start an empty placement index over the square cell of side `length` between the
    /// walls, for bodies of bounding radius up to `max_radius`. Fails when the cell has too
    /// few bins.
    pub(crate) fn placement_grid(&mut self, length: f64, max_radius: f64) -> Result<PlacementGrid> {
        let (z0, z1) = (self.bottom_z(), self.top_z());
        let bin = 2.0 * max_radius;
        let nx = (libm::floor(length / bin) as usize).max(1);
        let nz = (libm::floor((z1 - z0) / bin) as usize).max(1);
        // Checked product: a huge cell must be refused, not wrap around or overflow.
        let bins = nx
            .checked_mul(nx)
            .and_then(|b| b.checked_mul(nz))
            .unwrap_or(usize::MAX);
        if bins > self.buf.bin_head.len() {
            return Err(Error::CapacityExceeded("bins (for sample creation)"));
        }
        self.buf.bin_head[..bins].fill(u32::MAX);
        Ok(PlacementGrid {
            length,
            z0,
            z1,
            nx,
            nz,
        })
    }

    /// Add particle `i` (just placed) to the index.
    pub(crate) fn index_placed(&mut self, grid: &PlacementGrid, i: usize) {
        let b = grid.bin(self.buf.bodies[i].position);
        self.buf.bin_next[i] = self.buf.bin_head[b];
        self.buf.bin_head[b] = i as u32;
    }

    /// Whether `probe` would overlap a particle of the index (nearest periodic image in `x`).
    pub(crate) fn overlaps_placed(
        &self,
        grid: &PlacementGrid,
        probe: &Probe,
        manifold: &mut Manifold,
    ) -> bool {
        let (nx, nz, l) = (grid.nx, grid.nz, grid.length);
        let p = probe.position;
        let ib = grid.bin(p);
        let (ix, iy, iz) = (ib % nx, (ib / nx) % nx, ib / (nx * nx));
        for dz in -1isize..=1 {
            let z = iz as isize + dz;
            if z < 0 || z >= nz as isize {
                continue;
            }
            for dy in -1isize..=1 {
                let y = iy as isize + dy;
                if y < 0 || y >= nx as isize {
                    continue;
                }
                for dx in -1isize..=1 {
                    let x = (ix as isize + dx).rem_euclid(nx as isize) as usize;
                    let mut j = self.buf.bin_head[(z as usize * nx + y as usize) * nx + x];
                    while j != u32::MAX {
                        let ju = j as usize;
                        let b = &self.buf.bodies[ju];
                        let mut other = b.position;
                        other.x += l * libm::round((p.x - other.x) / l);
                        let reach = probe.radius + b.radius;
                        if (p - other).length_squared() < reach * reach
                            && self.touches(probe, ju, other, manifold)
                        {
                            return true;
                        }
                        j = self.buf.bin_next[ju];
                    }
                }
            }
        }
        false
    }

    /// Exact test: whether `probe` touches particle `j` (centre moved to its periodic image
    /// `other`), whose bounding sphere it reaches.
    fn touches(&self, probe: &Probe, j: usize, other: DVec3, manifold: &mut Manifold) -> bool {
        let shape_j = self.buf.props[j].shape;
        let qj = self.buf.orientations[j];
        let pose = |position, rotation| Pose { position, rotation };
        let (p, q) = (probe.position, probe.orientation);
        match (probe.shape, shape_j) {
            (SPHERE, SPHERE) => true,
            (SPHERE, s) => self.shape(s).is_none_or(|poly| {
                polyhedron::sphere_polyhedron(p, probe.radius, poly, &pose(other, qj)).is_some()
            }),
            (s, SPHERE) => self.shape(s).is_none_or(|poly| {
                polyhedron::sphere_polyhedron(other, self.buf.bodies[j].radius, poly, &pose(p, q))
                    .is_some()
            }),
            (a, b) => match (self.shape(a), self.shape(b)) {
                (Some(pa), Some(pb)) => {
                    let mut cache = PairCache::default();
                    polyhedron::polyhedron_polyhedron(
                        pa,
                        &pose(p, q),
                        pb,
                        &pose(other, qj),
                        ManifoldMode::SinglePoint,
                        &mut cache,
                        manifold,
                    );
                    !manifold.is_empty()
                }
                _ => true,
            },
        }
    }
}
