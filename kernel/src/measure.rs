//! Measurements of a shear cell (the paper's eqs. 1–3 and the wall stresses). They read the
//! state and never change it; an unmeasured step pays nothing for them.
//!
//! **Sign convention: compression positive** (soil mechanics), for stresses and strain rates.
//! Principal directions are angles in the `x–z` plane, in degrees from `+x` towards `+z`.

use crate::cell::ShearCell;
use crate::contact::{MAX_MANIFOLD_POINTS, Manifold};
use crate::error::{Error, Result, positive};
use crate::fabric::{Fabric, FabricSum};
use crate::forces::{self, LoopParams};
use crate::math::{self, entry, outer};
use crate::neighbour::{self, RollingState};
use crate::storage::Storage;
use crate::wall::WallId;
use glam::{DMat3, DVec3};

/// A spherical measurement region.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Region {
    /// Centre, m (`x` is taken modulo the periodic length).
    pub center: DVec3,
    /// Radius, m.
    pub radius: f64,
}

impl Region {
    /// Volume, m³.
    pub fn volume(&self) -> f64 {
        crate::shape::sphere::volume(self.radius)
    }
}

/// Everything the paper reads off a shear cell at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Simulated time, s.
    pub time: f64,
    /// Stress tensor of the region (eqs. 2a–2b), Pa, compression positive. Its entry
    /// `(i, j)` is `−(1/V) Σ_k Σ_c (x_c − x_k)_i f_j`.
    pub stress: DMat3,
    /// Strain-rate tensor of the region (eq. 3, symmetric part of the least-squares
    /// velocity gradient), 1/s, compression positive; `None` when the region holds too few
    /// particles, or too flat a set, for the fit to be well conditioned.
    pub strain_rate: Option<DMat3>,
    /// Particles whose centre lies in the region.
    pub particles_in_region: usize,
    /// Solid volume of the particles whose centre lies in the region over its volume.
    pub solid_fraction_region: f64,
    /// Solid volume of all particles over the cell volume `L_x L_y (z_top − z_bottom)`.
    pub solid_fraction_cell: f64,
    /// Major principal stress direction in the `x–z` plane, degrees from `x`, in `[0, 180)`.
    pub angle_stress_deg: Option<f64>,
    /// Major principal strain-rate direction in the `x–z` plane, degrees from `x`.
    pub angle_strain_rate_deg: Option<f64>,
    /// Mean stress `tr(σ)/3`, Pa.
    pub mean_stress: f64,
    /// `σxx / σzz`.
    pub ratio_xx_zz: f64,
    /// `σyy / σzz`.
    pub ratio_yy_zz: f64,
    /// `σxz / σzz`.
    pub ratio_xz_zz: f64,
    /// Inertial number `I = γ̇ d √(ρ_s / p)` (eq. 1 read with the particle density) with the
    /// nominal shear rate of the walls, the mean volume-equivalent diameter, the solid
    /// density and the region's mean stress; NaN without particles or compressive stress.
    pub inertial_number: f64,
    /// Inertial number `I = γ̇ d √(ρ_b / p)` with eq. 1's bulk density `ρ_b = η ρ_s` (`η` the
    /// region's solid fraction), otherwise as [`Measurement::inertial_number`]
    /// (`= inertial_number · √η`).
    pub inertial_number_bulk: f64,
    /// Nominal shear rate `|v_top,x − v_bottom,x| / gap`, 1/s.
    pub shear_rate: f64,
    /// Normal stress on the top wall (force of the particles / wall area), Pa.
    pub wall_sigma_top: f64,
    /// Normal stress on the bottom wall, Pa.
    pub wall_sigma_bottom: f64,
    /// Shear stress on the top wall, Pa, with the sign of `σxz`.
    pub wall_tau_top: f64,
    /// Shear stress on the bottom wall, Pa, with the sign of `σxz`.
    pub wall_tau_bottom: f64,
    /// Particle–particle contacts per particle, each contact counted on both particles.
    pub contacts_per_particle: f64,
    /// Mean overlap of particle–particle contacts over the mean diameter of the pair.
    pub mean_overlap_ratio: f64,
    /// Largest overlap of a particle–particle contact over the mean diameter of the pair.
    pub max_overlap_ratio: f64,
    /// Translational plus rotational kinetic energy, J.
    pub kinetic_energy: f64,
    /// Gap between the bottom and top walls, m.
    pub gap: f64,
    /// Fabric of the particle–particle contacts with at least one particle centre in the
    /// region (a polyhedral pair is one contact, oriented along its overlap-weighted mean
    /// normal; each of its points adds its own normal force).
    pub fabric: Fabric,
}

