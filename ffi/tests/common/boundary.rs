//! Helpers of the boundary tests (`boundary_*.rs`): owned handles, small scenes built
//! through the C ABI, and the check that a refused call names itself and the argument and
//! changes nothing.

// Tables of (field name, accessor) pairs read best with their types spelled out.
#![allow(clippy::type_complexity)]

use shearcell::*;
use std::ffi::CStr;
use std::ptr::null_mut;

pub type S = ShearcellStatus;

/// An owned handle, destroyed on drop.
pub struct Handle(pub *mut ShearcellCell);

impl Drop for Handle {
    fn drop(&mut self) {
        let s = unsafe { shearcell_cell_destroy(self.0) };
        assert_eq!(s, S::Ok, "destroy");
    }
}

impl Handle {
    pub fn ptr(&self) -> *mut ShearcellCell {
        self.0
    }
}

pub const RADIUS: f64 = 2.4e-3;
pub const SPACING: f64 = 2.0 * RADIUS + 0.3e-3;

/// A cell for a lattice of `dims` spheres (x needs at least 3 neighbour cut-offs).
pub fn cell_def(dims: [usize; 3]) -> ShearcellCellDef {
    let mut def = shearcell_cell_def_default();
    def.length_x = dims[0].max(3) as f64 * SPACING;
    def.length_y = dims[1] as f64 * SPACING;
    def.bottom_z = 0.0;
    def.top_z = dims[2] as f64 * SPACING;
    def
}

/// The lattice of most tests: 4 x 2 x 2 spheres (the periodic length must hold at least 3
/// neighbour cut-offs).
pub const DIMS: [usize; 3] = [4, 2, 2];
pub const N: usize = 16;

pub fn capacity(particles: usize) -> ShearcellCapacity {
    let mut c = unsafe { std::mem::zeroed::<ShearcellCapacity>() };
    assert_eq!(
        unsafe { shearcell_capacity_spheres(particles, &mut c) },
        S::Ok
    );
    c
}

pub fn capacity_mixed(particles: usize) -> ShearcellCapacity {
    let mut c = unsafe { std::mem::zeroed::<ShearcellCapacity>() };
    assert_eq!(
        unsafe { shearcell_capacity_mixed(particles, &mut c) },
        S::Ok
    );
    c
}

pub fn polyhedron_def() -> ShearcellPolyhedronDef {
    shearcell_polyhedron_def_default()
}

pub fn sphere_def() -> ShearcellSphereDef {
    shearcell_sphere_def_default()
}

/// A lattice of `dims` spheres whose neighbours lie within the neighbour cut-off, built
/// through the C ABI, with `capacity` (default: sized for spheres).
pub fn lattice(dims: [usize; 3], cap: Option<ShearcellCapacity>) -> Handle {
    let def = cell_def(dims);
    let cap = cap.unwrap_or_else(|| capacity(dims[0] * dims[1] * dims[2]));
    let mut h = null_mut();
    let s = unsafe { shearcell_cell_create(&def, &cap, &mut h, null_mut()) };
    assert_eq!(s, S::Ok);
    let h = Handle(h);
    let mut sphere = sphere_def();
    sphere.radius = RADIUS;
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                sphere.position = [
                    (i as f64 + 0.5) * SPACING,
                    (j as f64 + 0.5) * SPACING,
                    (k as f64 + 0.5) * SPACING,
                ];
                sphere.velocity = [1e-3 * i as f64, -1e-3 * j as f64, 0.5e-3 * k as f64];
                let mut index = usize::MAX;
                assert_eq!(
                    unsafe { shearcell_cell_add_sphere(h.ptr(), &sphere, &mut index) },
                    S::Ok
                );
                assert_eq!(index, (k * dims[1] + j) * dims[0] + i);
            }
        }
    }
    h
}

/// A stepped lattice: contacts, forces and neighbour lists exist.
pub fn stepped_lattice() -> Handle {
    let h = lattice(DIMS, None);
    assert_eq!(
        unsafe { shearcell_cell_step(h.ptr(), 3, null_mut()) },
        S::Ok
    );
    h
}

pub fn sample(particles: usize) -> ShearcellSampleDef {
    let mut s = unsafe { std::mem::zeroed::<ShearcellSampleDef>() };
    assert_eq!(
        unsafe { shearcell_sample_def_default(ShearcellScenario::SpheresDense as u32, &mut s) },
        S::Ok
    );
    s.particles = particles;
    s.cell_length = 0.02;
    s.initial_solid_fraction = if cfg!(miri) { 0.05 } else { 0.15 };
    s
}

