//! The boundary discipline of the polyhedra calls: shapes (bad kinds, sizes, points, a full
//! table), polyhedral particles, and reading shapes back.

// Tables of (field name, accessor) pairs read best with their types spelled out.
#![allow(clippy::type_complexity)]

mod common;

use common::boundary::*;
use shearcell::*;
use std::ptr::{null, null_mut};

// ----- polyhedra ---------------------------------------------------------------------------

#[test]
fn shapes_refuse_bad_kinds_sizes_points_and_a_full_table() {
    let (h, _) = polyhedron_scene();
    let f = "shearcell_cell_add_regular_shape";
    let mut id = 77u32;
    refused(&h, S::NullPointer, f, "shape_id is NULL", || unsafe {
        shearcell_cell_add_regular_shape(h.ptr(), 0, TETRA_CORE, ROUNDING, null_mut())
    });
    refused(&h, S::Misaligned, f, "shape_id", || unsafe {
        shearcell_cell_add_regular_shape(
            h.ptr(),
            0,
            TETRA_CORE,
            ROUNDING,
            std::ptr::without_provenance_mut::<u32>(2),
        )
    });
    for kind in [3, 99, u32::MAX] {
        refused(&h, S::OutOfRange, f, "kind", || unsafe {
            shearcell_cell_add_regular_shape(h.ptr(), kind, TETRA_CORE, ROUNDING, &mut id)
        });
    }
    for kind in 0..3 {
        for (x, want) in BAD_FLOATS {
            refused(&h, want, f, "core_size", || unsafe {
                shearcell_cell_add_regular_shape(h.ptr(), kind, x, ROUNDING, &mut id)
            });
            refused(&h, want, f, "rounding", || unsafe {
                shearcell_cell_add_regular_shape(h.ptr(), kind, TETRA_CORE, x, &mut id)
            });
        }
        let needle = ["tetrahedron core", "octahedron core", "cube core half edge"][kind as usize];
        for size in [0.0, -1e-3] {
            refused(&h, S::OutOfRange, f, needle, || unsafe {
                shearcell_cell_add_regular_shape(h.ptr(), kind, size, ROUNDING, &mut id)
            });
        }
        refused(&h, S::OutOfRange, f, "rounding", || unsafe {
            shearcell_cell_add_regular_shape(h.ptr(), kind, TETRA_CORE, -1e-4, &mut id)
        });
    }
    assert_eq!(id, 77, "shape_id untouched on failure");
    // A cell created for spheres has no shape table.
    let spheres = lattice(DIMS, None);
    refused(&spheres, S::CapacityExceeded, f, "shapes", || unsafe {
        shearcell_cell_add_regular_shape(spheres.ptr(), 2, 1e-3, 0.0, &mut id)
    });

    // User cores.
    let f = "shearcell_cell_add_convex_shape";
    let offset = [0.01, 0.02, 0.03];
    let mut cube = Vec::new();
    for i in 0..8 {
        for (a, o) in offset.iter().enumerate() {
            let sign = if i & (1 << a) == 0 { -1.0 } else { 1.0 };
            cube.push(o + sign * 1e-3);
        }
    }
    let mut frame = unsafe { std::mem::zeroed::<ShearcellBodyFrame>() };
    refused(&h, S::NullPointer, f, "vertices is NULL", || unsafe {
        shearcell_cell_add_convex_shape(h.ptr(), null(), 8, ROUNDING, &mut id, &mut frame)
    });
    refused(&h, S::NullPointer, f, "shape_id is NULL", || unsafe {
        shearcell_cell_add_convex_shape(h.ptr(), cube.as_ptr(), 8, ROUNDING, null_mut(), null_mut())
    });
    refused(&h, S::Misaligned, f, "frame", || unsafe {
        shearcell_cell_add_convex_shape(
            h.ptr(),
            cube.as_ptr(),
            8,
            ROUNDING,
            &mut id,
            std::ptr::without_provenance_mut::<ShearcellBodyFrame>(4),
        )
    });
    for n in [
        0,
        SHEARCELL_MAX_SHAPE_POINTS + 1,
        usize::MAX,
        -1isize as usize,
    ] {
        refused(&h, S::OutOfRange, f, "count", || unsafe {
            shearcell_cell_add_convex_shape(
                h.ptr(),
                cube.as_ptr(),
                n,
                ROUNDING,
                &mut id,
                null_mut(),
            )
        });
    }
    for k in 0..cube.len() {
        for (x, want) in BAD_FLOATS {
            let mut bad = cube.clone();
            bad[k] = x;
            refused(&h, want, f, &format!("vertices[{k}]"), || unsafe {
                shearcell_cell_add_convex_shape(
                    h.ptr(),
                    bad.as_ptr(),
                    8,
                    ROUNDING,
                    &mut id,
                    null_mut(),
                )
            });
        }
    }
    for (x, want) in BAD_FLOATS {
        refused(&h, want, f, "rounding", || unsafe {
            shearcell_cell_add_convex_shape(h.ptr(), cube.as_ptr(), 8, x, &mut id, null_mut())
        });
    }
    refused(&h, S::OutOfRange, f, "rounding", || unsafe {
        shearcell_cell_add_convex_shape(h.ptr(), cube.as_ptr(), 8, -1e-4, &mut id, null_mut())
    });
    // Degenerate cores: the kernel's reason comes through.
    let square = [
        0.0, 0.0, 0.0, 1e-3, 0.0, 0.0, 1e-3, 1e-3, 0.0, 0.0, 1e-3, 0.0,
    ];
    let line = [
        0.0, 0.0, 0.0, 1e-3, 0.0, 0.0, 2e-3, 0.0, 0.0, 3e-3, 0.0, 0.0,
    ];
    let point = [1e-3; 12];
    let degenerate: [(&[f64], usize, &str); 4] = [
        (&cube, 3, "at least 4 points"),
        (&square, 4, "degenerate shape"),
        (&line, 4, "degenerate shape"),
        (&point, 4, "coincide"),
    ];
    for (points, n, needle) in degenerate {
        refused(&h, S::DegenerateShape, f, needle, || unsafe {
            shearcell_cell_add_convex_shape(
                h.ptr(),
                points.as_ptr(),
                n,
                ROUNDING,
                &mut id,
                null_mut(),
            )
        });
    }
    assert_eq!(id, 77, "shape_id untouched on failure");
    // The good cube goes in; its frame is centred on the offset.
    unsafe {
        assert_eq!(
            shearcell_cell_add_convex_shape(
                h.ptr(),
                cube.as_ptr(),
                8,
                ROUNDING,
                &mut id,
                &mut frame
            ),
            S::Ok
        );
    }
    assert_eq!(id, 2);
    for (t, o) in frame.translation.iter().zip(offset) {
        assert!((t - o).abs() < 1e-12, "{frame:?}");
    }
    let norm: f64 = frame.rotation.iter().map(|q| q * q).sum();
    assert!((norm - 1.0).abs() < 1e-12, "{frame:?}");
    // Without a frame, and until the table is full (16 shapes in a mixed capacity).
    let mut ids = vec![id];
    loop {
        let st = unsafe {
            shearcell_cell_add_convex_shape(
                h.ptr(),
                cube.as_ptr(),
                8,
                ROUNDING,
                &mut id,
                null_mut(),
            )
        };
        if st != S::Ok {
            assert_eq!(st, S::CapacityExceeded);
            assert!(last_error(&h).contains("shapes"), "{}", last_error(&h));
            break;
        }
        ids.push(id);
    }
    assert_eq!(ids.len() + 1, capacity_mixed(4).shapes, "{ids:?}");
    refused(&h, S::CapacityExceeded, f, "shapes", || unsafe {
        shearcell_cell_add_convex_shape(h.ptr(), cube.as_ptr(), 8, ROUNDING, &mut id, null_mut())
    });
}

