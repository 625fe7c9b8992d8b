//! ParaView output: VTK XML PolyData (`.vtp`) and a collection file (`.pvd`).
//!
//! All files are hand-written XML with **ASCII** data arrays (`format="ascii"`), so they can
//! be read, diffed and checked by eye. Floats are written in Rust's shortest round-trip form
//! (`0.1`, `1.5e-7`), so values survive a write/read cycle exactly; NaN and infinities are
//! written `nan`, `inf`, `-inf` (VTK 9 reads these; the kernel's state should not contain
//! them anyway). Index arrays are `Int64`.
//!
//! - [`write_spheres_vtp`]: one point per particle (with a vertex cell each, so the points
//!   show up as they are) and point data `radius`, `diameter`, `velocity`,
//!   `angular_velocity`, `id`, `shape`. In ParaView apply *Glyph* with *Glyph Type* Sphere,
//!   *Scale Array* `diameter` and *Scale Factor* 1 (ParaView's sphere glyph has radius 0.5),
//!   or equivalently `radius` with factor 2.
//! - [`write_polyhedra_vtp`]: every rounded polyhedron as its **core** polyhedron (the faces
//!   before rounding by the rounding radius, which is not drawn), one polygon cell per face,
//!   in world coordinates, with cell data `id`, `shape`, `velocity`.
//! - [`write_walls_vtp`]: the shearing walls (bottom, top) and the fixed walls (front, back)
//!   of the cell as four quads facing into the cell, cell data `wall`; the periodic `x`
//!   faces are open.
//! - [`PvdWriter`]: a `.pvd` collection listing `(time, part, file)` entries so that the
//!   series opens in ParaView as one time-dependent data set (parts: e.g. spheres,
//!   polyhedra and walls as blocks of one multiblock data set).
//!
//! Particle ids are the indices in the [`ParticleView`] arrays. Shape code `0` is a sphere;
//! shape code `k > 0` refers to `shapes[k - 1]` of the shape table passed to
//! [`write_polyhedra_vtp`].
//!
//! The files: this one holds the particle and cell types and the three writers; `xml` writes
//! the PolyData XML (data arrays, cells, pieces) and `pvd` the collection.

mod pvd;
mod xml;

pub use pvd::{PvdEntry, PvdWriter};

use std::io;
use std::path::Path;
use xml::{Cells, Piece, f64_array, flat3, i64_array, write_polydata, write_polygons};

/// Borrowed particle state, one entry per particle in every slice.
#[derive(Clone, Copy, Debug)]
pub struct ParticleView<'a> {
    /// Centre of mass, world frame (m).
    pub positions: &'a [[f64; 3]],
    /// Velocity (m/s).
    pub velocities: &'a [[f64; 3]],
    /// Angular velocity, world frame (rad/s).
    pub angular_velocities: &'a [[f64; 3]],
    /// Sphere radius, or a size for polyhedra (m).
    pub radii: &'a [f64],
    /// Shape code: 0 sphere, `k > 0` the shape `shapes[k - 1]`.
    pub shape: &'a [u32],
    /// Orientation as a unit quaternion `(x, y, z, w)`, body → world; may be empty (all
    /// identity). Normalised before use.
    pub orientations: &'a [[f64; 4]],
}

impl ParticleView<'_> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Check that the slices have matching lengths.
    pub fn validate(&self) -> io::Result<()> {
        let n = self.len();
        let lens = [
            ("velocities", self.velocities.len()),
            ("angular_velocities", self.angular_velocities.len()),
            ("radii", self.radii.len()),
            ("shape", self.shape.len()),
        ];
        for (name, len) in lens {
            if len != n {
                return Err(invalid(format!("{name} has {len} entries, positions {n}")));
            }
        }
        if !self.orientations.is_empty() && self.orientations.len() != n {
            return Err(invalid(format!(
                "orientations has {} entries, positions {n}",
                self.orientations.len()
            )));
        }
        Ok(())
    }

    /// Orientation of particle `i` (identity if none are given).
    fn orientation(&self, i: usize) -> [f64; 4] {
        self.orientations
            .get(i)
            .copied()
            .unwrap_or([0.0, 0.0, 0.0, 1.0])
    }
}

