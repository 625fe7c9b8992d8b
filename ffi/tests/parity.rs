//! The C ABI against the kernel's Rust API, bit for bit: a small scene of rounded polyhedra
//! (built-in and user shapes) and spheres built and stepped both ways gives the same state
//! hash, positions and orientations, with either manifold mode.

use shearcell::*;
use shearcell_kernel::particle::PolyhedronDef;
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
use shearcell_kernel::{
    Buffers, Capacity, CellDef, DQuat, DVec3, Heap, ShearCell, SphereDef, contact::ManifoldMode,
};
use std::ptr::null_mut;

type S = ShearcellStatus;

const STEPS: usize = if cfg!(miri) { 2 } else { 1500 };
const SIDE: f64 = 0.024;
const ROUNDING: f64 = 0.3e-3;

/// A triangular prism, off-centre, as a user core.
fn prism() -> Vec<[f64; 3]> {
    let mut v = Vec::new();
    for z in [-1.5e-3, 1.5e-3] {
        for k in 0..3 {
            let a = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
            v.push([0.01 + 1.6e-3 * a.cos(), 0.02 + 1.6e-3 * a.sin(), 0.03 + z]);
        }
    }
    v
}

/// A particle of the scene: shape slot (0..4, or 4 for a sphere), position, velocity,
/// orientation.
type Particle = (usize, [f64; 3], [f64; 3], [f64; 4]);

fn particles() -> Vec<Particle> {
    let mut out = Vec::new();
    let spacing = 4.8e-3;
    let mut k = 0;
    for iz in 0..3 {
        for iy in 0..3 {
            for ix in 0..3 {
                let p = [
                    (ix as f64 + 0.5) * spacing + 0.5e-3 * iz as f64,
                    (iy as f64 + 0.5) * spacing,
                    (iz as f64 + 0.5) * spacing,
                ];
                let v = [
                    0.5 * ((k % 3) as f64 - 1.0),
                    0.3 * ((k % 5) as f64 - 2.0),
                    -0.4,
                ];
                let q = [0.1 * k as f64, 0.3, -0.2 * (k % 2) as f64, 1.0];
                out.push((k % 5, p, v, q));
                k += 1;
            }
        }
    }
    out
}

/// The scene through the Rust API, and the most particle-particle contacts seen in a step.
fn kernel_scene(manifold: ManifoldMode) -> (ShearCell<Heap>, usize) {
    let def = CellDef {
        length_x: SIDE,
        length_y: SIDE,
        bottom_z: 0.0,
        top_z: SIDE,
        manifold,
        ..CellDef::default()
    };
    let mut cell = ShearCell::new(&def, Buffers::allocate(&Capacity::mixed(32))).unwrap();
    let points: Vec<DVec3> = prism().iter().map(|p| DVec3::from_array(*p)).collect();
    let shapes = [
        ConvexPolyhedron::tetrahedron(2.0e-3, ROUNDING).unwrap(),
        ConvexPolyhedron::octahedron(1.8e-3, ROUNDING).unwrap(),
        ConvexPolyhedron::cube(1.2e-3, ROUNDING).unwrap(),
        ConvexPolyhedron::from_vertices(&points, ROUNDING)
            .unwrap()
            .0,
    ];
    let ids: Vec<u32> = shapes
        .into_iter()
        .map(|s| cell.add_shape(s).unwrap())
        .collect();
    for (slot, p, v, q) in particles() {
        if slot == 4 {
            cell.add_sphere(&SphereDef {
                position: DVec3::from_array(p),
                radius: 2.2e-3,
                velocity: DVec3::from_array(v),
                ..SphereDef::default()
            })
            .unwrap();
        } else {
            cell.add_polyhedron(&PolyhedronDef {
                shape: ids[slot],
                position: DVec3::from_array(p),
                orientation: DQuat::from_array(q),
                velocity: DVec3::from_array(v),
                ..PolyhedronDef::default()
            })
            .unwrap();
        }
    }
    let mut contacts = 0;
    for _ in 0..STEPS {
        cell.step().unwrap();
        contacts = contacts.max(cell.diagnostics().pair_contacts);
    }
    (cell, contacts)
}

struct Handle(*mut ShearcellCell);
impl Drop for Handle {
    fn drop(&mut self) {
        assert_eq!(unsafe { shearcell_cell_destroy(self.0) }, S::Ok);
    }
}

