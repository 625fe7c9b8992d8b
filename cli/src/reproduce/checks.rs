//! The side-by-side table of `report.md`: each number and statement the paper makes about
//! Figs. 4–10 (Langston, Ai & Yu 2013, Section 3; the values of the continuum captions),
//! shearcell's value from the runs of `reproduce`, and a verdict computed from them with the
//! tolerance stated in the row. A row whose runs are missing says so.
//!
//! Windows: "shear start" is the first row at or after 3.0 s; "late shear" the rows whose
//! shear strain is at least ⅔ of the final one (strain 0.2–0.3 for the paper's 6 s); "the
//! end" the last 0.1 s. Angles are read on the branch −45°…135°.

use super::ReproduceArgs;
use shearcell_cli::figure::{Table, direction_on_branch};
use shearcell_cli::series::{Column, SERIES_FILE};
use shearcell_cli::summary::{SUMMARY_FILE, summary_value};
use std::fmt::Write as _;
use std::path::Path;

/// Shear start of the paper's protocol, s.
const SHEAR_START: f64 = 3.0;

/// A run's series with the windows the checks read.
struct Run {
    table: Table,
    wall_seconds: Option<f64>,
    /// `N particles, seed S, reading R` from the summary.
    settings: String,
    /// Cell side `L_x = L_y`, m.
    cell_length: f64,
}

impl Run {
    fn read(dir: &Path) -> Option<Run> {
        let summary = std::fs::read_to_string(dir.join(SUMMARY_FILE)).ok()?;
        summary_value(&summary, "state_hash")?;
        let table = Table::from_csv(&dir.join(SERIES_FILE)).ok()?;
        if table.n_rows() == 0 {
            return None;
        }
        let wall_seconds = summary_value(&summary, "wall_seconds").and_then(|v| v.parse().ok());
        let value = |k: &str| summary_value(&summary, k).unwrap_or("?").to_owned();
        let settings = format!(
            "{} particles, seed {}, threads {}, reading: {}",
            value("particles"),
            value("seed"),
            value("threads"),
            value("reading")
        );
        let cell_length = summary_value(&summary, "cell_length_m")
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN);
        Some(Run {
            table,
            wall_seconds,
            settings,
            cell_length,
        })
    }

    fn col(&self, c: Column) -> &[f64] {
        c.read(&self.table).unwrap_or(&[])
    }

    fn t(&self) -> &[f64] {
        self.col(Column::Time)
    }

    fn sheared(&self) -> bool {
        self.t().last().is_some_and(|t| *t > SHEAR_START + 0.05)
    }

    /// Index of the shear-start row.
    fn start(&self) -> usize {
        let t = self.t();
        t.iter()
            .position(|x| *x >= SHEAR_START - 1e-9)
            .unwrap_or(t.len() - 1)
    }

    /// Mean of `c` over rows where `keep(t, strain)` holds, NaNs skipped.
    fn mean_where(&self, c: Column, keep: impl Fn(f64, f64) -> bool) -> f64 {
        let (t, s, v) = (self.t(), self.col(Column::ShearStrain), self.col(c));
        let vals: Vec<f64> = (0..v.len())
            .filter(|&i| keep(t[i], s[i]) && v[i].is_finite())
            .map(|i| v[i])
            .collect();
        if vals.is_empty() {
            f64::NAN
        } else {
            vals.iter().sum::<f64>() / vals.len() as f64
        }
    }

    fn final_strain(&self) -> f64 {
        self.col(Column::ShearStrain).last().copied().unwrap_or(0.0)
    }

    /// Mean over late shear (strain ≥ ⅔ of the final strain).
    fn late(&self, c: Column) -> f64 {
        let s_end = self.final_strain();
        self.mean_where(c, |t, s| t > SHEAR_START && s >= 2.0 / 3.0 * s_end)
    }

    /// Mean over the last 0.1 s.
    fn end(&self, c: Column) -> f64 {
        let t_end = self.t().last().copied().unwrap_or(0.0);
        self.mean_where(c, |t, _| t >= t_end - 0.1)
    }

    /// Value at the shear-start row.
    fn at_start(&self, c: Column) -> f64 {
        self.col(c).get(self.start()).copied().unwrap_or(f64::NAN)
    }

    /// Mean of `c` over `[a, b]` s.
    fn window(&self, c: Column, a: f64, b: f64) -> f64 {
        self.mean_where(c, |t, _| t >= a && t <= b)
    }

    /// Mean of a direction column on the −45…135° branch over late shear.
    fn late_angle(&self, c: Column) -> f64 {
        let s_end = self.final_strain();
        let (t, s, v) = (self.t(), self.col(Column::ShearStrain), self.col(c));
        let vals: Vec<f64> = (0..v.len())
            .filter(|&i| t[i] > SHEAR_START && s[i] >= 2.0 / 3.0 * s_end && v[i].is_finite())
            .map(|i| direction_on_branch(v[i]))
            .collect();
        median(vals)
    }

    /// Direction (branch −45…135°) of `c`, mean over `[a, b]`.
    fn angle_window(&self, c: Column, a: f64, b: f64) -> f64 {
        let (t, v) = (self.t(), self.col(c));
        let vals: Vec<f64> = (0..v.len())
            .filter(|&i| t[i] >= a && t[i] <= b && v[i].is_finite())
            .map(|i| direction_on_branch(v[i]))
            .collect();
        if vals.is_empty() {
            f64::NAN
        } else {
            vals.iter().sum::<f64>() / vals.len() as f64
        }
    }

    /// Shear strain at which the 0.1 s running mean of the stress direction first comes
    /// within `tol` degrees of 45°; `None` if it never does.
    fn strain_to_45(&self, tol: f64) -> Option<f64> {
        let (t, s) = (self.t(), self.col(Column::ShearStrain));
        (self.start()..t.len()).find_map(|i| {
            let a = self.angle_window(Column::AngleStressDeg, t[i] - 0.05, t[i] + 0.05);
            ((a - 45.0).abs() <= tol).then_some(s[i])
        })
    }

    /// Largest minus smallest of `c` over `[a, b]`.
    fn spread(&self, c: Column, a: f64, b: f64) -> f64 {
        let (t, v) = (self.t(), self.col(c));
        let vals: Vec<f64> = (0..v.len())
            .filter(|&i| t[i] >= a && t[i] <= b && v[i].is_finite())
            .map(|i| v[i])
            .collect();
        if vals.is_empty() {
            return f64::NAN;
        }
        vals.iter().copied().fold(f64::MIN, f64::max)
            - vals.iter().copied().fold(f64::MAX, f64::min)
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// A verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Verdict {
    Agree,
    Differ,
    Missing,
}

