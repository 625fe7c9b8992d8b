//! The output modules through their public API, as `main.rs` will use them: a DEM CSV on
//! disk to an SVG figure, and a short particle time series to `.vtp` files plus a `.pvd`.

use std::path::PathBuf;

use shearcell_cli::figure::{ScatterPoint, Table, continuum_figure, dem_figure, scatter_figure};
use shearcell_cli::vtk::{
    CellBounds, ParticleView, PolyShape, PvdWriter, write_polyhedra_vtp, write_spheres_vtp,
    write_walls_vtp,
};

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shearcell-it-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn dem_csv_to_svg() {
    let dir = temp_dir("svg");
    let mut csv = String::from(
        "t,sigma_xx,sigma_zz,sigma_xz,wall_sigma_top,angle_stress_deg,solid_fraction_region\n",
    );
    for i in 0..200 {
        let t = 0.04 * i as f64;
        let s = (t - 3.0).max(0.0);
        // Preparation rows leave the angle empty.
        let angle = if t < 3.0 {
            String::new()
        } else {
            format!("{}", 45.0 * (1.0 - (-s).exp()))
        };
        csv.push_str(&format!(
            "{t},{},{},{},{},{angle},{}\n",
            15e3 + 5e3 * (-s).exp(),
            15e3,
            5e3 * (1.0 - (-s).exp()),
            15e3,
            0.494 - 0.01 * (1.0 - (-s).exp())
        ));
    }
    csv.push_str("8.0,15000\n"); // a last line cut short while the run writes it
    let path = dir.join("dem.csv");
    std::fs::write(&path, csv).unwrap();

    let table = Table::from_csv(&path).unwrap();
    assert_eq!(table.n_rows(), 201);
    let fig = dem_figure("Dense mix", &table, Some(2.8));
    let svg_path = dir.join("dem.svg");
    fig.write_svg(&svg_path).unwrap();
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let texts: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .map(str::trim)
        .collect();
    for t in [
        "σxx",
        "σzz",
        "σxz",
        "wall σ top",
        "major principal stress",
        "measurement sphere",
    ] {
        assert!(texts.contains(&t), "legend {t:?} missing");
    }
    // Columns the CSV lacks are not in the legend, and panel (c) has no data at all.
    assert!(!texts.contains(&"σyy") && !texts.contains(&"wall τ top"));
    assert_eq!(texts.iter().filter(|t| **t == "no data").count(), 1);

    // The same table as the DEM overlay of a continuum figure.
    let cont = continuum_figure("Continuum", &table, Some(&table), Some(2.8));
    assert_eq!(cont.panels[0].series.len(), 6);
    cont.write_svg(&dir.join("continuum.svg")).unwrap();

    let points = vec![
        ScatterPoint {
            group: "spheres".into(),
            label: "dt".into(),
            x: 1e-2,
            y: 30.0,
        },
        ScatterPoint {
            group: "spheres".into(),
            label: "dt/2".into(),
            x: 2.5e-3,
            y: 60.0,
        },
    ];
    scatter_figure("cost", "error", "run time (s)", &points, true)
        .write_svg(&dir.join("cost.svg"))
        .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn particle_time_series_to_pvd() {
    let dir = temp_dir("pvd");
    let tetra = PolyShape {
        vertices: vec![
            [1e-3, 1e-3, 1e-3],
            [1e-3, -1e-3, -1e-3],
            [-1e-3, 1e-3, -1e-3],
            [-1e-3, -1e-3, 1e-3],
        ],
        faces: vec![vec![0, 1, 2], vec![0, 3, 1], vec![0, 2, 3], vec![1, 3, 2]],
    };
    let shape = [0u32, 1, 0, 1];
    let radii = [2e-3, 1.7e-3, 2.5e-3, 1.7e-3];
    let omega = [[0.0; 3]; 4];
    let quat = [[0.0, 0.0, 0.0, 1.0]; 4];
    let vel = [[0.01, 0.0, 0.0]; 4];
    let mut pvd = PvdWriter::in_dir(&dir);
    for frame in 0..3 {
        let t = 3.0 + 0.5 * frame as f64;
        let pos: Vec<[f64; 3]> = (0..4)
            .map(|i| [0.01 * i as f64 + 0.005 * frame as f64, 0.02, 0.03])
            .collect();
        let view = ParticleView {
            positions: &pos,
            velocities: &vel,
            angular_velocities: &omega,
            radii: &radii,
            shape: &shape,
            orientations: &quat,
        };
        let s = dir.join(format!("spheres_{frame:04}.vtp"));
        let p = dir.join(format!("polyhedra_{frame:04}.vtp"));
        let w = dir.join(format!("walls_{frame:04}.vtp"));
        write_spheres_vtp(&s, &view, |i| shape[i] == 0).unwrap();
        write_polyhedra_vtp(&p, &view, std::slice::from_ref(&tetra)).unwrap();
        let top = 0.085 - 0.001 * frame as f64;
        write_walls_vtp(
            &w,
            &CellBounds {
                min: [0.0, 0.0, 0.0],
                max: [0.085, 0.085, top],
            },
        )
        .unwrap();
        pvd.add_part(t, 0, &s);
        pvd.add_part(t, 1, &p);
        pvd.add_part(t, 2, &w);
        pvd.write().unwrap();
    }
    let text = std::fs::read_to_string(dir.join("particles.pvd")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let files: Vec<(String, String)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .map(|n| {
            (
                n.attribute("timestep").unwrap().to_owned(),
                n.attribute("file").unwrap().to_owned(),
            )
        })
        .collect();
    assert_eq!(files.len(), 9);
    assert_eq!(files[3], ("3.5".to_owned(), "spheres_0001.vtp".to_owned()));
    for (_, f) in &files {
        // Every listed file exists next to the collection and is well-formed.
        let body = std::fs::read_to_string(dir.join(f)).unwrap();
        roxmltree::Document::parse(&body).unwrap();
    }
    let poly = std::fs::read_to_string(dir.join("polyhedra_0002.vtp")).unwrap();
    assert!(poly.contains("NumberOfPoints=\"8\"") && poly.contains("NumberOfPolys=\"8\""));
    std::fs::remove_dir_all(&dir).unwrap();
}
