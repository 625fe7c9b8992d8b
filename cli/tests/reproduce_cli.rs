//! `shearcell reproduce` end to end at a tiny scale: two 60-sphere scenarios just past shear
//! start write their runs, the paper's continuum cases and report.md, whose rows carry
//! computed verdicts (the mix rows say their runs are missing); a second call finds the
//! finished runs and does not rerun them; bad options give one clear error.

mod common;

use common::{shearcell, temp_dir};

fn reproduce(out: &std::path::Path) -> common::Output {
    reproduce_with(out, &[])
}

fn reproduce_with(out: &std::path::Path, extra: &[&str]) -> common::Output {
    let mut args = vec![
        "reproduce",
        "--out",
        out.to_str().unwrap(),
        "--particles",
        "60",
        "--t-end",
        "3.06",
        "--scenarios",
        "spheres-dense,spheres-loose",
        "--threads",
        "1",
        "--fit-time-limit",
        "1",
        "--quiet",
    ];
    args.extend_from_slice(extra);
    shearcell(&args)
}

#[test]
fn a_tiny_reproduction_writes_its_report_and_resumes_without_rerunning() {
    let out = temp_dir("reproduce");
    let first = reproduce(&out);
    assert!(first.success, "{}", first.stderr);
    for f in [
        "spheres-dense/series.csv",
        "spheres-dense/rose.csv",
        "spheres-dense/rose.svg",
        "spheres-loose/summary.txt",
        "continuum-dense/continuum.csv",
        "continuum-loose/continuum.csv",
        "report.md",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let rows: Vec<&str> = report
        .lines()
        .filter(|l| l.starts_with("| 4 |") || l.starts_with("| 5 |") || l.starts_with("| 7 |"))
        .collect();
    assert!(rows.len() >= 15, "{report}");
    // Fig. 4 needs the mix: missing. Fig. 7 reads the loose spheres alone: a verdict.
    assert!(
        rows.iter()
            .filter(|l| l.starts_with("| 4 |"))
            .all(|l| l.contains("missing run"))
    );
    let fig7: Vec<&&str> = rows.iter().filter(|l| l.starts_with("| 7 |")).collect();
    assert!(
        fig7.iter()
            .any(|l| l.contains("| agree |") || l.contains("| **differ** |")),
        "{report}"
    );
    assert!(report.contains("| mix-dense | **missing**"), "{report}");
    assert!(report.contains("60 particles, seed 1"), "{report}");

    let summary = out.join("spheres-dense/summary.txt");
    let before = std::fs::read_to_string(&summary).unwrap();
    let second = reproduce(&out);
    assert!(second.success, "{}", second.stderr);
    let stdout = &second.stdout;
    assert_eq!(stdout.matches("not rerun").count(), 2, "{stdout}");
    // The summary records the wall time of the run: unchanged, so not run again.
    assert_eq!(std::fs::read_to_string(&summary).unwrap(), before);

    // Stopped at once by the wall-clock limit, then continued: the same runs, bit for bit.
    let pieces = temp_dir("reproduce-pieces");
    let stopped = reproduce_with(&pieces, &["--wall-limit-minutes", "0"]);
    assert!(stopped.success, "{}", stopped.stderr);
    assert!(
        stopped.stdout.contains("run the same command again"),
        "{}",
        stopped.stdout
    );
    assert!(pieces.join("spheres-dense/checkpoint.snap").exists());
    assert!(!pieces.join("report.md").exists());
    let resumed = reproduce(&pieces);
    assert!(resumed.success, "{}", resumed.stderr);
    let hash = |dir: &std::path::Path| {
        let text = std::fs::read_to_string(dir.join("spheres-dense/summary.txt")).unwrap();
        text.lines()
            .find(|l| l.starts_with("state_hash="))
            .unwrap()
            .to_owned()
    };
    assert_eq!(hash(&out), hash(&pieces));
    for f in ["spheres-dense/series.csv", "spheres-loose/series.csv"] {
        assert!(
            std::fs::read(out.join(f)).unwrap() == std::fs::read(pieces.join(f)).unwrap(),
            "{f} differs"
        );
    }
    assert!(!pieces.join("spheres-dense/checkpoint.snap").exists());

    // Another reading of the walls is another run: both are run again, with that reading.
    let rough = reproduce_with(&out, &["--rough-walls", "--side-wall-friction", "0"]);
    assert!(rough.success, "{}", rough.stderr);
    assert_eq!(
        rough.stdout.matches("not rerun").count(),
        0,
        "{}",
        rough.stdout
    );
    let text = std::fs::read_to_string(&summary).unwrap();
    assert!(
        text.contains("reading=side_wall_friction=0 rough_walls"),
        "{text}"
    );
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::remove_dir_all(&pieces).unwrap();
}

#[test]
fn bad_reproduce_options_give_one_clear_error() {
    let out = temp_dir("reproduce-bad");
    for (args, needle) in [
        (
            vec!["--scenarios", "spheres-dense,cubes"],
            "unknown scenario 'cubes'",
        ),
        (vec!["--particles", "0"], "--particles 0"),
        (vec!["--t-end=-1"], "--t-end"),
        (vec!["--checkpoint-minutes=-2"], "--checkpoint-minutes"),
        (vec!["--wall-limit-minutes=nan"], "--wall-limit-minutes"),
        (vec!["--side-wall-friction=-1"], "side_wall_friction"),
    ] {
        let mut all = vec!["reproduce", "--out", out.to_str().unwrap(), "--quiet"];
        all.extend(args);
        let o = shearcell(&all);
        let stderr = &o.stderr;
        assert_eq!(o.code, Some(1), "{stderr}");
        assert!(stderr.contains(needle), "{stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
