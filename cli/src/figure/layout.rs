//! The paper's figures built from tables: the DEM layout of Figs. 4–7, the continuum layout
//! of Figs. 9–10 (with the DEM overlaid) and a labelled scatter plot.

use super::{Colour, Figure, LineStyle, Panel, Series, Table};
use crate::series::Column;

/// What one curve of a builder figure shows.
struct Curve {
    /// Column of the table.
    column: &'static str,
    label: &'static str,
    colour: usize,
    style: LineStyle,
    map: Map,
}

/// How a curve's values are drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Map {
    /// Multiplied by a factor (1e-3: Pa shown in kPa).
    Scale(f64),
    /// An axial direction in degrees, drawn on the branch of [`direction_on_branch`].
    Direction,
}

impl Map {
    fn apply(self, v: f64) -> f64 {
        match self {
            Map::Scale(k) => v * k,
            Map::Direction => direction_on_branch(v),
        }
    }
}

const KPA: Map = Map::Scale(1e-3);
const ONE: Map = Map::Scale(1.0);
const DIRECTION: Map = Map::Direction;

/// Lower end, in degrees, of the branch on which figures draw axial directions (defined
/// modulo 180°): `[−45°, 135°)`, centred on the 45° that simple shear drives the directions
/// towards. The stress direction of a dense sample (near 0°, K0 > 1) or a loose one (near
/// 90°, K0 < 1) and the strain-rate direction (about 45°) then fluctuate on a continuous
/// curve instead of jumping between 0° and 180°. (`series.csv` keeps `[0°, 180°)`.)
pub const DIRECTION_BRANCH_START: f64 = -45.0;

/// The direction `deg` (degrees, modulo 180°) on the figures' branch
/// `[DIRECTION_BRANCH_START, DIRECTION_BRANCH_START + 180)`; NaN stays NaN.
pub fn direction_on_branch(deg: f64) -> f64 {
    let r = (deg - DIRECTION_BRANCH_START).rem_euclid(180.0);
    // rem_euclid may round up to the modulus itself for a tiny negative input.
    let r = if r >= 180.0 { r - 180.0 } else { r };
    r + DIRECTION_BRANCH_START
}

const fn curve(
    column: &'static str,
    label: &'static str,
    colour: usize,
    style: LineStyle,
    map: Map,
) -> Curve {
    Curve {
        column,
        label,
        colour,
        style,
        map,
    }
}

/// A curve of a `series.csv` column.
const fn dem(
    column: Column,
    label: &'static str,
    colour: usize,
    style: LineStyle,
    map: Map,
) -> Curve {
    curve(column.name(), label, colour, style, map)
}

use LineStyle::{Dashed, Solid};

/// The time column of both `series.csv` and `continuum.csv`.
const TIME: &str = Column::Time.name();

/// Panel (a) of the DEM figure. Internal stresses solid, wall stresses dashed.
const DEM_STRESS: [Curve; 8] = [
    dem(Column::SigmaXx, "σxx", 0, Solid, KPA),
    dem(Column::SigmaYy, "σyy", 1, Solid, KPA),
    dem(Column::SigmaZz, "σzz", 2, Solid, KPA),
    dem(Column::SigmaXz, "σxz", 3, Solid, KPA),
    dem(Column::WallSigmaTop, "wall σ top", 4, Dashed, KPA),
    dem(Column::WallSigmaBottom, "wall σ bottom", 5, Dashed, KPA),
    dem(Column::WallTauTop, "wall τ top", 6, Dashed, KPA),
    dem(Column::WallTauBottom, "wall τ bottom", 7, Dashed, KPA),
];
const DEM_ANGLE: [Curve; 2] = [
    dem(Column::AngleStressDeg, STRESS_DIR, 0, Solid, DIRECTION),
    dem(Column::AngleStrainRateDeg, RATE_DIR, 3, Solid, DIRECTION),
];
const DEM_RATIO: [Curve; 3] = [
    dem(Column::RatioXxZz, "σxx/σzz", 0, Solid, ONE),
    dem(Column::RatioYyZz, "σyy/σzz", 1, Solid, ONE),
    dem(Column::RatioXzZz, "σxz/σzz", 3, Solid, ONE),
];
const DEM_FRACTION: [Curve; 2] = [
    dem(
        Column::SolidFractionRegion,
        "measurement sphere",
        0,
        Solid,
        ONE,
    ),
    dem(Column::SolidFractionCell, "whole cell", 1, Solid, ONE),
];

