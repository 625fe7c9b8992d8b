//! Snapshots of a cell's whole state into a caller buffer, exact restore, and a state hash.
//!
//! A snapshot holds everything that decides how the cell evolves: the scalar state
//! ([`crate::cell`]'s `CellState`, saved whole), particles, mass properties, orientations,
//! the last step's forces, neighbour lists with their contact histories, and, when a
//! [`ProtocolRun`] drives the cell, the protocol's state. Restoring it into any cell of
//! enough capacity and the same shape table — a fresh one, in another process or on another
//! machine of the same endianness-independent format — and stepping gives the same bits as
//! the run it was taken from. Scratch arrays (bins, build orders) are not part of it.
//!
//! # Format (version 4)
//! Every value is a little-endian 64-bit word. The header is [`HEADER_BYTES`] long:
//!
//! | word | content |
//! |---|---|
//! | 0 | magic `"SHEARCL\0"` |
//! | 1 | format version ([`FORMAT_VERSION`]) |
//! | 2 | layout tag: a hash of the record sizes of this build ([`layout_tag`]) |
//! | 3–7 | counts: particles, sphere pairs, sphere–wall, polyhedron pairs, polyhedron–wall |
//! | 8 | flags: bit 0 set when a protocol section follows the cell; bit 1 set when the cell holds polyhedra (then the particles' motion sums follow the lists) |
//! | 9 | payload length, bytes |
//! | 10 | fingerprint of the shape table (configuration, not state) |
//! | 11 | checksum ([`crate::hash::Hasher`]) over words 0–10 and the payload |
//!
//! The payload is the scalar state, then per particle its body, mass properties,
//! orientation, accumulator and reference position, then the sphere pairs (each with its
//! rolling state), the sphere–wall, polyhedron-pair and polyhedron–wall entries, then (bit 1)
//! the running motion sum of every particle that the polyhedron pairs' gap certificates are
//! measured against, then the protocol section if flagged.
//!
//! A restore checks, before it changes anything: the length, magic, version and layout tag,
//! the checksum (which covers the header), the counts against the payload length with
//! checked arithmetic, the cell's capacity and shape table, and then every record — enum
//! tags, flags, particle radii and mass properties (finite, positive), particle and wall
//! indices, list order, manifold point counts, pairs whose kind contradicts their
//! particles' shapes, motion sums (not negative; NaN or +inf, left by a step that failed on
//! a non-finite state, only disable their particle's certificates) and gap certificates
//! (finite, none on a touching pair, none larger than the pair's centre distance), the
//! protocol's parameters. Any failure is an [`Error::BadSnapshot`] naming what is wrong (or
//! [`Error::CapacityExceeded`] for a valid
//! snapshot that does not fit), and the cell is left as it was.

use crate::blocks::BlockLayout;
use crate::cell::{CellState, ShearCell, StepDiagnostics};
use crate::contact::{MAX_MANIFOLD_POINTS, ManifoldMode, Plane};
use crate::error::{Error, Result};
use crate::hash::Hasher;
use crate::law::ContactLaw;
use crate::neighbour::{RollingState, ShapePair, ShapeWallContact, SpherePair, SphereWallContact};
use crate::particle::{Body, BodyProps, SPHERE, Wrench};
use crate::protocol::ProtocolRun;
use crate::storage::Storage;
use crate::wall::{WALL_COUNT, Wall};
use glam::{DQuat, DVec3};

const MAGIC: u64 = u64::from_le_bytes(*b"SHEARCL\0");
/// Version of the snapshot format.
pub const FORMAT_VERSION: u32 = 4;
const HEADER_WORDS: usize = 12;
/// Bytes of the header (see the module docs).
pub const HEADER_BYTES: usize = 8 * HEADER_WORDS;
/// Header flag: a protocol section follows the cell's payload.
const FLAG_PROTOCOL: u64 = 1;
/// Header flag: the payload holds the particles' motion sums (a cell with polyhedra).
const FLAG_TRAVEL: u64 = 2;

