//! Binary collisions against the analytic linear spring–dashpot: restitution and contact
//! duration, sphere–sphere and sphere–wall, with and without the zero floor on the normal
//! force; oblique impacts with friction (Chung & Ooi 2011 test 4 style); rolling resistance.

use glam::DVec3;
use shearcell_kernel::law::{self, ContactLaw, NormalDamping};
use shearcell_kernel::{Capacity, CellDef, SphereDef, WallId};
use shearcell_tests::{cell, crossing};

const R: f64 = 2.415e-3;
const RHO: f64 = 2600.0;

fn mass(r: f64) -> f64 {
    RHO * 4.0 / 3.0 * std::f64::consts::PI * r * r * r
}

fn frictionless(e: f64, clip: bool) -> ContactLaw {
    ContactLaw {
        damping: NormalDamping::Restitution(e),
        wall_damping: NormalDamping::Restitution(e),
        friction: 0.0,
        wall_friction: 0.0,
        side_wall_friction: 0.0,
        rolling_friction: 0.0,
        clip_normal_force: clip,
        ..ContactLaw::PAPER
    }
}

fn big_cell(law: ContactLaw) -> CellDef {
    CellDef {
        length_x: 0.1,
        length_y: 0.1,
        bottom_z: 0.0,
        top_z: 0.1,
        law,
        skin: 0.5e-3,
        ..CellDef::default()
    }
}

/// Analytic restitution and duration of a contact of effective mass `m` under `law`.
fn analytic(law: &ContactLaw, m: f64) -> (f64, f64) {
    let k = law.normal_stiffness;
    let NormalDamping::Restitution(e) = law.damping else {
        unreachable!()
    };
    let zeta = law::damping_ratio_for_restitution(e, law.clip_normal_force);
    let c = 2.0 * zeta * (m * k).sqrt();
    let duration = if law.clip_normal_force {
        law::contact_duration_clipped(k, c, m)
    } else {
        law::analytic_contact_duration(k, c, m)
    };
    let restitution = if law.clip_normal_force {
        law::restitution_clipped(zeta)
    } else {
        law::analytic_restitution(k, c, m)
    };
    (restitution, duration)
}

/// Run a head-on collision and return (restitution, contact duration).
fn head_on(law: ContactLaw, fraction: f64, wall: bool, phase: f64) -> (f64, f64, f64, f64) {
    let v0 = 0.1;
    let m = if wall { mass(R) } else { 0.5 * mass(R) };
    let (e_exact, tc_exact) = analytic(&law, m);
    let def = big_cell(law);
    let mut c = cell(&def, Capacity::spheres(4));
    // The first touch falls at a chosen fraction of a step: the dashpot force jumps at
    // touch-down, which makes the error depend on that phase.
    let gap = 0.2 * R + phase * v0 * tc_exact * fraction;
    if wall {
        c.add_sphere(&SphereDef {
            position: DVec3::new(0.05, 0.05, R + gap),
            radius: R,
            velocity: DVec3::new(0.0, 0.0, -v0),
            ..SphereDef::default()
        })
        .unwrap();
    } else {
        for s in [-1.0, 1.0] {
            c.add_sphere(&SphereDef {
                position: DVec3::new(0.05 + s * (R + 0.5 * gap), 0.05, 0.05),
                radius: R,
                velocity: DVec3::new(-s * 0.5 * v0, 0.0, 0.0),
                ..SphereDef::default()
            })
            .unwrap();
        }
    }
    c.set_time_step(tc_exact * fraction).unwrap();
    let k = law.normal_stiffness;
    let NormalDamping::Restitution(e) = law.damping else {
        unreachable!()
    };
    let damping =
        2.0 * law::damping_ratio_for_restitution(e, law.clip_normal_force) * (m * k).sqrt();
    // Sample overlap and the unfloored normal force (k δ + c dδ/dt) at every step.
    let mut overlap = Vec::new();
    let mut force = Vec::new();
    let steps = (3.0 * (gap / v0 + tc_exact) / c.time_step()) as usize;
    for _ in 0..steps {
        c.step().unwrap();
        let (d, rate) = if wall {
            let b = c.body(0).unwrap();
            (R - b.position.z, -b.velocity.z)
        } else {
            let (a, b) = (c.body(0).unwrap(), c.body(1).unwrap());
            (
                2.0 * R - (b.position.x - a.position.x),
                a.velocity.x - b.velocity.x,
            )
        };
        overlap.push((c.time(), d));
        force.push((c.time(), k * d + damping * rate));
    }
    let start = crossing(&overlap, true, 0.0).expect("contact starts");
    let end = if law.clip_normal_force {
        crossing(&force, false, start).expect("force returns to zero")
    } else {
        crossing(&overlap, false, start).expect("overlap closes")
    };
    let v_after = if wall {
        c.body(0).unwrap().velocity.z
    } else {
        c.body(1).unwrap().velocity.x - c.body(0).unwrap().velocity.x
    };
    (v_after / v0, end - start, e_exact, tc_exact)
}

