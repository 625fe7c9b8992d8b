//! The per-pair contact for a host engine that owns the particles (LAMMPS, a custom MPI
//! code): `shearcell_pair_*`. It forwards to `shearcell_kernel::pair`, which calls the
//! cell's own force code, so a pair evaluated here has the cell's bits.
//!
//! Two immutable handles: `ShearcellPairParams` (the law resolved for a time step) and
//! `ShearcellPairShape` (a rounded polyhedron in its body frame). They are never changed
//! after creation, so, unlike a cell, one handle may be used by many threads at once. The
//! evaluation calls have no handle state to record a message in: they report through the
//! status alone.
//!
//! Conventions: SI units. The normal points from B to A; the force is the force on A (B,
//! or the wall, receives the opposite); torques are about each body's centre of mass. B is
//! passed at the periodic image that neighbours A. The history is a block of doubles the
//! host stores with the pair (all zero: no contact), moves between ranks and writes to
//! restart files; a pair must be evaluated with the same A and B every step.

use crate::defs::{ShearcellBodyFrame, ShearcellContactLaw};
use crate::guard::{
    check_optional, check_ptr, finite, finite_all, read, slice, slice_mut, with_message, write,
};
use crate::results::ShearcellShapeInfo;
use crate::status::{Failure, FfiResult, ShearcellStatus, status_of};
use crate::types::{
    SHEARCELL_MAX_SHAPE_POINTS, ShearcellMessage, ShearcellShapeKind, flag, manifold, quat, vec3,
};
use shearcell_kernel::DVec3;
use shearcell_kernel::contact::Plane;
use shearcell_kernel::pair::{
    self, PairBody, PairForce, PairParams, PairWall, ShapeHistory, SphereHistory,
};
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
use shearcell_kernel::wall::WallId;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Doubles in a `ShearcellSphereHistory` (sphere-sphere and sphere-wall contacts).
pub const SHEARCELL_SPHERE_HISTORY_DOUBLES: usize = 7;

/// Doubles in a `ShearcellShapeHistory` (the history of a contact involving a polyhedron).
pub const SHEARCELL_SHAPE_HISTORY_DOUBLES: usize = 25;

const _: () = assert!(SHEARCELL_SHAPE_HISTORY_DOUBLES * 8 == ShapeHistory::BYTES);

/// The contact law resolved for per-pair calls at one time step (immutable, thread-safe).
///
/// Create it with `shearcell_pair_params_create`, destroy it with `shearcell_pair_params_destroy`.
pub struct ShearcellPairParams(PairParams);

/// A rounded polyhedron for per-pair calls, in its body frame (immutable, thread-safe).
///
/// Create it with `shearcell_pair_shape_create_regular` or `shearcell_pair_shape_create_convex`,
/// destroy it with `shearcell_pair_shape_destroy`.
pub struct ShearcellPairShape(ConvexPolyhedron);

/// One body of a pair at the force evaluation.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellPairBody {
    /// Centre of mass, m (B at the periodic image that neighbours A).
    pub position: [f64; 3],
    /// Body-to-world rotation `{x, y, z, w}`, a unit quaternion (ignored for a sphere).
    pub orientation: [f64; 4],
    /// Velocity the dashpots see, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity the dashpots see (world frame), rad/s.
    pub angular_velocity: [f64; 3],
    /// Mid-step velocity, which advances the springs, m/s (velocity Verlet: the velocity).
    pub half_velocity: [f64; 3],
    /// Mid-step angular velocity (world frame), rad/s.
    pub half_angular_velocity: [f64; 3],
    /// Radius of a sphere, m (> 0; ignored for a polyhedron).
    pub radius: f64,
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Principal moments of inertia, kg m^2 (> 0; a solid sphere: 0.4 m r^2 each).
    pub inertia: [f64; 3],
}

/// A wall as one side of a contact: a translating plane.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellPairWall {
    /// Unit normal pointing into the particles (the contact normal).
    pub normal: [f64; 3],
    /// Signed distance of the plane from the origin along `normal`, m.
    pub offset: f64,
    /// Velocity the dashpots see, m/s.
    pub velocity: [f64; 3],
    /// Mid-step velocity, which advances the springs, m/s.
    pub half_velocity: [f64; 3],
    /// A `ShearcellWall`, which selects the friction coefficient.
    ///
    /// Top/bottom: `wall_friction`; front/back: `side_wall_friction`.
    pub wall: u32,
}