/// A convex polyhedron in its body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct PolyShape {
    /// Vertices, body frame (m).
    pub vertices: Vec<[f64; 3]>,
    /// Faces as vertex indices, counter-clockwise seen from outside.
    pub faces: Vec<Vec<u32>>,
}

impl PolyShape {
    fn validate(&self, k: usize) -> io::Result<()> {
        for (f, face) in self.faces.iter().enumerate() {
            if face.len() < 3 {
                return Err(invalid(format!(
                    "shape {k} face {f} has {} vertices",
                    face.len()
                )));
            }
            if let Some(&v) = face.iter().find(|&&v| v as usize >= self.vertices.len()) {
                return Err(invalid(format!(
                    "shape {k} face {f} uses vertex {v} of {}",
                    self.vertices.len()
                )));
            }
        }
        Ok(())
    }
}

/// Axis-aligned bounds of the shear cell (m): `x` periodic, walls at `y` and `z` bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellBounds {
    /// Lowest corner.
    pub min: [f64; 3],
    /// Highest corner.
    pub max: [f64; 3],
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// Rotate `v` by the quaternion `q = (x, y, z, w)` (normalised here).
pub fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if !(n.is_finite() && n > 0.0) {
        return v;
    }
    let (u, w) = ([q[0] / n, q[1] / n, q[2] / n], q[3] / n);
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    // v' = v + 2w (u × v) + 2 u × (u × v)
    let t = cross(u, v);
    let tt = cross(u, t);
    [0, 1, 2].map(|k| v[k] + 2.0 * w * t[k] + 2.0 * tt[k])
}