fn check_convergence(law: ContactLaw, wall: bool) {
    let mut previous = (f64::INFINITY, f64::INFINITY);
    for fraction in [1.0 / 50.0, 1.0 / 100.0, 1.0 / 200.0] {
        // Worst case over eight touch-down phases within a step.
        let (mut err_e, mut err_t) = (0.0f64, 0.0f64);
        for k in 0..8 {
            let (e, tc, e_exact, tc_exact) = head_on(law, fraction, wall, k as f64 / 8.0);
            err_e = err_e.max((e - e_exact).abs() / e_exact);
            err_t = err_t.max((tc - tc_exact).abs() / tc_exact);
        }
        eprintln!(
            "wall={wall} clip={} dt=tc*{fraction}: max error restitution {err_e:.2e}, duration {err_t:.2e}",
            law.clip_normal_force
        );
        assert!(
            err_e <= 0.01,
            "restitution error {err_e} at dt = tc*{fraction}"
        );
        assert!(
            err_t <= 0.01,
            "duration error {err_t} at dt = tc*{fraction}"
        );
        assert!(
            err_e < previous.0 || err_e < 1e-6,
            "restitution error must shrink with dt"
        );
        assert!(
            err_t < previous.1 || err_t < 1e-6,
            "duration error must shrink with dt"
        );
        previous = (err_e, err_t);
    }
}

#[test]
fn sphere_sphere_restitution_and_duration() {
    for clip in [false, true] {
        for e in [0.5, 0.9] {
            check_convergence(frictionless(e, clip), false);
        }
    }
}

#[test]
fn sphere_wall_restitution_and_duration() {
    for clip in [false, true] {
        for e in [0.5, 0.9] {
            check_convergence(frictionless(e, clip), true);
        }
    }
}

/// Oblique impact of a sphere on the bottom wall with incidence speed `v_n` and tangential
/// speed `v_t`; returns rebound (tangential velocity, angular velocity about y).
fn oblique(law: ContactLaw, v_n: f64, v_t: f64) -> (f64, f64) {
    let def = big_cell(law);
    let mut c = cell(&def, Capacity::spheres(4));
    c.add_sphere(&SphereDef {
        position: DVec3::new(0.05, 0.05, R * 1.05),
        radius: R,
        velocity: DVec3::new(v_t, 0.0, -v_n),
        ..SphereDef::default()
    })
    .unwrap();
    let (_, tc) = analytic(&law, mass(R));
    c.set_time_step(tc / 100.0).unwrap();
    let steps = (3.0 * (0.05 * R / v_n + tc) / c.time_step()) as usize;
    c.step_n(steps).unwrap();
    let b = c.body(0).unwrap();
    assert!(b.position.z > R, "the sphere has left the wall");
    (b.velocity.x, b.angular_velocity.y)
}

