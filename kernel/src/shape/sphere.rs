//! Mass properties of a solid sphere.

use core::f64::consts::PI;

/// Volume of a sphere of radius `r`, m³.
#[inline]
pub fn volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

/// Radius of the sphere of volume `v`, m.
#[inline]
pub fn radius_of_volume(v: f64) -> f64 {
    libm::cbrt(v * 3.0 / (4.0 * PI))
}

/// Moment of inertia of a solid sphere of mass `m` and radius `r` about any axis through its
/// centre, kg·m².
#[inline]
pub fn moment_of_inertia(m: f64, r: f64) -> f64 {
    0.4 * m * r * r
}