impl Verdict {
    fn of(ok: bool) -> Self {
        if ok { Verdict::Agree } else { Verdict::Differ }
    }

    fn text(self) -> &'static str {
        match self {
            Verdict::Agree => "agree",
            Verdict::Differ => "**differ**",
            Verdict::Missing => "missing run",
        }
    }
}

/// One row of the table.
struct Row {
    figure: &'static str,
    what: String,
    paper: String,
    ours: String,
    rule: String,
    verdict: Verdict,
}

struct Rows(Vec<Row>);

impl Rows {
    fn push(
        &mut self,
        figure: &'static str,
        what: &str,
        paper: &str,
        measured: Option<(String, bool)>,
        rule: &str,
    ) {
        let (ours, verdict) = match measured {
            Some((text, ok)) => (text, Verdict::of(ok)),
            None => ("—".to_owned(), Verdict::Missing),
        };
        self.0.push(Row {
            figure,
            what: what.to_owned(),
            paper: paper.to_owned(),
            ours,
            rule: rule.to_owned(),
            verdict,
        });
    }
}

fn f3(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "undefined".into()
    }
}

fn deg(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.1}°")
    } else {
        "undefined".into()
    }
}

fn kpa(x: f64) -> String {
    if x.is_finite() {
        format!("{:.2} kPa", x * 1e-3)
    } else {
        "undefined".into()
    }
}

/// Checks on one run, `None` when it is missing or did not reach shear.
fn with(run: Option<&Run>) -> Option<&Run> {
    run.filter(|r| r.sheared())
}

/// The fitted constant friction, its start (the paper's 0.4) and the residuals at both.
struct Fit {
    friction: f64,
    start_friction: f64,
    start_residual: f64,
    residual: f64,
}