/// History of a contact of two spheres or of a sphere and a wall (all zero: no contact).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShearcellSphereHistory {
    /// Tangential spring displacement of A's contact point relative to B's, m.
    pub tangential: [f64; 3],
    /// Rolling spring torque on A, N m.
    pub rolling_torque: [f64; 3],
    /// 1 if the bodies touched at the last advancing evaluation, else 0.
    pub touching: f64,
}

/// History of a contact involving a polyhedron: opaque doubles (all zero: no contact).
///
/// Holds the geometry's warm start and each manifold point's tangential history. Any
/// content is safe to pass (invalid parts are ignored); copy it bit for bit.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearcellShapeHistory {
    /// The stored history.
    pub words: [f64; SHEARCELL_SHAPE_HISTORY_DOUBLES],
}

/// What one contact evaluation exerts (all zero when the bodies exert no force).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShearcellPairForce {
    /// Force on A, N (B or the wall receives the opposite).
    pub force: [f64; 3],
    /// Torque on A about its centre of mass, N m.
    pub torque_a: [f64; 3],
    /// Torque on B about its centre of mass, N m (zero for a wall).
    pub torque_b: [f64; 3],
    /// Overlap, m (largest point overlap of a manifold; negative for a release correction).
    pub overlap: f64,
    /// Contact points (0: no force).
    pub points: u32,
    /// 1 if the history after the call is not all zero: the host must keep the pair.
    pub touching: u32,
}

// ----- conversions -------------------------------------------------------------------------

unsafe fn read_body(p: *const ShearcellPairBody, what: &str, sphere: bool) -> FfiResult<PairBody> {
    // SAFETY: the caller's contract.
    let b = unsafe { read(p, what) }?;
    let body = kernel_body(&b);
    body.validate(sphere)
        .map_err(|e| Failure::new(status_of(&e), format!("{what}: {e}")))?;
    Ok(body)
}

fn kernel_body(b: &ShearcellPairBody) -> PairBody {
    PairBody {
        position: vec3(b.position),
        orientation: quat(b.orientation),
        velocity: vec3(b.velocity),
        angular_velocity: vec3(b.angular_velocity),
        half_velocity: vec3(b.half_velocity),
        half_angular_velocity: vec3(b.half_angular_velocity),
        radius: b.radius,
        mass: b.mass,
        inertia: vec3(b.inertia),
    }
}

unsafe fn read_wall(p: *const ShearcellPairWall) -> FfiResult<PairWall> {
    // SAFETY: the caller's contract.
    let w = unsafe { read(p, "wall") }?;
    let wall = PairWall {
        plane: Plane {
            normal: vec3(w.normal),
            offset: w.offset,
        },
        velocity: vec3(w.velocity),
        half_velocity: vec3(w.half_velocity),
        wall: WallId::from_index(w.wall as usize).ok_or_else(|| {
            Failure::new(
                ShearcellStatus::OutOfRange,
                format!("wall.wall {} is not a ShearcellWall (0 ..= 3)", w.wall),
            )
        })?,
    };
    wall.validate()?;
    Ok(wall)
}

fn sphere_history(h: &ShearcellSphereHistory) -> FfiResult<SphereHistory> {
    finite_all(&h.tangential, "history.tangential")?;
    finite_all(&h.rolling_torque, "history.rolling_torque")?;
    finite(h.touching, "history.touching")?;
    Ok(SphereHistory {
        tangential: vec3(h.tangential),
        rolling_torque: vec3(h.rolling_torque),
        touching: h.touching != 0.0,
    })
}

fn sphere_history_out(h: &SphereHistory) -> ShearcellSphereHistory {
    ShearcellSphereHistory {
        tangential: h.tangential.to_array(),
        rolling_torque: h.rolling_torque.to_array(),
        touching: f64::from(u8::from(h.touching)),
    }
}

