//! The per-pair calls (`shearcell_pair_*`): through the C ABI they give the kernel's
//! `pair` functions bit for bit (those are checked against the cell's own step in the
//! kernel), the shape history survives its trip through doubles, and bad input gets its
//! status with the history and the output untouched.

use shearcell::*;
use shearcell_kernel::contact::ManifoldMode;
use shearcell_kernel::pair::{self, PairBody, PairParams, ShapeHistory, SphereHistory};
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
use shearcell_kernel::{ContactLaw, DQuat, DVec3};
use std::ptr::{null, null_mut};

const DT: f64 = 1e-6;

fn law() -> ShearcellContactLaw {
    shearcell_contact_law_paper()
}

fn params(corrections: u32) -> *mut ShearcellPairParams {
    let mut p = null_mut();
    let status =
        unsafe { shearcell_pair_params_create(&law(), DT, 1, corrections, &mut p, null_mut()) };
    assert_eq!(status, ShearcellStatus::Ok);
    p
}

fn c_body(b: &PairBody) -> ShearcellPairBody {
    ShearcellPairBody {
        position: b.position.to_array(),
        orientation: b.orientation.to_array(),
        velocity: b.velocity.to_array(),
        angular_velocity: b.angular_velocity.to_array(),
        half_velocity: b.half_velocity.to_array(),
        half_angular_velocity: b.half_angular_velocity.to_array(),
        radius: b.radius,
        mass: b.mass,
        inertia: b.inertia.to_array(),
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Two spheres overlapping and sliding: body `A` moves along `step` each call.
fn spheres(k: usize) -> (PairBody, PairBody) {
    let m = 2600.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-9;
    let mut a = PairBody::sphere(
        DVec3::new(1.99e-3, 1e-6 * k as f64, 0.0),
        1e-3,
        m,
        0.4 * m * 1e-6,
    );
    a.velocity = DVec3::new(-0.01, 0.05, 0.02);
    a.half_velocity = a.velocity;
    a.angular_velocity = DVec3::new(3.0, -1.0, 2.0);
    a.half_angular_velocity = a.angular_velocity;
    let b = PairBody::sphere(
        DVec3::new(0.0, 0.0, 1e-5),
        1.02e-3,
        1.1 * m,
        0.44 * m * 1e-6,
    );
    (a, b)
}

#[test]
fn sphere_pairs_through_the_c_abi_are_the_kernels_bits() {
    for corrections in [0u32, 1] {
        let p = params(corrections);
        let kp = PairParams::new(
            &ContactLaw::PAPER,
            DT,
            ManifoldMode::MultiPoint,
            corrections == 1,
        )
        .unwrap();
        let (mut kh, mut ch) = (SphereHistory::default(), ShearcellSphereHistory::default());
        for k in 0..20 {
            let (a, b) = spheres(k);
            let kf = pair::sphere_sphere(&kp, &a, &b, &mut kh, true).unwrap();
            let mut out = ShearcellPairForce::default();
            let status = unsafe {
                shearcell_pair_sphere_sphere(p, &c_body(&a), &c_body(&b), &mut ch, 1, &mut out)
            };
            assert_eq!(status, ShearcellStatus::Ok);
            assert_eq!(bits(&out.force), bits(&kf.force.to_array()));
            assert_eq!(bits(&out.torque_a), bits(&kf.torque_a.to_array()));
            assert_eq!(bits(&out.torque_b), bits(&kf.torque_b.to_array()));
            assert_eq!(bits(&ch.tangential), bits(&kh.tangential.to_array()));
            assert_eq!(out.touching, 1);
            assert!(out.points == 1 && ch.touching == 1.0);
        }
        assert!(
            ch.tangential.iter().any(|x| *x != 0.0),
            "the spring never loaded"
        );
        unsafe { shearcell_pair_params_destroy(p) };
    }
}

#[test]
fn bad_regular_shapes_are_refused_with_nothing_written() {
    let mut shape = null_mut();
    for (kind, size, rounding, status) in [
        (7, 1.0e-3, 0.2e-3, ShearcellStatus::OutOfRange),
        (1, f64::NAN, 0.2e-3, ShearcellStatus::NotFinite),
        (1, 1.0e-3, f64::INFINITY, ShearcellStatus::NotFinite),
    ] {
        let got = unsafe {
            shearcell_pair_shape_create_regular(kind, size, rounding, &mut shape, null_mut())
        };
        assert_eq!(got, status, "kind {kind}, size {size}, rounding {rounding}");
        assert!(shape.is_null(), "a refused shape wrote its handle");
    }
    let got =
        unsafe { shearcell_pair_shape_create_regular(1, 1.0e-3, 0.2e-3, null_mut(), null_mut()) };
    assert_eq!(got, ShearcellStatus::NullPointer);
}

#[test]
fn convex_shapes_match_the_kernels_hull_and_bad_points_are_refused() {
    // A cube of side 2 mm offset from the origin: its frame is the centroid.
    let mut vertices = Vec::new();
    for k in 0..8 {
        let c = |b: usize| if k & b != 0 { 1.0e-3 } else { -1.0e-3 };
        vertices.extend([c(1) + 5.0e-3, c(2), c(4)]);
    }
    let mut shape = null_mut();
    let mut frame = std::mem::MaybeUninit::<ShearcellBodyFrame>::uninit();
    let status = unsafe {
        shearcell_pair_shape_create_convex(
            vertices.as_ptr(),
            8,
            0.1e-3,
            &mut shape,
            frame.as_mut_ptr(),
            null_mut(),
        )
    };
    assert_eq!(status, ShearcellStatus::Ok);
    let frame = unsafe { frame.assume_init() };
    assert!(
        (frame.translation[0] - 5.0e-3).abs() < 1e-15,
        "{:?}",
        frame.translation
    );
    let mut info = std::mem::MaybeUninit::<ShearcellShapeInfo>::uninit();
    assert_eq!(
        unsafe { shearcell_pair_shape_info(shape, info.as_mut_ptr()) },
        ShearcellStatus::Ok
    );
    let info = unsafe { info.assume_init() };
    let cube = ConvexPolyhedron::cube(1.0e-3, 0.1e-3).unwrap();
    assert!((info.volume - cube.volume()).abs() < 1e-12 * cube.volume());
    unsafe { shearcell_pair_shape_destroy(shape) };

    let mut bad = vertices.clone();
    bad[4] = f64::NAN;
    let mut refused = null_mut();
    for (points, count, status) in [
        (bad.as_ptr(), 8, ShearcellStatus::NotFinite),
        (vertices.as_ptr(), 0, ShearcellStatus::OutOfRange),
        (null(), 8, ShearcellStatus::NullPointer),
    ] {
        let got = unsafe {
            shearcell_pair_shape_create_convex(
                points,
                count,
                0.1e-3,
                &mut refused,
                null_mut(),
                null_mut(),
            )
        };
        assert_eq!(got, status);
        assert!(refused.is_null(), "a refused shape wrote its handle");
    }
}

#[test]
fn polyhedron_pairs_through_the_c_abi_are_the_kernels_bits() {
    let p = params(1);
    let kp = PairParams::new(&ContactLaw::PAPER, DT, ManifoldMode::MultiPoint, true).unwrap();
    let mut shape = null_mut();
    let status =
        unsafe { shearcell_pair_shape_create_regular(1, 1.0e-3, 0.2e-3, &mut shape, null_mut()) };
    assert_eq!(status, ShearcellStatus::Ok);
    let mut info = std::mem::MaybeUninit::<ShearcellShapeInfo>::uninit();
    assert_eq!(
        unsafe { shearcell_pair_shape_info(shape, info.as_mut_ptr()) },
        ShearcellStatus::Ok
    );
    let info = unsafe { info.assume_init() };
    let oct = ConvexPolyhedron::octahedron(1.0e-3, 0.2e-3).unwrap();
    assert_eq!(info.bounding_radius, oct.bounding_radius());
    let m = oct.mass(2600.0);
    let body = |x: DVec3, q: DQuat, v: DVec3| PairBody {
        position: x,
        orientation: q,
        velocity: v,
        half_velocity: v,
        angular_velocity: DVec3::new(0.0, 5.0, -3.0),
        half_angular_velocity: DVec3::new(0.0, 5.0, -3.0),
        radius: 0.0,
        mass: m,
        inertia: oct.principal_inertia(2600.0),
    };
    let (mut kh, mut ch) = (
        ShapeHistory::default(),
        ShearcellShapeHistory {
            words: [0.0; SHEARCELL_SHAPE_HISTORY_DOUBLES],
        },
    );
    let mut touched = 0;
    for k in 0..20 {
        let a = body(
            DVec3::new(2.1e-3 - 1e-6 * k as f64, 0.1e-3, 0.05e-3),
            DQuat::from_rotation_z(0.3),
            DVec3::new(-0.02, 0.01, 0.0),
        );
        let b = body(DVec3::ZERO, DQuat::from_rotation_x(0.2), DVec3::ZERO);
        let kf = pair::shape_pair(&kp, &a, Some(&oct), &b, Some(&oct), &mut kh, true);
        let mut out = ShearcellPairForce::default();
        let status = unsafe {
            shearcell_pair_shape_pair(
                p,
                &c_body(&a),
                shape,
                &c_body(&b),
                shape,
                &mut ch,
                1,
                &mut out,
            )
        };
        assert_eq!(status, ShearcellStatus::Ok);
        let kf = kf.unwrap_or_default();
        assert_eq!(bits(&out.force), bits(&kf.force.to_array()));
        assert_eq!(bits(&out.torque_a), bits(&kf.torque_a.to_array()));
        assert_eq!(bits(&out.torque_b), bits(&kf.torque_b.to_array()));
        let bytes = kh.to_bytes();
        let words: Vec<u64> = bytes
            .chunks_exact(8)
            .map(|c| u64::from_ne_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(
            bits(&ch.words),
            words,
            "step {k}: the stored history differs"
        );
        touched += usize::from(out.points > 0);
    }
    assert!(touched > 5, "the octahedra touched at only {touched} steps");
    unsafe {
        shearcell_pair_shape_destroy(shape);
        shearcell_pair_params_destroy(p);
    }
}

#[test]
fn bad_input_gets_its_status_and_changes_nothing() {
    let p = params(0);
    let (a, b) = spheres(0);
    let (ca, cb) = (c_body(&a), c_body(&b));
    let mut h = ShearcellSphereHistory {
        tangential: [1e-7, 0.0, 0.0],
        ..Default::default()
    };
    let kept = h;
    let sentinel = ShearcellPairForce {
        overlap: 42.0,
        ..Default::default()
    };
    let mut out = sentinel;
    let call = |p: *const ShearcellPairParams,
                a: &ShearcellPairBody,
                h: &mut ShearcellSphereHistory,
                advance: u32,
                out: &mut ShearcellPairForce| unsafe {
        shearcell_pair_sphere_sphere(p, a, &cb, h, advance, out)
    };
    assert_eq!(
        call(null(), &ca, &mut h, 1, &mut out),
        ShearcellStatus::NullPointer
    );
    let mut nan = ca;
    nan.position[1] = f64::NAN;
    assert_eq!(
        call(p, &nan, &mut h, 1, &mut out),
        ShearcellStatus::NotFinite
    );
    let mut massless = ca;
    massless.mass = 0.0;
    assert_eq!(
        call(p, &massless, &mut h, 1, &mut out),
        ShearcellStatus::OutOfRange
    );
    let mut pointless = ca;
    pointless.radius = -1e-3;
    assert_eq!(
        call(p, &pointless, &mut h, 1, &mut out),
        ShearcellStatus::OutOfRange
    );
    assert_eq!(
        call(p, &ca, &mut h, 2, &mut out),
        ShearcellStatus::OutOfRange
    );
    let mut inf_history = h;
    inf_history.rolling_torque[2] = f64::INFINITY;
    let before = inf_history;
    assert_eq!(
        call(p, &ca, &mut inf_history, 1, &mut out),
        ShearcellStatus::NotFinite
    );
    assert_eq!(inf_history, before);
    assert_eq!(h, kept);
    assert_eq!(out, sentinel);
    let status = unsafe { shearcell_pair_sphere_sphere(p, &ca, &cb, &mut h, 1, null_mut()) };
    assert_eq!(status, ShearcellStatus::NullPointer);
    assert_eq!(h, kept);
    // A wall that is not one, and a normal that is not a unit vector.
    let mut wall = ShearcellPairWall {
        normal: [0.0, 0.0, 1.0],
        offset: 0.0,
        velocity: [0.0; 3],
        half_velocity: [0.0; 3],
        wall: 4,
    };
    let st = unsafe { shearcell_pair_sphere_wall(p, &ca, &wall, &mut h, 1, &mut out) };
    assert_eq!(st, ShearcellStatus::OutOfRange);
    wall.wall = 0;
    wall.normal = [0.0, 0.0, 2.0];
    let st = unsafe { shearcell_pair_sphere_wall(p, &ca, &wall, &mut h, 1, &mut out) };
    assert_eq!(st, ShearcellStatus::OutOfRange);
    assert_eq!((h, out), (kept, sentinel));
    // A polyhedron wall call needs its shape.
    let mut sh = ShearcellShapeHistory {
        words: [0.0; SHEARCELL_SHAPE_HISTORY_DOUBLES],
    };
    wall.normal = [0.0, 0.0, 1.0];
    let st = unsafe { shearcell_pair_shape_wall(p, &ca, null(), &wall, &mut sh, 1, &mut out) };
    assert_eq!(st, ShearcellStatus::NullPointer);
    let st = unsafe { shearcell_pair_shape_wall(null(), &ca, null(), &wall, &mut sh, 1, &mut out) };
    assert_eq!(st, ShearcellStatus::NullPointer);
    // No parameters.
    let st = unsafe {
        shearcell_pair_shape_pair(null(), &ca, null(), &cb, null(), &mut sh, 1, &mut out)
    };
    assert_eq!(st, ShearcellStatus::NullPointer);
    assert_eq!(sh.words, [0.0; SHEARCELL_SHAPE_HISTORY_DOUBLES]);
    assert_eq!(out, sentinel);
    // A bad law and a bad time step are named.
    let mut bad = law();
    bad.friction = -1.0;
    let mut made = null_mut();
    let mut message = ShearcellMessage {
        text: [0; SHEARCELL_MESSAGE_CAPACITY],
    };
    let st = unsafe { shearcell_pair_params_create(&bad, DT, 1, 0, &mut made, &mut message) };
    assert_eq!(st, ShearcellStatus::OutOfRange);
    let text: String = message
        .text
        .iter()
        .take_while(|c| **c != 0)
        .map(|c| *c as u8 as char)
        .collect();
    assert!(text.contains("friction"), "{text}");
    assert!(made.is_null());
    let st = unsafe { shearcell_pair_params_create(&law(), 0.0, 1, 0, &mut made, null_mut()) };
    assert_eq!(st, ShearcellStatus::OutOfRange);
    let st = unsafe { shearcell_pair_params_create(&law(), DT, 2, 0, &mut made, null_mut()) };
    assert_eq!(st, ShearcellStatus::OutOfRange);
    unsafe { shearcell_pair_params_destroy(p) };
}

// ----- batches -------------------------------------------------------------------------------

/// Five spheres in a row, touching their neighbours, sliding and spinning differently.
fn sphere_row(k: usize) -> Vec<ShearcellPairBody> {
    (0..5)
        .map(|n| {
            let m = 2600.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-9 * (1.0 + 0.05 * n as f64);
            let mut b = PairBody::sphere(
                DVec3::new(1.995e-3 * n as f64, 1e-6 * (k * n) as f64, 1e-6 * n as f64),
                1e-3,
                m,
                0.4 * m * 1e-6,
            );
            b.velocity = DVec3::new(-0.01 * n as f64, 0.05, 0.02 * n as f64);
            b.half_velocity = b.velocity;
            b.angular_velocity = DVec3::new(3.0, -(n as f64), 2.0);
            b.half_angular_velocity = b.angular_velocity;
            c_body(&b)
        })
        .collect()
}

fn force_bits(f: &ShearcellPairForce) -> Vec<u64> {
    let mut v = bits(&f.force);
    v.extend(bits(&f.torque_a));
    v.extend(bits(&f.torque_b));
    v.push(f.overlap.to_bits());
    v.push(u64::from(f.points));
    v.push(u64::from(f.touching));
    v
}

fn sphere_bits(h: &ShearcellSphereHistory) -> Vec<u64> {
    let mut v = bits(&h.tangential);
    v.extend(bits(&h.rolling_torque));
    v.push(h.touching.to_bits());
    v
}

#[test]
fn sphere_batches_are_the_single_calls_bits() {
    for corrections in [0u32, 1] {
        let p = params(corrections);
        // Pairs in both orders, one far apart (no force), one repeated body.
        let pairs: [u32; 10] = [0, 1, 2, 1, 2, 3, 4, 3, 0, 4];
        let n = pairs.len() / 2;
        let mut single = vec![ShearcellSphereHistory::default(); n];
        let mut batch = single.clone();
        for k in 0..20 {
            let mut bodies = sphere_row(k);
            // A stale body that no pair uses is no error.
            let mut stale = bodies[0];
            stale.mass = f64::NAN;
            bodies.push(stale);
            let mut outs = vec![ShearcellPairForce::default(); n];
            let mut bad = 0usize;
            let status = unsafe {
                shearcell_pair_sphere_sphere_batch(
                    p,
                    bodies.as_ptr(),
                    bodies.len(),
                    pairs.as_ptr(),
                    n,
                    batch.as_mut_ptr(),
                    1,
                    outs.as_mut_ptr(),
                    &mut bad,
                )
            };
            assert_eq!(status, ShearcellStatus::Ok);
            assert_eq!(bad, n);
            for e in 0..n {
                let (a, b) = (pairs[2 * e] as usize, pairs[2 * e + 1] as usize);
                let mut out = ShearcellPairForce::default();
                let status = unsafe {
                    shearcell_pair_sphere_sphere(
                        p,
                        &bodies[a],
                        &bodies[b],
                        &mut single[e],
                        1,
                        &mut out,
                    )
                };
                assert_eq!(status, ShearcellStatus::Ok);
                assert_eq!(force_bits(&out), force_bits(&outs[e]), "step {k} pair {e}");
                assert_eq!(sphere_bits(&single[e]), sphere_bits(&batch[e]));
            }
        }
        assert!(batch[0].tangential.iter().any(|x| *x != 0.0));
        assert_eq!(
            batch[4],
            ShearcellSphereHistory::default(),
            "0 and 4 never touch"
        );
        unsafe { shearcell_pair_params_destroy(p) };
    }
}

#[test]
fn shape_batches_are_the_single_calls_bits() {
    let p = params(1);
    let mut shape = null_mut();
    let status =
        unsafe { shearcell_pair_shape_create_regular(1, 1.0e-3, 0.2e-3, &mut shape, null_mut()) };
    assert_eq!(status, ShearcellStatus::Ok);
    let oct = ConvexPolyhedron::octahedron(1.0e-3, 0.2e-3).unwrap();
    let m = oct.mass(2600.0);
    // Bodies 0, 1: octahedra; 2, 3: spheres.
    let shapes: [*const ShearcellPairShape; 4] = [shape, shape, null(), null()];
    let bodies_at = |k: usize| -> Vec<ShearcellPairBody> {
        let w = DVec3::new(0.0, 5.0, -3.0);
        let oct_body = |x: DVec3, q: DQuat, v: DVec3| PairBody {
            position: x,
            orientation: q,
            velocity: v,
            half_velocity: v,
            angular_velocity: w,
            half_angular_velocity: w,
            radius: 0.0,
            mass: m,
            inertia: oct.principal_inertia(2600.0),
        };
        let mut s2 = PairBody::sphere(
            DVec3::new(0.0, 2.15e-3 - 1e-6 * k as f64, 0.0),
            1e-3,
            m,
            0.4 * m * 1e-6,
        );
        s2.velocity = DVec3::new(0.0, -0.02, 0.01);
        s2.half_velocity = s2.velocity;
        let mut s3 = PairBody::sphere(DVec3::new(0.0, 4.1e-3, 0.0), 1e-3, m, 0.4 * m * 1e-6);
        s3.half_angular_velocity = w;
        s3.angular_velocity = w;
        vec![
            c_body(&oct_body(
                DVec3::new(2.1e-3 - 1e-6 * k as f64, 0.1e-3, 0.05e-3),
                DQuat::from_rotation_z(0.3),
                DVec3::new(-0.02, 0.01, 0.0),
            )),
            c_body(&oct_body(
                DVec3::ZERO,
                DQuat::from_rotation_x(0.2),
                DVec3::ZERO,
            )),
            c_body(&s2),
            c_body(&s3),
        ]
    };
    let pairs: [u32; 8] = [0, 1, 1, 2, 2, 3, 3, 0];
    let n = pairs.len() / 2;
    let zero = ShearcellShapeHistory {
        words: [0.0; SHEARCELL_SHAPE_HISTORY_DOUBLES],
    };
    let mut single = vec![zero; n];
    let mut batch = single.clone();
    // Words past the sphere part of a sphere-sphere pair are left as they are.
    batch[2].words[SHEARCELL_SHAPE_HISTORY_DOUBLES - 1] = 7.0;
    let mut touched = [0usize; 4];
    for k in 0..30 {
        let bodies = bodies_at(k);
        let mut outs = vec![ShearcellPairForce::default(); n];
        let status = unsafe {
            shearcell_pair_shape_pair_batch(
                p,
                bodies.as_ptr(),
                shapes.as_ptr(),
                bodies.len(),
                pairs.as_ptr(),
                n,
                batch.as_mut_ptr(),
                1,
                outs.as_mut_ptr(),
                null_mut(),
            )
        };
        assert_eq!(status, ShearcellStatus::Ok);
        for e in 0..n {
            let (a, b) = (pairs[2 * e] as usize, pairs[2 * e + 1] as usize);
            let mut out = ShearcellPairForce::default();
            let status = if shapes[a].is_null() && shapes[b].is_null() {
                let h = &mut single[e].words;
                let mut sh = ShearcellSphereHistory {
                    tangential: [h[0], h[1], h[2]],
                    rolling_torque: [h[3], h[4], h[5]],
                    touching: h[6],
                };
                let s = unsafe {
                    shearcell_pair_sphere_sphere(p, &bodies[a], &bodies[b], &mut sh, 1, &mut out)
                };
                h[..3].copy_from_slice(&sh.tangential);
                h[3..6].copy_from_slice(&sh.rolling_torque);
                h[6] = sh.touching;
                s
            } else {
                unsafe {
                    shearcell_pair_shape_pair(
                        p,
                        &bodies[a],
                        shapes[a],
                        &bodies[b],
                        shapes[b],
                        &mut single[e],
                        1,
                        &mut out,
                    )
                }
            };
            assert_eq!(status, ShearcellStatus::Ok);
            assert_eq!(force_bits(&out), force_bits(&outs[e]), "step {k} pair {e}");
            let mut expected = bits(&single[e].words);
            if e == 2 {
                expected[SHEARCELL_SHAPE_HISTORY_DOUBLES - 1] = 7.0f64.to_bits();
            }
            assert_eq!(expected, bits(&batch[e].words), "step {k} pair {e}");
            touched[e] += usize::from(outs[e].points > 0);
        }
    }
    assert!(
        touched[0] > 5 && touched[1] > 5 && touched[2] > 5,
        "{touched:?}"
    );
    assert_eq!(touched[3], 0);
    unsafe {
        shearcell_pair_shape_destroy(shape);
        shearcell_pair_params_destroy(p);
    }
}

#[test]
fn bad_batches_name_the_first_bad_pair_and_write_nothing() {
    let p = params(0);
    let mut bodies = sphere_row(0);
    let pairs: [u32; 6] = [0, 1, 1, 2, 2, 3];
    let n = 3;
    let kept = ShearcellSphereHistory {
        tangential: [1e-7, 0.0, 0.0],
        ..Default::default()
    };
    let sentinel = ShearcellPairForce {
        overlap: 42.0,
        ..Default::default()
    };
    let run = |bodies: &[ShearcellPairBody],
               pairs: &[u32],
               hist: &mut [ShearcellSphereHistory],
               advance: u32|
     -> (ShearcellStatus, usize, Vec<ShearcellPairForce>) {
        let mut outs = vec![sentinel; n];
        let mut bad = 12345usize;
        let s = unsafe {
            shearcell_pair_sphere_sphere_batch(
                p,
                bodies.as_ptr(),
                bodies.len(),
                pairs.as_ptr(),
                n,
                hist.as_mut_ptr(),
                advance,
                outs.as_mut_ptr(),
                &mut bad,
            )
        };
        (s, bad, outs)
    };
    let untouched = |hist: &[ShearcellSphereHistory], outs: &[ShearcellPairForce]| {
        assert!(hist.iter().all(|h| *h == kept));
        assert!(outs.iter().all(|o| *o == sentinel));
    };
    let mut hist = vec![kept; n];
    // A body used by pair 1 (and 2) is not finite: pair 1 is named.
    bodies[2].velocity[0] = f64::NAN;
    let (s, bad, outs) = run(&bodies, &pairs, &mut hist, 1);
    assert_eq!((s, bad), (ShearcellStatus::NotFinite, 1));
    untouched(&hist, &outs);
    bodies[2].velocity[0] = 0.0;
    // A massless body: OUT_OF_RANGE as the single call.
    bodies[3].mass = 0.0;
    let (s, bad, outs) = run(&bodies, &pairs, &mut hist, 1);
    assert_eq!((s, bad), (ShearcellStatus::OutOfRange, 2));
    untouched(&hist, &outs);
    bodies[3].mass = bodies[2].mass;
    // An index outside the bodies.
    let (s, bad, outs) = run(&bodies, &[0, 1, 1, 9, 2, 3], &mut hist, 1);
    assert_eq!((s, bad), (ShearcellStatus::OutOfRange, 1));
    untouched(&hist, &outs);
    // A non-finite history.
    hist[2].rolling_torque[1] = f64::INFINITY;
    let (s, bad, outs) = run(&bodies, &pairs, &mut hist, 1);
    assert_eq!((s, bad), (ShearcellStatus::NotFinite, 2));
    assert!(hist[..2].iter().all(|h| *h == kept) && outs.iter().all(|o| *o == sentinel));
    hist[2] = kept;
    // Failures of the whole call: SIZE_MAX.
    let (s, bad, outs) = run(&bodies, &pairs, &mut hist, 2);
    assert_eq!((s, bad), (ShearcellStatus::OutOfRange, usize::MAX));
    untouched(&hist, &outs);
    let mut outs = vec![sentinel; n];
    let mut bad = 0usize;
    let s = unsafe {
        shearcell_pair_sphere_sphere_batch(
            p,
            null(),
            5,
            pairs.as_ptr(),
            n,
            hist.as_mut_ptr(),
            1,
            outs.as_mut_ptr(),
            &mut bad,
        )
    };
    assert_eq!((s, bad), (ShearcellStatus::NullPointer, usize::MAX));
    untouched(&hist, &outs);
    let s = unsafe {
        shearcell_pair_sphere_sphere_batch(
            null(),
            bodies.as_ptr(),
            5,
            pairs.as_ptr(),
            n,
            hist.as_mut_ptr(),
            1,
            outs.as_mut_ptr(),
            null_mut(),
        )
    };
    assert_eq!(s, ShearcellStatus::NullPointer);
    untouched(&hist, &outs);
    // An empty batch may pass NULL arrays.
    let s = unsafe {
        shearcell_pair_sphere_sphere_batch(
            p,
            null(),
            0,
            null(),
            0,
            null_mut(),
            1,
            null_mut(),
            &mut bad,
        )
    };
    assert_eq!((s, bad), (ShearcellStatus::Ok, 0));
    // The shape batch: a sphere with no radius (its shape NULL) used by pair 0.
    let shapes = [null::<ShearcellPairShape>(); 5];
    bodies[0].radius = 0.0;
    let mut shist = vec![
        ShearcellShapeHistory {
            words: [0.5; SHEARCELL_SHAPE_HISTORY_DOUBLES]
        };
        n
    ];
    let before: Vec<Vec<u64>> = shist.iter().map(|h| bits(&h.words)).collect();
    let s = unsafe {
        shearcell_pair_shape_pair_batch(
            p,
            bodies.as_ptr(),
            shapes.as_ptr(),
            5,
            pairs.as_ptr(),
            n,
            shist.as_mut_ptr(),
            1,
            outs.as_mut_ptr(),
            &mut bad,
        )
    };
    assert_eq!((s, bad), (ShearcellStatus::OutOfRange, 0));
    let after: Vec<Vec<u64>> = shist.iter().map(|h| bits(&h.words)).collect();
    assert_eq!(before, after);
    assert!(outs.iter().all(|o| *o == sentinel));
    unsafe { shearcell_pair_params_destroy(p) };
}
