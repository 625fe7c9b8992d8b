//! Compile and run the C, C++ and Fortran examples of `c_examples/` against this build's
//! staticlib, and check their output against the Rust API of the kernel for the same scene,
//! bit for bit (the examples print with 17 significant digits, which round-trips).
//!
//! These tests spawn compilers, so they do not run under Miri.

mod common;

use common::*;
use shearcell_kernel::{
    Buffers, Capacity, CellDef, DMat3, DVec3, Heap, ProtocolRun, SampleDef, Scenario, ShearCell,
    SphereDef, Stage, WallControl, WallId,
};

fn row_major(m: &DMat3) -> [f64; 9] {
    m.transpose().to_cols_array()
}

/// Data rows of an example's output: lines that start with a digit or a sign.
fn data_rows(out: &str, skip_prefix: usize) -> Vec<Vec<f64>> {
    out.lines()
        .filter(|l| {
            let t = l.trim_start();
            t.starts_with(|c: char| c.is_ascii_digit() || c == '-')
        })
        .map(|l| numbers(l)[skip_prefix..].to_vec())
        .collect()
}

/// Compile the example `source` of `c_examples/` (C or C++ in the standard `std`) into a
/// fresh scratch directory; returns the executable.
fn built_example(source: &str, cpp: bool, std: &str, extra: &[&str]) -> std::path::PathBuf {
    let name = source.split('.').next().unwrap();
    let exe = scratch(&format!("example_{name}")).join(name);
    compile(&[examples_dir().join(source)], &exe, cpp, std, extra);
    exe
}

fn heap_cell(def: &CellDef, capacity: Capacity) -> ShearCell<Heap> {
    ShearCell::new(def, Buffers::allocate(&capacity)).expect("valid cell")
}

// ----- spheres_dense.c ---------------------------------------------------------------------

/// What `spheres_dense.c` computes, through the kernel's Rust API.
fn spheres_dense_reference(
    particles: usize,
    t_end: f64,
    interval: f64,
    seed: u64,
    time_scale: f64,
) -> Vec<Vec<f64>> {
    let mut def = SampleDef::scaled(Scenario::SpheresDense, particles);
    def.seed = seed;
    let mut protocol = def.protocol();
    protocol.load_change_time *= time_scale;
    protocol.friction_start_time *= time_scale;
    protocol.shear_start_time *= time_scale;
    let mut cell = heap_cell(&def.cell_def(), Capacity::for_sample(&def));
    def.populate(&mut cell).unwrap();
    let mut run = ProtocolRun::start(protocol, &mut cell).unwrap();
    let dt = cell.time_step();
    let total = (t_end / dt).ceil() as usize;
    let per_row = ((interval / dt).round() as usize).max(1);
    let mut done = 0;
    let mut k0 = false;
    let mut rows = Vec::new();
    while done < total {
        let n = per_row.min(total - done);
        for _ in 0..n {
            run.step(&mut cell).unwrap();
        }
        done += n;
        let region = cell.central_region(0.8).unwrap();
        let m = cell.measure(&region).unwrap();
        let ratios_ok = [m.ratio_xx_zz, m.ratio_yy_zz, m.ratio_xz_zz]
            .iter()
            .all(|r| r.is_finite());
        if run.stage() == Stage::Shear && !k0 && ratios_ok {
            run.record_k0(m.ratio_xx_zz);
            k0 = true;
        }
        let mut row = vec![m.time, run.stage() as u32 as f64];
        row.extend(row_major(&m.stress));
        row.push(m.solid_fraction_region);
        row.push(m.wall_sigma_bottom);
        rows.push(row);
    }
    rows
}

