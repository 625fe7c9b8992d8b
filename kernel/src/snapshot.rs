//! Snapshots of a cell's whole state into a caller buffer, exact restore, and a state hash.
//!
//! A snapshot holds everything that decides how the cell evolves: particles, mass properties,
//! orientations, the last step's forces, neighbour lists with their contact histories, walls,
//! contact law, time step and counters. Restoring it and stepping gives the same bits as the
//! run it was taken from. Scratch arrays (bins) are not part of it.
//!
//! Layout: a fixed header (magic, format version, counts, payload length, checksum) followed
//! by the payload, every value little-endian. A restore checks the header, the capacity of
//! the target cell and the checksum before it changes anything.

use crate::cell::{ShearCell, StepDiagnostics};
use crate::contact::ManifoldMode;
use crate::contact::Plane;
use crate::contact::polyhedron::PairCache;
use crate::error::{Error, Result};
use crate::hash::Hasher;
use crate::law::{ContactLaw, NormalDamping};
use crate::neighbour::{
    PointHistory, RollingState, ShapePair, ShapeWallContact, SpherePair, SphereWallContact,
};
use crate::particle::{Body, BodyProps, Wrench};
use crate::storage::Storage;
use crate::wall::{WALL_COUNT, Wall, WallControl};
use glam::{DMat3, DQuat, DVec3};

const MAGIC: u64 = u64::from_le_bytes(*b"SHEARCL\0");
/// Version of the snapshot format.
pub const FORMAT_VERSION: u32 = 3;
/// Bytes of the header: magic, version, five counts, payload length, checksum, shape-table
/// fingerprint.
pub const HEADER_BYTES: usize = 8 * 10;

/// Where serialised words go.
pub(crate) trait Sink {
    fn word(&mut self, w: u64);
}

impl Sink for Hasher {
    fn word(&mut self, w: u64) {
        self.write_u64(w);
    }
}

/// Counts bytes.
struct Counter(usize);
impl Sink for Counter {
    fn word(&mut self, _: u64) {
        self.0 += 8;
    }
}

/// Writes into a byte slice known to be large enough.
struct Writer<'a> {
    out: &'a mut [u8],
    pos: usize,
}
impl Sink for Writer<'_> {
    fn word(&mut self, w: u64) {
        self.out[self.pos..self.pos + 8].copy_from_slice(&w.to_le_bytes());
        self.pos += 8;
    }
}

/// Reads words from a byte slice whose length has been checked.
pub(crate) struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}
impl Reader<'_> {
    fn word(&mut self) -> u64 {
        let mut b = [0u8; 8];
        b.copy_from_slice(&self.data[self.pos..self.pos + 8]);
        self.pos += 8;
        u64::from_le_bytes(b)
    }
    fn f64(&mut self) -> f64 {
        f64::from_bits(self.word())
    }
    fn u32(&mut self) -> u32 {
        self.word() as u32
    }
    fn bool(&mut self) -> bool {
        self.word() != 0
    }
    fn vec3(&mut self) -> DVec3 {
        DVec3::new(self.f64(), self.f64(), self.f64())
    }
}