mod persist;
use persist::{Counter, Persist, Writer};
pub(crate) use persist::{Reader, Sink};

/// Bytes of one saved record of each kind.
#[derive(Clone, Copy)]
struct RecordBytes {
    state: usize,
    particle: usize,
    sphere_pair: usize,
    sphere_wall: usize,
    shape_pair: usize,
    shape_wall: usize,
    protocol: usize,
    /// Offset of the `shape` word within a particle's record.
    shape_word: usize,
}

fn bytes_of<T: Persist>(x: &T) -> usize {
    let mut c = Counter(0);
    x.save(&mut c);
    c.0
}

fn record_bytes() -> RecordBytes {
    let state = CellState {
        n: 0,
        n_sphere_pairs: 0,
        n_sphere_walls: 0,
        n_shape_pairs: 0,
        n_shape_walls: 0,
        n_polyhedra: 0,
        manifold: ManifoldMode::MultiPoint,
        lx: 0.0,
        walls: [Wall::fixed(Plane {
            normal: DVec3::Z,
            offset: 0.0,
        }); WALL_COUNT],
        wall_offsets_at_build: [0.0; WALL_COUNT],
        law: ContactLaw::PAPER,
        skin: 0.0,
        dt: 0.0,
        auto_dt: false,
        gravity: DVec3::ZERO,
        time: 0.0,
        steps: 0,
        builds: 0,
        lists_valid: false,
        max_radius: 0.0,
        min_radius: 0.0,
        min_mass: 0.0,
        last: StepDiagnostics::default(),
        lx_at_build: 0.0,
        blocks: BlockLayout::SINGLE,
        imposed_gradient: None,
    };
    let body = bytes_of(&Body::default());
    let props = bytes_of(&BodyProps::default());
    RecordBytes {
        state: bytes_of(&state),
        particle: body
            + props
            + bytes_of(&DQuat::IDENTITY)
            + bytes_of(&Wrench::default())
            + bytes_of(&DVec3::ZERO),
        sphere_pair: bytes_of(&SpherePair::default()) + bytes_of(&RollingState::default()),
        sphere_wall: bytes_of(&SphereWallContact::default()),
        shape_pair: bytes_of(&ShapePair::default()),
        shape_wall: bytes_of(&ShapeWallContact::default()),
        protocol: bytes_of(&ProtocolRun::placeholder()),
        // `shape` is the last word of the mass properties.
        shape_word: body + props - 8,
    }
}

/// The layout tag of this build: a hash of the format version, the bytes of every record
/// kind and the fixed array sizes. Snapshots from a build whose records differ are refused
/// by name instead of being misread.
pub fn layout_tag() -> u64 {
    let r = record_bytes();
    let mut h = Hasher::new();
    for v in [
        FORMAT_VERSION as usize,
        r.state,
        r.particle,
        r.sphere_pair,
        r.sphere_wall,
        r.shape_pair,
        r.shape_wall,
        r.protocol,
        r.shape_word,
        MAX_MANIFOLD_POINTS,
        WALL_COUNT,
    ] {
        h.write_u64(v as u64);
    }
    h.finish()
}

/// The counts of a snapshot's lists, from its header.
#[derive(Clone, Copy)]
struct Counts {
    particles: usize,
    sphere_pairs: usize,
    sphere_walls: usize,
    shape_pairs: usize,
    shape_walls: usize,
    /// Whether the motion sums follow the lists.
    travel: bool,
}

impl Counts {
    /// Payload bytes these counts need (checked arithmetic: `None` on overflow).
    fn payload_bytes(&self, r: &RecordBytes, protocol: bool) -> Option<usize> {
        let mut total = r.state;
        for (count, size) in [
            (self.particles, r.particle),
            (self.sphere_pairs, r.sphere_pair),
            (self.sphere_walls, r.sphere_wall),
            (self.shape_pairs, r.shape_pair),
            (self.shape_walls, r.shape_wall),
        ] {
            total = total.checked_add(count.checked_mul(size)?)?;
        }
        if self.travel {
            total = total.checked_add(self.particles.checked_mul(8)?)?;
        }
        if protocol {
            total = total.checked_add(r.protocol)?;
        }
        Some(total)
    }