#[test]
fn polyhedra_refuse_bad_definitions_unknown_shapes_and_a_full_cell() {
    let (h, id) = polyhedron_scene();
    let f = "shearcell_cell_add_polyhedron";
    let mut good = polyhedron_def();
    good.shape = id;
    good.position = [0.5 * SPACING, 1.5 * SPACING, 1.5 * SPACING];
    let mut index = 99;
    refused(&h, S::NullPointer, f, "def is NULL", || unsafe {
        shearcell_cell_add_polyhedron(h.ptr(), null(), &mut index)
    });
    refused(&h, S::NullPointer, f, "index is NULL", || unsafe {
        shearcell_cell_add_polyhedron(h.ptr(), &good, null_mut())
    });
    type Field = (&'static str, fn(&mut ShearcellPolyhedronDef) -> &mut f64);
    let fields: Vec<Field> = vec![
        ("def.position", |d| &mut d.position[0]),
        ("def.position", |d| &mut d.position[2]),
        ("def.orientation", |d| &mut d.orientation[0]),
        ("def.orientation", |d| &mut d.orientation[3]),
        ("def.density", |d| &mut d.density),
        ("def.velocity", |d| &mut d.velocity[1]),
        ("def.angular_velocity", |d| &mut d.angular_velocity[2]),
    ];
    for (name, field) in &fields {
        for (x, want) in BAD_FLOATS {
            let mut d = good;
            *field(&mut d) = x;
            refused(&h, want, f, name, || unsafe {
                shearcell_cell_add_polyhedron(h.ptr(), &d, &mut index)
            });
        }
    }
    let ranges: Vec<(&str, fn(&mut ShearcellPolyhedronDef))> = vec![
        ("orientation is zero", |d| d.orientation = [0.0; 4]),
        ("orientation is zero", |d| {
            d.orientation = [1e-200, 0.0, 0.0, 0.0]
        }),
        ("density", |d| d.density = 0.0),
        ("density", |d| d.density = -2600.0),
        ("outside the walls", |d| d.position[2] = -1.0),
    ];
    for (name, change) in ranges {
        let mut d = good;
        change(&mut d);
        refused(&h, S::OutOfRange, f, name, || unsafe {
            shearcell_cell_add_polyhedron(h.ptr(), &d, &mut index)
        });
    }
    for shape in [SHEARCELL_SHAPE_SPHERE, 2, 17, u32::MAX] {
        let d = ShearcellPolyhedronDef { shape, ..good };
        refused(&h, S::NoSuchObject, f, "shape", || unsafe {
            shearcell_cell_add_polyhedron(h.ptr(), &d, &mut index)
        });
    }
    assert_eq!(index, 99, "index untouched on failure");
    assert_eq!(
        unsafe { shearcell_cell_add_polyhedron(h.ptr(), &good, &mut index) },
        S::Ok
    );
    assert_eq!(index, 3);
    refused(&h, S::CapacityExceeded, f, "particles", || unsafe {
        shearcell_cell_add_polyhedron(h.ptr(), &good, &mut index)
    });
    // A cell with a shape table but no polyhedron pairs.
    let cap = ShearcellCapacity {
        shapes: 2,
        shape_pairs: 0,
        ..capacity(4)
    };
    let def = cell_def(DIMS);
    let mut raw = null_mut();
    assert_eq!(
        unsafe { shearcell_cell_create(&def, &cap, &mut raw, null_mut()) },
        S::Ok
    );
    let no_pairs = Handle(raw);
    let mut sid = 0;
    assert_eq!(
        unsafe {
            shearcell_cell_add_regular_shape(no_pairs.ptr(), 1, TETRA_CORE, ROUNDING, &mut sid)
        },
        S::Ok
    );
    let d = ShearcellPolyhedronDef { shape: sid, ..good };
    refused(
        &no_pairs,
        S::CapacityExceeded,
        f,
        "polyhedron pairs",
        || unsafe { shearcell_cell_add_polyhedron(no_pairs.ptr(), &d, &mut index) },
    );
}

#[test]
fn shape_info_and_vertices_report_the_kernel_shape_and_refuse_bad_ids_and_buffers() {
    let (h, id) = polyhedron_scene();
    let f = "shearcell_cell_shape_info";
    let mut info = unsafe { std::mem::zeroed::<ShearcellShapeInfo>() };
    refused(&h, S::NullPointer, f, "out is NULL", || unsafe {
        shearcell_cell_shape_info(h.ptr(), id, null_mut())
    });
    for bad in [SHEARCELL_SHAPE_SPHERE, id + 1, u32::MAX] {
        refused(&h, S::NoSuchObject, f, "shape_id", || unsafe {
            shearcell_cell_shape_info(h.ptr(), bad, &mut info)
        });
    }
    assert_eq!(
        unsafe { shearcell_cell_shape_info(h.ptr(), id, &mut info) },
        S::Ok
    );
    assert_eq!(
        (info.vertex_count, info.face_count, info.edge_count),
        (4, 4, 6)
    );
    assert_eq!(info.rounding, ROUNDING);
    assert_eq!(info.bounding_radius, info.core_radius + info.rounding);
    assert!((info.core_radius - TETRA_CORE).abs() < 1e-15, "{info:?}");
    assert!(info.volume > info.core_volume && info.core_volume > 0.0);
    // Particle data agree with the shape: radius, mass = density * volume, inertia.
    let mut radii = [0.0; 3];
    let mut masses = [0.0; 3];
    let mut inertia = [0.0; 9];
    let mut ids = [0u32; 3];
    let mut count = 3;
    unsafe {
        assert_eq!(
            shearcell_cell_radii(h.ptr(), radii.as_mut_ptr(), &mut count),
            S::Ok
        );
        assert_eq!(
            shearcell_cell_masses(h.ptr(), masses.as_mut_ptr(), &mut count),
            S::Ok
        );
        assert_eq!(
            shearcell_cell_shape_ids(h.ptr(), ids.as_mut_ptr(), &mut count),
            S::Ok
        );
        assert_eq!(
            shearcell_cell_principal_inertias(h.ptr(), inertia.as_mut_ptr(), &mut count),
            S::Ok
        );
    }
    assert_eq!(ids, [id, id, SHEARCELL_SHAPE_SPHERE]);
    assert_eq!(radii[0], info.bounding_radius);
    assert_eq!(masses[0], info.volume * 2600.0);
    for a in 0..3 {
        let want = info.unit_principal_inertia[a] * 2600.0;
        assert!(
            (inertia[a] - want).abs() <= 1e-9 * want,
            "{inertia:?} {info:?}"
        );
    }
    let f = "shearcell_cell_principal_inertias";
    let mut two = 2;
    refused(&h, S::BufferTooSmall, f, "holds 2 particles", || unsafe {
        shearcell_cell_principal_inertias(h.ptr(), inertia.as_mut_ptr(), &mut two)
    });
    assert_eq!(two, 3, "the needed count");
    refused(&h, S::NullPointer, f, "count is NULL", || unsafe {
        shearcell_cell_principal_inertias(h.ptr(), inertia.as_mut_ptr(), null_mut())
    });

    let f = "shearcell_cell_shape_vertices";
    let mut v = [7.0; 12];
    let mut n = 3;
    refused(&h, S::NullPointer, f, "count is NULL", || unsafe {
        shearcell_cell_shape_vertices(h.ptr(), id, v.as_mut_ptr(), null_mut())
    });
    // The size query.
    let mut asked = 0;
    assert_eq!(
        unsafe { shearcell_cell_shape_vertices(h.ptr(), id, null_mut(), &mut asked) },
        S::Ok
    );
    assert!(asked >= 4, "{asked}");
    refused(&h, S::NoSuchObject, f, "shape_id", || unsafe {
        shearcell_cell_shape_vertices(h.ptr(), 0, null_mut(), &mut asked)
    });
    refused(&h, S::NoSuchObject, f, "shape_id", || unsafe {
        shearcell_cell_shape_vertices(h.ptr(), 0, v.as_mut_ptr(), &mut n)
    });
    refused(&h, S::BufferTooSmall, f, "holds 3 vertices", || unsafe {
        shearcell_cell_shape_vertices(h.ptr(), id, v.as_mut_ptr(), &mut n)
    });
    assert_eq!(n, 4, "the needed count");
    assert_eq!(v, [7.0; 12], "buffer untouched when too small");
    assert_eq!(
        unsafe { shearcell_cell_shape_vertices(h.ptr(), id, v.as_mut_ptr(), &mut n) },
        S::Ok
    );
    for p in v.chunks_exact(3) {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        assert!((r - TETRA_CORE).abs() < 1e-15, "{v:?}");
    }
}
