//! Multi-panel SVG figures (plotters' SVG backend, no font files needed).
//!
//! The data model is generic: a [`Figure`] is a grid of [`Panel`]s, each holding
//! [`Series`] of `(x, y)` values. Builders give the paper's layouts:
//!
//! - [`dem_figure`]: the four panels of Langston, Ai & Yu (2013) Figs. 4–7 from a DEM time
//!   series [`Table`] (the `series.csv` columns listed at [`dem_figure`]);
//! - [`continuum_figure`]: the same four panels for the continuum model (Figs. 9–10: no wall
//!   stress, no σyy), optionally overlaying the DEM curves dashed in the same colours;
//! - [`scatter_figure`]: labelled points, e.g. run time against error, optionally log–log;
//! - [`rose_svg`]: rose diagrams of contact orientations in the `x–z` plane (Fig. 3).
//!
//! Rendering rules:
//! - a non-finite `x` or `y` (NaN, ±inf; on a log axis also values ≤ 0) is a gap: the line
//!   is broken there, never drawn to zero;
//! - lines are clipped to the panel's axis ranges (e.g. the preparation stage before
//!   `t_min` is not drawn over the axes);
//! - a series with no drawable point is skipped (no line, no legend entry);
//! - a point isolated between gaps (or a one-row table) is drawn as a small dot;
//! - ranges not given are taken from the data with a margin (5 % of the span each side;
//!   constant data get ±5 % of the value, or ±1 around zero, or ±½ decade on a log axis);
//!   the automatic `y` range only looks at points inside the `x` range;
//! - panels without data get empty axes reading "no data";
//! - the paper's layouts draw axial directions on the branch −45°…135°
//!   ([`direction_on_branch`]), so that they fluctuate instead of wrapping at 0°/180°.
//!
//! The files: this one holds the data model ([`Figure`], [`Panel`], [`Series`]) and renders
//! a figure; `prepare` turns a panel into clipped polylines in data space, `draw` draws them
//! with plotters (axes, ticks, legends), `table` reads CSV tables and `layout` builds the
//! paper's figures.

mod draw;
mod layout;
mod prepare;
mod rose;
mod table;
#[cfg(test)]
mod test_support;

pub use layout::{
    DIRECTION_BRANCH_START, ScatterPoint, continuum_figure, dem_figure, direction_on_branch,
    scatter_figure,
};
pub use rose::{RoseDisc, rose_svg};
pub use table::{Table, TableError};

use std::error::Error as StdError;
use std::fmt;
use std::io;
use std::path::Path;

use plotters::prelude::*;

/// Colours of automatically coloured series, by index (matplotlib's "tab10").
pub const PALETTE: [(u8, u8, u8); 10] = [
    (0x1f, 0x77, 0xb4), // blue
    (0xff, 0x7f, 0x0e), // orange
    (0x2c, 0xa0, 0x2c), // green
    (0xd6, 0x27, 0x28), // red
    (0x94, 0x67, 0xbd), // purple
    (0x8c, 0x56, 0x4b), // brown
    (0xe3, 0x77, 0xc2), // pink
    (0x7f, 0x7f, 0x7f), // grey
    (0xbc, 0xbd, 0x22), // olive
    (0x17, 0xbe, 0xcf), // cyan
];

/// Font family of all text.
pub(crate) const FONT: &str = "sans-serif";

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineStyle {
    /// Continuous line through the points.
    Solid,
    /// Dashed line through the points.
    Dashed,
    /// One filled circle per point, no line.
    Markers,
}

/// Colour of a series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colour {
    /// [`PALETTE`] entry by the series' position in its panel.
    Auto,
    /// [`PALETTE`] entry by index (modulo its length).
    Palette(usize),
    /// An explicit colour.
    Rgb(u8, u8, u8),
}

impl Colour {
    /// The RGB value of this colour for the series at `position` in its panel.
    pub fn rgb(self, position: usize) -> (u8, u8, u8) {
        match self {
            Colour::Auto => PALETTE[position % PALETTE.len()],
            Colour::Palette(i) => PALETTE[i % PALETTE.len()],
            Colour::Rgb(r, g, b) => (r, g, b),
        }
    }
}

/// One curve (or set of points) in a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text; an empty label gives no legend entry.
    pub label: String,
    /// Abscissae. Only the first `min(x.len(), y.len())` points are used.
    pub x: Vec<f64>,
    /// Ordinates; non-finite values are gaps.
    pub y: Vec<f64>,
    /// Line or markers.
    pub style: LineStyle,
    /// Colour.
    pub colour: Colour,
    /// Stroke width in pixels (marker radius is `width + 2`).
    pub width: u32,
    /// Text drawn beside each point (empty: none); used with [`LineStyle::Markers`].
    pub point_labels: Vec<String>,
}