fn shape_history(h: &ShearcellShapeHistory) -> ShapeHistory {
    let mut bytes = [0u8; ShapeHistory::BYTES];
    for (out, w) in bytes.chunks_exact_mut(8).zip(h.words) {
        out.copy_from_slice(&w.to_bits().to_ne_bytes());
    }
    ShapeHistory::from_bytes(&bytes)
}

fn shape_history_out(h: &ShapeHistory) -> ShearcellShapeHistory {
    let bytes = h.to_bytes();
    let mut words = [0.0; SHEARCELL_SHAPE_HISTORY_DOUBLES];
    for (w, b) in words.iter_mut().zip(bytes.chunks_exact(8)) {
        let mut x = [0u8; 8];
        x.copy_from_slice(b);
        *w = f64::from_bits(u64::from_ne_bytes(x));
    }
    ShearcellShapeHistory { words }
}

fn force_out(f: Option<PairForce>, touching: bool) -> ShearcellPairForce {
    let f = f.unwrap_or_default();
    ShearcellPairForce {
        force: f.force.to_array(),
        torque_a: f.torque_a.to_array(),
        torque_b: f.torque_b.to_array(),
        overlap: f.overlap,
        points: f.points,
        touching: u32::from(touching),
    }
}

/// Run an evaluation body: no handle state, the status alone.
fn evaluate(f: impl FnOnce() -> FfiResult) -> ShearcellStatus {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => ShearcellStatus::Ok,
        Ok(Err(failure)) => failure.status,
        Err(_) => ShearcellStatus::Panic,
    }
}

unsafe fn params_ref<'a>(p: *const ShearcellPairParams) -> FfiResult<&'a PairParams> {
    check_ptr(p, "params")?;
    // SAFETY: the caller's contract: a live handle.
    Ok(unsafe { &(*p).0 })
}

unsafe fn shape_ref<'a>(
    p: *const ShearcellPairShape,
    what: &str,
) -> FfiResult<Option<&'a ConvexPolyhedron>> {
    check_optional(p, what)?;
    // SAFETY: the caller's contract: NULL or a live handle.
    Ok(unsafe { p.as_ref() }.map(|s| &s.0))
}

// ----- handles -----------------------------------------------------------------------------

/// Resolve `law` for per-pair calls at time step `time_step` (s); `*out` gets the new handle.
///
/// `manifold` is a `ShearcellManifold`. `corrections` (0/1): 1 applies the cell's
/// touch-down and release dashpot corrections to sphere contacts (the cell's law, bit for
/// bit); 0 gives the plain linear spring-dashpot of LAMMPS `gran/hooke/history`. `message`
/// is optional. Fails on a bad law (the first bad field named), a non-positive time step or
/// a bad enum or flag.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_pair_params_create(
    law: *const ShearcellContactLaw,
    time_step: f64,
    manifold_mode: u32,
    corrections: u32,
    out: *mut *mut ShearcellPairParams,
    message: *mut ShearcellMessage,
) -> ShearcellStatus {
    with_message("shearcell_pair_params_create", message, || {
        // SAFETY: the caller's contract.
        let law = unsafe { read(law, "law") }?.to_kernel()?;
        finite(time_step, "time_step")?;
        let mode = manifold(manifold_mode)?;
        let corrections = flag(corrections, "corrections")?;
        check_ptr(out, "out")?;
        let params = PairParams::new(&law, time_step, mode, corrections)?;
        // SAFETY: checked.
        unsafe { write(out, Box::into_raw(Box::new(ShearcellPairParams(params)))) };
        Ok(())
    })
}

/// Destroy a params handle (NULL is refused with NULL_POINTER).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_pair_params_destroy(
    params: *mut ShearcellPairParams,
) -> ShearcellStatus {
    evaluate(|| {
        check_ptr(params, "params")?;
        // SAFETY: the caller's contract: a live handle, destroyed once.
        drop(unsafe { Box::from_raw(params) });
        Ok(())
    })
}

