//! `shearcell fit`: recovery of known parameters from synthetic "DEM" series made by the
//! continuum model itself, monotonicity, the η-dependent friction stage, error handling.

mod common;

use common::{Output, shearcell, temp_dir, write_synthetic_dem};
use shearcell_cli::continuum_cmd::{ModelArgs, dem_initial_state, resolve_params};
use shearcell_cli::figure::Table;
use shearcell_cli::fit::{FitOptions, FitParam, Problem, Target, fit};
use shearcell_kernel::continuum::ContinuumParams;
use std::path::{Path, PathBuf};

/// Rows of `fit.csv`: (stage, quantity, start, fitted).
fn read_fit(path: &Path) -> Vec<(String, String, f64, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "stage,quantity,start,fitted,lower,upper"
    );
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            let num = |s: &str| s.parse().unwrap_or(f64::NAN);
            (c[0].into(), c[1].into(), num(c[2]), num(c[3]))
        })
        .collect()
}

fn value(rows: &[(String, String, f64, f64)], stage: &str, q: &str) -> (f64, f64) {
    let r = rows
        .iter()
        .find(|r| r.0 == stage && r.1 == q)
        .unwrap_or_else(|| panic!("no {stage}/{q} in fit.csv"));
    (r.2, r.3)
}

/// `shearcell fit` (with the generator's ηc, dt = 0.02 s and `extra` options) of a
/// synthetic DEM series of `p` written to `dir/series.csv`: the output and its directory.
fn fit_synthetic(dir: &Path, p: &ContinuumParams, extra: &[&str]) -> (Output, PathBuf) {
    let dem = dir.join("series.csv");
    write_synthetic_dem(&dem, p, 0.02, 5.0, |_, _| 0.0);
    let out_dir = dir.join("out");
    let mut args = vec![
        "fit",
        "--dem",
        dem.to_str().unwrap(),
        "--eta-c",
        "0.47", // the generator's; the DEM's final η would be another
        "--dt",
        "0.02",
        "--out",
        out_dir.to_str().unwrap(),
    ];
    args.extend(extra);
    let out = shearcell(&args);
    assert!(out.success, "{}", out.stderr);
    (out, out_dir)
}

/// The dense case with non-default friction, n_str, χz and damping.
fn truth() -> ContinuumParams {
    let mut p = ContinuumParams::paper_dense();
    p.friction = 0.5;
    p.n_str = 3.0;
    p.chi_z = 14.0;
    p.damping_factor = 0.2;
    p
}

#[test]
fn fit_recovers_known_parameters_from_a_synthetic_dem() {
    let dir = temp_dir("fit-recover");
    let (out, out_dir) = fit_synthetic(&dir, &truth(), &["--restarts", "0"]);
    let rows = read_fit(&out_dir.join("fit.csv"));
    let stage = "constant_friction";
    for (name, truth, start, tolerance) in [
        ("friction", 0.5, 0.4, 1e-5),
        ("n_str", 3.0, 1.5, 1e-5),
        ("chi_z", 14.0, 9.0, 1e-5),
        ("damping", 0.2, 0.1, 1e-5),
    ] {
        let (s, f) = value(&rows, stage, name);
        assert_eq!(s, start, "{name} starts at the paper's value");
        assert!(
            (f - truth).abs() <= tolerance * truth,
            "{name}: fitted {f}, true {truth}"
        );
    }
    let (start_res, fitted_res) = value(&rows, stage, "residual");
    assert!(start_res > 1.0, "{start_res}");
    assert!(fitted_res < 1e-6 * start_res, "{fitted_res}");

    // The printed command reproduces the fitted run written next to fit.csv, byte for byte.
    let line = out
        .stdout
        .lines()
        .find_map(|l| l.strip_prefix("reproduce: shearcell "))
        .expect("a reproduce line");
    let again = dir.join("again");
    let mut args: Vec<String> = line
        .trim_end_matches(" --out DIR")
        .split(' ')
        .map(String::from)
        .collect();
    args.extend(["--out".into(), again.to_str().unwrap().into()]);
    let rerun = shearcell(&args);
    assert!(rerun.success, "{}", rerun.stderr);
    for file in ["continuum.csv", "profile.csv"] {
        assert_eq!(
            std::fs::read(out_dir.join(file)).unwrap(),
            std::fs::read(again.join(file)).unwrap(),
            "{file}"
        );
    }
    let fitted = Table::from_csv(&out_dir.join("continuum.csv")).unwrap();
    assert!(
        fitted
            .column("ratio_xz_zz")
            .unwrap()
            .iter()
            .any(|&r| r > 0.4)
    );
    let svg = std::fs::read_to_string(out_dir.join("figure.svg")).unwrap();
    assert!(svg.contains("DEM"));
    // The title names the fitted case and the series (no summary.txt: its file stem), not
    // the directory it was read from.
    assert!(
        svg.contains("Continuum fit (dense case) to series: friction = 0.5000"),
        "{svg:.400}"
    );
    assert!(!svg.contains(dir.to_str().unwrap()));
}

