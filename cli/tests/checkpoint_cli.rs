//! Checkpoints of `shearcell run`: a run stopped at its wall-clock limit and continued by the
//! same command, again and again, ends with the files and the state hash of the run that was
//! never interrupted; a damaged checkpoint is refused with a message naming it; bad values of
//! the options give one error line.

mod common;

use common::{shearcell, temp_dir};
use std::path::Path;

/// A 150-particle mix-dense run to 0.06 s (rows every 0.01 s, VTK at 0.02 and 0.05 s) into
/// `out`, with `extra` options.
fn mix_run(out: &Path, extra: &[&str]) -> (i32, String, String) {
    mix_run_to(out, "0.06", extra)
}

/// The same run to `t_end` s.
fn mix_run_to(out: &Path, t_end: &str, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "run",
        "--scenario",
        "mix-dense",
        "--particles",
        "150",
        "--t-end",
        t_end,
        "--quiet",
        "--threads",
        "1",
        "--vtk-times",
        "0.02,0.05",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = shearcell(&args);
    (o.code.unwrap_or(-1), o.stdout, o.stderr)
}

fn summary_hash(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("summary.txt")).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix("state_hash="))
        .unwrap()
        .to_owned()
}

fn read(dir: &Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

#[test]
fn a_run_stopped_and_continued_many_times_equals_the_uninterrupted_run() {
    let whole = temp_dir("whole");
    let (code, _, err) = mix_run(&whole, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(
        !whole.join("checkpoint.snap").exists(),
        "a finished run keeps no checkpoint"
    );

    let pieces = temp_dir("pieces");
    let mut invocations = 0;
    while !pieces.join("summary.txt").exists() {
        // A zero limit stops at the first output row of every invocation.
        let (code, stdout, err) = mix_run(&pieces, &["--wall-limit-minutes", "0"]);
        assert_eq!(code, 0, "{err}");
        invocations += 1;
        if !pieces.join("summary.txt").exists() {
            assert!(stdout.contains("run the same command again"), "{stdout}");
            assert!(pieces.join("checkpoint.snap").exists());
            assert!(pieces.join("checkpoint.txt").exists());
        }
        assert!(invocations < 20, "the run does not progress");
    }
    assert!(invocations >= 5, "only {invocations} invocations");
    assert_eq!(summary_hash(&whole), summary_hash(&pieces));
    for f in [
        "series.csv",
        "rose.csv",
        "vtk/particles.pvd",
        "vtk/spheres_0000.vtp",
        "vtk/polyhedra_0001.vtp",
        "vtk/walls_0001.vtp",
    ] {
        assert!(read(&whole, f) == read(&pieces, f), "{f} differs");
    }
    assert!(!pieces.join("checkpoint.snap").exists());
    assert!(!pieces.join("checkpoint.txt").exists());
}

#[test]
fn a_damaged_checkpoint_is_refused_and_left_in_place() {
    let dir = temp_dir("damaged");
    let (code, _, err) = mix_run(&dir, &["--wall-limit-minutes", "0"]);
    assert_eq!(code, 0, "{err}");
    let snap = dir.join("checkpoint.snap");
    let mut bytes = std::fs::read(&snap).unwrap();
    let k = bytes.len() / 2;
    bytes[k] ^= 0x40;
    std::fs::write(&snap, &bytes).unwrap();
    let series_before = read(&dir, "series.csv");
    let (code, _, err) = mix_run(&dir, &[]);
    assert_ne!(code, 0);
    assert!(
        err.contains("checkpoint") && err.contains("delete"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&snap).unwrap(),
        bytes,
        "the checkpoint was changed"
    );
    assert_eq!(read(&dir, "series.csv"), series_before);
}

#[test]
fn a_checkpoint_of_other_settings_is_not_resumed() {
    let dir = temp_dir("other");
    let (code, _, err) = mix_run(&dir, &["--wall-limit-minutes", "0"]);
    assert_eq!(code, 0, "{err}");
    // Another end time is another run: it starts over and ends like a fresh run.
    let (code, _, err) = mix_run_to(&dir, "0.03", &[]);
    assert_eq!(code, 0, "{err}");
    let fresh = temp_dir("fresh");
    let (code, _, err) = mix_run_to(&fresh, "0.03", &[]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(summary_hash(&dir), summary_hash(&fresh));
    assert!(read(&dir, "series.csv") == read(&fresh, "series.csv"));
}

#[test]
fn bad_checkpoint_options_give_one_error_line() {
    let dir = temp_dir("bad");
    for (option, value) in [
        ("--checkpoint-minutes", "-1"),
        ("--checkpoint-minutes", "nan"),
        ("--wall-limit-minutes", "-0.5"),
        ("--wall-limit-minutes", "inf"),
    ] {
        let word = format!("{option}={value}");
        let (code, _, err) = mix_run(&dir, &[&word]);
        assert_ne!(code, 0, "{option} {value}");
        assert!(err.contains(option), "{option} {value}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}