fn read_fit(dir: &Path) -> Option<Fit> {
    let table = std::fs::read_to_string(dir.join("fit.csv")).ok()?;
    let mut reader = csv::Reader::from_reader(table.as_bytes());
    let mut friction = None;
    let mut residual = None;
    for rec in reader.records().flatten() {
        if rec.get(0) != Some("constant_friction") {
            continue;
        }
        let num = |k: usize| rec.get(k).and_then(|v| v.parse::<f64>().ok());
        match rec.get(1) {
            Some("friction") => friction = Some((num(2)?, num(3)?)),
            Some("residual") => residual = Some((num(2)?, num(3)?)),
            _ => {}
        }
    }
    let (start_friction, friction) = friction?;
    let (start_residual, residual) = residual?;
    Some(Fit {
        friction,
        start_friction,
        start_residual,
        residual,
    })
}

/// The continuum run in `dir` (`continuum.csv`), if there is one.
fn read_continuum(dir: &Path) -> Option<Table> {
    Table::from_csv(&dir.join("continuum.csv")).ok()
}

/// Value of column `name` of a continuum table nearest to time `t`.
fn continuum_at(table: &Table, name: &str, t: f64) -> f64 {
    let (Some(ts), Some(v)) = (table.column("t"), table.column(name)) else {
        return f64::NAN;
    };
    (0..ts.len())
        .min_by(|&a, &b| (ts[a] - t).abs().total_cmp(&(ts[b] - t).abs()))
        .map_or(f64::NAN, |i| v[i])
}