impl Measurement {
    /// Entry `(row, col)` of the stress tensor, Pa (0 = x, 1 = y, 2 = z).
    pub fn stress_entry(&self, row: usize, col: usize) -> f64 {
        entry(&self.stress, row, col)
    }
}

/// Accumulated polyhedral contributions of a measurement.
struct ShapeAccumulator {
    moment: DMat3,
    fabric: FabricSum,
    contacts: usize,
    overlap_sum: f64,
    overlap_max: f64,
}

/// Reciprocal condition number below which the least-squares strain rate is refused.
pub const MIN_STRAIN_RATE_CONDITION: f64 = 1e-6;

/// Strain-rate fit from positions relative to the region centre and velocities: returns the
/// velocity gradient `L` minimising `Σ |v_k − v̄ − L (x_k − x̄)|²` (eq. 3), or `None` when
/// ill-conditioned (fewer than 4 particles, or nearly coplanar ones).
pub fn fit_velocity_gradient(
    points: impl Iterator<Item = (DVec3, DVec3)> + Clone,
) -> Option<DMat3> {
    let mut count = 0usize;
    let mut sx = DVec3::ZERO;
    let mut sv = DVec3::ZERO;
    for (x, v) in points.clone() {
        count += 1;
        sx += x;
        sv += v;
    }
    if count < 4 {
        return None;
    }
    let mx = sx / count as f64;
    let mv = sv / count as f64;
    let mut a = DMat3::ZERO;
    let mut b = DMat3::ZERO;
    for (x, v) in points {
        let dx = x - mx;
        let dv = v - mv;
        a += outer(dv, dx);
        b += outer(dx, dx);
    }
    if math::inverse_condition(&b) < MIN_STRAIN_RATE_CONDITION {
        return None;
    }
    let l = a * b.inverse();
    if l.is_finite() { Some(l) } else { None }
}

impl<S: Storage> ShearCell<S> {
    /// The paper's measurement region: a sphere at the centre of the cell whose diameter is
    /// `fraction` (0.8 in the paper) of the smallest cell dimension.
    pub fn central_region(&self, fraction: f64) -> Result<Region> {
        positive(fraction, "region fraction")?;
        let h = self.gap();
        let dim = self.length_x().min(self.length_y()).min(h);
        Ok(Region {
            center: DVec3::new(
                0.5 * self.length_x(),
                0.5 * self.length_y(),
                0.5 * (self.bottom_z() + self.top_z()),
            ),
            radius: 0.5 * fraction * dim,
        })
    }

    /// Vector from the region centre to particle `i`'s centre, with `x` by minimum image.
    #[inline]
    fn offset_from(&self, center: DVec3, p: DVec3) -> DVec3 {
        let lx = self.length_x();
        let mut d = p - center;
        d.x -= lx * libm::round(d.x / lx);
        d
    }

    /// Measure the cell over `region`.
    pub fn measure(&self, region: &Region) -> Result<Measurement> {
        positive(region.radius, "region radius")?;
        if !region.center.is_finite() {
            return Err(Error::NotFinite("region centre"));
        }
        self.measure_over(
            region.center,
            region.radius * region.radius,
            region.volume(),
        )
    }