/// The paper's four fitted parameters.
const FOUR: [FitParam; 4] = [
    FitParam::Friction,
    FitParam::NStr,
    FitParam::ChiZ,
    FitParam::Damping,
];

/// The model options with the generator's ηc (the DEM's final η would be another).
fn eta_c_047() -> ModelArgs {
    ModelArgs {
        eta_c: Some(0.47),
        ..ModelArgs::default()
    }
}

/// A budget of one start of `max_evaluations` continuum runs, no deadline.
fn one_start(max_evaluations: usize) -> FitOptions {
    FitOptions {
        restarts: 0,
        max_evaluations,
        deadline: None,
    }
}

/// Problem against a synthetic DEM made with `p` plus deterministic noise of the given
/// amplitudes (σxz/σzz, σzz in Pa, η, degrees), fitting `free`.
fn problem(
    dir: &Path,
    p: &ContinuumParams,
    noise: [f64; 4],
    free: Vec<FitParam>,
    model: ModelArgs,
) -> Problem {
    let dem = dir.join("series.csv");
    // A fixed pseudo-random sequence in [-1, 1].
    let wobble = |i: usize, k: usize| {
        let x = ((i * 7919 + k * 104_729) as f64 * 0.618_033_988_75).fract();
        noise[k] * (2.0 * x - 1.0)
    };
    write_synthetic_dem(&dem, p, 0.02, 5.0, wobble);
    let table = Table::from_csv(&dem).unwrap();
    let init = dem_initial_state(&table, 3.0).unwrap();
    let base = resolve_params("dense", 11, 1, Some(&init), &model).unwrap();
    let target =
        Target::from_table(&table, 3.0, init.t_last, 80, base.external_load, [1.0; 4]).unwrap();
    Problem::new(base, free, target, 0.02)
}

#[test]
fn the_fit_never_ends_above_its_start_and_its_cost_is_real() {
    let dir = temp_dir("fit-monotone");
    let pr = problem(
        &dir,
        &truth(),
        [0.02, 80.0, 0.001, 2.0],
        FOUR.to_vec(),
        eta_c_047(),
    );
    let opts = one_start(60);
    let paper = pr.start();
    let starts = [
        paper.clone(),
        vec![0.5, 3.0, 14.0, 0.2],     // the truth (not the optimum: noise)
        pr.lower.clone(),              // a corner of the box
        pr.upper.clone(),              // the opposite corner
        vec![0.01, 1.5, 9.0, 0.1],     // below the friction bound: projected onto it
        vec![0.9, 19.0, 190.0, 0.002], // far away
    ];
    for start in &starts {
        let o = fit(&pr, start, &opts);
        assert!(
            o.cost <= o.start_cost,
            "{start:?}: {} > {}",
            o.cost,
            o.start_cost
        );
        assert_eq!(
            o.cost,
            pr.cost(&o.x),
            "{start:?}: the reported cost is the cost at x"
        );
        assert_eq!(o.start_cost, pr.cost(&o.start));
        for (j, &v) in o.x.iter().enumerate() {
            assert!(v >= pr.lower[j] && v <= pr.upper[j]);
        }
        assert!(o.evaluations <= opts.max_evaluations);
    }
    // From the paper's values the noisy fit still lands near the truth.
    let o = fit(
        &pr,
        &paper,
        &FitOptions {
            max_evaluations: 400,
            ..opts
        },
    );
    assert!(o.cost < 0.05 * o.start_cost, "{o:?}");
    for (j, truth) in [0.5, 3.0, 14.0, 0.2].iter().enumerate() {
        assert!((o.x[j] - truth).abs() < 0.1 * truth, "{:?}", o.x);
    }
}

