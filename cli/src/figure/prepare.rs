//! Preparing a panel for drawing: axis ranges, gaps and clipping. Everything here works in
//! "axis space", where a log axis holds log10 of the value, so that clipping follows the
//! drawn straight lines; the results are in data space.

use super::{LineStyle, Panel, Series};

/// Largest magnitude drawn; larger values are gaps (keeps every span finite).
const MAX_ABS: f64 = 1e300;

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Axis {
    pub(super) log: bool,
}

impl Axis {
    pub(super) fn valid(self, v: f64) -> bool {
        v.is_finite() && v.abs() <= MAX_ABS && (!self.log || v > 0.0)
    }
    pub(super) fn fwd(self, v: f64) -> f64 {
        if self.log { v.log10() } else { v }
    }
    pub(super) fn inv(self, v: f64) -> f64 {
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
pub(super) struct Drawable {
    pub(super) label: String,
    pub(super) rgb: (u8, u8, u8),
    pub(super) style: LineStyle,
    pub(super) width: u32,
    /// Polylines of at least two points.
    pub(super) lines: Vec<Vec<(f64, f64)>>,
    /// Single points: markers, or isolated points of a line, with their labels.
    pub(super) dots: Vec<((f64, f64), Option<String>)>,
}

/// A panel ready to draw: axis ranges in data space and drawable series.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Prepared {
    pub(super) x: (f64, f64),
    pub(super) y: (f64, f64),
    pub(super) items: Vec<Drawable>,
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

/// The panel's axis ranges (data space) and its series, split at gaps and clipped to them.
pub(super) fn prepare(panel: &Panel) -> Prepared {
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

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::super::{Colour, Figure, Table, dem_figure};
    use super::*;

    #[test]
    fn preparation_stage_is_clipped_and_does_not_set_the_y_range() {
        let smooth = synthetic_dem(161);
        // A huge stress spike during preparation (t < 2.8) must not be drawn nor scale the axis.
        let t = smooth.column("t").unwrap();
        let spiked = |name: &String| -> Vec<f64> {
            let v = smooth.column(name).unwrap();
            if name != "sigma_zz" {
                return v.to_vec();
            }
            v.iter()
                .zip(t)
                .map(|(&v, t)| if (1.0..2.0).contains(t) { 1e7 } else { v })
                .collect()
        };
        let table = Table::from_columns(
            smooth
                .column_names()
                .iter()
                .map(|n| (n.clone(), spiked(n)))
                .collect(),
        )
        .unwrap();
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
}
