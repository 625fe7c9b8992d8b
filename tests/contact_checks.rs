//! Invariant checks of the rounded-polyhedron contact geometry, shared by the cargo-fuzz
//! targets in `fuzz/` and by the stable replay test `fuzz_replay`.
//!
//! Each `check_*` decodes arbitrary bytes into shapes (built-ins and random hulls, at scales from
//! micrometres to metres), poses (finite with unit quaternions, or raw values that may be NaN,
//! infinite, huge or non-unit) and a possibly garbage pair cache, runs the kernel and asserts:
//! no panic, finite output, unit normals, positive overlaps, at most four points, agreement of
//! the pair overlap with an exhaustive brute-force oracle, symmetry under swapping the bodies,
//! warm (garbage) cache = cold cache, and the separating direction of the normal.

#[path = "../kernel/tests/common/oracle.rs"]
mod oracle;

use arbitrary::{Result, Unstructured};
use glam::{DQuat, DVec3};
use oracle::WorldCore;
use shearcell_kernel::contact::polyhedron::{
    PairCache, SphereCache, core_distance, polyhedron_plane, polyhedron_polyhedron,
    sphere_polyhedron, sphere_polyhedron_cached,
};
use shearcell_kernel::contact::{
    ContactPoint, MAX_MANIFOLD_POINTS, Manifold, ManifoldMode, Plane, Pose,
};
use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;

/// A finite f64 in `[lo, hi]` from 16 bits.
pub(crate) fn unit_range(u: &mut Unstructured, lo: f64, hi: f64) -> Result<f64> {
    let x: u16 = u.arbitrary()?;
    Ok(lo + (hi - lo) * x as f64 / u16::MAX as f64)
}

fn raw_f64(u: &mut Unstructured) -> Result<f64> {
    // Mostly special values, sometimes arbitrary bit patterns.
    Ok(match u.int_in_range(0u8..=7)? {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => 1e300,
        4 => -1e-300,
        5 => 0.0,
        _ => f64::from_bits(u.arbitrary()?),
    })
}

/// A shape at length scale `scale`; `None` when the bytes describe a degenerate hull.
pub(crate) fn shape(u: &mut Unstructured, scale: f64) -> Result<Option<ConvexPolyhedron>> {
    let r = scale * unit_range(u, 0.0, 0.4)?;
    let s = match u.int_in_range(0u8..=5)? {
        0 => scale_shape(&ConvexPolyhedron::paper_tetrahedron(), scale / 0.005),
        1 => scale_shape(&ConvexPolyhedron::paper_octahedron(), scale / 0.005),
        2 => ConvexPolyhedron::cube(scale * unit_range(u, 0.01, 1.0)?, r).ok(),
        3 => ConvexPolyhedron::tetrahedron(scale * unit_range(u, 1e-9, 1.0)?, r).ok(),
        4 => ConvexPolyhedron::octahedron(scale * unit_range(u, 0.01, 1.0)?, r).ok(),
        _ => {
            let n = u.int_in_range(4usize..=14)?;
            let mut pts = Vec::with_capacity(n);
            for _ in 0..n {
                pts.push(
                    DVec3::new(
                        unit_range(u, -1.0, 1.0)?,
                        unit_range(u, -1.0, 1.0)?,
                        unit_range(u, -1.0, 1.0)?,
                    ) * scale,
                );
            }
            ConvexPolyhedron::from_vertices(&pts, r)
                .ok()
                .map(|(p, _)| p)
        }
    };
    Ok(s)
}

fn scale_shape(p: &ConvexPolyhedron, k: f64) -> Option<ConvexPolyhedron> {
    let pts: Vec<DVec3> = p.vertices().iter().map(|v| *v * k).collect();
    ConvexPolyhedron::from_vertices(&pts, p.rounding() * k)
        .ok()
        .map(|(p, _)| p)
}

pub(crate) fn rotation(u: &mut Unstructured) -> Result<DQuat> {
    let q = DQuat::from_xyzw(
        unit_range(u, -1.0, 1.0)?,
        unit_range(u, -1.0, 1.0)?,
        unit_range(u, -1.0, 1.0)?,
        unit_range(u, -1.0, 1.0)?,
    );
    Ok(if q.length_squared() > 1e-6 {
        q.normalize()
    } else {
        DQuat::IDENTITY
    })
}

pub(crate) fn direction(u: &mut Unstructured) -> Result<DVec3> {
    let d = DVec3::new(
        unit_range(u, -1.0, 1.0)?,
        unit_range(u, -1.0, 1.0)?,
        unit_range(u, -1.0, 1.0)?,
    );
    Ok(if d.length_squared() > 1e-6 {
        d.normalize()
    } else {
        DVec3::Z
    })
}

