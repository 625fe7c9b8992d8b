//! The contact law of Table 1: a linear normal spring with viscous damping, a tangential
//! spring with a Coulomb slider and history, and rolling resistance of Ai et al. (2011)
//! type C (elastic–plastic spring–dashpot). No cohesion.
//!
//! The law knows no shapes: it receives an overlap, a unit normal (from B to A), relative
//! velocities at the contact and a history slot, and returns forces and torques on A.

use crate::error::{Result, non_negative, positive};
use glam::DVec3;

/// How the normal dashpot coefficient is obtained.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, u8)]
pub enum NormalDamping {
    /// A coefficient of restitution `e ∈ (0, 1]` that every pair attains exactly: the dashpot
    /// `c = 2 β √(m_eff k_n)`, `β = −ln e / √(π² + ln² e)`, from each pair's effective mass.
    Restitution(f64),
    /// A rate `γ_n` in 1/s: the dashpot is `c = m_eff γ_n` (LAMMPS `gran/hooke` style), so
    /// the restitution varies with the pair's mass.
    Rate(f64),
}

impl NormalDamping {
    /// The damping law with the restitution turned into a damping ratio, for a normal force
    /// that is (`clipped`) or is not floored at zero. Cheap to apply per pair.
    pub fn resolve(&self, clipped: bool) -> ResolvedDamping {
        match *self {
            NormalDamping::Restitution(e) => {
                ResolvedDamping::Ratio(damping_ratio_for_restitution(e, clipped))
            }
            NormalDamping::Rate(gamma) => ResolvedDamping::Rate(gamma),
        }
    }

    fn validate(&self, what: &'static str, clipped: bool) -> Result<()> {
        match *self {
            NormalDamping::Restitution(e) => {
                positive(e, what)?;
                if e > 1.0 || (clipped && e <= MIN_CLIPPED_RESTITUTION) {
                    return Err(crate::Error::OutOfRange(what));
                }
            }
            NormalDamping::Rate(g) => {
                non_negative(g, what)?;
            }
        }
        Ok(())
    }
}

/// Dashpot scale for the first step of a new contact.
///
/// Velocity Verlet treats the force sampled at `t_n` as acting over `[t_n − dt/2, t_n + dt/2]`.
/// The dashpot force jumps to `c v` at touch-down, so a contact that began `τ` before `t_n`
/// (from the overlap and the mid-step approach speed, which moved the bodies) has really been damped over
/// `τ + dt/2`, not `dt`: scaling the first step's dashpot by `(τ + dt/2)/dt` removes the
/// O(dt) touch-down error and leaves the restitution error O(dt²) whatever the phase.
#[inline]
pub fn onset_dashpot_scale(overlap: f64, normal_velocity: f64, dt: f64) -> f64 {
    if normal_velocity >= 0.0 {
        return 1.0;
    }
    let tau = (overlap / -normal_velocity).min(dt);
    (tau + 0.5 * dt) / dt
}

/// Dashpot correction for the step on which a contact is found to have opened.
///
/// The counterpart of [`onset_dashpot_scale`]: the last in-contact force was treated as
/// acting until `t_{n−1} + dt/2`, but the contact opened `τ = gap / v_n` before `t_n`; the
/// missing (or excess) dashpot impulse is applied as `scale · F_dashpot` on this step, with
/// `scale = 1/2 − τ/dt` (0 when the contact opened more than a step ago).
#[inline]
pub fn release_dashpot_scale(gap: f64, normal_velocity: f64, dt: f64) -> f64 {
    if normal_velocity <= 0.0 {
        return 0.0;
    }
    let tau = gap / normal_velocity;
    if tau >= dt { 0.0 } else { 0.5 - tau / dt }
}

/// Smallest restitution a floored (clipped) underdamped spring–dashpot can reach: `e⁻²`,
/// attained at critical damping.
pub const MIN_CLIPPED_RESTITUTION: f64 = 0.135_335_283_236_612_7;

/// A normal damping law ready to give each pair its dashpot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ResolvedDamping {
    /// Damping ratio `ζ = c / (2 √(m_eff k))`.
    Ratio(f64),
    /// Rate `γ_n = c / m_eff`, 1/s.
    Rate(f64),
}

impl ResolvedDamping {
    /// Dashpot coefficient `c` (N·s/m) for stiffness `k` and effective mass `m`.
    #[inline]
    pub fn coefficient(&self, stiffness: f64, effective_mass: f64) -> f64 {
        match *self {
            ResolvedDamping::Ratio(z) => 2.0 * z * libm::sqrt(effective_mass * stiffness),
            ResolvedDamping::Rate(g) => g * effective_mass,
        }
    }
}