#[test]
fn eta_c_is_fitted_from_the_dem_final_fraction_as_start() {
    let dir = temp_dir("fit-etac");
    let mut p = truth();
    p.eta_c = 0.475;
    let free = vec![
        FitParam::Friction,
        FitParam::ChiZ,
        FitParam::Damping,
        FitParam::EtaC,
    ];
    let model = ModelArgs {
        n_str: Some(3.0), // the truth's; not fitted here
        ..ModelArgs::default()
    };
    let pr = problem(&dir, &p, [0.0; 4], free, model);
    // ηc starts at the DEM's final solid fraction, not at 0.475.
    let start = pr.start();
    assert!((start[3] - 0.475).abs() > 0.003, "{start:?}");
    let opts = one_start(300);
    let o = fit(&pr, &start, &opts);
    assert!(o.cost <= 1e-18 * o.start_cost, "{o:?}");
    for (j, truth) in [0.5, 14.0, 0.2, 0.475].iter().enumerate() {
        assert!((o.x[j] - truth).abs() < 1e-6 * truth, "{:?} ({o:?})", o.x);
    }
}

#[test]
fn restarts_rescue_a_start_where_the_minimiser_stalls() {
    let dir = temp_dir("fit-restarts");
    let pr = problem(&dir, &truth(), [0.0; 4], FOUR.to_vec(), eta_c_047());
    // From the upper corner of the box a single descent stalls far from the truth.
    let start = pr.upper.clone();
    let opts = one_start(400);
    let alone = fit(&pr, &start, &opts);
    assert!(alone.cost > 0.1 && alone.starts == 1, "{alone:?}");
    // Halton restarts find it; the result reports which start won.
    let with = fit(
        &pr,
        &start,
        &FitOptions {
            restarts: 4,
            ..opts
        },
    );
    assert!(with.starts == 5 && with.best_start > 0, "{with:?}");
    assert_eq!(with.start_cost, alone.start_cost);
    for (j, truth) in [0.5, 3.0, 14.0, 0.2].iter().enumerate() {
        assert!((with.x[j] - truth).abs() < 1e-6 * truth, "{:?}", with.x);
    }
    // A deadline already passed stops after the first descent's first check.
    let late = fit(
        &pr,
        &start,
        &FitOptions {
            restarts: 4,
            deadline: Some(std::time::Instant::now()),
            ..opts
        },
    );
    assert_eq!((late.starts, late.evaluations), (1, 1));
    assert_eq!(late.cost, late.start_cost);
}