/// Labels of the direction curves.
const STRESS_DIR: &str = "major principal stress";
const RATE_DIR: &str = "major principal strain rate";

/// Continuum panels (columns of `continuum.csv`), with the DEM column overlaid on each
/// (colours match the DEM figure).
const CONT_STRESS: [(Curve, Column); 3] = [
    (curve("sigma_xx", "σxx", 0, Solid, KPA), Column::SigmaXx),
    (curve("sigma_zz", "σzz", 2, Solid, KPA), Column::SigmaZz),
    (curve("sigma_xz", "σxz", 3, Solid, KPA), Column::SigmaXz),
];
const CONT_ANGLE: [(Curve, Column); 2] = [
    (
        curve("angle_stress_deg", STRESS_DIR, 0, Solid, DIRECTION),
        Column::AngleStressDeg,
    ),
    (
        curve("angle_strain_rate_deg", RATE_DIR, 3, Solid, DIRECTION),
        Column::AngleStrainRateDeg,
    ),
];
const CONT_RATIO: [(Curve, Column); 2] = [
    (
        curve("ratio_xx_zz", "σxx/σzz", 0, Solid, ONE),
        Column::RatioXxZz,
    ),
    (
        curve("ratio_xz_zz", "σxz/σzz", 3, Solid, ONE),
        Column::RatioXzZz,
    ),
];
const CONT_FRACTION: [(Curve, Column); 1] = [(
    curve("solid_fraction", "solid volume fraction", 0, Solid, ONE),
    Column::SolidFractionRegion,
)];

const TITLE_A: &str = "(a) Stress components";
const TITLE_B: &str = "(b) Major principal directions, x–z plane";
const TITLE_C: &str = "(c) Stress ratios";
const TITLE_D: &str = "(d) Solid volume fraction";
const X_LABEL: &str = "t (s)";
const Y_A: &str = "stress (kPa)";
const Y_B: &str = "angle from x (°)";
const Y_C: &str = "stress ratio";
const Y_D: &str = "solid volume fraction";

/// The series for `c` from `table`, or `None` if a column is missing.
fn series_of(
    table: &Table,
    c: &Curve,
    label: String,
    style: LineStyle,
    width: u32,
) -> Option<Series> {
    let t = table.column(TIME)?;
    let y = table.column(c.column)?;
    Some(Series {
        label,
        x: t.to_vec(),
        y: y.iter().map(|&v| c.map.apply(v)).collect(),
        style,
        colour: Colour::Palette(c.colour),
        width,
        point_labels: Vec::new(),
    })
}

/// Time range: from `t_min` (or the first time) to the last time, over all tables.
fn time_range(tables: &[&Table], t_min: Option<f64>) -> Option<(f64, f64)> {
    let ts = tables
        .iter()
        .filter_map(|t| t.column(TIME))
        .flatten()
        .copied()
        .filter(|v| v.is_finite());
    let (lo, hi) = ts.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let lo = t_min.filter(|v| v.is_finite()).unwrap_or(lo);
    (lo.is_finite() && hi.is_finite() && hi > lo).then_some((lo, hi))
}