/// The report: the runs it read, the table, the fits.
pub fn report(out: &Path, args: &ReproduceArgs) -> Result<String, String> {
    let load = |name: &str| Run::read(&out.join(name));
    let (sd, sl, md, ml) = (
        load("spheres-dense"),
        load("spheres-loose"),
        load("mix-dense"),
        load("mix-loose"),
    );
    let mut rows = Rows(Vec::new());
    for (name, run, paper) in [
        ("mix", with(md.as_ref()), "8.5 cm cell, roughly cubic"),
        ("spheres", with(sd.as_ref()), "8 cm cell, roughly cubic"),
    ] {
        rows.push(
            "1",
            &format!("dense {name}: gap / cell length at shear start"),
            paper,
            run.map(|r| {
                let v = r.at_start(Column::Gap) / r.cell_length;
                (f3(v), (v - 1.0).abs() <= 0.15)
            }),
            "1 ± 0.15",
        );
    }
    dense_mix(&mut rows, with(md.as_ref()));
    dense_spheres(&mut rows, with(sd.as_ref()), with(md.as_ref()));
    loose_mix(&mut rows, with(ml.as_ref()), with(md.as_ref()));
    loose_spheres(&mut rows, with(sl.as_ref()), with(ml.as_ref()));
    let fits = [
        ("dense", read_fit(&out.join("fit-mix-dense"))),
        ("loose", read_fit(&out.join("fit-mix-loose"))),
    ];
    continuum(&mut rows, out, with(md.as_ref()), with(ml.as_ref()), &fits);

    let mut walls = String::new();
    if args.rough_walls {
        walls.push_str(" --rough-walls");
    }
    if let Some(mu) = args.side_wall_friction {
        let _ = write!(walls, " --side-wall-friction {mu}");
    }
    let mut text = String::new();
    let _ = writeln!(
        text,
        "# shearcell against Langston, Ai & Yu (2013), Figs. 4–10\n\n\
         Written by `shearcell reproduce --out {} --particles {} --t-end {} --seed {}{walls}` \
         (the runs it found are listed with their own settings below). The paper's runs: 5000 \
         particles, shear from 3.0 s to 6.0 s at 0.1 s⁻¹.\n",
        out.display(),
        args.particles,
        args.t_end,
        args.seed
    );
    let _ = writeln!(text, "## Runs\n\n| run | state | figure |\n|---|---|---|");
    for (name, run) in [
        ("spheres-dense", &sd),
        ("spheres-loose", &sl),
        ("mix-dense", &md),
        ("mix-loose", &ml),
    ] {
        let state = match run {
            Some(r) => format!(
                "{}; {} rows to t = {:.2} s{}",
                r.settings,
                r.table.n_rows(),
                r.t().last().copied().unwrap_or(0.0),
                r.wall_seconds
                    .map_or(String::new(), |w| format!(", {w:.0} s wall"))
            ),
            None => "**missing** (not run, or not finished)".into(),
        };
        let figure = if run.is_some() {
            format!("[figure]({name}/figure.svg), [rose]({name}/rose.svg)")
        } else {
            String::new()
        };
        let _ = writeln!(text, "| {name} | {state} | {figure} |");
    }
    let _ = writeln!(
        text,
        "\nVerdicts are computed from the runs with the tolerance in the last column; \
         \"late shear\" is shear strain ≥ ⅔ of the final strain, \"the end\" the last 0.1 s, \
         directions are on the branch −45°…135°.\n"
    );
    let _ = writeln!(
        text,
        "| Fig. | quantity or statement | paper | shearcell | verdict | tolerance / rule |\n\
         |---|---|---|---|---|---|"
    );
    for r in &rows.0 {
        let _ = writeln!(
            text,
            "| {} | {} | {} | {} | {} | {} |",
            r.figure,
            r.what,
            r.paper,
            r.ours,
            r.verdict.text(),
            r.rule
        );
    }
    let count = |v: Verdict| rows.0.iter().filter(|r| r.verdict == v).count();
    let _ = writeln!(
        text,
        "\n{} rows: {} agree, {} differ, {} missing a run.\n",
        rows.0.len(),
        count(Verdict::Agree),
        count(Verdict::Differ),
        count(Verdict::Missing)
    );
    let _ = writeln!(
        text,
        "## Continuum fits to the mix runs\n\n\
         `shearcell fit` (friction, n_str, χz, damping; the paper's values as the start).\n\n\
         | DEM run | paper μ | residual at the paper's values | fitted μ | residual fitted |\n\
         |---|---:|---:|---:|---:|"
    );
    for (case, fit) in &fits {
        match fit {
            Some(f) => {
                let _ = writeln!(
                    text,
                    "| mix-{case} | {} | {} | {} | {} |",
                    f3(f.start_friction),
                    f3(f.start_residual),
                    f3(f.friction),
                    f3(f.residual)
                );
            }
            None => {
                let _ = writeln!(text, "| mix-{case} | 0.4 | — | missing | — |");
            }
        }
    }
    let _ = writeln!(
        text,
        "\nContinuum runs: [paper dense](continuum-dense/figure.svg), \
         [paper loose](continuum-loose/figure.svg), \
         [from mix-dense](continuum-mix-dense/figure.svg), \
         [from mix-loose](continuum-mix-loose/figure.svg), \
         [fit dense](fit-mix-dense/figure.svg), [fit loose](fit-mix-loose/figure.svg)."
    );
    Ok(text)
}