#[test]
#[cfg_attr(miri, ignore = "spawns a C compiler")]
fn spheres_dense_c_matches_the_rust_api_bit_for_bit() {
    let exe = built_example("spheres_dense.c", false, "c99", &[]);
    let args = ["200", "0.35", "0.05", "1", "0.1"];
    let (code, out, err) = run(&exe, &args);
    assert_eq!(code, 0, "spheres_dense failed:\n{out}\n{err}");
    assert!(
        out.starts_with("time,stage,sxx,"),
        "CSV header missing:\n{out}"
    );
    let got = data_rows(&out, 0);
    let want = spheres_dense_reference(200, 0.35, 0.05, 1, 0.1);
    assert_eq!(got.len(), want.len(), "rows:\n{out}");
    assert!(got.len() >= 7);
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_bits_eq(&format!("spheres_dense row {i}"), g, w);
    }
    // The run reached shear under load: the last rows carry the 5 kPa on the bottom wall and
    // a K0 was recorded.
    let last = got.last().unwrap();
    assert_eq!(last[1], 2.0, "stage of the last row is shear");
    assert!(
        (last[12] - 5000.0).abs() < 500.0,
        "bottom wall stress {}",
        last[12]
    );
    assert!(err.contains("K0 = "), "K0 on stderr: {err}");
}

// ----- example.cpp -------------------------------------------------------------------------

/// What `example.cpp` computes, through the kernel's Rust API: (compressed row, sheared row).
fn cpp_example_reference(side: usize, compression: usize, shear: usize) -> [Vec<f64>; 2] {
    let spacing = 5.2e-3;
    let def = CellDef {
        length_x: side as f64 * spacing,
        length_y: side as f64 * spacing,
        bottom_z: 0.0,
        top_z: side as f64 * spacing,
        ..CellDef::default()
    };
    let mut cell = heap_cell(&def, Capacity::spheres(side * side * side));
    for k in 0..side {
        for j in 0..side {
            for i in 0..side {
                cell.add_sphere(&SphereDef {
                    position: DVec3::new(
                        (i as f64 + 0.5) * spacing,
                        (j as f64 + 0.5) * spacing,
                        (k as f64 + 0.5) * spacing,
                    ),
                    radius: 2.3e-3 + 0.05e-3 * ((i + 2 * j + 3 * k) % 4) as f64,
                    ..SphereDef::default()
                })
                .unwrap();
            }
        }
    }
    let row = |cell: &ShearCell<Heap>| {
        let m = cell.measure_cell().unwrap();
        let mut r = vec![m.time];
        r.extend(row_major(&m.stress));
        r.push(m.wall_sigma_bottom);
        r
    };
    cell.set_wall_control(
        WallId::Bottom,
        WallControl::Load {
            mass: 0.05,
            load: 5.0e3 * def.length_x * def.length_y,
        },
    )
    .unwrap();
    cell.step_n(compression).unwrap();
    let compressed = row(&cell);
    let v = 0.5 * 1.0 * cell.gap();
    cell.set_wall_velocity(WallId::Top, DVec3::new(-v, 0.0, 0.0))
        .unwrap();
    cell.set_wall_velocity(WallId::Bottom, DVec3::new(v, 0.0, 0.0))
        .unwrap();
    cell.step_n(shear).unwrap();
    [compressed, row(&cell)]
}