impl Series {
    /// A solid line, width 2, automatic colour.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            style: LineStyle::Solid,
            colour: Colour::Auto,
            width: 2,
            point_labels: Vec::new(),
        }
    }

    /// The same series with another style.
    pub fn with_style(mut self, style: LineStyle) -> Self {
        self.style = style;
        self
    }

    /// The same series with another colour.
    pub fn with_colour(mut self, colour: Colour) -> Self {
        self.colour = colour;
        self
    }

    /// The same series with another stroke width.
    pub fn with_width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    /// The same series with a label per point.
    pub fn with_point_labels(mut self, labels: Vec<String>) -> Self {
        self.point_labels = labels;
        self
    }
}

/// Where a panel's legend goes (inside the plotting area).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegendPosition {
    /// The candidate place (in the order of the variants below) that covers the fewest
    /// data points.
    Auto,
    /// Top right corner.
    UpperRight,
    /// Bottom right corner.
    LowerRight,
    /// Top left corner.
    UpperLeft,
    /// Bottom left corner.
    LowerLeft,
    /// Right edge, half way up.
    MiddleRight,
    /// Left edge, half way up.
    MiddleLeft,
    /// No legend.
    None,
}

/// One set of axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Caption above the axes.
    pub title: String,
    /// Label of the horizontal axis.
    pub x_label: String,
    /// Label of the vertical axis.
    pub y_label: String,
    /// Curves, drawn in order.
    pub series: Vec<Series>,
    /// Fixed vertical range; `None` for automatic.
    pub y_range: Option<(f64, f64)>,
    /// Fixed horizontal range; `None` for automatic.
    pub x_range: Option<(f64, f64)>,
    /// Logarithmic horizontal axis.
    pub x_log: bool,
    /// Logarithmic vertical axis.
    pub y_log: bool,
    /// Fixed tick positions on a linear `y` axis (e.g. every 15° for angles); `None` for
    /// automatic ticks. Ignored on a log axis.
    pub y_ticks: Option<Vec<f64>>,
    /// Legend placement.
    pub legend: LegendPosition,
}

impl Panel {
    /// An empty panel with linear automatic axes and an automatically placed legend.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            y_range: None,
            x_range: None,
            x_log: false,
            y_log: false,
            y_ticks: None,
            legend: LegendPosition::Auto,
        }
    }
}

/// A grid of panels under a title.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Title across the top (empty: none).
    pub title: String,
    /// Panels, filled row by row.
    pub panels: Vec<Panel>,
    /// Panels per row (at least 1).
    pub columns: usize,
    /// Size of each panel in pixels (width, height).
    pub panel_size: (u32, u32),
}

/// Height in pixels of the figure title band, when there is a title.
pub const TITLE_HEIGHT: u32 = 40;

impl Figure {
    /// An empty figure with panels of 640 × 420 pixels.
    pub fn new(title: impl Into<String>, columns: usize) -> Self {
        Figure {
            title: title.into(),
            panels: Vec::new(),
            columns,
            panel_size: (640, 420),
        }
    }

    /// Grid shape (rows, columns) used for the panels.
    pub fn grid(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        let cols = self.columns.clamp(1, n);
        (n.div_ceil(cols), cols)
    }

