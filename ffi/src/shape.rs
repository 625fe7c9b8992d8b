//! Rounded polyhedra through the C ABI: registering shapes in a cell's shape table (the
//! built-in regular ones or a caller's convex core), adding polyhedral particles, and reading
//! shapes back. Every geometric computation is the kernel's
//! (`shearcell_kernel::shape::polyhedron::ConvexPolyhedron`); this file checks and forwards.

use crate::cell::{ShearcellCell, with_cell};
use crate::defs::{ShearcellBodyFrame, ShearcellPolyhedronDef};
use crate::guard::{
    check_optional, check_ptr, finite, finite_all, put, read, room_for, size_query, slice,
    slice_mut, write,
};
use crate::results::ShearcellShapeInfo;
use crate::status::{Failure, FfiResult, ShearcellStatus};
use crate::types::{SHEARCELL_MAX_SHAPE_POINTS, ShearcellShapeKind};
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
use shearcell_kernel::{DQuat, DVec3, Error, Heap, ShearCell};

fn shape_kind(value: u32) -> FfiResult<ShearcellShapeKind> {
    Ok(match value {
        0 => ShearcellShapeKind::Tetrahedron,
        1 => ShearcellShapeKind::Octahedron,
        2 => ShearcellShapeKind::Cube,
        _ => {
            return Err(Failure::new(
                ShearcellStatus::OutOfRange,
                format!(
                    "kind {value} is not a ShearcellShapeKind (0 = tetrahedron, 1 = octahedron, \
                     2 = cube)"
                ),
            ));
        }
    })
}

/// The shape of id `id`, or `NO_SUCH_OBJECT`.
fn registered(cell: &ShearCell<Heap>, id: u32) -> FfiResult<&ConvexPolyhedron> {
    cell.shape(id).ok_or_else(|| {
        Failure::new(
            ShearcellStatus::NoSuchObject,
            format!(
                "shape_id {id} is not a registered polyhedron (0 is the sphere; ids start at 1)"
            ),
        )
    })
}

/// Register a built-in rounded shape (`kind`; core size and rounding, m); `*shape_id` gets its id.
///
/// The id is >= 1 (`SHEARCELL_SHAPE_SPHERE` = 0 is the sphere). `kind` is a
/// `ShearcellShapeKind`; `core_size` (m, > 0) is the core circumradius of a tetrahedron or
/// octahedron and the core half edge of a cube; `rounding` (m, >= 0) is the radius of the
/// sphere swept over the core. The body frame is the kernel's: centroid at the
/// origin, axes as documented for `ShearcellShapeKind`.
///
/// Fails, with the cell unchanged, on a NaN/Inf size or rounding (`NOT_FINITE`), an unknown
/// kind or a non-positive size or negative rounding (`OUT_OF_RANGE`), or a full shape table
/// (`CAPACITY_EXCEEDED`: see `ShearcellCapacity.shapes`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_add_regular_shape(
    cell: *mut ShearcellCell,
    kind: u32,
    core_size: f64,
    rounding: f64,
    shape_id: *mut u32,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_add_regular_shape", |c| {
        let kind = shape_kind(kind)?;
        finite(core_size, "core_size")?;
        finite(rounding, "rounding")?;
        check_ptr(shape_id, "shape_id")?;
        let shape = match kind {
            ShearcellShapeKind::Tetrahedron => ConvexPolyhedron::tetrahedron(core_size, rounding),
            ShearcellShapeKind::Octahedron => ConvexPolyhedron::octahedron(core_size, rounding),
            ShearcellShapeKind::Cube => ConvexPolyhedron::cube(core_size, rounding),
        }?;
        let id = c.cell.add_shape(shape)?;
        // SAFETY: checked.
        unsafe { write(shape_id, id) };
        Ok(())
    })
}