#[test]
fn oblique_impact_sliding_matches_rigid_body_impulse() {
    // Gross sliding: the friction impulse is mu (1 + e) m v_n, so v_t' = v_t - mu (1+e) v_n
    // and omega' = 5/2 mu (1+e) v_n / R (rigid-body result). The tangential spring needs a
    // short while after touch-down to load up to the Coulomb limit; this stick phase, and so
    // the deficit of friction impulse, shrinks as the incidence angle grows.
    let mu = 0.3;
    let e = 0.5;
    let law = ContactLaw {
        wall_friction: mu,
        ..frictionless(e, true)
    };
    let v_n = 0.1;
    let mut previous_deficit = f64::INFINITY;
    for angle_deg in [70.0f64, 80.0, 85.0, 88.0] {
        let v_t = v_n * angle_deg.to_radians().tan();
        let (vt_after, w_after) = oblique(law, v_n, v_t);
        let vt_exact = v_t - mu * (1.0 + e) * v_n;
        let w_exact = 2.5 * mu * (1.0 + e) * v_n / R;
        let deficit = (w_exact - w_after) / w_exact;
        eprintln!(
            "angle {angle_deg}: vt {vt_after:.6} (rigid {vt_exact:.6}), w {w_after:.4} \
             (rigid {w_exact:.4}), impulse deficit {deficit:.2e}"
        );
        assert!(
            deficit >= 0.0,
            "friction can only fall short of the Coulomb impulse"
        );
        assert!(
            deficit < previous_deficit,
            "the deficit shrinks with the angle"
        );
        // Tangential and angular velocities come from the same impulse.
        assert!(((v_t - vt_after) / (v_t - vt_exact) - (1.0 - deficit)).abs() < 1e-3);
        if angle_deg >= 80.0 {
            assert!(
                deficit < 0.02,
                "near-rigid-body sliding at {angle_deg} degrees"
            );
        }
        if angle_deg >= 88.0 {
            assert!(deficit < 0.005);
        }
        previous_deficit = deficit;
    }
}

#[test]
fn oblique_impact_sticking_matches_linear_spring_theory() {
    // With k_t = 2/7 k_n and no damping, the tangential and normal contact oscillations have
    // the same frequency for a solid sphere and the ratio |F_t|/F_n stays 2/7 v_t/v_n: below
    // mu the contact sticks throughout and the contact-point tangential velocity reverses,
    // giving v_t' = 3/7 v_t and omega' R = 10/7 v_t (rigid-body theory, with no tangential
    // compliance, would give 5/7 v_t; the compliant model differs by design).
    let mu = 0.9;
    let law = ContactLaw {
        wall_friction: mu,
        ..frictionless(1.0, true)
    };
    let v_n = 0.1;
    for ratio in [0.5, 1.0, 2.0] {
        let v_t = ratio * v_n;
        assert!(2.0 / 7.0 * ratio < mu);
        let (vt_after, w_after) = oblique(law, v_n, v_t);
        eprintln!(
            "v_t/v_n = {ratio}: vt'/vt = {}, w'R/vt = {}",
            vt_after / v_t,
            w_after * R / v_t
        );
        assert!((vt_after / v_t - 3.0 / 7.0).abs() < 0.01);
        assert!((w_after * R / v_t - 10.0 / 7.0).abs() < 0.01);
    }
}

#[test]
fn rolling_resistance_decelerates_a_rolling_sphere() {
    // A sphere rolling without slipping on the bottom wall under gravity g: with the rolling
    // spring saturated, M_r = mu_r R F_n and the deceleration is mu_r g / (1 + I/(m R^2)).
    let mu_r = 0.05;
    let g = 9.81;
    let law = ContactLaw {
        wall_friction: 0.9,
        friction: 0.6,
        rolling_friction: mu_r,
        rolling_damping_ratio: 0.3,
        ..frictionless(0.5, true)
    };
    let mut def = big_cell(law);
    def.gravity = DVec3::new(0.0, 0.0, -g);
    let mut c = cell(&def, Capacity::spheres(4));
    let m = mass(R);
    let k = law.normal_stiffness;
    let rest = R - m * g / k;
    let v0 = 0.05;
    c.add_sphere(&SphereDef {
        position: DVec3::new(0.05, 0.05, rest),
        radius: R,
        velocity: DVec3::new(v0, 0.0, 0.0),
        angular_velocity: DVec3::new(0.0, v0 / R, 0.0),
        ..SphereDef::default()
    })
    .unwrap();
    c.set_time_step(c.stable_time_step() * 0.2).unwrap();
    // The undamped tangential spring makes v and omega R oscillate about each other; the
    // angular momentum about the contact point, m v R + I omega, changes only by the rolling
    // torque. Its velocity equivalent u = (v + 0.4 omega R) / 1.4 decelerates at
    // mu_r g / 1.4.
    let u = |c: &shearcell_kernel::ShearCell<_>| {
        let b = c.body(0).unwrap();
        (b.velocity.x + 0.4 * b.angular_velocity.y * R) / 1.4
    };
    c.step_n((0.01 / c.time_step()) as usize).unwrap();
    let (t0, u0) = (c.time(), u(&c));
    let mut max_slip: f64 = 0.0;
    for _ in 0..50 {
        c.step_n((0.001 / c.time_step()) as usize).unwrap();
        let b = c.body(0).unwrap();
        max_slip = max_slip.max((b.velocity.x - b.angular_velocity.y * R).abs());
        let f = c.wall(WallId::Bottom).force;
        assert!(f.x.abs() < 0.9 * f.z.abs(), "the sphere must not slide");
    }
    let (t1, u1) = (c.time(), u(&c));
    let decel = (u0 - u1) / (t1 - t0);
    let expected = mu_r * g / 1.4;
    eprintln!("deceleration {decel} (expected {expected}), max |v - wR| = {max_slip}");
    assert!((decel - expected).abs() < 0.005 * expected);
    assert!(max_slip < 0.05 * v0, "rolling, not sliding");
}