#[test]
#[cfg_attr(miri, ignore = "spawns a C++ compiler")]
fn cpp_wrapper_example_matches_the_rust_api_bit_for_bit() {
    let exe = built_example("example.cpp", true, "c++11", &[]);
    let (code, out, err) = run(&exe, &["4", "3000", "1000"]);
    assert_eq!(code, 0, "example failed:\n{out}\n{err}");
    assert!(
        out.starts_with(&format!("shearcell {}\n", env!("CARGO_PKG_VERSION"))),
        "the version by value: {out}"
    );
    assert!(
        out.contains("refused: SHEARCELL_STATUS_UNSTABLE_TIME_STEP"),
        "{out}"
    );
    assert!(
        err.contains("shearcell_cell_set_time_step: time step 1e0 s exceeds the stable limit"),
        "the exception carries the handle's message: {err}"
    );
    assert!(
        out.contains("moved-from: SHEARCELL_STATUS_NULL_POINTER"),
        "{out}"
    );
    assert!(
        out.contains("rollback: restored identical, replay identical"),
        "{out}"
    );
    assert!(out.contains("pool of 2 threads: replay identical"), "{out}");
    assert!(out.contains("continuum: t = 0.10 s"), "{out}");
    assert!(out.contains(", 11 rows"), "{out}");
    let row = |prefix: &str| {
        let line = out
            .lines()
            .find(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("no {prefix} row in\n{out}"));
        numbers(line)
    };
    let [compressed, sheared] = cpp_example_reference(4, 3000, 1000);
    assert_bits_eq("compressed", &row("compressed,"), &compressed);
    assert_bits_eq("sheared", &row("sheared,"), &sheared);
}

// ----- drive_cell.f90 ----------------------------------------------------------------------

/// What `drive_cell.f90` computes, through the kernel's Rust API.
fn fortran_reference(particles: usize, t_end: f64, rows: usize, time_scale: f64) -> Vec<Vec<f64>> {
    let def = SampleDef::scaled(Scenario::SpheresLoose, particles);
    let mut protocol = def.protocol();
    protocol.shear_start_time *= time_scale;
    let mut cell = heap_cell(&def.cell_def(), Capacity::for_sample(&def));
    def.populate(&mut cell).unwrap();
    let mut run = ProtocolRun::start(protocol, &mut cell).unwrap();
    let dt = cell.time_step();
    let total = (t_end / dt).ceil() as usize;
    let per_row = (total / rows).max(1);
    let mut done = 0;
    let mut out = Vec::new();
    while done < total {
        let n = per_row.min(total - done);
        for _ in 0..n {
            run.step(&mut cell).unwrap();
        }
        done += n;
        let m = cell.measure_cell().unwrap();
        let mut row = vec![m.time, run.stage() as u32 as f64];
        row.extend(row_major(&m.stress));
        out.push(row);
    }
    out
}

#[test]
#[cfg_attr(miri, ignore = "spawns gfortran")]
fn fortran_program_matches_the_rust_api_bit_for_bit() {
    if !have_gfortran() {
        eprintln!(
            "SKIPPED fortran_program_matches_the_rust_api_bit_for_bit: gfortran is not \
             installed (CI installs it: apt-get install gfortran)"
        );
        return;
    }
    let dir = scratch("drive_cell");
    let exe = dir.join("drive_cell");
    compile_fortran(&examples_dir().join("drive_cell.f90"), &exe);
    let (code, out, err) = run(&exe, &["200", "0.25", "5", "0.05"]);
    assert_eq!(code, 0, "drive_cell failed:\n{out}\n{err}");
    // Structs returned by value to Fortran: a small one (in registers) and a large one.
    assert!(
        out.starts_with(&format!("shearcell {}\n", env!("CARGO_PKG_VERSION"))),
        "{out}"
    );
    let default_cell = out
        .lines()
        .find(|l| l.starts_with("default cell:"))
        .unwrap_or_else(|| panic!("no default cell line in\n{out}"));
    let d = CellDef::default();
    assert_bits_eq(
        "default cell",
        &numbers(default_cell),
        &[
            d.length_x,
            d.top_z,
            d.law.normal_stiffness,
            f64::from(u32::from(d.side_walls)),
            f64::from(shearcell::ShearcellManifold::MultiPoint as u32),
        ],
    );
    assert_eq!(
        d.manifold,
        shearcell_kernel::contact::ManifoldMode::MultiPoint
    );
    assert!(
        out.contains("refused: SHEARCELL_STATUS_OUT_OF_RANGE"),
        "{out}"
    );
    assert!(
        out.contains("message: shearcell_cell_set_time_step: "),
        "{out}"
    );
    // A vector passed by value arrives component by component.
    assert!(
        out.contains("message: shearcell_cell_set_gravity: gravity.y is NaN"),
        "{out}"
    );
    let got: Vec<Vec<f64>> = out
        .lines()
        .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
        .map(numbers)
        .collect();
    let want = fortran_reference(200, 0.25, 5, 0.05);
    assert_eq!(got.len(), want.len(), "rows:\n{out}");
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_bits_eq(&format!("drive_cell row {i}"), g, w);
    }
    assert_eq!(got.last().unwrap()[1], 2.0, "the run reached shear");
}

