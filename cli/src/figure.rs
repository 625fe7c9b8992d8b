//! Multi-panel SVG figures (plotters' SVG backend, no font files needed).
//!
//! The data model is generic: a [`Figure`] is a grid of [`Panel`]s, each holding
//! [`Series`] of `(x, y)` values. Builders give the paper's layouts:
//!
//! - [`dem_figure`]: the four panels of Langston, Ai & Yu (2013) Figs. 4–7 from a DEM time
//!   series [`Table`] (columns listed at [`dem_figure`]);
//! - [`continuum_figure`]: the same four panels for the continuum model (Figs. 9–10: no wall
//!   stress, no σyy), optionally overlaying the DEM curves dashed in the same colours;
//! - [`scatter_figure`]: labelled points, e.g. run time against error, optionally log–log.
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
//! - panels without data get empty axes reading "no data".

use std::error::Error as StdError;
use std::fmt;
use std::io;
use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{BoldPoints, KeyPointHint, NoDefaultFormatting, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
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
const FONT: &str = "sans-serif";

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

/// Places tried by [`LegendPosition::Auto`], in order of preference.
const LEGEND_CANDIDATES: [LegendPosition; 6] = [
    LegendPosition::UpperRight,
    LegendPosition::LowerRight,
    LegendPosition::UpperLeft,
    LegendPosition::LowerLeft,
    LegendPosition::MiddleRight,
    LegendPosition::MiddleLeft,
];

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
                    (FONT, 24).into_font().color(&BLACK).pos(
                        plotters::style::text_anchor::Pos::new(
                            plotters::style::text_anchor::HPos::Center,
                            plotters::style::text_anchor::VPos::Center,
                        ),
                    ),
                ))
                .map_err(plot_err)?;
                rest
            };
            let areas = body.split_evenly(self.grid());
            for (panel, area) in self.panels.iter().zip(areas.iter()) {
                draw_panel(area, panel)?;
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

fn plot_err(e: impl fmt::Display) -> FigureError {
    FigureError::Plot(e.to_string())
}

// ---------------------------------------------------------------------------------------
// Preparing a panel: ranges, gaps, clipping. Everything here works in "axis space", where
// a log axis holds log10 of the value, so that clipping follows the drawn straight lines.

/// Largest magnitude drawn; larger values are gaps (keeps every span finite).
const MAX_ABS: f64 = 1e300;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Axis {
    log: bool,
}

impl Axis {
    fn valid(self, v: f64) -> bool {
        v.is_finite() && v.abs() <= MAX_ABS && (!self.log || v > 0.0)
    }
    fn fwd(self, v: f64) -> f64 {
        if self.log { v.log10() } else { v }
    }
    fn inv(self, v: f64) -> f64 {
        if self.log { 10f64.powf(v) } else { v }
    }
    /// Padding for a degenerate (single-valued) range at `v` (axis space).
    fn degenerate_pad(self, v: f64) -> f64 {
        if self.log {
            0.5
        } else if v != 0.0 {
            0.05 * v.abs()
        } else {
            1.0
        }
    }
    /// Range in axis space from finite axis-space values, with margins.
    fn auto(self, values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        if !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        let span = hi - lo;
        if span <= 1e-12 * lo.abs().max(hi.abs()) {
            let pad = self.degenerate_pad(0.5 * (lo + hi));
            Some((lo - pad, hi + pad))
        } else {
            Some((lo - 0.05 * span, hi + 0.05 * span))
        }
    }
    /// A user range in data space converted to a usable axis-space range.
    fn fixed(self, range: Option<(f64, f64)>) -> Option<(f64, f64)> {
        let (a, b) = range?;
        if !(self.valid(a) && self.valid(b)) {
            return None;
        }
        let (lo, hi) = (self.fwd(a.min(b)), self.fwd(a.max(b)));
        if hi - lo <= 1e-12 * lo.abs().max(hi.abs()) {
            let pad = self.degenerate_pad(lo);
            Some((lo - pad, hi + pad))
        } else {
            Some((lo, hi))
        }
    }
    fn default_range(self) -> (f64, f64) {
        (0.0, 1.0)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Rect {
    x: (f64, f64),
    y: (f64, f64),
}

impl Rect {
    fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x.0 && p.0 <= self.x.1 && p.1 >= self.y.0 && p.1 <= self.y.1
    }

    /// Liang–Barsky clipping of the segment `p`–`q`.
    fn clip(&self, p: (f64, f64), q: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
        let (dx, dy) = (q.0 - p.0, q.1 - p.1);
        let mut t0 = 0.0f64;
        let mut t1 = 1.0f64;
        for (denom, num) in [
            (-dx, p.0 - self.x.0),
            (dx, self.x.1 - p.0),
            (-dy, p.1 - self.y.0),
            (dy, self.y.1 - p.1),
        ] {
            if denom == 0.0 {
                if num < 0.0 {
                    return None;
                }
            } else {
                let t = num / denom;
                if denom < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if t0 > t1 {
            return None;
        }
        let at = |t: f64| {
            if t == 0.0 {
                p
            } else if t == 1.0 {
                q
            } else {
                (p.0 + t * dx, p.1 + t * dy)
            }
        };
        Some((at(t0), at(t1)))
    }
}

/// A series ready to draw: data-space coordinates, clipped.
#[derive(Clone, Debug, PartialEq)]
struct Drawable {
    label: String,
    rgb: (u8, u8, u8),
    style: LineStyle,
    width: u32,
    /// Polylines of at least two points.
    lines: Vec<Vec<(f64, f64)>>,
    /// Single points: markers, or isolated points of a line, with their labels.
    dots: Vec<((f64, f64), Option<String>)>,
}

/// A panel ready to draw: axis ranges in data space and drawable series.
#[derive(Clone, Debug, PartialEq)]
struct Prepared {
    x: (f64, f64),
    y: (f64, f64),
    items: Vec<Drawable>,
}

/// A run of valid points: (index in the series, axis-space point).
type Run = Vec<(usize, (f64, f64))>;

/// Valid runs of a series, in axis space, with point indices.
fn runs(s: &Series, xa: Axis, ya: Axis) -> Vec<Run> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for (i, (&x, &y)) in s.x.iter().zip(&s.y).enumerate() {
        if xa.valid(x) && ya.valid(y) {
            cur.push((i, (xa.fwd(x), ya.fwd(y))));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

fn prepare(panel: &Panel) -> Prepared {
    let xa = Axis { log: panel.x_log };
    let ya = Axis { log: panel.y_log };
    let all: Vec<Vec<Run>> = panel.series.iter().map(|s| runs(s, xa, ya)).collect();
    let points = || all.iter().flatten().flatten().map(|&(_, p)| p);

    let x = xa
        .fixed(panel.x_range)
        .or_else(|| xa.auto(points().map(|p| p.0)))
        .unwrap_or(xa.default_range());
    let y = ya
        .fixed(panel.y_range)
        .or_else(|| ya.auto(points().filter(|p| p.0 >= x.0 && p.0 <= x.1).map(|p| p.1)))
        .unwrap_or(ya.default_range());
    let rect = Rect { x, y };
    let to_data = |p: (f64, f64)| (xa.inv(p.0), ya.inv(p.1));

    let mut items = Vec::new();
    for (pos, (s, runs)) in panel.series.iter().zip(&all).enumerate() {
        if runs.is_empty() {
            continue; // empty series: skipped, no legend entry
        }
        let mut d = Drawable {
            label: s.label.clone(),
            rgb: s.colour.rgb(pos),
            style: s.style,
            width: s.width.max(1),
            lines: Vec::new(),
            dots: Vec::new(),
        };
        let label_of = |i: usize| s.point_labels.get(i).filter(|l| !l.is_empty()).cloned();
        for run in runs {
            if s.style == LineStyle::Markers || run.len() == 1 {
                for &(i, p) in run {
                    if rect.contains(p) {
                        d.dots.push((to_data(p), label_of(i)));
                    }
                }
                continue;
            }
            let mut cur: Vec<(f64, f64)> = Vec::new();
            for w in run.windows(2) {
                match rect.clip(w[0].1, w[1].1) {
                    Some((a, b)) => {
                        if cur.last() != Some(&a) {
                            if cur.len() >= 2 {
                                d.lines.push(
                                    std::mem::take(&mut cur).into_iter().map(to_data).collect(),
                                );
                            }
                            cur = vec![a];
                        }
                        cur.push(b);
                    }
                    None => {
                        if cur.len() >= 2 {
                            d.lines
                                .push(std::mem::take(&mut cur).into_iter().map(to_data).collect());
                        }
                        cur.clear();
                    }
                }
            }
            if cur.len() >= 2 {
                d.lines.push(cur.into_iter().map(to_data).collect());
            }
        }
        items.push(d);
    }
    Prepared {
        x: (xa.inv(x.0), xa.inv(x.1)),
        y: (ya.inv(y.0), ya.inv(y.1)),
        items,
    }
}

// ---------------------------------------------------------------------------------------
// Drawing

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), FigureError> {
    let prep = prepare(panel);
    let (x0, x1) = prep.x;
    let (y0, y1) = prep.y;
    let ticks = panel.y_ticks.clone().filter(|_| !panel.y_log);
    let lin = |a: f64, b: f64, ticks: Option<Vec<f64>>| Coord {
        inner: RangedCoordf64::from(a..b),
        log: false,
        ticks,
    };
    let log = |a: f64, b: f64| Coord {
        inner: LogCoord::from((a..b).log_scale()),
        log: true,
        ticks: None,
    };
    match (panel.x_log, panel.y_log) {
        (false, false) => draw_with(area, panel, &prep, lin(x0, x1, None), lin(y0, y1, ticks)),
        (true, false) => draw_with(area, panel, &prep, log(x0, x1), lin(y0, y1, ticks)),
        (false, true) => draw_with(area, panel, &prep, lin(x0, x1, None), log(y0, y1)),
        (true, true) => draw_with(area, panel, &prep, log(x0, x1), log(y0, y1)),
    }
}

/// An axis: plotters' linear or log coordinate with our tick labels and optional fixed ticks.
struct Coord<R> {
    inner: R,
    log: bool,
    ticks: Option<Vec<f64>>,
}

impl<R: Ranged<ValueType = f64>> Ranged for Coord<R> {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        match &self.ticks {
            Some(t) if !hint.weight().allow_light_points() => {
                let r = self.inner.range();
                t.iter()
                    .copied()
                    .filter(|v| *v >= r.start.min(r.end) && *v <= r.start.max(r.end))
                    .collect()
            }
            _ if self.log => {
                let r = self.inner.range();
                log_ticks(
                    (r.start, r.end),
                    hint.max_num_points(),
                    hint.weight().allow_light_points(),
                )
            }
            _ => self.inner.key_points(hint),
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }

    fn axis_pixel_range(&self, limit: (i32, i32)) -> std::ops::Range<i32> {
        self.inner.axis_pixel_range(limit)
    }
}

impl<R: Ranged<ValueType = f64>> ValueFormatter<f64> for Coord<R> {
    fn format_ext(&self, value: &f64) -> String {
        let r = self.inner.range();
        let ticks = self.key_points(BoldPoints(TICKS));
        format_tick(*value, (r.start, r.end), &ticks, self.log)
    }
}

/// Ticks of a log axis over `(a, b)` (both > 0): powers of ten (every n-th one over many
/// decades), with 2× and 5× (or 2×, 3×, 5×) them over few decades, linear-style ticks in a
/// range too narrow for those; with `light`, every integer multiple when not too many.
fn log_ticks((a, b): (f64, f64), max: usize, light: bool) -> Vec<f64> {
    let (lo, hi) = (a.min(b), a.max(b));
    if !(lo > 0.0 && hi.is_finite()) || max == 0 {
        return Vec::new();
    }
    let decades = (hi / lo).log10();
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let with = |mults: &[f64], every: i32| -> Vec<f64> {
        (k0..=k1)
            .filter(|k| (k - k0) % every == 0)
            .flat_map(|k| mults.iter().map(move |m| m * 10f64.powi(k)))
            .filter(|v| *v >= lo * (1.0 - 1e-12) && *v <= hi * (1.0 + 1e-12))
            .collect()
    };
    if light {
        let t = with(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0], 1);
        if t.len() <= max {
            return t;
        }
        return log_ticks((lo, hi), max, false);
    }
    let mults: &[f64] = if decades > 2.5 {
        &[1.0]
    } else if decades > 1.0 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0, 2.0, 3.0, 5.0]
    };
    let t = with(mults, 1);
    if t.len() < 2 {
        RangedCoordf64::from(lo..hi).key_points(max)
    } else if t.len() <= max {
        t
    } else {
        (1..)
            .map(|every| with(&[1.0], every))
            .find(|t| t.len() <= max)
            .unwrap_or_default()
    }
}

/// Number of labelled ticks asked of plotters per axis.
const TICKS: usize = 7;

/// Tick label: on a linear axis, the fewest decimals that show every tick exactly; on a log
/// axis, the shortest form; scientific notation for very large or very small magnitudes.
fn format_tick(v: f64, (a, b): (f64, f64), ticks: &[f64], log: bool) -> String {
    let big = a.abs().max(b.abs());
    let sci = |v: f64| {
        if v == 0.0 {
            return "0".to_owned();
        }
        let s = format!("{v:.2e}");
        // 1.50e-3 -> 1.5e-3, 1.00e-3 -> 1e-3
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m}e{e}")
    };
    if log {
        if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
            sci(v)
        } else {
            format!("{}", (v * 1e6).round() / 1e6)
        }
    } else if !(1e-3..1e6).contains(&big) {
        sci(v)
    } else {
        let exact = |d: i32| {
            let m = 10f64.powi(d);
            ticks
                .iter()
                .all(|t| ((t * m).round() - t * m).abs() < 1e-6 * (1.0 + (t * m).abs()))
        };
        let decimals = (0..=8).find(|&d| exact(d)).unwrap_or(8) as usize;
        let s = format!("{v:.decimals$}");
        match s.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_owned(),
            _ => s,
        }
    }
}

