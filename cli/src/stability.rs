//! How far a cell's time step is from the stability limit of its contact network as it is.
//!
//! Every current contact point is linearised into springs on the six degrees of freedom of
//! each body it touches: a normal spring `k_n w` and two tangential springs `k_t w` (`w` the
//! point's share of its pair's overlap, 1 for a sphere pair), acting at the contact point, so
//! that the lever arms `r × d` of vertex contacts count as they are. The highest angular
//! frequency `ω_max` of the undamped assembly `M ẍ = −K x` (power iteration on
//! `M^-1/2 K M^-1/2`, with the smallest principal moment of each body, which can only raise
//! `ω`) bounds the velocity-Verlet step: stable for `dt ω_max / 2 < 1` (damping lowers the
//! limit slightly; rolling springs, 2.25 μ_r² R_r² k_n, are negligible at the paper's μ_r and
//! left out). Also the shortest per-contact oscillation `π √(m_eff / k)` with
//! `1/m_eff = Σ 1/m + |r × d|² / I`: the kernel's a-priori contact time counts the full bounding
//! radius as the lever arm of every polyhedron contact; this is the same with the arms the
//! contacts actually have.

use glam::DVec3;
use shearcell_kernel::{Contact, ContactPartner, Heap, ShearCell};
use std::collections::HashMap;

/// The stability margin of a cell's contact network.
#[derive(Clone, Copy, Debug)]
pub struct NetworkStability {
    /// Contact points evaluated.
    pub contact_points: usize,
    /// Highest angular frequency of the linearised network, rad/s (0 without contacts).
    pub omega_max: f64,
    /// `dt ω_max / 2`: the fraction of the velocity-Verlet stability limit the time step uses.
    pub limit_fraction: f64,
    /// Shortest per-contact oscillation `π √(m_eff / k)` with the actual lever arms, s.
    pub shortest_contact_time: f64,
}

/// One spring of the linearised network: stiffness (N/m) and its mass-scaled Jacobian rows on
/// body `a` and, for a particle pair, body `b`.
struct Spring {
    k: f64,
    a: (usize, [f64; 6]),
    b: Option<(usize, [f64; 6])>,
}