// ----- rve.c -------------------------------------------------------------------------------

/// What `rve.c` computes, through the kernel's Rust API: the stress after each accepted
/// increment (the rejected trials and replays are rolled back, so they leave no trace).
fn rve_reference(
    particles: usize,
    prep_time: f64,
    increments: usize,
    steps: usize,
    shear: f64,
) -> Vec<Vec<f64>> {
    let def = SampleDef::scaled(Scenario::SpheresDense, particles);
    let mut protocol = def.protocol();
    protocol.load_change_time = 0.5 * prep_time;
    protocol.friction_start_time = 0.5 * prep_time;
    protocol.shear_start_time = 1.0e9;
    let mut cell = heap_cell(&def.cell_def(), Capacity::for_sample(&def));
    def.populate(&mut cell).unwrap();
    let mut run = ProtocolRun::start(protocol, &mut cell).unwrap();
    let dt = cell.time_step();
    for _ in 0..(prep_time / dt).ceil() as usize {
        run.step(&mut cell).unwrap();
    }
    let mut rows = Vec::new();
    for k in 0..increments {
        let mut dh = [0.0; 9];
        dh[2] = shear;
        dh[8] = -0.25 * shear;
        let duration = steps as f64 * cell.time_step();
        let l = DMat3::from_cols_array(&dh.map(|x| x / duration)).transpose();
        cell.impose_velocity_gradient(l, false).unwrap();
        cell.step_n(steps).unwrap();
        let m = cell.measure_cell().unwrap();
        let mut row = vec![k as f64];
        row.extend(row_major(&m.stress));
        rows.push(row);
    }
    rows
}

#[test]
#[cfg_attr(miri, ignore = "spawns a C compiler")]
fn rve_rollback_and_replay_are_exact_and_match_the_rust_api() {
    let exe = built_example("rve.c", false, "c99", &[]);
    let (code, out, err) = run(&exe, &["200", "0.2", "3", "100", "1e-4"]);
    assert_eq!(code, 0, "rve failed:\n{out}\n{err}");
    assert!(out.contains("rollback and replay: exact"), "{out}");
    let got = data_rows(&out, 0);
    let want = rve_reference(200, 0.2, 3, 100, 1e-4);
    assert_eq!(got.len(), 3, "{out}");
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_bits_eq(&format!("rve increment {i}"), g, w);
    }
    // A loaded sample: compressive normal stresses.
    assert!(got.iter().all(|r| r[9] > 0.0 && r[1] > 0.0), "{out}");
}

// ----- memory checking ---------------------------------------------------------------------