/// Fraction of the plotting area (width, height) an estimated legend box covers.
fn legend_box(prep: &Prepared, plot: (u32, u32)) -> (f64, f64) {
    let labelled: Vec<&Drawable> = prep.items.iter().filter(|d| !d.label.is_empty()).collect();
    let chars = labelled
        .iter()
        .map(|d| d.label.chars().count())
        .max()
        .unwrap_or(0);
    let w = 6.5 * chars as f64 + 60.0;
    let h = 18.5 * labelled.len() as f64 + 14.0;
    (
        (w / plot.0.max(1) as f64).min(1.0),
        (h / plot.1.max(1) as f64).min(1.0),
    )
}

/// The first of [`LEGEND_CANDIDATES`] whose box covers the fewest samples of the data.
fn auto_legend(panel: &Panel, prep: &Prepared, frac: (f64, f64)) -> LegendPosition {
    let xa = Axis { log: panel.x_log };
    let ya = Axis { log: panel.y_log };
    let (x0, x1) = (xa.fwd(prep.x.0), xa.fwd(prep.x.1));
    let (y0, y1) = (ya.fwd(prep.y.0), ya.fwd(prep.y.1));
    let to_frac = |p: (f64, f64)| {
        (
            (xa.fwd(p.0) - x0) / (x1 - x0),
            (ya.fwd(p.1) - y0) / (y1 - y0),
        )
    };
    // Sample the lines every ~1 % of the axes, plus every dot.
    let mut samples = Vec::new();
    for d in &prep.items {
        for line in &d.lines {
            for w in line.windows(2) {
                let (a, b) = (to_frac(w[0]), to_frac(w[1]));
                let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) * 100.0)
                    .ceil()
                    .clamp(1.0, 100.0) as usize;
                samples.extend((0..n).map(|k| {
                    let t = k as f64 / n as f64;
                    (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
                }));
            }
            samples.extend(line.last().map(|&p| to_frac(p)));
        }
        samples.extend(d.dots.iter().map(|(p, _)| to_frac(*p)));
    }
    let (bw, bh) = frac;
    let covered = |pos: LegendPosition| {
        let (fx0, fx1) = match pos {
            LegendPosition::UpperLeft | LegendPosition::LowerLeft | LegendPosition::MiddleLeft => {
                (0.0, bw)
            }
            _ => (1.0 - bw, 1.0),
        };
        let (fy0, fy1) = match pos {
            LegendPosition::UpperRight | LegendPosition::UpperLeft => (1.0 - bh, 1.0),
            LegendPosition::LowerRight | LegendPosition::LowerLeft => (0.0, bh),
            _ => (0.5 - bh / 2.0, 0.5 + bh / 2.0),
        };
        samples
            .iter()
            .filter(|p| p.0 >= fx0 && p.0 <= fx1 && p.1 >= fy0 && p.1 <= fy1)
            .count()
    };
    let mut best = (usize::MAX, LegendPosition::UpperRight);
    for pos in LEGEND_CANDIDATES {
        let c = covered(pos);
        if c < best.0 {
            best = (c, pos);
        }
    }
    best.1
}