    /// Where the motion sums start in the payload (meaningful when `travel`; the payload
    /// length has been checked against the counts).
    fn travel_offset(&self, r: &RecordBytes) -> usize {
        r.state
            + self.particles * r.particle
            + self.sphere_pairs * r.sphere_pair
            + self.sphere_walls * r.sphere_wall
            + self.shape_pairs * r.shape_pair
            + self.shape_walls * r.shape_wall
    }
}

/// A pair's periodic image of `j` is −1, 0 or 1 (the neighbour search's only values): any
/// other would put the pair, and a gap certificate computed for it, at another distance than
/// the one its entry stands for once the lists are rebuilt.
fn periodic_image(image: f64) -> Result<()> {
    if image == -1.0 || image == 0.0 || image == 1.0 {
        Ok(())
    } else {
        Err(Error::BadSnapshot(
            "a pair's periodic image other than -1, 0 or 1",
        ))
    }
}

/// The particle index of a saved list entry, checked against the particle count.
fn particle_index(i: u32, n: usize, what: &'static str) -> Result<usize> {
    if (i as usize) < n {
        Ok(i as usize)
    } else {
        Err(Error::BadSnapshot(what))
    }
}

/// The check of a saved wall list: particle and wall indices in range, entries in strictly
/// increasing (particle, wall) order (the wall phase of a step relies on it).
struct WallOrder {
    particles: usize,
    last: Option<(u32, u32)>,
}

impl WallOrder {
    fn new(particles: usize) -> Self {
        WallOrder {
            particles,
            last: None,
        }
    }

    fn check(&mut self, particle: u32, wall: u32) -> Result<()> {
        particle_index(particle, self.particles, "a wall contact's particle index")?;
        if wall as usize >= WALL_COUNT {
            return Err(Error::BadSnapshot("a wall contact's wall index"));
        }
        if self.last.is_some_and(|k| k >= (particle, wall)) {
            return Err(Error::BadSnapshot(
                "a wall list not in (particle, wall) order",
            ));
        }
        self.last = Some((particle, wall));
        Ok(())
    }
}

impl<S: Storage> ShearCell<S> {
    /// Serialise the cell's state (no protocol): the state hash covers exactly this.
    fn save_payload(&self, s: &mut impl Sink) {
        let st = &self.state;
        st.save(s);
        for i in 0..st.n {
            self.buf.bodies[i].save(s);
            self.buf.props[i].save(s);
            self.buf.orientations[i].save(s);
            self.buf.wrenches[i].save(s);
            self.buf.reference_positions[i].save(s);
        }
        for k in 0..st.n_sphere_pairs {
            self.buf.sphere_pairs[k].save(s);
            self.buf.rolling[k].save(s);
        }
        for c in &self.buf.sphere_walls[..st.n_sphere_walls] {
            c.save(s);
        }
        for p in &self.buf.shape_pairs[..st.n_shape_pairs] {
            p.save(s);
        }
        for c in &self.buf.shape_walls[..st.n_shape_walls] {
            c.save(s);
        }
        if st.n_polyhedra > 0 {
            for t in &self.buf.travel[..st.n] {
                t.save(s);
            }
        }
    }

    /// Fingerprint of the shape table (snapshots restore only into a cell with the same
    /// shapes: the table is configuration, not state).
    fn shapes_fingerprint(&self) -> u64 {
        let mut h = Hasher::new();
        for (k, slot) in self.buf.shapes.iter().enumerate() {
            if let Some(shape) = slot {
                h.write_u64(k as u64);
                h.write_f64(shape.rounding());
                for v in shape.vertices() {
                    for c in v.to_array() {
                        h.write_f64(c);
                    }
                }
                h.write_u64(shape.face_count() as u64);
            }
        }
        h.finish()
    }

