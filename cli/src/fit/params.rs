//! The parameters a fit can vary, their default bounds, and the `--params` and `--bound`
//! options.

use super::{Problem, Target};
use shearcell_kernel::continuum::ContinuumParams;

/// A parameter the fit can vary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FitParam {
    /// Internal friction coefficient μ0.
    Friction,
    /// Exponent `n_str` of eq. 7.
    NStr,
    /// Strain-rate factor `χz` of eq. 6.
    ChiZ,
    /// Damping proportional factor.
    Damping,
    /// Slope μ1 of the solid-fraction dependent friction.
    FrictionSlope,
    /// Critical solid fraction ηc.
    EtaC,
    /// Strain-rate factor `χx` of eq. 6.
    ChiX,
    /// Young's modulus `E` of eq. 7 (fitted on a log scale).
    YoungsModulus,
}

impl FitParam {
    /// Every parameter, in report order.
    pub const ALL: [FitParam; 8] = [
        FitParam::Friction,
        FitParam::NStr,
        FitParam::ChiZ,
        FitParam::Damping,
        FitParam::FrictionSlope,
        FitParam::EtaC,
        FitParam::ChiX,
        FitParam::YoungsModulus,
    ];

    /// Whether the optimiser works with its logarithm (a positive quantity whose range spans
    /// decades).
    pub fn log_scale(self) -> bool {
        self == FitParam::YoungsModulus
    }

    /// Name used by `--params` and in the outputs.
    pub fn name(self) -> &'static str {
        match self {
            FitParam::Friction => "friction",
            FitParam::NStr => "n_str",
            FitParam::ChiZ => "chi_z",
            FitParam::Damping => "damping",
            FitParam::FrictionSlope => "friction_slope",
            FitParam::EtaC => "eta_c",
            FitParam::ChiX => "chi_x",
            FitParam::YoungsModulus => "youngs_modulus",
        }
    }

    /// The parameter called `name` (`-` and `_` alike, case-insensitive).
    pub fn from_name(name: &str) -> Option<Self> {
        let n = name.trim().to_ascii_lowercase().replace('-', "_");
        let n = if n == "damping_factor" {
            "damping".into()
        } else {
            n
        };
        Self::ALL.into_iter().find(|p| p.name() == n)
    }

    /// Its value in `p`.
    pub fn get(self, p: &ContinuumParams) -> f64 {
        match self {
            FitParam::Friction => p.friction,
            FitParam::NStr => p.n_str,
            FitParam::ChiZ => p.chi_z,
            FitParam::Damping => p.damping_factor,
            FitParam::FrictionSlope => p.friction_slope,
            FitParam::EtaC => p.eta_c,
            FitParam::ChiX => p.chi_x,
            FitParam::YoungsModulus => p.youngs_modulus,
        }
    }

    /// Set it in `p`.
    pub fn set(self, p: &mut ContinuumParams, v: f64) {
        match self {
            FitParam::Friction => p.friction = v,
            FitParam::NStr => p.n_str = v,
            FitParam::ChiZ => p.chi_z = v,
            FitParam::Damping => p.damping_factor = v,
            FitParam::FrictionSlope => p.friction_slope = v,
            FitParam::EtaC => p.eta_c = v,
            FitParam::ChiX => p.chi_x = v,
            FitParam::YoungsModulus => p.youngs_modulus = v,
        }
    }

    /// Default bounds. The friction's lower bound is the smallest μ whose Mohr–Coulomb limit
    /// contains the initial stress (`K0`), below which the model rejects the parameters; `ηc`
    /// may range 0.05 beyond the DEM's solid fractions in the window.
    pub fn default_bounds(self, p: &ContinuumParams, target: &Target) -> (f64, f64) {
        match self {
            FitParam::Friction => {
                let s = (p.k0 - 1.0).abs() / (p.k0 + 1.0);
                let mu_min = s / (1.0 - s * s).sqrt();
                ((mu_min * (1.0 + 1e-6) + 1e-9).max(0.01), 1.5)
            }
            FitParam::NStr => (0.0, 20.0),
            FitParam::ChiZ => (0.0, 200.0),
            FitParam::Damping => (0.001, 1.0),
            FitParam::FrictionSlope => (-50.0, 50.0),
            FitParam::EtaC => {
                let (lo, hi) = target.values[2]
                    .iter()
                    .filter(|v| v.is_finite())
                    .fold((p.eta0, p.eta0), |(a, b), &v| (a.min(v), b.max(v)));
                ((lo - 0.05).max(0.05), (hi + 0.05).min(0.95))
            }
            FitParam::ChiX => (-100.0, 100.0),
            FitParam::YoungsModulus => (5.0e3, 5.0e7),
        }
    }
}
/// Parse `--params`.
///
/// # Errors
/// An unknown name, or none.
pub fn parse_params(names: &[String]) -> Result<Vec<FitParam>, String> {
    let mut out = Vec::new();
    for name in names.iter().filter(|n| !n.trim().is_empty()) {
        let p = FitParam::from_name(name).ok_or_else(|| {
            let all: Vec<_> = FitParam::ALL.iter().map(|p| p.name()).collect();
            format!(
                "unknown parameter '{name}' in --params (expected {})",
                all.join(", ")
            )
        })?;
        if !out.contains(&p) {
            out.push(p);
        }
    }
    if out.is_empty() {
        return Err("--params names no parameter".into());
    }
    Ok(out)
}