pub fn protocol(s: &ShearcellSampleDef) -> ShearcellProtocol {
    let mut p = unsafe { std::mem::zeroed::<ShearcellProtocol>() };
    assert_eq!(unsafe { shearcell_protocol_default(s, &mut p) }, S::Ok);
    p.load_change_time = 0.01;
    p.friction_start_time = 0.01;
    p.shear_start_time = 0.02;
    p.approach_velocity = 0.5;
    p
}

pub const SCENARIO_PARTICLES: usize = if cfg!(miri) { 8 } else { 40 };
pub const STEPS: usize = if cfg!(miri) { 3 } else { 200 };

/// A small sample driven by the paper's protocol for a few steps.
pub fn scenario() -> Handle {
    let s = sample(SCENARIO_PARTICLES);
    let p = protocol(&s);
    let mut h = null_mut();
    let mut m = unsafe { std::mem::zeroed::<ShearcellMessage>() };
    let st = unsafe { shearcell_cell_create_scenario(&s, &p, &mut h, &mut m) };
    assert_eq!(st, S::Ok, "{}", message_text(&m));
    assert_eq!(message_text(&m), "", "the message is cleared on success");
    let h = Handle(h);
    let mut done = 0;
    assert_eq!(
        unsafe { shearcell_cell_protocol_step(h.ptr(), STEPS, &mut done) },
        S::Ok
    );
    assert_eq!(done, STEPS);
    h
}

pub fn message_text(m: &ShearcellMessage) -> String {
    let bytes: Vec<u8> = m
        .text
        .iter()
        .take_while(|c| **c != 0)
        .map(|c| *c as u8)
        .collect();
    String::from_utf8(bytes).unwrap()
}

/// The last error of a cell handle.
pub fn last_error(h: &Handle) -> String {
    error_text(|buf, len, written| unsafe { shearcell_cell_last_error(h.ptr(), buf, len, written) })
}

/// The text a `*_last_error` call gives, checked against its `written` size.
pub fn error_text(read: impl FnOnce(*mut std::ffi::c_char, usize, *mut usize) -> S) -> String {
    let mut buf = vec![0 as std::ffi::c_char; 1024];
    let mut written = 0;
    let s = read(buf.as_mut_ptr(), buf.len(), &mut written);
    assert_eq!(s, S::Ok);
    let text = unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_str()
        .unwrap()
        .to_string();
    assert_eq!(written, text.len() + 1);
    text
}

/// Everything a call could change: the kernel hash, the cell summary and the protocol
/// state (as text, so that NaNs compare equal).
pub fn state(h: &Handle) -> String {
    let mut hash = 0;
    let mut info = unsafe { std::mem::zeroed::<ShearcellCellInfo>() };
    let mut proto = unsafe { std::mem::zeroed::<ShearcellProtocolState>() };
    let mut grad = [0.0; 9];
    let mut active = 7;
    unsafe {
        assert_eq!(shearcell_cell_state_hash(h.ptr(), &mut hash), S::Ok);
        assert_eq!(shearcell_cell_info(h.ptr(), &mut info), S::Ok);
        assert_eq!(shearcell_cell_protocol_state(h.ptr(), &mut proto), S::Ok);
        assert_eq!(
            shearcell_cell_velocity_gradient(h.ptr(), grad.as_mut_ptr(), &mut active),
            S::Ok
        );
    }
    if cfg!(miri) {
        // Formatting every float is slow under Miri: the hash and the protocol stage there.
        return format!("{hash:x} {} {} {active}", proto.stage, proto.k0.to_bits());
    }
    format!("{hash:x} {info:?} {proto:?} {grad:?} {active}")
}

/// Run a call that must be refused with `want`: the state is unchanged and the handle's
/// message names `func` and contains `needle`.
pub fn refused(h: &Handle, want: S, func: &str, needle: &str, call: impl FnOnce() -> S) {
    let before = state(h);
    let got = call();
    assert_eq!(got, want, "{func} ({needle})");
    assert_eq!(state(h), before, "{func} ({needle}) changed the state");
    let msg = last_error(h);
    assert!(
        msg.starts_with(&format!("{func}: ")),
        "{func}: message {msg:?}"
    );
    assert!(
        msg.contains(needle),
        "{func}: message {msg:?} lacks {needle:?}"
    );
}

/// Float fields of the contact law, by name.
pub fn law_fields() -> Vec<(&'static str, fn(&mut ShearcellContactLaw) -> &mut f64)> {
    vec![
        ("normal_stiffness", |l| &mut l.normal_stiffness),
        ("tangential_stiffness_ratio", |l| {
            &mut l.tangential_stiffness_ratio
        }),
        ("damping", |l| &mut l.damping_value),
        ("wall_damping", |l| &mut l.wall_damping_value),
        ("tangential_damping", |l| &mut l.tangential_damping),
        ("friction", |l| &mut l.friction),
        ("wall_friction", |l| &mut l.wall_friction),
        ("side_wall_friction", |l| &mut l.side_wall_friction),
        ("rolling_friction", |l| &mut l.rolling_friction),
        ("rolling_damping_ratio", |l| &mut l.rolling_damping_ratio),
    ]
}