    /// Bytes a snapshot of this cell takes now (it grows with particles and contacts).
    pub fn snapshot_size(&self) -> usize {
        self.snapshot_size_with_protocol(None)
    }

    /// Bytes a snapshot of this cell and of the protocol run `protocol` (if any) takes now.
    pub fn snapshot_size_with_protocol(&self, protocol: Option<&ProtocolRun>) -> usize {
        let mut c = Counter(0);
        self.save_payload(&mut c);
        if let Some(run) = protocol {
            run.save(&mut c);
        }
        HEADER_BYTES + c.0
    }

    /// Write a snapshot into `out`; returns the bytes written. Fails with
    /// [`Error::BufferSize`] (nothing written) when `out` is too small.
    pub fn write_snapshot(&self, out: &mut [u8]) -> Result<usize> {
        self.write_snapshot_with_protocol(None, out)
    }

    /// Write a snapshot of the cell and of the protocol run that drives it (if any) into
    /// `out`; returns the bytes written. [`ShearCell::restore_snapshot`] gives the protocol
    /// run back, so a run can be continued in a fresh cell or another process.
    pub fn write_snapshot_with_protocol(
        &self,
        protocol: Option<&ProtocolRun>,
        out: &mut [u8],
    ) -> Result<usize> {
        let size = self.snapshot_size_with_protocol(protocol);
        if out.len() < size {
            return Err(Error::BufferSize {
                what: "snapshot",
                needed: size,
                given: out.len(),
            });
        }
        let st = &self.state;
        let header: [u64; HEADER_WORDS - 1] = [
            MAGIC,
            FORMAT_VERSION as u64,
            layout_tag(),
            st.n as u64,
            st.n_sphere_pairs as u64,
            st.n_sphere_walls as u64,
            st.n_shape_pairs as u64,
            st.n_shape_walls as u64,
            if protocol.is_some() { FLAG_PROTOCOL } else { 0 }
                | if st.n_polyhedra > 0 { FLAG_TRAVEL } else { 0 },
            (size - HEADER_BYTES) as u64,
            self.shapes_fingerprint(),
        ];
        let mut w = Writer {
            out: &mut out[..size],
            pos: 8 * HEADER_WORDS,
        };
        self.save_payload(&mut w);
        if let Some(run) = protocol {
            run.save(&mut w);
        }
        debug_assert_eq!(w.pos, size);
        let mut checksum = Hasher::new();
        for word in header {
            checksum.write_u64(word);
        }
        checksum.write_bytes(&out[HEADER_BYTES..size]);
        for (k, word) in header.iter().chain([checksum.finish()].iter()).enumerate() {
            out[8 * k..8 * k + 8].copy_from_slice(&word.to_le_bytes());
        }
        Ok(size)
    }