/// A value that can be written to and read from a snapshot.
pub(crate) trait Persist: Sized {
    fn save(&self, s: &mut impl Sink);
    fn load(r: &mut Reader<'_>) -> Self;
}

impl Persist for f64 {
    fn save(&self, s: &mut impl Sink) {
        s.word(self.to_bits());
    }
    fn load(r: &mut Reader<'_>) -> Self {
        r.f64()
    }
}
impl Persist for u32 {
    fn save(&self, s: &mut impl Sink) {
        s.word(*self as u64);
    }
    fn load(r: &mut Reader<'_>) -> Self {
        r.u32()
    }
}
impl Persist for u64 {
    fn save(&self, s: &mut impl Sink) {
        s.word(*self);
    }
    fn load(r: &mut Reader<'_>) -> Self {
        r.word()
    }
}
impl Persist for usize {
    fn save(&self, s: &mut impl Sink) {
        s.word(*self as u64);
    }
    fn load(r: &mut Reader<'_>) -> Self {
        r.word() as usize
    }
}
impl Persist for bool {
    fn save(&self, s: &mut impl Sink) {
        s.word(*self as u64);
    }
    fn load(r: &mut Reader<'_>) -> Self {
        r.bool()
    }
}
impl Persist for DVec3 {
    fn save(&self, s: &mut impl Sink) {
        for c in self.to_array() {
            c.save(s);
        }
    }
    fn load(r: &mut Reader<'_>) -> Self {
        r.vec3()
    }
}
impl Persist for DQuat {
    fn save(&self, s: &mut impl Sink) {
        for c in self.to_array() {
            c.save(s);
        }
    }
    fn load(r: &mut Reader<'_>) -> Self {
        DQuat::from_xyzw(r.f64(), r.f64(), r.f64(), r.f64())
    }
}

/// Implement [`Persist`] for a struct field by field.
macro_rules! persist_struct {
    ($t:ty { $($f:ident),* $(,)? }) => {
        impl Persist for $t {
            fn save(&self, s: &mut impl Sink) {
                $( self.$f.save(s); )*
            }
            fn load(r: &mut Reader<'_>) -> Self {
                Self { $( $f: Persist::load(r), )* }
            }
        }
    };
}

persist_struct!(Body {
    position,
    radius,
    velocity,
    angular_velocity,
    half_velocity,
    half_angular_velocity
});
persist_struct!(BodyProps {
    mass,
    inv_mass,
    volume,
    inertia,
    inv_inertia,
    shape
});
persist_struct!(Wrench { force, torque });
persist_struct!(SpherePair {
    i,
    j,
    image,
    damping,
    effective_mass,
    tangential,
    touching
});
persist_struct!(RollingState {
    torque,
    stiffness,
    dashpot,
    radius
});
persist_struct!(SphereWallContact {
    particle,
    wall,
    damping,
    effective_mass,
    tangential,
    touching,
    rolling
});
persist_struct!(Plane { normal, offset });
persist_struct!(PointHistory {
    feature,
    reserved,
    tangential
});
persist_struct!(ShapePair {
    i,
    j,
    image,
    damping,
    effective_mass,
    cache,
    points,
    sphere_cache,
    history,
    rolling,
});
persist_struct!(ShapeWallContact {
    particle,
    wall,
    damping,
    effective_mass,
    points,
    reserved,
    history,
    rolling,
});

impl Persist for PairCache {
    fn save(&self, s: &mut impl Sink) {
        let b = self.to_bytes();
        for chunk in b.chunks_exact(8) {
            let mut w = [0u8; 8];
            w.copy_from_slice(chunk);
            s.word(u64::from_le_bytes(w));
        }
    }
    fn load(r: &mut Reader<'_>) -> Self {
        let mut b = [0u8; 40];
        for chunk in b.chunks_exact_mut(8) {
            chunk.copy_from_slice(&r.word().to_le_bytes());
        }
        PairCache::from_bytes(&b)
    }
}

impl<const K: usize> Persist for [PointHistory; K] {
    fn save(&self, s: &mut impl Sink) {
        for h in self {
            h.save(s);
        }
    }
    fn load(r: &mut Reader<'_>) -> Self {
        core::array::from_fn(|_| PointHistory::load(r))
    }
}

impl Persist for ManifoldMode {
    fn save(&self, s: &mut impl Sink) {
        (*self as u8 as u64).save(s);
    }
    fn load(r: &mut Reader<'_>) -> Self {
        if r.word() == 0 {
            ManifoldMode::SinglePoint
        } else {
            ManifoldMode::MultiPoint
        }
    }
}
persist_struct!(Wall {
    plane,
    velocity,
    half_velocity,
    control,
    enabled,
    force,
    displacement
});
persist_struct!(StepDiagnostics {
    pair_contacts,
    wall_contacts,
    max_overlap_ratio,
    rebuilt
});
persist_struct!(ContactLaw {
    normal_stiffness,
    tangential_stiffness_ratio,
    damping,
    wall_damping,
    tangential_damping,
    friction,
    wall_friction,
    side_wall_friction,
    rolling_friction,
    rolling_damping_ratio,
    clip_normal_force,
});

impl Persist for WallControl {
    fn save(&self, s: &mut impl Sink) {
        match *self {
            WallControl::Kinematic => {
                0u64.save(s);
                0.0f64.save(s);
                0.0f64.save(s);
            }
            WallControl::Load { mass, load } => {
                1u64.save(s);
                mass.save(s);
                load.save(s);
            }
        }
    }
    fn load(r: &mut Reader<'_>) -> Self {
        let tag = r.word();
        let (mass, load) = (r.f64(), r.f64());
        if tag == 1 {
            WallControl::Load { mass, load }
        } else {
            WallControl::Kinematic
        }
    }
}

impl Persist for NormalDamping {
    fn save(&self, s: &mut impl Sink) {
        match *self {
            NormalDamping::Restitution(e) => {
                0u64.save(s);
                e.save(s);
            }
            NormalDamping::Rate(g) => {
                1u64.save(s);
                g.save(s);
            }
        }
    }
    fn load(r: &mut Reader<'_>) -> Self {
        let tag = r.word();
        let v = r.f64();
        if tag == 1 {
            NormalDamping::Rate(v)
        } else {
            NormalDamping::Restitution(v)
        }
    }
}

impl<S: Storage> ShearCell<S> {
    /// Serialise the scalar (non-array) state.
    fn save_scalars(&self, s: &mut impl Sink) {
        self.state.n.save(s);
        self.state.n_sphere_pairs.save(s);
        self.state.n_sphere_walls.save(s);
        self.state.n_shape_pairs.save(s);
        self.state.n_shape_walls.save(s);
        self.state.n_polyhedra.save(s);
        self.state.manifold.save(s);
        self.state.lx.save(s);
        for w in &self.state.walls {
            w.save(s);
        }
        for o in &self.state.wall_offsets_at_build {
            o.save(s);
        }
        self.state.law.save(s);
        self.state.skin.save(s);
        self.state.dt.save(s);
        self.state.auto_dt.save(s);
        self.state.gravity.save(s);
        self.state.time.save(s);
        self.state.steps.save(s);
        self.state.builds.save(s);
        self.state.lists_valid.save(s);
        self.state.max_radius.save(s);
        self.state.min_radius.save(s);
        self.state.min_mass.save(s);
        self.state.last.save(s);
        self.state.lx_at_build.save(s);
        self.state.blocks.sx.save(s);
        self.state.blocks.inv_x.save(s);
        self.state.blocks.sy.save(s);
        self.state.blocks.sz.save(s);
        self.state.blocks.y0.save(s);
        self.state.blocks.inv_y.save(s);
        self.state.blocks.z0.save(s);
        self.state.blocks.inv_z.save(s);
        self.state.imposed_gradient.is_some().save(s);
        for c in self
            .state
            .imposed_gradient
            .unwrap_or(DMat3::ZERO)
            .to_cols_array()
        {
            c.save(s);
        }
    }