/// Direction axis and its ticks: from 0° (or −45° if a direction in the time range lies
/// below 0°) to 90° (or 135° if one lies above 90°); ticks every 15°, every 45° over the whole
/// branch. `None` without data (an automatic axis).
fn direction_axis(
    series: &[Series],
    x_range: Option<(f64, f64)>,
) -> Option<((f64, f64), Vec<f64>)> {
    let inside = |t: f64| x_range.is_none_or(|(a, b)| t >= a && t <= b);
    let vals = series
        .iter()
        .flat_map(|s| s.x.iter().zip(&s.y))
        .filter(|(t, y)| inside(**t) && y.is_finite());
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, &y)| {
        (lo.min(y), hi.max(y))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let end = DIRECTION_BRANCH_START + 180.0;
    let lo = if lo >= 0.0 {
        0.0
    } else {
        DIRECTION_BRANCH_START
    };
    let hi = if hi <= 90.0 { 90.0 } else { end };
    let step = if hi - lo < 180.0 { 15.0 } else { 45.0 };
    let ticks = (0..)
        .map(|k| lo + step * f64::from(k))
        .take_while(|t| *t <= hi)
        .collect();
    Some(((lo, hi), ticks))
}

fn four_panels(title: &str, panels: [Vec<Series>; 4], x_range: Option<(f64, f64)>) -> Figure {
    let [a, b, c, d] = panels;
    let mut fig = Figure::new(title, 2);
    for (t, y, series) in [
        (TITLE_A, Y_A, a),
        (TITLE_B, Y_B, b),
        (TITLE_C, Y_C, c),
        (TITLE_D, Y_D, d),
    ] {
        let mut p = Panel::new(t, X_LABEL, y);
        p.x_range = x_range;
        if t == TITLE_B
            && let Some((range, ticks)) = direction_axis(&series, x_range)
        {
            p.y_range = Some(range);
            p.y_ticks = Some(ticks);
        }
        p.series = series;
        fig.panels.push(p);
    }
    fig
}

/// The four panels of the paper's DEM figures (Figs. 4–7), 2 × 2, time on `x`.
///
/// Columns read from `table` (stresses in Pa, shown in kPa; any missing column, or rows
/// with empty cells, are skipped):
/// - `t` (s) — without it every panel is empty;
/// - (a) `sigma_xx`, `sigma_yy`, `sigma_zz`, `sigma_xz` (internal, solid lines);
///   `wall_sigma_top`, `wall_sigma_bottom`, `wall_tau_top`, `wall_tau_bottom` (dashed);
/// - (b) `angle_stress_deg`, `angle_strain_rate_deg`: degrees from `x` in the x–z plane,
///   drawn on the branch −45°…135° ([`direction_on_branch`]); the axis is 0–90° when the
///   data fit, else widened to −45° and/or 135°;
/// - (c) `ratio_xx_zz`, `ratio_yy_zz`, `ratio_xz_zz`;
/// - (d) `solid_fraction_region` (measurement sphere), `solid_fraction_cell`.
///
/// `t_min` starts the time axis (the paper shows the dense cases from 2.8 s); `None`
/// starts at the first time. The time axis ends at the last time.
pub fn dem_figure(title: &str, table: &Table, t_min: Option<f64>) -> Figure {
    let pick = |curves: &[Curve]| -> Vec<Series> {
        curves
            .iter()
            .filter_map(|c| series_of(table, c, c.label.to_owned(), c.style, 2))
            .collect()
    };
    four_panels(
        title,
        [
            pick(&DEM_STRESS),
            pick(&DEM_ANGLE),
            pick(&DEM_RATIO),
            pick(&DEM_FRACTION),
        ],
        time_range(&[table], t_min),
    )
}