fn dense_mix(rows: &mut Rows, md: Option<&Run>) {
    let f = "4";
    rows.push(
        f,
        "η0 (solid fraction of the measurement sphere at shear start)",
        "0.494 (Fig. 9 caption)",
        md.map(|r| {
            let v = r.at_start(Column::SolidFractionRegion);
            (f3(v), (v - 0.494).abs() <= 0.02)
        }),
        "within ±0.02",
    );
    rows.push(
        f,
        "K0 = σxx/σzz at 3 s",
        "1.4 (Fig. 9 caption); > 1",
        md.map(|r| {
            let v = r.at_start(Column::K0);
            (f3(v), (v - 1.4).abs() <= 0.15 * 1.4)
        }),
        "within ±15 %",
    );
    rows.push(
        f,
        "variation of internal σzz over 2.8–3 s",
        "about 1 kPa (not quite steady)",
        md.map(|r| {
            let v = r.spread(Column::SigmaZz, 2.8, 3.0);
            (kpa(v), (500.0..=2000.0).contains(&v))
        }),
        "0.5–2 kPa",
    );
    rows.push(
        f,
        "wall shear stress against internal σxz (late shear)",
        "very close agreement",
        md.map(|r| {
            let tau = 0.5 * (r.late(Column::WallTauTop) + r.late(Column::WallTauBottom));
            let sxz = r.late(Column::SigmaXz);
            let d = (sxz - tau) / tau;
            (
                format!("{} vs wall {} ({:+.0} %)", kpa(sxz), kpa(tau), 100.0 * d),
                d.abs() <= 0.15,
            )
        }),
        "within ±15 %",
    );
    rows.push(
        f,
        "internal σzz against the wall normal stress (late shear)",
        "internal slightly higher",
        md.map(|r| {
            let wall = 0.5 * (r.late(Column::WallSigmaTop) + r.late(Column::WallSigmaBottom));
            let szz = r.late(Column::SigmaZz);
            let d = (szz - wall) / wall;
            (
                format!("{} vs wall {} ({:+.0} %)", kpa(szz), kpa(wall), 100.0 * d),
                d > 0.0 && d <= 0.2,
            )
        }),
        "0 to +20 %",
    );
    rows.push(
        f,
        "σyy/σxx (isotropic in x–y, late shear)",
        "≈ 1",
        md.map(|r| {
            let v = r.late(Column::SigmaYy) / r.late(Column::SigmaXx);
            (f3(v), (v - 1.0).abs() <= 0.1)
        }),
        "within ±10 %",
    );
    rows.push(
        f,
        "normal stresses approach each other: \\|σxx/σzz − 1\\| at the end against at 3 s",
        "smaller at the end",
        md.map(|r| {
            let (a, b) = (
                (r.at_start(Column::RatioXxZz) - 1.0).abs(),
                (r.end(Column::RatioXxZz) - 1.0).abs(),
            );
            (format!("{} → {}", f3(a), f3(b)), b < a)
        }),
        "smaller at the end",
    );
    rows.push(
        f,
        "major principal stress direction, late shear",
        "rises to near 45°",
        md.map(|r| {
            let v = r.late_angle(Column::AngleStressDeg);
            (deg(v), (v - 45.0).abs() <= 7.0)
        }),
        "45° ± 7°",
    );
    rows.push(
        f,
        "solid fraction of the cell: end against shear start",
        "dilation",
        md.map(|r| {
            let (a, b) = (
                r.at_start(Column::SolidFractionCell),
                r.end(Column::SolidFractionCell),
            );
            (format!("{} → {}", f3(a), f3(b)), b < a)
        }),
        "lower at the end",
    );
    rows.push(
        f,
        "not at critical state by the end: η still changing",
        "still dilating",
        md.map(|r| {
            // Rate over the last 0.5 s against the mean rate over shear.
            let t_end = r.t().last().copied().unwrap_or(0.0);
            let late = (r.end(Column::SolidFractionCell)
                - r.window(Column::SolidFractionCell, t_end - 0.6, t_end - 0.5))
                / 0.5;
            let mean = (r.end(Column::SolidFractionCell) - r.at_start(Column::SolidFractionCell))
                / (t_end - SHEAR_START);
            (
                format!("dη/dt late {late:.2e}/s, mean {mean:.2e}/s"),
                mean != 0.0 && late / mean > 0.1,
            )
        }),
        "late rate > 10 % of the mean rate, same sign",
    );
}