/// A built-in rounded shape (`kind`, core size and rounding in m); `*out` gets the new handle.
///
/// As `shearcell_cell_add_regular_shape`. `message` is optional.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_pair_shape_create_regular(
    kind: u32,
    core_size: f64,
    rounding: f64,
    out: *mut *mut ShearcellPairShape,
    message: *mut ShearcellMessage,
) -> ShearcellStatus {
    with_message("shearcell_pair_shape_create_regular", message, || {
        finite(core_size, "core_size")?;
        finite(rounding, "rounding")?;
        check_ptr(out, "out")?;
        let shape = match kind {
            k if k == ShearcellShapeKind::Tetrahedron as u32 => {
                ConvexPolyhedron::tetrahedron(core_size, rounding)
            }
            k if k == ShearcellShapeKind::Octahedron as u32 => {
                ConvexPolyhedron::octahedron(core_size, rounding)
            }
            k if k == ShearcellShapeKind::Cube as u32 => {
                ConvexPolyhedron::cube(core_size, rounding)
            }
            _ => {
                return Err(Failure::new(
                    ShearcellStatus::OutOfRange,
                    format!("kind {kind} is not a ShearcellShapeKind (0 ..= 2)"),
                ));
            }
        }?;
        // SAFETY: checked.
        unsafe { write(out, Box::into_raw(Box::new(ShearcellPairShape(shape)))) };
        Ok(())
    })
}

/// The hull of `count` points (m) rounded by `rounding` (m); `*out` gets the new handle.
///
/// As `shearcell_cell_add_convex_shape`: the shape is stored in its body frame (centroid,
/// principal axes) and `*frame` (optional) receives how the caller's coordinates map to it.
/// `message` is optional.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_pair_shape_create_convex(
    vertices: *const f64,
    count: usize,
    rounding: f64,
    out: *mut *mut ShearcellPairShape,
    frame: *mut ShearcellBodyFrame,
    message: *mut ShearcellMessage,
) -> ShearcellStatus {
    with_message("shearcell_pair_shape_create_convex", message, || {
        if count == 0 || count > SHEARCELL_MAX_SHAPE_POINTS {
            return Err(Failure::new(
                ShearcellStatus::OutOfRange,
                format!("count = {count} is outside 1 ..= {SHEARCELL_MAX_SHAPE_POINTS}"),
            ));
        }
        // SAFETY: the caller's contract; 3 * count <= 192.
        let xs = unsafe { slice(vertices, 3 * count, "vertices") }?;
        finite_all(xs, "vertices")?;
        finite(rounding, "rounding")?;
        check_ptr(out, "out")?;
        check_optional(frame, "frame")?;
        let mut points = [DVec3::ZERO; SHEARCELL_MAX_SHAPE_POINTS];
        for (p, x) in points.iter_mut().zip(xs.chunks_exact(3)) {
            *p = DVec3::new(x[0], x[1], x[2]);
        }
        let (shape, body) = ConvexPolyhedron::from_vertices(&points[..count], rounding)?;
        if !frame.is_null() {
            let f = ShearcellBodyFrame {
                translation: body.translation.to_array(),
                rotation: body.rotation.to_array(),
            };
            // SAFETY: checked.
            unsafe { write(frame, f) };
        }
        // SAFETY: checked.
        unsafe { write(out, Box::into_raw(Box::new(ShearcellPairShape(shape)))) };
        Ok(())
    })
}

/// Volume, sizes and inertia per unit density of a pair shape.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_pair_shape_info(
    shape: *const ShearcellPairShape,
    out: *mut ShearcellShapeInfo,
) -> ShearcellStatus {
    evaluate(|| {
        check_ptr(shape, "shape")?;
        check_ptr(out, "out")?;
        // SAFETY: the caller's contract: a live handle; `out` checked.
        unsafe { write(out, ShearcellShapeInfo::from_kernel(&(*shape).0)) };
        Ok(())
    })
}

/// Destroy a shape handle (NULL is refused with NULL_POINTER).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_pair_shape_destroy(
    shape: *mut ShearcellPairShape,
) -> ShearcellStatus {
    evaluate(|| {
        check_ptr(shape, "shape")?;
        // SAFETY: the caller's contract: a live handle, destroyed once.
        drop(unsafe { Box::from_raw(shape) });
        Ok(())
    })
}

// ----- evaluation --------------------------------------------------------------------------

