//! The boundary discipline of every exported function, called from Rust exactly as C would:
//! NULL for each pointer, a misaligned handle, NaN/±Inf for each float (and for each float
//! field of the definition structs), zero/negative/oversize counts, out-of-range enum values
//! and flags, too-small buffers. After every refused call: the named status, a message that
//! names the function and the offending argument, no crash, and no change of state (state
//! hash, cell info and protocol state compared before and after).
//!
//! Runs under Miri too (`cargo +nightly miri test -p shearcell-ffi --features soft-floats
//! --test boundary`): scenes are tiny and loops short under `cfg(miri)`.

// Tables of (field name, accessor) pairs read best with their types spelled out.
#![allow(clippy::type_complexity)]

use shearcell::*;
use std::ffi::CStr;
use std::ptr::{null, null_mut};

type S = ShearcellStatus;

/// An owned handle, destroyed on drop.
struct Handle(*mut ShearcellCell);

impl Drop for Handle {
    fn drop(&mut self) {
        let s = unsafe { shearcell_cell_destroy(self.0) };
        assert_eq!(s, S::Ok, "destroy");
    }
}

impl Handle {
    fn ptr(&self) -> *mut ShearcellCell {
        self.0
    }
}

const RADIUS: f64 = 2.4e-3;
const SPACING: f64 = 2.0 * RADIUS + 0.3e-3;

/// A cell for a lattice of `dims` spheres (x needs at least 3 neighbour cut-offs).
fn cell_def(dims: [usize; 3]) -> ShearcellCellDef {
    let mut def = unsafe { std::mem::zeroed::<ShearcellCellDef>() };
    assert_eq!(unsafe { shearcell_cell_def_default(&mut def) }, S::Ok);
    def.length_x = dims[0].max(3) as f64 * SPACING;
    def.length_y = dims[1] as f64 * SPACING;
    def.bottom_z = 0.0;
    def.top_z = dims[2] as f64 * SPACING;
    def
}

/// The lattice of most tests: 4 x 2 x 2 spheres (the periodic length must hold at least 3
/// neighbour cut-offs).
const DIMS: [usize; 3] = [4, 2, 2];
const N: usize = 16;

fn capacity(particles: usize) -> ShearcellCapacity {
    let mut c = unsafe { std::mem::zeroed::<ShearcellCapacity>() };
    assert_eq!(
        unsafe { shearcell_capacity_spheres(particles, &mut c) },
        S::Ok
    );
    c
}

fn capacity_mixed(particles: usize) -> ShearcellCapacity {
    let mut c = unsafe { std::mem::zeroed::<ShearcellCapacity>() };
    assert_eq!(
        unsafe { shearcell_capacity_mixed(particles, &mut c) },
        S::Ok
    );
    c
}

fn polyhedron_def() -> ShearcellPolyhedronDef {
    let mut d = unsafe { std::mem::zeroed::<ShearcellPolyhedronDef>() };
    assert_eq!(unsafe { shearcell_polyhedron_def_default(&mut d) }, S::Ok);
    d
}

fn sphere_def() -> ShearcellSphereDef {
    let mut d = unsafe { std::mem::zeroed::<ShearcellSphereDef>() };
    assert_eq!(unsafe { shearcell_sphere_def_default(&mut d) }, S::Ok);
    d
}