/// The four panels of the paper's continuum figures (Figs. 9–10): as [`dem_figure`] but
/// without wall stresses and σyy.
///
/// Continuum columns: `t`, `sigma_xx`, `sigma_zz`, `sigma_xz` (Pa), `angle_stress_deg`,
/// `angle_strain_rate_deg`, `ratio_xx_zz`, `ratio_xz_zz`, `solid_fraction`. With `dem`,
/// the matching DEM columns (`sigma_xx`, `sigma_zz`, `sigma_xz`, `angle_stress_deg`,
/// `angle_strain_rate_deg`, `ratio_xx_zz`, `ratio_xz_zz`, `solid_fraction_region`) are
/// overlaid as thin dashed lines in the same colours, and the labels say which is which.
/// The time axis covers both tables from `t_min`.
pub fn continuum_figure(
    title: &str,
    continuum: &Table,
    dem: Option<&Table>,
    t_min: Option<f64>,
) -> Figure {
    let pick = |curves: &[(Curve, Column)]| -> Vec<Series> {
        let mut out = Vec::new();
        for (c, _) in curves {
            let label = if dem.is_some() {
                format!("{} continuum", c.label)
            } else {
                c.label.to_owned()
            };
            out.extend(series_of(continuum, c, label, Solid, 2));
        }
        if let Some(dem) = dem {
            for (c, dem_col) in curves {
                let c = Curve {
                    column: dem_col.name(),
                    ..*c
                };
                out.extend(series_of(dem, &c, format!("{} DEM", c.label), Dashed, 1));
            }
        }
        out
    };
    let mut tables = vec![continuum];
    tables.extend(dem);
    four_panels(
        title,
        [
            pick(&CONT_STRESS),
            pick(&CONT_ANGLE),
            pick(&CONT_RATIO),
            pick(&CONT_FRACTION),
        ],
        time_range(&tables, t_min),
    )
}

/// One labelled point of a [`scatter_figure`].
#[derive(Clone, Debug, PartialEq)]
pub struct ScatterPoint {
    /// Legend entry the point belongs to (one colour per group, in order of appearance).
    pub group: String,
    /// Text beside the point (empty: none).
    pub label: String,
    /// Horizontal value (e.g. an error).
    pub x: f64,
    /// Vertical value (e.g. a run time).
    pub y: f64,
}

/// A one-panel scatter plot of labelled points, e.g. run time (`y`) against error (`x`).
/// With `log_axes` both axes are logarithmic and points with a value ≤ 0 are left out.
pub fn scatter_figure(
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[ScatterPoint],
    log_axes: bool,
) -> Figure {
    let mut groups: Vec<(String, Series)> = Vec::new();
    for p in points {
        let k = match groups.iter().position(|(g, _)| *g == p.group) {
            Some(k) => k,
            None => {
                let s = Series::new(p.group.clone(), Vec::new(), Vec::new())
                    .with_style(LineStyle::Markers)
                    .with_colour(Colour::Palette(groups.len()));
                groups.push((p.group.clone(), s));
                groups.len() - 1
            }
        };
        let s = &mut groups[k].1;
        s.x.push(p.x);
        s.y.push(p.y);
        s.point_labels.push(p.label.clone());
    }
    let mut panel = Panel::new("", x_label, y_label);
    panel.x_log = log_axes;
    panel.y_log = log_axes;
    panel.series = groups.into_iter().map(|(_, s)| s).collect();
    let mut fig = Figure::new(title, 1);
    fig.panel_size = (760, 560);
    fig.panels.push(panel);
    fig
}

#[cfg(test)]
mod tests {
    use super::super::PALETTE;
    use super::super::test_support::*;
    use super::*;