/// Damping ratio `ζ = c / (2 √(m k))` giving restitution `e` for a linear spring–dashpot
/// whose normal force is floored at zero (`clipped`, Schwager & Pöschel 2007) or not.
pub fn damping_ratio_for_restitution(e: f64, clipped: bool) -> f64 {
    if !clipped {
        return damping_ratio_of_restitution(e);
    }
    if e >= 1.0 {
        return 0.0;
    }
    // restitution_clipped is monotone decreasing in zeta on [0, 1): bisect.
    let (mut lo, mut hi) = (0.0f64, 1.0f64 - 1e-12);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if restitution_clipped(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Restitution of a linear spring–dashpot with damping ratio `ζ < 1` whose normal force is
/// floored at zero: the contact ends when `k δ + c δ̇ = 0`, before the overlap closes
/// (Schwager & Pöschel 2007).
pub fn restitution_clipped(zeta: f64) -> f64 {
    let (end, w) = clipped_end_phase(zeta);
    // Overlap rate relative to the impact speed: e^{-βt}(cos ωt − (β/ω) sin ωt), ω0 = 1.
    let beta = zeta;
    let t = end / w;
    -libm::exp(-beta * t) * (libm::cos(end) - beta / w * libm::sin(end))
}

/// Phase `ω t_end` at which a floored spring–dashpot loses contact, and `ω/ω0`.
fn clipped_end_phase(zeta: f64) -> (f64, f64) {
    let w = libm::sqrt(1.0 - zeta * zeta);
    let phi = libm::atan2(2.0 * zeta * w, w * w - zeta * zeta);
    (core::f64::consts::PI - phi, w)
}

/// Duration of a contact whose normal force is floored at zero, s (time from first touch to
/// the force reaching zero).
pub fn contact_duration_clipped(k: f64, c: f64, m: f64) -> f64 {
    let w0 = libm::sqrt(k / m);
    let zeta = c / (2.0 * libm::sqrt(k * m));
    let (end, w) = clipped_end_phase(zeta);
    end / (w * w0)
}

/// Damping ratio `ζ = c / (2 √(m k))` of an unfloored linear spring–dashpot with restitution
/// `e`: `ζ = −ln e / √(π² + ln² e)`.
#[inline]
pub fn damping_ratio_of_restitution(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let l = libm::log(e);
    -l / libm::sqrt(core::f64::consts::PI * core::f64::consts::PI + l * l)
}

/// Analytic restitution of a linear spring–dashpot (no force clipping) with stiffness `k`,
/// dashpot `c` and effective mass `m`.
pub fn analytic_restitution(k: f64, c: f64, m: f64) -> f64 {
    let w0 = libm::sqrt(k / m);
    let beta = c / (2.0 * m);
    let wd = libm::sqrt(w0 * w0 - beta * beta);
    libm::exp(-beta * core::f64::consts::PI / wd)
}

/// Analytic contact duration of a linear spring–dashpot (no force clipping), s.
pub fn analytic_contact_duration(k: f64, c: f64, m: f64) -> f64 {
    let w0 = libm::sqrt(k / m);
    let beta = c / (2.0 * m);
    core::f64::consts::PI / libm::sqrt(w0 * w0 - beta * beta)
}

/// Material and contact-law parameters of a cell (one particle material, one wall material).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct ContactLaw {
    /// Normal spring stiffness `k_n`, N/m (particle–particle and particle–wall).
    pub normal_stiffness: f64,
    /// Tangential spring stiffness as a fraction of `k_n` (2/7 by default).
    pub tangential_stiffness_ratio: f64,
    /// Normal dashpot of particle–particle contacts.
    pub damping: NormalDamping,
    /// Normal dashpot of particle–wall contacts (walls have infinite mass: `m_eff = m`).
    pub wall_damping: NormalDamping,
    /// Tangential dashpot rate `γ_t`, 1/s (`F = −m_eff γ_t v_t`); 0 disables it.
    pub tangential_damping: f64,
    /// Coulomb friction coefficient between particles.
    pub friction: f64,
    /// Coulomb friction coefficient between a particle and the top or bottom wall.
    pub wall_friction: f64,
    /// Coulomb friction coefficient between a particle and the front or back (y) wall.
    pub side_wall_friction: f64,
    /// Rolling resistance coefficient `μ_r` (dimensionless, Ai et al. 2011 type C): the
    /// spring torque saturates at `μ_r R_r |F_n|`. 0 disables rolling resistance.
    pub rolling_friction: f64,
    /// Rolling dashpot as a fraction of its critical value (`η_r`, 0.3 in Ai et al.).
    pub rolling_damping_ratio: f64,
    /// Whether the normal force is floored at zero (no attraction: the paper has no
    /// cohesion). The dashpot derived from a restitution accounts for it, so the restitution
    /// stays exact. `false` reproduces LAMMPS `gran/hooke/history` (no `limit_damping`).
    pub clip_normal_force: bool,
}

impl ContactLaw {
    /// Table 1 of the paper with this project's choices for what it leaves open
    /// (see `docs/modelling-choices.md`): `k_n` = 4e4 N/m (chosen by the accuracy sweep,
    /// `docs/accuracy.md`), `k_t = 2/7 k_n`, restitution 0.5
    /// ("moderate" damping) for pairs and walls, no tangential dashpot, friction 0.6 / 0.9,
    /// rolling friction 0.005 with rolling damping ratio 0.3.
    pub const PAPER: ContactLaw = ContactLaw {
        normal_stiffness: 4.0e4,
        tangential_stiffness_ratio: 2.0 / 7.0,
        damping: NormalDamping::Restitution(0.5),
        wall_damping: NormalDamping::Restitution(0.5),
        tangential_damping: 0.0,
        friction: 0.6,
        wall_friction: 0.9,
        side_wall_friction: 0.9,
        rolling_friction: 0.005,
        rolling_damping_ratio: 0.3,
        clip_normal_force: true,
    };

    /// The contact law of the `shear5000` peer benchmark (`../shared/peers/SCENE.md`).
    pub const PEER_SCENE: ContactLaw = ContactLaw {
        normal_stiffness: 2000.0,
        tangential_stiffness_ratio: 2.0 / 7.0,
        damping: NormalDamping::Rate(1032.2695),
        wall_damping: NormalDamping::Rate(729.9248),
        tangential_damping: 0.0,
        friction: 0.6,
        wall_friction: 0.9,
        side_wall_friction: 0.9,
        rolling_friction: 0.0,
        rolling_damping_ratio: 0.0,
        clip_normal_force: false,
    };

    /// Tangential stiffness `k_t`, N/m.
    #[inline]
    pub fn tangential_stiffness(&self) -> f64 {
        self.normal_stiffness * self.tangential_stiffness_ratio
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        positive(self.normal_stiffness, "normal_stiffness")?;
        non_negative(
            self.tangential_stiffness_ratio,
            "tangential_stiffness_ratio",
        )?;
        let clip = self.clip_normal_force;
        self.damping.validate(
            "damping (restitution must be in (0, 1]; above e^-2 when clipped)",
            clip,
        )?;
        self.wall_damping.validate(
            "wall_damping (restitution in (0, 1]; above e^-2 when clipped)",
            clip,
        )?;
        non_negative(self.tangential_damping, "tangential_damping")?;
        non_negative(self.friction, "friction")?;
        non_negative(self.wall_friction, "wall_friction")?;
        non_negative(self.side_wall_friction, "side_wall_friction")?;
        non_negative(self.rolling_friction, "rolling_friction")?;
        non_negative(self.rolling_damping_ratio, "rolling_damping_ratio")?;
        Ok(())
    }

    /// Whether any particle–particle contact carries tangential history.
    #[inline]
    pub fn has_friction(&self) -> bool {
        self.friction > 0.0 && self.tangential_stiffness_ratio > 0.0
    }

    /// Whether particle–wall contacts carry tangential history.
    #[inline]
    pub fn has_wall_friction(&self) -> bool {
        (self.wall_friction > 0.0 || self.side_wall_friction > 0.0)
            && self.tangential_stiffness_ratio > 0.0
    }

    /// Whether rolling resistance is active.
    #[inline]
    pub fn has_rolling(&self) -> bool {
        self.rolling_friction > 0.0
    }
}

impl Default for ContactLaw {
    fn default() -> Self {
        ContactLaw::PAPER
    }
}

/// Per-contact constants derived once per neighbour-list build.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct PairConstants {
    /// Effective mass `m_A m_B / (m_A + m_B)`, kg.
    pub effective_mass: f64,
    /// Normal dashpot `c`, N·s/m.
    pub damping: f64,
    /// Rolling stiffness `k_r = 2.25 k_n μ_r² R_r²`, N·m/rad.
    pub rolling_stiffness: f64,
    /// Rolling dashpot `C_r = η_r 2 √(I_r k_r)`, N·m·s/rad.
    pub rolling_damping: f64,
    /// Rolling radius `R_r = R_A R_B / (R_A + R_B)` (the radius for a wall), m.
    pub rolling_radius: f64,
}