/// Contact of spheres A and B: `*out` gets the force, `*history` moves on when `advance` is 1.
///
/// `advance` 0 evaluates the current history without changing it. Fails (nothing written)
/// on NULL or misaligned pointers, non-finite numbers, a non-positive mass, inertia or
/// radius, or a flag other than 0/1.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_pair_sphere_sphere(
    params: *const ShearcellPairParams,
    a: *const ShearcellPairBody,
    b: *const ShearcellPairBody,
    history: *mut ShearcellSphereHistory,
    advance: u32,
    out: *mut ShearcellPairForce,
) -> ShearcellStatus {
    evaluate(|| {
        // SAFETY (all reads): the caller's contract.
        let params = unsafe { params_ref(params) }?;
        let (a, b) = unsafe { (read_body(a, "a", true)?, read_body(b, "b", true)?) };
        let mut h = sphere_history(&unsafe { read(history.cast_const(), "history") }?)?;
        let advance = flag(advance, "advance")?;
        check_ptr(out, "out")?;
        let f = pair::sphere_sphere(params, &a, &b, &mut h, advance);
        // SAFETY: both checked.
        unsafe {
            write(history, sphere_history_out(&h));
            write(out, force_out(f, h != SphereHistory::default()));
        }
        Ok(())
    })
}

/// Contact of sphere A with a wall (see `shearcell_pair_sphere_sphere`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_pair_sphere_wall(
    params: *const ShearcellPairParams,
    a: *const ShearcellPairBody,
    wall: *const ShearcellPairWall,
    history: *mut ShearcellSphereHistory,
    advance: u32,
    out: *mut ShearcellPairForce,
) -> ShearcellStatus {
    evaluate(|| {
        // SAFETY (all reads): the caller's contract.
        let params = unsafe { params_ref(params) }?;
        let a = unsafe { read_body(a, "a", true) }?;
        let wall = unsafe { read_wall(wall) }?;
        let mut h = sphere_history(&unsafe { read(history.cast_const(), "history") }?)?;
        let advance = flag(advance, "advance")?;
        check_ptr(out, "out")?;
        let f = pair::sphere_wall(params, &a, &wall, &mut h, advance);
        // SAFETY: both checked.
        unsafe {
            write(history, sphere_history_out(&h));
            write(out, force_out(f, h != SphereHistory::default()));
        }
        Ok(())
    })
}

/// Contact of A and B of which at least one is a polyhedron (`shape_a`/`shape_b`; NULL: a sphere).
///
/// The manifold of the cell's geometry, then the law at each point with its own history
/// (see `shearcell_pair_sphere_sphere` for `advance` and the failures). Both NULL: no
/// force (two spheres are `shearcell_pair_sphere_sphere`'s).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_pair_shape_pair(
    params: *const ShearcellPairParams,
    a: *const ShearcellPairBody,
    shape_a: *const ShearcellPairShape,
    b: *const ShearcellPairBody,
    shape_b: *const ShearcellPairShape,
    history: *mut ShearcellShapeHistory,
    advance: u32,
    out: *mut ShearcellPairForce,
) -> ShearcellStatus {
    evaluate(|| {
        // SAFETY (all reads): the caller's contract.
        let params = unsafe { params_ref(params) }?;
        let (sa, sb) = unsafe {
            (
                shape_ref(shape_a, "shape_a")?,
                shape_ref(shape_b, "shape_b")?,
            )
        };
        let a = unsafe { read_body(a, "a", sa.is_none()) }?;
        let b = unsafe { read_body(b, "b", sb.is_none()) }?;
        let mut h = shape_history(&unsafe { read(history.cast_const(), "history") }?);
        let advance = flag(advance, "advance")?;
        check_ptr(out, "out")?;
        let f = pair::shape_pair(params, &a, sa, &b, sb, &mut h, advance);
        let stored = shape_history_out(&h);
        let touching = stored.words.iter().any(|w| w.to_bits() != 0);
        // SAFETY: both checked.
        unsafe {
            write(history, stored);
            write(out, force_out(f, touching));
        }
        Ok(())
    })
}