    fn load_scalars(&mut self, r: &mut Reader<'_>, counts: [usize; 5]) {
        for _ in 0..5 {
            let _: usize = Persist::load(r);
        }
        [
            self.state.n,
            self.state.n_sphere_pairs,
            self.state.n_sphere_walls,
            self.state.n_shape_pairs,
            self.state.n_shape_walls,
        ] = counts;
        self.state.n_polyhedra = Persist::load(r);
        self.state.manifold = Persist::load(r);
        self.state.lx = Persist::load(r);
        for k in 0..WALL_COUNT {
            self.state.walls[k] = Persist::load(r);
        }
        for k in 0..WALL_COUNT {
            self.state.wall_offsets_at_build[k] = Persist::load(r);
        }
        self.state.law = Persist::load(r);
        self.state.skin = Persist::load(r);
        self.state.dt = Persist::load(r);
        self.state.auto_dt = Persist::load(r);
        self.state.gravity = Persist::load(r);
        self.state.time = Persist::load(r);
        self.state.steps = Persist::load(r);
        self.state.builds = Persist::load(r);
        self.state.lists_valid = Persist::load(r);
        self.state.max_radius = Persist::load(r);
        self.state.min_radius = Persist::load(r);
        self.state.min_mass = Persist::load(r);
        self.state.last = Persist::load(r);
        self.state.lx_at_build = Persist::load(r);
        self.state.blocks.sx = Persist::load(r);
        self.state.blocks.inv_x = Persist::load(r);
        self.state.blocks.sy = Persist::load(r);
        self.state.blocks.sz = Persist::load(r);
        self.state.blocks.y0 = Persist::load(r);
        self.state.blocks.inv_y = Persist::load(r);
        self.state.blocks.z0 = Persist::load(r);
        self.state.blocks.inv_z = Persist::load(r);
        let imposed: bool = Persist::load(r);
        let mut cols = [0.0f64; 9];
        for c in &mut cols {
            *c = Persist::load(r);
        }
        self.state.imposed_gradient = imposed.then(|| DMat3::from_cols_array(&cols));
    }

