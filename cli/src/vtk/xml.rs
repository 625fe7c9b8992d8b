//! The VTK XML PolyData format as this crate writes it: ASCII data arrays, cells, one piece
//! per file.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// A float as VTK ASCII: shortest round-trip form, `nan`, `inf`, `-inf`.
pub(super) fn num(out: &mut String, v: f64) {
    if v.is_nan() {
        out.push_str("nan");
    } else if v.is_infinite() {
        out.push_str(if v > 0.0 { "inf" } else { "-inf" });
    } else {
        let _ = write!(out, "{v:?}");
    }
}

/// Escape text for an XML attribute value.
pub(super) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Values per line in data arrays (keeps lines short for diffs and editors).
const PER_LINE: usize = 12;

enum Values<'a> {
    F64(&'a [f64]),
    I64(&'a [i64]),
}

fn data_array(out: &mut String, vtk_type: &str, name: &str, components: usize, values: Values<'_>) {
    let _ = write!(
        out,
        "        <DataArray type=\"{vtk_type}\" Name=\"{}\"",
        escape(name)
    );
    if components != 1 {
        let _ = write!(out, " NumberOfComponents=\"{components}\"");
    }
    out.push_str(" format=\"ascii\">\n");
    let len = match values {
        Values::F64(v) => v.len(),
        Values::I64(v) => v.len(),
    };
    for start in (0..len).step_by(PER_LINE) {
        out.push_str("          ");
        for k in start..(start + PER_LINE).min(len) {
            if k > start {
                out.push(' ');
            }
            match values {
                Values::F64(v) => num(out, v[k]),
                Values::I64(v) => {
                    let _ = write!(out, "{}", v[k]);
                }
            }
        }
        out.push('\n');
    }
    out.push_str("        </DataArray>\n");
}

pub(super) fn f64_array(out: &mut String, name: &str, components: usize, values: &[f64]) {
    data_array(out, "Float64", name, components, Values::F64(values));
}

pub(super) fn i64_array(out: &mut String, name: &str, values: &[i64]) {
    data_array(out, "Int64", name, 1, Values::I64(values));
}

pub(super) fn flat3(v: impl Iterator<Item = [f64; 3]>) -> Vec<f64> {
    v.flat_map(|p| p.into_iter()).collect()
}

/// The cells of one kind (`Verts`, `Lines`, `Polys`): connectivity and offsets.
pub(super) struct Cells {
    connectivity: Vec<i64>,
    offsets: Vec<i64>,
}

impl Cells {
    pub(super) fn new() -> Self {
        Cells {
            connectivity: Vec::new(),
            offsets: Vec::new(),
        }
    }
    pub(super) fn push(&mut self, points: impl IntoIterator<Item = i64>) {
        self.connectivity.extend(points);
        self.offsets.push(self.connectivity.len() as i64);
    }
    pub(super) fn len(&self) -> usize {
        self.offsets.len()
    }
    fn write(&self, out: &mut String, tag: &str) {
        let _ = writeln!(out, "      <{tag}>");
        i64_array(out, "connectivity", &self.connectivity);
        i64_array(out, "offsets", &self.offsets);
        let _ = writeln!(out, "      </{tag}>");
    }
}

/// One PolyData piece with vertex and polygon cells.
pub(super) struct Piece<'a> {
    pub(super) points: &'a [f64],
    pub(super) verts: &'a Cells,
    pub(super) polys: &'a Cells,
    pub(super) point_data: &'a str,
    pub(super) cell_data: &'a str,
}

pub(super) fn write_polydata(path: &Path, piece: Piece<'_>) -> io::Result<()> {
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str(
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n",
    );
    out.push_str("  <PolyData>\n");
    let _ = writeln!(
        out,
        "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"0\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"{}\">",
        piece.points.len() / 3,
        piece.verts.len(),
        piece.polys.len()
    );
    out.push_str(piece.point_data);
    out.push_str(piece.cell_data);
    out.push_str("      <Points>\n");
    f64_array(&mut out, "Points", 3, piece.points);
    out.push_str("      </Points>\n");
    piece.verts.write(&mut out, "Verts");
    piece.polys.write(&mut out, "Polys");
    out.push_str("    </Piece>\n  </PolyData>\n</VTKFile>\n");
    let mut w = BufWriter::new(File::create(path)?);
    w.write_all(out.as_bytes())?;
    w.flush()
}

/// Write a piece of polygons only (no vertex cells, no point data).
pub(super) fn write_polygons(
    path: &Path,
    points: &[f64],
    polys: &Cells,
    cell_data: &str,
) -> io::Result<()> {
    write_polydata(
        path,
        Piece {
            points,
            verts: &Cells::new(),
            polys,
            point_data: "",
            cell_data,
        },
    )
}