/// Apply `--bound NAME=LO:HI` overrides to a problem.
///
/// # Errors
/// A malformed bound, a parameter not being fitted, or `lo > hi`.
pub fn apply_bounds(problem: &mut Problem, bounds: &[String]) -> Result<(), String> {
    for b in bounds {
        let bad = || format!("--bound {b}: expected NAME=LO:HI, e.g. chi_z=0:50");
        let (name, range) = b.split_once('=').ok_or_else(bad)?;
        let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
        let (lo, hi): (f64, f64) = (
            lo.trim().parse().map_err(|_| bad())?,
            hi.trim().parse().map_err(|_| bad())?,
        );
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(format!("--bound {b}: need finite LO ≤ HI"));
        }
        let p = FitParam::from_name(name).ok_or_else(bad)?;
        if let Some(j) = problem.free.iter().position(|f| *f == p) {
            problem.lower[j] = lo;
            problem.upper[j] = hi;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::target::tests::target;
    use super::*;

    #[test]
    fn parameters_and_bounds_parse() {
        let names: Vec<String> = ["friction", "n-str", "CHI_Z", "damping_factor", "chi_z"]
            .map(String::from)
            .to_vec();
        assert_eq!(
            parse_params(&names).unwrap(),
            [
                FitParam::Friction,
                FitParam::NStr,
                FitParam::ChiZ,
                FitParam::Damping
            ]
        );
        assert!(
            parse_params(&["mass".into()])
                .unwrap_err()
                .contains("'mass'")
        );
        assert!(parse_params(&[String::new()]).is_err());
        let p = ContinuumParams::paper_dense();
        let mut pr = Problem::new(p, vec![FitParam::Friction, FitParam::EtaC], target(), 0.05);
        // K0 = 1.4: sin φ ≥ 0.4/2.4, μ ≥ 0.169.
        assert!((pr.lower[0] - 0.169_031).abs() < 1e-5);
        assert!(FitParam::Friction.default_bounds(&p, &pr.target).0 > 0.169);
        // ηc: 0.05 around the DEM's η (0.58..0.6) and η0 (0.494).
        assert!((pr.lower[1] - 0.444).abs() < 1e-12 && (pr.upper[1] - 0.65).abs() < 1e-12);
        apply_bounds(&mut pr, &["friction=0.3:0.9".into(), "chi_z=0:1".into()]).unwrap();
        assert_eq!((pr.lower[0], pr.upper[0]), (0.3, 0.9));
        assert!(apply_bounds(&mut pr, &["friction=0.3".into()]).is_err());
        assert!(apply_bounds(&mut pr, &["friction=a:b".into()]).is_err());
        assert!(apply_bounds(&mut pr, &["nothing=0:1".into()]).is_err());
        let mut q = pr.params(&[0.7, 0.5]);
        assert_eq!((q.friction, q.eta_c), (0.7, 0.5));
        FitParam::YoungsModulus.set(&mut q, 1e5);
        assert_eq!(FitParam::YoungsModulus.get(&q), 1e5);
        assert!(FitParam::YoungsModulus.log_scale() && !FitParam::ChiZ.log_scale());
    }
}