#[test]
fn eta_dependent_friction_is_found_when_the_dem_has_it() {
    let dir = temp_dir("fit-slope");
    let mut p = truth();
    p.friction_slope = 6.0; // μ = 0.5 + 6 (η − ηc): 0.644 at η0 = 0.494
    // A summary.txt beside the series names the run in the titles.
    std::fs::write(
        dir.join("summary.txt"),
        "scenario=mix-loose\nparticles=300\nseed=4\nk0=0.6600\n",
    )
    .unwrap();
    let (_, out_dir) = fit_synthetic(&dir, &p, &["--restarts", "1", "--eta-dependent-friction"]);
    let rows = read_fit(&out_dir.join("fit.csv"));
    let (_, constant) = value(&rows, "constant_friction", "residual");
    let (start, variable) = value(&rows, "eta_dependent_friction", "residual");
    assert_eq!(
        start, constant,
        "the second stage starts from the first's result"
    );
    assert!(
        constant > 0.01,
        "a constant friction cannot match: {constant}"
    );
    assert!(variable < 1e-4 * constant, "{variable} vs {constant}");
    let (slope_start, slope) = value(&rows, "eta_dependent_friction", "friction_slope");
    assert_eq!(slope_start, 0.0);
    assert!((slope - 6.0).abs() < 1e-3, "{slope}");
    let (_, mu) = value(&rows, "eta_dependent_friction", "friction");
    assert!((mu - 0.5).abs() < 1e-4, "{mu}");
    let report = std::fs::read_to_string(out_dir.join("fit.txt")).unwrap();
    assert!(report.contains("η-dependent friction lowers the residual"));
    let svg = std::fs::read_to_string(out_dir.join("eta_friction_figure.svg")).unwrap();
    assert!(
        svg.contains("Continuum fit with μ(η) (dense case) to mix-loose, 300 particles, seed 4: ")
    );
    let svg = std::fs::read_to_string(out_dir.join("figure.svg")).unwrap();
    assert!(svg.contains("Continuum fit (dense case) to mix-loose, 300 particles, seed 4: "));
    assert!(out_dir.join("eta_friction_continuum.csv").exists());
}

#[test]
fn bad_fit_inputs_give_one_error_line() {
    let dir = temp_dir("fit-bad");
    let dem = dir.join("series.csv");
    write_synthetic_dem(&dem, &truth(), 0.05, 3.5, |_, _| 0.0);
    let no_angle = dir.join("no_angle.csv");
    let text = std::fs::read_to_string(&dem).unwrap();
    std::fs::write(&no_angle, text.replace("angle_stress_deg", "angle_x")).unwrap();
    let d = dem.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--params", "friction,gravity"],
            "unknown parameter 'gravity'",
        ),
        (vec!["--weights", "1,1,1"], "--weights needs 4"),
        (vec!["--weights", "0,0,0,0"], "--weights needs 4"),
        (
            vec![
                "--params",
                "friction,friction_slope",
                "--eta-dependent-friction",
            ],
            "leave it out of --params",
        ),
        (vec!["--bound", "chi_z=5"], "expected NAME=LO:HI"),
        (vec!["--bound", "chi_z=9:1"], "LO ≤ HI"),
        (vec!["--t-end", "2.5"], "empty fit window"),
        (vec!["--samples", "1"], "--samples must be at least 2"),
        (vec!["--case", "sandy"], "unknown case 'sandy'"),
    ];
    let out = dir.join("out");
    for (extra, expect) in cases {
        let mut args = vec!["fit", "--dem", d, "--out", out.to_str().unwrap()];
        args.extend(extra);
        let o = shearcell(&args);
        assert!(!o.success && o.code == Some(1), "{args:?}");
        let lines: Vec<&str> = o.stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{args:?}: {}", o.stderr);
        assert!(
            lines[0].starts_with("shearcell: error: ") && lines[0].contains(expect),
            "{args:?}: {}",
            lines[0]
        );
    }
    let o = shearcell(&["fit", "--dem", no_angle.to_str().unwrap(), "--out", "x"]);
    assert!(!o.success && o.stderr.contains("no column 'angle_stress_deg'"));
    assert_eq!(o.stderr.lines().count(), 1);
    let o = shearcell(&["fit", "--out", "x"]);
    assert!(!o.success && o.stderr.lines().count() == 1, "{}", o.stderr); // --dem is required
}
