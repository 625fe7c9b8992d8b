//! Physics checks of the continuum model (Section 3 of the paper). Each runs in well under a
//! second in the test profile.

use shearcell_kernel::continuum::plasticity::{
    effective_modulus, friction_coefficient, mohr_coulomb_limit, mohr_radius,
};
use shearcell_kernel::continuum::{
    ContinuumCell, ContinuumMeasurement, ContinuumParams, RowProfile, buffer_len,
};

type Cell = ContinuumCell<Vec<f64>>;

fn cell(p: ContinuumParams) -> Cell {
    ContinuumCell::new(p, vec![0.0; buffer_len(p.columns, p.rows)]).expect("valid parameters")
}

/// Step to `t_end` with `dt`, calling `each` after every step.
fn run(c: &mut Cell, t_end: f64, dt: f64, mut each: impl FnMut(&Cell)) {
    let n = ((t_end - c.time()) / dt).round() as u64;
    for _ in 0..n {
        c.step(dt).expect("step");
        each(c);
    }
}

/// Refine the paper grid by `r`, keeping the height and the boundary-layer thickness.
fn refined(mut p: ContinuumParams, r: usize) -> ContinuumParams {
    p.rows *= r;
    p.boundary_rows *= r;
    p.cell_size /= r as f64;
    p.columns = 1;
    p
}

fn profile(c: &Cell, column: usize) -> Vec<RowProfile> {
    let mut rows = vec![RowProfile::default(); c.params().rows];
    c.profile(column, &mut rows).unwrap();
    rows
}

fn bits(rows: &[RowProfile]) -> Vec<u64> {
    rows.iter()
        .flat_map(|r| {
            [
                r.eta,
                r.u_x,
                r.u_z,
                r.sigma_xx,
                r.sigma_zz,
                r.sigma_xz,
                r.strain_xx,
                r.strain_zz,
                r.strain_xz,
            ]
        })
        .map(f64::to_bits)
        .collect()
}

#[test]
fn columns_stay_bit_identical_and_results_do_not_depend_on_their_number() {
    let mut p = ContinuumParams::paper_dense();
    p.columns = 4;
    let mut wide = cell(p);
    p.columns = 1;
    let mut narrow = cell(p);
    let dt = 0.02;
    let mut checked = 0;
    while wide.time() < 6.0 - 1e-9 {
        wide.step(dt).unwrap();
        narrow.step(dt).unwrap();
        let first = bits(&profile(&wide, 0));
        for col in 1..4 {
            assert_eq!(
                bits(&profile(&wide, col)),
                first,
                "column {col} at t = {}",
                wide.time()
            );
        }
        assert_eq!(
            bits(&profile(&narrow, 0)),
            first,
            "1 vs 4 columns at t = {}",
            wide.time()
        );
        checked += 1;
    }
    // The run did shear and dilate, so the columns had something to disagree about.
    let m = wide.measure();
    assert!(m.sigma_xz > 1000.0 && m.eta < 0.49, "{m:?}");
    assert_eq!(checked, 300);

    // Long steps from an unsettled state, where the line search rejects trial states (a
    // failed trial once left the columns different).
    let mut p = ContinuumParams::paper_dense();
    p.initial_sigma_zz = 4.0e3;
    let mut c = cell(p);
    while c.time() < 8.0 - 1e-9 {
        c.step(0.5).unwrap();
        let first = bits(&profile(&c, 0));
        for col in 1..p.columns {
            assert_eq!(
                bits(&profile(&c, col)),
                first,
                "column {col} at t = {}",
                c.time()
            );
        }
    }
}