/// Contact of polyhedron A (`shape`, not NULL) with a wall (see `shearcell_pair_sphere_sphere`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_pair_shape_wall(
    params: *const ShearcellPairParams,
    a: *const ShearcellPairBody,
    shape: *const ShearcellPairShape,
    wall: *const ShearcellPairWall,
    history: *mut ShearcellShapeHistory,
    advance: u32,
    out: *mut ShearcellPairForce,
) -> ShearcellStatus {
    evaluate(|| {
        // SAFETY (all reads): the caller's contract.
        let params = unsafe { params_ref(params) }?;
        check_ptr(shape, "shape")?;
        let shape = unsafe { shape_ref(shape, "shape") }?.expect("checked non-NULL");
        let a = unsafe { read_body(a, "a", false) }?;
        let wall = unsafe { read_wall(wall) }?;
        let mut h = shape_history(&unsafe { read(history.cast_const(), "history") }?);
        let advance = flag(advance, "advance")?;
        check_ptr(out, "out")?;
        let f = pair::shape_wall(params, &a, shape, &wall, &mut h, advance);
        let stored = shape_history_out(&h);
        let touching = stored.words.iter().any(|w| w.to_bits() != 0);
        // SAFETY: both checked.
        unsafe {
            write(history, stored);
            write(out, force_out(f, touching));
        }
        Ok(())
    })
}

// ----- batches -----------------------------------------------------------------------------

/// Where a batch failed: `SIZE_MAX` for a failure that is no single pair's.
const NO_PAIR: usize = usize::MAX;

/// A batch failure: the status and the first bad pair (or `NO_PAIR`).
type BatchResult<T = ()> = Result<T, (ShearcellStatus, usize)>;

/// A caller array of `len` elements; `len == 0` accepts NULL.
///
/// # Safety
/// `p` is NULL or points to `len` readable `T`.
unsafe fn batch_slice<'a, T>(p: *const T, len: usize, what: &str) -> BatchResult<&'a [T]> {
    if len == 0 {
        return Ok(&[]);
    }
    // SAFETY: the caller's contract.
    unsafe { slice(p, len, what) }.map_err(|f| (f.status, NO_PAIR))
}

/// A writable caller array of `len` elements; `len == 0` accepts NULL.
///
/// # Safety
/// `p` is NULL or points to `len` writable `T`, not aliased during the call.
unsafe fn batch_slice_mut<'a, T>(p: *mut T, len: usize, what: &str) -> BatchResult<&'a mut [T]> {
    if len == 0 {
        return Ok(&mut []);
    }
    // SAFETY: the caller's contract.
    unsafe { slice_mut(p, len, what) }.map_err(|f| (f.status, NO_PAIR))
}

/// The inputs both batch calls share, checked: the parameters, the `advance` flag, the
/// `body_count` bodies and the `2 count` pair indices.
///
/// # Safety
/// As the batch calls' contracts for these arguments.
unsafe fn batch_inputs<'a>(
    params: *const ShearcellPairParams,
    advance: u32,
    bodies: *const ShearcellPairBody,
    body_count: usize,
    pairs: *const u32,
    count: usize,
) -> BatchResult<(&'a PairParams, bool, &'a [ShearcellPairBody], &'a [u32])> {
    // SAFETY: the caller's contract.
    unsafe {
        let params = params_ref(params).map_err(|f| (f.status, NO_PAIR))?;
        let advance = flag(advance, "advance").map_err(|f| (f.status, NO_PAIR))?;
        let bodies = batch_slice(bodies, body_count, "bodies")?;
        let indices = count
            .checked_mul(2)
            .ok_or((ShearcellStatus::OutOfRange, NO_PAIR))?;
        let pairs = batch_slice(pairs, indices, "pairs")?;
        Ok((params, advance, bodies, pairs))
    }
}

/// Bodies `a` and `b` of pair `k` (`pairs[2k]`, `pairs[2k + 1]`), each checked once per batch
/// (`checked[i]`; `sphere(i)`: body `i` must be a sphere). Only the pairs' bodies are checked:
/// a stale body no pair uses is no error.
fn batch_pair(
    bodies: &[ShearcellPairBody],
    checked: &mut [bool],
    pairs: &[u32],
    k: usize,
    sphere: impl Fn(usize) -> bool,
) -> BatchResult<(usize, usize)> {
    let (ia, ib) = (pairs[2 * k] as usize, pairs[2 * k + 1] as usize);
    for i in [ia, ib] {
        let b = bodies.get(i).ok_or((ShearcellStatus::OutOfRange, k))?;
        if !checked[i] {
            kernel_body(b)
                .validate(sphere(i))
                .map_err(|e| (status_of(&e), k))?;
            checked[i] = true;
        }
    }
    Ok((ia, ib))
}

