//! The snapshot's word codec: where words go ([`Sink`]: the checksum, a byte counter, the
//! caller's buffer), where they come from ([`Reader`]), and how each saved type is written and
//! read back ([`Persist`], one `persist_struct!` line per plain record).

use crate::blocks::BlockLayout;
use crate::cell::{CellState, StepDiagnostics};
use crate::contact::polyhedron::PairCache;
use crate::contact::{ManifoldMode, Plane};
use crate::error::{Error, Result};
use crate::hash::Hasher;
use crate::law::{ContactLaw, NormalDamping};
use crate::neighbour::{
    PointHistory, RollingState, ShapePair, ShapeWallContact, SpherePair, SphereWallContact,
};
use crate::particle::{Body, BodyProps, Wrench};
use crate::protocol::{ProtocolRun, ShearProtocol, Stage};
use crate::wall::{Wall, WallControl};
use glam::{DMat3, DQuat, DVec3};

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
pub(super) struct Counter(pub(super) usize);
impl Sink for Counter {
    fn word(&mut self, _: u64) {
        self.0 += 8;
    }
}

/// Writes into a byte slice known to be large enough.
pub(super) struct Writer<'a> {
    pub(super) out: &'a mut [u8],
    pub(super) pos: usize,
}
impl Sink for Writer<'_> {
    fn word(&mut self, w: u64) {
        self.out[self.pos..self.pos + 8].copy_from_slice(&w.to_le_bytes());
        self.pos += 8;
    }
}

/// Reads words from a byte slice whose length has been checked against the counts.
pub(crate) struct Reader<'a> {
    pub(super) data: &'a [u8],
    pub(super) pos: usize,
}
impl Reader<'_> {
    fn word(&mut self) -> Result<u64> {
        let bytes = self
            .data
            .get(self.pos..self.pos + 8)
            .ok_or(Error::BadSnapshot("truncated record"))?;
        let mut b = [0u8; 8];
        b.copy_from_slice(bytes);
        self.pos += 8;
        Ok(u64::from_le_bytes(b))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.word()?))
    }
}

/// A value that can be written to and read from a snapshot. `load` refuses words that no
/// `save` writes (unknown enum tags, flags other than 0 and 1, indices that do not fit).
pub(crate) trait Persist: Sized {
    fn save(&self, s: &mut impl Sink);
    fn load(r: &mut Reader<'_>) -> Result<Self>;
}

impl Persist for f64 {
    fn save(&self, s: &mut impl Sink) {
        s.word(self.to_bits());
    }
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        r.f64()
    }
}
impl Persist for u32 {
    fn save(&self, s: &mut impl Sink) {
        s.word(*self as u64);
    }
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        u32::try_from(r.word()?).map_err(|_| Error::BadSnapshot("a 32-bit field out of range"))
    }
}
impl Persist for u64 {
    fn save(&self, s: &mut impl Sink) {
        s.word(*self);
    }
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        r.word()
    }
}
impl Persist for usize {
    fn save(&self, s: &mut impl Sink) {
        s.word(*self as u64);
    }
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        usize::try_from(r.word()?).map_err(|_| Error::BadSnapshot("a count out of range"))
    }
}
impl Persist for bool {
    fn save(&self, s: &mut impl Sink) {
        s.word(*self as u64);
    }
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        match r.word()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(Error::BadSnapshot("a flag is neither 0 nor 1")),
        }
    }
}
impl Persist for DVec3 {
    fn save(&self, s: &mut impl Sink) {
        for c in self.to_array() {
            c.save(s);
        }
    }
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        Ok(DVec3::new(r.f64()?, r.f64()?, r.f64()?))
    }
}
impl Persist for DQuat {
    fn save(&self, s: &mut impl Sink) {
        for c in self.to_array() {
            c.save(s);
        }
    }
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        Ok(DQuat::from_xyzw(r.f64()?, r.f64()?, r.f64()?, r.f64()?))
    }
}
impl<T: Persist + Copy, const K: usize> Persist for [T; K] {
    fn save(&self, s: &mut impl Sink) {
        for x in self {
            x.save(s);
        }
    }
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        const { assert!(K > 0, "arrays in snapshots are never empty") };
        let first = T::load(r)?;
        let mut out = [first; K];
        for x in &mut out[1..] {
            *x = T::load(r)?;
        }
        Ok(out)
    }
}
impl Persist for Option<f64> {
    fn save(&self, s: &mut impl Sink) {
        self.is_some().save(s);
        self.unwrap_or(0.0).save(s);
    }
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        let some = bool::load(r)?;
        let v = r.f64()?;
        Ok(some.then_some(v))
    }
}
impl Persist for Option<DMat3> {
    fn save(&self, s: &mut impl Sink) {
        self.is_some().save(s);
        for c in self.unwrap_or(DMat3::ZERO).to_cols_array() {
            c.save(s);
        }
    }
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        let some = bool::load(r)?;
        let cols: [f64; 9] = Persist::load(r)?;
        Ok(some.then(|| DMat3::from_cols_array(&cols)))
    }
}

