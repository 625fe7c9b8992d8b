//! The boundary discipline of the library-level calls, creation, destruction, the last
//! error and building a cell, called from Rust exactly as C would; and the checks that every
//! function of the header refuses a NULL or misaligned handle and is exercised by the
//! boundary tests. After every refused call: the named status, a message that names the
//! function and the offending argument, no crash, and no change of state.
//!
//! Runs under Miri too (`cargo +nightly miri test -p shearcell-ffi --features soft-floats
//! --test boundary_lifecycle`): scenes are tiny and loops short under `cfg(miri)`.

// Tables of (field name, accessor) pairs read best with their types spelled out.
#![allow(clippy::type_complexity)]

mod common;

use common::boundary::*;
use common::header::{Returns, header_functions};
use shearcell::*;
use shearcell_kernel::{ContactLaw, NormalDamping};
use std::ffi::CStr;
use std::ptr::{null, null_mut};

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
    // The defaults that take an argument keep a status; the ones without cannot fail and
    // return their value (value_getters_return_the_kernels_values).
    let misaligned_f64 = std::ptr::without_provenance_mut::<ShearcellCapacity>(4); // 8-byte aligned type
    unsafe {
        assert_eq!(shearcell_capacity_spheres(10, null_mut()), S::NullPointer);
        assert_eq!(
            shearcell_capacity_spheres(10, misaligned_f64),
            S::Misaligned
        );
        assert_eq!(shearcell_capacity_mixed(10, null_mut()), S::NullPointer);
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
    // The scaled sample: the paper's at 5000 particles, the side by the cube root otherwise;
    // unknown scenarios and bad counts refused with the output untouched.
    let mut paper = before;
    let mut scaled = before;
    unsafe {
        assert_eq!(shearcell_sample_def_default(2, &mut paper), S::Ok);
        assert_eq!(shearcell_sample_scaled(2, 5000, &mut scaled), S::Ok);
        assert_eq!(scaled, paper, "5000 particles: the paper's sample");
        assert_eq!(shearcell_sample_scaled(0, 625, &mut scaled), S::Ok);
        assert_eq!(shearcell_sample_def_default(0, &mut paper), S::Ok);
        assert_eq!(shearcell_sample_scaled(0, 1, null_mut()), S::NullPointer);
        let misaligned = std::ptr::without_provenance_mut::<ShearcellSampleDef>(4);
        assert_eq!(shearcell_sample_scaled(0, 1, misaligned), S::Misaligned);
    }
    assert_eq!(scaled.particles, 625);
    assert_eq!(
        scaled.cell_length,
        0.5 * paper.cell_length,
        "(625/5000)^(1/3) = 1/2"
    );
    assert_eq!(scaled.seed, paper.seed);
    let kept = scaled;
    for (id, n) in [
        (4, 100),
        (u32::MAX, 100),
        (0, 0),
        (1, SHEARCELL_MAX_PARTICLES + 1),
    ] {
        assert_eq!(
            unsafe { shearcell_sample_scaled(id, n, &mut scaled) },
            S::OutOfRange,
            "scenario {id}, {n} particles"
        );
        assert_eq!(scaled, kept);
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
    let paper = shearcell_contact_law_paper();
    let peer = shearcell_contact_law_peer_scene();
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
    let v = shearcell_version();
    assert_eq!(
        format!("{}.{}.{}", v.major, v.minor, v.patch),
        env!("CARGO_PKG_VERSION")
    );
    // The C ABI's snapshots are the kernel's (no framing of their own since format 4).
    assert_eq!(v.snapshot_format, v.kernel_snapshot_format);
    assert_eq!(v.snapshot_format, 4);
}

// ----- the value getters -------------------------------------------------------------------

/// The C law against the kernel's, field by field (a new field does not compile until it is
/// compared here).
fn assert_law(c: &ShearcellContactLaw, k: &ContactLaw, what: &str) {
    let ShearcellContactLaw {
        normal_stiffness,
        tangential_stiffness_ratio,
        damping_kind,
        damping_value,
        wall_damping_kind,
        wall_damping_value,
        tangential_damping,
        friction,
        wall_friction,
        side_wall_friction,
        rolling_friction,
        rolling_damping_ratio,
        clip_normal_force,
    } = *c;
    let parts = |d: NormalDamping| match d {
        NormalDamping::Restitution(e) => (ShearcellDamping::Restitution as u32, e),
        NormalDamping::Rate(g) => (ShearcellDamping::Rate as u32, g),
    };
    let got = [
        normal_stiffness,
        tangential_stiffness_ratio,
        tangential_damping,
        friction,
        wall_friction,
        side_wall_friction,
        rolling_friction,
        rolling_damping_ratio,
    ];
    let want = [
        k.normal_stiffness,
        k.tangential_stiffness_ratio,
        k.tangential_damping,
        k.friction,
        k.wall_friction,
        k.side_wall_friction,
        k.rolling_friction,
        k.rolling_damping_ratio,
    ];
    assert_eq!(
        got.map(f64::to_bits),
        want.map(f64::to_bits),
        "{what}: {c:?}"
    );
    assert_eq!(
        (damping_kind, damping_value),
        parts(k.damping),
        "{what}.damping"
    );
    assert_eq!(
        (wall_damping_kind, wall_damping_value),
        parts(k.wall_damping),
        "{what}.wall_damping"
    );
    assert_eq!(clip_normal_force, k.clip_normal_force as u32, "{what}.clip");
}

#[test]
fn value_getters_return_the_kernels_values() {
    use shearcell_kernel::contact::ManifoldMode;
    use shearcell_kernel::particle::PolyhedronDef;
    use shearcell_kernel::{CellDef, SphereDef};

    assert_law(&shearcell_contact_law_paper(), &ContactLaw::PAPER, "paper");
    assert_law(
        &shearcell_contact_law_peer_scene(),
        &ContactLaw::PEER_SCENE,
        "peer scene",
    );

    let k = CellDef::default();
    let ShearcellCellDef {
        length_x,
        length_y,
        bottom_z,
        top_z,
        law,
        skin,
        time_step,
        gravity,
        side_walls,
        manifold,
    } = shearcell_cell_def_default();
    assert_eq!(
        [length_x, length_y, bottom_z, top_z, skin, time_step],
        [
            k.length_x,
            k.length_y,
            k.bottom_z,
            k.top_z,
            k.skin,
            k.time_step
        ]
    );
    assert_law(&law, &k.law, "cell_def.law");
    assert_eq!(gravity, k.gravity.to_array());
    assert_eq!(side_walls, k.side_walls as u32);
    let want_manifold = match k.manifold {
        ManifoldMode::SinglePoint => ShearcellManifold::SinglePoint,
        ManifoldMode::MultiPoint => ShearcellManifold::MultiPoint,
    };
    assert_eq!(manifold, want_manifold as u32);

    let k = SphereDef::default();
    let ShearcellSphereDef {
        position,
        radius,
        density,
        velocity,
        angular_velocity,
    } = shearcell_sphere_def_default();
    assert_eq!(
        (position, radius, density, velocity, angular_velocity),
        (
            k.position.to_array(),
            k.radius,
            k.density,
            k.velocity.to_array(),
            k.angular_velocity.to_array()
        )
    );

    let k = PolyhedronDef::default();
    let ShearcellPolyhedronDef {
        shape,
        position,
        orientation,
        density,
        velocity,
        angular_velocity,
    } = shearcell_polyhedron_def_default();
    assert_eq!(
        (
            shape,
            position,
            orientation,
            density,
            velocity,
            angular_velocity
        ),
        (
            k.shape,
            k.position.to_array(),
            k.orientation.to_array(),
            k.density,
            k.velocity.to_array(),
            k.angular_velocity.to_array()
        )
    );

    let ShearcellVersion {
        major,
        minor,
        patch,
        kernel_snapshot_format,
        snapshot_format,
    } = shearcell_version();
    let cargo = |s: &str| s.parse::<u32>().unwrap();
    assert_eq!(
        (major, minor, patch),
        (
            cargo(env!("CARGO_PKG_VERSION_MAJOR")),
            cargo(env!("CARGO_PKG_VERSION_MINOR")),
            cargo(env!("CARGO_PKG_VERSION_PATCH"))
        )
    );
    assert_eq!(
        (kernel_snapshot_format, snapshot_format),
        (
            shearcell_kernel::snapshot::FORMAT_VERSION,
            shearcell_kernel::snapshot::FORMAT_VERSION
        )
    );

    // Every call of the header that returns a struct is one of the above, takes no argument
    // and is declared to return exactly the struct checked here.
    let values: Vec<(String, String, usize)> = header_functions()
        .into_iter()
        .filter_map(|(name, f)| match f.returns() {
            Returns::Value(ty) => Some((name, ty, f.params.len())),
            _ => None,
        })
        .collect();
    let want: Vec<(String, String, usize)> = [
        ("shearcell_cell_def_default", "ShearcellCellDef"),
        ("shearcell_contact_law_paper", "ShearcellContactLaw"),
        ("shearcell_contact_law_peer_scene", "ShearcellContactLaw"),
        ("shearcell_polyhedron_def_default", "ShearcellPolyhedronDef"),
        ("shearcell_sphere_def_default", "ShearcellSphereDef"),
        ("shearcell_version", "ShearcellVersion"),
    ]
    .iter()
    .map(|(n, t)| (n.to_string(), t.to_string(), 0))
    .collect();
    assert_eq!(values, want, "the value getters of the header");
    // And nothing else returns something other than a status or static text.
    for (name, f) in header_functions() {
        assert!(
            !matches!(f.returns(), Returns::Other(_)),
            "{name} returns {}",
            f.ret
        );
    }
}

// ----- creation ----------------------------------------------------------------------------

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
    assert!(msg.contains("needs"), "{msg}");
}