/// Run a batch: the status alone, `*bad_index` (optional) gets the first bad pair.
///
/// # Safety
/// `bad_index` is NULL or points to a writable `size_t`.
unsafe fn evaluate_batch(
    count: usize,
    bad_index: *mut usize,
    f: impl FnOnce() -> BatchResult,
) -> ShearcellStatus {
    let (status, index) = match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => (ShearcellStatus::Ok, count),
        Ok(Err(failure)) => failure,
        Err(_) => (ShearcellStatus::Panic, NO_PAIR),
    };
    if !bad_index.is_null() && bad_index.is_aligned() {
        // SAFETY: the caller's contract; checked non-NULL and aligned.
        unsafe { bad_index.write(index) };
    }
    status
}

/// `count` sphere contacts in one call, each as `shearcell_pair_sphere_sphere`.
///
/// Pair `k` is bodies `pairs[2k]` (A) and `pairs[2k + 1]` (B) of `bodies`, with history
/// `histories[k]` and result `out[k]`. Each pair gets exactly the bits of `shearcell_pair_sphere_sphere(params,
/// &bodies[pairs[2k]], &bodies[pairs[2k + 1]], &histories[k], advance, &out[k])`, in order
/// (a pair of a body with itself included; the batch is for distinct pairs).
///
/// All or nothing: the whole batch is checked before any force is computed or anything
/// written, so on any failure of the input `histories` and `out` are untouched. (A `PANIC`
/// status, a bug of shearcell's and never the input's, may leave them partly written.) `*bad_index` (optional) receives `count` on success, else the index of the
/// first bad pair (an index outside `bodies`, a bad body that the pair uses, a non-finite
/// history), or `SIZE_MAX` for a failure of the whole call (NULL or misaligned arrays, a
/// flag other than 0/1, a panic). A bad body that no pair uses is not an error, so `bodies`
/// may be a host's whole atom array with stale entries. With `count == 0` the arrays may be
/// NULL. `histories` and `out` must not overlap each other or the inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_pair_sphere_sphere_batch(
    params: *const ShearcellPairParams,
    bodies: *const ShearcellPairBody,
    body_count: usize,
    pairs: *const u32,
    count: usize,
    histories: *mut ShearcellSphereHistory,
    advance: u32,
    out: *mut ShearcellPairForce,
    bad_index: *mut usize,
) -> ShearcellStatus {
    // SAFETY: the caller's contract.
    unsafe {
        evaluate_batch(count, bad_index, || {
            let (params, advance, bodies, pairs) =
                batch_inputs(params, advance, bodies, body_count, pairs, count)?;
            let histories = batch_slice_mut(histories, count, "histories")?;
            let out = batch_slice_mut(out, count, "out")?;
            // Pass 1: every pair checked, nothing written.
            let mut checked = vec![false; bodies.len()];
            for (k, h) in histories.iter().enumerate() {
                batch_pair(bodies, &mut checked, pairs, k, |_| true)?;
                sphere_history(h).map_err(|f| (f.status, k))?;
            }
            // Pass 2: cannot fail (but for a panic, a bug of shearcell's).
            for (k, (h, o)) in histories.iter_mut().zip(out.iter_mut()).enumerate() {
                let (ia, ib) = (pairs[2 * k] as usize, pairs[2 * k + 1] as usize);
                let (a, b) = (kernel_body(&bodies[ia]), kernel_body(&bodies[ib]));
                let mut kh = sphere_history(h).map_err(|f| (f.status, k))?;
                let f = pair::sphere_sphere(params, &a, &b, &mut kh, advance);
                *h = sphere_history_out(&kh);
                *o = force_out(f, kh != SphereHistory::default());
            }
            Ok(())
        })
    }
}

