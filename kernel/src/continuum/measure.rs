//! Measurements of a continuum cell, computed only when asked for.

/// Sample-region averages (over the rows that are not boundary rows, all columns) and totals.
/// Stresses and strain rates are compression positive; angles are in degrees in `[0, 180)`
/// from `x` towards `z` ([`crate::math::major_principal_angle_deg`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuumMeasurement {
    /// Time, s.
    pub time: f64,
    /// Nominal shear strain `γ̇ (t − t_shear)` once shear has started, else 0.
    pub nominal_shear_strain: f64,
    /// Bulk stress `σxx` carried by the sample (static + viscous), Pa.
    pub sigma_xx: f64,
    /// Bulk stress `σzz` (static + viscous), Pa.
    pub sigma_zz: f64,
    /// Bulk shear stress `σxz` (static + viscous), Pa.
    pub sigma_xz: f64,
    /// Static (elastic–plastic) part of `σxx`, Pa.
    pub static_sigma_xx: f64,
    /// Static part of `σzz`, Pa.
    pub static_sigma_zz: f64,
    /// Static part of `σxz`, Pa.
    pub static_sigma_xz: f64,
    /// Strain rate `ε̇xx` at the current velocities, 1/s.
    pub strain_rate_xx: f64,
    /// Strain rate `ε̇zz`, 1/s.
    pub strain_rate_zz: f64,
    /// Strain rate `ε̇xz` (tensor component), 1/s.
    pub strain_rate_xz: f64,
    /// `σxz / σzz` (bulk stresses); `None` if `σzz = 0`.
    pub stress_ratio: Option<f64>,
    /// `σxx / σzz` (bulk stresses); `None` if `σzz = 0`.
    pub lateral_ratio: Option<f64>,
    /// Major principal stress direction of the mean bulk stress; `None` if isotropic.
    pub principal_stress_angle_deg: Option<f64>,
    /// Major (most compressive) principal strain-rate direction of the mean strain rate;
    /// `None` if isotropic (e.g. at rest).
    pub principal_strain_rate_angle_deg: Option<f64>,
    /// Mean solid volume fraction of the sample.
    pub eta: f64,
    /// Mass of the whole grid per metre of depth (`y`), kg/m.
    pub mass: f64,
    /// Mass of the sample region per metre of depth, kg/m.
    pub sample_mass: f64,
}

/// One row of a column profile. Stresses are the static (elastic–plastic) stresses.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RowProfile {
    /// Height of the row centre above the bottom of the grid, m.
    pub z: f64,
    /// Solid volume fraction.
    pub eta: f64,
    /// `u_x` at the row centre (mean of the row's bottom and top faces), m/s.
    pub u_x: f64,
    /// `u_z` at the row centre, m/s.
    pub u_z: f64,
    /// `σxx`, Pa.
    pub sigma_xx: f64,
    /// `σzz`, Pa.
    pub sigma_zz: f64,
    /// `σxz`, Pa.
    pub sigma_xz: f64,
    /// Accumulated strain `εxx` (from the initial estimate plus all increments, eq. 6 included).
    pub strain_xx: f64,
    /// Accumulated strain `εzz`.
    pub strain_zz: f64,
    /// Accumulated tensor shear strain `εxz`.
    pub strain_xz: f64,
}