    /// Serialise the scalar state and the active part of every array into `s`.
    fn save_payload(&self, s: &mut impl Sink) {
        let (n, np, nw) = (
            self.state.n,
            self.state.n_sphere_pairs,
            self.state.n_sphere_walls,
        );
        self.save_scalars(s);
        for i in 0..n {
            self.buf.bodies[i].save(s);
            self.buf.props[i].save(s);
            self.buf.orientations[i].save(s);
            self.buf.wrenches[i].save(s);
            self.buf.reference_positions[i].save(s);
        }
        for k in 0..np {
            self.buf.sphere_pairs[k].save(s);
            self.buf.rolling[k].save(s);
        }
        for k in 0..nw {
            self.buf.sphere_walls[k].save(s);
        }
        for k in 0..self.state.n_shape_pairs {
            self.buf.shape_pairs[k].save(s);
        }
        for k in 0..self.state.n_shape_walls {
            self.buf.shape_walls[k].save(s);
        }
    }

    /// Fingerprint of the shape table (snapshots restore only into a cell with the same
    /// shapes: the table is configuration, not state).
    fn shapes_fingerprint(&self) -> u64 {
        let mut h = Hasher::new();
        for (k, slot) in self.buf.shapes.iter().enumerate() {
            if let Some(shape) = slot {
                h.word(k as u64);
                h.word(shape.rounding().to_bits());
                for v in shape.vertices() {
                    for c in v.to_array() {
                        h.word(c.to_bits());
                    }
                }
                h.word(shape.face_count() as u64);
            }
        }
        h.finish()
    }

    /// Bytes a snapshot of this cell takes now (it grows with particles and contacts).
    pub fn snapshot_size(&self) -> usize {
        let mut c = Counter(0);
        self.save_payload(&mut c);
        HEADER_BYTES + c.0
    }

    /// Write a snapshot into `out`; returns the bytes written. Fails with
    /// [`Error::BufferSize`] (nothing written) when `out` is too small.
    pub fn write_snapshot(&self, out: &mut [u8]) -> Result<usize> {
        let size = self.snapshot_size();
        if out.len() < size {
            return Err(Error::BufferSize {
                what: "snapshot",
                needed: size,
                given: out.len(),
            });
        }
        let mut hasher = Hasher::new();
        self.save_payload(&mut hasher);
        let mut w = Writer {
            out: &mut out[..size],
            pos: 0,
        };
        w.word(MAGIC);
        w.word(FORMAT_VERSION as u64);
        for v in [
            self.state.n,
            self.state.n_sphere_pairs,
            self.state.n_sphere_walls,
            self.state.n_shape_pairs,
            self.state.n_shape_walls,
        ] {
            w.word(v as u64);
        }
        w.word((size - HEADER_BYTES) as u64);
        w.word(hasher.finish());
        w.word(self.shapes_fingerprint());
        self.save_payload(&mut w);
        debug_assert_eq!(w.pos, size);
        Ok(size)
    }

