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

const STEPS: usize = if cfg!(miri) { 2 } else { 3000 };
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
    let mut def = shearcell_cell_def_default();
    let mut cap = unsafe { std::mem::zeroed::<ShearcellCapacity>() };
    let mut h = null_mut();
    unsafe {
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
        let mut sphere = shearcell_sphere_def_default();
        let mut poly = shearcell_polyhedron_def_default();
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

// ----- threads -----------------------------------------------------------------------------

/// Threads of a [`reverse_on_threads`] host.
struct Host {
    threads: usize,
    calls: std::sync::atomic::AtomicUsize,
}

/// A host `run` that deals the items out to `threads` scoped threads, each running its
/// share in reverse order.
unsafe extern "C" fn reverse_on_threads(
    user: *mut std::ffi::c_void,
    count: usize,
    task: ShearcellTaskFn,
    task_ctx: *mut std::ffi::c_void,
) {
    let host = unsafe { &*user.cast::<Host>() };
    host.calls
        .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let ctx = task_ctx as usize;
    std::thread::scope(|s| {
        for t in 0..host.threads {
            s.spawn(move || {
                for k in (0..count).rev().skip(t).step_by(host.threads) {
                    unsafe { task(ctx as *mut std::ffi::c_void, k) };
                }
            });
        }
    });
}

/// A host `run` that runs every item on the calling thread, in order.
unsafe extern "C" fn in_order(
    user: *mut std::ffi::c_void,
    count: usize,
    task: ShearcellTaskFn,
    task_ctx: *mut std::ffi::c_void,
) {
    let host = unsafe { &*user.cast::<Host>() };
    host.calls
        .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    for k in 0..count {
        unsafe { task(task_ctx, k) };
    }
}

const SAMPLE: usize = if cfg!(miri) { 8 } else { 1500 };
const SAMPLE_STEPS: usize = if cfg!(miri) { 2 } else { 300 };

/// One of the paper's dense samples (shortened protocol) with enough particles and
/// neighbour pairs for several work items per phase.
fn sample_cell() -> Handle {
    let mut s = unsafe { std::mem::zeroed::<ShearcellSampleDef>() };
    let mut p = unsafe { std::mem::zeroed::<ShearcellProtocol>() };
    let mut h = null_mut();
    unsafe {
        assert_eq!(
            shearcell_sample_scaled(ShearcellScenario::SpheresDense as u32, SAMPLE, &mut s),
            S::Ok
        );
        assert_eq!(shearcell_protocol_default(&s, &mut p), S::Ok);
        p.approach_velocity = 0.5;
        assert_eq!(
            shearcell_cell_create_scenario(&s, &p, &mut h, null_mut()),
            S::Ok
        );
    }
    Handle(h)
}

fn hash(h: &Handle) -> u64 {
    let mut x = 0;
    assert_eq!(unsafe { shearcell_cell_state_hash(h.0, &mut x) }, S::Ok);
    x
}

#[test]
fn serial_pool_and_host_threads_give_the_same_bits() {
    // Serial.
    let serial = sample_cell();
    assert_eq!(
        unsafe { shearcell_cell_protocol_step(serial.0, SAMPLE_STEPS, null_mut()) },
        S::Ok
    );
    let want = hash(&serial);
    // The handle's pool, 2 and 4 threads.
    for threads in [2, 4] {
        let h = sample_cell();
        let mut n = 0;
        unsafe {
            assert_eq!(shearcell_cell_set_threads(h.0, threads), S::Ok);
            assert_eq!(shearcell_cell_threads(h.0, &mut n), S::Ok);
            assert_eq!(n, threads);
            assert_eq!(
                shearcell_cell_protocol_step(h.0, SAMPLE_STEPS, null_mut()),
                S::Ok
            );
        }
        assert_eq!(hash(&h), want, "pool of {threads} threads");
    }
    // A host's threads, items in reverse order; and a host that runs them in order.
    let cases: [(ShearcellRunFn, usize); 3] = [
        (Some(reverse_on_threads), 3),
        (Some(reverse_on_threads), 1),
        (Some(in_order), 4),
    ];
    for (run, threads) in cases {
        let host = Host {
            threads: threads.max(2),
            calls: Default::default(),
        };
        let pool = ShearcellParallelFor {
            run,
            threads,
            user: (&host as *const Host).cast_mut().cast(),
        };
        let h = sample_cell();
        let mut done = 0;
        assert_eq!(
            unsafe { shearcell_cell_protocol_step_parallel(h.0, SAMPLE_STEPS, &pool, &mut done) },
            S::Ok
        );
        assert_eq!(done, SAMPLE_STEPS);
        assert_eq!(hash(&h), want, "host threads {threads}");
        let calls = host.calls.load(std::sync::atomic::Ordering::Relaxed);
        if threads > 1 {
            assert!(calls >= 3 * SAMPLE_STEPS, "run called {calls} times");
        } else {
            assert_eq!(calls, 0, "one declared thread steps serially");
        }
    }
    // Without a protocol, on the polyhedron scene: serial, then on the host's threads.
    let a = ffi_scene(ShearcellManifold::MultiPoint);
    let b = ffi_scene(ShearcellManifold::MultiPoint);
    let host = Host {
        threads: 4,
        calls: Default::default(),
    };
    let pool = ShearcellParallelFor {
        run: Some(reverse_on_threads),
        threads: 4,
        user: (&host as *const Host).cast_mut().cast(),
    };
    unsafe {
        assert_eq!(shearcell_cell_step(a.0, SAMPLE_STEPS, null_mut()), S::Ok);
        assert_eq!(
            shearcell_cell_step_parallel(b.0, SAMPLE_STEPS, &pool, null_mut()),
            S::Ok
        );
        assert_eq!(shearcell_cell_set_threads(a.0, 3), S::Ok);
        assert_eq!(shearcell_cell_step(a.0, SAMPLE_STEPS, null_mut()), S::Ok);
        assert_eq!(shearcell_cell_step(b.0, SAMPLE_STEPS, null_mut()), S::Ok);
    }
    assert_eq!(
        hash(&a),
        hash(&b),
        "polyhedra: serial vs host threads vs pool"
    );
}

// ----- continuum ---------------------------------------------------------------------------

#[test]
fn the_continuum_through_the_c_abi_matches_the_rust_api_bit_for_bit() {
    use shearcell_kernel::continuum::{ContinuumCell, ContinuumParams, RowProfile};
    let steps = if cfg!(miri) { 2 } else { 400 }; // 4 s: through the shear start at 3 s
    let dt = 0.01;
    let mut k = ContinuumCell::new_heap(ContinuumParams::paper_loose()).unwrap();
    for _ in 0..steps {
        k.step(dt).unwrap();
    }
    let want = k.measure();
    let mut profile = vec![RowProfile::default(); 11];
    k.profile(2, &mut profile).unwrap();

    let mut p = unsafe { std::mem::zeroed::<ShearcellContinuumParams>() };
    let mut h = null_mut();
    let mut m = unsafe { std::mem::zeroed::<ShearcellContinuumMeasurement>() };
    let mut rows = [ShearcellContinuumRow::default(); 11];
    let mut n = 11;
    let mut done = 0;
    unsafe {
        assert_eq!(
            shearcell_continuum_params_default(ShearcellContinuumCase::Loose as u32, &mut p),
            S::Ok
        );
        assert_eq!(shearcell_continuum_create(&p, &mut h, null_mut()), S::Ok);
        assert_eq!(shearcell_continuum_step(h, dt, steps, &mut done), S::Ok);
        assert_eq!(done, steps);
        assert_eq!(shearcell_continuum_measure(h, &mut m), S::Ok);
        assert_eq!(
            shearcell_continuum_profile(h, 2, rows.as_mut_ptr(), &mut n),
            S::Ok
        );
        let mut hash = 0;
        assert_eq!(shearcell_continuum_state_hash(h, &mut hash), S::Ok);
        assert_eq!(hash, k.state_hash(), "the C ABI's hash is the kernel's");
        assert_eq!(shearcell_continuum_destroy(h), S::Ok);
    }
    let got = [
        m.time,
        m.sigma_xx,
        m.sigma_zz,
        m.sigma_xz,
        m.eta,
        m.stress_ratio,
    ];
    let exp = [
        want.time,
        want.sigma_xx,
        want.sigma_zz,
        want.sigma_xz,
        want.eta,
        want.stress_ratio.unwrap(),
    ];
    assert_eq!(bits(&got), bits(&exp), "{got:?} vs {exp:?}");
    assert_eq!(
        m.principal_stress_angle_deg.to_bits(),
        want.principal_stress_angle_deg.unwrap().to_bits()
    );
    for (r, w) in rows.iter().zip(&profile) {
        assert_eq!(
            bits(&[r.z, r.eta, r.u_x, r.sigma_xz, r.strain_xz]),
            bits(&[w.z, w.eta, w.u_x, w.sigma_xz, w.strain_xz])
        );
    }
    if !cfg!(miri) {
        assert!(m.sigma_xz > 0.0 && m.nominal_shear_strain > 0.0, "{m:?}");
    }
}