fn dense_spheres(rows: &mut Rows, sd: Option<&Run>, md: Option<&Run>) {
    let f = "5";
    rows.push(
        f,
        "σzz drift over 2.8–3 s (settled before shear)",
        "fully settled",
        sd.map(|r| {
            let v = r.spread(Column::SigmaZz, 2.8, 3.0);
            (kpa(v), v <= 500.0)
        }),
        "≤ 0.5 kPa",
    );
    rows.push(
        f,
        "internal σzz against the wall normal stress (late shear)",
        "similar",
        sd.map(|r| {
            let wall = 0.5 * (r.late(Column::WallSigmaTop) + r.late(Column::WallSigmaBottom));
            let szz = r.late(Column::SigmaZz);
            let d = (szz - wall) / wall;
            (
                format!("{} vs wall {} ({:+.0} %)", kpa(szz), kpa(wall), 100.0 * d),
                d.abs() <= 0.15,
            )
        }),
        "within ±15 %",
    );
    rows.push(
        f,
        "top against bottom wall normal stress (late shear)",
        "similar (walls agree)",
        sd.map(|r| {
            let (t, b) = (
                r.late(Column::WallSigmaTop),
                r.late(Column::WallSigmaBottom),
            );
            (
                format!("{} / {}", kpa(t), kpa(b)),
                ((t - b) / b).abs() <= 0.15,
            )
        }),
        "within ±15 %",
    );
    rows.push(
        f,
        "σxz/σzz late shear, spheres against mix",
        "lower for spheres",
        sd.zip(md).map(|(s, m)| {
            let (a, b) = (s.late(Column::RatioXzZz), m.late(Column::RatioXzZz));
            (format!("{} vs {}", f3(a), f3(b)), a < b)
        }),
        "spheres < mix",
    );
    rows.push(
        f,
        "shear strain at which the stress direction first comes within 3° of 45°",
        "sooner for spheres than the mix",
        sd.zip(md).map(|(s, m)| {
            let (a, b) = (s.strain_to_45(3.0), m.strain_to_45(3.0));
            let txt = |v: Option<f64>| v.map_or("never".to_owned(), f3);
            let ok = match (a, b) {
                (Some(x), Some(y)) => x < y,
                (Some(_), None) => true,
                _ => false,
            };
            (format!("{} vs {}", txt(a), txt(b)), ok)
        }),
        "spheres reach 45° ± 3° at a smaller strain",
    );
    rows.push(
        f,
        "major principal stress direction, late shear",
        "approaches 45°",
        sd.map(|r| {
            let v = r.late_angle(Column::AngleStressDeg);
            (deg(v), (v - 45.0).abs() <= 7.0)
        }),
        "45° ± 7°",
    );
    rows.push(
        f,
        "major principal strain-rate direction (median, late shear)",
        "fluctuates about 45°",
        sd.map(|r| {
            let v = r.late_angle(Column::AngleStrainRateDeg);
            (deg(v), (v - 45.0).abs() <= 7.0)
        }),
        "45° ± 7°",
    );
    rows.push(
        f,
        "η0 spheres against mix (measurement sphere)",
        "significantly closer packing for spheres",
        sd.zip(md).map(|(s, m)| {
            let (a, b) = (
                s.at_start(Column::SolidFractionRegion),
                m.at_start(Column::SolidFractionRegion),
            );
            (format!("{} vs {}", f3(a), f3(b)), a > b + 0.02)
        }),
        "spheres > mix + 0.02",
    );
    rows.push(
        f,
        "dilation η0 − η_end (cell), spheres against mix",
        "less for spheres",
        sd.zip(md).map(|(s, m)| {
            let d =
                |r: &Run| r.at_start(Column::SolidFractionCell) - r.end(Column::SolidFractionCell);
            (format!("{} vs {}", f3(d(s)), f3(d(m))), d(s) < d(m))
        }),
        "spheres < mix",
    );
    rows.push(
        f,
        "run time mix / spheres",
        "about 4–5",
        sd.zip(md)
            .and_then(|(s, m)| Some((s.wall_seconds?, m.wall_seconds?)))
            .map(|(s, m)| {
                let v = m / s;
                (format!("{v:.1}"), (3.5..=5.5).contains(&v))
            }),
        "3.5–5.5 (same particle count and thread count)",
    );
}

