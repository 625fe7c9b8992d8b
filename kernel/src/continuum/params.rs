//! Parameters of the continuum model, the paper's two cases (Table 2, Figs. 9–10) and their
//! validation.

use crate::error::{Error, Result, finite, non_negative, positive};

/// One of the two continuum fits shown in the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PaperCase {
    /// Fig. 9: polyhedra mix, dense: μ = 0.4, η0 = 0.494, ηc = 0.470, K0 = 1.4.
    Dense,
    /// Fig. 10: polyhedra mix, loose: μ = 0.4, η0 = 0.435, ηc = 0.457, K0 = 0.66.
    Loose,
}

impl PaperCase {
    /// The case called `name` (`"dense"` or `"loose"`, ASCII case-insensitive).
    ///
    /// # Errors
    /// [`Error::OutOfRange`]`("case")` for any other name.
    pub fn from_name(name: &str) -> Result<Self> {
        if name.eq_ignore_ascii_case("dense") {
            Ok(PaperCase::Dense)
        } else if name.eq_ignore_ascii_case("loose") {
            Ok(PaperCase::Loose)
        } else {
            Err(Error::OutOfRange("case"))
        }
    }

    /// The case with index `index` (0 = dense, 1 = loose), for a C ABI.
    ///
    /// # Errors
    /// [`Error::OutOfRange`]`("case")` for any other index.
    pub fn from_index(index: u32) -> Result<Self> {
        match index {
            0 => Ok(PaperCase::Dense),
            1 => Ok(PaperCase::Loose),
            _ => Err(Error::OutOfRange("case")),
        }
    }

    /// The lower-case name accepted by [`PaperCase::from_name`].
    pub fn name(self) -> &'static str {
        match self {
            PaperCase::Dense => "dense",
            PaperCase::Loose => "loose",
        }
    }

    /// The full parameter set of this case.
    pub fn params(self) -> ContinuumParams {
        match self {
            PaperCase::Dense => ContinuumParams::paper_dense(),
            PaperCase::Loose => ContinuumParams::paper_loose(),
        }
    }
}