/// A sphere sliding off a rounded tetrahedron's face onto its rounded edge keeps its
/// tangential spring: the surface and its normal are continuous there, so the contact is the
/// same one although the feature pair that carries it changes (face, then edge). The
/// tangential force must not jump at the change (a released spring spun a sphere up to
/// 677 rad/s in the 5000-particle mix run).
#[test]
fn a_sphere_sliding_over_a_polyhedron_edge_keeps_its_tangential_spring() {
    use shearcell_kernel::contact::ManifoldMode;
    use shearcell_kernel::pair::{PairBody, PairParams, ShapeHistory, shape_pair};
    use shearcell_kernel::shape::polyhedron::ConvexPolyhedron;
    let tetra = ConvexPolyhedron::paper_tetrahedron();
    let law = ContactLaw::PAPER;
    let dt = 1e-5;
    let params = PairParams::new(&law, dt, ManifoldMode::MultiPoint, true).unwrap();
    // Face 0, one of its edges, and the in-face direction across that edge.
    let nf = tetra.face_normal(0);
    let fv = tetra.face_vertices(0);
    let v = tetra.vertices();
    let (e0, e1) = (v[fv[0] as usize], v[fv[1] as usize]);
    let centroid = fv.iter().map(|&k| v[k as usize]).sum::<DVec3>() / fv.len() as f64;
    let mid = 0.5 * (e0 + e1);
    let mut m = (e1 - e0).cross(nf).normalize();
    if m.dot(mid - centroid) < 0.0 {
        m = -m;
    }
    let r = R;
    let overlap = 2e-5;
    let h = r + tetra.rounding() - overlap;
    // 1000 steps along the face towards the edge, then 1000 around the edge, 1e-8 m a step.
    let step = 1e-8;
    let mut path: Vec<(DVec3, DVec3)> = Vec::new();
    for k in 0..1000 {
        let s = -1e-5 + step * k as f64;
        path.push((mid + m * s + nf * h, nf));
    }
    for k in 1..=1000 {
        let theta = step * k as f64 / h;
        let n = nf * theta.cos() + m * theta.sin();
        path.push((mid + n * h, n));
    }
    let b = PairBody {
        position: DVec3::ZERO,
        orientation: glam::DQuat::IDENTITY,
        velocity: DVec3::ZERO,
        angular_velocity: DVec3::ZERO,
        half_velocity: DVec3::ZERO,
        half_angular_velocity: DVec3::ZERO,
        radius: tetra.bounding_radius(),
        mass: tetra.mass(RHO),
        inertia: tetra.principal_inertia(RHO),
    };
    let mut history = ShapeHistory::default();
    let mut forces = Vec::new();
    for w in path.windows(2) {
        let ((x, n), (x_next, _)) = (w[0], w[1]);
        let velocity = (x_next - x) / dt;
        let a = PairBody {
            velocity,
            half_velocity: velocity,
            ..PairBody::sphere(x, r, mass(r), 0.4 * mass(r) * r * r)
        };
        let f = shape_pair(&params, &a, None, &b, Some(&tetra), &mut history, true)
            .expect("in contact");
        assert!((f.overlap - overlap).abs() < 1e-9, "overlap {}", f.overlap);
        forces.push((f.force - n * f.force.dot(n)).length());
    }
    let largest = forces.iter().copied().fold(0.0, f64::max);
    // The spring has built up before the edge (1e-5 m of slip at k_t).
    assert!(largest > 0.05, "tangential force {largest} N");
    let jump = forces
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    assert!(
        jump < 0.01 * largest,
        "tangential force jumps by {jump} of {largest} N"
    );
}