/// The C examples under valgrind (memcheck): no invalid access, no use of uninitialised
/// memory, no definite leak. Skipped (with a message) when valgrind is not installed.
#[test]
#[cfg_attr(miri, ignore = "spawns compilers and valgrind")]
fn c_examples_are_clean_under_valgrind() {
    if std::process::Command::new("valgrind")
        .arg("--version")
        .output()
        .is_err()
    {
        eprintln!("SKIPPED c_examples_are_clean_under_valgrind: valgrind is not installed");
        return;
    }
    let dir = scratch("valgrind");
    let cases: [(&str, &[&str]); 3] = [
        ("rve.c", &["200", "0.01", "1", "10", "1e-4"]),
        ("parallel.c", &["600", "3", "3", "0"]),
        ("spheres_dense.c", &["200", "0.002", "0.001", "1", "0.1"]),
    ];
    for (source, args) in cases {
        let exe = dir.join(source.trim_end_matches(".c"));
        compile(&[examples_dir().join(source)], &exe, false, "c99", &[]);
        let mut cmd = std::process::Command::new("valgrind");
        cmd.args([
            "--error-exitcode=99",
            "--leak-check=full",
            "--errors-for-leak-kinds=definite,indirect",
            "--quiet",
        ])
        .arg(&exe)
        .args(args);
        let out = cmd.output().expect("run valgrind");
        assert!(
            out.status.success(),
            "{source} under valgrind ({}):\n{}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

// ----- docs/c-api.md -----------------------------------------------------------------------

/// The first C code block after `heading` in `docs/c-api.md`.
fn doc_block(heading: &str) -> String {
    let doc = std::fs::read_to_string(workspace().join("docs/c-api.md")).expect("docs/c-api.md");
    let after = &doc[doc.find(heading).unwrap_or_else(|| panic!("no {heading}"))..];
    let start = after.find("```c\n").expect("a C block") + 5;
    let len = after[start..].find("```").expect("closed block");
    after[start..start + len].to_string()
}

#[test]
#[cfg_attr(miri, ignore = "spawns a C compiler")]
fn the_minimal_example_of_the_guide_compiles_and_runs() {
    let dir = scratch("doc_example");
    let src = dir.join("minimal.c");
    std::fs::write(&src, doc_block("## A minimal example")).unwrap();
    let exe = dir.join("minimal");
    compile(&[src], &exe, false, "c99", &[]);
    let (code, out, err) = run(&exe, &[]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(err.is_empty(), "no error reported: {err}");
    let v = numbers(&out);
    assert_eq!(v.len(), 2, "{out}");
    assert!(v[0] > 0.1 && v[1].is_finite(), "{out}");
}

// ----- parallel.c --------------------------------------------------------------------------

/// The state hash of `parallel.c`'s run, through the kernel's Rust API (serial).
fn parallel_reference(particles: usize, steps: usize, scenario: Scenario) -> u64 {
    let def = SampleDef::scaled(scenario, particles);
    let mut protocol = def.protocol();
    protocol.approach_velocity = 0.5;
    let mut cell = heap_cell(&def.cell_def(), Capacity::for_sample(&def));
    def.populate(&mut cell).unwrap();
    let mut run = ProtocolRun::start(protocol, &mut cell).unwrap();
    for _ in 0..steps {
        run.step(&mut cell).unwrap();
    }
    cell.state_hash()
}

#[test]
#[cfg_attr(miri, ignore = "spawns a C compiler")]
fn parallel_c_pthreads_pool_and_serial_agree_with_the_rust_api() {
    let exe = built_example("parallel.c", false, "c99", &["-pthread"]);
    for (particles, steps, scenario, id) in [
        (1500, 300, Scenario::SpheresDense, "0"),
        (300, 200, Scenario::MixDense, "2"),
    ] {
        let args = [
            particles.to_string(),
            steps.to_string(),
            "4".into(),
            id.into(),
        ];
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, out, err) = run(&exe, &args);
        assert_eq!(code, 0, "parallel {args:?} failed:\n{out}\n{err}");
        assert!(out.contains("identical"), "{out}");
        let want = format!("{:016x}", parallel_reference(particles, steps, scenario));
        for label in ["serial   hash ", "pthreads hash ", "pool     hash "] {
            let line = out
                .lines()
                .find(|l| l.starts_with(label))
                .unwrap_or_else(|| panic!("no {label:?} in\n{out}"));
            assert_eq!(&line[label.len()..label.len() + 16], want, "{label}: {out}");
        }
        assert!(out.contains("(4 threads)"), "{out}");
    }
}