fn raw_pose(u: &mut Unstructured) -> Result<Pose> {
    Ok(Pose {
        position: DVec3::new(raw_f64(u)?, raw_f64(u)?, raw_f64(u)?),
        rotation: DQuat::from_xyzw(raw_f64(u)?, raw_f64(u)?, raw_f64(u)?, raw_f64(u)?),
    })
}

fn mode(u: &mut Unstructured) -> Result<ManifoldMode> {
    Ok(if u.arbitrary::<bool>()? {
        ManifoldMode::MultiPoint
    } else {
        ManifoldMode::SinglePoint
    })
}

fn total(m: &Manifold) -> f64 {
    m.iter().map(|c| c.overlap).sum()
}

fn assert_well_formed(m: &Manifold, what: &str) {
    assert!(m.len() <= MAX_MANIFOLD_POINTS);
    for c in m {
        assert!(
            c.position.is_finite() && c.normal.is_finite() && c.overlap.is_finite(),
            "{what}: non-finite {c:?}"
        );
        assert!(
            (c.normal.length() - 1.0).abs() < 1e-9,
            "{what}: normal {}",
            c.normal
        );
        assert!(c.overlap > 0.0, "{what}: overlap {}", c.overlap);
        assert!(
            (c.normal - m[0].normal).length() < 1e-12,
            "{what}: one normal per manifold"
        );
    }
}

/// Decodes a polyhedron pair and checks the manifold against the brute-force oracle.
///
/// Returns true when the input decoded to a finite configuration and every invariant was
/// checked (false: rejected shape, garbage-input smoke run, or bytes ran out).
pub fn check_polyhedron_polyhedron(data: &[u8]) -> bool {
    try_polyhedron_polyhedron(&mut Unstructured::new(data)).unwrap_or(false)
}

fn try_polyhedron_polyhedron(u: &mut Unstructured) -> Result<bool> {
    let scale = 10f64.powi(u.int_in_range(-6i32..=2)?);
    let (Some(a), Some(b)) = (shape(u, scale)?, shape(u, scale)?) else {
        return Ok(false);
    };
    let mode = mode(u)?;
    let garbage: [u8; 40] = u.arbitrary()?;
    if u.int_in_range(0u8..=7)? == 0 {
        // Non-finite, huge or non-unit poses: no panic, no non-finite output.
        let (pa, pb) = (raw_pose(u)?, raw_pose(u)?);
        let mut m = Manifold::new();
        let mut cache = PairCache::from_bytes(&garbage);
        polyhedron_polyhedron(&a, &pa, &b, &pb, mode, &mut cache, &mut m);
        for c in &m {
            assert!(c.position.is_finite() && c.normal.is_finite() && c.overlap.is_finite());
        }
        let _ = core_distance(&a, &pa, &b, &pb);
        return Ok(false);
    }
    let pa = Pose {
        position: DVec3::new(
            unit_range(u, -1.0, 1.0)?,
            unit_range(u, -1.0, 1.0)?,
            unit_range(u, -1.0, 1.0)?,
        ) * scale,
        rotation: rotation(u)?,
    };
    let dist = (a.bounding_radius() + b.bounding_radius()) * unit_range(u, 0.0, 1.1)?;
    let pb = Pose {
        position: pa.position + direction(u)? * dist,
        rotation: rotation(u)?,
    };
    let size = a.core_radius() + b.core_radius();
    let reach = a.rounding() + b.rounding();
    let tol = 1e-9 * (size + reach);
    let (wa, wb) = (WorldCore::new(&a, &pa), WorldCore::new(&b, &pb));
    let (d_ref, _) = oracle::signed_distance(&wa, &wb);
    let mut cold = Manifold::new();
    polyhedron_polyhedron(&a, &pa, &b, &pb, mode, &mut PairCache::default(), &mut cold);
    assert_well_formed(&cold, "cold");
    if reach - d_ref > tol {
        assert!(
            !cold.is_empty(),
            "missed contact: overlap {}\na {:?} r {}\nb {:?} r {}\npa {pa:?}\npb {pb:?}\nmode {mode:?} d_ref {d_ref} reach {reach} tol {tol}",
            reach - d_ref,
            a.vertices(),
            a.rounding(),
            b.vertices(),
            b.rounding(),
        );
        assert!(
            (total(&cold) - (reach - d_ref)).abs() <= tol,
            "overlap {} vs oracle {}\na {:?} r {}\nb {:?} r {}\npa {pa:?}\npb {pb:?}\nmode {mode:?}\ncold {cold:?}",
            total(&cold),
            reach - d_ref,
            a.vertices(),
            a.rounding(),
            b.vertices(),
            b.rounding(),
        );
        if d_ref > tol {
            // Separated cores: the normal separates the centroids.
            assert!(
                cold[0].normal.dot(pa.position - pb.position) > 0.0,
                "normal points the wrong way"
            );
        }
    } else if reach - d_ref < -tol {
        assert!(
            cold.is_empty(),
            "phantom contact at overlap {}",
            reach - d_ref
        );
    }
    // The exact distance agrees with the oracle.
    let cd = core_distance(&a, &pa, &b, &pb).expect("finite input");
    assert!(
        (cd.distance - d_ref).abs() <= tol,
        "core distance {} vs oracle {}",
        cd.distance,
        d_ref
    );
    // A garbage cache, then the cache it leaves: both as cold.
    let mut cache = PairCache::from_bytes(&garbage);
    for _ in 0..2 {
        let mut warm = Manifold::new();
        polyhedron_polyhedron(&a, &pa, &b, &pb, mode, &mut cache, &mut warm);
        assert_well_formed(&warm, "warm");
        if warm.is_empty() != cold.is_empty() && std::env::var("DEBUG_CHECKS").is_ok() {
            eprintln!(
                "a {:?}\nb {:?}\npa {pa:?} pb {pb:?} mode {mode:?}\ncache {:?}\nwarm {warm:?}\ncold {cold:?}\nd_ref {d_ref} reach {reach}",
                a.vertices(),
                b.vertices(),
                PairCache::from_bytes(&garbage)
            );
        }
        assert_eq!(
            warm.is_empty(),
            cold.is_empty(),
            "warm/cold disagree on contact"
        );
        if !warm.is_empty() {
            assert!((total(&warm) - total(&cold)).abs() <= tol);
            assert!((warm[0].normal - cold[0].normal).length() < 1e-6 || d_ref < tol);
        }
    }
    // Swapping A and B.
    let mut swapped = Manifold::new();
    polyhedron_polyhedron(
        &b,
        &pb,
        &a,
        &pa,
        mode,
        &mut PairCache::default(),
        &mut swapped,
    );
    assert_well_formed(&swapped, "swapped");
    assert_eq!(swapped.is_empty(), cold.is_empty(), "swap changes contact");
    if !cold.is_empty() {
        assert!((total(&swapped) - total(&cold)).abs() <= tol);
        if d_ref > tol {
            assert!(
                (swapped[0].normal + cold[0].normal).length() < 1e-6,
                "swap must negate the normal"
            );
        }
    }
    Ok(true)
}