fn draw_with<DB, X, Y>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    prep: &Prepared,
    xs: X,
    ys: Y,
) -> Result<(), FigureError>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64);
    if !panel.title.is_empty() {
        builder.caption(&panel.title, (FONT, 18));
    }
    let mut chart = builder.build_cartesian_2d(xs, ys).map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_labels(TICKS)
        .y_labels(TICKS)
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(242, 242, 242))
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .draw()
        .map_err(plot_err)?;

    let mut labelled = false;
    for d in &prep.items {
        let (r, g, b) = d.rgb;
        let colour = RGBColor(r, g, b);
        let stroke = ShapeStyle {
            color: colour.to_rgba(),
            filled: false,
            stroke_width: d.width,
        };
        let dash = (4 * d.width + 2) as i32;

        // Legend anchor: an empty element series carrying the label.
        if !d.label.is_empty() && panel.legend != LegendPosition::None {
            labelled = true;
            let anno = chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(plot_err)?;
            let anno = anno.label(d.label.as_str());
            match d.style {
                LineStyle::Solid => {
                    anno.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], stroke));
                }
                LineStyle::Dashed => {
                    anno.legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (dash.min(10), 0)], stroke)
                            + PathElement::new(vec![(14, 0), (14 + dash.min(10), 0)], stroke)
                    });
                }
                LineStyle::Markers => {
                    let r = d.width + 2;
                    anno.legend(move |(x, y)| Circle::new((x + 12, y), r, stroke.filled()));
                }
            }
        }

        for line in &d.lines {
            match d.style {
                LineStyle::Dashed => {
                    chart
                        .draw_series(DashedLineSeries::new(
                            line.iter().copied(),
                            dash,
                            dash / 2 + 2,
                            stroke,
                        ))
                        .map_err(plot_err)?;
                }
                _ => {
                    chart
                        .draw_series(LineSeries::new(line.iter().copied(), stroke))
                        .map_err(plot_err)?;
                }
            }
        }
        let radius = if d.style == LineStyle::Markers {
            d.width + 2
        } else {
            d.width + 1
        };
        chart
            .draw_series(
                d.dots
                    .iter()
                    .map(|&(p, _)| Circle::new(p, radius, stroke.filled())),
            )
            .map_err(plot_err)?;
        let font = (FONT, 12).into_font().color(&colour);
        chart
            .draw_series(d.dots.iter().filter_map(|(p, label)| {
                label
                    .as_ref()
                    .map(|l| EmptyElement::at(*p) + Text::new(l.clone(), (6, -14), font.clone()))
            }))
            .map_err(plot_err)?;
    }

    if prep
        .items
        .iter()
        .all(|d| d.lines.is_empty() && d.dots.is_empty())
    {
        let (xa, ya) = (Axis { log: panel.x_log }, Axis { log: panel.y_log });
        let mid = (
            xa.inv(0.5 * (xa.fwd(prep.x.0) + xa.fwd(prep.x.1))),
            ya.inv(0.5 * (ya.fwd(prep.y.0) + ya.fwd(prep.y.1))),
        );
        let style = (FONT, 16).into_font().color(&RGBColor(128, 128, 128)).pos(
            plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Center,
            ),
        );
        chart
            .draw_series(std::iter::once(Text::new("no data", mid, style)))
            .map_err(plot_err)?;
    }

    if labelled {
        let pos = match panel.legend {
            LegendPosition::Auto => auto_legend(
                panel,
                prep,
                legend_box(prep, chart.plotting_area().dim_in_pixel()),
            ),
            other => other,
        };
        let pos = match pos {
            LegendPosition::UpperLeft => SeriesLabelPosition::UpperLeft,
            LegendPosition::LowerRight => SeriesLabelPosition::LowerRight,
            LegendPosition::LowerLeft => SeriesLabelPosition::LowerLeft,
            LegendPosition::MiddleRight => SeriesLabelPosition::MiddleRight,
            LegendPosition::MiddleLeft => SeriesLabelPosition::MiddleLeft,
            _ => SeriesLabelPosition::UpperRight,
        };
        chart
            .configure_series_labels()
            .position(pos)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FONT, 13))
            .draw()
            .map_err(plot_err)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Tables

