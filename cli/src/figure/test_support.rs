//! Helpers of the figure tests: a synthetic DEM series and readers of the rendered SVG.

use super::{Figure, TITLE_HEIGHT, Table};

/// Deterministic noise in [-1, 1).
pub(super) struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A DEM-like time series: preparation to 3 s, then shear of a dense sample.
pub(super) fn synthetic_dem(rows: usize) -> Table {
    let mut rng = Lcg(7);
    let mut cols: Vec<(&str, Vec<f64>)> = [
        "t",
        "sigma_xx",
        "sigma_yy",
        "sigma_zz",
        "sigma_xz",
        "wall_sigma_top",
        "wall_sigma_bottom",
        "wall_tau_top",
        "wall_tau_bottom",
        "angle_stress_deg",
        "angle_strain_rate_deg",
        "ratio_xx_zz",
        "ratio_yy_zz",
        "ratio_xz_zz",
        "solid_fraction_region",
        "solid_fraction_cell",
    ]
    .into_iter()
    .map(|n| (n, Vec::new()))
    .collect();
    for i in 0..rows {
        let t = 8.0 * i as f64 / (rows.max(2) - 1) as f64;
        let s = (t - 3.0).max(0.0); // shear time
        let load = if t < 3.0 {
            15e3 * (t / 2.5).min(1.0)
        } else {
            15e3
        };
        let szz = load * (1.0 + 0.02 * rng.next()) + 400.0 * (s * 3.0).min(1.0) * (-s).exp();
        let k = 1.0 + 0.35 * (-2.0 * s).exp();
        let sxx = k * szz * (1.0 + 0.02 * rng.next());
        let syy = k * szz * (1.0 + 0.02 * rng.next());
        let sxz = if t < 3.0 {
            0.0
        } else {
            0.38 * szz * (1.0 - (-3.0 * s).exp()) * (1.0 + 0.05 * rng.next())
        };
        let wall = load * (1.0 + 0.003 * rng.next());
        let angle = 0.5 * (2.0 * sxz).atan2(sxx - szz).to_degrees();
        let rate = if t < 3.0 {
            f64::NAN
        } else {
            45.0 + 8.0 * rng.next()
        };
        let eta = 0.494 - 0.012 * (1.0 - (-0.6 * s).exp());
        let vals = [
            t,
            sxx,
            syy,
            szz,
            sxz,
            wall,
            wall * (1.0 + 0.002 * rng.next()),
            sxz * 0.97,
            sxz * 0.99,
            angle,
            rate,
            sxx / szz,
            syy / szz,
            sxz / szz,
            eta,
            eta - 0.03,
        ];
        for (c, v) in cols.iter_mut().zip(vals) {
            c.1.push(v);
        }
    }
    Table::from_columns(cols).unwrap()
}

/// Equal element by element, NaN equal to NaN.
pub(super) fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
}

pub(super) fn hex((r, g, b): (u8, u8, u8)) -> String {
    format!("#{r:02X}{g:02X}{b:02X}")
}

/// `(stroke colour, points)` of every polyline.
pub(super) fn polylines(svg: &str) -> Vec<(String, Vec<(f64, f64)>)> {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .map(|n| {
            let pts = n
                .attribute("points")
                .unwrap()
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect();
            (n.attribute("stroke").unwrap_or("").to_uppercase(), pts)
        })
        .collect()
}

/// `(fill colour, cx, cy)` of every circle.
pub(super) fn circles(svg: &str) -> Vec<(String, f64, f64)> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("circle"))
        .map(|n| {
            (
                n.attribute("fill").unwrap_or("").to_uppercase(),
                n.attribute("cx").unwrap().parse().unwrap(),
                n.attribute("cy").unwrap().parse().unwrap(),
            )
        })
        .collect()
}

pub(super) fn texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_owned())
        .collect()
}

/// Panel index (row-major) of a pixel position.
pub(super) fn panel_at(fig: &Figure, (x, y): (f64, f64)) -> usize {
    let (_, cols) = fig.grid();
    let top = if fig.title.is_empty() {
        0.0
    } else {
        TITLE_HEIGHT as f64
    };
    let col = (x / fig.panel_size.0 as f64).floor() as usize;
    let row = ((y - top) / fig.panel_size.1 as f64).floor() as usize;
    row * cols + col
}
