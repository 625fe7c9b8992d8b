//! `shearcell continuum`: outputs, agreement with the kernel, initial state from a DEM series,
//! error handling.

mod common;

use common::{param, read_params, shearcell, temp_dir};
use shearcell_cli::continuum_cmd::{
    CONTINUUM_COLUMNS, ModelArgs, PROFILE_COLUMNS, dem_initial_state, resolve_params,
};
use shearcell_cli::figure::Table;
use shearcell_kernel::continuum::{ContinuumCell, ContinuumParams, RowProfile};

/// The figure title: the first text of the SVG.
fn title_of(svg: &str) -> String {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .find(|n| n.has_tag_name("text"))
        .and_then(|n| n.text())
        .unwrap_or("")
        .trim()
        .to_owned()
}

fn bits(v: f64) -> u64 {
    // NaN (an empty cell) compares equal to NaN.
    if v.is_nan() { u64::MAX } else { v.to_bits() }
}

#[test]
fn writes_its_files_and_reproduces_the_kernel_bit_for_bit() {
    let dir = temp_dir("kernel");
    let out = shearcell(&[
        "continuum",
        "--case",
        "loose",
        "--friction",
        "0.45",
        "--chi-z",
        "7",
        "--damping",
        "0.15",
        "--t-end",
        "4.5",
        "--dt",
        "0.02",
        "--output-interval",
        "0.1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.success, "{}", out.stderr);
    assert!(out.stderr.is_empty());

    // The same run through the kernel.
    let mut p = ContinuumParams::paper_loose();
    p.friction = 0.45;
    p.chi_z = 7.0;
    p.damping_factor = 0.15;
    let mut cell = ContinuumCell::new_heap(p).unwrap();
    let mut expected = vec![cell.measure()];
    for step in 1..=225 {
        cell.step(0.02).unwrap();
        if step % 5 == 0 {
            expected.push(cell.measure());
        }
    }

    let table = Table::from_csv(&dir.join("continuum.csv")).unwrap();
    assert_eq!(table.column_names(), CONTINUUM_COLUMNS);
    assert_eq!(table.n_rows(), expected.len()); // t = 0, 0.1, ..., 4.5
    let col = |n: &str| table.column(n).unwrap();
    for (i, m) in expected.iter().enumerate() {
        let o = |v: Option<f64>| v.unwrap_or(f64::NAN);
        let pairs = [
            ("t", m.time),
            ("shear_strain", m.nominal_shear_strain),
            ("sigma_xx", m.sigma_xx),
            ("sigma_zz", m.sigma_zz),
            ("sigma_xz", m.sigma_xz),
            ("static_sigma_xz", m.static_sigma_xz),
            ("strain_rate_xz", m.strain_rate_xz),
            ("angle_stress_deg", o(m.principal_stress_angle_deg)),
            (
                "angle_strain_rate_deg",
                o(m.principal_strain_rate_angle_deg),
            ),
            ("ratio_xz_zz", o(m.stress_ratio)),
            ("ratio_xx_zz", o(m.lateral_ratio)),
            ("solid_fraction", m.eta),
            ("mass", m.mass),
            ("sample_mass", m.sample_mass),
        ];
        for (name, v) in pairs {
            assert_eq!(bits(col(name)[i]), bits(v), "{name} at row {i}");
        }
        // Finite everywhere, except the strain-rate direction at rest (before shear).
        for name in CONTINUUM_COLUMNS {
            let v = col(name)[i];
            let at_rest = *name == "angle_strain_rate_deg" && col("shearing")[i] == 0.0;
            assert!(v.is_finite() || at_rest, "{name} = {v} at row {i}");
        }
    }
    assert_eq!(col("shearing")[29], 0.0); // t = 2.9
    assert_eq!(col("shearing")[31], 1.0); // t = 3.1
    assert!(col("sigma_xz")[45] > 1000.0);

    // Profile at the end, exactly the kernel's.
    let prof = Table::from_csv(&dir.join("profile.csv")).unwrap();
    assert_eq!(prof.column_names(), PROFILE_COLUMNS);
    let mut rows = vec![RowProfile::default(); 11];
    cell.profile(0, &mut rows).unwrap();
    assert_eq!(prof.n_rows(), 11);
    for (j, r) in rows.iter().enumerate() {
        let c = |n: &str| prof.column(n).unwrap()[j];
        assert_eq!(c("row"), j as f64);
        assert_eq!(c("sample"), if j == 0 || j == 10 { 0.0 } else { 1.0 });
        for (name, v) in [
            ("z", r.z),
            ("solid_fraction", r.eta),
            ("u_x", r.u_x),
            ("u_z", r.u_z),
            ("sigma_xx", r.sigma_xx),
            ("sigma_zz", r.sigma_zz),
            ("sigma_xz", r.sigma_xz),
            ("strain_xx", r.strain_xx),
            ("strain_zz", r.strain_zz),
            ("strain_xz", r.strain_xz),
        ] {
            assert_eq!(c(name).to_bits(), v.to_bits(), "{name} at row {j}");
        }
    }

    // params.txt names what was used; the figure is SVG with the four panels.
    let params = read_params(&dir.join("params.txt"));
    assert_eq!(param(&params, "friction"), 0.45);
    assert_eq!(param(&params, "eta0"), 0.435);
    let svg = std::fs::read_to_string(dir.join("figure.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let texts: Vec<&str> = doc.descendants().filter_map(|n| n.text()).collect();
    assert!(texts.iter().any(|t| t.contains("Solid volume fraction")));
    assert!(!texts.iter().any(|t| t.contains("DEM")));
}

/// A hand-made DEM series: rows every 0.01 s to 4 s, the compression stage until 3.0 s, the
/// first shear row (stage 2) at 3.005 s. Values at that row are distinct from their
/// neighbours; the last 10 % of the shear rows have η = 0.5625.
fn synthetic_series(with_stage: bool, with_k0: bool) -> String {
    let mut s = String::from("t,");
    if with_stage {
        s.push_str("stage,");
    }
    s.push_str("sigma_xx,sigma_zz,sigma_xz,ratio_xx_zz,ratio_xz_zz,");
    if with_k0 {
        s.push_str("k0,");
    }
    s.push_str("angle_stress_deg,solid_fraction_region\n");
    let mut times: Vec<f64> = (0..300).map(|i| i as f64 * 0.01).collect();
    times.extend((0..100).map(|i| 3.005 + i as f64 * 0.01)); // 100 shear rows
    for (i, &t) in times.iter().enumerate() {
        let shear = i >= 300;
        let first = i == 300;
        let szz = if first { 5432.1 } else { 5000.0 + i as f64 };
        let ratio = if first { 1.3 } else { 1.1 };
        let eta = if i >= 390 {
            0.5625
        } else if first {
            0.5678
        } else {
            0.58
        };
        s.push_str(&format!("{t},"));
        if with_stage {
            s.push_str(if shear { "2," } else { "1," });
        }
        s.push_str(&format!("{},{szz},100,{ratio},0.02,", ratio * szz));
        if with_k0 {
            s.push_str(if shear { "1.2345," } else { "," });
        }
        s.push_str(&format!("30,{eta}\n"));
    }
    s
}

#[test]
fn dem_series_sets_sigma_zz_k0_eta0_and_eta_c_exactly() {
    let dir = temp_dir("dem");
    let dem = dir.join("series.csv");
    std::fs::write(&dem, synthetic_series(true, true)).unwrap();
    let out_dir = dir.join("out");
    let out = shearcell(&[
        "continuum",
        "--dem",
        dem.to_str().unwrap(),
        "--t-end",
        "3.3",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.success, "{}", out.stderr);
    let params = read_params(&out_dir.join("params.txt"));
    assert_eq!(param(&params, "initial_sigma_zz"), 5432.1);
    assert_eq!(param(&params, "external_load"), 5432.1);
    assert_eq!(param(&params, "k0"), 1.2345); // the k0 column, not ratio_xx_zz (1.3)
    assert_eq!(param(&params, "eta0"), 0.5678);
    assert_eq!(param(&params, "eta_c"), 0.5625);
    assert_eq!(param(&params, "dem_shear_start_t"), 3.005);
    // The run starts from that state and the DEM is overlaid in the figure.
    let table = Table::from_csv(&out_dir.join("continuum.csv")).unwrap();
    let first = |n: &str| table.column(n).unwrap()[0];
    assert!((first("sigma_zz") - 5432.1).abs() < 1e-9);
    assert!((first("ratio_xx_zz") - 1.2345).abs() < 1e-12);
    assert!((first("solid_fraction") - 0.5678).abs() < 1e-12);
    let t = table.column("t").unwrap();
    assert!((t[t.len() - 1] - 3.3).abs() < 1e-9);
    let svg = std::fs::read_to_string(out_dir.join("figure.svg")).unwrap();
    assert!(svg.contains("DEM"));
    // Titled by the series (no summary.txt beside it: its file stem), never by its path.
    assert!(svg.contains("— DEM series"), "{}", title_of(&svg));
    assert!(!svg.contains(dir.to_str().unwrap()));

    // An explicit option wins over the DEM value.
    let out2 = dir.join("out2");
    let out = shearcell(&[
        "continuum",
        "--dem",
        dem.to_str().unwrap(),
        "--t-end",
        "0.5",
        "--eta-c",
        "0.55",
        "--load",
        "5000",
        "--shear-start",
        "2.5",
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert!(out.success, "{}", out.stderr);
    // The stage-2 row still decides, and the mismatch with --shear-start is pointed out.
    assert!(
        out.stdout
            .contains("note: the DEM's shear-start row is at t = 3.005 s")
    );
    let params = read_params(&out2.join("params.txt"));
    assert_eq!(param(&params, "eta_c"), 0.55);
    assert_eq!(param(&params, "external_load"), 5000.0);
    assert_eq!(param(&params, "initial_sigma_zz"), 5432.1);
    assert_eq!(param(&params, "shear_start"), 2.5);
}

#[test]
fn without_stage_or_k0_columns_the_time_and_the_ratio_are_used() {
    let table = Table::from_csv_reader(synthetic_series(false, false).as_bytes()).unwrap();
    let d = dem_initial_state(&table, 3.0).unwrap();
    // First row with t ≥ 3.0 is the one at 3.005; K0 from ratio_xx_zz there.
    assert_eq!((d.row, d.time), (300, 3.005));
    assert_eq!(
        (d.sigma_zz, d.k0, d.k0_column),
        (5432.1, 1.3, "ratio_xx_zz")
    );
    assert_eq!((d.eta0, d.eta_c, d.eta_c_rows), (0.5678, 0.5625, 10));
    assert_eq!(d.t_last, 3.005 + 99.0 * 0.01);
    // With the stage column, stage 2 decides, whatever the shear start time says.
    let table = Table::from_csv_reader(synthetic_series(true, true).as_bytes()).unwrap();
    let d = dem_initial_state(&table, 0.5).unwrap();
    assert_eq!((d.row, d.k0, d.k0_column), (300, 1.2345, "k0"));
    // Without a stage column, the shear start time decides.
    let table = Table::from_csv_reader(synthetic_series(false, true).as_bytes()).unwrap();
    let d = dem_initial_state(&table, 0.5).unwrap();
    assert_eq!((d.row, d.sigma_zz), (50, 5050.0));
    assert!((d.time - 0.5).abs() < 1e-12);
    assert_eq!(d.k0_column, "ratio_xx_zz"); // the k0 column is empty before shear
    // ηc: the last 35 of the 350 rows from there on, 25 at 0.58 and 10 at 0.5625.
    assert_eq!(d.eta_c_rows, 35);
    assert!((d.eta_c - (25.0 * 0.58 + 10.0 * 0.5625) / 35.0).abs() < 1e-12);
    // And the parameters carry them.
    let p = resolve_params("loose", 22, 1, Some(&d), &ModelArgs::default()).unwrap();
    assert_eq!(
        (p.initial_sigma_zz, p.external_load, p.k0),
        (5050.0, 5050.0, 1.1)
    );
    assert_eq!((p.eta0, p.eta_c), (0.58, d.eta_c));
    assert_eq!((p.rows, p.boundary_rows, p.cell_size), (22, 2, 0.05));
    assert_eq!(p.chi_z, 9.0);
}

fn assert_one_error_line(args: &[&str], expect: &str) {
    let out = shearcell(args);
    assert!(!out.success, "{args:?} succeeded");
    assert_ne!(out.code, Some(0));
    let lines: Vec<&str> = out.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: {:?}", out.stderr);
    assert!(
        lines[0].starts_with("shearcell: ") && lines[0].contains(expect),
        "{args:?}: {:?} lacks {expect:?}",
        lines[0]
    );
}

#[test]
fn bad_inputs_give_one_error_line_and_a_failure_exit() {
    let dir = temp_dir("bad");
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let good = dir.join("series.csv");
    std::fs::write(&good, synthetic_series(true, true)).unwrap();
    let no_eta = dir.join("no_eta.csv");
    std::fs::write(&no_eta, "t,stage,sigma_zz,k0\n3.0,2,5000,1.2\n").unwrap();
    let garbage = dir.join("garbage.csv");
    std::fs::write(&garbage, "t,sigma_zz\n0.0,abc\n").unwrap();
    let before = dir.join("before.csv");
    std::fs::write(
        &before,
        "t,stage,sigma_zz,k0,solid_fraction_region\n1.0,1,5000,1.2,0.6\n",
    )
    .unwrap();
    let missing = dir.join("missing.csv");
    let s = |p: &std::path::Path| p.to_str().unwrap().to_owned();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--case".into(), "medium".into()],
            "unknown case 'medium'",
        ),
        (
            vec!["--dt=-0.01".into()],
            "--dt -0.01 must be a positive time",
        ),
        (
            vec!["--dt".into(), "0".into()],
            "--dt 0 must be a positive time",
        ),
        (vec!["--t-end".into(), "nan".into()], "--t-end NaN"),
        (vec!["--rows".into(), "12".into()], "multiple of 11"),
        (
            vec!["--k0".into(), "5".into()],
            "invalid continuum parameters: k0",
        ),
        (vec!["--friction=-1".into()], "friction is out of range"),
        (vec!["--dem".into(), s(&missing)], "cannot read table"),
        (vec!["--dem".into(), s(&garbage)], "is not a number"),
        (
            vec!["--dem".into(), s(&no_eta)],
            "no column 'solid_fraction_region'",
        ),
        (
            vec!["--dem".into(), s(&before)],
            "no row at or after shear start",
        ),
        (vec!["--output-interval".into(), "-1".into()], "shearcell: "),
        (vec!["--frobnicate".into()], "unexpected argument"),
    ];
    for (extra, expect) in cases {
        let mut args: Vec<String> = vec!["continuum".into(), "--out".into(), out.into()];
        args.extend(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_one_error_line(&args, expect);
    }
    // The good file works with the same command line.
    let ok = shearcell(&[
        "continuum",
        "--dem",
        good.to_str().unwrap(),
        "--t-end",
        "0.1",
        "--out",
        out,
    ]);
    assert!(ok.success, "{}", ok.stderr);
}