    /// Restore a snapshot written by [`ShearCell::write_snapshot`] or
    /// [`ShearCell::write_snapshot_with_protocol`] of a cell with the same shape table; the
    /// cell needs at least the capacity the snapshot uses (any cell, fresh or not, in any
    /// process). Returns the protocol run the snapshot holds, if any. On any error the cell
    /// is unchanged; see the module docs for what is checked.
    pub fn restore_snapshot(&mut self, data: &[u8]) -> Result<Option<ProtocolRun>> {
        if data.len() < HEADER_BYTES {
            return Err(Error::BadSnapshot("shorter than its header"));
        }
        let word = |k: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&data[8 * k..8 * k + 8]);
            u64::from_le_bytes(b)
        };
        if word(0) != MAGIC {
            return Err(Error::BadSnapshot("not a shearcell snapshot (magic)"));
        }
        if word(1) != FORMAT_VERSION as u64 {
            return Err(Error::BadSnapshot("unsupported format version"));
        }
        if word(2) != layout_tag() {
            return Err(Error::BadSnapshot(
                "written by a build with another record layout (layout tag)",
            ));
        }
        let payload = &data[HEADER_BYTES..];
        if word(9) != payload.len() as u64 {
            return Err(Error::BadSnapshot("length does not match its header"));
        }
        let mut checksum = Hasher::new();
        for k in 0..HEADER_WORDS - 1 {
            checksum.write_u64(word(k));
        }
        checksum.write_bytes(payload);
        if checksum.finish() != word(HEADER_WORDS - 1) {
            return Err(Error::BadSnapshot("checksum mismatch (corrupted)"));
        }
        let flags = word(8);
        if flags & !(FLAG_PROTOCOL | FLAG_TRAVEL) != 0 {
            return Err(Error::BadSnapshot("unknown header flags"));
        }
        let has_protocol = flags & FLAG_PROTOCOL != 0;
        let count = |k: usize| {
            usize::try_from(word(k)).map_err(|_| Error::BadSnapshot("a count out of range"))
        };
        let counts = Counts {
            particles: count(3)?,
            sphere_pairs: count(4)?,
            sphere_walls: count(5)?,
            shape_pairs: count(6)?,
            shape_walls: count(7)?,
            travel: flags & FLAG_TRAVEL != 0,
        };
        let sizes = record_bytes();
        if counts.payload_bytes(&sizes, has_protocol) != Some(payload.len()) {
            return Err(Error::BadSnapshot("payload size does not match its counts"));
        }
        self.check_capacity_for(&counts)?;
        if word(10) != self.shapes_fingerprint() {
            return Err(Error::BadSnapshot(
                "the cell's shape table differs from the snapshot's",
            ));
        }
        // Everything the cell would read is checked before anything is written.
        self.validate_payload(payload, &counts, &sizes, has_protocol)?;
        Ok(self.load_payload(payload, &counts, has_protocol))
    }

    /// A valid snapshot that does not fit this cell.
    fn check_capacity_for(&self, c: &Counts) -> Result<()> {
        let b = &self.buf;
        let fits = [
            (
                c.particles,
                b.bodies.len(),
                "particles (to restore the snapshot)",
            ),
            (
                c.sphere_pairs,
                b.sphere_pairs.len(),
                "sphere pairs (to restore the snapshot)",
            ),
            (
                c.sphere_walls,
                b.sphere_walls.len(),
                "sphere-wall contacts (to restore the snapshot)",
            ),
            (
                c.shape_pairs,
                b.shape_pairs.len(),
                "polyhedron pairs (to restore the snapshot)",
            ),
            (
                c.shape_walls,
                b.shape_walls.len(),
                "polyhedron-wall contacts (to restore the snapshot)",
            ),
        ];
        for (need, have, what) in fits {
            if need > have {
                return Err(Error::CapacityExceeded(what));
            }
        }
        Ok(())
    }

    /// Decode every record of a payload whose length matches `counts` and check what a step
    /// relies on; writes nothing.
    fn validate_payload(
        &self,
        payload: &[u8],
        counts: &Counts,
        sizes: &RecordBytes,
        has_protocol: bool,
    ) -> Result<()> {
        let mut r = Reader {
            data: payload,
            pos: 0,
        };
        let state = CellState::load(&mut r)?;
        let n = counts.particles;
        if [
            state.n,
            state.n_sphere_pairs,
            state.n_sphere_walls,
            state.n_shape_pairs,
            state.n_shape_walls,
        ] != [
            n,
            counts.sphere_pairs,
            counts.sphere_walls,
            counts.shape_pairs,
            counts.shape_walls,
        ] {
            return Err(Error::BadSnapshot(
                "the state's counts differ from the header's",
            ));
        }
        // The shape of particle `i`, read from its record.
        let shape_of = |i: usize| -> Result<u32> {
            let at = sizes.state + i * sizes.particle + sizes.shape_word;
            u32::load(&mut Reader {
                data: payload,
                pos: at,
            })
        };
        let mut polyhedra = 0usize;
        for _ in 0..n {
            let body = Body::load(&mut r)?;
            let props = BodyProps::load(&mut r)?;
            // What no step changes and every step divides by or scales with.
            let positive = |x: f64| x.is_finite() && x > 0.0;
            let positive3 = |v: DVec3| positive(v.x) && positive(v.y) && positive(v.z);
            if !positive(body.radius) {
                return Err(Error::BadSnapshot(
                    "a particle radius not finite and positive",
                ));
            }
            // A particle bound to a wall has zero inverse mass and inertia.
            let inverse = if props.is_bound() {
                props.inv_inertia == DVec3::ZERO
            } else {
                positive(props.inv_mass) && positive3(props.inv_inertia)
            };
            if !(positive(props.mass)
                && inverse
                && positive(props.volume)
                && positive3(props.inertia))
            {
                return Err(Error::BadSnapshot(
                    "a particle's mass properties not finite and positive",
                ));
            }
            if props.shape != SPHERE {
                let known = self
                    .buf
                    .shapes
                    .get(props.shape as usize - 1)
                    .is_some_and(Option::is_some);
                if !known {
                    return Err(Error::BadSnapshot(
                        "a particle's shape id is not in the table",
                    ));
                }
                polyhedra += 1;
            }
            DQuat::load(&mut r)?;
            Wrench::load(&mut r)?;
            DVec3::load(&mut r)?;
        }
        if polyhedra != state.n_polyhedra {
            return Err(Error::BadSnapshot(
                "the polyhedron count differs from the particles' shapes",
            ));
        }
        let pair = |i: u32, j: u32| -> Result<(u32, u32)> {
            let (i, j) = (
                particle_index(i, n, "a pair's particle index")?,
                particle_index(j, n, "a pair's particle index")?,
            );
            if i >= j {
                return Err(Error::BadSnapshot("a pair not in (i < j) order"));
            }
            Ok((shape_of(i)?, shape_of(j)?))
        };
        for _ in 0..counts.sphere_pairs {
            let p = SpherePair::load(&mut r)?;
            RollingState::load(&mut r)?;
            if pair(p.i, p.j)? != (SPHERE, SPHERE) {
                return Err(Error::BadSnapshot("a sphere pair involves a polyhedron"));
            }
            periodic_image(p.image)?;
        }
        let mut order = WallOrder::new(n);
        for _ in 0..counts.sphere_walls {
            let c = SphereWallContact::load(&mut r)?;
            order.check(c.particle, c.wall)?;
            if shape_of(c.particle as usize)? != SPHERE {
                return Err(Error::BadSnapshot("a sphere-wall contact of a polyhedron"));
            }
        }
        if counts.travel != (state.n_polyhedra > 0) {
            return Err(Error::BadSnapshot(
                "motion sums flagged without polyhedra, or missing with them",
            ));
        }
        // Random access to what the certificates are checked against.
        let at = |pos: usize| Reader { data: payload, pos };
        let travel_of = |i: usize| f64::load(&mut at(counts.travel_offset(sizes) + 8 * i));
        let position_of = |i: usize| Body::load(&mut at(sizes.state + i * sizes.particle));
        for k in 0..n * usize::from(counts.travel) {
            let t = travel_of(k)?;
            // NaN or +inf (after a step that failed on a non-finite state) only keeps its
            // particle's pairs from being skipped; a negative sum could skip a touching pair.
            if t < 0.0 {
                return Err(Error::BadSnapshot("a negative motion sum"));
            }
        }
        for _ in 0..counts.shape_pairs {
            let p = ShapePair::load(&mut r)?;
            if pair(p.i, p.j)? == (SPHERE, SPHERE) {
                return Err(Error::BadSnapshot("a polyhedron pair of two spheres"));
            }
            periodic_image(p.image)?;
            if !p.gap_threshold.is_finite() {
                return Err(Error::BadSnapshot("a gap certificate not finite"));
            }
            if p.gap_threshold > 0.0 {
                // The certified gap left is at most the centre distance now.
                let (bi, bj) = (position_of(p.i as usize)?, position_of(p.j as usize)?);
                let xj = bj.position + DVec3::X * (p.image * state.lx);
                let d = (bi.position - xj).length();
                let left = p.gap_threshold - travel_of(p.i as usize)? - travel_of(p.j as usize)?;
                // (NaN: a non-finite motion sum, which never lets the pair be skipped.)
                if p.points != 0 || left > d * (1.0 + 1e-9) {
                    return Err(Error::BadSnapshot(
                        "a gap certificate on a touching pair or beyond its centre distance",
                    ));
                }
            }
            if p.points as usize > MAX_MANIFOLD_POINTS {
                return Err(Error::BadSnapshot(
                    "a contact with too many manifold points",
                ));
            }
        }
        let mut order = WallOrder::new(n);
        for _ in 0..counts.shape_walls {
            let c = ShapeWallContact::load(&mut r)?;
            order.check(c.particle, c.wall)?;
            if shape_of(c.particle as usize)? == SPHERE {
                return Err(Error::BadSnapshot("a polyhedron-wall contact of a sphere"));
            }
            if c.points as usize > MAX_MANIFOLD_POINTS {
                return Err(Error::BadSnapshot(
                    "a contact with too many manifold points",
                ));
            }
        }
        // The motion sums were checked above.
        r.pos += 8 * n * usize::from(counts.travel);
        if has_protocol {
            let run = ProtocolRun::load(&mut r)?;
            if run.protocol.validate().is_err()
                || !(run.wall_mass.is_finite() && run.wall_mass > 0.0)
            {
                return Err(Error::BadSnapshot("the protocol's parameters are invalid"));
            }
        }
        debug_assert_eq!(r.pos, payload.len());
        Ok(())
    }

    /// Overwrite the state with a validated payload.
    fn load_payload(
        &mut self,
        payload: &[u8],
        counts: &Counts,
        has_protocol: bool,
    ) -> Option<ProtocolRun> {
        let mut r = Reader {
            data: payload,
            pos: 0,
        };
        // Validated by `validate_payload`: decoding cannot fail here.
        let valid = "validated snapshot";
        self.state = CellState::load(&mut r).expect(valid);
        let b = &mut self.buf;
        for i in 0..counts.particles {
            b.bodies[i] = Persist::load(&mut r).expect(valid);
            b.props[i] = Persist::load(&mut r).expect(valid);
            b.orientations[i] = Persist::load(&mut r).expect(valid);
            b.wrenches[i] = Persist::load(&mut r).expect(valid);
            b.reference_positions[i] = Persist::load(&mut r).expect(valid);
        }
        for k in 0..counts.sphere_pairs {
            b.sphere_pairs[k] = Persist::load(&mut r).expect(valid);
            b.rolling[k] = Persist::load(&mut r).expect(valid);
        }
        for c in &mut b.sphere_walls[..counts.sphere_walls] {
            *c = Persist::load(&mut r).expect(valid);
        }
        for p in &mut b.shape_pairs[..counts.shape_pairs] {
            *p = Persist::load(&mut r).expect(valid);
        }
        for c in &mut b.shape_walls[..counts.shape_walls] {
            *c = Persist::load(&mut r).expect(valid);
        }
        if counts.travel {
            for t in &mut b.travel[..counts.particles] {
                *t = Persist::load(&mut r).expect(valid);
            }
        }
        let run = has_protocol.then(|| ProtocolRun::load(&mut r).expect(valid));
        self.recount_blocks();
        self.motion_changed();
        self.contact_scale = self.compute_contact_scale();
        self.bound = self.count_bound();
        run
    }

    /// A 64-bit hash of the whole cell state (positions, velocities, orientations, forces,
    /// contact histories, walls, time; not a protocol run): equal states give equal hashes,
    /// so two runs can be compared bit for bit without copying their state.
    pub fn state_hash(&self) -> u64 {
        let mut h = Hasher::new();
        self.save_payload(&mut h);
        h.finish()
    }
}
