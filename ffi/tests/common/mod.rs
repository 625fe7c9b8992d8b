//! Helpers shared by the C-ABI integration tests: paths, compiling and running the C, C++
//! and Fortran examples against the staticlib of this very build, and small scenes.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("ffi/ has a parent")
        .to_path_buf()
}

/// `include/` of the workspace.
pub fn include_dir() -> PathBuf {
    workspace().join("include")
}

/// `c_examples/` of the workspace.
pub fn examples_dir() -> PathBuf {
    workspace().join("c_examples")
}

/// A fresh scratch directory under `CARGO_TARGET_TMPDIR`.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

/// The staticlib built with this test binary: `target/<profile>/deps/libshearcell.a`, beside
/// the test executable (the copy in `target/<profile>/` may be stale).
pub fn staticlib() -> PathBuf {
    let exe = std::env::current_exe().expect("current exe");
    let deps = exe.parent().expect("exe dir");
    let lib = deps.join("libshearcell.a");
    assert!(
        lib.exists(),
        "{} is missing: the ffi crate's staticlib should be built with the tests",
        lib.display()
    );
    lib
}

/// Libraries a Rust staticlib needs on Linux.
pub const SYSTEM_LIBS: [&str; 3] = ["-lm", "-lpthread", "-ldl"];

/// A configured `cc` build for C (`cpp == false`) or C++, outside a build script.
pub fn cc_build(cpp: bool, out_dir: &Path) -> cc::Build {
    let mut b = cc::Build::new();
    b.cpp(cpp)
        .target(env!("SHEARCELL_BUILD_TARGET"))
        .host(env!("SHEARCELL_BUILD_HOST"))
        .opt_level_str(env!("SHEARCELL_BUILD_OPT_LEVEL"))
        .out_dir(out_dir)
        .cargo_metadata(false)
        .cargo_warnings(false)
        .debug(true)
        .warnings(true)
        .extra_warnings(true);
    b
}

/// Compile `sources` (C or C++) into the executable `out`, linked against the staticlib.
/// `std` is e.g. `"c99"` or `"c++11"`; warnings are errors and `-pedantic` is on.
pub fn compile(sources: &[PathBuf], out: &Path, cpp: bool, std: &str, extra: &[&str]) {
    let dir = out.parent().expect("out dir");
    let tool = cc_build(cpp, dir).get_compiler();
    let mut cmd = tool.to_command();
    cmd.arg(format!("-std={std}"))
        .args(["-pedantic", "-Wall", "-Wextra", "-Werror"])
        .arg("-I")
        .arg(include_dir())
        .arg("-I")
        .arg(examples_dir())
        .args(extra)
        .args(sources)
        .arg(staticlib())
        .args(SYSTEM_LIBS)
        .arg("-o")
        .arg(out);
    run_ok(&mut cmd, "compile");
}

/// Compile a C or C++ source to an object only (a header check).
pub fn compile_object(source: &Path, out: &Path, cpp: bool, std: &str) {
    let dir = out.parent().expect("out dir");
    let tool = cc_build(cpp, dir).get_compiler();
    let mut cmd = tool.to_command();
    cmd.arg(format!("-std={std}"))
        .args(["-pedantic", "-Wall", "-Wextra", "-Werror", "-c"])
        .arg("-I")
        .arg(include_dir())
        .arg(source)
        .arg("-o")
        .arg(out);
    run_ok(&mut cmd, "compile");
}

/// Whether `gfortran` runs.
pub fn have_gfortran() -> bool {
    Command::new("gfortran").arg("--version").output().is_ok()
}

/// Compile the Fortran module and `program` into `out`, linked against the staticlib.
pub fn compile_fortran(program: &Path, out: &Path) {
    let dir = out.parent().expect("out dir");
    let module_obj = dir.join("shearcell_mod.o");
    run_ok(
        Command::new("gfortran")
            .args(["-std=f2018", "-Wall", "-Wextra", "-Werror", "-c", "-J"])
            .arg(dir)
            .arg(include_dir().join("shearcell.f90"))
            .arg("-o")
            .arg(&module_obj),
        "gfortran module",
    );
    run_ok(
        Command::new("gfortran")
            .args(["-std=f2018", "-Wall", "-Wextra", "-Werror", "-I"])
            .arg(dir)
            .arg(program)
            .arg(&module_obj)
            .arg(staticlib())
            .args(SYSTEM_LIBS)
            .arg("-o")
            .arg(out),
        "gfortran program",
    );
}

/// Run a command, panicking with its output unless it succeeds; returns stdout.
pub fn run_ok(cmd: &mut Command, what: &str) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot run {cmd:?}: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        out.status.success(),
        "{what} failed ({}): {cmd:?}\n--- stdout\n{stdout}\n--- stderr\n{stderr}",
        out.status
    );
    stdout
}

/// Run an executable with arguments; returns (exit code, stdout, stderr).
pub fn run(exe: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(exe)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", exe.display()));
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Numbers of a CSV or whitespace-separated row (non-numeric fields skipped).
pub fn numbers(line: &str) -> Vec<f64> {
    line.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .filter_map(|s| s.parse::<f64>().ok())
        .collect()
}

/// Assert two rows are equal bit for bit (NaNs must match as NaNs).
pub fn assert_bits_eq(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(
        got.len(),
        want.len(),
        "{what}: {} values, expected {}\n got  {got:?}\n want {want:?}",
        got.len(),
        want.len()
    );
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        let same = g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan());
        assert!(
            same,
            "{what}: value {k} differs: {g:e} vs {w:e} (bits {:#x} vs {:#x})\n got  {got:?}\n want {want:?}",
            g.to_bits(),
            w.to_bits()
        );
    }
}

pub mod boundary;
pub mod header;