    /// Measure the whole sample: every particle, over the cell volume `L_x L_y gap` (the
    /// stress a representative volume returns to a continuum host).
    pub fn measure_cell(&self) -> Result<Measurement> {
        let center = DVec3::new(
            0.5 * self.length_x(),
            0.5 * self.length_y(),
            0.5 * (self.bottom_z() + self.top_z()),
        );
        self.measure_over(
            center,
            f64::INFINITY,
            self.length_x() * self.length_y() * self.gap(),
        )
    }

    /// Measure over the particles whose centres lie within `sqrt(r2)` of `center`, with
    /// `volume` in eq. 2a.
    fn measure_over(&self, center: DVec3, r2: f64, volume: f64) -> Result<Measurement> {
        let region = Region {
            center,
            radius: libm::sqrt(r2),
        };
        let bodies = self.bodies();
        let props = self.props();
        let inside = |i: usize| {
            self.offset_from(region.center, bodies[i].position)
                .length_squared()
                <= r2
        };

        // Stress (eq. 2): contact forces, re-evaluated from the state without changing it.
        let p = LoopParams::new(&self.state.law, self.time_step(), self.length_x());
        let friction = self.state.law.has_friction();
        let wall_friction = self.state.law.has_wall_friction();
        let rolling = self.state.law.has_rolling();
        let mut moment = DMat3::ZERO;
        let mut fabric = FabricSum::new();
        let mut pair_contacts = 0usize;
        let (mut overlap_sum, mut overlap_max) = (0.0f64, 0.0f64);
        let (pairs, rolls) = self.sphere_pairs();
        for (pair, roll) in pairs.iter().zip(rolls) {
            let (i, j) = (pair.i as usize, pair.j as usize);
            let mut pair_copy = *pair;
            let mut roll_copy: RollingState = *roll;
            let c = forces::with_features!(friction, rolling, |F, R| {
                forces::sphere_pair::<F, R, false>(
                    &mut pair_copy,
                    &mut roll_copy,
                    &bodies[i],
                    &bodies[j],
                    &p,
                )
            });
            let Some(c) = c else { continue };
            pair_contacts += 1;
            let ratio = c.overlap / (bodies[i].radius + bodies[j].radius);
            overlap_sum += ratio;
            overlap_max = overlap_max.max(ratio);
            let (in_i, in_j) = (inside(i), inside(j));
            if !(in_i || in_j) {
                continue;
            }
            fabric.add(c.normal, c.force.dot(c.normal));
            // Contact point midway through the overlap; branch vectors from each centre.
            let arm_i = c.normal * -(bodies[i].radius - 0.5 * c.overlap);
            let arm_j = c.normal * (bodies[j].radius - 0.5 * c.overlap);
            if in_i {
                moment += outer(arm_i, c.force);
            }
            if in_j {
                moment += outer(arm_j, -c.force);
            }
        }
        let walls = self.walls();
        for contact in self.sphere_wall_list() {
            let i = contact.particle as usize;
            if !inside(i) {
                continue;
            }
            let mut copy = *contact;
            let wall = &walls[contact.wall as usize];
            let f = forces::with_features!(wall_friction, rolling, |F, R| {
                forces::sphere_wall::<F, R, false>(&mut copy, &bodies[i], wall, &p)
            });
            if let Some(f) = f {
                moment += outer(f.point - bodies[i].position, f.force);
            }
        }
        if self.polyhedra() > 0 {
            let mut acc = ShapeAccumulator {
                moment,
                fabric,
                contacts: 0,
                overlap_sum: 0.0,
                overlap_max: 0.0,
            };
            forces::with_features!(friction, rolling, |F, R| {
                if wall_friction {
                    self.shape_contacts::<F, true, R>(&inside, &p, &mut acc)
                } else {
                    self.shape_contacts::<F, false, R>(&inside, &p, &mut acc)
                }
            });
            moment = acc.moment;
            fabric = acc.fabric;
            pair_contacts += acc.contacts;
            overlap_sum += acc.overlap_sum;
            overlap_max = overlap_max.max(acc.overlap_max);
        }
        let stress = moment * (-1.0 / volume);

        // Strain rate (eq. 3) and solid fraction over the region.
        let lx = self.length_x();
        let region_points = (0..bodies.len()).filter(|&i| inside(i)).map(|i| {
            let b = &bodies[i];
            let mut x = b.position;
            x.x = neighbour::wrap_x(x.x, lx);
            (self.offset_from(region.center, x), b.velocity)
        });
        let gradient = fit_velocity_gradient(region_points.clone());
        let strain_rate = gradient.map(|l| math::symmetric_part(l) * -1.0);
        let mut in_region = 0usize;
        let mut solid_in_region = 0.0;
        let mut solid_total = 0.0;
        let mut mass_total = 0.0;
        for (i, pr) in props.iter().enumerate() {
            solid_total += pr.volume;
            mass_total += pr.mass;
            if inside(i) {
                in_region += 1;
                solid_in_region += pr.volume;
            }
        }

        let s = |r: usize, c: usize| entry(&stress, r, c);
        let sym_xz = 0.5 * (s(0, 2) + s(2, 0));
        let angle_stress_deg = math::major_principal_angle_deg(s(0, 0), s(2, 2), sym_xz);
        let angle_strain_rate_deg = strain_rate.and_then(|e| {
            math::major_principal_angle_deg(entry(&e, 0, 0), entry(&e, 2, 2), entry(&e, 0, 2))
        });
        let mean_stress = (s(0, 0) + s(1, 1) + s(2, 2)) / 3.0;

        // Walls: forces of the particles on the walls during the last step.
        let area = self.length_x() * self.length_y();
        let top = self.wall(WallId::Top);
        let bottom = self.wall(WallId::Bottom);
        let wall_sigma_top = top.force.z / area;
        let wall_sigma_bottom = -bottom.force.z / area;
        let wall_tau_top = top.force.x / area;
        let wall_tau_bottom = -bottom.force.x / area;

        let gap = self.gap();
        let shear_rate = libm::fabs(top.velocity.x - bottom.velocity.x) / gap;
        let n = bodies.len();
        let inertial_number = if n > 0 && mean_stress > 0.0 {
            let mean_volume = solid_total / n as f64;
            let d = libm::cbrt(6.0 * mean_volume / core::f64::consts::PI);
            let rho = mass_total / solid_total;
            shear_rate * d * libm::sqrt(rho / mean_stress)
        } else {
            f64::NAN
        };
        let solid_fraction_region = solid_in_region / volume;
        let inertial_number_bulk = inertial_number * libm::sqrt(solid_fraction_region);

        Ok(Measurement {
            time: self.time(),
            stress,
            strain_rate,
            particles_in_region: in_region,
            solid_fraction_region,
            solid_fraction_cell: solid_total / (area * gap),
            angle_stress_deg,
            angle_strain_rate_deg,
            mean_stress,
            ratio_xx_zz: s(0, 0) / s(2, 2),
            ratio_yy_zz: s(1, 1) / s(2, 2),
            ratio_xz_zz: sym_xz / s(2, 2),
            inertial_number,
            inertial_number_bulk,
            shear_rate,
            wall_sigma_top,
            wall_sigma_bottom,
            wall_tau_top,
            wall_tau_bottom,
            contacts_per_particle: if n > 0 {
                2.0 * pair_contacts as f64 / n as f64
            } else {
                0.0
            },
            mean_overlap_ratio: if pair_contacts > 0 {
                overlap_sum / pair_contacts as f64
            } else {
                0.0
            },
            max_overlap_ratio: overlap_max,
            kinetic_energy: self.kinetic_energy(),
            gap,
            fabric: fabric.finish(),
        })
    }