    #[test]
    fn dem_figure_has_four_panels_legends_and_a_line_per_series() {
        let table = synthetic_dem(801);
        let fig = dem_figure("Dense mix", &table, Some(2.8));
        assert_eq!(fig.panels.len(), 4);
        assert_eq!(fig.grid(), (2, 2));
        let svg = fig.render_svg_string().unwrap();
        let texts = texts(&svg);
        for t in [
            "Dense mix",
            TITLE_A,
            TITLE_B,
            TITLE_C,
            TITLE_D,
            "t (s)",
            "stress (kPa)",
        ] {
            assert!(texts.iter().any(|x| x == t), "missing text {t:?}");
        }
        let lines = polylines(&svg);
        for (k, panel) in fig.panels.iter().enumerate() {
            assert!(!panel.series.is_empty());
            for (pos, s) in panel.series.iter().enumerate() {
                assert_eq!(
                    texts.iter().filter(|x| **x == s.label).count(),
                    1,
                    "legend {:?}",
                    s.label
                );
                let colour = hex(s.colour.rgb(pos));
                let mine: Vec<_> = lines
                    .iter()
                    .filter(|(c, p)| *c == colour && panel_at(&fig, p[0]) == k)
                    .collect();
                let points: usize = mine.iter().map(|(_, p)| p.len()).sum();
                // Legend samples have 2 points each (two for a dashed one); data add many more.
                assert!(
                    points > 50,
                    "panel {k} series {:?}: {points} points",
                    s.label
                );
                if s.style == LineStyle::Dashed {
                    assert!(
                        mine.len() > 20,
                        "dashed {:?} drawn in {} pieces",
                        s.label,
                        mine.len()
                    );
                }
            }
        }
    }

    #[test]
    fn dem_figure_maps_columns_converts_to_kpa_and_starts_at_t_min() {
        let table = synthetic_dem(101);
        let fig = dem_figure("x", &table, Some(2.8));
        let labels = |k: usize| {
            fig.panels[k]
                .series
                .iter()
                .map(|s| s.label.as_str())
                .collect::<Vec<_>>()
        };
        assert_eq!(
            labels(0),
            [
                "σxx",
                "σyy",
                "σzz",
                "σxz",
                "wall σ top",
                "wall σ bottom",
                "wall τ top",
                "wall τ bottom"
            ]
        );
        assert_eq!(
            labels(1),
            ["major principal stress", "major principal strain rate"]
        );
        assert_eq!(labels(2), ["σxx/σzz", "σyy/σzz", "σxz/σzz"]);
        assert_eq!(labels(3), ["measurement sphere", "whole cell"]);
        let szz = &fig.panels[0].series[2];
        assert_eq!(szz.x, table.column("t").unwrap());
        for (kpa, pa) in szz.y.iter().zip(table.column("sigma_zz").unwrap()) {
            assert!((kpa * 1e3 - pa).abs() < 1e-9 * pa.abs().max(1.0));
        }
        let ratio = &fig.panels[2].series[0];
        assert!(same(&ratio.y, table.column("ratio_xx_zz").unwrap()));
        for p in &fig.panels {
            assert_eq!(p.x_range, Some((2.8, 8.0)));
            assert_eq!(p.x_label, "t (s)");
        }
        assert_eq!(fig.panels[1].y_range, Some((0.0, 90.0)));
        // Wall stresses are dashed, internal solid.
        assert_eq!(fig.panels[0].series[0].style, LineStyle::Solid);
        assert_eq!(fig.panels[0].series[4].style, LineStyle::Dashed);

        // Without t_min the axis starts at the first time.
        let fig = dem_figure("x", &table, None);
        assert_eq!(fig.panels[0].x_range, Some((0.0, 8.0)));
    }

    #[test]
    fn missing_columns_are_skipped_and_empty_panels_say_no_data() {
        let table = Table::from_columns(vec![
            ("t", vec![0.0, 1.0, 2.0]),
            ("sigma_xx", vec![1e3, 2e3, 3e3]),
            ("sigma_zz", vec![1e3, 1e3, 1e3]),
            ("unrelated", vec![5.0, 6.0, 7.0]),
        ])
        .unwrap();
        let fig = dem_figure("partial", &table, None);
        assert_eq!(fig.panels[0].series.len(), 2);
        assert!(fig.panels[1..].iter().all(|p| p.series.is_empty()));
        let svg = fig.render_svg_string().unwrap();
        let tx = texts(&svg);
        assert_eq!(tx.iter().filter(|t| *t == "no data").count(), 3);
        assert!(tx.iter().any(|t| t == "σxx") && !tx.iter().any(|t| t == "σyy"));

        // An all-NaN column is an empty series: no legend entry, no line.
        let table = Table::from_columns(vec![
            ("t", vec![0.0, 1.0]),
            ("sigma_yy", vec![f64::NAN, f64::NAN]),
        ])
        .unwrap();
        let fig = dem_figure("nan", &table, None);
        let svg = fig.render_svg_string().unwrap();
        assert!(!texts_contains(&svg, "σyy"));
        assert_eq!(texts(&svg).iter().filter(|t| *t == "no data").count(), 4);

        // No `t` at all: four empty panels, still a valid SVG.
        let table = Table::from_columns(vec![("sigma_xx", vec![1.0])]).unwrap();
        let svg = dem_figure("no t", &table, Some(2.8))
            .render_svg_string()
            .unwrap();
        assert_eq!(texts(&svg).iter().filter(|t| *t == "no data").count(), 4);
    }