impl PairConstants {
    /// Constants of a contact between bodies of masses `m_a`, `m_b` (use `f64::INFINITY`
    /// for a wall), rolling radii `r_a`, `r_b` (∞ for a wall) and moments of inertia about
    /// the contact point `j_a = I_a + m_a r_a²`, `j_b` (∞ for a wall).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        law: &ContactLaw,
        damping: &ResolvedDamping,
        m_a: f64,
        m_b: f64,
        r_a: f64,
        r_b: f64,
        j_a: f64,
        j_b: f64,
    ) -> Self {
        let effective_mass = if m_b.is_infinite() {
            m_a
        } else {
            m_a * m_b / (m_a + m_b)
        };
        let rolling_radius = if r_b.is_infinite() {
            r_a
        } else {
            r_a * r_b / (r_a + r_b)
        };
        let j_r = if j_b.is_infinite() {
            j_a
        } else {
            j_a * j_b / (j_a + j_b)
        };
        let rolling_stiffness = 2.25
            * law.normal_stiffness
            * law.rolling_friction
            * law.rolling_friction
            * rolling_radius
            * rolling_radius;
        let rolling_damping = law.rolling_damping_ratio * 2.0 * libm::sqrt(j_r * rolling_stiffness);
        PairConstants {
            effective_mass,
            damping: damping.coefficient(law.normal_stiffness, effective_mass),
            rolling_stiffness,
            rolling_damping,
            rolling_radius,
        }
    }
}