fn loose_mix(rows: &mut Rows, ml: Option<&Run>, md: Option<&Run>) {
    let f = "6";
    rows.push(
        f,
        "η0 (measurement sphere at shear start)",
        "0.435 (Fig. 10 caption)",
        ml.map(|r| {
            let v = r.at_start(Column::SolidFractionRegion);
            (f3(v), (v - 0.435).abs() <= 0.02)
        }),
        "within ±0.02",
    );
    rows.push(
        f,
        "K0 at 3 s",
        "0.66 (Fig. 10 caption); < 1",
        ml.map(|r| {
            let v = r.at_start(Column::K0);
            (f3(v), (v - 0.66).abs() <= 0.15 * 0.66)
        }),
        "within ±15 %",
    );
    rows.push(
        f,
        "solid fraction of the cell: end against shear start",
        "compaction",
        ml.map(|r| {
            let (a, b) = (
                r.at_start(Column::SolidFractionCell),
                r.end(Column::SolidFractionCell),
            );
            (format!("{} → {}", f3(a), f3(b)), b > a)
        }),
        "higher at the end",
    );
    rows.push(
        f,
        "σxz/σzz at the end against 0.2 s after shear start",
        "generally rising",
        ml.map(|r| {
            let (a, b) = (
                r.window(Column::RatioXzZz, 3.15, 3.25),
                r.end(Column::RatioXzZz),
            );
            (format!("{} → {}", f3(a), f3(b)), b > a)
        }),
        "higher at the end",
    );
    rows.push(
        f,
        "stress direction at shear start",
        "from 90°",
        ml.map(|r| {
            let v = r.angle_window(Column::AngleStressDeg, 2.95, 3.05);
            (deg(v), (v - 90.0).abs() <= 10.0)
        }),
        "90° ± 10°",
    );
    rows.push(
        f,
        "stress direction, late shear",
        "does not reach 45°",
        ml.map(|r| {
            let v = r.late_angle(Column::AngleStressDeg);
            (deg(v), v > 48.0)
        }),
        "above 48°",
    );
    rows.push(
        f,
        "stress direction change over the first 0.05 strain, loose against dense",
        "slower for loose",
        ml.zip(md).map(|(l, d)| {
            let change = |r: &Run| {
                (r.angle_window(Column::AngleStressDeg, 3.4, 3.6)
                    - r.angle_window(Column::AngleStressDeg, 2.95, 3.05))
                .abs()
            };
            (
                format!("{} vs {}", deg(change(l)), deg(change(d))),
                change(l) < change(d),
            )
        }),
        "smaller change for loose",
    );
    rows.push(
        f,
        "strain-rate direction (median, late shear)",
        "mean rises to 45°",
        ml.map(|r| {
            let v = r.late_angle(Column::AngleStrainRateDeg);
            (deg(v), (v - 45.0).abs() <= 7.0)
        }),
        "45° ± 7°",
    );
    rows.push(
        f,
        "compaction of loose against dilation of dense (cell η change)",
        "similar amounts",
        ml.zip(md).map(|(l, d)| {
            let c = l.end(Column::SolidFractionCell) - l.at_start(Column::SolidFractionCell);
            let di = d.at_start(Column::SolidFractionCell) - d.end(Column::SolidFractionCell);
            (
                format!("{} vs {}", f3(c), f3(di)),
                di > 0.0 && c > 0.0 && (c / di - 1.0).abs() <= 0.5,
            )
        }),
        "within ±50 % of each other",
    );
}

fn loose_spheres(rows: &mut Rows, sl: Option<&Run>, ml: Option<&Run>) {
    let f = "7";
    rows.push(
        f,
        "K0 at 3 s",
        "< 1 (loose)",
        sl.map(|r| {
            let v = r.at_start(Column::K0);
            (f3(v), v < 1.0)
        }),
        "below 1",
    );
    rows.push(
        f,
        "solid fraction of the cell: end against shear start",
        "compaction (loose behaviour)",
        sl.map(|r| {
            let (a, b) = (
                r.at_start(Column::SolidFractionCell),
                r.end(Column::SolidFractionCell),
            );
            (format!("{} → {}", f3(a), f3(b)), b > a)
        }),
        "higher at the end",
    );
    rows.push(
        f,
        "major principal stress direction, late shear",
        "about 55°",
        sl.map(|r| {
            let v = r.late_angle(Column::AngleStressDeg);
            (deg(v), (v - 55.0).abs() <= 5.0)
        }),
        "55° ± 5°",
    );
    rows.push(
        f,
        "σxz/σzz late shear, spheres against mix",
        "lower for spheres (as in the dense pair)",
        sl.zip(ml).map(|(s, m)| {
            let (a, b) = (s.late(Column::RatioXzZz), m.late(Column::RatioXzZz));
            (format!("{} vs {}", f3(a), f3(b)), a < b)
        }),
        "spheres < mix",
    );
}