#[test]
fn mass_is_conserved_when_the_top_is_closed() {
    let mut p = ContinuumParams::paper_dense();
    p.mass_flux = false;
    let mut c = cell(p);
    let m0 = c.measure().mass;
    let mut worst = 0.0f64;
    run(&mut c, 12.0, 0.01, |c| {
        worst = worst.max((c.measure().mass - m0).abs() / m0);
    });
    assert!(worst < 1e-13, "relative mass drift {worst:e}");
    // Closed lid: the dilatancy of eq. 6 cannot expand the sample, so the vertical stress
    // builds up instead of the solid fraction falling.
    // (The sample still loosens a little, at the expense of the boundary rows it pushes on.)
    let m = c.measure();
    assert!(m.sigma_zz > 8.0e3, "{m:?}");

    // With the top open the same shear lets mass out (dilation at constant load).
    let mut open = cell(ContinuumParams::paper_dense());
    run(&mut open, 12.0, 0.01, |_| {});
    let mo = open.measure();
    assert!(mo.mass < 0.97 * m0, "{mo:?}");
    assert!(mo.eta < m.eta - 0.01, "{mo:?}");
    assert!((mo.sigma_zz - 5.0e3).abs() < 1.0, "{mo:?}");
}

#[test]
fn one_dimensional_compression_follows_e_star_and_poisson() {
    let mut p = ContinuumParams::paper_dense();
    p.shear_start = 1.0e3; // no shear in this test
    let (e, nu, n) = (p.youngs_modulus, p.poisson_ratio, p.n_str);
    let mut c = cell(p);
    run(&mut c, 1.0, 0.01, |_| {});
    let before = profile(&c, 0);
    // A slow ramp of the load (quasi-static): in a fast load step the η gradients of the
    // passing waves are carried with the mass flux while the stress is not (the paper's model
    // has no stress advection), which spoils the σ–η relation checked below at ~1e-5.
    for k in 1..=300 {
        c.set_external_load(5.0e3 + 1.0e3 * k as f64 / 300.0)
            .unwrap();
        c.step(0.01).unwrap();
    }
    run(&mut c, 8.0, 0.01, |_| {});
    let after = profile(&c, 0);
    let m = c.measure();
    assert!((m.sigma_zz - 6.0e3).abs() < 0.05, "{m:?}");
    // Constrained modulus of E (plane strain), and the integral of dσ = M(η) dη / η with
    // M(η) = M_E (η/ηc)^n: σ1 − σ0 = (M_E / n) ((η1/ηc)^n − (η0/ηc)^n).
    let m_e = e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
    for (j, (b, a)) in before.iter().zip(&after).enumerate() {
        let dszz = a.sigma_zz - b.sigma_zz;
        let dsxx = a.sigma_xx - b.sigma_xx;
        assert!((dszz - 1.0e3).abs() < 0.05, "row {j}: Δσzz = {dszz}");
        assert!(
            (dsxx / dszz - nu / (1.0 - nu)).abs() < 1e-9,
            "row {j}: Δσxx/Δσzz"
        );
        let x = (b.eta / p.eta_c).powf(n) + n * dszz / m_e;
        let eta_pred = p.eta_c * x.powf(1.0 / n);
        let d_eta = a.eta - b.eta;
        assert!(d_eta > 5e-3, "row {j} compacted by {d_eta}");
        // The non-linear modulus matters: a constant E*(η0) would be off by ~2e-5.
        assert!(
            (a.eta - eta_pred).abs() < 1e-6,
            "row {j}: η {} vs {eta_pred}",
            a.eta
        );
        let eta_linear = b.eta * (1.0 + dszz / (effective_modulus(&p, b.eta) * m_e / e));
        assert!((eta_linear - eta_pred).abs() > 1e-5);
    }
}