/// Register the hull of `count` points (m) rounded by `rounding` (m); `*shape_id` gets its id.
///
/// `vertices` holds `3 * count` doubles, `{x, y, z}` per point (interior, duplicate and
/// coplanar points are allowed and dropped); `rounding` >= 0. The shape is stored in its
/// body frame (origin at the centroid of the rounded body, axes along its principal axes of
/// inertia); `*frame` (optional) receives how the caller's coordinates map to it.
///
/// `count` must be in 1 ..= SHEARCELL_MAX_SHAPE_POINTS (`OUT_OF_RANGE`). Fewer than 4
/// distinct points, collinear or coplanar points, or an ill-conditioned hull are
/// `SHEARCELL_STATUS_DEGENERATE_SHAPE` with the kernel's reason in the message; a hull with
/// more than SHEARCELL_MAX_SHAPE_VERTICES vertices or a full shape table is
/// `CAPACITY_EXCEEDED`. The cell is unchanged on failure.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_add_convex_shape(
    cell: *mut ShearcellCell,
    vertices: *const f64,
    count: usize,
    rounding: f64,
    shape_id: *mut u32,
    frame: *mut ShearcellBodyFrame,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_add_convex_shape", |c| {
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
        check_ptr(shape_id, "shape_id")?;
        check_optional(frame, "frame")?;
        let mut points = [DVec3::ZERO; SHEARCELL_MAX_SHAPE_POINTS];
        for (p, x) in points.iter_mut().zip(xs.chunks_exact(3)) {
            *p = DVec3::new(x[0], x[1], x[2]);
        }
        let (shape, body) = ConvexPolyhedron::from_vertices(&points[..count], rounding)?;
        let id = c.cell.add_shape(shape)?;
        // SAFETY: checked.
        unsafe { write(shape_id, id) };
        if !frame.is_null() {
            let f = ShearcellBodyFrame {
                translation: body.translation.to_array(),
                rotation: body.rotation.to_array(),
            };
            // SAFETY: checked.
            unsafe { write(frame, f) };
        }
        Ok(())
    })
}

/// Add a rounded polyhedron of a registered shape; `*index` receives its particle index.
///
/// Fails, with the cell unchanged: NaN/Inf in any field (`NOT_FINITE`), a zero
/// orientation quaternion, non-positive density or a centre outside the walls
/// (`OUT_OF_RANGE`), a shape id that is not registered (`NO_SUCH_OBJECT`), a full cell or a
/// cell created without polyhedron pairs (`CAPACITY_EXCEEDED`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_add_polyhedron(
    cell: *mut ShearcellCell,
    def: *const ShearcellPolyhedronDef,
    index: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_add_polyhedron", |c| {
        // SAFETY: the caller's contract.
        let def = unsafe { read(def, "def") }?;
        check_ptr(index, "index")?;
        finite_all(&def.position, "def.position")?;
        finite_all(&def.orientation, "def.orientation")?;
        finite(def.density, "def.density")?;
        finite_all(&def.velocity, "def.velocity")?;
        finite_all(&def.angular_velocity, "def.angular_velocity")?;
        let q: DQuat = crate::types::quat(def.orientation);
        if q.length_squared() == 0.0 {
            return Err(Failure::new(
                ShearcellStatus::OutOfRange,
                "def.orientation is zero (or too small to normalise)",
            ));
        }
        registered(&c.cell, def.shape)?;
        let i = c
            .cell
            .add_polyhedron(&def.to_kernel())
            .map_err(|e| match e {
                Error::NoSuchObject(_) => Failure::new(
                    ShearcellStatus::NoSuchObject,
                    format!("def.shape {} is not a registered polyhedron", def.shape),
                ),
                e => Failure::from(e),
            })?;
        // SAFETY: checked.
        unsafe { write(index, i) };
        Ok(())
    })
}

/// Volumes (m^3), area (m^2), radii (m), unit inertia (m^5) and counts of shape `shape_id`.
///
/// `NO_SUCH_OBJECT` for an id that is not a registered polyhedron (0, the sphere, included).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_shape_info(
    cell: *const ShearcellCell,
    shape_id: u32,
    out: *mut ShearcellShapeInfo,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_shape_info", |c| {
        check_ptr(out, "out")?;
        let info = ShearcellShapeInfo::from_kernel(registered(&c.cell, shape_id)?);
        // SAFETY: the caller's contract.
        unsafe { put(out, info) }
    })
}

/// The core vertices of shape `shape_id` in its body frame, m: 3 doubles each (`*count` in/out).
///
/// `*count` as for the particle buffers, in vertices. A particle of this shape at position
/// `p` with orientation `q` has its vertices at `p + rotate(q, v)`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shearcell_cell_shape_vertices(
    cell: *const ShearcellCell,
    shape_id: u32,
    out: *mut f64,
    count: *mut usize,
) -> ShearcellStatus {
    with_cell(cell, "shearcell_cell_shape_vertices", |c| {
        // SAFETY: the caller's contract.
        let query = unsafe {
            size_query(
                out,
                count,
                || Ok(registered(&c.cell, shape_id)?.vertices().len()),
                "out",
            )
        }?;
        if query {
            return Ok(());
        }
        let shape = registered(&c.cell, shape_id)?;
        let v = shape.vertices();
        // SAFETY: the caller's contract.
        unsafe { room_for(count, v.len(), "the buffer holds", "vertices", "the shape") }?;
        // SAFETY: the caller's contract: room for at least `v.len()` vertices.
        let buf = unsafe { slice_mut(out, 3 * v.len(), "out") }?;
        for (chunk, p) in buf.chunks_exact_mut(3).zip(v) {
            chunk.copy_from_slice(&p.to_array());
        }
        // SAFETY: checked.
        unsafe { write(count, v.len()) };
        Ok(())
    })
}