/// A vector argument.
pub fn vec3(v: [f64; 3]) -> ShearcellVec3 {
    ShearcellVec3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

/// `v` with component `k` (0 = x, 1 = y, 2 = z) set to `value`.
pub fn with_component(v: ShearcellVec3, k: usize, value: f64) -> ShearcellVec3 {
    let mut a = [v.x, v.y, v.z];
    a[k] = value;
    vec3(a)
}

pub const BAD_FLOATS: [(f64, S); 3] = [
    (f64::NAN, S::NotFinite),
    (f64::INFINITY, S::NotFinite),
    (f64::NEG_INFINITY, S::NotFinite),
];

// ----- snapshots and hashes ----------------------------------------------------------------

/// A snapshot of a handle, exactly as long as it needs.
pub fn snapshot(h: &Handle) -> Vec<u8> {
    let mut size = 0;
    assert_eq!(
        unsafe { shearcell_cell_snapshot_size(h.ptr(), &mut size) },
        S::Ok
    );
    let mut buf = vec![0; size];
    let mut written = 0;
    assert_eq!(
        unsafe { shearcell_cell_write_snapshot(h.ptr(), buf.as_mut_ptr(), size, &mut written) },
        S::Ok
    );
    buf
}

/// The state hash of a handle.
pub fn hash(h: &Handle) -> u64 {
    let mut x = 0;
    assert_eq!(unsafe { shearcell_cell_state_hash(h.ptr(), &mut x) }, S::Ok);
    x
}

// ----- a host that runs every item in order ------------------------------------------------

/// A host that runs every item in order on the calling thread.
pub unsafe extern "C" fn host_in_order(
    _user: *mut std::ffi::c_void,
    count: usize,
    task: ShearcellTaskFn,
    ctx: *mut std::ffi::c_void,
) {
    for k in 0..count {
        unsafe { task(ctx, k) };
    }
}

// ----- polyhedra ---------------------------------------------------------------------------

/// Core circumradius and rounding of the test tetrahedra (bounding radius 2.3 mm).
pub const TETRA_CORE: f64 = 2.0e-3;
pub const ROUNDING: f64 = 0.3e-3;

/// An empty cell of `DIMS` with room for `particles` particles of any shape.
pub fn mixed_cell(particles: usize) -> Handle {
    let def = cell_def(DIMS);
    let cap = capacity_mixed(particles);
    let mut h = null_mut();
    let mut m = unsafe { std::mem::zeroed::<ShearcellMessage>() };
    let s = unsafe { shearcell_cell_create(&def, &cap, &mut h, &mut m) };
    assert_eq!(s, S::Ok, "{}", message_text(&m));
    Handle(h)
}

/// Two tetrahedra and a sphere in a mixed cell with room for one more particle, stepped.
pub fn polyhedron_scene() -> (Handle, u32) {
    let h = mixed_cell(4);
    let mut id = 0;
    assert_eq!(
        unsafe {
            shearcell_cell_add_regular_shape(
                h.ptr(),
                ShearcellShapeKind::Tetrahedron as u32,
                TETRA_CORE,
                ROUNDING,
                &mut id,
            )
        },
        S::Ok
    );
    assert_eq!(id, 1, "the first shape id");
    let mut p = polyhedron_def();
    p.shape = id;
    for (k, x) in [0.5, 1.5].into_iter().enumerate() {
        p.position = [x * SPACING, 0.5 * SPACING, 0.5 * SPACING];
        p.velocity = [1e-3 * k as f64, 0.0, -1e-3];
        p.orientation = [0.1 * k as f64, 0.2, 0.0, 1.0];
        let mut index = usize::MAX;
        assert_eq!(
            unsafe { shearcell_cell_add_polyhedron(h.ptr(), &p, &mut index) },
            S::Ok
        );
        assert_eq!(index, k);
    }
    let mut sphere = sphere_def();
    sphere.radius = RADIUS;
    sphere.position = [2.5 * SPACING, 0.5 * SPACING, 0.5 * SPACING];
    let mut index = 0;
    assert_eq!(
        unsafe { shearcell_cell_add_sphere(h.ptr(), &sphere, &mut index) },
        S::Ok
    );
    assert_eq!(
        unsafe { shearcell_cell_step(h.ptr(), 3, null_mut()) },
        S::Ok
    );
    (h, id)
}