    /// Size of the whole SVG in pixels.
    pub fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        let title = if self.title.is_empty() {
            0
        } else {
            TITLE_HEIGHT
        };
        (
            self.panel_size.0 * cols as u32,
            self.panel_size.1 * rows as u32 + title,
        )
    }

    /// Font size of the title as given to plotters: 24, smaller for a title too long to fit
    /// the width (a rendered sans-serif title takes about 0.41 of this size per character;
    /// 0.45 leaves a margin).
    pub fn title_font_size(&self) -> f64 {
        let chars = self.title.chars().count().max(1) as f64;
        (0.95 * f64::from(self.size().0) / (0.45 * chars)).clamp(10.0, 24.0)
    }

    /// The figure as an SVG document.
    pub fn render_svg_string(&self) -> Result<String, FigureError> {
        let mut buf = String::new();
        {
            let root = SVGBackend::with_string(&mut buf, self.size()).into_drawing_area();
            root.fill(&WHITE).map_err(plot_err)?;
            let body = if self.title.is_empty() {
                root.clone()
            } else {
                let (top, rest) = root.split_vertically(TITLE_HEIGHT);
                top.draw(&Text::new(
                    self.title.clone(),
                    (self.size().0 as i32 / 2, TITLE_HEIGHT as i32 / 2),
                    (FONT, self.title_font_size())
                        .into_font()
                        .color(&BLACK)
                        .pos(plotters::style::text_anchor::Pos::new(
                            plotters::style::text_anchor::HPos::Center,
                            plotters::style::text_anchor::VPos::Center,
                        )),
                ))
                .map_err(plot_err)?;
                rest
            };
            let areas = body.split_evenly(self.grid());
            for (panel, area) in self.panels.iter().zip(areas.iter()) {
                draw::draw_panel(area, panel)?;
            }
            root.present().map_err(plot_err)?;
        }
        Ok(buf)
    }

    /// Render and write the SVG to `path`.
    pub fn write_svg(&self, path: &Path) -> Result<(), FigureError> {
        let svg = self.render_svg_string()?;
        std::fs::write(path, svg)?;
        Ok(())
    }
}

/// Failure to render or write a figure.
#[derive(Debug)]
pub enum FigureError {
    /// Writing the file failed.
    Io(io::Error),
    /// plotters reported an error while drawing.
    Plot(String),
}

impl fmt::Display for FigureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FigureError::Io(e) => write!(f, "cannot write figure: {e}"),
            FigureError::Plot(e) => write!(f, "cannot draw figure: {e}"),
        }
    }
}

impl StdError for FigureError {
    fn source(&self) -> Option<&(dyn StdError + 'static)> {
        match self {
            FigureError::Io(e) => Some(e),
            FigureError::Plot(_) => None,
        }
    }
}

impl From<io::Error> for FigureError {
    fn from(e: io::Error) -> Self {
        FigureError::Io(e)
    }
}

pub(crate) fn plot_err(e: impl fmt::Display) -> FigureError {
    FigureError::Plot(e.to_string())
}

#[cfg(test)]
mod tests {
    use super::prepare::prepare;
    use super::test_support::*;
    use super::*;