/// A table of named `f64` columns, stored column by column; missing values are NaN.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    names: Vec<String>,
    data: Vec<Vec<f64>>,
}

/// Failure to build or read a [`Table`].
#[derive(Debug)]
pub enum TableError {
    /// The file could not be read.
    Io(io::Error),
    /// The CSV could not be parsed.
    Csv(String),
    /// A cell is neither empty nor a number.
    Parse {
        /// 1-based line number in the file.
        line: u64,
        /// Column name.
        column: String,
        /// Cell text.
        value: String,
    },
    /// Columns of different lengths, or a row with more cells than the header.
    Shape(String),
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TableError::Io(e) => write!(f, "cannot read table: {e}"),
            TableError::Csv(e) => write!(f, "bad CSV: {e}"),
            TableError::Parse {
                line,
                column,
                value,
            } => {
                write!(
                    f,
                    "line {line}, column {column:?}: {value:?} is not a number"
                )
            }
            TableError::Shape(e) => write!(f, "bad table shape: {e}"),
        }
    }
}

impl StdError for TableError {
    fn source(&self) -> Option<&(dyn StdError + 'static)> {
        match self {
            TableError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl Table {
    /// A table from `(name, values)` pairs, all of the same length.
    pub fn from_columns<S: Into<String>>(columns: Vec<(S, Vec<f64>)>) -> Result<Table, TableError> {
        let mut t = Table::default();
        for (name, values) in columns {
            let name = name.into();
            if let Some(first) = t.data.first()
                && first.len() != values.len()
            {
                return Err(TableError::Shape(format!(
                    "column {name:?} has {} values, expected {}",
                    values.len(),
                    first.len()
                )));
            }
            t.names.push(name);
            t.data.push(values);
        }
        Ok(t)
    }

    /// Read a CSV file with a header row. Empty cells are NaN; `nan`, `inf` are accepted;
    /// a row shorter than the header (e.g. a line still being written) is padded with NaN.
    pub fn from_csv(path: &Path) -> Result<Table, TableError> {
        let file = std::fs::File::open(path).map_err(TableError::Io)?;
        Table::from_csv_reader(io::BufReader::new(file))
    }

    /// As [`Table::from_csv`], from any reader.
    pub fn from_csv_reader<R: io::Read>(reader: R) -> Result<Table, TableError> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(reader);
        let names: Vec<String> = rdr
            .headers()
            .map_err(|e| TableError::Csv(e.to_string()))?
            .iter()
            .map(str::to_owned)
            .collect();
        let mut data = vec![Vec::new(); names.len()];
        for record in rdr.records() {
            let record = record.map_err(|e| TableError::Csv(e.to_string()))?;
            let line = record.position().map_or(0, |p| p.line());
            if record.len() > names.len() {
                return Err(TableError::Shape(format!(
                    "line {line} has {} cells, the header {}",
                    record.len(),
                    names.len()
                )));
            }
            if record.iter().all(str::is_empty) {
                continue; // blank line
            }
            for (j, column) in data.iter_mut().enumerate() {
                let cell = record.get(j).unwrap_or("");
                let v = if cell.is_empty() {
                    f64::NAN
                } else {
                    cell.parse::<f64>().map_err(|_| TableError::Parse {
                        line,
                        column: names[j].clone(),
                        value: cell.to_owned(),
                    })?
                };
                column.push(v);
            }
        }
        Ok(Table { names, data })
    }

    /// The values of column `name` (the first, if the name is repeated).
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|j| self.data[j].as_slice())
    }