/// Everything that defines a continuum run. SI units; stresses compression positive.
///
/// The struct is `#[repr(C)]` and holds only numbers and a `bool`, so a C host can fill it in.
/// Start from [`ContinuumParams::paper_dense`], [`ContinuumParams::paper_loose`] or
/// [`Default`] (= dense) and change fields; [`ContinuumParams::validate`] checks a set.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct ContinuumParams {
    // ----- grid -----
    /// Number of columns (periodic in `x`), ≥ 1. The state is uniform along `x`, so results do
    /// not depend on it; it is kept so that the 2D operators are exercised (paper: "this
    /// phenomenon also helps to detect bugs").
    pub columns: usize,
    /// Number of rows (bottom to top), ≥ `2 * boundary_rows + 1`. Paper: 11.
    pub rows: usize,
    /// Side of the square sub-cells, m. Paper: 0.1.
    pub cell_size: f64,
    /// Rows at the bottom and at the top that are driven in `x` (the "boundary cells"), ≥ 1.
    /// The sample region is every other row. Paper: 1 (sample = rows 2–10 of 11, 1-based).
    /// Keep `boundary_rows * cell_size` fixed when refining the grid.
    pub boundary_rows: usize,

    // ----- loading -----
    /// External normal load on the top face, Pa (≥ 0). Paper: 5 kPa.
    pub external_load: f64,
    /// Nominal shear rate in the sample rows, 1/s (any sign). Positive: the bottom boundary
    /// rows move `+x` and the top ones `−x` at `|shear_rate| · H_sample / 2`, the DEM walls'
    /// sense, which gives a positive (compression-positive) `σxz` and a major principal
    /// stress direction near 45°. Negative gives the mirror image. Paper: 0.1.
    pub shear_rate: f64,
    /// Time at which the boundary rows start to move, s (≥ 0). Paper: 3.0.
    pub shear_start: f64,
    /// `true`: the top face is open and mass flows in or out of the top cells so that the
    /// external load is held (constant volume, not constant mass — the paper's choice).
    /// `false`: the top face is closed (constant volume and mass; the load is then not held).
    pub mass_flux: bool,

    // ----- material -----
    /// Young's modulus `E` of eq. 7, Pa. Paper: 50 kPa.
    pub youngs_modulus: f64,
    /// Poisson's ratio `ν`, in (−1, 0.5). Plane-strain isotropic elasticity. Paper: 0.3.
    pub poisson_ratio: f64,
    /// Cohesion `c` of eq. 9, Pa (≥ 0). Paper: 0.
    pub cohesion: f64,
    /// Particle solid density `ρs`, kg/m³. Paper: 2600.
    pub solid_density: f64,
    /// Internal friction coefficient `μ0 = tan φ` (≥ 0). Paper: 0.4.
    pub friction: f64,
    /// Slope `μ1` of the optional solid-fraction dependent friction
    /// `μ(η) = clamp(μ0 + μ1 (η − ηc), friction_min, friction_max)`. 0 (the paper) = constant.
    pub friction_slope: f64,
    /// Lower clamp of `μ(η)` (≥ 0).
    pub friction_min: f64,
    /// Upper clamp of `μ(η)` (≥ `friction_min`).
    pub friction_max: f64,
    /// Damping proportional factor `α` (≥ 0): the viscous stress is `2 μd dev(ε̇)` with
    /// `μd = α · G · damping_time`, `G = E / (2 (1 + ν))`. Paper: 0.1.
    pub damping_factor: f64,
    /// Time scale of the damping viscosity, s (> 0). 1 s: the paper gives a factor and says
    /// "as a function of E and ν", which only makes sense with a unit time. See
    /// `docs/continuum.md`.
    pub damping_time: f64,
    /// Exponent `n_str` of eq. 7. Paper: 1.5.
    pub n_str: f64,
    /// Strain-rate factor `χx` of eq. 6. Paper: 0.
    pub chi_x: f64,
    /// Strain-rate factor `χz` of eq. 6. Paper: 9.
    pub chi_z: f64,

    // ----- initial state -----
    /// Initial solid volume fraction `η0`, in (0, 1).
    pub eta0: f64,
    /// Critical solid volume fraction `ηc`, in (0, 1).
    pub eta_c: f64,
    /// Initial stress ratio `K0 = σxx / σzz` (> 0).
    pub k0: f64,
    /// Initial vertical stress `σzz`, Pa (≥ 0). The paper's cases start at the external load.
    pub initial_sigma_zz: f64,

    // ----- solver -----
    /// Time weighting of the implicit step, in [0.5, 1]: 0.5 is the paper's mid-step scheme
    /// (trapezoidal, second order), 1 is backward Euler.
    pub theta: f64,
    /// Convergence tolerance of the implicit iteration: the largest momentum residual times the
    /// cell size, relative to the reference stress (> 0). Default 1e-10.
    pub tolerance: f64,
    /// Iterations allowed per step before the step fails (≥ 1). Default 200.
    pub max_iterations: u32,
}

impl Default for ContinuumParams {
    /// The dense case of Fig. 9.
    fn default() -> Self {
        Self::paper_dense()
    }
}

impl ContinuumParams {
    /// Table 2 with the dense case of Fig. 9: μ = 0.4, η0 = 0.494, ηc = 0.470, K0 = 1.4.
    pub const fn paper_dense() -> Self {
        ContinuumParams {
            columns: 4,
            rows: 11,
            cell_size: 0.1,
            boundary_rows: 1,
            external_load: 5.0e3,
            shear_rate: 0.1,
            shear_start: 3.0,
            mass_flux: true,
            youngs_modulus: 50.0e3,
            poisson_ratio: 0.3,
            cohesion: 0.0,
            solid_density: 2600.0,
            friction: 0.4,
            friction_slope: 0.0,
            friction_min: 0.0,
            friction_max: 10.0,
            damping_factor: 0.1,
            damping_time: 1.0,
            n_str: 1.5,
            chi_x: 0.0,
            chi_z: 9.0,
            eta0: 0.494,
            eta_c: 0.470,
            k0: 1.4,
            initial_sigma_zz: 5.0e3,
            theta: 0.5,
            tolerance: 1e-10,
            max_iterations: 200,
        }
    }