fn ffi_scene(manifold: ShearcellManifold) -> Handle {
    let mut def = unsafe { std::mem::zeroed::<ShearcellCellDef>() };
    let mut cap = unsafe { std::mem::zeroed::<ShearcellCapacity>() };
    let mut h = null_mut();
    unsafe {
        assert_eq!(shearcell_cell_def_default(&mut def), S::Ok);
        def.length_x = SIDE;
        def.length_y = SIDE;
        def.bottom_z = 0.0;
        def.top_z = SIDE;
        def.manifold = manifold as u32;
        assert_eq!(shearcell_capacity_mixed(32, &mut cap), S::Ok);
        assert_eq!(shearcell_cell_create(&def, &cap, &mut h, null_mut()), S::Ok);
    }
    let h = Handle(h);
    let mut ids = [0u32; 4];
    let flat: Vec<f64> = prism().concat();
    unsafe {
        let c = h.0;
        let kinds = [
            (ShearcellShapeKind::Tetrahedron, 2.0e-3),
            (ShearcellShapeKind::Octahedron, 1.8e-3),
            (ShearcellShapeKind::Cube, 1.2e-3),
        ];
        for (k, (kind, size)) in kinds.into_iter().enumerate() {
            assert_eq!(
                shearcell_cell_add_regular_shape(c, kind as u32, size, ROUNDING, &mut ids[k]),
                S::Ok
            );
        }
        assert_eq!(
            shearcell_cell_add_convex_shape(c, flat.as_ptr(), 6, ROUNDING, &mut ids[3], null_mut()),
            S::Ok
        );
        let mut sphere = std::mem::zeroed::<ShearcellSphereDef>();
        let mut poly = std::mem::zeroed::<ShearcellPolyhedronDef>();
        assert_eq!(shearcell_sphere_def_default(&mut sphere), S::Ok);
        assert_eq!(shearcell_polyhedron_def_default(&mut poly), S::Ok);
        let mut index = 0;
        for (slot, p, v, q) in particles() {
            if slot == 4 {
                sphere.position = p;
                sphere.radius = 2.2e-3;
                sphere.velocity = v;
                assert_eq!(shearcell_cell_add_sphere(c, &sphere, &mut index), S::Ok);
            } else {
                poly.shape = ids[slot];
                poly.position = p;
                poly.orientation = q;
                poly.velocity = v;
                assert_eq!(shearcell_cell_add_polyhedron(c, &poly, &mut index), S::Ok);
            }
        }
        let mut done = 0;
        assert_eq!(shearcell_cell_step(c, STEPS, &mut done), S::Ok);
        assert_eq!(done, STEPS);
    }
    h
}

fn ffi_doubles(
    h: &Handle,
    width: usize,
    f: unsafe extern "C" fn(*const ShearcellCell, *mut f64, *mut usize) -> ShearcellStatus,
) -> Vec<f64> {
    let mut count = 64;
    let mut out = vec![0.0; width * count];
    assert_eq!(unsafe { f(h.0, out.as_mut_ptr(), &mut count) }, S::Ok);
    out.truncate(width * count);
    out
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn a_polyhedron_scene_through_the_c_abi_matches_the_rust_api_bit_for_bit() {
    for (mode, ffi_mode) in [
        (ManifoldMode::MultiPoint, ShearcellManifold::MultiPoint),
        (ManifoldMode::SinglePoint, ShearcellManifold::SinglePoint),
    ] {
        let (k, contacts) = kernel_scene(mode);
        let h = ffi_scene(ffi_mode);
        let mut hash = 0;
        assert_eq!(unsafe { shearcell_cell_state_hash(h.0, &mut hash) }, S::Ok);
        assert_eq!(hash, k.state_hash(), "{mode:?}: state hash");
        let positions: Vec<f64> = (0..k.len())
            .flat_map(|i| k.position(i).unwrap().to_array())
            .collect();
        let orientations: Vec<f64> = k.orientations().iter().flat_map(|q| q.to_array()).collect();
        assert_eq!(
            bits(&ffi_doubles(&h, 3, shearcell_cell_positions)),
            bits(&positions),
            "{mode:?}: positions"
        );
        assert_eq!(
            bits(&ffi_doubles(&h, 4, shearcell_cell_orientations)),
            bits(&orientations),
            "{mode:?}: orientations"
        );
        // The scene did something: particles touched and turned.
        assert!(cfg!(miri) || contacts >= 2, "{mode:?}: {contacts} contacts");
        assert!(orientations.iter().any(|q| q.abs() > 0.0 && q.abs() < 0.99));
    }
    // The two modes give different histories (the field reaches the kernel).
    let a = kernel_scene(ManifoldMode::MultiPoint).0.state_hash();
    let b = kernel_scene(ManifoldMode::SinglePoint).0.state_hash();
    if !cfg!(miri) {
        assert_ne!(a, b, "the manifold mode has no effect on this scene");
    }
}