    fn texts_contains(svg: &str, s: &str) -> bool {
        texts(svg).iter().any(|t| t == s)
    }

    #[test]
    fn a_single_row_is_drawn_as_dots() {
        let table = synthetic_dem(1);
        assert_eq!(table.n_rows(), 1);
        let fig = dem_figure("one row", &table, None);
        let svg = fig.render_svg_string().unwrap();
        let dots = circles(&svg);
        // Every series with a finite value at t = 0 gets a dot in its own panel
        // (the strain-rate direction is NaN before shear).
        for (k, panel) in fig.panels.iter().enumerate() {
            for (pos, s) in panel.series.iter().enumerate() {
                let colour = hex(s.colour.rgb(pos));
                let n = dots
                    .iter()
                    .filter(|(c, x, y)| *c == colour && panel_at(&fig, (*x, *y)) == k)
                    .count();
                let expect = usize::from(s.y[0].is_finite());
                assert_eq!(n, expect, "panel {k} {:?}", s.label);
            }
        }
    }

    #[test]
    fn scatter_with_log_axes_spaces_decades_evenly() {
        let points: Vec<ScatterPoint> = [
            (1e-3, 100.0, "dt/4"),
            (1e-2, 10.0, "dt/2"),
            (1e-1, 1.0, "dt"),
            (0.0, 5.0, "bad"),
        ]
        .into_iter()
        .map(|(x, y, l)| ScatterPoint {
            group: "spheres".into(),
            label: l.into(),
            x,
            y,
        })
        .chain(std::iter::once(ScatterPoint {
            group: "polyhedra".into(),
            label: "p".into(),
            x: 3e-2,
            y: 30.0,
        }))
        .collect();
        let fig = scatter_figure("cost", "error", "run time (s)", &points, true);
        assert!(fig.panels[0].x_log && fig.panels[0].y_log);
        let svg = fig.render_svg_string().unwrap();
        let texts = texts(&svg);
        for t in [
            "cost",
            "error",
            "run time (s)",
            "spheres",
            "polyhedra",
            "dt/4",
            "dt/2",
            "dt",
            "p",
        ] {
            assert!(texts.iter().any(|x| x == t), "missing {t:?}");
        }
        // x = 0 cannot be shown on a log axis: the point and its label are left out.
        assert!(!texts.iter().any(|x| x == "bad"));
        let blue = hex(PALETTE[0]);
        let mut dots: Vec<_> = circles(&svg)
            .into_iter()
            .filter(|(c, _, _)| *c == blue)
            .collect();
        // Three data points plus the legend marker (the rightmost being the legend? no: sort by x).
        dots.sort_by(|a, b| a.1.total_cmp(&b.1));
        let data: Vec<_> = dots.iter().filter(|d| !is_legend_marker(&svg, d)).collect();
        assert_eq!(data.len(), 3, "{dots:?}");
        let dx1 = data[1].1 - data[0].1;
        let dx2 = data[2].1 - data[1].1;
        assert!(
            dx1 > 50.0 && (dx1 - dx2).abs() <= 1.0,
            "x spacing {dx1} {dx2}"
        );
        let dy1 = data[1].2 - data[0].2;
        let dy2 = data[2].2 - data[1].2;
        assert!(
            dy1 > 50.0 && (dy1 - dy2).abs() <= 1.0,
            "y spacing {dy1} {dy2}"
        );

        // The same points on linear axes are not evenly spaced.
        let lin = scatter_figure("cost", "error", "run time (s)", &points, false)
            .render_svg_string()
            .unwrap();
        let mut dots: Vec<_> = circles(&lin)
            .into_iter()
            .filter(|(c, _, _)| *c == blue)
            .collect();
        dots.sort_by(|a, b| a.1.total_cmp(&b.1));
        let data: Vec<_> = dots.iter().filter(|d| !is_legend_marker(&lin, d)).collect();
        assert_eq!(data.len(), 4); // x = 0 is fine on a linear axis
    }