    /// Strain rate of `region` from displacements over an interval (compression positive,
    /// 1/s): the least-squares velocity gradient of eq. 3 fitted to the mean velocities
    /// `(x_now − x_before) / interval` (minimum image in `x`), for particles whose centre is
    /// in the region now. In quasi-static shear the instantaneous velocities are dominated
    /// by non-affine fluctuations; averaging over an output interval shows the imposed
    /// deformation. `before` holds every particle's position `interval` seconds earlier.
    pub fn strain_rate_from_displacements(
        &self,
        region: &Region,
        before: &[DVec3],
        interval: f64,
    ) -> Result<Option<DMat3>> {
        positive(interval, "interval")?;
        positive(region.radius, "region radius")?;
        if before.len() != self.len() {
            return Err(Error::BufferSize {
                what: "previous positions",
                needed: self.len(),
                given: before.len(),
            });
        }
        let lx = self.length_x();
        let r2 = region.radius * region.radius;
        let bodies = self.bodies();
        let points = (0..bodies.len())
            .filter(|&i| {
                self.offset_from(region.center, bodies[i].position)
                    .length_squared()
                    <= r2
            })
            .map(|i| {
                let mut d = bodies[i].position - before[i];
                d.x -= lx * libm::round(d.x / lx);
                (
                    self.offset_from(region.center, bodies[i].position),
                    d / interval,
                )
            });
        Ok(fit_velocity_gradient(points).map(|l| math::symmetric_part(l) * -1.0))
    }

