//! `shearcell run` and `shearcell peer-scene` from the command line: a short real run writes
//! its files; bad options and values give one clear error line and a non-zero exit.

use shearcell_cli::series::Column;
use shearcell_cli::summary::RunName;
use std::path::{Path, PathBuf};
use std::process::Command;

fn shearcell(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_shearcell"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shearcell-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A 60-particle spheres-loose run to 0.05 s on `threads` threads into a fresh `out`.
fn short_run(out: &Path, vtk_times: &str, threads: &str) -> (i32, String, String) {
    let _ = std::fs::remove_dir_all(out);
    shearcell(&[
        "run",
        "--scenario",
        "spheres-loose",
        "--particles",
        "60",
        "--t-end",
        "0.05",
        "--quiet",
        "--vtk-times",
        vtk_times,
        "--threads",
        threads,
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn a_short_run_writes_series_figure_vtk_and_summary() {
    let out = temp_dir("run");
    let (code, stdout, stderr) = short_run(&out, "0.0,0.05", "2");
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("state_hash="));
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let header: Vec<&str> = series.lines().next().unwrap().split(',').collect();
    let columns: Vec<&str> = Column::ALL.iter().map(|c| c.name()).collect();
    assert_eq!(header, columns);
    assert!(series.lines().count() > 3);
    for f in [
        "figure.svg",
        "figure_full.svg",
        "summary.txt",
        "vtk/particles.pvd",
        "vtk/spheres_0000.vtp",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // The figures are titled by the run, not by its directory.
    let name = RunName::read(&out).expect("summary.txt names the run");
    assert_eq!(name.label(), "spheres-loose, 60 particles, seed 1");
    let svg = std::fs::read_to_string(out.join("figure.svg")).unwrap();
    assert!(svg.contains(&name.label()));
    assert!(!svg.contains(out.to_str().unwrap()));
    // `shearcell figure` redraws them with the same title; without a summary.txt the title is
    // the series' file stem.
    let redraw = |title: &str| {
        let (code, _, stderr) = shearcell(&["figure", "--run", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{stderr}");
        let svg = std::fs::read_to_string(out.join("figure_full.svg")).unwrap();
        assert!(svg.contains(&format!("{title} (whole run)")), "{title}");
        assert!(!svg.contains(out.to_str().unwrap()));
    };
    redraw(&name.label());
    std::fs::rename(out.join("summary.txt"), out.join("summary.bak")).unwrap();
    redraw("series");
    // The same run on one thread gives the same bits.
    let out1 = temp_dir("run1");
    let (code, stdout1, _) = short_run(&out1, "0.0", "1");
    assert_eq!(code, 0);
    let hash = |s: &str| {
        s.lines()
            .find(|l| l.starts_with("state_hash="))
            .map(str::to_owned)
    };
    assert_eq!(hash(&stdout), hash(&stdout1));
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&out1);
}

#[test]
fn bad_options_give_one_error_line_and_a_nonzero_exit() {
    let out = temp_dir("bad");
    let dir = out.to_str().unwrap();
    let cases: &[&[&str]] = &[
        &[
            "run",
            "--scenario",
            "spheres-dense",
            "--particles",
            "-5",
            "--out",
            dir,
        ],
        &["run", "--scenario", "cubes", "--out", dir],
        &["run", "--t-end", "nan", "--out", dir],
        &["run", "--t-end", "-1", "--out", dir],
        &["run", "--output-interval", "0", "--out", dir],
        &["run", "--friction", "-0.5", "--out", dir],
        &["run", "--friction", "nan", "--out", dir],
        &["run", "--no-such-option"],
        &["peer-scene", "--packing", "/nonexistent/packing.csv"],
        &[
            "peer-scene",
            "--packing",
            "/nonexistent/packing.csv",
            "--dt",
            "-1",
        ],
        &["bench", "--suite", "everything"],
        &["frobnicate"],
    ];
    for args in cases {
        let (code, _, stderr) = shearcell(args);
        assert_ne!(code, 0, "{args:?}");
        let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 1, "{args:?}: {stderr}");
        assert!(lines[0].starts_with("shearcell: "), "{args:?}: {stderr}");
    }
}

#[test]
fn a_cell_larger_than_the_machine_is_refused_before_allocating() {
    match shearcell_pool::memory::machine_memory() {
        Some(m) if m.available < 280_000_000_000 => {}
        _ => return, // not Linux (nothing to compare with), or a machine that holds it
    }
    let out = temp_dir("huge");
    let dir = out.to_str().unwrap();
    // About 285 GB: the case, which used to allocate until the OOM killer struck.
    let args = ["run", "--particles", "100000000", "--out", dir];
    let (code, _, stderr) = shearcell(&args);
    assert_ne!(code, 0, "{stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(
        lines[0].starts_with("shearcell: error: a cell of 100000000 particles needs "),
        "{stderr}"
    );
    assert!(lines[0].contains("this machine has"), "{stderr}");
    let _ = std::fs::remove_dir_all(&out);
}