#[test]
fn elastic_shear_follows_g_star_and_the_mirror_image_is_exact() {
    let mut p = ContinuumParams::paper_dense();
    p.friction = 10.0; // no yield in the window below
    p.chi_z = 0.0; // no dilatancy: η stays η0
    let mut c = cell(p);
    let at = |t: f64, c: &mut Cell| {
        run(c, t, 0.01, |_| {});
        c.measure()
    };
    let m1 = at(4.5, &mut c);
    let m2 = at(5.0, &mut c);
    let g_star = effective_modulus(&p, p.eta0) / (2.0 * (1.0 + p.poisson_ratio));
    let slope = (m2.static_sigma_xz - m1.static_sigma_xz) / 0.5;
    assert!(
        (slope / (g_star * p.shear_rate) - 1.0).abs() < 1e-6,
        "slope {slope}"
    );
    assert!((m2.eta - p.eta0).abs() < 1e-12);
    // Viscous part of the bulk shear stress: μd γ̇.
    let visc = m2.sigma_xz - m2.static_sigma_xz;
    assert!((visc / (p.damping_viscosity() * p.shear_rate) - 1.0).abs() < 1e-6);

    // Mirror image (negative shear rate) of the full model: σxz and u_x flip sign exactly,
    // everything else is the same, and the principal angle becomes 180° − θ.
    let pd = ContinuumParams::paper_dense();
    let mut pm = pd;
    pm.shear_rate = -pd.shear_rate;
    let (mut a, mut b) = (cell(pd), cell(pm));
    run(&mut a, 6.0, 0.02, |_| {});
    run(&mut b, 6.0, 0.02, |_| {});
    for (j, (ra, rb)) in profile(&a, 0).iter().zip(&profile(&b, 0)).enumerate() {
        assert_eq!(ra.eta.to_bits(), rb.eta.to_bits());
        assert_eq!(ra.sigma_zz.to_bits(), rb.sigma_zz.to_bits());
        assert_eq!(ra.u_z.to_bits(), rb.u_z.to_bits());
        // Exact negation (== so that +0 and −0 compare equal on the centre line).
        assert!(ra.sigma_xz == -rb.sigma_xz);
        let sample = j >= pd.boundary_rows && j < pd.rows - pd.boundary_rows;
        assert_eq!(ra.sigma_xz != 0.0, sample, "row {j}");
        assert!(ra.u_x == -rb.u_x);
    }
    let (ma, mb) = (a.measure(), b.measure());
    let (ta, tb) = (
        ma.principal_stress_angle_deg.unwrap(),
        mb.principal_stress_angle_deg.unwrap(),
    );
    assert!((ta + tb - 180.0).abs() < 1e-9, "{ta} {tb}");
    assert!(ma.sigma_xz > 0.0 && ta < 90.0);
}

/// Largest r / r_max over all cells.
fn worst_yield_ratio(c: &Cell) -> f64 {
    let p = *c.params();
    let mut worst = 0.0f64;
    for col in 0..p.columns {
        for r in profile(c, col) {
            let s = [r.sigma_xx, r.sigma_zz, r.sigma_xz];
            let mu = friction_coefficient(&p, r.eta);
            let limit = mohr_coulomb_limit(0.5 * (s[0] + s[1]), mu, p.cohesion);
            worst = worst.max(mohr_radius(s) / limit);
        }
    }
    worst
}

#[test]
fn mohr_coulomb_limit_is_never_exceeded() {
    let mut variable = ContinuumParams::paper_dense();
    variable.friction_slope = 8.0;
    variable.friction_min = 0.3;
    variable.friction_max = 0.6;
    for p in [
        ContinuumParams::paper_dense(),
        ContinuumParams::paper_loose(),
        variable,
    ] {
        let mut c = cell(p);
        let mut worst = 0.0f64;
        run(&mut c, 12.0, 0.02, |c| {
            worst = worst.max(worst_yield_ratio(c))
        });
        assert!(worst <= 1.0 + 1e-12, "r / r_max reached {worst}");
        // The limit was reached, so the check had teeth.
        assert!(worst > 1.0 - 1e-9, "never yielded: {worst}");
    }
}