    /// Column names in order.
    pub fn column_names(&self) -> &[String] {
        &self.names
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }
}

// ---------------------------------------------------------------------------------------
// The paper's layouts

/// What one curve of a builder figure shows.
struct Curve {
    column: &'static str,
    label: &'static str,
    colour: usize,
    style: LineStyle,
    scale: f64,
}

const KPA: f64 = 1e-3;

const fn curve(
    column: &'static str,
    label: &'static str,
    colour: usize,
    style: LineStyle,
    scale: f64,
) -> Curve {
    Curve {
        column,
        label,
        colour,
        style,
        scale,
    }
}

use LineStyle::{Dashed, Solid};

/// Panel (a) of the DEM figure. Internal stresses solid, wall stresses dashed.
const DEM_STRESS: [Curve; 8] = [
    curve("sigma_xx", "σxx", 0, Solid, KPA),
    curve("sigma_yy", "σyy", 1, Solid, KPA),
    curve("sigma_zz", "σzz", 2, Solid, KPA),
    curve("sigma_xz", "σxz", 3, Solid, KPA),
    curve("wall_sigma_top", "wall σ top", 4, Dashed, KPA),
    curve("wall_sigma_bottom", "wall σ bottom", 5, Dashed, KPA),
    curve("wall_tau_top", "wall τ top", 6, Dashed, KPA),
    curve("wall_tau_bottom", "wall τ bottom", 7, Dashed, KPA),
];
const DEM_ANGLE: [Curve; 2] = [
    curve("angle_stress_deg", "major principal stress", 0, Solid, 1.0),
    curve(
        "angle_strain_rate_deg",
        "major principal strain rate",
        3,
        Solid,
        1.0,
    ),
];
const DEM_RATIO: [Curve; 3] = [
    curve("ratio_xx_zz", "σxx/σzz", 0, Solid, 1.0),
    curve("ratio_yy_zz", "σyy/σzz", 1, Solid, 1.0),
    curve("ratio_xz_zz", "σxz/σzz", 3, Solid, 1.0),
];
const DEM_FRACTION: [Curve; 2] = [
    curve("solid_fraction_region", "measurement sphere", 0, Solid, 1.0),
    curve("solid_fraction_cell", "whole cell", 1, Solid, 1.0),
];