    /// A legend marker sits left of a legend text of the same row.
    fn is_legend_marker(svg: &str, (_, cx, cy): &&(String, f64, f64)) -> bool {
        let doc = roxmltree::Document::parse(svg).unwrap();
        doc.descendants()
            .filter(|n| n.has_tag_name("text"))
            .any(|n| {
                let x: f64 = n.attribute("x").unwrap().parse().unwrap();
                let y: f64 = n.attribute("y").unwrap().parse().unwrap();
                let t = n.text().unwrap_or("").trim();
                (t == "spheres" || t == "polyhedra")
                    && (y - cy).abs() < 12.0
                    && x > *cx
                    && x - cx < 40.0
            })
    }

    #[test]
    fn continuum_figure_overlays_dem_dashed_in_the_same_colours() {
        let dem = synthetic_dem(201);
        let cols = |t: &Table, names: &[(&str, &str)]| {
            Table::from_columns(
                names
                    .iter()
                    .map(|(to, from)| (*to, t.column(from).unwrap().to_vec()))
                    .collect(),
            )
            .unwrap()
        };
        let cont = cols(
            &dem,
            &[
                ("t", "t"),
                ("sigma_xx", "sigma_xx"),
                ("sigma_zz", "sigma_zz"),
                ("sigma_xz", "sigma_xz"),
                ("angle_stress_deg", "angle_stress_deg"),
                ("angle_strain_rate_deg", "angle_strain_rate_deg"),
                ("ratio_xx_zz", "ratio_xx_zz"),
                ("ratio_xz_zz", "ratio_xz_zz"),
                ("solid_fraction", "solid_fraction_region"),
            ],
        );
        let fig = continuum_figure("Continuum", &cont, None, Some(3.0));
        let labels: Vec<_> = fig.panels[0]
            .series
            .iter()
            .map(|s| s.label.clone())
            .collect();
        assert_eq!(labels, ["σxx", "σzz", "σxz"]);
        assert_eq!(fig.panels[3].series.len(), 1);

        let fig = continuum_figure("Continuum vs DEM", &cont, Some(&dem), Some(3.0));
        let a = &fig.panels[0].series;
        let labels: Vec<_> = a.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "σxx continuum",
                "σzz continuum",
                "σxz continuum",
                "σxx DEM",
                "σzz DEM",
                "σxz DEM"
            ]
        );
        for k in 0..3 {
            assert_eq!(a[k].colour, a[k + 3].colour);
            assert_eq!((a[k].style, a[k].width), (LineStyle::Solid, 2));
            assert_eq!((a[k + 3].style, a[k + 3].width), (LineStyle::Dashed, 1));
        }
        assert!(same(
            &fig.panels[3].series[1].y,
            dem.column("solid_fraction_region").unwrap()
        ));
        assert!(
            !fig.panels
                .iter()
                .flat_map(|p| &p.series)
                .any(|s| s.label.contains("wall") || s.label.contains("yy"))
        );
        let svg = fig.render_svg_string().unwrap();
        let texts = texts(&svg);
        assert!(texts.iter().any(|t| t == "σxz DEM"));
        // Same colour used by both the continuum and DEM σxx lines in panel (a).
        let blue = hex(PALETTE[0]);
        let a_lines: Vec<_> = polylines(&svg)
            .into_iter()
            .filter(|(c, p)| *c == blue && panel_at(&fig, p[0]) == 0)
            .collect();
        assert!(a_lines.iter().any(|(_, p)| p.len() > 100), "continuum line");
        assert!(
            a_lines.iter().filter(|(_, p)| p.len() <= 4).count() > 20,
            "dashed DEM line"
        );
    }

    #[test]
    fn directions_are_drawn_on_the_branch_minus_45_to_135() {
        for (deg, drawn) in [
            (0.0, 0.0),
            (45.0, 45.0),
            (90.0, 90.0),
            (134.5, 134.5),
            (135.0, -45.0),
            (179.0, -1.0),
            (180.0, 0.0),
            (-45.0, -45.0),
            (-46.0, 134.0),
            (-1e-300, 0.0),
            // (x + 45) rem 180 rounds up to 180 itself here: still on the branch.
            ((-45.0f64).next_down(), -45.0),
        ] {
            assert_eq!(direction_on_branch(deg), drawn, "{deg}");
        }
        assert!(direction_on_branch(f64::NAN).is_nan());
        // A dense sample's stress direction wobbling about 0° (stored as 1° and 179°) is a
        // small fluctuation on the figure, not a jump across the axis.
        let t: Vec<f64> = (0..20).map(|i| 3.0 + 0.1 * f64::from(i)).collect();
        let wobble: Vec<f64> = (0..20)
            .map(|i| if i % 2 == 0 { 1.0 } else { 179.0 })
            .collect();
        let table = Table::from_columns(vec![
            (Column::Time.name(), t),
            (Column::AngleStressDeg.name(), wobble),
        ])
        .unwrap();
        let fig = dem_figure("wobble", &table, None);
        let y = &fig.panels[1].series[0].y;
        assert!(y.windows(2).all(|w| (w[1] - w[0]).abs() == 2.0), "{y:?}");
        assert_eq!(fig.panels[1].y_range, Some((-45.0, 90.0)));
    }

    #[test]
    fn direction_axis_grows_from_0_90_to_the_branch() {
        let s = |ys: Vec<f64>| {
            vec![Series::new(
                "a",
                (0..ys.len()).map(|i| i as f64).collect(),
                ys,
            )]
        };
        let axis = |ys: Vec<f64>, x| direction_axis(&s(ys), x).map(|(r, t)| (r, t.len()));
        assert_eq!(axis(vec![10.0, 90.0, 45.0], None), Some(((0.0, 90.0), 7)));
        assert_eq!(axis(vec![-10.0, 45.0], None), Some(((-45.0, 90.0), 10)));
        assert_eq!(axis(vec![10.0, 120.0], None), Some(((0.0, 135.0), 10)));
        assert_eq!(axis(vec![-10.0, 120.0], None), Some(((-45.0, 135.0), 5)));
        assert_eq!(axis(vec![f64::NAN], None), None);
        // Only the shown time range counts.
        assert_eq!(
            axis(vec![120.0, 45.0, 50.0], Some((1.0, 2.0))),
            Some(((0.0, 90.0), 7))
        );
        let (_, ticks) = direction_axis(&s(vec![-10.0, 120.0]), None).unwrap();
        assert_eq!(ticks, [-45.0, 0.0, 45.0, 90.0, 135.0]);
    }

    #[test]
    fn continuum_curves_read_columns_of_continuum_csv() {
        use crate::continuum_cmd::CONTINUUM_COLUMNS;
        let curves = CONT_STRESS
            .iter()
            .chain(&CONT_ANGLE)
            .chain(&CONT_RATIO)
            .chain(&CONT_FRACTION);
        for (c, _) in curves {
            assert!(CONTINUUM_COLUMNS.contains(&c.column), "{}", c.column);
        }
        assert!(CONTINUUM_COLUMNS.contains(&TIME));
    }
}