/// Magnitude of the normal force, N: `max(k δ − c v_n, floor)`, where `v_n = v_rel · n` is
/// positive when the bodies separate and `floor` is 0 for a clipped law, −∞ otherwise.
#[inline(always)]
pub fn normal_force(
    stiffness: f64,
    damping: f64,
    overlap: f64,
    normal_velocity: f64,
    floor: f64,
) -> f64 {
    (stiffness * overlap - damping * normal_velocity).max(floor)
}

/// Advance the tangential spring `history` (the accumulated tangential displacement ξ, m) by
/// one step and return the tangential force on A, N.
///
/// `slip_velocity` is the mid-step relative tangential velocity of A's contact point with
/// respect to B's, which advances the spring; `dashpot_velocity` the end-of-step one, which
/// the dashpot sees. Every step ξ is projected onto the current tangent plane and advanced by
/// `v_t dt`; the force `−k_t ξ − c_t v_t` is limited to `μ |F_n|`, and on sliding ξ is
/// reset to what the limited force implies.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn tangential_force(
    history: &mut DVec3,
    normal: DVec3,
    slip_velocity: DVec3,
    dashpot_velocity: DVec3,
    dt: f64,
    stiffness: f64,
    dashpot: f64,
    friction: f64,
    normal_force: f64,
) -> DVec3 {
    let tangential_velocity = dashpot_velocity;
    let mut xi = *history;
    xi -= normal * normal.dot(xi);
    xi += slip_velocity * dt;
    let spring = xi * -stiffness;
    let mut force = spring - tangential_velocity * dashpot;
    let limit = friction * libm::fabs(normal_force);
    let f2 = force.length_squared();
    if f2 > limit * limit {
        if f2 > 0.0 {
            force *= limit / libm::sqrt(f2);
        }
        xi = if stiffness > 0.0 {
            -(force + tangential_velocity * dashpot) / stiffness
        } else {
            DVec3::ZERO
        };
    }
    *history = xi;
    force
}

/// The tangential force the current `history` implies, without advancing it (used by
/// measurements, which must not change the state).
#[inline]
pub fn tangential_force_of_history(
    history: DVec3,
    tangential_velocity: DVec3,
    stiffness: f64,
    dashpot: f64,
    friction: f64,
    normal_force: f64,
) -> DVec3 {
    let mut force = history * -stiffness - tangential_velocity * dashpot;
    let limit = friction * libm::fabs(normal_force);
    let f2 = force.length_squared();
    if f2 > limit * limit && f2 > 0.0 {
        force *= limit / libm::sqrt(f2);
    }
    force
}