    /// Table 2 with the loose case of Fig. 10: μ = 0.4, η0 = 0.435, ηc = 0.457, K0 = 0.66.
    pub const fn paper_loose() -> Self {
        let mut p = Self::paper_dense();
        p.eta0 = 0.435;
        p.eta_c = 0.457;
        p.k0 = 0.66;
        p
    }

    /// The parameters of a named paper case (`"dense"` or `"loose"`).
    ///
    /// # Errors
    /// [`Error::OutOfRange`]`("case")` for an unknown name.
    pub fn paper_case(name: &str) -> Result<Self> {
        Ok(PaperCase::from_name(name)?.params())
    }

    /// Total height of the grid, m.
    pub fn height(&self) -> f64 {
        self.rows as f64 * self.cell_size
    }

    /// Height of the sample region (the rows that are not boundary rows), m.
    pub fn sample_height(&self) -> f64 {
        self.rows.saturating_sub(2 * self.boundary_rows) as f64 * self.cell_size
    }

    /// Speed of the driven boundary rows once shear has started, m/s (signed: the bottom rows
    /// move at `+boundary_speed`, the top rows at `−boundary_speed`).
    pub fn boundary_speed(&self) -> f64 {
        0.5 * self.shear_rate * self.sample_height()
    }

    /// Shear modulus of the damping law, `G = E / (2 (1 + ν))`, Pa.
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Damping viscosity `μd = α G τ`, Pa·s.
    pub fn damping_viscosity(&self) -> f64 {
        self.damping_factor * self.shear_modulus() * self.damping_time
    }

    /// Check every field. The first offending field is named in the error.
    ///
    /// # Errors
    /// [`Error::NotFinite`] for a NaN or infinite value, [`Error::OutOfRange`] for a value
    /// outside its range (including a grid too small for two boundary layers and one sample
    /// row, and an initial stress outside the Mohr–Coulomb limit).
    pub fn validate(&self) -> Result<()> {
        if self.columns == 0 {
            return Err(Error::OutOfRange("columns"));
        }
        if self.boundary_rows == 0 {
            return Err(Error::OutOfRange("boundary_rows"));
        }
        match self
            .boundary_rows
            .checked_mul(2)
            .and_then(|b| b.checked_add(1))
        {
            Some(min_rows) if self.rows >= min_rows => {}
            _ => return Err(Error::OutOfRange("rows")),
        }
        positive(self.cell_size, "cell_size")?;
        non_negative(self.external_load, "external_load")?;
        finite(self.shear_rate, "shear_rate")?;
        non_negative(self.shear_start, "shear_start")?;
        positive(self.youngs_modulus, "youngs_modulus")?;
        finite(self.poisson_ratio, "poisson_ratio")?;
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return Err(Error::OutOfRange("poisson_ratio"));
        }
        non_negative(self.cohesion, "cohesion")?;
        positive(self.solid_density, "solid_density")?;
        non_negative(self.friction, "friction")?;
        finite(self.friction_slope, "friction_slope")?;
        non_negative(self.friction_min, "friction_min")?;
        finite(self.friction_max, "friction_max")?;
        if self.friction_max < self.friction_min {
            return Err(Error::OutOfRange("friction_max"));
        }
        non_negative(self.damping_factor, "damping_factor")?;
        positive(self.damping_time, "damping_time")?;
        finite(self.n_str, "n_str")?;
        finite(self.chi_x, "chi_x")?;
        finite(self.chi_z, "chi_z")?;
        fraction(self.eta0, "eta0")?;
        fraction(self.eta_c, "eta_c")?;
        positive(self.k0, "k0")?;
        non_negative(self.initial_sigma_zz, "initial_sigma_zz")?;
        finite(self.theta, "theta")?;
        if !(0.5..=1.0).contains(&self.theta) {
            return Err(Error::OutOfRange("theta"));
        }
        positive(self.tolerance, "tolerance")?;
        if self.max_iterations == 0 {
            return Err(Error::OutOfRange("max_iterations"));
        }
        // Derived quantities must be finite too (e.g. a huge n_str overflowing E*).
        let e0 = super::plasticity::effective_modulus(self, self.eta0);
        if !(e0.is_finite() && e0 > 0.0) {
            return Err(Error::OutOfRange("n_str"));
        }
        finite(self.initial_sigma_zz * self.k0, "k0")?;
        // The initial stress must lie inside the Mohr–Coulomb limit (eq. 9).
        let sxx = self.k0 * self.initial_sigma_zz;
        let szz = self.initial_sigma_zz;
        let limit = super::plasticity::mohr_coulomb_limit(
            0.5 * (sxx + szz),
            super::plasticity::friction_coefficient(self, self.eta0),
            self.cohesion,
        );
        let radius = 0.5 * libm::fabs(sxx - szz);
        if radius > limit * (1.0 + 1e-12) {
            return Err(Error::OutOfRange(
                "k0 (initial stress outside the Mohr-Coulomb limit)",
            ));
        }
        Ok(())
    }
}