    #[test]
    fn awkward_input_renders_without_panicking() {
        // No panels at all.
        let svg = Figure::new("empty", 2).render_svg_string().unwrap();
        roxmltree::Document::parse(&svg).unwrap();

        let mut fig = Figure::new("", 3);
        let mut add = |p: Panel| fig.panels.push(p);
        // x and y of different lengths: the extra x values are ignored.
        let mut p = Panel::new("lengths", "x", "y");
        p.series
            .push(Series::new("a", vec![0.0, 1.0, 2.0, 3.0], vec![1.0, 2.0]));
        assert_eq!(prepare(&p).items[0].lines, [vec![(0.0, 1.0), (1.0, 2.0)]]);
        add(p);
        // Infinities and magnitudes beyond 1e300 are gaps; ranges stay finite.
        let mut p = Panel::new("huge", "x", "y");
        p.series.push(Series::new(
            "b",
            vec![0.0, 1.0, 2.0, 3.0],
            vec![-1e299, f64::INFINITY, 1e299, 1e308],
        ));
        let prep = prepare(&p);
        assert!(prep.y.0.is_finite() && prep.y.1.is_finite() && prep.y.0 < prep.y.1);
        assert_eq!(prep.items[0].dots.len(), 2);
        add(p);
        // Subnormal values and a tiny span around a large value.
        let mut p = Panel::new("tiny", "x", "y");
        p.series
            .push(Series::new("t", vec![0.0, 1.0], vec![1e-310, 3e-310]));
        p.series
            .push(Series::new("u", vec![0.0, 1.0], vec![1.0, 1.0 + 1e-15]));
        add(p);
        // Log axes with nothing positive: no data, default range.
        let mut p = Panel::new("log", "x", "y");
        p.x_log = true;
        p.y_log = true;
        p.series
            .push(Series::new("c", vec![-1.0, 0.0], vec![1.0, 2.0]));
        assert!(prepare(&p).items.is_empty());
        add(p);
        // Reversed and zero-width fixed ranges are repaired.
        let mut p = Panel::new("ranges", "x", "y");
        p.x_range = Some((5.0, 1.0));
        p.y_range = Some((2.0, 2.0));
        p.series
            .push(Series::new("d", vec![1.0, 5.0], vec![2.0, 2.0]));
        let prep = prepare(&p);
        assert_eq!(prep.x, (1.0, 5.0));
        assert!(prep.y.0 < 2.0 && prep.y.1 > 2.0);
        add(p);
        // A point label on a line series, labels shorter than the data, an empty label.
        let mut p = Panel::new("labels", "x", "y");
        p.series.push(
            Series::new("", vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 0.0])
                .with_point_labels(vec!["x".into()]),
        );
        add(p);
        let svg = fig.render_svg_string().unwrap();
        roxmltree::Document::parse(&svg).unwrap();
        assert_eq!(fig.grid(), (2, 3));
        assert_eq!(fig.panels.len(), 6);
        // A long title is set smaller so that it fits the width; a short one is not.
        assert_eq!(fig.title_font_size(), 24.0);
        fig.title = "x".repeat(200);
        let size = fig.title_font_size();
        assert!(
            size < 24.0 && 200.0 * 0.45 * size <= f64::from(fig.size().0),
            "{size}"
        );
    }

    #[test]
    fn write_svg_writes_the_rendered_document() {
        let fig = dem_figure("file", &synthetic_dem(50), Some(2.8));
        let dir = std::env::temp_dir().join(format!("shearcell-svg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("fig.svg");
        fig.write_svg(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, fig.render_svg_string().unwrap());
        let doc = roxmltree::Document::parse(&text).unwrap();
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg");
        assert_eq!(root.attribute("width"), Some("1280"));
        assert_eq!(root.attribute("height"), Some("880"));
        assert!(matches!(
            fig.write_svg(&dir.join("no/such/dir.svg")),
            Err(FigureError::Io(_))
        ));
        std::fs::remove_dir_all(&dir).unwrap();

        // Optional: keep copies for eyeballing (SHEARCELL_FIGURE_DIR=/some/dir).
        if let Some(out) = std::env::var_os("SHEARCELL_FIGURE_DIR") {
            let out = std::path::PathBuf::from(out);
            std::fs::create_dir_all(&out).unwrap();
            let dem = synthetic_dem(801);
            dem_figure(
                "Synthetic dense mix (DEM layout, Figs. 4–7)",
                &dem,
                Some(2.8),
            )
            .write_svg(&out.join("dem.svg"))
            .unwrap();
            // A smoother "continuum" version of the same, overlaid on the DEM curves.
            let smooth = |name: &str| {
                let v = dem.column(name).unwrap();
                (0..v.len())
                    .map(|i| {
                        let w = &v[i.saturating_sub(15)..(i + 16).min(v.len())];
                        let ok: Vec<f64> = w.iter().copied().filter(|x| x.is_finite()).collect();
                        if ok.is_empty() {
                            f64::NAN
                        } else {
                            ok.iter().sum::<f64>() / ok.len() as f64
                        }
                    })
                    .collect::<Vec<f64>>()
            };
            let cont = Table::from_columns(vec![
                ("t", dem.column("t").unwrap().to_vec()),
                ("sigma_xx", smooth("sigma_xx")),
                ("sigma_zz", smooth("sigma_zz")),
                ("sigma_xz", smooth("sigma_xz")),
                ("angle_stress_deg", smooth("angle_stress_deg")),
                ("angle_strain_rate_deg", smooth("angle_strain_rate_deg")),
                ("ratio_xx_zz", smooth("ratio_xx_zz")),
                ("ratio_xz_zz", smooth("ratio_xz_zz")),
                ("solid_fraction", smooth("solid_fraction_region")),
            ])
            .unwrap();
            continuum_figure(
                "Synthetic continuum vs DEM (Figs. 9–10 layout)",
                &cont,
                Some(&dem),
                Some(2.8),
            )
            .write_svg(&out.join("continuum.svg"))
            .unwrap();
            let points: Vec<ScatterPoint> = [
                ("spheres", "dt", 3e-2, 40.0),
                ("spheres", "dt/2", 8e-3, 80.0),
                ("spheres", "dt/4", 2e-3, 160.0),
                ("polyhedra", "dt", 5e-2, 180.0),
                ("polyhedra", "dt/2", 1.2e-2, 370.0),
                ("polyhedra", "dt/4", 3e-3, 740.0),
            ]
            .into_iter()
            .map(|(g, l, x, y)| ScatterPoint {
                group: g.into(),
                label: l.into(),
                x,
                y,
            })
            .collect();
            scatter_figure(
                "Run time against error (synthetic)",
                "relative error",
                "run time (s)",
                &points,
                true,
            )
            .write_svg(&out.join("scatter.svg"))
            .unwrap();
        }
    }
}