/// Continuum panels, with the DEM column overlaid on each (colours match the DEM figure).
const CONT_STRESS: [(Curve, &str); 3] = [
    (curve("sigma_xx", "σxx", 0, Solid, KPA), "sigma_xx"),
    (curve("sigma_zz", "σzz", 2, Solid, KPA), "sigma_zz"),
    (curve("sigma_xz", "σxz", 3, Solid, KPA), "sigma_xz"),
];
const CONT_ANGLE: [(Curve, &str); 2] = [
    (
        curve("angle_stress_deg", "major principal stress", 0, Solid, 1.0),
        "angle_stress_deg",
    ),
    (
        curve(
            "angle_strain_rate_deg",
            "major principal strain rate",
            3,
            Solid,
            1.0,
        ),
        "angle_strain_rate_deg",
    ),
];
const CONT_RATIO: [(Curve, &str); 2] = [
    (
        curve("ratio_xx_zz", "σxx/σzz", 0, Solid, 1.0),
        "ratio_xx_zz",
    ),
    (
        curve("ratio_xz_zz", "σxz/σzz", 3, Solid, 1.0),
        "ratio_xz_zz",
    ),
];
const CONT_FRACTION: [(Curve, &str); 1] = [(
    curve("solid_fraction", "solid volume fraction", 0, Solid, 1.0),
    "solid_fraction_region",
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
    let t = table.column("t")?;
    let y = table.column(c.column)?;
    Some(Series {
        label,
        x: t.to_vec(),
        y: y.iter().map(|v| v * c.scale).collect(),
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
        .filter_map(|t| t.column("t"))
        .flatten()
        .copied()
        .filter(|v| v.is_finite());
    let (lo, hi) = ts.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let lo = t_min.filter(|v| v.is_finite()).unwrap_or(lo);
    (lo.is_finite() && hi.is_finite() && hi > lo).then_some((lo, hi))
}

/// Angle axis: 0–90° if the data (in the time range) fit, else 0–180°, else automatic.
fn angle_range(series: &[Series], x_range: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let inside = |t: f64| x_range.is_none_or(|(a, b)| t >= a && t <= b);
    let vals = series
        .iter()
        .flat_map(|s| s.x.iter().zip(&s.y))
        .filter(|(t, y)| inside(**t) && y.is_finite());
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, &y)| {
        (lo.min(y), hi.max(y))
    });
    if !lo.is_finite() || lo < 0.0 {
        None
    } else if hi <= 90.0 {
        Some((0.0, 90.0))
    } else if hi <= 180.0 {
        Some((0.0, 180.0))
    } else {
        None
    }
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
        if t == TITLE_B {
            p.y_range = angle_range(&series, x_range);
            if let Some((_, hi)) = p.y_range {
                let step = hi / 6.0;
                p.y_ticks = Some((0..=6).map(|k| k as f64 * step).collect());
            }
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
/// - (b) `angle_stress_deg`, `angle_strain_rate_deg`: degrees from `x` in the x–z plane;
///   the axis is 0–90° when the data fit, else 0–180°;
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
    let pick = |curves: &[(Curve, &'static str)]| -> Vec<Series> {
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
                    column: dem_col,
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
    use super::*;

    /// Deterministic noise in [-1, 1).
    struct Lcg(u64);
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
    pub(crate) fn synthetic_dem(rows: usize) -> Table {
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
    fn same(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
    }

    fn hex((r, g, b): (u8, u8, u8)) -> String {
        format!("#{r:02X}{g:02X}{b:02X}")
    }

    /// `(stroke colour, points)` of every polyline.
    fn polylines(svg: &str) -> Vec<(String, Vec<(f64, f64)>)> {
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
    fn circles(svg: &str) -> Vec<(String, f64, f64)> {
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

    fn texts(svg: &str) -> Vec<String> {
        let doc = roxmltree::Document::parse(svg).unwrap();
        doc.descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| n.text().unwrap_or("").trim().to_owned())
            .collect()
    }

    /// Panel index (row-major) of a pixel position.
    fn panel_at(fig: &Figure, (x, y): (f64, f64)) -> usize {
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
    fn preparation_stage_is_clipped_and_does_not_set_the_y_range() {
        let mut table = synthetic_dem(161);
        // A huge stress spike during preparation (t < 2.8) must not be drawn nor scale the axis.
        let t = table.column("t").unwrap().to_vec();
        let j = table.names.iter().position(|n| n == "sigma_zz").unwrap();
        for (v, &t) in table.data[j].iter_mut().zip(&t) {
            if (1.0..2.0).contains(&t) {
                *v = 1e7;
            }
        }
        let fig = dem_figure("x", &table, Some(2.8));
        let prep = prepare(&fig.panels[0]);
        assert!(
            prep.y.1 < 30.0,
            "y range {:?} kPa includes the preparation spike",
            prep.y
        );
        for d in &prep.items {
            for p in d
                .lines
                .iter()
                .flatten()
                .chain(d.dots.iter().map(|(p, _)| p))
            {
                assert!(
                    p.0 >= 2.8 - 1e-12 && p.0 <= 8.0 + 1e-12,
                    "{}: x {} outside",
                    d.label,
                    p.0
                );
                assert!(p.1 >= prep.y.0 && p.1 <= prep.y.1);
            }
        }
        // A line entering the range is cut at the boundary, not dropped.
        let szz = prep.items.iter().find(|d| d.label == "σzz").unwrap();
        assert!(szz.lines.iter().any(|l| (l[0].0 - 2.8).abs() < 1e-12));
    }

    #[test]
    fn nan_breaks_the_line_instead_of_drawing_to_zero() {
        let x: Vec<f64> = (0..10).map(f64::from).collect();
        let mut y: Vec<f64> = x.iter().map(|v| 10.0 + v).collect();
        y[4] = f64::NAN;
        let mut panel = Panel::new("gaps", "x", "y");
        panel
            .series
            .push(Series::new("gappy", x, y).with_colour(Colour::Rgb(1, 2, 3)));
        let mut fig = Figure::new("", 1);
        fig.panels.push(panel);
        let svg = fig.render_svg_string().unwrap();
        let mine: Vec<_> = polylines(&svg)
            .into_iter()
            .filter(|(c, _)| c == "#010203")
            .collect();
        let mut lens: Vec<usize> = mine.iter().map(|(_, p)| p.len()).collect();
        lens.sort();
        // Legend sample (2), then the two runs either side of the NaN (4 and 5 points).
        assert_eq!(lens, [2, 4, 5]);
        // No point is drawn at the bottom edge of the axes (where y = 0 or NaN→0 would land):
        // the data's lowest pixel is the first point, the highest y value at the top.
        let (w, h) = fig.size();
        for (_, pts) in &mine {
            for &(px, py) in pts {
                assert!(px > 0.0 && px < w as f64 && py > 0.0 && py < h as f64);
            }
        }
        let run4 = &mine.iter().find(|(_, p)| p.len() == 4).unwrap().1;
        let run5 = &mine.iter().find(|(_, p)| p.len() == 5).unwrap().1;
        assert!(
            run4.last().unwrap().0 < run5[0].0,
            "runs overlap: {run4:?} {run5:?}"
        );
        // y increases with x, so pixel y decreases along each run.
        assert!(run4.windows(2).all(|w| w[1].1 < w[0].1));
        assert!(run5[0].1 < run4[3].1);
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
    fn constant_series_gets_a_nondegenerate_range() {
        for c in [0.0, 5.0, -2e-9] {
            let mut panel = Panel::new("const", "x", "y");
            panel.series.push(
                Series::new("c", vec![0.0, 1.0, 2.0, 3.0], vec![c; 4])
                    .with_colour(Colour::Rgb(9, 9, 9)),
            );
            let prep = prepare(&panel);
            assert!(prep.y.0 < c && c < prep.y.1, "{c}: {:?}", prep.y);
            assert!(
                (prep.x.0 + 0.15).abs() < 1e-12 && (prep.x.1 - 3.15).abs() < 1e-12,
                "{:?}",
                prep.x
            );
            let mut fig = Figure::new("", 1);
            fig.panels.push(panel);
            let svg = fig.render_svg_string().unwrap();
            let line = polylines(&svg)
                .into_iter()
                .find(|(col, p)| col == "#090909" && p.len() == 4)
                .unwrap()
                .1;
            assert!(line.iter().all(|p| p.1 == line[0].1), "not flat: {line:?}");
        }
        // Constant x too: a vertical line in a non-degenerate x range.
        let mut panel = Panel::new("", "x", "y");
        panel
            .series
            .push(Series::new("v", vec![1.0; 3], vec![0.0, 1.0, 2.0]));
        let prep = prepare(&panel);
        assert!(prep.x.0 < 1.0 && prep.x.1 > 1.0);
    }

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
    fn tick_labels_use_the_decimals_the_ticks_need() {
        let f = |v, r, t: &[f64]| format_tick(v, r, t, false);
        assert_eq!(f(0.47, (0.45, 0.5), &[0.46, 0.47, 0.48]), "0.47");
        assert_eq!(f(15.0, (0.0, 90.0), &[0.0, 15.0, 30.0]), "15");
        assert_eq!(f(1.0, (0.0, 1.4), &[0.0, 0.5, 1.0]), "1.0");
        assert_eq!(f(0.0, (0.0, 1.4), &[0.0, 0.5, 1.0]), "0.0");
        assert_eq!(f(-0.0, (-1.0, 1.0), &[-0.5, 0.0, 0.5]), "0.0");
        assert_eq!(f(2.5e-4, (0.0, 5e-4), &[0.0, 2.5e-4, 5e-4]), "2.5e-4");
        assert_eq!(f(2e6, (0.0, 5e6), &[0.0, 2e6]), "2e6");
        assert_eq!(format_tick(1e-4, (1e-5, 1.0), &[], true), "1e-4");
        assert_eq!(format_tick(0.02, (1e-3, 1.0), &[], true), "0.02");
        assert_eq!(format_tick(300.0, (1.0, 1e3), &[], true), "300");
    }

    #[test]
    fn log_axes_get_enough_ticks() {
        assert_eq!(
            log_ticks((1e-3, 1e3), 7, false),
            [1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1e3]
        );
        assert_eq!(
            log_ticks((1e-12, 1.0), 7, false),
            [1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2, 1.0]
        );
        assert_eq!(
            log_ticks((1.5e-3, 6e-2), 7, false),
            [2e-3, 5e-3, 1e-2, 2e-2, 5e-2]
        );
        assert_eq!(
            log_ticks((30.0, 800.0), 7, false),
            [50.0, 100.0, 200.0, 500.0]
        );
        // Narrow range: linear-looking ticks rather than none.
        let t = log_ticks((110.0, 130.0), 7, false);
        assert!(
            t.len() >= 2 && t.iter().all(|v| (110.0..=130.0).contains(v)),
            "{t:?}"
        );
        let light = log_ticks((1.0, 100.0), 30, true);
        assert_eq!(light.len(), 19);
        assert_eq!(log_ticks((1e-12, 1.0), 7, true).len(), 7);
    }

    #[test]
    fn legend_goes_where_the_data_are_not() {
        let x: Vec<f64> = (0..50).map(f64::from).collect();
        let rising = |k: f64| Series::new("rising", x.clone(), x.iter().map(|v| k * v).collect());
        let mut panel = Panel::new("", "x", "y");
        panel.series.push(rising(1.0));
        let prep = prepare(&panel);
        assert_eq!(
            auto_legend(&panel, &prep, (0.3, 0.2)),
            LegendPosition::LowerRight
        );
        panel.series[0] = rising(-1.0);
        let prep = prepare(&panel);
        assert_eq!(
            auto_legend(&panel, &prep, (0.3, 0.2)),
            LegendPosition::UpperRight
        );
        // A horizontal line across the top and one across the bottom: the middle is free.
        panel.series = vec![
            Series::new("top", x.clone(), vec![1.0; 50]),
            Series::new("bottom", x.clone(), vec![0.0; 50]),
        ];
        let prep = prepare(&panel);
        assert_eq!(
            auto_legend(&panel, &prep, (0.3, 0.2)),
            LegendPosition::MiddleRight
        );

        // In the SVG, the legend of a rising line sits in the lower half, to the right.
        panel.series = vec![rising(1.0)];
        let mut fig = Figure::new("", 1);
        fig.panels.push(panel);
        let svg = fig.render_svg_string().unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let label = doc
            .descendants()
            .find(|n| n.has_tag_name("text") && n.text().map(str::trim) == Some("rising"))
            .unwrap();
        let y: f64 = label.attribute("y").unwrap().parse().unwrap();
        let lx: f64 = label.attribute("x").unwrap().parse().unwrap();
        assert!(
            y > fig.panel_size.1 as f64 / 2.0 && lx > fig.panel_size.0 as f64 / 2.0,
            "legend at {lx},{y}"
        );
    }

    #[test]
    fn angle_axis_is_0_90_or_0_180() {
        let s = |ys: Vec<f64>| {
            vec![Series::new(
                "a",
                (0..ys.len()).map(|i| i as f64).collect(),
                ys,
            )]
        };
        assert_eq!(
            angle_range(&s(vec![10.0, 90.0, 45.0]), None),
            Some((0.0, 90.0))
        );
        assert_eq!(angle_range(&s(vec![10.0, 135.0]), None), Some((0.0, 180.0)));
        assert_eq!(angle_range(&s(vec![-10.0, 45.0]), None), None);
        // Only the shown time range counts.
        assert_eq!(
            angle_range(&s(vec![135.0, 45.0, 50.0]), Some((1.0, 2.0))),
            Some((0.0, 90.0))
        );
    }

    #[test]
    fn table_from_csv_reads_gaps_and_truncated_rows() {
        let csv = "t, sigma_xx ,sigma_zz\n0,1,2\n0.5,,3\n1.0,nan,4\n\n1.5,7\n";
        let t = Table::from_csv_reader(csv.as_bytes()).unwrap();
        assert_eq!(t.column_names(), ["t", "sigma_xx", "sigma_zz"]);
        assert_eq!(t.n_rows(), 4);
        assert_eq!(t.column("t").unwrap(), [0.0, 0.5, 1.0, 1.5]);
        let sxx = t.column("sigma_xx").unwrap();
        assert_eq!(sxx[0], 1.0);
        assert!(sxx[1].is_nan() && sxx[2].is_nan());
        assert_eq!(sxx[3], 7.0);
        assert!(t.column("sigma_zz").unwrap()[3].is_nan());
        assert!(t.column("nope").is_none());

        let err = Table::from_csv_reader("t,a\n0,x\n".as_bytes()).unwrap_err();
        assert!(
            matches!(&err, TableError::Parse { line: 2, column, value } if column == "a" && value == "x"),
            "{err}"
        );
        assert!(matches!(
            Table::from_csv_reader("t\n0,1\n".as_bytes()),
            Err(TableError::Shape(_))
        ));
        assert!(matches!(
            Table::from_columns(vec![("a", vec![1.0]), ("b", vec![])]),
            Err(TableError::Shape(_))
        ));

        let dir = std::env::temp_dir().join(format!("shearcell-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        std::fs::write(&path, csv).unwrap();
        assert_eq!(
            Table::from_csv(&path).unwrap().column("t").unwrap(),
            [0.0, 0.5, 1.0, 1.5]
        );
        assert!(matches!(
            Table::from_csv(&dir.join("missing.csv")),
            Err(TableError::Io(_))
        ));
        std::fs::remove_dir_all(&dir).unwrap();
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