/// Implement [`Persist`] for a struct field by field, in the order listed. Both directions
/// name every field (the save destructures without `..`), so a field missing from the list
/// fails to compile.
macro_rules! persist_struct {
    ($t:ident { $($f:ident),* $(,)? }) => {
        impl Persist for $t {
            fn save(&self, s: &mut impl Sink) {
                let $t { $($f),* } = self;
                $( $f.save(s); )*
            }
            fn load(r: &mut Reader<'_>) -> Result<Self> {
                Ok($t { $( $f: Persist::load(r)?, )* })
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
    gap_threshold,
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
persist_struct!(BlockLayout {
    sx,
    inv_x,
    sy,
    sz,
    y0,
    inv_y,
    z0,
    inv_z
});
persist_struct!(CellState {
    n,
    n_sphere_pairs,
    n_sphere_walls,
    n_shape_pairs,
    n_shape_walls,
    n_polyhedra,
    manifold,
    lx,
    walls,
    wall_offsets_at_build,
    law,
    skin,
    dt,
    auto_dt,
    gravity,
    time,
    steps,
    builds,
    lists_valid,
    max_radius,
    min_radius,
    min_mass,
    last,
    lx_at_build,
    blocks,
    imposed_gradient,
});
persist_struct!(ShearProtocol {
    preparation_stress,
    shear_stress,
    load_change_time,
    friction_start_time,
    shear_start_time,
    shear_rate,
    approach_velocity,
    wall_mass_ratio,
    law,
});
persist_struct!(ProtocolRun {
    protocol,
    stage,
    friction_on,
    wall_mass,
    k0,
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
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        let mut b = [0u8; 40];
        for chunk in b.chunks_exact_mut(8) {
            chunk.copy_from_slice(&r.word()?.to_le_bytes());
        }
        // Any bytes are a valid cache (invalid content only costs a cold start).
        Ok(PairCache::from_bytes(&b))
    }
}

impl Persist for ManifoldMode {
    fn save(&self, s: &mut impl Sink) {
        (*self as u8 as u64).save(s);
    }
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        match r.word()? {
            0 => Ok(ManifoldMode::SinglePoint),
            1 => Ok(ManifoldMode::MultiPoint),
            _ => Err(Error::BadSnapshot("unknown manifold mode")),
        }
    }
}

impl Persist for Stage {
    fn save(&self, s: &mut impl Sink) {
        (*self as u32 as u64).save(s);
    }
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        match r.word()? {
            0 => Ok(Stage::Approach),
            1 => Ok(Stage::Compression),
            2 => Ok(Stage::Shear),
            _ => Err(Error::BadSnapshot("unknown protocol stage")),
        }
    }
}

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
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        let tag = r.word()?;
        let (mass, load) = (r.f64()?, r.f64()?);
        match tag {
            0 => Ok(WallControl::Kinematic),
            1 => Ok(WallControl::Load { mass, load }),
            _ => Err(Error::BadSnapshot("unknown wall control")),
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
    fn load(r: &mut Reader<'_>) -> Result<Self> {
        let tag = r.word()?;
        let v = r.f64()?;
        match tag {
            0 => Ok(NormalDamping::Restitution(v)),
            1 => Ok(NormalDamping::Rate(v)),
            _ => Err(Error::BadSnapshot("unknown normal damping kind")),
        }
    }
}