    /// Restore a snapshot written by [`ShearCell::write_snapshot`] of a cell with the same
    /// layout. The cell must have at least the capacity the snapshot needs. On any error the
    /// cell is unchanged.
    pub fn restore_snapshot(&mut self, data: &[u8]) -> Result<()> {
        if data.len() < HEADER_BYTES {
            return Err(Error::BadSnapshot("shorter than the header"));
        }
        let mut r = Reader { data, pos: 0 };
        if r.word() != MAGIC {
            return Err(Error::BadSnapshot("not a shearcell snapshot (magic)"));
        }
        if r.word() != FORMAT_VERSION as u64 {
            return Err(Error::BadSnapshot("unsupported format version"));
        }
        let n = r.word() as usize;
        let np = r.word() as usize;
        let nw = r.word() as usize;
        let nsp = r.word() as usize;
        let nsw = r.word() as usize;
        let payload = r.word() as usize;
        let checksum = r.word();
        let fingerprint = r.word();
        if fingerprint != self.shapes_fingerprint() {
            return Err(Error::BadSnapshot(
                "the cell's shape table differs from the snapshot's",
            ));
        }
        if data.len() != HEADER_BYTES.saturating_add(payload) {
            return Err(Error::BadSnapshot("length does not match its header"));
        }
        let cap = self.capacity();
        if n > cap.particles {
            return Err(Error::CapacityExceeded(
                "particles (to restore the snapshot)",
            ));
        }
        if np > cap.sphere_pairs {
            return Err(Error::CapacityExceeded(
                "sphere pairs (to restore the snapshot)",
            ));
        }
        if nw > cap.wall_contacts {
            return Err(Error::CapacityExceeded(
                "wall contacts (to restore the snapshot)",
            ));
        }
        let expected = {
            let mut c = Counter(0);
            self.save_scalars(&mut c);
            c.0 + n * Self::particle_bytes()
                + np * Self::pair_bytes()
                + nw * Self::wall_bytes()
                + nsp * Self::shape_pair_bytes()
                + nsw * Self::shape_wall_bytes()
        };
        if payload != expected {
            return Err(Error::BadSnapshot("payload size does not match its counts"));
        }
        let mut hasher = Hasher::new();
        for chunk in data[HEADER_BYTES..].chunks_exact(8) {
            let mut b = [0u8; 8];
            b.copy_from_slice(chunk);
            hasher.word(u64::from_le_bytes(b));
        }
        if hasher.finish() != checksum {
            return Err(Error::BadSnapshot("checksum mismatch (corrupted)"));
        }
        // Everything checked: now overwrite the state.
        self.load_scalars(&mut r, [n, np, nw, nsp, nsw]);
        for i in 0..n {
            self.buf.bodies[i] = Persist::load(&mut r);
            self.buf.props[i] = Persist::load(&mut r);
            self.buf.orientations[i] = Persist::load(&mut r);
            self.buf.wrenches[i] = Persist::load(&mut r);
            self.buf.reference_positions[i] = Persist::load(&mut r);
        }
        for k in 0..np {
            self.buf.sphere_pairs[k] = Persist::load(&mut r);
            self.buf.rolling[k] = Persist::load(&mut r);
        }
        for k in 0..nw {
            self.buf.sphere_walls[k] = Persist::load(&mut r);
        }
        for k in 0..nsp {
            self.buf.shape_pairs[k] = Persist::load(&mut r);
        }
        for k in 0..nsw {
            self.buf.shape_walls[k] = Persist::load(&mut r);
        }
        debug_assert_eq!(r.pos, data.len());
        self.recount_blocks();
        Ok(())
    }

    /// A 64-bit hash of the whole state (positions, velocities, orientations, forces,
    /// contact histories, walls, time): equal states give equal hashes, so two runs can be
    /// compared bit for bit without copying their state.
    pub fn state_hash(&self) -> u64 {
        let mut h = Hasher::new();
        self.save_payload(&mut h);
        h.finish()
    }

    fn particle_bytes() -> usize {
        let mut c = Counter(0);
        Body::default().save(&mut c);
        BodyProps::default().save(&mut c);
        DQuat::IDENTITY.save(&mut c);
        Wrench::default().save(&mut c);
        DVec3::ZERO.save(&mut c);
        c.0
    }

    fn pair_bytes() -> usize {
        let mut c = Counter(0);
        SpherePair::default().save(&mut c);
        RollingState::default().save(&mut c);
        c.0
    }

    fn shape_pair_bytes() -> usize {
        let mut c = Counter(0);
        ShapePair::default().save(&mut c);
        c.0
    }

    fn shape_wall_bytes() -> usize {
        let mut c = Counter(0);
        ShapeWallContact::default().save(&mut c);
        c.0
    }

    fn wall_bytes() -> usize {
        let mut c = Counter(0);
        SphereWallContact::default().save(&mut c);
        c.0
    }
}