/// Decodes a sphere and a polyhedron and checks the contact against the oracle.
///
/// Returns true when the input decoded to a finite configuration and every invariant was
/// checked (false: rejected shape, garbage-input smoke run, or bytes ran out).
pub fn check_sphere_polyhedron(data: &[u8]) -> bool {
    try_sphere_polyhedron(&mut Unstructured::new(data)).unwrap_or(false)
}

fn try_sphere_polyhedron(u: &mut Unstructured) -> Result<bool> {
    let scale = 10f64.powi(u.int_in_range(-6i32..=2)?);
    let Some(p) = shape(u, scale)? else {
        return Ok(false);
    };
    if u.int_in_range(0u8..=7)? == 0 {
        let c = DVec3::new(raw_f64(u)?, raw_f64(u)?, raw_f64(u)?);
        if let Some(k) = sphere_polyhedron(c, raw_f64(u)?, &p, &raw_pose(u)?) {
            assert!(k.position.is_finite() && k.normal.is_finite() && k.overlap.is_finite());
        }
        return Ok(false);
    }
    let pose = Pose {
        position: DVec3::new(
            unit_range(u, -1.0, 1.0)?,
            unit_range(u, -1.0, 1.0)?,
            unit_range(u, -1.0, 1.0)?,
        ) * scale,
        rotation: rotation(u)?,
    };
    let radius = scale * unit_range(u, 0.0, 1.0)?;
    let c =
        pose.position + direction(u)? * (p.bounding_radius() + radius) * unit_range(u, 0.0, 1.1)?;
    let core = WorldCore::new(&p, &pose);
    let d = oracle::point_signed_distance(c, &core, &p, &pose);
    let reach = radius + p.rounding();
    let tol = 1e-9 * (p.core_radius() + reach);
    match sphere_polyhedron(c, radius, &p, &pose) {
        Some(k) => {
            assert!(k.position.is_finite() && (k.normal.length() - 1.0).abs() < 1e-9);
            assert!(k.overlap > 0.0);
            assert!(
                (k.overlap - (reach - d)).abs() <= tol,
                "overlap {} vs oracle {}",
                k.overlap,
                reach - d
            );
            if d > tol {
                // The normal points from the polyhedron's core to the centre.
                assert!(
                    oracle::point_distance(c - k.normal * d, &core) <= tol,
                    "normal misses the core"
                );
            }
        }
        None => assert!(reach - d <= tol, "missed contact: overlap {}", reach - d),
    }
    // Warm starts: a garbage cache, the cache it leaves, then that cache at a nearby centre
    // (along a short path) all give the cold answer.
    let same = |x: Option<ContactPoint>, y: Option<ContactPoint>, d: f64, what: &str| match (x, y) {
        (None, None) => {}
        (Some(x), Some(y)) => {
            assert!((x.overlap - y.overlap).abs() <= tol, "{what}: overlap");
            // The contact point sits on the normal between core and centre, so a normal
            // difference within its own tolerance moves it by that much times the lever
            // (fuzzing found a 1e-9 core where warm and cold picked neighbouring features).
            let lever = radius + reach + d.abs();
            assert!(
                (x.position - y.position).length() <= tol + (x.normal - y.normal).length() * lever,
                "{what}: position {x:?} vs {y:?}"
            );
            assert!(
                (x.normal - y.normal).length() <= 1e-6 || d <= tol,
                "{what}: normal"
            );
        }
        _ => assert!(
            (reach - d).abs() <= tol,
            "{what}: warm and cold disagree on contact"
        ),
    };
    let cold = sphere_polyhedron(c, radius, &p, &pose);
    // Half of the garbage names a plausible feature (kind 0–3, any id), half is any value.
    let g: u32 = u.arbitrary()?;
    let mut cache = SphereCache::from_bits(if g & 1 == 0 { (g >> 1) & 0x3FF } else { g });
    for what in ["garbage cache", "left cache"] {
        same(
            sphere_polyhedron_cached(c, radius, &p, &pose, &mut cache),
            cold,
            d,
            what,
        );
    }
    let step = direction(u)? * (p.bounding_radius() + radius) * unit_range(u, 0.0, 0.2)?;
    for k in 1..=8 {
        let ck = c + step * (k as f64 / 8.0);
        same(
            sphere_polyhedron_cached(ck, radius, &p, &pose, &mut cache),
            sphere_polyhedron(ck, radius, &p, &pose),
            oracle::point_signed_distance(ck, &core, &p, &pose),
            "path",
        );
    }
    Ok(true)
}