/// `count` contacts that may involve polyhedra in one call, as `shearcell_pair_shape_pair`.
///
/// Body `i` of `bodies` is the polyhedron `shapes[i]` (NULL: a sphere); otherwise as
/// `shearcell_pair_sphere_sphere_batch`.
/// Pair `k` gets the bits of `shearcell_pair_shape_pair(params, &bodies[a], shapes[a],
/// &bodies[b], shapes[b], &histories[k], advance, &out[k])` with `a = pairs[2k]`,
/// `b = pairs[2k + 1]`, except that a pair of two spheres (both shapes NULL) gets those of
/// `shearcell_pair_sphere_sphere` on the first `SHEARCELL_SPHERE_HISTORY_DOUBLES` doubles
/// of its history (the others are left as they are), so that a host of mixed bodies needs
/// one history size. Failures as `shearcell_pair_sphere_sphere_batch` (all or nothing, the
/// first bad pair in `*bad_index`); `shapes` must be a readable array of `body_count`
/// pointers, each NULL or a live shape.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_pair_shape_pair_batch(
    params: *const ShearcellPairParams,
    bodies: *const ShearcellPairBody,
    shapes: *const *const ShearcellPairShape,
    body_count: usize,
    pairs: *const u32,
    count: usize,
    histories: *mut ShearcellShapeHistory,
    advance: u32,
    out: *mut ShearcellPairForce,
    bad_index: *mut usize,
) -> ShearcellStatus {
    // SAFETY: the caller's contract.
    unsafe {
        evaluate_batch(count, bad_index, || {
            let (params, advance, bodies, pairs) =
                batch_inputs(params, advance, bodies, body_count, pairs, count)?;
            let shapes = batch_slice(shapes, body_count, "shapes")?;
            let shapes = shapes
                .iter()
                .map(|&s| shape_ref(s, "shapes[i]"))
                .collect::<FfiResult<Vec<_>>>()
                .map_err(|f| (f.status, NO_PAIR))?;
            let histories = batch_slice_mut(histories, count, "histories")?;
            let out = batch_slice_mut(out, count, "out")?;
            let sphere = |i: usize| shapes[i].is_none();
            // The first SHEARCELL_SPHERE_HISTORY_DOUBLES words as a sphere history.
            let as_sphere = |h: &ShearcellShapeHistory| ShearcellSphereHistory {
                tangential: [h.words[0], h.words[1], h.words[2]],
                rolling_torque: [h.words[3], h.words[4], h.words[5]],
                touching: h.words[6],
            };
            // Pass 1: every pair checked, nothing written.
            let mut checked = vec![false; bodies.len()];
            for (k, h) in histories.iter().enumerate() {
                let (ia, ib) = batch_pair(bodies, &mut checked, pairs, k, sphere)?;
                if sphere(ia) && sphere(ib) {
                    sphere_history(&as_sphere(h)).map_err(|f| (f.status, k))?;
                }
            }
            // Pass 2: cannot fail (but for a panic, a bug of shearcell's).
            for (k, (h, o)) in histories.iter_mut().zip(out.iter_mut()).enumerate() {
                let (ia, ib) = (pairs[2 * k] as usize, pairs[2 * k + 1] as usize);
                let (a, b) = (kernel_body(&bodies[ia]), kernel_body(&bodies[ib]));
                let (sa, sb) = (shapes[ia], shapes[ib]);
                if sa.is_none() && sb.is_none() {
                    let mut kh = sphere_history(&as_sphere(h)).map_err(|f| (f.status, k))?;
                    let f = pair::sphere_sphere(params, &a, &b, &mut kh, advance);
                    let s = sphere_history_out(&kh);
                    h.words[..3].copy_from_slice(&s.tangential);
                    h.words[3..6].copy_from_slice(&s.rolling_torque);
                    h.words[6] = s.touching;
                    *o = force_out(f, kh != SphereHistory::default());
                } else {
                    let mut kh = shape_history(h);
                    let f = pair::shape_pair(params, &a, sa, &b, sb, &mut kh, advance);
                    *h = shape_history_out(&kh);
                    let touching = h.words.iter().any(|w| w.to_bits() != 0);
                    *o = force_out(f, touching);
                }
            }
            Ok(())
        })
    }
}
