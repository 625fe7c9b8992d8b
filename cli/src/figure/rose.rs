//! Rose diagrams of contact orientations in the `x–z` plane (the paper's Fig. 3): one disc
//! per chosen time, each bin of [`shearcell_kernel::fabric::Fabric::rose_xz`] a wedge whose
//! radius is its share of the contacts, drawn at `θ` and at `θ + 180°` (a normal and its
//! opposite are one orientation). `x` points right and `z` up, as in the paper's figures;
//! every disc uses the same radial scale, so discs at different times compare directly.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{FONT, FigureError, TITLE_HEIGHT, plot_err};

/// One disc of a rose figure.
#[derive(Clone, Debug, PartialEq)]
pub struct RoseDisc {
    /// Label under the disc (e.g. `t = 3.00 s, strain 0.00`).
    pub label: String,
    /// Share of the contacts in each bin of equal width over `[0°, 180°)`; they need not sum
    /// to 1 (the largest share over all discs sets the scale).
    pub shares: Vec<f64>,
}

/// Side of one disc's square panel, pixels.
const PANEL: u32 = 360;

/// The discs side by side as an SVG document, titled `title`.
///
/// # Errors
/// A disc without bins, bins of different counts, or a share that is negative or not finite.
pub fn rose_svg(title: &str, discs: &[RoseDisc]) -> Result<String, FigureError> {
    let bins = discs.first().map_or(0, |d| d.shares.len());
    if bins == 0 || discs.iter().any(|d| d.shares.len() != bins) {
        return Err(FigureError::Plot(
            "rose: every disc needs the same, non-zero number of bins".into(),
        ));
    }
    if discs
        .iter()
        .flat_map(|d| &d.shares)
        .any(|s| !s.is_finite() || *s < 0.0)
    {
        return Err(FigureError::Plot(
            "rose: a share is negative or not finite".into(),
        ));
    }
    let largest = discs
        .iter()
        .flat_map(|d| d.shares.iter().copied())
        .fold(0.0f64, f64::max);
    let width = PANEL * discs.len() as u32;
    let height = PANEL + TITLE_HEIGHT;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let (top, body) = root.split_vertically(TITLE_HEIGHT);
        let size = (0.95 * f64::from(width) / (0.45 * title.chars().count().max(1) as f64))
            .clamp(10.0, 24.0);
        let centred = Pos::new(HPos::Center, VPos::Center);
        top.draw(&Text::new(
            title.to_owned(),
            (width as i32 / 2, TITLE_HEIGHT as i32 / 2),
            (FONT, size).into_font().color(&BLACK).pos(centred),
        ))
        .map_err(plot_err)?;
        for (disc, area) in discs.iter().zip(body.split_evenly((1, discs.len())).iter()) {
            draw_disc(area, disc, largest, centred)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(buf)
}

fn draw_disc<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    disc: &RoseDisc,
    largest: f64,
    centred: Pos,
) -> Result<(), FigureError> {
    let (w, h) = area.dim_in_pixel();
    let (cx, cy) = (w as f64 / 2.0, (h as f64 - 30.0) / 2.0);
    let outer = 0.42 * (w as f64).min(h as f64 - 30.0);
    // Screen point of polar (r, θ) with z up.
    let at = |r: f64, deg: f64| {
        let t = deg.to_radians();
        (
            (cx + r * outer * t.cos()).round() as i32,
            (cy - r * outer * t.sin()).round() as i32,
        )
    };
    let grey = RGBColor(0xbb, 0xbb, 0xbb);
    for ring in [0.5, 1.0] {
        let ring_points: Vec<(i32, i32)> = (0..=72).map(|k| at(ring, 5.0 * k as f64)).collect();
        area.draw(&PathElement::new(ring_points, grey.stroke_width(1)))
            .map_err(plot_err)?;
    }
    for deg in [0.0, 45.0, 90.0, 135.0] {
        area.draw(&PathElement::new(
            vec![at(1.0, deg), at(1.0, deg + 180.0)],
            grey.stroke_width(1),
        ))
        .map_err(plot_err)?;
    }
    let bins = disc.shares.len();
    let width_deg = 180.0 / bins as f64;
    let fill = RGBColor(0x1f, 0x77, 0xb4);
    for (k, share) in disc.shares.iter().enumerate() {
        if *share <= 0.0 || largest <= 0.0 {
            continue;
        }
        let r = share / largest;
        for half in [0.0, 180.0] {
            let start = half + k as f64 * width_deg;
            let mut wedge = vec![at(0.0, 0.0)];
            wedge.extend((0..=8).map(|s| at(r, start + width_deg * s as f64 / 8.0)));
            area.draw(&Polygon::new(wedge, fill.mix(0.75).filled()))
                .map_err(plot_err)?;
        }
    }
    let font = (FONT, 14.0).into_font().color(&BLACK).pos(centred);
    for (text, deg) in [("x", 0.0), ("z", 90.0), ("45°", 45.0), ("135°", 135.0)] {
        area.draw(&Text::new(text, at(1.12, deg), font.clone()))
            .map_err(plot_err)?;
    }
    let note = format!(
        "{}  (outer ring: share {:.3})",
        disc.label,
        largest.max(0.0)
    );
    area.draw(&Text::new(
        note,
        (cx.round() as i32, h as i32 - 15),
        (FONT, 13.0).into_font().color(&BLACK).pos(centred),
    ))
    .map_err(plot_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rose_has_two_wedges_per_occupied_bin_and_refuses_bad_shares() {
        let discs = vec![
            RoseDisc {
                label: "t = 3.00 s".into(),
                shares: vec![0.5, 0.0, 0.5],
            },
            RoseDisc {
                label: "t = 6.00 s".into(),
                shares: vec![0.2, 0.3, 0.5],
            },
        ];
        let svg = rose_svg("spheres-dense, 5000 particles, seed 1", &discs).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let wedges = doc
            .descendants()
            .filter(|n| n.has_tag_name("polygon"))
            .count();
        assert_eq!(wedges, 2 * (2 + 3));
        assert!(svg.contains("t = 6.00 s"));
        assert!(svg.contains("spheres-dense, 5000 particles, seed 1"));
        let bad = vec![RoseDisc {
            label: "x".into(),
            shares: vec![0.5, f64::NAN],
        }];
        assert!(rose_svg("t", &bad).is_err());
        assert!(rose_svg("t", &[]).is_err());
        let ragged = vec![
            discs[0].clone(),
            RoseDisc {
                label: "y".into(),
                shares: vec![1.0],
            },
        ];
        assert!(rose_svg("t", &ragged).is_err());
    }
}