/// Decodes a polyhedron and a plane and checks the manifold against the vertex distances.
///
/// Returns true when the input decoded to a finite configuration and every invariant was
/// checked (false: rejected shape, garbage-input smoke run, or bytes ran out).
pub fn check_polyhedron_plane(data: &[u8]) -> bool {
    try_polyhedron_plane(&mut Unstructured::new(data)).unwrap_or(false)
}

fn try_polyhedron_plane(u: &mut Unstructured) -> Result<bool> {
    let scale = 10f64.powi(u.int_in_range(-6i32..=2)?);
    let Some(p) = shape(u, scale)? else {
        return Ok(false);
    };
    let mode = mode(u)?;
    if u.int_in_range(0u8..=7)? == 0 {
        let plane = Plane {
            normal: DVec3::new(raw_f64(u)?, raw_f64(u)?, raw_f64(u)?),
            offset: raw_f64(u)?,
        };
        let mut m = Manifold::new();
        polyhedron_plane(&p, &raw_pose(u)?, &plane, mode, &mut m);
        for c in &m {
            assert!(c.position.is_finite() && c.normal.is_finite() && c.overlap.is_finite());
        }
        return Ok(false);
    }
    let normal = direction(u)?;
    let plane = Plane {
        normal,
        offset: scale * unit_range(u, -1.0, 1.0)?,
    };
    let pose = Pose {
        position: normal * (plane.offset + p.bounding_radius() * unit_range(u, -0.2, 1.1)?),
        rotation: rotation(u)?,
    };
    let smin = p
        .vertices()
        .iter()
        .map(|v| plane.signed_distance(pose.transform_point(*v)))
        .fold(f64::INFINITY, f64::min);
    let want = p.rounding() - smin;
    let tol = 1e-9 * (p.core_radius() + p.rounding() + pose.position.length());
    let mut m = Manifold::new();
    polyhedron_plane(&p, &pose, &plane, mode, &mut m);
    assert_well_formed(&m, "plane");
    if want > tol {
        assert!(!m.is_empty(), "missed plane contact {want}");
        assert!(
            (total(&m) - want).abs() <= tol,
            "overlap {} vs {want}",
            total(&m)
        );
        assert!((m[0].normal - normal).length() < 1e-12);
        for c in &m {
            // Every point lies in the overlap slab, between the plane and the body's reach.
            let s = plane.signed_distance(c.position);
            assert!(
                s <= p.rounding() + tol && s >= -want - tol,
                "point off the slab: {s}"
            );
        }
    } else if want < -tol {
        assert!(m.is_empty());
    }
    Ok(true)
}