fn fraction(x: f64, what: &'static str) -> Result<f64> {
    finite(x, what)?;
    if x > 0.0 && x < 1.0 {
        Ok(x)
    } else {
        Err(Error::OutOfRange(what))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_cases_are_valid_and_distinct() {
        let d = ContinuumParams::paper_dense();
        let l = ContinuumParams::paper_loose();
        d.validate().unwrap();
        l.validate().unwrap();
        assert_eq!(ContinuumParams::default(), d);
        assert_eq!(ContinuumParams::paper_case("Dense").unwrap(), d);
        assert_eq!(ContinuumParams::paper_case("loose").unwrap(), l);
        assert_eq!(
            ContinuumParams::paper_case("medium"),
            Err(Error::OutOfRange("case"))
        );
        assert_eq!(PaperCase::from_index(2), Err(Error::OutOfRange("case")));
        assert_eq!(PaperCase::from_index(1).unwrap().name(), "loose");
        assert!((d.sample_height() - 0.9).abs() < 1e-12);
        assert!((d.boundary_speed() - 0.045).abs() < 1e-12);
        assert!((d.height() - 1.1).abs() < 1e-12);
    }

    #[test]
    fn bad_fields_are_named() {
        type Edit = fn(&mut ContinuumParams);
        let base = ContinuumParams::paper_dense();
        let cases: [(Edit, Error); 14] = [
            (|p| p.cell_size = f64::NAN, Error::NotFinite("cell_size")),
            (|p| p.cell_size = -0.1, Error::OutOfRange("cell_size")),
            (|p| p.rows = 2, Error::OutOfRange("rows")),
            (|p| p.columns = 0, Error::OutOfRange("columns")),
            (|p| p.boundary_rows = 0, Error::OutOfRange("boundary_rows")),
            (|p| p.boundary_rows = usize::MAX, Error::OutOfRange("rows")),
            (
                |p| p.youngs_modulus = f64::INFINITY,
                Error::NotFinite("youngs_modulus"),
            ),
            (
                |p| p.poisson_ratio = 0.5,
                Error::OutOfRange("poisson_ratio"),
            ),
            (|p| p.eta0 = 1.0, Error::OutOfRange("eta0")),
            (
                |p| p.external_load = -1.0,
                Error::OutOfRange("external_load"),
            ),
            (|p| p.theta = 0.4, Error::OutOfRange("theta")),
            (
                |p| p.max_iterations = 0,
                Error::OutOfRange("max_iterations"),
            ),
            (|p| p.friction_max = -1.0, Error::OutOfRange("friction_max")),
            (
                |p| p.k0 = 3.0,
                Error::OutOfRange("k0 (initial stress outside the Mohr-Coulomb limit)"),
            ),
        ];
        for (edit, err) in cases {
            let mut p = base;
            edit(&mut p);
            assert_eq!(p.validate(), Err(err));
        }
    }
}