    /// Love-sum contributions of the polyhedral contacts (pairs and walls), re-evaluated
    /// without changing the state.
    fn shape_contacts<const F: bool, const WF: bool, const R: bool>(
        &self,
        inside: &impl Fn(usize) -> bool,
        p: &LoopParams,
        acc: &mut ShapeAccumulator,
    ) {
        let bodies = self.bodies();
        let scene = self.shape_scene();
        let mut manifold = Manifold::new();
        let mut point_forces = [DVec3::ZERO; MAX_MANIFOLD_POINTS];
        for pair in self.shape_pair_list() {
            let (i, j) = (pair.i as usize, pair.j as usize);
            let Some(now) =
                forces::shape_pair_now::<F, R>(pair, &scene, p, &mut manifold, &mut point_forces)
            else {
                continue;
            };
            acc.contacts += 1;
            let total: f64 = manifold.iter().map(|c| c.overlap).sum();
            let ratio = total / (bodies[i].radius + bodies[j].radius);
            acc.overlap_sum += ratio;
            acc.overlap_max = acc.overlap_max.max(ratio);
            let (in_i, in_j) = (inside(i), inside(j));
            if in_i || in_j {
                let mean_normal: DVec3 = manifold
                    .iter()
                    .map(|cp| cp.normal * cp.overlap.max(0.0))
                    .sum();
                acc.fabric.add_orientation(mean_normal);
                for (cp, f) in manifold.iter().zip(&point_forces) {
                    acc.fabric.add_force(cp.normal, f.dot(cp.normal));
                }
            }
            for (cp, f) in manifold.iter().zip(&point_forces) {
                if in_i {
                    acc.moment += outer(cp.position - now.a.center, *f);
                }
                if in_j {
                    acc.moment += outer(cp.position - now.b.center, -*f);
                }
            }
        }
        let walls = self.walls();
        for c in self.shape_wall_list() {
            let i = c.particle as usize;
            if !inside(i) {
                continue;
            }
            if let Some(now) = forces::shape_wall_now::<WF, R>(
                c,
                &scene,
                walls,
                p,
                &mut manifold,
                &mut point_forces,
            ) {
                for (cp, f) in manifold.iter().zip(&point_forces) {
                    acc.moment += outer(cp.position - now.a.center, *f);
                }
            }
        }
    }