/// A lattice of `dims` spheres whose neighbours lie within the neighbour cut-off, built
/// through the C ABI, with `capacity` (default: sized for spheres).
fn lattice(dims: [usize; 3], cap: Option<ShearcellCapacity>) -> Handle {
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
fn stepped_lattice() -> Handle {
    let h = lattice(DIMS, None);
    assert_eq!(
        unsafe { shearcell_cell_step(h.ptr(), 3, null_mut()) },
        S::Ok
    );
    h
}

fn sample(particles: usize) -> ShearcellSampleDef {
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

fn protocol(s: &ShearcellSampleDef) -> ShearcellProtocol {
    let mut p = unsafe { std::mem::zeroed::<ShearcellProtocol>() };
    assert_eq!(unsafe { shearcell_protocol_default(s, &mut p) }, S::Ok);
    p.load_change_time = 0.01;
    p.friction_start_time = 0.01;
    p.shear_start_time = 0.02;
    p.approach_velocity = 0.5;
    p
}

const SCENARIO_PARTICLES: usize = if cfg!(miri) { 8 } else { 40 };
const STEPS: usize = if cfg!(miri) { 3 } else { 200 };

/// A small sample driven by the paper's protocol for a few steps.
fn scenario() -> Handle {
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

fn message_text(m: &ShearcellMessage) -> String {
    let bytes: Vec<u8> = m
        .text
        .iter()
        .take_while(|c| **c != 0)
        .map(|c| *c as u8)
        .collect();
    String::from_utf8(bytes).unwrap()
}

fn last_error(h: &Handle) -> String {
    let mut buf = vec![0 as std::ffi::c_char; 1024];
    let mut written = 0;
    let s =
        unsafe { shearcell_cell_last_error(h.ptr(), buf.as_mut_ptr(), buf.len(), &mut written) };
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
fn state(h: &Handle) -> String {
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
fn refused(h: &Handle, want: S, func: &str, needle: &str, call: impl FnOnce() -> S) {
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

const BAD_FLOATS: [(f64, S); 3] = [
    (f64::NAN, S::NotFinite),
    (f64::INFINITY, S::NotFinite),
    (f64::NEG_INFINITY, S::NotFinite),
];

// ----- library-level functions -------------------------------------------------------------

#[test]
fn status_strings_are_static_and_total() {
    for value in 0..=18 {
        let text = unsafe { CStr::from_ptr(shearcell_status_string(value)) }
            .to_str()
            .unwrap();
        assert!(text.starts_with("SHEARCELL_STATUS_"), "{value}: {text}");
    }
    let ok = unsafe { CStr::from_ptr(shearcell_status_string(0)) };
    assert!(ok.to_str().unwrap().starts_with("SHEARCELL_STATUS_OK:"));
    let panic = unsafe { CStr::from_ptr(shearcell_status_string(S::Panic as i32)) };
    assert!(
        panic
            .to_str()
            .unwrap()
            .starts_with("SHEARCELL_STATUS_PANIC:")
    );
    for value in [-1, 19, i32::MIN, i32::MAX] {
        let text = unsafe { CStr::from_ptr(shearcell_status_string(value)) };
        assert_eq!(text.to_str().unwrap(), "unknown shearcell status");
    }
}

#[test]
fn defaults_refuse_null_and_misaligned_outputs_and_bad_arguments() {
    let misaligned_f64 = std::ptr::without_provenance_mut::<ShearcellCellDef>(4); // 8-byte aligned type
    unsafe {
        assert_eq!(shearcell_version(null_mut()), S::NullPointer);
        assert_eq!(
            shearcell_version(std::ptr::without_provenance_mut::<ShearcellVersion>(2)),
            S::Misaligned
        );
        assert_eq!(shearcell_contact_law_paper(null_mut()), S::NullPointer);
        assert_eq!(shearcell_contact_law_peer_scene(null_mut()), S::NullPointer);
        assert_eq!(shearcell_cell_def_default(null_mut()), S::NullPointer);
        assert_eq!(shearcell_cell_def_default(misaligned_f64), S::Misaligned);
        assert_eq!(shearcell_sphere_def_default(null_mut()), S::NullPointer);
        assert_eq!(shearcell_capacity_spheres(10, null_mut()), S::NullPointer);
        assert_eq!(shearcell_capacity_mixed(10, null_mut()), S::NullPointer);
        assert_eq!(shearcell_polyhedron_def_default(null_mut()), S::NullPointer);
        assert_eq!(shearcell_sample_def_default(0, null_mut()), S::NullPointer);
        let s = sample(10);
        let mut p = protocol(&s);
        assert_eq!(shearcell_protocol_default(null(), &mut p), S::NullPointer);
        assert_eq!(shearcell_protocol_default(&s, null_mut()), S::NullPointer);
    }
    // Counts: zero, oversize and "negative" (cast to size_t) are refused, the output kept.
    let sentinel = capacity(7);
    for n in [0, SHEARCELL_MAX_PARTICLES + 1, usize::MAX, -1isize as usize] {
        let mut c = sentinel;
        assert_eq!(
            unsafe { shearcell_capacity_spheres(n, &mut c) },
            S::OutOfRange
        );
        assert_eq!(c, sentinel, "output untouched on failure");
        assert_eq!(
            unsafe { shearcell_capacity_mixed(n, &mut c) },
            S::OutOfRange
        );
        assert_eq!(c, sentinel, "output untouched on failure");
    }
    let mixed = capacity_mixed(7);
    assert!(mixed.shapes > 0 && mixed.shape_pairs > 0, "{mixed:?}");
    let p = polyhedron_def();
    assert_eq!(
        (p.shape, p.orientation, p.density),
        (1, [0.0, 0.0, 0.0, 1.0], 2600.0)
    );
    // Unknown scenario ids.
    let mut s = sample(10);
    let before = s;
    for id in [4, 99, u32::MAX] {
        assert_eq!(
            unsafe { shearcell_sample_def_default(id, &mut s) },
            S::OutOfRange
        );
        assert_eq!(s, before);
    }
    // A bad sample in protocol_default.
    let mut bad = sample(10);
    bad.density = f64::NAN;
    let mut p = protocol(&sample(10));
    assert_eq!(
        unsafe { shearcell_protocol_default(&bad, &mut p) },
        S::NotFinite
    );
    bad = sample(10);
    bad.scenario = 17;
    assert_eq!(
        unsafe { shearcell_protocol_default(&bad, &mut p) },
        S::OutOfRange
    );
    // The two laws: the paper's and the peer benchmark's (a dashpot rate, no floor).
    let mut paper = unsafe { std::mem::zeroed::<ShearcellContactLaw>() };
    let mut peer = paper;
    unsafe {
        assert_eq!(shearcell_contact_law_paper(&mut paper), S::Ok);
        assert_eq!(shearcell_contact_law_peer_scene(&mut peer), S::Ok);
    }
    assert_eq!(
        (
            paper.normal_stiffness,
            paper.damping_kind,
            paper.clip_normal_force
        ),
        (4.0e4, ShearcellDamping::Restitution as u32, 1)
    );
    assert_eq!(
        (
            peer.normal_stiffness,
            peer.damping_kind,
            peer.clip_normal_force
        ),
        (2000.0, ShearcellDamping::Rate as u32, 0)
    );
    let mut def = cell_def(DIMS);
    def.law = peer;
    assert_eq!(create_status(&def, &capacity(N)).0, S::Ok);
    let mut v = ShearcellVersion::default();
    assert_eq!(unsafe { shearcell_version(&mut v) }, S::Ok);
    assert_eq!(
        format!("{}.{}.{}", v.major, v.minor, v.patch),
        env!("CARGO_PKG_VERSION")
    );
    assert_eq!(v.snapshot_format, 1);
}

// ----- creation ----------------------------------------------------------------------------

/// Float fields of the contact law, by name.
fn law_fields() -> Vec<(&'static str, fn(&mut ShearcellContactLaw) -> &mut f64)> {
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

fn create_status(
    def: &ShearcellCellDef,
    cap: &ShearcellCapacity,
) -> (S, String, *mut ShearcellCell) {
    let sentinel = std::ptr::dangling_mut::<ShearcellCell>();
    let mut h = sentinel;
    let mut m = ShearcellMessage { text: [1; 256] };
    let s = unsafe { shearcell_cell_create(def, cap, &mut h, &mut m) };
    if s == S::Ok {
        drop(Handle(h));
        return (s, message_text(&m), null_mut());
    }
    assert_eq!(h, sentinel, "out_cell untouched on failure");
    (s, message_text(&m), h)
}

#[test]
fn cell_create_refuses_every_bad_input_with_a_message() {
    let def = cell_def(DIMS);
    let cap = capacity(N);
    let mut h = null_mut();
    let mut m = ShearcellMessage { text: [0; 256] };
    unsafe {
        assert_eq!(
            shearcell_cell_create(null(), &cap, &mut h, &mut m),
            S::NullPointer
        );
        assert!(
            message_text(&m).contains("def is NULL"),
            "{}",
            message_text(&m)
        );
        assert_eq!(
            shearcell_cell_create(&def, null(), &mut h, &mut m),
            S::NullPointer
        );
        assert!(message_text(&m).contains("capacity is NULL"));
        assert_eq!(
            shearcell_cell_create(&def, &cap, null_mut(), &mut m),
            S::NullPointer
        );
        assert!(message_text(&m).contains("out_cell is NULL"));
        // The message is optional.
        assert_eq!(
            shearcell_cell_create(null(), &cap, &mut h, null_mut()),
            S::NullPointer
        );
    }
    let (s, msg, _) = create_status(&def, &cap);
    assert_eq!(s, S::Ok);
    assert_eq!(msg, "");

    // Every float field: NaN, +Inf, -Inf.
    type DefField = (&'static str, fn(&mut ShearcellCellDef) -> &mut f64);
    let def_fields: Vec<DefField> = vec![
        ("length_x", |d| &mut d.length_x),
        ("length_y", |d| &mut d.length_y),
        ("bottom_z", |d| &mut d.bottom_z),
        ("top_z", |d| &mut d.top_z),
        ("skin", |d| &mut d.skin),
        ("time_step", |d| &mut d.time_step),
        ("gravity", |d| &mut d.gravity[0]),
        ("gravity", |d| &mut d.gravity[2]),
    ];
    for (name, field) in &def_fields {
        for (x, want) in BAD_FLOATS {
            let mut d = def;
            *field(&mut d) = x;
            let (s, msg, _) = create_status(&d, &cap);
            assert_eq!(s, want, "{name} = {x}");
            assert!(
                msg.starts_with("shearcell_cell_create: ") && msg.contains(name),
                "{name}: {msg}"
            );
        }
    }
    for (name, field) in law_fields() {
        for (x, want) in BAD_FLOATS {
            let mut d = def;
            *field(&mut d.law) = x;
            let (s, msg, _) = create_status(&d, &cap);
            assert_eq!(s, want, "law.{name} = {x}");
            assert!(msg.contains(name), "{name}: {msg}");
        }
    }
    // Out-of-range values, enum-like fields and flags.
    let cases: Vec<(&str, fn(&mut ShearcellCellDef))> = vec![
        ("length_x", |d| d.length_x = -1.0),
        ("length_y", |d| d.length_y = 0.0),
        ("top_z", |d| d.top_z = d.bottom_z),
        ("skin", |d| d.skin = 0.0),
        ("time_step", |d| d.time_step = -1e-6),
        ("side_walls", |d| d.side_walls = 2),
        ("manifold", |d| d.manifold = 2),
        ("manifold", |d| d.manifold = u32::MAX),
        ("damping_kind", |d| d.law.damping_kind = 2),
        ("wall_damping_kind", |d| d.law.wall_damping_kind = u32::MAX),
        ("clip_normal_force", |d| d.law.clip_normal_force = 7),
        ("normal_stiffness", |d| d.law.normal_stiffness = 0.0),
        ("friction", |d| d.law.friction = -0.1),
        ("damping", |d| d.law.damping_value = 1.5),
    ];
    for (name, change) in cases {
        let mut d = def;
        change(&mut d);
        let (s, msg, _) = create_status(&d, &cap);
        assert_eq!(s, S::OutOfRange, "{name}: {msg}");
        assert!(msg.contains(name), "{name}: {msg}");
    }
    // Capacities: zero, oversize, negative.
    let cap_cases: Vec<(&str, fn(&mut ShearcellCapacity))> = vec![
        ("particles", |c| c.particles = 0),
        ("particles", |c| c.particles = usize::MAX),
        ("particles", |c| c.particles = SHEARCELL_MAX_PARTICLES + 1),
        ("sphere_pairs", |c| c.sphere_pairs = -1isize as usize),
        ("wall_contacts", |c| {
            c.wall_contacts = SHEARCELL_MAX_PAIRS + 1
        }),
        ("bins", |c| c.bins = 2),
        ("shapes", |c| c.shapes = SHEARCELL_MAX_SHAPES + 1),
        ("shape_pairs", |c| c.shape_pairs = usize::MAX),
    ];
    for (name, change) in cap_cases {
        let mut c = cap;
        change(&mut c);
        let (s, msg, _) = create_status(&def, &c);
        assert_eq!(s, S::OutOfRange, "{name}: {msg}");
        assert!(msg.contains(&format!("capacity.{name}")), "{name}: {msg}");
    }
}

#[test]
#[cfg_attr(miri, ignore = "asks the allocator for hundreds of gigabytes")]
fn a_capacity_that_cannot_be_allocated_is_out_of_memory_not_an_abort() {
    let def = cell_def(DIMS);
    let cap = ShearcellCapacity {
        particles: SHEARCELL_MAX_PARTICLES,
        sphere_pairs: SHEARCELL_MAX_PAIRS,
        shape_pairs: 0,
        wall_contacts: SHEARCELL_MAX_PAIRS,
        bins: SHEARCELL_MAX_PAIRS,
        shapes: 0,
    };
    let (s, msg, _) = create_status(&def, &cap);
    assert_eq!(s, S::OutOfMemory, "{msg}");
    assert!(msg.contains("cannot allocate"), "{msg}");
}

#[test]
fn scenario_creation_refuses_bad_samples_and_protocols() {
    let good = sample(SCENARIO_PARTICLES);
    let p = protocol(&good);
    let call = |s: *const ShearcellSampleDef, p: *const ShearcellProtocol| {
        let sentinel = std::ptr::dangling_mut::<ShearcellCell>();
        let mut h = sentinel;
        let mut m = ShearcellMessage { text: [1; 256] };
        let st = unsafe { shearcell_cell_create_scenario(s, p, &mut h, &mut m) };
        if st == S::Ok {
            drop(Handle(h));
        } else {
            assert_eq!(h, sentinel);
        }
        (st, message_text(&m))
    };
    assert_eq!(call(null(), &p).0, S::NullPointer);
    assert_eq!(
        unsafe { shearcell_cell_create_scenario(&good, &p, null_mut(), null_mut()) },
        S::NullPointer
    );
    // NULL protocol: the scenario's own.
    assert_eq!(call(&good, null()).0, S::Ok);
    type SampleField = (&'static str, fn(&mut ShearcellSampleDef) -> &mut f64);
    let fields: Vec<SampleField> = vec![
        ("cell_length", |s| &mut s.cell_length),
        ("size_spread", |s| &mut s.size_spread),
        ("initial_solid_fraction", |s| &mut s.initial_solid_fraction),
        ("density", |s| &mut s.density),
        ("skin_fraction", |s| &mut s.skin_fraction),
        ("time_step_fraction", |s| &mut s.time_step_fraction),
    ];
    for (name, field) in &fields {
        for (x, want) in BAD_FLOATS {
            let mut s = good;
            *field(&mut s) = x;
            let (st, msg) = call(&s, &p);
            assert_eq!(st, want, "{name} = {x}");
            assert!(msg.contains(name), "{name}: {msg}");
        }
    }
    type ProtocolField = (&'static str, fn(&mut ShearcellProtocol) -> &mut f64);
    let pfields: Vec<ProtocolField> = vec![
        ("preparation_stress", |p| &mut p.preparation_stress),
        ("shear_stress", |p| &mut p.shear_stress),
        ("load_change_time", |p| &mut p.load_change_time),
        ("friction_start_time", |p| &mut p.friction_start_time),
        ("shear_start_time", |p| &mut p.shear_start_time),
        ("shear_rate", |p| &mut p.shear_rate),
        ("approach_velocity", |p| &mut p.approach_velocity),
        ("wall_mass_ratio", |p| &mut p.wall_mass_ratio),
    ];
    for (name, field) in &pfields {
        for (x, want) in BAD_FLOATS {
            let mut q = p;
            *field(&mut q) = x;
            let (st, msg) = call(&good, &q);
            assert_eq!(st, want, "protocol.{name} = {x}");
            assert!(msg.contains(name), "{name}: {msg}");
        }
    }
    for (name, field) in law_fields() {
        let mut q = p;
        *field(&mut q.law) = f64::NAN;
        assert_eq!(call(&good, &q).0, S::NotFinite, "protocol.law.{name}");
        let mut s = good;
        *field(&mut s.law) = f64::INFINITY;
        assert_eq!(call(&s, &p).0, S::NotFinite, "sample.law.{name}");
    }
    // Counts and ranges.
    for n in [0, usize::MAX, SHEARCELL_MAX_PARTICLES + 1] {
        let mut s = good;
        s.particles = n;
        let (st, msg) = call(&s, &p);
        assert_eq!(st, S::OutOfRange, "particles = {n}: {msg}");
        assert!(msg.contains("particles"), "{msg}");
    }
    let mut s = good;
    s.scenario = 4;
    assert_eq!(call(&s, &p).0, S::OutOfRange);
    s = good;
    s.time_step_fraction = 0.5;
    let (st, msg) = call(&s, &p);
    assert_eq!(st, S::OutOfRange, "{msg}");
    assert!(msg.contains("time_step_fraction"), "{msg}");
    let mut q = p;
    q.wall_mass_ratio = 0.0;
    assert_eq!(call(&good, &q).0, S::OutOfRange);
    // The mixture of polyhedra and spheres is a valid scenario.
    s = good;
    s.scenario = ShearcellScenario::MixDense as u32;
    let (st, msg) = call(&s, &p);
    assert_eq!(st, S::Ok, "{msg}");
}

// ----- every handle function ---------------------------------------------------------------

/// Call every function that takes a handle with `cell` (and valid other arguments).
fn call_all_with_handle(cell: *mut ShearcellCell) -> Vec<(&'static str, S)> {
    let mut law = unsafe { std::mem::zeroed::<ShearcellContactLaw>() };
    unsafe { shearcell_contact_law_paper(&mut law) };
    let sphere = sphere_def();
    let s = sample(8);
    let p = protocol(&s);
    let region = ShearcellRegion {
        center: [0.01, 0.01, 0.01],
        radius: 0.01,
    };
    let v3 = [0.0; 3];
    let mut d = 0.0;
    let mut n = 0usize;
    let mut u = 0u32;
    let mut h = 0u64;
    let mut buf = [0.0f64; 64];
    let mut ids = [0u32; 16];
    let mut bytes = [0u8; 64];
    let mut chars = [0 as std::ffi::c_char; 16];
    let mut m = unsafe { std::mem::zeroed::<ShearcellMeasurement>() };
    let mut info = unsafe { std::mem::zeroed::<ShearcellCellInfo>() };
    let mut ps = unsafe { std::mem::zeroed::<ShearcellProtocolState>() };
    let mut ws = unsafe { std::mem::zeroed::<ShearcellWallState>() };
    let mut r = region;
    let mut l9 = [0.0; 9];
    let mut count = 16usize;
    let poly = polyhedron_def();
    let host = ShearcellParallelFor {
        run: Some(host_in_order),
        threads: 2,
        user: null_mut(),
    };
    let mut shape_info = unsafe { std::mem::zeroed::<ShearcellShapeInfo>() };
    unsafe {
        vec![
            ("shearcell_cell_destroy", shearcell_cell_destroy(cell)),
            (
                "shearcell_cell_last_error",
                shearcell_cell_last_error(cell, chars.as_mut_ptr(), 16, &mut n),
            ),
            (
                "shearcell_cell_add_sphere",
                shearcell_cell_add_sphere(cell, &sphere, &mut n),
            ),
            (
                "shearcell_cell_set_particle_velocity",
                shearcell_cell_set_particle_velocity(cell, 0, v3.as_ptr(), v3.as_ptr()),
            ),
            (
                "shearcell_cell_protocol_start",
                shearcell_cell_protocol_start(cell, &p),
            ),
            (
                "shearcell_cell_protocol_step",
                shearcell_cell_protocol_step(cell, 1, &mut n),
            ),
            (
                "shearcell_cell_protocol_state",
                shearcell_cell_protocol_state(cell, &mut ps),
            ),
            (
                "shearcell_cell_protocol_record_k0",
                shearcell_cell_protocol_record_k0(cell, 0.5),
            ),
            ("shearcell_cell_step", shearcell_cell_step(cell, 1, &mut n)),
            (
                "shearcell_cell_set_wall_velocity",
                shearcell_cell_set_wall_velocity(cell, 0, v3.as_ptr()),
            ),
            (
                "shearcell_cell_set_wall_load",
                shearcell_cell_set_wall_load(cell, 0, 1.0, 1.0),
            ),
            (
                "shearcell_cell_set_wall_kinematic",
                shearcell_cell_set_wall_kinematic(cell, 0),
            ),
            (
                "shearcell_cell_set_wall_enabled",
                shearcell_cell_set_wall_enabled(cell, 2, 1),
            ),
            (
                "shearcell_cell_wall_state",
                shearcell_cell_wall_state(cell, 0, &mut ws),
            ),
            ("shearcell_cell_law", shearcell_cell_law(cell, &mut law)),
            ("shearcell_cell_set_law", shearcell_cell_set_law(cell, &law)),
            (
                "shearcell_cell_set_friction",
                shearcell_cell_set_friction(cell, 0.5, 0.5, 0.5),
            ),
            (
                "shearcell_cell_time_step",
                shearcell_cell_time_step(cell, &mut d),
            ),
            (
                "shearcell_cell_stable_time_step",
                shearcell_cell_stable_time_step(cell, &mut d),
            ),
            (
                "shearcell_cell_set_time_step",
                shearcell_cell_set_time_step(cell, 1e-6),
            ),
            (
                "shearcell_cell_set_gravity",
                shearcell_cell_set_gravity(cell, v3.as_ptr()),
            ),
            ("shearcell_cell_info", shearcell_cell_info(cell, &mut info)),
            (
                "shearcell_cell_central_region",
                shearcell_cell_central_region(cell, 0.8, &mut r),
            ),
            (
                "shearcell_cell_measure",
                shearcell_cell_measure(cell, &region, &mut m),
            ),
            (
                "shearcell_cell_measure_central",
                shearcell_cell_measure_central(cell, 0.8, &mut m),
            ),
            (
                "shearcell_cell_measure_cell",
                shearcell_cell_measure_cell(cell, &mut m),
            ),
            (
                "shearcell_cell_strain_rate_from_displacements",
                shearcell_cell_strain_rate_from_displacements(
                    cell,
                    &region,
                    buf.as_ptr(),
                    0,
                    1.0,
                    l9.as_mut_ptr(),
                    &mut u,
                ),
            ),
            (
                "shearcell_cell_particle_count",
                shearcell_cell_particle_count(cell, &mut n),
            ),
            (
                "shearcell_cell_positions",
                shearcell_cell_positions(cell, buf.as_mut_ptr(), &mut count),
            ),
            (
                "shearcell_cell_velocities",
                shearcell_cell_velocities(cell, buf.as_mut_ptr(), &mut count),
            ),
            (
                "shearcell_cell_angular_velocities",
                shearcell_cell_angular_velocities(cell, buf.as_mut_ptr(), &mut count),
            ),
            (
                "shearcell_cell_orientations",
                shearcell_cell_orientations(cell, buf.as_mut_ptr(), &mut count),
            ),
            (
                "shearcell_cell_radii",
                shearcell_cell_radii(cell, buf.as_mut_ptr(), &mut count),
            ),
            (
                "shearcell_cell_masses",
                shearcell_cell_masses(cell, buf.as_mut_ptr(), &mut count),
            ),
            (
                "shearcell_cell_shape_ids",
                shearcell_cell_shape_ids(cell, ids.as_mut_ptr(), &mut count),
            ),
            (
                "shearcell_cell_impose_velocity_gradient",
                shearcell_cell_impose_velocity_gradient(cell, l9.as_ptr(), 0),
            ),
            (
                "shearcell_cell_release_velocity_gradient",
                shearcell_cell_release_velocity_gradient(cell),
            ),
            (
                "shearcell_cell_velocity_gradient",
                shearcell_cell_velocity_gradient(cell, l9.as_mut_ptr(), &mut u),
            ),
            (
                "shearcell_cell_apply_strain_increment",
                shearcell_cell_apply_strain_increment(cell, l9.as_ptr(), 1, 0, &mut m),
            ),
            (
                "shearcell_cell_snapshot_size",
                shearcell_cell_snapshot_size(cell, &mut n),
            ),
            (
                "shearcell_cell_write_snapshot",
                shearcell_cell_write_snapshot(cell, bytes.as_mut_ptr(), 64, &mut n),
            ),
            (
                "shearcell_cell_restore_snapshot",
                shearcell_cell_restore_snapshot(cell, bytes.as_ptr(), 64),
            ),
            (
                "shearcell_cell_state_hash",
                shearcell_cell_state_hash(cell, &mut h),
            ),
            (
                "shearcell_cell_step_parallel",
                shearcell_cell_step_parallel(cell, 1, &host, &mut n),
            ),
            (
                "shearcell_cell_protocol_step_parallel",
                shearcell_cell_protocol_step_parallel(cell, 1, &host, &mut n),
            ),
            (
                "shearcell_cell_set_threads",
                shearcell_cell_set_threads(cell, 2),
            ),
            (
                "shearcell_cell_threads",
                shearcell_cell_threads(cell, &mut n),
            ),
            (
                "shearcell_cell_principal_inertias",
                shearcell_cell_principal_inertias(cell, buf.as_mut_ptr(), &mut count),
            ),
            (
                "shearcell_cell_add_regular_shape",
                shearcell_cell_add_regular_shape(cell, 0, 1e-3, 1e-4, &mut u),
            ),
            (
                "shearcell_cell_add_convex_shape",
                shearcell_cell_add_convex_shape(cell, buf.as_ptr(), 4, 1e-4, &mut u, null_mut()),
            ),
            (
                "shearcell_cell_add_polyhedron",
                shearcell_cell_add_polyhedron(cell, &poly, &mut n),
            ),
            (
                "shearcell_cell_shape_info",
                shearcell_cell_shape_info(cell, 1, &mut shape_info),
            ),
            (
                "shearcell_cell_shape_vertices",
                shearcell_cell_shape_vertices(cell, 1, buf.as_mut_ptr(), &mut count),
            ),
        ]
    }
}

#[test]
fn every_handle_function_refuses_a_null_or_misaligned_handle() {
    let results = call_all_with_handle(null_mut());
    for (name, s) in &results {
        assert_eq!(*s, S::NullPointer, "{name}(NULL)");
    }
    // 4 is not aligned for the handle (it holds 8-byte fields); it is never dereferenced.
    for (name, s) in call_all_with_handle(std::ptr::without_provenance_mut::<ShearcellCell>(4)) {
        assert_eq!(s, S::Misaligned, "{name}(misaligned)");
    }
    // Every function of the header that takes a handle is in the list above.
    let header = include_str!("../../include/shearcell.h");
    let listed: Vec<&str> = results.iter().map(|(n, _)| *n).collect();
    for line in header.lines() {
        let Some(start) = line.find("shearcell_cell_") else {
            continue;
        };
        if !(line.starts_with("ShearcellStatus ") && line.contains('(')) {
            continue;
        }
        let name = &line[start..line.find('(').unwrap()];
        if name.starts_with("shearcell_cell_create") || name == "shearcell_cell_def_default" {
            continue;
        }
        assert!(
            listed.contains(&name),
            "{name} is not checked with a NULL handle"
        );
    }
}

#[test]
fn every_exported_function_is_exercised_by_this_file() {
    let header = include_str!("../../include/shearcell.h");
    let this = include_str!("boundary.rs");
    for line in header.lines() {
        let Some(start) = line.find("shearcell_") else {
            continue;
        };
        if !(line.starts_with("ShearcellStatus ") || line.starts_with("const char *")) {
            continue;
        }
        let name = &line[start..line.find('(').unwrap()];
        // Uses of the name as a whole word (a call, or a function pointer in a table).
        let uses = this
            .match_indices(name)
            .filter(|(i, _)| {
                let next = this[i + name.len()..].chars().next();
                !next.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_')
            })
            .count();
        assert!(uses >= 2, "{name} is used {uses} times here");
    }
}

// ----- per-argument checks -----------------------------------------------------------------

#[test]
fn last_error_reports_sizes_and_truncates_without_changing_the_message() {
    let h = stepped_lattice();
    assert_eq!(last_error(&h), "", "no failure yet");
    assert_eq!(
        unsafe { shearcell_cell_set_time_step(h.ptr(), f64::NAN) },
        S::NotFinite
    );
    let full = last_error(&h);
    assert!(full.starts_with("shearcell_cell_set_time_step: "), "{full}");
    let mut written = 0;
    let mut small = [7 as std::ffi::c_char; 8];
    unsafe {
        assert_eq!(
            shearcell_cell_last_error(h.ptr(), null_mut(), 8, &mut written),
            S::NullPointer
        );
        assert_eq!(
            shearcell_cell_last_error(h.ptr(), small.as_mut_ptr(), 8, null_mut()),
            S::NullPointer
        );
        assert_eq!(
            shearcell_cell_last_error(h.ptr(), small.as_mut_ptr(), 0, &mut written),
            S::BufferTooSmall
        );
        assert_eq!(written, full.len() + 1);
        assert_eq!(small[0], 7, "length 0: nothing written");
        assert_eq!(
            shearcell_cell_last_error(h.ptr(), small.as_mut_ptr(), 8, &mut written),
            S::BufferTooSmall
        );
        assert_eq!(written, full.len() + 1);
        let truncated = CStr::from_ptr(small.as_ptr()).to_str().unwrap();
        assert_eq!(truncated, &full[..7]);
    }
    assert_eq!(
        last_error(&h),
        full,
        "reading the message does not change it"
    );
}

#[test]
fn building_refuses_bad_spheres_and_a_full_cell() {
    let h = lattice(DIMS, None); // capacity exactly N, full
    let good = {
        let mut s = sphere_def();
        s.position = [0.5 * SPACING, 0.5 * SPACING, 1.5 * SPACING];
        s
    };
    let mut index = 99;
    let f = "shearcell_cell_add_sphere";
    refused(&h, S::NullPointer, f, "def is NULL", || unsafe {
        shearcell_cell_add_sphere(h.ptr(), null(), &mut index)
    });
    refused(&h, S::NullPointer, f, "index is NULL", || unsafe {
        shearcell_cell_add_sphere(h.ptr(), &good, null_mut())
    });
    refused(&h, S::CapacityExceeded, f, "particles", || unsafe {
        shearcell_cell_add_sphere(h.ptr(), &good, &mut index)
    });
    assert_eq!(index, 99, "index untouched on failure");
    // Bad values, in a cell with room.
    let h = lattice(
        DIMS,
        Some(ShearcellCapacity {
            particles: N + 1,
            ..capacity(N + 1)
        }),
    );
    type Field = (&'static str, fn(&mut ShearcellSphereDef) -> &mut f64);
    let fields: Vec<Field> = vec![
        ("position", |s| &mut s.position[0]),
        ("position", |s| &mut s.position[2]),
        ("radius", |s| &mut s.radius),
        ("density", |s| &mut s.density),
        ("velocity", |s| &mut s.velocity[1]),
        ("angular velocity", |s| &mut s.angular_velocity[2]),
    ];
    for (name, field) in &fields {
        for (x, want) in BAD_FLOATS {
            let mut s = good;
            *field(&mut s) = x;
            refused(&h, want, f, name, || unsafe {
                shearcell_cell_add_sphere(h.ptr(), &s, &mut index)
            });
        }
    }
    let ranges: Vec<(&str, fn(&mut ShearcellSphereDef))> = vec![
        ("radius", |s| s.radius = -1e-3),
        ("radius", |s| s.radius = 0.0),
        ("density", |s| s.density = -2600.0),
        ("outside the walls", |s| s.position[2] = -1.0),
        ("outside the walls", |s| s.position[1] = 1.0),
    ];
    for (name, change) in ranges {
        let mut s = good;
        change(&mut s);
        refused(&h, S::OutOfRange, f, name, || unsafe {
            shearcell_cell_add_sphere(h.ptr(), &s, &mut index)
        });
    }
    // And the good one still goes in.
    assert_eq!(
        unsafe { shearcell_cell_add_sphere(h.ptr(), &good, &mut index) },
        S::Ok
    );
    assert_eq!(index, N);

    // Particle velocities.
    let f = "shearcell_cell_set_particle_velocity";
    let v = [1.0, 2.0, 3.0];
    refused(&h, S::NullPointer, f, "velocity is NULL", || unsafe {
        shearcell_cell_set_particle_velocity(h.ptr(), 0, null(), v.as_ptr())
    });
    refused(
        &h,
        S::NullPointer,
        f,
        "angular_velocity is NULL",
        || unsafe { shearcell_cell_set_particle_velocity(h.ptr(), 0, v.as_ptr(), null()) },
    );
    for (x, want) in BAD_FLOATS {
        for k in 0..3 {
            let mut bad = v;
            bad[k] = x;
            refused(&h, want, f, "velocity", || unsafe {
                shearcell_cell_set_particle_velocity(h.ptr(), 0, bad.as_ptr(), v.as_ptr())
            });
            refused(&h, want, f, "angular_velocity", || unsafe {
                shearcell_cell_set_particle_velocity(h.ptr(), 0, v.as_ptr(), bad.as_ptr())
            });
        }
    }
    for i in [N + 1, usize::MAX] {
        refused(&h, S::NoSuchObject, f, "particle index", || unsafe {
            shearcell_cell_set_particle_velocity(h.ptr(), i, v.as_ptr(), v.as_ptr())
        });
    }
    assert_eq!(
        unsafe { shearcell_cell_set_particle_velocity(h.ptr(), N, v.as_ptr(), v.as_ptr()) },
        S::Ok
    );
}

#[test]
fn stepping_refuses_bad_counts_unstable_steps_and_missing_protocols() {
    let h = stepped_lattice();
    for f in ["shearcell_cell_step", "shearcell_cell_protocol_step"] {
        for n in [
            0,
            SHEARCELL_MAX_STEPS_PER_CALL + 1,
            usize::MAX,
            -1isize as usize,
        ] {
            let mut done = 77;
            refused(&h, S::OutOfRange, f, "count", || unsafe {
                if f == "shearcell_cell_step" {
                    shearcell_cell_step(h.ptr(), n, &mut done)
                } else {
                    shearcell_cell_protocol_step(h.ptr(), n, &mut done)
                }
            });
            assert_eq!(done, 77, "steps_done untouched when refused up front");
        }
    }
    refused(
        &h,
        S::Misaligned,
        "shearcell_cell_step",
        "steps_done",
        || unsafe { shearcell_cell_step(h.ptr(), 1, std::ptr::without_provenance_mut::<usize>(1)) },
    );
    refused(
        &h,
        S::InvalidState,
        "shearcell_cell_protocol_step",
        "no protocol",
        || unsafe { shearcell_cell_protocol_step(h.ptr(), 1, null_mut()) },
    );
    refused(
        &h,
        S::InvalidState,
        "shearcell_cell_protocol_record_k0",
        "no protocol",
        || unsafe { shearcell_cell_protocol_record_k0(h.ptr(), 0.5) },
    );
    // Unstable: the time step set at the limit, then a lighter particle lowers the limit.
    let h = lattice(
        DIMS,
        Some(ShearcellCapacity {
            particles: N + 1,
            ..capacity(N + 1)
        }),
    );
    let mut limit = 0.0;
    unsafe {
        assert_eq!(shearcell_cell_stable_time_step(h.ptr(), &mut limit), S::Ok);
        assert_eq!(shearcell_cell_set_time_step(h.ptr(), limit), S::Ok);
        let mut small = sphere_def();
        small.radius = 0.5e-3;
        small.position = [0.5 * SPACING, 0.5 * SPACING, 1.0 * SPACING];
        let mut i = 0;
        assert_eq!(shearcell_cell_add_sphere(h.ptr(), &small, &mut i), S::Ok);
    }
    let mut done = 77;
    refused(
        &h,
        S::UnstableTimeStep,
        "shearcell_cell_step",
        "exceeds the stable limit",
        || unsafe { shearcell_cell_step(h.ptr(), 5, &mut done) },
    );
    assert_eq!(done, 0, "steps_done is written on a stepping failure");
    // An empty cell has no time step.
    let def = cell_def(DIMS);
    let cap = capacity(4);
    let mut e = null_mut();
    assert_eq!(
        unsafe { shearcell_cell_create(&def, &cap, &mut e, null_mut()) },
        S::Ok
    );
    let e = Handle(e);
    refused(
        &e,
        S::OutOfRange,
        "shearcell_cell_step",
        "time step",
        || unsafe { shearcell_cell_step(e.ptr(), 1, null_mut()) },
    );
    let s = sample(8);
    let p = protocol(&s);
    refused(
        &e,
        S::InvalidState,
        "shearcell_cell_protocol_start",
        "particles",
        || unsafe { shearcell_cell_protocol_start(e.ptr(), &p) },
    );
}

#[test]
fn a_failure_part_way_through_a_run_reports_the_steps_done() {
    // No room for neighbour pairs: the first step's neighbour build fails.
    let cap = ShearcellCapacity {
        sphere_pairs: 0,
        ..capacity(N)
    };
    let h = lattice(DIMS, Some(cap));
    let mut done = 77;
    let s = unsafe { shearcell_cell_step(h.ptr(), 10, &mut done) };
    assert_eq!(s, S::CapacityExceeded);
    assert_eq!(done, 0);
    let msg = last_error(&h);
    assert!(msg.contains("after 0 of 10 steps"), "{msg}");
}

#[test]
fn walls_law_and_time_step_refuse_bad_values() {
    let h = stepped_lattice();
    let v = [0.1, 0.0, 0.0];
    for wall in [4, 5, u32::MAX] {
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_wall_velocity",
            "wall",
            || unsafe { shearcell_cell_set_wall_velocity(h.ptr(), wall, v.as_ptr()) },
        );
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_wall_load",
            "wall",
            || unsafe { shearcell_cell_set_wall_load(h.ptr(), wall, 1.0, 1.0) },
        );
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_wall_kinematic",
            "wall",
            || unsafe { shearcell_cell_set_wall_kinematic(h.ptr(), wall) },
        );
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_wall_enabled",
            "wall",
            || unsafe { shearcell_cell_set_wall_enabled(h.ptr(), wall, 1) },
        );
        let mut ws = unsafe { std::mem::zeroed::<ShearcellWallState>() };
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_wall_state",
            "wall",
            || unsafe { shearcell_cell_wall_state(h.ptr(), wall, &mut ws) },
        );
    }
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_wall_state",
        "out is NULL",
        || unsafe { shearcell_cell_wall_state(h.ptr(), 0, null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_set_wall_velocity",
        "velocity is NULL",
        || unsafe { shearcell_cell_set_wall_velocity(h.ptr(), 1, null()) },
    );
    for (x, want) in BAD_FLOATS {
        for k in 0..3 {
            let mut bad = v;
            bad[k] = x;
            refused(
                &h,
                want,
                "shearcell_cell_set_wall_velocity",
                "velocity",
                || unsafe { shearcell_cell_set_wall_velocity(h.ptr(), 1, bad.as_ptr()) },
            );
        }
        refused(
            &h,
            want,
            "shearcell_cell_set_wall_load",
            "mass",
            || unsafe { shearcell_cell_set_wall_load(h.ptr(), 0, x, 1.0) },
        );
        refused(
            &h,
            want,
            "shearcell_cell_set_wall_load",
            "load",
            || unsafe { shearcell_cell_set_wall_load(h.ptr(), 0, 1.0, x) },
        );
        refused(
            &h,
            want,
            "shearcell_cell_set_time_step",
            "time step",
            || unsafe { shearcell_cell_set_time_step(h.ptr(), x) },
        );
        refused(
            &h,
            want,
            "shearcell_cell_protocol_record_k0",
            "k0",
            || unsafe { shearcell_cell_protocol_record_k0(h.ptr(), x) },
        );
        for k in 0..3 {
            let mut g = [0.0; 3];
            g[k] = x;
            refused(
                &h,
                want,
                "shearcell_cell_set_gravity",
                "gravity",
                || unsafe { shearcell_cell_set_gravity(h.ptr(), g.as_ptr()) },
            );
        }
        refused(
            &h,
            want,
            "shearcell_cell_set_friction",
            "particle",
            || unsafe { shearcell_cell_set_friction(h.ptr(), x, 0.5, 0.5) },
        );
        refused(
            &h,
            want,
            "shearcell_cell_set_friction",
            "side_wall",
            || unsafe { shearcell_cell_set_friction(h.ptr(), 0.5, 0.5, x) },
        );
    }
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_set_gravity",
        "gravity is NULL",
        || unsafe { shearcell_cell_set_gravity(h.ptr(), null()) },
    );
    for mass in [0.0, -1.0] {
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_wall_load",
            "wall mass",
            || unsafe { shearcell_cell_set_wall_load(h.ptr(), 0, mass, 1.0) },
        );
    }
    refused(
        &h,
        S::OutOfRange,
        "shearcell_cell_set_wall_enabled",
        "enabled",
        || unsafe { shearcell_cell_set_wall_enabled(h.ptr(), 2, 2) },
    );
    refused(
        &h,
        S::InvalidState,
        "shearcell_cell_set_wall_enabled",
        "cannot be disabled",
        || unsafe { shearcell_cell_set_wall_enabled(h.ptr(), ShearcellWall::Top as u32, 0) },
    );
    for dt in [0.0, -1e-6] {
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_set_time_step",
            "time step",
            || unsafe { shearcell_cell_set_time_step(h.ptr(), dt) },
        );
    }
    refused(
        &h,
        S::UnstableTimeStep,
        "shearcell_cell_set_time_step",
        "exceeds the stable limit",
        || unsafe { shearcell_cell_set_time_step(h.ptr(), 1.0) },
    );
    refused(
        &h,
        S::OutOfRange,
        "shearcell_cell_set_friction",
        "wall_friction",
        || unsafe { shearcell_cell_set_friction(h.ptr(), 0.5, -0.5, 0.5) },
    );
    for f in [
        "shearcell_cell_time_step",
        "shearcell_cell_stable_time_step",
    ] {
        refused(&h, S::NullPointer, f, "out is NULL", || unsafe {
            if f == "shearcell_cell_time_step" {
                shearcell_cell_time_step(h.ptr(), null_mut())
            } else {
                shearcell_cell_stable_time_step(h.ptr(), null_mut())
            }
        });
    }
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_law",
        "out is NULL",
        || unsafe { shearcell_cell_law(h.ptr(), null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_set_law",
        "law is NULL",
        || unsafe { shearcell_cell_set_law(h.ptr(), null()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_info",
        "out is NULL",
        || unsafe { shearcell_cell_info(h.ptr(), null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_protocol_state",
        "out is NULL",
        || unsafe { shearcell_cell_protocol_state(h.ptr(), null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_protocol_start",
        "protocol is NULL",
        || unsafe { shearcell_cell_protocol_start(h.ptr(), null()) },
    );
    let mut law = unsafe { std::mem::zeroed::<ShearcellContactLaw>() };
    assert_eq!(unsafe { shearcell_cell_law(h.ptr(), &mut law) }, S::Ok);
    for (name, field) in law_fields() {
        for (x, want) in BAD_FLOATS {
            let mut l = law;
            *field(&mut l) = x;
            refused(&h, want, "shearcell_cell_set_law", name, || unsafe {
                shearcell_cell_set_law(h.ptr(), &l)
            });
        }
    }
    let mut l = law;
    l.damping_kind = 5;
    refused(
        &h,
        S::OutOfRange,
        "shearcell_cell_set_law",
        "damping_kind",
        || unsafe { shearcell_cell_set_law(h.ptr(), &l) },
    );
    let mut l = law;
    l.clip_normal_force = 2;
    refused(
        &h,
        S::OutOfRange,
        "shearcell_cell_set_law",
        "clip_normal_force",
        || unsafe { shearcell_cell_set_law(h.ptr(), &l) },
    );
    let s = sample(8);
    let mut p = protocol(&s);
    p.shear_rate = f64::NAN;
    refused(
        &h,
        S::NotFinite,
        "shearcell_cell_protocol_start",
        "shear_rate",
        || unsafe { shearcell_cell_protocol_start(h.ptr(), &p) },
    );
}

#[test]
fn measurements_refuse_bad_regions_and_outputs() {
    let h = stepped_lattice();
    let mut m = unsafe { std::mem::zeroed::<ShearcellMeasurement>() };
    let mut r = ShearcellRegion {
        center: [0.0; 3],
        radius: 0.0,
    };
    let good = ShearcellRegion {
        center: [SPACING, SPACING, SPACING],
        radius: SPACING,
    };
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_measure",
        "region is NULL",
        || unsafe { shearcell_cell_measure(h.ptr(), null(), &mut m) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_measure",
        "out is NULL",
        || unsafe { shearcell_cell_measure(h.ptr(), &good, null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_measure_cell",
        "out is NULL",
        || unsafe { shearcell_cell_measure_cell(h.ptr(), null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_measure_central",
        "out is NULL",
        || unsafe { shearcell_cell_measure_central(h.ptr(), 0.8, null_mut()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_central_region",
        "out is NULL",
        || unsafe { shearcell_cell_central_region(h.ptr(), 0.8, null_mut()) },
    );
    for (x, want) in BAD_FLOATS {
        for k in 0..3 {
            let mut bad = good;
            bad.center[k] = x;
            refused(
                &h,
                want,
                "shearcell_cell_measure",
                "region.center",
                || unsafe { shearcell_cell_measure(h.ptr(), &bad, &mut m) },
            );
        }
        let mut bad = good;
        bad.radius = x;
        refused(
            &h,
            want,
            "shearcell_cell_measure",
            "region.radius",
            || unsafe { shearcell_cell_measure(h.ptr(), &bad, &mut m) },
        );
        refused(
            &h,
            want,
            "shearcell_cell_measure_central",
            "fraction",
            || unsafe { shearcell_cell_measure_central(h.ptr(), x, &mut m) },
        );
        refused(
            &h,
            want,
            "shearcell_cell_central_region",
            "fraction",
            || unsafe { shearcell_cell_central_region(h.ptr(), x, &mut r) },
        );
    }
    for radius in [0.0, -1.0] {
        let mut bad = good;
        bad.radius = radius;
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_measure",
            "region radius",
            || unsafe { shearcell_cell_measure(h.ptr(), &bad, &mut m) },
        );
        refused(
            &h,
            S::OutOfRange,
            "shearcell_cell_measure_central",
            "fraction",
            || unsafe { shearcell_cell_measure_central(h.ptr(), radius, &mut m) },
        );
    }
    // Strain rate from displacements.
    let f = "shearcell_cell_strain_rate_from_displacements";
    let mut n = 0;
    assert_eq!(
        unsafe { shearcell_cell_particle_count(h.ptr(), &mut n) },
        S::Ok
    );
    let mut before = vec![0.0; 3 * n];
    let mut count = n;
    assert_eq!(
        unsafe { shearcell_cell_positions(h.ptr(), before.as_mut_ptr(), &mut count) },
        S::Ok
    );
    let mut out = [0.0; 9];
    let mut valid = 9;
    refused(&h, S::NullPointer, f, "region is NULL", || unsafe {
        shearcell_cell_strain_rate_from_displacements(
            h.ptr(),
            null(),
            before.as_ptr(),
            n,
            1.0,
            out.as_mut_ptr(),
            &mut valid,
        )
    });
    refused(&h, S::NullPointer, f, "before is NULL", || unsafe {
        shearcell_cell_strain_rate_from_displacements(
            h.ptr(),
            &good,
            null(),
            n,
            1.0,
            out.as_mut_ptr(),
            &mut valid,
        )
    });
    refused(&h, S::NullPointer, f, "out is NULL", || unsafe {
        shearcell_cell_strain_rate_from_displacements(
            h.ptr(),
            &good,
            before.as_ptr(),
            n,
            1.0,
            null_mut(),
            &mut valid,
        )
    });
    refused(&h, S::NullPointer, f, "valid is NULL", || unsafe {
        shearcell_cell_strain_rate_from_displacements(
            h.ptr(),
            &good,
            before.as_ptr(),
            n,
            1.0,
            out.as_mut_ptr(),
            null_mut(),
        )
    });
    for wrong in [0, n - 1, n + 1, usize::MAX] {
        refused(&h, S::WrongBufferSize, f, "particles", || unsafe {
            shearcell_cell_strain_rate_from_displacements(
                h.ptr(),
                &good,
                before.as_ptr(),
                wrong,
                1.0,
                out.as_mut_ptr(),
                &mut valid,
            )
        });
    }
    for (x, want) in BAD_FLOATS {
        refused(&h, want, f, "interval", || unsafe {
            shearcell_cell_strain_rate_from_displacements(
                h.ptr(),
                &good,
                before.as_ptr(),
                n,
                x,
                out.as_mut_ptr(),
                &mut valid,
            )
        });
        let mut bad = before.clone();
        bad[4] = x;
        refused(&h, want, f, "before[4]", || unsafe {
            shearcell_cell_strain_rate_from_displacements(
                h.ptr(),
                &good,
                bad.as_ptr(),
                n,
                1.0,
                out.as_mut_ptr(),
                &mut valid,
            )
        });
    }
    for interval in [0.0, -1.0] {
        refused(&h, S::OutOfRange, f, "interval", || unsafe {
            shearcell_cell_strain_rate_from_displacements(
                h.ptr(),
                &good,
                before.as_ptr(),
                n,
                interval,
                out.as_mut_ptr(),
                &mut valid,
            )
        });
    }
    assert_eq!(valid, 9, "outputs untouched by refused calls");
    // And a good call: 16 particles, not coplanar: a defined fit.
    let status = unsafe {
        shearcell_cell_strain_rate_from_displacements(
            h.ptr(),
            &good,
            before.as_ptr(),
            n,
            1.0,
            out.as_mut_ptr(),
            &mut valid,
        )
    };
    assert_eq!(status, S::Ok);
    assert_eq!(valid, 1);
    assert!(
        out.iter().all(|x| *x == 0.0),
        "no displacement: zero rate {out:?}"
    );
}

#[test]
fn particle_buffers_report_the_needed_count_and_stay_untouched_when_too_small() {
    let h = stepped_lattice();
    let mut n = 0;
    assert_eq!(
        unsafe { shearcell_cell_particle_count(h.ptr(), &mut n) },
        S::Ok
    );
    assert_eq!(n, N);
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_particle_count",
        "out is NULL",
        || unsafe { shearcell_cell_particle_count(h.ptr(), null_mut()) },
    );
    type Getter = unsafe extern "C" fn(*const ShearcellCell, *mut f64, *mut usize) -> S;
    let getters: [(&str, Getter, usize); 6] = [
        ("shearcell_cell_positions", shearcell_cell_positions, 3),
        ("shearcell_cell_velocities", shearcell_cell_velocities, 3),
        (
            "shearcell_cell_angular_velocities",
            shearcell_cell_angular_velocities,
            3,
        ),
        (
            "shearcell_cell_orientations",
            shearcell_cell_orientations,
            4,
        ),
        ("shearcell_cell_radii", shearcell_cell_radii, 1),
        ("shearcell_cell_masses", shearcell_cell_masses, 1),
    ];
    for (name, get, width) in getters {
        let mut buf = vec![-7.0; width * n];
        let mut count = n;
        refused(&h, S::NullPointer, name, "out is NULL", || unsafe {
            get(h.ptr(), null_mut(), &mut count)
        });
        refused(&h, S::NullPointer, name, "count is NULL", || unsafe {
            get(h.ptr(), buf.as_mut_ptr(), null_mut())
        });
        for small in [0, n - 1] {
            let mut count = small;
            refused(&h, S::BufferTooSmall, name, "holds", || unsafe {
                get(h.ptr(), buf.as_mut_ptr(), &mut count)
            });
            assert_eq!(count, n, "{name}: the needed count");
            assert!(buf.iter().all(|x| *x == -7.0), "{name}: buffer untouched");
        }
        // A larger buffer: exactly n particles written, the rest untouched.
        let mut big = vec![-7.0; width * (n + 2)];
        let mut count = n + 2;
        assert_eq!(unsafe { get(h.ptr(), big.as_mut_ptr(), &mut count) }, S::Ok);
        assert_eq!(count, n);
        assert!(
            big[..width * n]
                .iter()
                .all(|x| x.is_finite() && *x != -7.0 || *x == 0.0)
        );
        assert!(
            big[width * n..].iter().all(|x| *x == -7.0),
            "{name}: only n written"
        );
    }
    let mut ids = [9u32; N];
    let mut count = 4;
    refused(
        &h,
        S::BufferTooSmall,
        "shearcell_cell_shape_ids",
        "holds",
        || unsafe { shearcell_cell_shape_ids(h.ptr(), ids.as_mut_ptr(), &mut count) },
    );
    assert_eq!(count, N);
    let mut count = N;
    assert_eq!(
        unsafe { shearcell_cell_shape_ids(h.ptr(), ids.as_mut_ptr(), &mut count) },
        S::Ok
    );
    assert_eq!(ids, [SHEARCELL_SHAPE_SPHERE; N]);
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_shape_ids",
        "out is NULL",
        || unsafe { shearcell_cell_shape_ids(h.ptr(), null_mut(), &mut count) },
    );
    // Values: wrapped positions inside the cell, unit quaternions, the lattice radii.
    let mut pos = vec![0.0; 3 * n];
    let mut q = vec![0.0; 4 * n];
    let mut radii = vec![0.0; n];
    let mut count = n;
    unsafe {
        assert_eq!(
            shearcell_cell_positions(h.ptr(), pos.as_mut_ptr(), &mut count),
            S::Ok
        );
        assert_eq!(
            shearcell_cell_orientations(h.ptr(), q.as_mut_ptr(), &mut count),
            S::Ok
        );
        assert_eq!(
            shearcell_cell_radii(h.ptr(), radii.as_mut_ptr(), &mut count),
            S::Ok
        );
    }
    for p in pos.chunks(3) {
        assert!((0.0..4.0 * SPACING).contains(&p[0]), "wrapped x {p:?}");
    }
    for qi in q.chunks(4) {
        let norm: f64 = qi.iter().map(|x| x * x).sum();
        assert!((norm - 1.0).abs() < 1e-12, "unit quaternion {qi:?}");
    }
    assert!(radii.iter().all(|r| *r == RADIUS));
}

#[test]
fn rve_controls_refuse_bad_gradients_and_roll_back_a_failed_increment() {
    let h = stepped_lattice();
    let mut l = [0.0; 9];
    l[2] = 0.1;
    let mut m = unsafe { std::mem::zeroed::<ShearcellMeasurement>() };
    let f = "shearcell_cell_impose_velocity_gradient";
    refused(&h, S::NullPointer, f, "l is NULL", || unsafe {
        shearcell_cell_impose_velocity_gradient(h.ptr(), null(), 0)
    });
    refused(&h, S::OutOfRange, f, "affine", || unsafe {
        shearcell_cell_impose_velocity_gradient(h.ptr(), l.as_ptr(), 2)
    });
    for k in [3, 6] {
        let mut bad = l;
        bad[k] = 0.1;
        refused(&h, S::OutOfRange, f, "dv_y/dx", || unsafe {
            shearcell_cell_impose_velocity_gradient(h.ptr(), bad.as_ptr(), 0)
        });
    }
    let g = "shearcell_cell_apply_strain_increment";
    refused(&h, S::NullPointer, g, "dh is NULL", || unsafe {
        shearcell_cell_apply_strain_increment(h.ptr(), null(), 5, 0, &mut m)
    });
    refused(&h, S::NullPointer, g, "out is NULL", || unsafe {
        shearcell_cell_apply_strain_increment(h.ptr(), l.as_ptr(), 5, 0, null_mut())
    });
    refused(&h, S::OutOfRange, g, "affine", || unsafe {
        shearcell_cell_apply_strain_increment(h.ptr(), l.as_ptr(), 5, 3, &mut m)
    });
    for n in [0, SHEARCELL_MAX_STEPS_PER_CALL + 1, usize::MAX] {
        refused(&h, S::OutOfRange, g, "steps", || unsafe {
            shearcell_cell_apply_strain_increment(h.ptr(), l.as_ptr(), n, 0, &mut m)
        });
    }
    for (x, want) in BAD_FLOATS {
        for k in 0..9 {
            let mut bad = l;
            bad[k] = x;
            refused(&h, want, f, &format!("l[{k}]"), || unsafe {
                shearcell_cell_impose_velocity_gradient(h.ptr(), bad.as_ptr(), 0)
            });
            refused(&h, want, g, &format!("dh[{k}]"), || unsafe {
                shearcell_cell_apply_strain_increment(h.ptr(), bad.as_ptr(), 5, 0, &mut m)
            });
        }
    }
    // Finite dh whose rate overflows.
    let mut huge = [0.0; 9];
    huge[2] = 1e308;
    refused(&h, S::NotFinite, g, "not finite", || unsafe {
        shearcell_cell_apply_strain_increment(h.ptr(), huge.as_ptr(), 5, 0, &mut m)
    });
    // The kernel refuses dv_y/dx after the rollback snapshot was taken: rolled back.
    let mut bad = l;
    bad[3] = 1e-3;
    refused(
        &h,
        S::OutOfRange,
        g,
        "restored to its state before the call",
        || unsafe { shearcell_cell_apply_strain_increment(h.ptr(), bad.as_ptr(), 5, 0, &mut m) },
    );
    let mut out = [0.0; 9];
    let mut active = 0;
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_velocity_gradient",
        "out is NULL",
        || unsafe { shearcell_cell_velocity_gradient(h.ptr(), null_mut(), &mut active) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_velocity_gradient",
        "active is NULL",
        || unsafe { shearcell_cell_velocity_gradient(h.ptr(), out.as_mut_ptr(), null_mut()) },
    );

    // A failure during the steps (the neighbour list overflows at the first build) is rolled
    // back: the state is the one before the call, bit for bit.
    let cap = ShearcellCapacity {
        sphere_pairs: 0,
        ..capacity(N)
    };
    let tight = lattice(DIMS, Some(cap));
    let mut dt = 0.0;
    assert_eq!(
        unsafe { shearcell_cell_time_step(tight.ptr(), &mut dt) },
        S::Ok
    );
    refused(&tight, S::CapacityExceeded, g, "restored", || unsafe {
        shearcell_cell_apply_strain_increment(tight.ptr(), l.as_ptr(), 3, 1, &mut m)
    });

    // The good path: the gradient is imposed, reported, and released.
    let steps = if cfg!(miri) { 2 } else { 20 };
    assert_eq!(
        unsafe { shearcell_cell_apply_strain_increment(h.ptr(), l.as_ptr(), steps, 1, &mut m) },
        S::Ok
    );
    assert!(m.stress.iter().all(|x| x.is_finite()));
    unsafe {
        assert_eq!(
            shearcell_cell_velocity_gradient(h.ptr(), out.as_mut_ptr(), &mut active),
            S::Ok
        );
        assert_eq!(active, 1);
        let mut dt = 0.0;
        shearcell_cell_time_step(h.ptr(), &mut dt);
        assert_eq!(out[2], l[2] / (steps as f64 * dt), "L = dh / (steps dt)");
        assert_eq!(out[0], 0.0);
        // A protocol step is refused while a gradient is imposed (this cell has none anyway).
        assert_eq!(shearcell_cell_release_velocity_gradient(h.ptr()), S::Ok);
        assert_eq!(
            shearcell_cell_velocity_gradient(h.ptr(), out.as_mut_ptr(), &mut active),
            S::Ok
        );
        assert_eq!(active, 0);
        assert_eq!(out, [0.0; 9]);
    }
}

#[test]
fn snapshots_refuse_small_buffers_and_bad_bytes_without_changing_the_state() {
    let h = scenario();
    let mut size = 0;
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_snapshot_size",
        "out is NULL",
        || unsafe { shearcell_cell_snapshot_size(h.ptr(), null_mut()) },
    );
    assert_eq!(
        unsafe { shearcell_cell_snapshot_size(h.ptr(), &mut size) },
        S::Ok
    );
    let mut buf = vec![0xAAu8; size];
    let mut written = 0;
    let w = "shearcell_cell_write_snapshot";
    refused(&h, S::NullPointer, w, "buffer is NULL", || unsafe {
        shearcell_cell_write_snapshot(h.ptr(), null_mut(), size, &mut written)
    });
    refused(&h, S::NullPointer, w, "written is NULL", || unsafe {
        shearcell_cell_write_snapshot(h.ptr(), buf.as_mut_ptr(), size, null_mut())
    });
    for small in [0, 39, size - 1] {
        refused(&h, S::BufferTooSmall, w, "needs", || unsafe {
            shearcell_cell_write_snapshot(h.ptr(), buf.as_mut_ptr(), small, &mut written)
        });
        assert_eq!(written, size, "the size needed");
        assert!(buf.iter().all(|b| *b == 0xAA), "nothing written");
    }
    assert_eq!(
        unsafe { shearcell_cell_write_snapshot(h.ptr(), buf.as_mut_ptr(), size, &mut written) },
        S::Ok
    );
    assert_eq!(written, size);
    // Step on, so that a restore would be visible.
    assert_eq!(
        unsafe { shearcell_cell_protocol_step(h.ptr(), 2, null_mut()) },
        S::Ok
    );
    let r = "shearcell_cell_restore_snapshot";
    refused(&h, S::NullPointer, r, "buffer is NULL", || unsafe {
        shearcell_cell_restore_snapshot(h.ptr(), null(), size)
    });
    let corrupt = |at: usize| {
        let mut b = buf.clone();
        b[at] ^= 0x20;
        b
    };
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (Vec::new(), "shorter than the snapshot header"),
        (buf[..20].to_vec(), "shorter than the snapshot header"),
        (buf[..size - 8].to_vec(), "length does not match"),
        ([buf.clone(), vec![0; 8]].concat(), "length does not match"),
        (corrupt(0), "magic"),
        (corrupt(8), "framing version"),
        (corrupt(13), "flags"),
        (corrupt(33), "reserved"),
        (corrupt(40), "magic"), // the kernel's own magic
        (corrupt(size / 2 + 40), "checksum"),
        (corrupt(size - 1), "checksum"),
    ];
    for (bytes, needle) in &cases {
        refused(&h, S::BadSnapshot, r, needle, || unsafe {
            shearcell_cell_restore_snapshot(h.ptr(), bytes.as_ptr(), bytes.len())
        });
    }
    // A different protocol-run fingerprint: this handle has never been in that state.
    let other_print = corrupt(17);
    refused(&h, S::InvalidState, r, "protocol-run state", || unsafe {
        shearcell_cell_restore_snapshot(h.ptr(), other_print.as_ptr(), other_print.len())
    });
    // A snapshot without a protocol into a cell that is too small.
    let small = lattice([1, 1, 1], None);
    let plain = snapshot(&stepped_lattice());
    refused(
        &small,
        S::CapacityExceeded,
        r,
        "to restore the snapshot",
        || unsafe { shearcell_cell_restore_snapshot(small.ptr(), plain.as_ptr(), plain.len()) },
    );
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_state_hash",
        "out is NULL",
        || unsafe { shearcell_cell_state_hash(h.ptr(), null_mut()) },
    );
}

// ----- behaviour that the refusals protect -------------------------------------------------

fn snapshot(h: &Handle) -> Vec<u8> {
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

fn hash(h: &Handle) -> u64 {
    let mut x = 0;
    assert_eq!(unsafe { shearcell_cell_state_hash(h.ptr(), &mut x) }, S::Ok);
    x
}

#[test]
fn a_protocol_rollback_replays_the_same_bits_and_stage() {
    let h = scenario();
    let snap = snapshot(&h);
    let before = state(&h);
    let steps = if cfg!(miri) { 3 } else { 400 };
    assert_eq!(
        unsafe { shearcell_cell_protocol_step(h.ptr(), steps, null_mut()) },
        S::Ok
    );
    let first = state(&h);
    assert_ne!(first, before);
    assert_eq!(
        unsafe { shearcell_cell_restore_snapshot(h.ptr(), snap.as_ptr(), snap.len()) },
        S::Ok
    );
    assert_eq!(state(&h), before, "restored: hash, info and protocol stage");
    assert_eq!(
        unsafe { shearcell_cell_protocol_step(h.ptr(), steps, null_mut()) },
        S::Ok
    );
    assert_eq!(state(&h), first, "the replay is bit-identical");

    // Another handle that ran the same sample and protocol as far can take the snapshot.
    let other = scenario();
    assert_eq!(
        unsafe { shearcell_cell_restore_snapshot(other.ptr(), snap.as_ptr(), snap.len()) },
        S::Ok
    );
    assert_eq!(state(&other), before);
    // A hand-built cell has never been in that protocol state.
    let hand = lattice([5, 2, 2], None);
    let r = "shearcell_cell_restore_snapshot";
    refused(&hand, S::InvalidState, r, "protocol", || unsafe {
        shearcell_cell_restore_snapshot(hand.ptr(), snap.as_ptr(), snap.len())
    });
    // A snapshot without a protocol restores anywhere it fits and leaves no protocol.
    let plain = lattice([4, 1, 1], None);
    assert_eq!(
        unsafe { shearcell_cell_step(plain.ptr(), 2, null_mut()) },
        S::Ok
    );
    let plain_snap = snapshot(&plain);
    assert_eq!(
        unsafe { shearcell_cell_restore_snapshot(h.ptr(), plain_snap.as_ptr(), plain_snap.len()) },
        S::Ok
    );
    assert_eq!(hash(&h), hash(&plain));
    let mut ps = unsafe { std::mem::zeroed::<ShearcellProtocolState>() };
    assert_eq!(
        unsafe { shearcell_cell_protocol_state(h.ptr(), &mut ps) },
        S::Ok
    );
    assert_eq!(ps.active, 0);
    // ... and the protocol state can be restored again afterwards.
    assert_eq!(
        unsafe { shearcell_cell_restore_snapshot(h.ptr(), snap.as_ptr(), snap.len()) },
        S::Ok
    );
    assert_eq!(state(&h), before);
}

#[test]
fn k0_is_recorded_once_and_reported() {
    let h = scenario();
    let mut ps = unsafe { std::mem::zeroed::<ShearcellProtocolState>() };
    unsafe {
        assert_eq!(shearcell_cell_protocol_state(h.ptr(), &mut ps), S::Ok);
        assert_eq!((ps.active, ps.k0_valid), (1, 0));
        assert!(ps.k0.is_nan());
        assert!(ps.wall_mass > 0.0);
        assert_eq!(shearcell_cell_protocol_record_k0(h.ptr(), 0.45), S::Ok);
        assert_eq!(shearcell_cell_protocol_record_k0(h.ptr(), 0.9), S::Ok);
        assert_eq!(shearcell_cell_protocol_state(h.ptr(), &mut ps), S::Ok);
        assert_eq!((ps.k0_valid, ps.k0), (1, 0.45));
    }
}

#[test]
fn undefined_measurements_are_nan_with_validity_flags() {
    let def = cell_def(DIMS);
    let cap = capacity(4);
    let mut e = null_mut();
    assert_eq!(
        unsafe { shearcell_cell_create(&def, &cap, &mut e, null_mut()) },
        S::Ok
    );
    let e = Handle(e);
    let mut m = unsafe { std::mem::zeroed::<ShearcellMeasurement>() };
    assert_eq!(
        unsafe { shearcell_cell_measure_cell(e.ptr(), &mut m) },
        S::Ok
    );
    assert_eq!(m.strain_rate_valid, 0);
    assert!(m.strain_rate.iter().all(|x| x.is_nan()));
    assert_eq!(m.angle_stress_valid, 0);
    assert!(m.angle_stress_deg.is_nan());
    assert_eq!(m.ratios_valid, 0);
    assert!(m.ratio_xx_zz.is_nan() && m.ratio_yy_zz.is_nan() && m.ratio_xz_zz.is_nan());
    assert_eq!(m.inertial_number_valid, 0);
    assert!(m.inertial_number.is_nan());
    assert_eq!(m.particles_in_region, 0);
    let mut info = unsafe { std::mem::zeroed::<ShearcellCellInfo>() };
    assert_eq!(unsafe { shearcell_cell_info(e.ptr(), &mut info) }, S::Ok);
    assert_eq!(info.stable_time_step, f64::INFINITY);
    assert_eq!(info.time_step, 0.0);
    // A loaded cell has defined values.
    let h = scenario();
    assert_eq!(
        unsafe { shearcell_cell_measure_central(h.ptr(), 0.8, &mut m) },
        S::Ok
    );
    assert_eq!(m.ratios_valid as u8, m.ratio_xx_zz.is_finite() as u8);
}

#[test]
fn handles_are_independent_across_threads() {
    let steps = if cfg!(miri) { 2 } else { 300 };
    let run = move || {
        let h = scenario();
        assert_eq!(
            unsafe { shearcell_cell_protocol_step(h.ptr(), steps, null_mut()) },
            S::Ok
        );
        hash(&h)
    };
    let sequential = run();
    let threads: Vec<_> = (0..2).map(|_| std::thread::spawn(run)).collect();
    for t in threads {
        assert_eq!(
            t.join().unwrap(),
            sequential,
            "same scene, same bits, any thread"
        );
    }
}

/// Raw handle that may cross threads (the library serialises access itself).
#[derive(Clone, Copy)]
struct Shared(*mut ShearcellCell);
unsafe impl Send for Shared {}

#[test]
fn concurrent_calls_on_one_handle_are_busy_not_a_data_race() {
    let h = stepped_lattice();
    let shared = Shared(h.ptr());
    let rounds = if cfg!(miri) { 5 } else { 2000 };
    let worker = move || {
        let shared = shared;
        let mut counts = [0usize; 2];
        for _ in 0..rounds {
            let mut x = 0;
            match unsafe { shearcell_cell_state_hash(shared.0, &mut x) } {
                S::Ok => counts[0] += 1,
                S::Busy => counts[1] += 1,
                other => panic!("unexpected {other:?}"),
            }
            let status = unsafe { shearcell_cell_step(shared.0, 1, null_mut()) };
            assert!(matches!(status, S::Ok | S::Busy), "{status:?}");
        }
        counts
    };
    let a = std::thread::spawn(worker);
    let b = std::thread::spawn(worker);
    let (ca, cb) = (a.join().unwrap(), b.join().unwrap());
    assert_eq!(ca[0] + ca[1], rounds);
    assert_eq!(cb[0] + cb[1], rounds);
    // The handle is intact afterwards.
    assert_eq!(
        unsafe { shearcell_cell_step(h.ptr(), 1, null_mut()) },
        S::Ok
    );
}

/// A huge cell (bin counts that would overflow `usize` when multiplied) is refused with a
/// named status, in every build profile; no handle escapes and the library stays usable.
/// (This once panicked on overflow in debug builds and wrapped in release builds; the kernel
/// now checks the product. The guard's conversion of a panic into `SHEARCELL_STATUS_PANIC`
/// is tested in `ffi/src/guard.rs`.)
#[test]
fn a_huge_cell_is_refused_not_overflowed() {
    let mut s = sample(1);
    s.cell_length = 1.0e10;
    let sentinel = std::ptr::dangling_mut::<ShearcellCell>();
    let mut h = sentinel;
    let mut m = ShearcellMessage { text: [0; 256] };
    let status = unsafe { shearcell_cell_create_scenario(&s, null(), &mut h, &mut m) };
    let text = message_text(&m);
    assert_ne!(status, S::Ok, "{text}");
    assert_ne!(status, S::Panic, "{text}");
    assert!(
        text.starts_with("shearcell_cell_create_scenario: "),
        "{text}"
    );
    assert_eq!(h, sentinel, "no handle escapes a refusal");
    let ok = lattice(DIMS, None);
    assert_eq!(
        unsafe { shearcell_cell_step(ok.ptr(), 1, null_mut()) },
        S::Ok
    );
}

// ----- polyhedra ---------------------------------------------------------------------------

/// Core circumradius and rounding of the test tetrahedra (bounding radius 2.3 mm).
const TETRA_CORE: f64 = 2.0e-3;
const ROUNDING: f64 = 0.3e-3;

/// An empty cell of `DIMS` with room for `particles` particles of any shape.
fn mixed_cell(particles: usize) -> Handle {
    let def = cell_def(DIMS);
    let cap = capacity_mixed(particles);
    let mut h = null_mut();
    let mut m = unsafe { std::mem::zeroed::<ShearcellMessage>() };
    let s = unsafe { shearcell_cell_create(&def, &cap, &mut h, &mut m) };
    assert_eq!(s, S::Ok, "{}", message_text(&m));
    Handle(h)
}

/// Two tetrahedra and a sphere in a mixed cell with room for one more particle, stepped.
fn polyhedron_scene() -> (Handle, u32) {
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
    refused(&h, S::NullPointer, f, "out is NULL", || unsafe {
        shearcell_cell_shape_vertices(h.ptr(), id, null_mut(), &mut n)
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

// ----- threads -----------------------------------------------------------------------------

/// A host that runs every item in order on the calling thread.
unsafe extern "C" fn host_in_order(
    _user: *mut std::ffi::c_void,
    count: usize,
    task: ShearcellTaskFn,
    ctx: *mut std::ffi::c_void,
) {
    for k in 0..count {
        unsafe { task(ctx, k) };
    }
}

/// Hosts that break the contract: item 0 never runs / every item twice / an extra index.
unsafe extern "C" fn host_skips_one(
    _user: *mut std::ffi::c_void,
    count: usize,
    task: ShearcellTaskFn,
    ctx: *mut std::ffi::c_void,
) {
    for k in 1..count {
        unsafe { task(ctx, k) };
    }
}

unsafe extern "C" fn host_runs_twice(
    _user: *mut std::ffi::c_void,
    count: usize,
    task: ShearcellTaskFn,
    ctx: *mut std::ffi::c_void,
) {
    for k in (0..count).chain(0..count) {
        unsafe { task(ctx, k) };
    }
}

unsafe extern "C" fn host_overruns(
    _user: *mut std::ffi::c_void,
    count: usize,
    task: ShearcellTaskFn,
    ctx: *mut std::ffi::c_void,
) {
    for k in 0..=count {
        unsafe { task(ctx, k) };
    }
}

#[test]
fn parallel_steps_refuse_bad_callbacks_and_thread_counts() {
    let h = stepped_lattice();
    let good = ShearcellParallelFor {
        run: Some(host_in_order),
        threads: 2,
        user: null_mut(),
    };
    for f in [
        "shearcell_cell_step_parallel",
        "shearcell_cell_protocol_step_parallel",
    ] {
        let call = |count: usize, pool: *const ShearcellParallelFor, done: *mut usize| unsafe {
            if f == "shearcell_cell_step_parallel" {
                shearcell_cell_step_parallel(h.ptr(), count, pool, done)
            } else {
                shearcell_cell_protocol_step_parallel(h.ptr(), count, pool, done)
            }
        };
        let mut done = 77;
        refused(&h, S::NullPointer, f, "pool is NULL", || {
            call(1, null(), &mut done)
        });
        let no_run = ShearcellParallelFor { run: None, ..good };
        refused(&h, S::NullPointer, f, "pool->run is NULL", || {
            call(1, &no_run, &mut done)
        });
        for threads in [0, SHEARCELL_MAX_THREADS + 1, usize::MAX] {
            let bad = ShearcellParallelFor { threads, ..good };
            refused(&h, S::OutOfRange, f, "pool->threads", || {
                call(1, &bad, &mut done)
            });
        }
        for n in [0, SHEARCELL_MAX_STEPS_PER_CALL + 1, -1isize as usize] {
            refused(&h, S::OutOfRange, f, "count", || call(n, &good, &mut done));
        }
        refused(&h, S::Misaligned, f, "steps_done", || {
            call(1, &good, std::ptr::without_provenance_mut::<usize>(1))
        });
        refused(&h, S::Misaligned, f, "pool", || {
            call(
                1,
                std::ptr::without_provenance::<ShearcellParallelFor>(4),
                &mut done,
            )
        });
        assert_eq!(done, 77, "steps_done untouched when refused up front");
    }
    refused(
        &h,
        S::InvalidState,
        "shearcell_cell_protocol_step_parallel",
        "no protocol",
        || unsafe { shearcell_cell_protocol_step_parallel(h.ptr(), 1, &good, null_mut()) },
    );
    // A good host steps like the serial step.
    let twin = stepped_lattice();
    let mut done = 0;
    unsafe {
        assert_eq!(
            shearcell_cell_step_parallel(h.ptr(), 5, &good, &mut done),
            S::Ok
        );
        assert_eq!(done, 5);
        assert_eq!(shearcell_cell_step(twin.ptr(), 5, null_mut()), S::Ok);
    }
    assert_eq!(hash(&h), hash(&twin));

    // The handle's pool.
    let f = "shearcell_cell_set_threads";
    for n in [SHEARCELL_MAX_THREADS + 1, usize::MAX] {
        refused(&h, S::OutOfRange, f, "threads", || unsafe {
            shearcell_cell_set_threads(h.ptr(), n)
        });
    }
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_threads",
        "out is NULL",
        || unsafe { shearcell_cell_threads(h.ptr(), null_mut()) },
    );
    let threads = |h: &Handle| {
        let mut n = 0;
        assert_eq!(unsafe { shearcell_cell_threads(h.ptr(), &mut n) }, S::Ok);
        n
    };
    assert_eq!(threads(&h), 1, "serial by default");
    unsafe {
        assert_eq!(shearcell_cell_set_threads(h.ptr(), 0), S::Ok);
        assert!(threads(&h) >= 1);
        assert_eq!(shearcell_cell_set_threads(h.ptr(), 3), S::Ok);
        assert_eq!(threads(&h), 3);
        assert_eq!(shearcell_cell_step(h.ptr(), 5, null_mut()), S::Ok);
        assert_eq!(shearcell_cell_set_threads(h.ptr(), 1), S::Ok);
        assert_eq!(threads(&h), 1);
        assert_eq!(shearcell_cell_step(twin.ptr(), 5, null_mut()), S::Ok);
    }
    assert_eq!(hash(&h), hash(&twin), "the pool steps like the serial step");
}

#[test]
fn a_host_that_breaks_the_contract_poisons_the_handle_instead_of_corrupting_memory() {
    let cases: [(ShearcellRunFn, &str); 3] = [
        (Some(host_skips_one), "items not run"),
        (Some(host_runs_twice), "an item run twice"),
        (Some(host_overruns), "an index >= count"),
    ];
    for (run, needle) in cases {
        let h = stepped_lattice();
        let pool = ShearcellParallelFor {
            run,
            threads: 2,
            user: null_mut(),
        };
        let mut done = 77;
        let s = unsafe { shearcell_cell_step_parallel(h.ptr(), 3, &pool, &mut done) };
        assert_eq!(s, S::Panic, "{needle}");
        let msg = last_error(&h);
        assert!(
            msg.starts_with("shearcell_cell_step_parallel: panic")
                && msg.contains("broke its contract"),
            "{msg}"
        );
        assert!(msg.contains(needle), "{msg}");
        assert_eq!(
            unsafe { shearcell_cell_step(h.ptr(), 1, null_mut()) },
            S::Poisoned
        );
    }
}

// ----- continuum ---------------------------------------------------------------------------

/// An owned continuum handle, destroyed on drop.
struct Continuum(*mut ShearcellContinuum);

impl Drop for Continuum {
    fn drop(&mut self) {
        assert_eq!(unsafe { shearcell_continuum_destroy(self.0) }, S::Ok);
    }
}

fn continuum_params(case: ShearcellContinuumCase) -> ShearcellContinuumParams {
    let mut p = unsafe { std::mem::zeroed::<ShearcellContinuumParams>() };
    assert_eq!(
        unsafe { shearcell_continuum_params_default(case as u32, &mut p) },
        S::Ok
    );
    p
}

fn continuum_create_status(p: &ShearcellContinuumParams) -> (S, String) {
    let sentinel = std::ptr::dangling_mut::<ShearcellContinuum>();
    let mut h = sentinel;
    let mut m = ShearcellMessage { text: [1; 256] };
    let s = unsafe { shearcell_continuum_create(p, &mut h, &mut m) };
    if s == S::Ok {
        drop(Continuum(h));
    } else {
        assert_eq!(h, sentinel, "out untouched on failure");
    }
    (s, message_text(&m))
}

/// A continuum cell stepped a little.
fn continuum() -> Continuum {
    let p = continuum_params(ShearcellContinuumCase::Dense);
    let mut h = null_mut();
    assert_eq!(
        unsafe { shearcell_continuum_create(&p, &mut h, null_mut()) },
        S::Ok
    );
    let c = Continuum(h);
    let mut done = 0;
    assert_eq!(
        unsafe { shearcell_continuum_step(c.0, 0.01, 3, &mut done) },
        S::Ok
    );
    assert_eq!(done, 3);
    c
}

fn continuum_error(c: &Continuum) -> String {
    let mut buf = vec![0 as std::ffi::c_char; 1024];
    let mut written = 0;
    let s =
        unsafe { shearcell_continuum_last_error(c.0, buf.as_mut_ptr(), buf.len(), &mut written) };
    assert_eq!(s, S::Ok);
    let text = unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_str()
        .unwrap()
        .to_string();
    assert_eq!(written, text.len() + 1);
    text
}

fn continuum_state(c: &Continuum) -> String {
    let mut hash = 0;
    let mut info = unsafe { std::mem::zeroed::<ShearcellContinuumInfo>() };
    unsafe {
        assert_eq!(shearcell_continuum_state_hash(c.0, &mut hash), S::Ok);
        assert_eq!(shearcell_continuum_info(c.0, &mut info), S::Ok);
    }
    format!("{hash:x} {info:?}")
}

/// As [`refused`], for a continuum handle.
fn continuum_refused(c: &Continuum, want: S, func: &str, needle: &str, call: impl FnOnce() -> S) {
    let before = continuum_state(c);
    let got = call();
    assert_eq!(got, want, "{func} ({needle})");
    assert_eq!(
        continuum_state(c),
        before,
        "{func} ({needle}) changed the state"
    );
    let msg = continuum_error(c);
    assert!(msg.starts_with(&format!("{func}: ")), "{func}: {msg:?}");
    assert!(
        msg.contains(needle),
        "{func}: message {msg:?} lacks {needle:?}"
    );
}

#[test]
fn continuum_defaults_and_creation_refuse_bad_input() {
    let mut p = continuum_params(ShearcellContinuumCase::Loose);
    let loose = p;
    unsafe {
        assert_eq!(
            shearcell_continuum_params_default(0, null_mut()),
            S::NullPointer
        );
        for case in [2, 99, u32::MAX] {
            assert_eq!(
                shearcell_continuum_params_default(case, &mut p),
                S::OutOfRange
            );
            assert_eq!(p, loose, "output untouched on failure");
        }
    }
    let dense = continuum_params(ShearcellContinuumCase::Dense);
    assert_eq!((dense.eta0, loose.eta0), (0.494, 0.435));
    assert_eq!((dense.columns, dense.rows, dense.mass_flux), (4, 11, 1));
    let mut h = null_mut();
    let mut m = ShearcellMessage { text: [0; 256] };
    unsafe {
        assert_eq!(
            shearcell_continuum_create(null(), &mut h, &mut m),
            S::NullPointer
        );
        assert!(message_text(&m).contains("params is NULL"));
        assert_eq!(
            shearcell_continuum_create(&dense, null_mut(), &mut m),
            S::NullPointer
        );
        assert!(message_text(&m).contains("out is NULL"));
        assert_eq!(
            shearcell_continuum_create(null(), &mut h, null_mut()),
            S::NullPointer
        );
    }
    assert_eq!(continuum_create_status(&dense), (S::Ok, String::new()));
    type Field = (&'static str, fn(&mut ShearcellContinuumParams) -> &mut f64);
    let fields: Vec<Field> = vec![
        ("cell_size", |p| &mut p.cell_size),
        ("external_load", |p| &mut p.external_load),
        ("shear_rate", |p| &mut p.shear_rate),
        ("shear_start", |p| &mut p.shear_start),
        ("youngs_modulus", |p| &mut p.youngs_modulus),
        ("poisson_ratio", |p| &mut p.poisson_ratio),
        ("cohesion", |p| &mut p.cohesion),
        ("solid_density", |p| &mut p.solid_density),
        ("friction", |p| &mut p.friction),
        ("friction_slope", |p| &mut p.friction_slope),
        ("friction_min", |p| &mut p.friction_min),
        ("friction_max", |p| &mut p.friction_max),
        ("damping_factor", |p| &mut p.damping_factor),
        ("damping_time", |p| &mut p.damping_time),
        ("n_str", |p| &mut p.n_str),
        ("chi_x", |p| &mut p.chi_x),
        ("chi_z", |p| &mut p.chi_z),
        ("eta0", |p| &mut p.eta0),
        ("eta_c", |p| &mut p.eta_c),
        ("k0", |p| &mut p.k0),
        ("initial_sigma_zz", |p| &mut p.initial_sigma_zz),
        ("theta", |p| &mut p.theta),
        ("tolerance", |p| &mut p.tolerance),
    ];
    for (name, field) in &fields {
        for (x, want) in BAD_FLOATS {
            let mut p = dense;
            *field(&mut p) = x;
            let (s, msg) = continuum_create_status(&p);
            assert_eq!(s, want, "{name} = {x}: {msg}");
            assert!(
                msg.starts_with("shearcell_continuum_create: ") && msg.contains(name),
                "{name}: {msg}"
            );
        }
    }
    let cases: Vec<(&str, fn(&mut ShearcellContinuumParams))> = vec![
        ("columns", |p| p.columns = 0),
        ("rows", |p| p.rows = 2),
        ("boundary_rows", |p| p.boundary_rows = 0),
        ("rows", |p| p.boundary_rows = usize::MAX),
        ("mass_flux", |p| p.mass_flux = 2),
        ("theta", |p| p.theta = 0.4),
        ("max_iterations", |p| p.max_iterations = 0),
        ("poisson_ratio", |p| p.poisson_ratio = 0.5),
        ("eta0", |p| p.eta0 = 1.0),
        ("k0", |p| p.k0 = 3.0),
        ("cell_size", |p| p.cell_size = -0.1),
        ("SHEARCELL_MAX_CONTINUUM_CELLS", |p| p.rows = usize::MAX),
        ("SHEARCELL_MAX_CONTINUUM_CELLS", |p| {
            p.columns = 4096;
            p.rows = 4097
        }),
    ];
    for (name, change) in cases {
        let mut p = dense;
        change(&mut p);
        let (s, msg) = continuum_create_status(&p);
        assert_eq!(s, S::OutOfRange, "{name}: {msg}");
        assert!(msg.contains(name), "{name}: {msg}");
    }
}

#[test]
fn continuum_calls_refuse_bad_arguments_without_changing_the_state() {
    let c = continuum();
    let f = "shearcell_continuum_step";
    let mut done = 77;
    for (x, want) in BAD_FLOATS {
        continuum_refused(&c, want, f, "dt", || unsafe {
            shearcell_continuum_step(c.0, x, 1, &mut done)
        });
    }
    for dt in [0.0, -0.01] {
        continuum_refused(&c, S::OutOfRange, f, "dt", || unsafe {
            shearcell_continuum_step(c.0, dt, 1, &mut done)
        });
    }
    for n in [0, SHEARCELL_MAX_STEPS_PER_CALL + 1, -1isize as usize] {
        continuum_refused(&c, S::OutOfRange, f, "count", || unsafe {
            shearcell_continuum_step(c.0, 0.01, n, &mut done)
        });
    }
    continuum_refused(&c, S::Misaligned, f, "steps_done", || unsafe {
        shearcell_continuum_step(c.0, 0.01, 1, std::ptr::without_provenance_mut::<usize>(1))
    });
    assert_eq!(done, 77, "steps_done untouched when refused up front");
    let f = "shearcell_continuum_set_external_load";
    for (x, want) in BAD_FLOATS {
        continuum_refused(&c, want, f, "load", || unsafe {
            shearcell_continuum_set_external_load(c.0, x)
        });
    }
    continuum_refused(&c, S::OutOfRange, f, "external_load", || unsafe {
        shearcell_continuum_set_external_load(c.0, -1.0)
    });
    continuum_refused(
        &c,
        S::NullPointer,
        "shearcell_continuum_measure",
        "out is NULL",
        || unsafe { shearcell_continuum_measure(c.0, null_mut()) },
    );
    continuum_refused(
        &c,
        S::NullPointer,
        "shearcell_continuum_info",
        "out is NULL",
        || unsafe { shearcell_continuum_info(c.0, null_mut()) },
    );
    continuum_refused(
        &c,
        S::NullPointer,
        "shearcell_continuum_state_hash",
        "out is NULL",
        || unsafe { shearcell_continuum_state_hash(c.0, null_mut()) },
    );
    // Profiles.
    let f = "shearcell_continuum_profile";
    let mut rows = [ShearcellContinuumRow::default(); 11];
    let mut n = 11;
    continuum_refused(&c, S::NullPointer, f, "count is NULL", || unsafe {
        shearcell_continuum_profile(c.0, 0, rows.as_mut_ptr(), null_mut())
    });
    continuum_refused(&c, S::NullPointer, f, "out is NULL", || unsafe {
        shearcell_continuum_profile(c.0, 0, null_mut(), &mut n)
    });
    for col in [4, usize::MAX] {
        continuum_refused(&c, S::NoSuchObject, f, "column", || unsafe {
            shearcell_continuum_profile(c.0, col, rows.as_mut_ptr(), &mut n)
        });
    }
    let mut small = 10;
    continuum_refused(&c, S::BufferTooSmall, f, "holds 10 rows", || unsafe {
        shearcell_continuum_profile(c.0, 0, rows.as_mut_ptr(), &mut small)
    });
    assert_eq!(small, 11, "the needed count");
    assert_eq!(rows, [ShearcellContinuumRow::default(); 11], "untouched");
    assert_eq!(
        unsafe { shearcell_continuum_profile(c.0, 3, rows.as_mut_ptr(), &mut n) },
        S::Ok
    );
    assert!(
        rows.iter().all(|r| r.sigma_zz > 0.0 && r.eta > 0.4),
        "{rows:?}"
    );
    assert!((rows[10].z - 1.05).abs() < 1e-12);
    let f = "shearcell_continuum_face_velocities";
    let mut ux = [9.0; 12];
    let mut uz = [9.0; 12];
    let mut faces = 12;
    continuum_refused(&c, S::NullPointer, f, "count is NULL", || unsafe {
        shearcell_continuum_face_velocities(c.0, 0, ux.as_mut_ptr(), uz.as_mut_ptr(), null_mut())
    });
    continuum_refused(&c, S::NullPointer, f, "u_x is NULL", || unsafe {
        shearcell_continuum_face_velocities(c.0, 0, null_mut(), uz.as_mut_ptr(), &mut faces)
    });
    continuum_refused(&c, S::NullPointer, f, "u_z is NULL", || unsafe {
        shearcell_continuum_face_velocities(c.0, 0, ux.as_mut_ptr(), null_mut(), &mut faces)
    });
    continuum_refused(&c, S::NoSuchObject, f, "column", || unsafe {
        shearcell_continuum_face_velocities(c.0, 4, ux.as_mut_ptr(), uz.as_mut_ptr(), &mut faces)
    });
    let mut eleven = 11;
    continuum_refused(&c, S::BufferTooSmall, f, "hold 11 faces", || unsafe {
        shearcell_continuum_face_velocities(c.0, 0, ux.as_mut_ptr(), uz.as_mut_ptr(), &mut eleven)
    });
    assert_eq!(eleven, 12);
    assert_eq!((ux, uz), ([9.0; 12], [9.0; 12]), "untouched");
    assert_eq!(
        unsafe {
            shearcell_continuum_face_velocities(
                c.0,
                0,
                ux.as_mut_ptr(),
                uz.as_mut_ptr(),
                &mut faces,
            )
        },
        S::Ok
    );
    assert!(ux.iter().chain(&uz).all(|v| v.is_finite()));
    // Last error: NULLs and truncation.
    let full = continuum_error(&c);
    let mut written = 0;
    let mut chars = [7 as std::ffi::c_char; 8];
    unsafe {
        assert_eq!(
            shearcell_continuum_last_error(c.0, null_mut(), 8, &mut written),
            S::NullPointer
        );
        assert_eq!(
            shearcell_continuum_last_error(c.0, chars.as_mut_ptr(), 8, null_mut()),
            S::NullPointer
        );
        assert_eq!(
            shearcell_continuum_last_error(c.0, chars.as_mut_ptr(), 8, &mut written),
            S::BufferTooSmall
        );
    }
    assert_eq!(written, full.len() + 1);
    // A measurement before shear: at rest, no principal strain-rate direction.
    let mut m = unsafe { std::mem::zeroed::<ShearcellContinuumMeasurement>() };
    assert_eq!(unsafe { shearcell_continuum_measure(c.0, &mut m) }, S::Ok);
    assert!(m.sigma_zz > 0.0 && m.stress_ratio_valid == 1, "{m:?}");
    assert!((m.time - 0.03).abs() < 1e-12);
}

#[test]
fn every_continuum_function_refuses_a_null_or_misaligned_handle() {
    for handle in [
        null_mut(),
        std::ptr::without_provenance_mut::<ShearcellContinuum>(4),
    ] {
        let want = if handle.is_null() {
            S::NullPointer
        } else {
            S::Misaligned
        };
        let mut n = 11usize;
        let mut h = 0u64;
        let mut d = [0.0f64; 12];
        let mut e = [0.0f64; 12];
        let mut rows = [ShearcellContinuumRow::default(); 11];
        let mut chars = [0 as std::ffi::c_char; 16];
        let mut m = unsafe { std::mem::zeroed::<ShearcellContinuumMeasurement>() };
        let mut info = unsafe { std::mem::zeroed::<ShearcellContinuumInfo>() };
        let results = unsafe {
            [
                shearcell_continuum_destroy(handle),
                shearcell_continuum_last_error(handle, chars.as_mut_ptr(), 16, &mut n),
                shearcell_continuum_step(handle, 0.01, 1, &mut n),
                shearcell_continuum_set_external_load(handle, 1.0),
                shearcell_continuum_measure(handle, &mut m),
                shearcell_continuum_info(handle, &mut info),
                shearcell_continuum_profile(handle, 0, rows.as_mut_ptr(), &mut n),
                shearcell_continuum_face_velocities(
                    handle,
                    0,
                    d.as_mut_ptr(),
                    e.as_mut_ptr(),
                    &mut n,
                ),
                shearcell_continuum_state_hash(handle, &mut h),
            ]
        };
        for (k, s) in results.iter().enumerate() {
            assert_eq!(*s, want, "continuum function {k}");
        }
    }
}