#[test]
#[cfg_attr(miri, ignore = "reads /proc/meminfo")]
fn a_capacity_beyond_the_machine_is_refused_in_one_line_before_allocating() {
    // Reservable on an overcommitting system, but more than this machine has: refused by
    // the comparison with the machine's memory, not by the out-of-memory killer.
    let mut cap = ShearcellCapacity {
        particles: 0,
        sphere_pairs: 0,
        shape_pairs: 0,
        wall_contacts: 0,
        bins: 0,
        shapes: 0,
    };
    assert_eq!(
        unsafe { shearcell_capacity_spheres(SHEARCELL_MAX_PARTICLES, &mut cap) },
        S::Ok
    );
    let kernel_cap = shearcell_kernel::Capacity::spheres(SHEARCELL_MAX_PARTICLES);
    let need = shearcell_kernel::Buffers::<shearcell_kernel::Heap>::bytes_needed(&kernel_cap)
        .unwrap() as u64;
    let Some(machine) = shearcell_pool::memory::machine_memory() else {
        return; // not Linux: only try_reserve guards
    };
    if machine.available >= need {
        return; // a machine that holds it
    }
    let (s, msg, _) = create_status(&cell_def(DIMS), &cap);
    assert_eq!(s, S::OutOfMemory, "{msg}");
    assert!(
        msg.starts_with("shearcell_cell_create: a cell of capacity 67108864 particles needs "),
        "{msg}"
    );
    assert!(
        msg.contains(&format!("({need} bytes); this machine has ")),
        "{msg}"
    );
    assert!(!msg.contains('\n'), "{msg}");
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
    let mut law = shearcell_contact_law_paper();
    let sphere = sphere_def();
    let s = sample(8);
    let p = protocol(&s);
    let region = ShearcellRegion {
        center: [0.01, 0.01, 0.01],
        radius: 0.01,
    };
    let v3 = vec3([0.0; 3]);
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
                shearcell_cell_set_particle_velocity(cell, 0, v3, v3),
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
                shearcell_cell_set_wall_velocity(cell, 0, v3),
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
                "shearcell_cell_admissible_overlap",
                shearcell_cell_admissible_overlap(cell, &mut d),
            ),
            (
                "shearcell_cell_set_admissible_overlap",
                shearcell_cell_set_admissible_overlap(cell, 0.5),
            ),
            (
                "shearcell_cell_set_gravity",
                shearcell_cell_set_gravity(cell, v3),
            ),
            (
                "shearcell_cell_bind_to_walls",
                shearcell_cell_bind_to_walls(cell, 0.0, &mut n),
            ),
            (
                "shearcell_cell_bound_count",
                shearcell_cell_bound_count(cell, &mut n),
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
            (
                "shearcell_cell_contacts",
                shearcell_cell_contacts(cell, null_mut(), &mut count),
            ),
            (
                "shearcell_cell_set_particle_position",
                shearcell_cell_set_particle_position(cell, 0, v3),
            ),
            (
                "shearcell_cell_set_particle_orientation",
                shearcell_cell_set_particle_orientation(cell, 0, buf.as_ptr()),
            ),
            (
                "shearcell_cell_remove_particle",
                shearcell_cell_remove_particle(cell, 0),
            ),
            (
                "shearcell_cell_set_automatic_time_step",
                shearcell_cell_set_automatic_time_step(cell),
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
    let listed: Vec<&str> = results.iter().map(|(n, _)| *n).collect();
    let functions = header_functions();
    let with_handle: Vec<&String> = functions
        .iter()
        .filter(|(_, f)| f.takes_cell_handle())
        .map(|(name, _)| name)
        .collect();
    assert!(
        with_handle.len() >= 50,
        "{} handle functions",
        with_handle.len()
    );
    for name in with_handle {
        assert!(
            listed.contains(&name.as_str()),
            "{name} is not checked with a NULL handle"
        );
    }
}

/// The boundary tests, read as text.
const BOUNDARY_FILES: [&str; 12] = [
    include_str!("boundary_lifecycle.rs"),
    include_str!("boundary_host.rs"),
    include_str!("boundary_stepping.rs"),
    include_str!("boundary_controls.rs"),
    include_str!("boundary_queries.rs"),
    include_str!("boundary_rve.rs"),
    include_str!("boundary_snapshots.rs"),
    include_str!("boundary_shapes.rs"),
    include_str!("boundary_threads.rs"),
    include_str!("boundary_continuum.rs"),
    include_str!("boundary_pair.rs"),
    include_str!("common/boundary.rs"),
];

#[test]
fn every_exported_function_is_exercised_by_the_boundary_tests() {
    let functions = header_functions();
    assert!(functions.len() >= 75, "{} functions", functions.len());
    let all = BOUNDARY_FILES.concat();
    for name in functions.keys() {
        // Uses of the name as a whole word (a call, or a function pointer in a table).
        let uses = all
            .match_indices(name.as_str())
            .filter(|(i, _)| {
                let next = all[i + name.len()..].chars().next();
                !next.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_')
            })
            .count();
        assert!(
            uses >= 2,
            "{name} is used {uses} times in the boundary tests"
        );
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

    // Particle velocities: vectors by value, every component checked and named.
    let f = "shearcell_cell_set_particle_velocity";
    let v = vec3([1.0, 2.0, 3.0]);
    for (x, want) in BAD_FLOATS {
        for k in 0..3 {
            let bad = with_component(v, k, x);
            let axis = ["x", "y", "z"][k];
            refused(&h, want, f, &format!("velocity.{axis}"), || unsafe {
                shearcell_cell_set_particle_velocity(h.ptr(), 0, bad, v)
            });
            refused(
                &h,
                want,
                f,
                &format!("angular_velocity.{axis}"),
                || unsafe { shearcell_cell_set_particle_velocity(h.ptr(), 0, v, bad) },
            );
        }
    }
    for i in [N + 1, usize::MAX] {
        refused(&h, S::NoSuchObject, f, "particle index", || unsafe {
            shearcell_cell_set_particle_velocity(h.ptr(), i, v, v)
        });
    }
    assert_eq!(
        unsafe { shearcell_cell_set_particle_velocity(h.ptr(), N, v, v) },
        S::Ok
    );
    let mut out = [0.0; 3 * (N + 1)];
    let mut count = N + 1;
    assert_eq!(
        unsafe { shearcell_cell_velocities(h.ptr(), out.as_mut_ptr(), &mut count) },
        S::Ok
    );
    assert_eq!(
        out[3 * N..],
        [1.0, 2.0, 3.0],
        "the vector arrives as {{x, y, z}}"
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