    /// Elastic energy stored in the contact springs, J: `½ k_n δ²` per contact (for a
    /// polyhedral pair, of its total overlap), `½ k_t w |ξ|²` per tangential spring and
    /// `½ |M_k|² / k_r` per rolling spring. With [`ShearCell::kinetic_energy`] it gives the
    /// energy of a closed assembly, which an undamped frictionless one conserves.
    pub fn elastic_energy(&self) -> f64 {
        let bodies = self.bodies();
        let kn = self.state.law.normal_stiffness;
        let kt = self.state.law.tangential_stiffness();
        let lx = self.length_x();
        let mut e = 0.0;
        let (pairs, rolls) = self.sphere_pairs();
        for (p, r) in pairs.iter().zip(rolls) {
            let (bi, bj) = (&bodies[p.i as usize], &bodies[p.j as usize]);
            let mut d = bi.position - bj.position;
            d.x -= p.image * lx;
            let overlap = bi.radius + bj.radius - d.length();
            if overlap > 0.0 {
                e += 0.5 * kn * overlap * overlap + 0.5 * kt * p.tangential.length_squared();
                if r.stiffness > 0.0 {
                    e += 0.5 * r.torque.length_squared() / r.stiffness;
                }
            }
        }
        let walls = self.walls();
        for c in self.sphere_wall_list() {
            let b = &bodies[c.particle as usize];
            let overlap = b.radius - walls[c.wall as usize].plane.signed_distance(b.position);
            if overlap > 0.0 {
                e += 0.5 * kn * overlap * overlap + 0.5 * kt * c.tangential.length_squared();
                if c.rolling.stiffness > 0.0 {
                    e += 0.5 * c.rolling.torque.length_squared() / c.rolling.stiffness;
                }
            }
        }
        let p = LoopParams::new(&self.state.law, self.time_step(), lx);
        let props = self.props();
        let q = self.orientations();
        let mut manifold = Manifold::new();
        for pair in self.shape_pair_list() {
            let mut copy = *pair;
            let (i, j) = (pair.i as usize, pair.j as usize);
            forces::shape_pair_manifold(
                &mut copy,
                &bodies[i],
                &bodies[j],
                props[i].shape,
                props[j].shape,
                q[i],
                q[j],
                self.shapes(),
                self.manifold_mode(),
                p.lx,
                &mut manifold,
            );
            let total: f64 = manifold.iter().map(|c| c.overlap.max(0.0)).sum();
            e += 0.5 * kn * total * total;
        }
        e
    }

    /// Translational plus rotational kinetic energy of all particles, J.
    pub fn kinetic_energy(&self) -> f64 {
        let mut e = 0.0;
        for ((b, p), q) in self
            .bodies()
            .iter()
            .zip(self.props())
            .zip(self.orientations())
        {
            let w_body = q.conjugate() * b.angular_velocity;
            e += 0.5 * p.mass * b.velocity.length_squared()
                + 0.5 * (p.inertia * w_body * w_body).element_sum();
        }
        e
    }

    /// Particle–particle contacts in the current state (pairs overlapping now; a polyhedral
    /// pair counts once whatever the number of its contact points).
    pub fn contact_count(&self) -> usize {
        self.sphere_contact_count()
            + self
                .shape_pair_list()
                .iter()
                .filter(|p| p.points > 0)
                .count()
    }

    fn sphere_contact_count(&self) -> usize {
        let (pairs, _) = self.sphere_pairs();
        let bodies = self.bodies();
        pairs
            .iter()
            .filter(|p| {
                let (bi, bj) = (&bodies[p.i as usize], &bodies[p.j as usize]);
                let mut d = bi.position - bj.position;
                d.x -= p.image * self.length_x();
                let reach = bi.radius + bj.radius;
                d.length_squared() < reach * reach
            })
            .count()
    }
}