#[test]
fn solid_fraction_dependent_friction_raises_the_dense_peak() {
    let base = ContinuumParams::paper_dense();
    let mut var = base;
    var.friction_slope = 8.0; // μ = 0.4 + 8 (η − ηc): 0.59 at η0 = 0.494
    var.friction_max = 0.8;
    let peak = |p: ContinuumParams| {
        let mut c = cell(p);
        let mut peak = 0.0f64;
        run(&mut c, 20.0, 0.02, |c| {
            peak = peak.max(c.measure().stress_ratio.unwrap())
        });
        (peak, c.measure())
    };
    let (peak_const, end_const) = peak(base);
    let (peak_var, end_var) = peak(var);
    assert!(peak_var > peak_const + 0.03, "{peak_var} vs {peak_const}");
    // Towards the critical state η → ηc, so μ(η) → μ0 and the ratios come together again.
    let gap = (end_var.stress_ratio.unwrap() - end_const.stress_ratio.unwrap()).abs();
    assert!(gap < 0.01, "{end_var:?}\n{end_const:?}");
}

struct Curves {
    ratio: Vec<f64>,
    szz: Vec<f64>,
    eta: Vec<f64>,
}

fn curves(p: ContinuumParams, dt: f64, t_end: f64, every: f64) -> Curves {
    let mut c = cell(p);
    let mut out = Curves {
        ratio: vec![],
        szz: vec![],
        eta: vec![],
    };
    let k = (every / dt).round() as u64;
    let mut s = 0u64;
    run(&mut c, t_end, dt, |c| {
        s += 1;
        if s.is_multiple_of(k) && s as f64 * dt > p.shear_start + 1e-6 {
            let m = c.measure();
            out.ratio.push(m.stress_ratio.unwrap());
            out.szz.push(m.sigma_zz);
            out.eta.push(m.eta);
        }
    });
    out
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Observed orders `log2(|u1 − u2| / |u2 − u4|)` for the three curves.
fn orders(c: &[Curves; 3]) -> [f64; 3] {
    let o = |f: fn(&Curves) -> &Vec<f64>| {
        (max_diff(f(&c[0]), f(&c[1])) / max_diff(f(&c[1]), f(&c[2]))).log2()
    };
    [o(|c| &c.ratio), o(|c| &c.szz), o(|c| &c.eta)]
}

#[test]
fn response_converges_as_the_sub_cell_and_the_time_step_are_halved() {
    let p = ContinuumParams::paper_dense();
    // Space: 11, 22, 44 rows at a small time step.
    let space = [1, 2, 4].map(|r| curves(refined(p, r), 0.005, 6.0, 0.1));
    let os = orders(&space);
    // Time: dt = 0.04, 0.02, 0.01 s on the paper grid.
    let time = [0.04, 0.02, 0.01].map(|dt| curves(refined(p, 1), dt, 6.0, 0.2));
    let ot = orders(&time);
    println!("observed order in space (σxz/σzz, σzz, η): {os:.2?}");
    println!("observed order in time  (σxz/σzz, σzz, η): {ot:.2?}");
    // Second order in space (stresses at centres, velocities on faces, uniform sample).
    assert!(os[0] > 1.7 && os[1] > 1.7 && os[2] > 1.5, "space {os:?}");
    // In time the Mohr–Coulomb return is a backward-Euler projection: first order for the
    // plastic response (stress ratio, η); σzz, set by the elastic column, is near second.
    assert!(ot[0] > 0.8 && ot[1] > 1.3 && ot[2] > 0.8, "time {ot:?}");
    // And the differences are small in absolute terms at the paper resolution.
    assert!(max_diff(&space[0].ratio, &space[1].ratio) < 1e-4);
    assert!(max_diff(&time[1].ratio, &time[2].ratio) < 1e-3);
}

#[test]
fn implicit_step_is_stable_far_beyond_the_explicit_limit() {
    let p = ContinuumParams::paper_dense();
    let fine = {
        let mut c = cell(p);
        run(&mut c, 20.0, 0.01, |_| {});
        c.measure()
    };
    for dt in [0.25, 1.0] {
        let mut c = cell(p);
        let ratio = dt / c.explicit_time_step_limit();
        assert!(ratio > 18.0, "dt / limit = {ratio}");
        let vmax = p.boundary_speed() * 1.02;
        run(&mut c, 20.0, dt, |c| {
            let m = c.measure();
            assert!(m.sigma_zz.is_finite() && m.eta.is_finite());
            for r in profile(c, 0) {
                assert!(
                    r.u_x.abs() <= vmax,
                    "overshoot {} at t = {}",
                    r.u_x,
                    c.time()
                );
            }
        });
        let m = c.measure();
        let tol = if dt < 0.5 { 1.0 } else { 4.0 };
        assert!(
            (m.stress_ratio.unwrap() - fine.stress_ratio.unwrap()).abs() < 2e-3 * tol,
            "dt {dt}: {m:?} vs {fine:?}"
        );
        assert!(
            (m.eta - fine.eta).abs() < 5e-4 * tol,
            "dt {dt}: η {} vs {}",
            m.eta,
            fine.eta
        );
        assert!(
            (m.sigma_zz - 5.0e3).abs() < 5.0 * tol,
            "dt {dt}: σzz {}",
            m.sigma_zz
        );
    }
}

#[test]
fn long_runs_stay_finite_and_reach_the_critical_fraction() {
    for p in [
        ContinuumParams::paper_dense(),
        ContinuumParams::paper_loose(),
    ] {
        let mut c = cell(p);
        run(&mut c, 200.0, 0.05, |c| {
            let m = c.measure();
            let all = [
                m.sigma_xx,
                m.sigma_zz,
                m.sigma_xz,
                m.eta,
                m.mass,
                m.strain_rate_xz,
            ];
            assert!(all.iter().all(|x| x.is_finite()), "t = {}: {m:?}", c.time());
            for r in profile(c, 0) {
                assert!(bits(&[r]).iter().all(|b| f64::from_bits(*b).is_finite()));
            }
        });
        let m = c.measure();
        assert!(
            (m.eta - p.eta_c).abs() < 1e-3,
            "η {} vs ηc {}",
            m.eta,
            p.eta_c
        );
        assert!(
            (m.principal_stress_angle_deg.unwrap() - 45.0).abs() < 0.1,
            "{m:?}"
        );
    }
}

/// Samples every 0.1 s from 3.0 s (shear start) to 12 s.
fn shear_history(p: ContinuumParams) -> (ContinuumMeasurement, Vec<ContinuumMeasurement>) {
    let mut c = cell(p);
    run(&mut c, 3.0, 0.01, |_| {});
    let start = c.measure();
    let mut out = Vec::new();
    let mut s = 0u32;
    run(&mut c, 12.0, 0.01, |c| {
        s += 1;
        if s.is_multiple_of(10) {
            out.push(c.measure());
        }
    });
    (start, out)
}

fn window(
    h: &[ContinuumMeasurement],
    t0: f64,
    t1: f64,
) -> impl Iterator<Item = &ContinuumMeasurement> {
    h.iter()
        .filter(move |m| m.time > t0 - 1e-9 && m.time < t1 + 1e-9)
}

#[test]
fn dense_case_behaves_as_in_fig_9() {
    let p = ContinuumParams::paper_dense();
    let (start, h) = shear_history(p);
    // Settled state at shear start: σxx = K0 σzz, so the major direction is x (0°).
    assert!((start.sigma_zz - 5.0e3).abs() < 1e-9);
    assert!((start.lateral_ratio.unwrap() - 1.4).abs() < 1e-12);
    assert!(start.principal_stress_angle_deg.unwrap() < 1e-9);
    // σzz rises on shear start, then falls back.
    let peak = window(&h, 3.0, 3.3)
        .map(|m| m.sigma_zz)
        .fold(f64::MIN, f64::max);
    let dip = window(&h, 3.3, 3.6)
        .map(|m| m.sigma_zz)
        .fold(f64::MAX, f64::min);
    assert!(peak > 5.0e3 + 20.0, "peak {peak}");
    assert!(dip < peak - 40.0, "dip {dip}");
    // The principal stress direction rises steadily towards 45°.
    for w in h.windows(2) {
        let (a, b) = (
            w[0].principal_stress_angle_deg.unwrap(),
            w[1].principal_stress_angle_deg.unwrap(),
        );
        assert!(
            b >= a - 1e-9,
            "angle fell from {a} to {b} at t = {}",
            w[1].time
        );
    }
    let end = h.last().unwrap();
    let angle = end.principal_stress_angle_deg.unwrap();
    assert!(angle > 44.5 && angle < 45.0, "{angle}");
    // The strain-rate direction is near 45° once shear has developed (non-coaxial before).
    for m in window(&h, 4.0, 12.0) {
        let a = m.principal_strain_rate_angle_deg.unwrap();
        assert!(
            (a - 45.0).abs() < 7.0,
            "strain-rate angle {a} at {}",
            m.time
        );
    }
    // Dilation: η falls monotonically towards ηc.
    for w in h.windows(2) {
        assert!(w[1].eta <= w[0].eta, "η rose at t = {}", w[1].time);
    }
    assert!(end.eta < p.eta0 - 0.02 && end.eta > p.eta_c, "{end:?}");
    // Shear stress ratio: the Mohr–Coulomb ratio sin φ = 0.371 plus the viscous μd γ̇ / σzz.
    let expected = libm::sin(libm::atan(0.4)) + p.damping_viscosity() * p.shear_rate / 5.0e3;
    assert!(
        (end.stress_ratio.unwrap() - expected).abs() < 3e-3,
        "{end:?}"
    );
}

#[test]
fn loose_case_behaves_as_in_fig_10() {
    let p = ContinuumParams::paper_loose();
    let (start, h) = shear_history(p);
    assert!((start.principal_stress_angle_deg.unwrap() - 90.0).abs() < 1e-9);
    assert!((start.lateral_ratio.unwrap() - 0.66).abs() < 1e-12);
    // Compaction: η rises monotonically.
    for w in h.windows(2) {
        assert!(w[1].eta >= w[0].eta, "η fell at t = {}", w[1].time);
    }
    let end = h.last().unwrap();
    assert!(end.eta > p.eta0 + 0.015 && end.eta < p.eta_c, "{end:?}");
    // The principal stress direction falls from 90° towards 45°.
    for w in h.windows(2) {
        let (a, b) = (
            w[0].principal_stress_angle_deg.unwrap(),
            w[1].principal_stress_angle_deg.unwrap(),
        );
        assert!(
            b <= a + 1e-9,
            "angle rose from {a} to {b} at t = {}",
            w[1].time
        );
    }
    let angle = end.principal_stress_angle_deg.unwrap();
    assert!(angle > 45.0 && angle < 45.5, "{angle}");
    // The normal stresses converge (K0 < 1 → 1).
    assert!(end.lateral_ratio.unwrap() > 0.99, "{end:?}");
    // Opposite sign of (η − ηc) in eq. 6: σzz first dips instead of rising.
    let low = window(&h, 3.0, 3.3)
        .map(|m| m.sigma_zz)
        .fold(f64::MAX, f64::min);
    let high = window(&h, 3.0, 3.3)
        .map(|m| m.sigma_zz)
        .fold(f64::MIN, f64::max);
    assert!(low < 5.0e3 - 15.0 && high < 5.0e3 + 1.0, "{low} {high}");
}

#[test]
fn same_input_gives_the_same_bits() {
    let p = ContinuumParams::paper_loose();
    let (mut a, mut b) = (cell(p), cell(p));
    for _ in 0..500 {
        let ra = a.step(0.01).unwrap();
        let rb = b.step(0.01).unwrap();
        assert_eq!(ra.iterations, rb.iterations);
        assert_eq!(ra.residual.to_bits(), rb.residual.to_bits());
    }
    let sa: Vec<u64> = a.state().iter().map(|x| x.to_bits()).collect();
    let sb: Vec<u64> = b.state().iter().map(|x| x.to_bits()).collect();
    assert_eq!(sa, sb);
    assert_eq!(format!("{:?}", a.measure()), format!("{:?}", b.measure()));
    assert!(a.measure().sigma_xz > 1000.0);
}

#[test]
fn parameter_variants_run_and_keep_their_invariants() {
    type Edit = fn(&mut ContinuumParams);
    let variants: [(&str, Edit); 9] = [
        ("no damping", |p| p.damping_factor = 0.0),
        ("cohesion", |p| p.cohesion = 1.0e3),
        ("chi_x", |p| p.chi_x = 5.0),
        ("backward Euler", |p| p.theta = 1.0),
        ("closed top", |p| p.mass_flux = false),
        ("two boundary rows", |p| {
            p.rows = 13;
            p.boundary_rows = 2;
        }),
        ("friction(eta)", |p| {
            p.friction_slope = 10.0;
            p.friction_min = 0.3; // 0.2 would put the loose K0 = 0.66 outside the limit
            p.friction_max = 0.7;
        }),
        ("stiff and frictional", |p| {
            p.youngs_modulus = 5.0e6;
            p.friction = 1.0;
        }),
        ("settling from 4 kPa", |p| p.initial_sigma_zz = 4.0e3),
    ];
    for (name, edit) in variants {
        for base in [
            ContinuumParams::paper_dense(),
            ContinuumParams::paper_loose(),
        ] {
            let mut p = base;
            edit(&mut p);
            // Without damping (outside the paper's model, which says it is needed) the dense
            // case's yield onset has only inertia to regularise the non-associated eq. 6
            // dilatancy: steps of 0.2 s and 0.5 s there end in a reported non-convergence.
            let long = if p.damping_factor > 0.0 { 0.5 } else { 0.1 };
            for dt in [0.02, long] {
                let mut c = cell(p);
                let mut worst = 0.0f64;
                let n = (15.0 / dt) as u64;
                for _ in 0..n {
                    if let Err(e) = c.step(dt) {
                        panic!("{name}, dt {dt}: {e} at t = {}", c.time());
                    }
                    worst = worst.max(worst_yield_ratio(&c));
                }
                let m = c.measure();
                assert!(worst <= 1.0 + 1e-12, "{name}, dt {dt}: r / r_max = {worst}");
                assert!(
                    m.sigma_xz > 0.0 && m.eta > 0.3 && m.eta < 0.6,
                    "{name}: {m:?}"
                );
                if p.mass_flux && p.damping_factor > 0.0 {
                    assert!((m.sigma_zz - 5.0e3).abs() < 50.0, "{name}, dt {dt}: {m:?}");
                }
            }
        }
    }
}

#[test]
fn damping_stops_the_oscillations() {
    // Range of the sample σzz and of the mid-height u_x over the last 5 s of 15.
    let swing = |damping: f64| {
        let mut p = ContinuumParams::paper_dense();
        p.damping_factor = damping;
        let mut c = cell(p);
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        let (mut ulo, mut uhi) = (f64::MAX, f64::MIN);
        run(&mut c, 15.0, 0.01, |c| {
            if c.time() > 10.0 {
                let s = c.measure().sigma_zz;
                lo = lo.min(s);
                hi = hi.max(s);
                let u = profile(c, 0)[3].u_x;
                ulo = ulo.min(u);
                uhi = uhi.max(u);
            }
        });
        (hi - lo, uhi - ulo)
    };
    let (damped, damped_u) = swing(0.1);
    let (free, free_u) = swing(0.0);
    println!(
        "σzz swing {damped:.3} Pa damped, {free:.1} Pa undamped; u_x swing {damped_u:.2e}, {free_u:.2e} m/s"
    );
    assert!(damped < 2.0, "{damped}");
    assert!(free > 20.0 * damped, "{free} vs {damped}");
    assert!(free_u > 20.0 * damped_u, "{free_u} vs {damped_u}");
}
