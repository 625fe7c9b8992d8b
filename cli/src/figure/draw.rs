//! Drawing a prepared panel with plotters: axes with our tick positions and labels, lines,
//! dashes, dots and point labels, a legend placed where the data are not.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{BoldPoints, KeyPointHint, NoDefaultFormatting, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::prepare::{Axis, Drawable, Prepared, prepare};
use super::{FONT, FigureError, LegendPosition, LineStyle, Panel, plot_err};

/// Places tried by [`LegendPosition::Auto`], in order of preference.
const LEGEND_CANDIDATES: [LegendPosition; 6] = [
    LegendPosition::UpperRight,
    LegendPosition::LowerRight,
    LegendPosition::UpperLeft,
    LegendPosition::LowerLeft,
    LegendPosition::MiddleRight,
    LegendPosition::MiddleLeft,
];

pub(super) fn draw_panel<DB: DrawingBackend>(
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

#[cfg(test)]
mod tests {
    use super::super::{Figure, Series};
    use super::*;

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
}
