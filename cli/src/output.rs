//! Figures and VTK snapshots of a run.

use shearcell_cli::figure::{Table, dem_figure, rose_svg};
use shearcell_cli::rose::{ROSE_FILE, discs_at};
use shearcell_cli::series::SERIES_FILE;
use shearcell_cli::summary::{RunName, series_label};
use shearcell_cli::vtk::{self, CellBounds, ParticleView, PolyShape, PvdWriter};
use shearcell_kernel::{Heap, SampleDef, ShearCell};
use std::path::{Path, PathBuf};

/// VTK snapshots of a run (`vtk/particles_NNNN.vtp`, `vtk/walls_NNNN.vtp`) and their
/// ParaView collection `vtk/particles.pvd`.
pub struct Snapshots {
    dir: PathBuf,
    pvd: Option<PvdWriter>,
    count: usize,
    times: Vec<f64>,
}

impl Snapshots {
    /// Snapshots under `dir/vtk/`.
    pub fn new(dir: &Path) -> Self {
        Snapshots {
            dir: dir.join("vtk"),
            pvd: None,
            count: 0,
            times: Vec::new(),
        }
    }

    /// Snapshots under `dir/vtk/` continuing a run that had written them at `times` (s; the
    /// collection file lists them again, the files are kept).
    pub fn resume(dir: &Path, times: &[f64], polyhedra: bool) -> Self {
        let mut s = Snapshots::new(dir);
        if !times.is_empty() {
            let mut pvd = PvdWriter::in_dir(&s.dir);
            for (k, &t) in times.iter().enumerate() {
                pvd.add_part(t, 0, &s.dir.join(format!("spheres_{k:04}.vtp")));
                if polyhedra {
                    pvd.add_part(t, 2, &s.dir.join(format!("polyhedra_{k:04}.vtp")));
                }
                pvd.add_part(t, 1, &s.dir.join(format!("walls_{k:04}.vtp")));
            }
            s.pvd = Some(pvd);
            s.count = times.len();
            s.times = times.to_vec();
        }
        s
    }

    /// Write a snapshot of `cell`.
    pub fn write(&mut self, cell: &ShearCell<Heap>) -> Result<(), String> {
        let err = |e: std::io::Error| format!("cannot write VTK snapshot: {e}");
        std::fs::create_dir_all(&self.dir).map_err(err)?;
        if self.pvd.is_none() {
            self.pvd = Some(PvdWriter::in_dir(&self.dir));
        }
        let n = cell.len();
        let mut positions = Vec::with_capacity(n);
        for i in 0..n {
            positions.push(cell.position(i).map_err(|e| e.to_string())?.to_array());
        }
        let bodies = cell.bodies();
        let velocities: Vec<[f64; 3]> = bodies.iter().map(|b| b.velocity.to_array()).collect();
        let spins: Vec<[f64; 3]> = bodies
            .iter()
            .map(|b| b.angular_velocity.to_array())
            .collect();
        let radii: Vec<f64> = bodies.iter().map(|b| b.radius).collect();
        let shape: Vec<u32> = cell.props().iter().map(|p| p.shape).collect();
        let orientations: Vec<[f64; 4]> =
            cell.orientations().iter().map(|q| q.to_array()).collect();
        let view = ParticleView {
            positions: &positions,
            velocities: &velocities,
            angular_velocities: &spins,
            radii: &radii,
            shape: &shape,
            orientations: &orientations,
        };
        let k = self.count;
        let t = cell.time();
        let pvd = self.pvd.as_mut().expect("created above");
        let spheres = self.dir.join(format!("spheres_{k:04}.vtp"));
        vtk::write_spheres_vtp(&spheres, &view, |i| shape[i] == 0).map_err(err)?;
        pvd.add_part(t, 0, &spheres);
        if cell.polyhedra() > 0 {
            let shapes: Vec<PolyShape> = cell
                .shapes()
                .iter()
                .map(|slot| match slot {
                    Some(poly) => PolyShape {
                        vertices: poly.vertices().iter().map(|v| v.to_array()).collect(),
                        faces: (0..poly.face_count())
                            .map(|f| poly.face_vertices(f).iter().map(|&v| v as u32).collect())
                            .collect(),
                    },
                    None => PolyShape {
                        vertices: Vec::new(),
                        faces: Vec::new(),
                    },
                })
                .collect();
            let polyhedra = self.dir.join(format!("polyhedra_{k:04}.vtp"));
            vtk::write_polyhedra_vtp(&polyhedra, &view, &shapes).map_err(err)?;
            pvd.add_part(t, 2, &polyhedra);
        }
        let walls = self.dir.join(format!("walls_{k:04}.vtp"));
        let bounds = CellBounds {
            min: [0.0, 0.0, cell.bottom_z()],
            max: [cell.length_x(), cell.length_y(), cell.top_z()],
        };
        vtk::write_walls_vtp(&walls, &bounds).map_err(err)?;
        pvd.add_part(t, 1, &walls);
        pvd.write().map_err(err)?;
        self.count += 1;
        self.times.push(t);
        Ok(())
    }