fn continuum(
    rows: &mut Rows,
    out: &Path,
    md: Option<&Run>,
    ml: Option<&Run>,
    fits: &[(&str, Option<Fit>); 2],
) {
    for (case, fit) in fits {
        let f = if *case == "dense" { "9" } else { "10" };
        rows.push(
            f,
            &format!("internal friction of the continuum fitted to mix-{case}"),
            "μ = 0.4",
            fit.as_ref()
                .map(|x| (f3(x.friction), (x.friction - 0.4).abs() <= 0.1)),
            "0.4 ± 0.1",
        );
    }
    let cd = read_continuum(&out.join("continuum-mix-dense"));
    let cl = read_continuum(&out.join("continuum-mix-loose"));
    let t_end = |r: &Run| r.t().last().copied().unwrap_or(0.0);
    let both_d = md.zip(cd.as_ref());
    rows.push(
        "9",
        "dilation Δη over shear, continuum (μ = 0.4 from the DEM state) against DEM",
        "slightly slower in the continuum",
        both_d.map(|(r, c)| {
            let te = t_end(r);
            let dc = continuum_at(c, "solid_fraction", SHEAR_START)
                - continuum_at(c, "solid_fraction", te);
            let dd = r.at_start(Column::SolidFractionRegion) - r.end(Column::SolidFractionRegion);
            (format!("{} vs {}", f3(dc), f3(dd)), dc < dd)
        }),
        "continuum < DEM",
    );
    rows.push(
        "9",
        "stress direction at 0.5 s of shear: distance from 45°, continuum against DEM",
        "slower approach in the continuum",
        both_d.map(|(r, c)| {
            let ac = direction_on_branch(continuum_at(c, "angle_stress_deg", SHEAR_START + 0.5));
            let ad = r.angle_window(
                Column::AngleStressDeg,
                SHEAR_START + 0.45,
                SHEAR_START + 0.55,
            );
            (
                format!("{} vs {}", deg(ac), deg(ad)),
                (ac - 45.0).abs() > (ad - 45.0).abs(),
            )
        }),
        "continuum farther from 45°",
    );
    let paper_dense = read_continuum(&out.join("continuum-dense"));
    rows.push(
        "9",
        "continuum σzz with the paper's parameters (μ = 0.4, η0 = 0.494, ηc = 0.470, K0 = 1.4): rises on shear start, then falls",
        "rises then falls",
        paper_dense.as_ref().map(|c| {
            let (Some(t), Some(s)) = (c.column("t"), c.column("sigma_zz")) else {
                return ("no column".into(), false);
            };
            let idx: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= SHEAR_START).collect();
            let (Some(&first), Some(&last)) = (idx.first(), idx.last()) else {
                return ("no shear".into(), false);
            };
            let peak = idx.iter().map(|&i| s[i]).fold(f64::MIN, f64::max);
            (
                format!("{} → peak {} → {}", kpa(s[first]), kpa(peak), kpa(s[last])),
                peak > s[first] && s[last] < peak,
            )
        }),
        "peak above start and end",
    );
    let both_l = ml.zip(cl.as_ref());
    rows.push(
        "10",
        "\\|σxx/σzz − 1\\| at 0.5 s of shear, continuum against DEM",
        "normal stresses converge faster in the continuum",
        both_l.map(|(r, c)| {
            let t = SHEAR_START + 0.5;
            let rc = (continuum_at(c, "sigma_xx", t) / continuum_at(c, "sigma_zz", t) - 1.0).abs();
            let rd = (r.window(Column::RatioXxZz, t - 0.05, t + 0.05) - 1.0).abs();
            (format!("{} vs {}", f3(rc), f3(rd)), rc < rd)
        }),
        "continuum closer to 1",
    );
    rows.push(
        "10",
        "σxz/σzz at 0.2 s of shear, continuum against DEM",
        "shear develops faster in the continuum",
        both_l.map(|(r, c)| {
            let t = SHEAR_START + 0.2;
            let vc = continuum_at(c, "ratio_xz_zz", t);
            let vd = r.window(Column::RatioXzZz, t - 0.05, t + 0.05);
            (format!("{} vs {}", f3(vc), f3(vd)), vc > vd)
        }),
        "continuum higher",
    );
    rows.push(
        "10",
        "compaction Δη over shear, continuum against DEM",
        "a bit slower in the continuum",
        both_l.map(|(r, c)| {
            let te = t_end(r);
            let dc = continuum_at(c, "solid_fraction", te)
                - continuum_at(c, "solid_fraction", SHEAR_START);
            let dd = r.end(Column::SolidFractionRegion) - r.at_start(Column::SolidFractionRegion);
            (format!("{} vs {}", f3(dc), f3(dd)), dc < dd)
        }),
        "continuum < DEM",
    );
}