/// The stability margin of `cell` now (power iteration with `iterations` steps; a few hundred
/// converge for the samples here).
pub fn network_stability(cell: &ShearCell<Heap>, iterations: usize) -> NetworkStability {
    let law = *cell.law();
    let (kn, kt) = (law.normal_stiffness, law.tangential_stiffness());
    let (bodies, props, lx) = (cell.bodies(), cell.props(), cell.length_x());
    let mut contacts: Vec<Contact> = Vec::new();
    cell.for_each_contact(|c| contacts.push(*c));
    let partner = |c: &Contact| match c.partner {
        ContactPartner::Particle(j) => Some(j),
        ContactPartner::Wall(_) => None,
    };
    let key = |c: &Contact| (c.particle, partner(c), format!("{:?}", c.partner));
    let mut totals: HashMap<_, f64> = HashMap::new();
    for c in &contacts {
        *totals.entry(key(c)).or_insert(0.0) += c.overlap.max(0.0);
    }
    // Lever arm from body i's centre to p (the nearest periodic image).
    let arm = |i: usize, p: DVec3| {
        let mut r = p - bodies[i].position;
        r.x -= lx * (r.x / lx).round();
        r
    };
    let jacobian = |i: usize, d: DVec3, p: DVec3, sign: f64| {
        let rot = arm(i, p).cross(d);
        let sm = sign / props[i].mass.sqrt();
        let si = sign / props[i].inertia.min_element().sqrt();
        [
            d.x * sm,
            d.y * sm,
            d.z * sm,
            rot.x * si,
            rot.y * si,
            rot.z * si,
        ]
    };
    let inv_mass = |i: usize, d: DVec3, p: DVec3| {
        props[i].inv_mass + arm(i, p).cross(d).length_squared() / props[i].inertia.min_element()
    };
    let mut springs = Vec::new();
    let mut shortest = f64::INFINITY;
    for c in &contacts {
        let total = totals[&key(c)];
        let w = if total > 0.0 {
            c.overlap.max(0.0) / total
        } else {
            0.0
        };
        let t1 = c.normal.any_orthonormal_vector();
        let t2 = c.normal.cross(t1);
        for (d, k) in [(c.normal, kn), (t1, kt), (t2, kt)] {
            let j = partner(c);
            let im = inv_mass(c.particle, d, c.point) + j.map_or(0.0, |j| inv_mass(j, d, c.point));
            if k > 0.0 {
                shortest = shortest.min(std::f64::consts::PI * (1.0 / (im * k)).sqrt());
            }
            springs.push(Spring {
                k: k * w,
                a: (c.particle, jacobian(c.particle, d, c.point, 1.0)),
                b: j.map(|j| (j, jacobian(j, d, c.point, -1.0))),
            });
        }
    }
    let dofs = 6 * bodies.len();
    // A fixed start (no randomness: the same cell gives the same figure).
    let mut y: Vec<f64> = (0..dofs)
        .map(|k| ((k * 7919) % 1013) as f64 / 1013.0 - 0.5)
        .collect();
    let mut lambda = 0.0f64;
    for _ in 0..iterations {
        let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm.is_nan() || norm <= 0.0 {
            break;
        }
        y.iter_mut().for_each(|v| *v /= norm);
        let mut z = vec![0.0f64; dofs];
        for s in &springs {
            let dot = |(i, j): &(usize, [f64; 6])| (0..6).map(|q| j[q] * y[6 * i + q]).sum::<f64>();
            let stretch = dot(&s.a) + s.b.as_ref().map_or(0.0, dot);
            for (i, j) in std::iter::once(&s.a).chain(s.b.as_ref()) {
                for q in 0..6 {
                    z[6 * i + q] += s.k * stretch * j[q];
                }
            }
        }
        lambda = z.iter().zip(&y).map(|(a, b)| a * b).sum();
        y = z;
    }
    let omega_max = lambda.max(0.0).sqrt();
    NetworkStability {
        contact_points: contacts.len(),
        omega_max,
        limit_fraction: cell.time_step() * omega_max / 2.0,
        shortest_contact_time: shortest,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shearcell_kernel::{CellDef, ContactLaw, SphereDef};

    /// Two equal spheres pressed together along `axis`, mid-cell, no gravity or walls in reach.
    fn pair(axis: DVec3) -> ShearCell<Heap> {
        let def = CellDef {
            length_x: 0.05,
            length_y: 0.05,
            bottom_z: 0.0,
            top_z: 0.05,
            law: ContactLaw::PAPER,
            ..Default::default()
        };
        let cap = shearcell_kernel::Capacity::spheres(2);
        let mut cell = ShearCell::new(&def, shearcell_kernel::Buffers::allocate(&cap)).unwrap();
        let r = SphereDef::default().radius;
        let centre = DVec3::splat(0.025);
        for s in [-1.0, 1.0] {
            cell.add_sphere(&SphereDef {
                position: centre + axis * (s * 0.99 * r),
                ..SphereDef::default()
            })
            .unwrap();
        }
        cell.step().unwrap();
        cell
    }

    #[test]
    fn a_sphere_pair_oscillates_at_the_two_body_frequency() {
        // Normal mode of two equal masses on one spring: ω² = 2 k / m. The tangential mode
        // with rolling (k_t = 2/7 k_n, I = 0.4 m R², arm 0.99 R to the contact point) is just
        // below it: 2 k_t (1/m + (0.99 R)²/I) = 0.986 × 2 k_n / m (hence many iterations).
        for axis in [DVec3::X, DVec3::new(1.0, 2.0, -0.5).normalize()] {
            let cell = pair(axis);
            let s = network_stability(&cell, 4000);
            assert_eq!(s.contact_points, 1);
            let m = cell.props()[0].mass;
            let k = cell.law().normal_stiffness;
            let exact = (2.0 * k / m).sqrt();
            assert!(
                (s.omega_max / exact - 1.0).abs() < 1e-9,
                "{} vs {exact}",
                s.omega_max
            );
            let tc = std::f64::consts::PI * (0.5 * m / k).sqrt();
            assert!((s.shortest_contact_time / tc - 1.0).abs() < 1e-9);
            assert!((s.shortest_contact_time / cell.contact_time() - 1.0).abs() < 1e-9);
            assert!((s.limit_fraction - cell.time_step() * exact / 2.0).abs() < 1e-12);
        }
    }

    #[test]
    fn a_cell_without_contacts_has_no_frequency() {
        let mut cell = pair(DVec3::X);
        cell.set_position(1, DVec3::new(0.04, 0.025, 0.025))
            .unwrap();
        cell.step().unwrap();
        let s = network_stability(&cell, 50);
        assert_eq!(s.contact_points, 0);
        assert_eq!(s.omega_max, 0.0);
        assert!(s.shortest_contact_time.is_infinite());
    }
}