/// Write the particles `i` with `filter(i)` as points (see the module documentation):
/// point data `radius`, `diameter`, `velocity`, `angular_velocity`, `id`, `shape`.
///
/// Usually `filter` selects the spheres (`|i| view.shape[i] == 0`), but any selection
/// works (e.g. all particles as points).
pub fn write_spheres_vtp(
    path: &Path,
    view: &ParticleView<'_>,
    filter: impl Fn(usize) -> bool,
) -> io::Result<()> {
    view.validate()?;
    let picked: Vec<usize> = (0..view.len()).filter(|&i| filter(i)).collect();
    let points = flat3(picked.iter().map(|&i| view.positions[i]));
    let mut verts = Cells::new();
    for k in 0..picked.len() {
        verts.push([k as i64]);
    }
    let mut pd = String::from("      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
    let radius: Vec<f64> = picked.iter().map(|&i| view.radii[i]).collect();
    f64_array(&mut pd, "radius", 1, &radius);
    f64_array(
        &mut pd,
        "diameter",
        1,
        &radius.iter().map(|r| 2.0 * r).collect::<Vec<_>>(),
    );
    f64_array(
        &mut pd,
        "velocity",
        3,
        &flat3(picked.iter().map(|&i| view.velocities[i])),
    );
    f64_array(
        &mut pd,
        "angular_velocity",
        3,
        &flat3(picked.iter().map(|&i| view.angular_velocities[i])),
    );
    i64_array(
        &mut pd,
        "id",
        &picked.iter().map(|&i| i as i64).collect::<Vec<_>>(),
    );
    i64_array(
        &mut pd,
        "shape",
        &picked
            .iter()
            .map(|&i| i64::from(view.shape[i]))
            .collect::<Vec<_>>(),
    );
    pd.push_str("      </PointData>\n");
    write_polydata(
        path,
        Piece {
            points: &points,
            verts: &verts,
            polys: &Cells::new(),
            point_data: &pd,
            cell_data: "",
        },
    )
}

/// Write every particle with shape code `k > 0` as the core polyhedron `shapes[k - 1]`,
/// rotated by its orientation and placed at its position: one polygon per face, cell data
/// `id`, `shape`, `velocity` (of the particle). Spheres (code 0) are left out.
///
/// Fails with `InvalidInput` for a shape code beyond `shapes`, a face with fewer than three
/// vertices or a vertex index out of range.
pub fn write_polyhedra_vtp(
    path: &Path,
    view: &ParticleView<'_>,
    shapes: &[PolyShape],
) -> io::Result<()> {
    view.validate()?;
    for (k, s) in shapes.iter().enumerate() {
        s.validate(k + 1)?;
    }
    let mut points = Vec::new();
    let mut polys = Cells::new();
    let (mut ids, mut codes, mut vel) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..view.len() {
        let code = view.shape[i];
        if code == 0 {
            continue;
        }
        let shape = shapes.get(code as usize - 1).ok_or_else(|| {
            invalid(format!(
                "particle {i} has shape code {code}, only {} shapes given",
                shapes.len()
            ))
        })?;
        let base = (points.len() / 3) as i64;
        let (q, c) = (view.orientation(i), view.positions[i]);
        for &v in &shape.vertices {
            let r = rotate(q, v);
            points.extend([c[0] + r[0], c[1] + r[1], c[2] + r[2]]);
        }
        for face in &shape.faces {
            polys.push(face.iter().map(|&v| base + i64::from(v)));
            ids.push(i as i64);
            codes.push(i64::from(code));
            vel.extend(view.velocities[i]);
        }
    }
    let mut cd = String::from("      <CellData Scalars=\"shape\" Vectors=\"velocity\">\n");
    i64_array(&mut cd, "id", &ids);
    i64_array(&mut cd, "shape", &codes);
    f64_array(&mut cd, "velocity", 3, &vel);
    cd.push_str("      </CellData>\n");
    write_polygons(path, &points, &polys, &cd)
}

/// Wall numbers in [`write_walls_vtp`]'s `wall` cell data.
pub const WALL_BOTTOM: i64 = 0;
/// Top shearing wall.
pub const WALL_TOP: i64 = 1;
/// Front fixed wall (`y` = min).
pub const WALL_FRONT: i64 = 2;
/// Back fixed wall (`y` = max).
pub const WALL_BACK: i64 = 3;

/// Write the four walls of the cell as quads whose normals (counter-clockwise order) point
/// into the cell: bottom `z = min` (wall 0), top `z = max` (1), front `y = min` (2), back
/// `y = max` (3), cell data `wall`. The periodic faces `x = min`, `x = max` are open.
pub fn write_walls_vtp(path: &Path, bounds: &CellBounds) -> io::Result<()> {
    let ([x0, y0, z0], [x1, y1, z1]) = (bounds.min, bounds.max);
    if !(x0 < x1 && y0 < y1 && z0 < z1) {
        return Err(invalid(format!("empty cell bounds {bounds:?}")));
    }
    // Corner k has x = bit 0, y = bit 1, z = bit 2 (0: min, 1: max).
    let mut points = Vec::new();
    for k in 0..8 {
        points.extend([
            if k & 1 == 0 { x0 } else { x1 },
            if k & 2 == 0 { y0 } else { y1 },
            if k & 4 == 0 { z0 } else { z1 },
        ]);
    }
    let mut polys = Cells::new();
    polys.push([0, 1, 3, 2]); // bottom, normal +z
    polys.push([4, 6, 7, 5]); // top, normal -z
    polys.push([0, 4, 5, 1]); // front, normal +y
    polys.push([2, 3, 7, 6]); // back, normal -y
    let mut cd = String::from("      <CellData Scalars=\"wall\">\n");
    i64_array(
        &mut cd,
        "wall",
        &[WALL_BOTTOM, WALL_TOP, WALL_FRONT, WALL_BACK],
    );
    cd.push_str("      </CellData>\n");
    write_polygons(path, &points, &polys, &cd)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A fresh, unique temporary folder, removed on drop.
    pub(crate) struct TempDir(pub(crate) PathBuf);
    impl TempDir {
        pub(crate) fn new(tag: &str) -> Self {
            static COUNTER: AtomicUsize = AtomicUsize::new(0);
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let dir = std::env::temp_dir()
                .join(format!("shearcell-vtk-{}-{tag}-{n}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }
    }
    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn parse_nums(text: &str) -> Vec<f64> {
        text.split_whitespace()
            .map(|t| {
                t.parse::<f64>()
                    .unwrap_or_else(|_| panic!("bad number {t:?}"))
            })
            .collect()
    }

    /// The single piece of a .vtp file: attributes and data arrays by `(section, name)`.
    struct Vtp {
        attrs: std::collections::HashMap<String, String>,
        arrays: Vec<(String, String, usize, String, Vec<f64>)>, // section, name, components, type, values
    }

    impl Vtp {
        fn read(path: &Path) -> Vtp {
            let text = std::fs::read_to_string(path).unwrap();
            let doc = roxmltree::Document::parse(&text).expect("well-formed VTK XML");
            let root = doc.root_element();
            assert_eq!(root.tag_name().name(), "VTKFile");
            assert_eq!(root.attribute("type"), Some("PolyData"));
            let pieces: Vec<_> = doc
                .descendants()
                .filter(|n| n.has_tag_name("Piece"))
                .collect();
            assert_eq!(pieces.len(), 1);
            let attrs = pieces[0]
                .attributes()
                .map(|a| (a.name().to_owned(), a.value().to_owned()))
                .collect();
            let arrays = doc
                .descendants()
                .filter(|n| n.has_tag_name("DataArray"))
                .map(|n| {
                    assert_eq!(n.attribute("format"), Some("ascii"));
                    (
                        n.parent_element().unwrap().tag_name().name().to_owned(),
                        n.attribute("Name").unwrap().to_owned(),
                        n.attribute("NumberOfComponents")
                            .map_or(1, |c| c.parse().unwrap()),
                        n.attribute("type").unwrap().to_owned(),
                        parse_nums(n.text().unwrap_or("")),
                    )
                })
                .collect();
            Vtp { attrs, arrays }
        }

        fn count(&self, what: &str) -> usize {
            self.attrs[what].parse().unwrap()
        }

        fn array(&self, section: &str, name: &str) -> &[f64] {
            let a = self.arrays.iter().find(|a| a.0 == section && a.1 == name);
            &a.unwrap_or_else(|| panic!("no {section}/{name}")).4
        }

        /// Every array of `section` has `n` tuples.
        fn check_lengths(&self, section: &str, n: usize) {
            for a in self.arrays.iter().filter(|a| a.0 == section) {
                assert_eq!(
                    a.4.len(),
                    n * a.2,
                    "{section}/{} has {} values for {n} tuples",
                    a.1,
                    a.4.len()
                );
            }
        }

        /// Offsets increase to the connectivity length, each cell has at least `min` points,
        /// all point indices are valid. Returns the cells.
        fn cells(&self, section: &str, min: usize) -> Vec<Vec<usize>> {
            let conn = self.array(section, "connectivity");
            let offsets = self.array(section, "offsets");
            let n_points = self.count("NumberOfPoints");
            let mut start = 0usize;
            let mut cells = Vec::new();
            for &o in offsets {
                let end = o as usize;
                assert!(
                    end >= start + min,
                    "cell of {} points",
                    end as isize - start as isize
                );
                cells.push(
                    conn[start..end]
                        .iter()
                        .map(|&i| i as usize)
                        .collect::<Vec<_>>(),
                );
                start = end;
            }
            assert_eq!(
                start,
                conn.len(),
                "last offset is not the connectivity length"
            );
            assert!(conn.iter().all(|&i| i >= 0.0 && (i as usize) < n_points));
            cells
        }

        fn point(&self, i: usize) -> [f64; 3] {
            let p = self.array("Points", "Points");
            [p[3 * i], p[3 * i + 1], p[3 * i + 2]]
        }
    }

    /// Unit cube centred on the origin, faces counter-clockwise seen from outside.
    fn cube(h: f64) -> PolyShape {
        let vertices = (0..8)
            .map(|k| {
                [
                    if k & 1 == 0 { -h } else { h },
                    if k & 2 == 0 { -h } else { h },
                    if k & 4 == 0 { -h } else { h },
                ]
            })
            .collect();
        let faces = vec![
            vec![0, 2, 3, 1], // z-
            vec![4, 5, 7, 6], // z+
            vec![0, 1, 5, 4], // y-
            vec![2, 6, 7, 3], // y+
            vec![0, 4, 6, 2], // x-
            vec![1, 3, 7, 5], // x+
        ];
        PolyShape { vertices, faces }
    }

    fn tetrahedron(a: f64) -> PolyShape {
        PolyShape {
            vertices: vec![[a, a, a], [a, -a, -a], [-a, a, -a], [-a, -a, a]],
            faces: vec![vec![0, 1, 2], vec![0, 3, 1], vec![0, 2, 3], vec![1, 3, 2]],
        }
    }

    fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    /// Newell normal of a polygon (counter-clockwise → right-hand normal).
    fn normal(pts: &[[f64; 3]]) -> [f64; 3] {
        let mut n = [0.0; 3];
        for k in 0..pts.len() {
            let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
            n[0] += (a[1] - b[1]) * (a[2] + b[2]);
            n[1] += (a[2] - b[2]) * (a[0] + b[0]);
            n[2] += (a[0] - b[0]) * (a[1] + b[1]);
        }
        n
    }

    fn centroid(pts: &[[f64; 3]]) -> [f64; 3] {
        let n = pts.len() as f64;
        [0, 1, 2].map(|k| pts.iter().map(|p| p[k]).sum::<f64>() / n)
    }

    struct State {
        pos: Vec<[f64; 3]>,
        vel: Vec<[f64; 3]>,
        omega: Vec<[f64; 3]>,
        radii: Vec<f64>,
        shape: Vec<u32>,
        quat: Vec<[f64; 4]>,
    }
    impl State {
        fn view(&self) -> ParticleView<'_> {
            ParticleView {
                positions: &self.pos,
                velocities: &self.vel,
                angular_velocities: &self.omega,
                radii: &self.radii,
                shape: &self.shape,
                orientations: &self.quat,
            }
        }
    }

    fn state() -> State {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        State {
            pos: vec![
                [0.01, 0.02, 0.03],
                [0.1, 0.0, 0.0],
                [1.5e-7, -2.0, 1e20],
                [0.0, 0.0, 0.0],
                [0.05, 0.05, 0.05],
            ],
            vel: vec![
                [1.0, 2.0, 3.0],
                [0.0, 0.1, 0.0],
                [-1.0, 0.0, 0.0],
                [0.0; 3],
                [0.2, 0.0, 0.0],
            ],
            omega: vec![
                [0.0, 0.0, 9.0],
                [1.0, 0.0, 0.0],
                [0.0; 3],
                [0.0, 5.0, 0.0],
                [0.0; 3],
            ],
            radii: vec![0.0025, 0.005, 0.1 + 0.2, 0.003, 0.004],
            shape: vec![0, 1, 0, 0, 2],
            // particle 1: 90° about z; particle 4: 120° about (1,1,1) (unnormalised input)
            quat: vec![
                [0.0, 0.0, 0.0, 1.0],
                [0.0, 0.0, s, s],
                [0.0, 0.0, 0.0, 1.0],
                [0.0; 4],
                [1.0, 1.0, 1.0, 1.0],
            ],
        }
    }

    #[test]
    fn spheres_are_points_with_radius_velocity_id_shape() {
        let dir = TempDir::new("spheres");
        let st = state();
        let view = st.view();
        let path = dir.0.join("spheres.vtp");
        write_spheres_vtp(&path, &view, |i| view.shape[i] == 0).unwrap();
        let vtp = Vtp::read(&path);
        assert_eq!(vtp.count("NumberOfPoints"), 3);
        assert_eq!(vtp.count("NumberOfVerts"), 3);
        assert_eq!(vtp.count("NumberOfPolys"), 0);
        vtp.check_lengths("PointData", 3);
        vtp.check_lengths("Points", 3);
        assert_eq!(vtp.cells("Verts", 1), [vec![0], vec![1], vec![2]]);
        assert_eq!(vtp.array("PointData", "id"), [0.0, 2.0, 3.0]);
        assert_eq!(vtp.array("PointData", "shape"), [0.0, 0.0, 0.0]);
        assert_eq!(vtp.array("PointData", "radius"), [0.0025, 0.1 + 0.2, 0.003]);
        assert_eq!(
            vtp.array("PointData", "diameter"),
            [0.005, 2.0 * (0.1 + 0.2), 0.006]
        );
        assert_eq!(
            vtp.array("PointData", "velocity"),
            [1.0, 2.0, 3.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(
            vtp.array("PointData", "angular_velocity")[..3],
            [0.0, 0.0, 9.0]
        );
        // Exact round trip, including awkward magnitudes.
        assert_eq!(vtp.point(0), st.pos[0]);
        assert_eq!(vtp.point(1), st.pos[2]);

        // A filter selecting nothing gives a valid empty piece.
        let empty = dir.0.join("none.vtp");
        write_spheres_vtp(&empty, &view, |_| false).unwrap();
        let vtp = Vtp::read(&empty);
        assert_eq!(
            (vtp.count("NumberOfPoints"), vtp.count("NumberOfVerts")),
            (0, 0)
        );
        vtp.check_lengths("PointData", 0);
    }

    #[test]
    fn polyhedra_are_polygons_in_world_coordinates() {
        let dir = TempDir::new("poly");
        let st = state();
        let shapes = [cube(0.002), tetrahedron(0.001)];
        let path = dir.0.join("poly.vtp");
        write_polyhedra_vtp(&path, &st.view(), &shapes).unwrap();
        let vtp = Vtp::read(&path);
        assert_eq!(vtp.count("NumberOfPoints"), 8 + 4);
        assert_eq!(vtp.count("NumberOfPolys"), 6 + 4);
        assert_eq!(vtp.count("NumberOfVerts"), 0);
        vtp.check_lengths("Points", 12);
        vtp.check_lengths("CellData", 10);
        let cells = vtp.cells("Polys", 3);
        assert_eq!(
            cells.iter().map(Vec::len).collect::<Vec<_>>(),
            [4, 4, 4, 4, 4, 4, 3, 3, 3, 3]
        );
        assert_eq!(
            vtp.array("CellData", "id"),
            [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 4.0, 4.0, 4.0, 4.0]
        );
        assert_eq!(
            vtp.array("CellData", "shape"),
            [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 2.0]
        );
        assert_eq!(vtp.array("CellData", "velocity")[..3], [0.0, 0.1, 0.0]);

        // Cube at (0.1, 0, 0) turned 90° about z: body (x, y, z) -> world c + (-y, x, z).
        let h = 0.002;
        for (k, v) in shapes[0].vertices.iter().enumerate() {
            let p = vtp.point(k);
            let expect = [0.1 - v[1], v[0], v[2]];
            assert!(
                (0..3).all(|j| (p[j] - expect[j]).abs() < 1e-15),
                "vertex {k}: {p:?} vs {expect:?}"
            );
        }
        // Body face z- (vertices 0,2,3,1) is still the world z- face, x- turned into y-.
        let face = |c: usize| cells[c].iter().map(|&i| vtp.point(i)).collect::<Vec<_>>();
        assert!(face(0).iter().all(|p| (p[2] + h).abs() < 1e-15));
        assert!(
            face(4).iter().all(|p| (p[1] + h).abs() < 1e-15),
            "{:?}",
            face(4)
        );

        // Tetrahedron at (0.05, 0.05, 0.05) turned 120° about (1,1,1): vertices permute
        // (x, y, z) -> (z, x, y).
        for (k, v) in shapes[1].vertices.iter().enumerate() {
            let p = vtp.point(8 + k);
            let expect = [0.05 + v[2], 0.05 + v[0], 0.05 + v[1]];
            assert!(
                (0..3).all(|j| (p[j] - expect[j]).abs() < 1e-15),
                "vertex {k}: {p:?} vs {expect:?}"
            );
        }

        // Faces stay counter-clockwise from outside: normals point away from the centre.
        for (c, centre) in [(0..6, st.pos[1]), (6..10, st.pos[4])] {
            for f in c {
                let pts = face(f);
                let n = normal(&pts);
                assert!(
                    dot(n, sub(centroid(&pts), centre)) > 0.0,
                    "face {f} points inwards"
                );
            }
        }
    }

    #[test]
    fn bad_input_is_rejected() {
        let dir = TempDir::new("bad");
        let path = dir.0.join("x.vtp");
        let mut st = state();
        // Shape code 2 with a single shape in the table.
        let err = write_polyhedra_vtp(&path, &st.view(), &[cube(1.0)]).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        assert!(err.to_string().contains("shape code 2"), "{err}");
        // Face using a vertex that does not exist.
        let mut bad = tetrahedron(1.0);
        bad.faces[0][2] = 9;
        let err = write_polyhedra_vtp(&path, &st.view(), &[cube(1.0), bad]).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        // Mismatched slices.
        st.radii.pop();
        assert_eq!(
            write_spheres_vtp(&path, &st.view(), |_| true)
                .unwrap_err()
                .kind(),
            io::ErrorKind::InvalidInput
        );
        let st = state();
        let mut view = st.view();
        view.orientations = &st.quat[..2];
        assert_eq!(
            write_spheres_vtp(&path, &view, |_| true)
                .unwrap_err()
                .kind(),
            io::ErrorKind::InvalidInput
        );
        // Empty orientations mean identity.
        view.orientations = &[];
        write_polyhedra_vtp(&path, &view, &[cube(1.0), tetrahedron(1.0)]).unwrap();
        assert_eq!(Vtp::read(&path).point(0), [0.1 - 1.0, -1.0, -1.0]);
        // A folder that does not exist: the io error comes through.
        let err = write_spheres_vtp(&dir.0.join("no/such.vtp"), &view, |_| true).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::NotFound);
        assert!(
            write_walls_vtp(
                &path,
                &CellBounds {
                    min: [0.0; 3],
                    max: [1.0, 0.0, 1.0]
                }
            )
            .is_err()
        );
    }

    #[test]
    fn walls_are_four_inward_quads() {
        let dir = TempDir::new("walls");
        let path = dir.0.join("walls.vtp");
        let b = CellBounds {
            min: [0.0, -0.04, 0.001],
            max: [0.085, 0.045, 0.086],
        };
        write_walls_vtp(&path, &b).unwrap();
        let vtp = Vtp::read(&path);
        assert_eq!(
            (vtp.count("NumberOfPoints"), vtp.count("NumberOfPolys")),
            (8, 4)
        );
        vtp.check_lengths("CellData", 4);
        assert_eq!(vtp.array("CellData", "wall"), [0.0, 1.0, 2.0, 3.0]);
        let centre = [0, 1, 2].map(|k| 0.5 * (b.min[k] + b.max[k]));
        let cells = vtp.cells("Polys", 4);
        let planes = [(2, b.min[2]), (2, b.max[2]), (1, b.min[1]), (1, b.max[1])];
        for (c, (axis, value)) in cells.iter().zip(planes) {
            let pts: Vec<_> = c.iter().map(|&i| vtp.point(i)).collect();
            assert_eq!(pts.len(), 4);
            assert!(
                pts.iter().all(|p| p[axis] == value),
                "wall not on its plane: {pts:?}"
            );
            // The quad spans the whole cell in x.
            assert!(pts.iter().any(|p| p[0] == b.min[0]) && pts.iter().any(|p| p[0] == b.max[0]));
            let n = normal(&pts);
            assert!(
                dot(n, sub(centre, centroid(&pts))) > 0.0,
                "wall {c:?} faces outwards"
            );
        }
    }

    #[test]
    fn rotate_matches_known_rotations() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-12);
        assert!(close(
            rotate([0.0, 0.0, s, s], [1.0, 0.0, 0.0]),
            [0.0, 1.0, 0.0]
        ));
        assert!(close(
            rotate([s, 0.0, 0.0, s], [0.0, 1.0, 0.0]),
            [0.0, 0.0, 1.0]
        ));
        assert!(close(
            rotate([0.0, 1.0, 0.0, 0.0], [1.0, 2.0, 3.0]),
            [-1.0, 2.0, -3.0]
        ));
        // Scaled quaternions are normalised.
        assert!(close(
            rotate([0.0, 0.0, 3.0, 3.0], [1.0, 0.0, 0.0]),
            [0.0, 1.0, 0.0]
        ));
        assert!(close(rotate([0.0; 4], [1.0, 2.0, 3.0]), [1.0, 2.0, 3.0]));
    }

    /// Read the files with VTK's own XML reader when Python's `vtk` module is installed
    /// (`pip install vtk`); skipped otherwise.
    #[test]
    fn vtk_reads_the_files_when_available() {
        let probe = std::process::Command::new("python3")
            .args(["-c", "import vtk"])
            .output();
        if !probe.is_ok_and(|o| o.status.success()) {
            eprintln!("skipped: python3 with the vtk module is not available");
            return;
        }
        let dir = TempDir::new("pyvtk");
        let st = state();
        let view = st.view();
        write_spheres_vtp(&dir.0.join("s.vtp"), &view, |i| view.shape[i] == 0).unwrap();
        write_polyhedra_vtp(
            &dir.0.join("p.vtp"),
            &view,
            &[cube(0.002), tetrahedron(0.001)],
        )
        .unwrap();
        write_walls_vtp(
            &dir.0.join("w.vtp"),
            &CellBounds {
                min: [0.0; 3],
                max: [0.08; 3],
            },
        )
        .unwrap();
        let script = r#"
import sys, vtk
def read(name):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(sys.argv[1] + "/" + name)
    r.Update()
    if r.GetErrorCode() != 0:
        raise SystemExit("error reading " + name)
    return r.GetOutput()
s = read("s.vtp"); p = read("p.vtp"); w = read("w.vtp")
pd = s.GetPointData()
r = pd.GetArray("radius")
print(s.GetNumberOfPoints(), s.GetNumberOfVerts(), pd.GetArray("velocity").GetNumberOfComponents(),
      r.GetValue(1), pd.GetArray("id").GetValue(2), pd.GetScalars().GetName())
print(p.GetNumberOfPoints(), p.GetNumberOfPolys(), p.GetCellData().GetArray("shape").GetValue(9),
      tuple(round(c, 12) for c in p.GetPoint(0)), p.GetCell(6).GetNumberOfPoints())
print(w.GetNumberOfPoints(), w.GetNumberOfPolys(), w.GetCellData().GetArray("wall").GetValue(3))
"#;
        let out = std::process::Command::new("python3")
            .args(["-c", script])
            .arg(&dir.0)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "VTK failed: {}{}",
            stdout,
            String::from_utf8_lossy(&out.stderr)
        );
        let lines: Vec<&str> = stdout.lines().collect();
        assert_eq!(lines[0], "3 3 3 0.30000000000000004 3 radius");
        assert_eq!(lines[1], "12 10 2 (0.102, -0.002, -0.002) 3");
        assert_eq!(lines[2], "8 4 3");
    }
}