    /// Times of the snapshots written (with those of the run this one resumed), s.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Finish the collection file.
    pub fn finish(&mut self) -> Result<(), String> {
        if let Some(pvd) = &self.pvd {
            pvd.write()
                .map_err(|e| format!("cannot write particles.pvd: {e}"))?;
        }
        Ok(())
    }
}

/// Options of `shearcell figure`.
#[derive(clap::Args, Debug)]
pub struct FigureArgs {
    /// Run directory holding series.csv.
    #[arg(long)]
    pub run: PathBuf,
    /// Start of the time axis of figure.svg, s.
    #[arg(long, default_value_t = 2.8)]
    pub t_min: f64,
    /// Title (default: the run's scenario, particles and seed from its summary.txt, else
    /// "series").
    #[arg(long)]
    pub title: Option<String>,
    /// Times of the rose diagrams of contact orientations in rose.svg, s, comma separated
    /// (default: shear start, 3.0 s, and the end of the run); needs the run's rose.csv.
    #[arg(long, value_delimiter = ',')]
    pub rose_times: Vec<f64>,
}

/// `shearcell figure`: redraw the figures of a run.
pub fn figure_command(args: &FigureArgs) -> Result<(), String> {
    let title = args
        .title
        .clone()
        .unwrap_or_else(|| series_label(&args.run.join(SERIES_FILE)));
    if let Some(t) = args.rose_times.iter().find(|t| !t.is_finite() || **t < 0.0) {
        return Err(format!("--rose-times: {t} is not a valid time"));
    }
    draw(&args.run, &title, args.t_min, &args.rose_times)?;
    println!(
        "wrote {}/figure.svg and figure_full.svg{}",
        args.run.display(),
        if args.run.join(ROSE_FILE).exists() {
            " and rose.svg"
        } else {
            ""
        }
    );
    Ok(())
}

/// Write `figure.svg` (from 0.2 s before shear start, as the paper's Figs. 4–7) and
/// `figure_full.svg` (the whole run) from `dir/series.csv`.
pub fn write_figure(dir: &Path, def: &SampleDef) -> Result<(), String> {
    let start = def.protocol().shear_start_time - 0.2;
    draw(dir, &RunName::of(def).label(), start, &[])
}

/// Shear start of the paper's protocol, s: the first rose diagram's default time.
const SHEAR_START: f64 = 3.0;

/// Draw the figures of `dir`; `rose.svg` too when the run has a `rose.csv`, at `rose_times`
/// (empty: shear start and the last row, those with contacts; none: no `rose.svg`).
fn draw(dir: &Path, title: &str, start: f64, rose_times: &[f64]) -> Result<(), String> {
    let table =
        Table::from_csv(&dir.join(SERIES_FILE)).map_err(|e| format!("{SERIES_FILE}: {e}"))?;
    dem_figure(title, &table, Some(start))
        .write_svg(&dir.join("figure.svg"))
        .map_err(|e| format!("figure.svg: {e}"))?;
    dem_figure(&format!("{title} (whole run)"), &table, None)
        .write_svg(&dir.join("figure_full.svg"))
        .map_err(|e| format!("figure_full.svg: {e}"))?;
    let rose_path = dir.join(ROSE_FILE);
    if rose_path.exists() {
        let rose = Table::from_csv(&rose_path).map_err(|e| format!("{ROSE_FILE}: {e}"))?;
        let discs = if rose_times.is_empty() {
            // Shear start and the end, of those that have contacts (none early in a run).
            let end = rose.column("t").and_then(|t| t.last().copied());
            let mut v = vec![SHEAR_START];
            v.extend(end.filter(|e| *e > SHEAR_START));
            let found: Vec<_> = v
                .iter()
                .filter_map(|t| discs_at(&rose, &[*t]).ok())
                .flatten()
                .collect();
            if found.is_empty() {
                return Ok(());
            }
            found
        } else {
            discs_at(&rose, rose_times)?
        };
        let svg = rose_svg(
            &format!("{title}: contact orientations in the x–z plane"),
            &discs,
        )
        .map_err(|e| format!("rose.svg: {e}"))?;
        std::fs::write(dir.join("rose.svg"), svg).map_err(|e| format!("rose.svg: {e}"))?;
    }
    Ok(())
}