/// Advance the rolling spring torque `history` (N·m) and return the rolling-resistance torque
/// on A, N·m (Ai et al. 2011, model C).
///
/// `relative_angular_velocity` is the mid-step `ω_A − ω_B` (rad/s), which advances the
/// spring; `dashpot_angular_velocity` the end-of-step one. Components along the normal
/// (twist) are ignored. The spring torque `M_k ← M_k − k_r ω_r dt` saturates at
/// `μ_r R_r |F_n|`; the dashpot `−C_r ω_r` acts only while the spring is below the limit.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn rolling_torque(
    history: &mut DVec3,
    normal: DVec3,
    relative_angular_velocity: DVec3,
    dashpot_angular_velocity: DVec3,
    dt: f64,
    constants: &PairConstants,
    rolling_friction: f64,
    normal_force: f64,
) -> DVec3 {
    let w = relative_angular_velocity - normal * normal.dot(relative_angular_velocity);
    let mut m = *history;
    m -= normal * normal.dot(m);
    m -= w * (constants.rolling_stiffness * dt);
    let w = dashpot_angular_velocity - normal * normal.dot(dashpot_angular_velocity);
    let limit = rolling_friction * constants.rolling_radius * libm::fabs(normal_force);
    let m2 = m.length_squared();
    if m2 > limit * limit {
        if m2 > 0.0 {
            m *= limit / libm::sqrt(m2);
        }
        *history = m;
        m
    } else {
        *history = m;
        m - w * constants.rolling_damping
    }
}

/// The rolling torque the current `history` implies, without advancing it.
#[inline]
pub fn rolling_torque_of_history(
    history: DVec3,
    normal: DVec3,
    relative_angular_velocity: DVec3,
    constants: &PairConstants,
    rolling_friction: f64,
    normal_force: f64,
) -> DVec3 {
    let w = relative_angular_velocity - normal * normal.dot(relative_angular_velocity);
    let limit = rolling_friction * constants.rolling_radius * libm::fabs(normal_force);
    if history.length_squared() >= limit * limit * (1.0 - 1e-12) {
        history
    } else {
        history - w * constants.rolling_damping
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restitution_round_trip() {
        for e in [0.1, 0.5, 0.9, 0.999] {
            let m = 2.0e-4;
            let k = 1.0e4;
            let c = NormalDamping::Restitution(e)
                .resolve(false)
                .coefficient(k, m);
            assert!((analytic_restitution(k, c, m) - e).abs() < 1e-12);
            if e > MIN_CLIPPED_RESTITUTION {
                let z = damping_ratio_for_restitution(e, true);
                assert!((restitution_clipped(z) - e).abs() < 1e-12, "{e} {z}");
                assert!(z >= damping_ratio_of_restitution(e));
            }
        }
    }

    #[test]
    fn coulomb_limit_and_history_reset() {
        let mut xi = DVec3::ZERO;
        let n = DVec3::Z;
        // Large tangential slip: force saturates at mu*Fn and history follows.
        let f = tangential_force(
            &mut xi,
            n,
            DVec3::X * 10.0,
            DVec3::ZERO,
            1e-3,
            100.0,
            0.0,
            0.5,
            2.0,
        );
        assert!((f.length() - 1.0).abs() < 1e-12);
        assert!((xi.x - 0.01).abs() < 1e-12);
        // Small slip: pure spring.
        let mut xi = DVec3::ZERO;
        let f = tangential_force(
            &mut xi,
            n,
            DVec3::X * 1e-3,
            DVec3::ZERO,
            1e-3,
            100.0,
            0.0,
            0.5,
            2.0,
        );
        assert!((f.x + 1e-4).abs() < 1e-15);
        // History rotates out of the normal direction.
        let mut xi = DVec3::new(1e-3, 0.0, 1e-3);
        tangential_force(
            &mut xi,
            n,
            DVec3::ZERO,
            DVec3::ZERO,
            1e-3,
            100.0,
            0.0,
            0.5,
            2.0,
        );
        assert_eq!(xi.z, 0.0);
    }

    #[test]
    fn rolling_spring_saturates() {
        let law = ContactLaw::PAPER;
        let c = PairConstants::new(
            &law,
            &law.damping.resolve(true),
            1e-4,
            1e-4,
            2e-3,
            2e-3,
            1e-10,
            1e-10,
        );
        let mut m = DVec3::ZERO;
        let t = rolling_torque(
            &mut m,
            DVec3::Z,
            DVec3::X * 1e3,
            DVec3::ZERO,
            1.0,
            &c,
            0.005,
            1.0,
        );
        let limit = 0.005 * 1e-3 * 1.0;
        assert!((t.length() - limit).abs() < 1e-15);
        assert!(t.x < 0.0);
    }
}
