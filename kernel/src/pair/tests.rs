//! The per-pair functions against the cell's own step, bit for bit: a cell steps; the same
//! step is replayed pair by pair through [`super`] from the state before it, and every
//! history and every particle's accumulated force and torque must have the same bits.
//!
//! The replay builds the bodies' force-time state with the integrator's own half kick and
//! drift, then walks the lists in the cell's serial order (pair blocks in slot order, sphere
//! pairs before polyhedron pairs; then wall contacts by particle chunk). If a change to the
//! cell's contact path (per-step frames, cached features, a new sphere fast path) changes a
//! single bit of a per-pair result, these tests fail: the per-pair functions, which hosts
//! such as the LAMMPS pair style call, would then no longer be the cell's law.

use super::*;
use crate::blocks::{self, COLOURS};
use crate::cell::{CellDef, ShearCell};
use crate::integrate;
use crate::parallel::PARTICLE_CHUNK;
use crate::particle::{PolyhedronDef, SphereDef, Wrench};
use crate::storage::{Capacity, Heap};
use crate::{Buffers, law::NormalDamping};
use std::vec::Vec;

/// A small linear congruential generator: the tests' only randomness.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn signed(&mut self) -> f64 {
        2.0 * self.next() - 1.0
    }
    fn vec(&mut self, scale: f64) -> DVec3 {
        DVec3::new(self.signed(), self.signed(), self.signed()) * scale
    }
}

/// A cell of `nx × ny × nz` particles on a jittered lattice tight enough that most of them
/// touch, moving at random, the top wall sliding. With `mix`, every third particle is a
/// tetrahedron and every third an octahedron.
fn lattice_cell(law: ContactLaw, mix: bool, seed: u64) -> ShearCell<Heap> {
    let (nx, ny, nz) = (6usize, 5usize, 5usize);
    let spacing = 2.3e-3;
    let def = CellDef {
        length_x: nx as f64 * spacing,
        length_y: ny as f64 * spacing + 0.1e-3,
        bottom_z: 0.0,
        top_z: nz as f64 * spacing + 0.1e-3,
        law,
        skin: 0.4e-3,
        ..CellDef::default()
    };
    let n = nx * ny * nz;
    let mut capacity = Capacity::spheres(n);
    if mix {
        capacity.shape_pairs = 16 * n;
        capacity.shapes = 2;
    }
    let mut cell = ShearCell::new(&def, Buffers::allocate(&capacity)).unwrap();
    let shapes = if mix {
        let t = ConvexPolyhedron::tetrahedron(1.5e-3, 0.25e-3).unwrap();
        let o = ConvexPolyhedron::octahedron(1.3e-3, 0.25e-3).unwrap();
        Some((cell.add_shape(t).unwrap(), cell.add_shape(o).unwrap()))
    } else {
        None
    };
    let mut rng = Lcg(seed);
    for k in 0..n {
        let (ix, iy, iz) = (k % nx, (k / nx) % ny, k / (nx * ny));
        let centre = DVec3::new(
            (ix as f64 + 0.5) * spacing,
            (iy as f64 + 0.5) * spacing + 0.05e-3,
            (iz as f64 + 0.5) * spacing + 0.05e-3,
        ) + rng.vec(0.03e-3);
        let velocity = rng.vec(0.02);
        let angular_velocity = rng.vec(20.0);
        match (shapes, k % 3) {
            (Some((t, o)), kind @ (1 | 2)) => {
                let axis = rng.vec(1.0).normalize();
                let orientation = DQuat::from_axis_angle(axis, 3.0 * rng.next());
                let def = PolyhedronDef {
                    shape: if kind == 1 { t } else { o },
                    position: centre,
                    orientation,
                    velocity,
                    angular_velocity,
                    ..PolyhedronDef::default()
                };
                cell.add_polyhedron(&def).unwrap();
            }
            _ => {
                let def = SphereDef {
                    position: centre,
                    radius: 1.12e-3 + 0.06e-3 * rng.next(),
                    velocity,
                    angular_velocity,
                    ..SphereDef::default()
                };
                cell.add_sphere(&def).unwrap();
            }
        }
    }
    cell.set_wall_velocity(WallId::Top, DVec3::new(0.05, 0.0, 0.0))
        .unwrap();
    cell
}

/// Everything of the cell a step reads, copied before it.
struct Before {
    bodies: Vec<Body>,
    props: Vec<BodyProps>,
    orientations: Vec<DQuat>,
    wrenches: Vec<Wrench>,
    sphere_pairs: Vec<SpherePair>,
    rolling: Vec<RollingState>,
    shape_pairs: Vec<crate::neighbour::ShapePair>,
    sphere_walls: Vec<SphereWallContact>,
    shape_walls: Vec<crate::neighbour::ShapeWallContact>,
}

fn before(cell: &ShearCell<Heap>) -> Before {
    let (st, b) = (&cell.state, &cell.buf);
    let n = st.n;
    Before {
        bodies: b.bodies[..n].to_vec(),
        props: b.props[..n].to_vec(),
        orientations: b.orientations[..n].to_vec(),
        wrenches: b.wrenches[..n].to_vec(),
        sphere_pairs: b.sphere_pairs[..st.n_sphere_pairs].to_vec(),
        rolling: b.rolling[..st.n_sphere_pairs].to_vec(),
        shape_pairs: b.shape_pairs[..st.n_shape_pairs].to_vec(),
        sphere_walls: b.sphere_walls[..st.n_sphere_walls].to_vec(),
        shape_walls: b.shape_walls[..st.n_shape_walls].to_vec(),
    }
}

fn pair_body(b: &Body, p: &BodyProps, q: DQuat, x_offset: f64) -> PairBody {
    PairBody {
        position: DVec3::new(b.position.x + x_offset, b.position.y, b.position.z),
        orientation: q,
        velocity: b.velocity,
        angular_velocity: b.angular_velocity,
        half_velocity: b.half_velocity,
        half_angular_velocity: b.half_angular_velocity,
        radius: b.radius,
        mass: p.mass,
        inertia: p.inertia,
    }
}

fn pair_wall(cell: &ShearCell<Heap>, w: u32) -> PairWall {
    let id = WallId::from_index(w as usize).unwrap();
    let wall = cell.wall(id);
    PairWall {
        plane: wall.plane,
        velocity: wall.velocity,
        half_velocity: wall.half_velocity,
        wall: id,
    }
}

fn same(a: DVec3, b: DVec3) -> bool {
    a.to_array()
        .iter()
        .zip(b.to_array())
        .all(|(x, y)| x.to_bits() == y.to_bits())
}

fn shape_of<'a>(cell: &'a ShearCell<Heap>, p: &BodyProps) -> Option<&'a ConvexPolyhedron> {
    (p.shape != SPHERE).then(|| cell.shape(p.shape).unwrap())
}

/// Step `cell` once and replay the step pair by pair; returns how many contacts the replay
/// compared (all, and those with a polyhedron), or `None` when the step rebuilt the lists
/// (the replay needs the same lists).
fn replay_one_step(cell: &mut ShearCell<Heap>) -> Option<(usize, usize)> {
    let old = before(cell);
    cell.step().unwrap();
    if cell.diagnostics().rebuilt {
        return None;
    }
    let (dt, lx, gravity) = (cell.time_step(), cell.length_x(), cell.gravity());
    let params = PairParams::new(cell.law(), dt, cell.manifold_mode(), true).unwrap();
    // The bodies at force time, by the integrator's own first half kick and drift.
    let mut bodies = old.bodies.clone();
    let mut orientations = old.orientations.clone();
    let reference = old.bodies.iter().map(|b| b.position).collect::<Vec<_>>();
    if cell.polyhedra() > 0 {
        integrate::kick_drift_mixed(
            &mut bodies,
            &old.props,
            &mut orientations,
            &old.wrenches,
            &reference,
            integrate::Travel {
                sums: &mut std::vec![0.0; old.bodies.len()],
                stretch: 0.0,
            },
            dt,
            gravity,
        );
    } else {
        integrate::kick_drift_spheres(
            crate::vector::VectorUnits::Scalar,
            &mut bodies,
            &old.props,
            &mut old.wrenches.clone(),
            &reference,
            dt,
            gravity,
        );
    }
    let body =
        |i: usize, image: f64| pair_body(&bodies[i], &old.props[i], orientations[i], image * lx);
    let mut wrenches = std::vec![Wrench::default(); bodies.len()];
    let (mut compared, mut shape_contacts) = (0usize, 0usize);
    let (st, buf) = (&cell.state, &cell.buf);
    let slots = st.blocks.colour_slots(COLOURS - 1).end;
    for slot in 0..slots {
        for k in blocks::slot_range(&buf.sphere_block_end, slot) {
            let e = &old.sphere_pairs[k];
            let (i, j) = (e.i as usize, e.j as usize);
            let mut h = SphereHistory {
                tangential: e.tangential,
                rolling_torque: old.rolling[k].torque,
                touching: e.touching != 0,
            };
            let f = sphere_sphere(&params, &body(i, 0.0), &body(j, e.image), &mut h, true);
            let after = &buf.sphere_pairs[k];
            assert!(
                same(h.tangential, after.tangential)
                    && same(h.rolling_torque, buf.rolling[k].torque)
                    && h.touching == (after.touching != 0),
                "sphere pair ({i}, {j}): per-pair history {h:?} differs from the cell's \
                 {after:?} / {:?}",
                buf.rolling[k]
            );
            if let Some(f) = f {
                compared += 1;
                wrenches[i].force += f.force;
                wrenches[j].force -= f.force;
                wrenches[i].torque += f.torque_a;
                wrenches[j].torque += f.torque_b;
            }
        }
        for k in blocks::slot_range(&buf.shape_block_end, slot) {
            let e = &old.shape_pairs[k];
            let (i, j) = (e.i as usize, e.j as usize);
            let mut h = ShapeHistory {
                cache: e.cache,
                sphere_cache: e.sphere_cache,
                points: e.points,
                history: e.history,
                rolling_torque: e.rolling.torque,
            };
            let (sa, sb) = (shape_of(cell, &old.props[i]), shape_of(cell, &old.props[j]));
            let f = shape_pair(
                &params,
                &body(i, 0.0),
                sa,
                &body(j, e.image),
                sb,
                &mut h,
                true,
            );
            let after = &buf.shape_pairs[k];
            if buf.travel[i] + buf.travel[j] < e.gap_threshold {
                // The cell skipped the pair (its gap certificate held): the per-pair contact
                // must find it apart, and the cell's entry must be as it was.
                assert!(
                    f.is_none() && h.points == 0,
                    "polyhedron pair ({i}, {j}): skipped by the cell as certified apart, \
                     but the per-pair contact touches: {h:?}"
                );
                assert!(
                    after.cache == e.cache
                        && after.sphere_cache == e.sphere_cache
                        && after.points == e.points
                        && after.history == e.history,
                    "polyhedron pair ({i}, {j}): a skipped entry changed"
                );
                continue;
            }
            assert!(
                h.cache == after.cache
                    && h.sphere_cache == after.sphere_cache
                    && h.points == after.points
                    && h.history == after.history
                    && same(h.rolling_torque, after.rolling.torque),
                "polyhedron pair ({i}, {j}): the per-pair contact (pose-based geometry, \
                 pair::shape_pair) no longer gives the cell's history: {h:?} vs {after:?}"
            );
            if let Some(f) = f {
                compared += 1;
                shape_contacts += 1;
                wrenches[i].force += f.force;
                wrenches[j].force -= f.force;
                wrenches[i].torque += f.torque_a;
                wrenches[j].torque += f.torque_b;
            }
        }
    }
    // Wall contacts by particle chunk: sphere contacts, then polyhedron contacts.
    let n = bodies.len();
    for chunk in 0..n.div_ceil(PARTICLE_CHUNK) {
        let range = chunk * PARTICLE_CHUNK..((chunk + 1) * PARTICLE_CHUNK).min(n);
        for (k, e) in old.sphere_walls.iter().enumerate() {
            let i = e.particle as usize;
            if !range.contains(&i) {
                continue;
            }
            let mut h = SphereHistory {
                tangential: e.tangential,
                rolling_torque: e.rolling.torque,
                touching: e.touching != 0,
            };
            let f = sphere_wall(
                &params,
                &body(i, 0.0),
                &pair_wall(cell, e.wall),
                &mut h,
                true,
            );
            let after = &buf.sphere_walls[k];
            assert!(
                same(h.tangential, after.tangential)
                    && same(h.rolling_torque, after.rolling.torque)
                    && h.touching == (after.touching != 0),
                "sphere {i} on wall {}: {h:?} vs {after:?}",
                e.wall
            );
            if let Some(f) = f {
                compared += 1;
                wrenches[i].force += f.force;
                wrenches[i].torque += f.torque_a;
            }
        }
        for (k, e) in old.shape_walls.iter().enumerate() {
            let i = e.particle as usize;
            if !range.contains(&i) {
                continue;
            }
            let mut h = ShapeHistory {
                points: e.points,
                history: e.history,
                rolling_torque: e.rolling.torque,
                ..ShapeHistory::default()
            };
            let shape = shape_of(cell, &old.props[i]).unwrap();
            let wall = pair_wall(cell, e.wall);
            let f = shape_wall(&params, &body(i, 0.0), shape, &wall, &mut h, true);
            let after = &buf.shape_walls[k];
            assert!(
                h.points == after.points
                    && h.history == after.history
                    && same(h.rolling_torque, after.rolling.torque),
                "polyhedron {i} on wall {}: {h:?} vs {after:?}",
                e.wall
            );
            if let Some(f) = f {
                compared += 1;
                shape_contacts += 1;
                wrenches[i].force += f.force;
                wrenches[i].torque += f.torque_a;
            }
        }
    }
    for (i, (mine, cells)) in wrenches.iter().zip(&buf.wrenches[..n]).enumerate() {
        assert!(
            same(mine.force, cells.force) && same(mine.torque, cells.torque),
            "particle {i}: per-pair forces sum to {mine:?}, the cell's step to {cells:?}"
        );
    }
    Some((compared, shape_contacts))
}

/// Run `cell` a while, then replay `steps` steps that did not rebuild the lists; returns
/// the contacts compared (all, and those with a polyhedron).
fn check_against_cell(mut cell: ShearCell<Heap>, steps: usize) -> (usize, usize) {
    cell.step_n(40).unwrap();
    let (mut done, mut contacts, mut tries) = (0, (0, 0), 0);
    while done < steps {
        tries += 1;
        assert!(tries < 10 * steps, "the lists rebuild at almost every step");
        if let Some(c) = replay_one_step(&mut cell) {
            done += 1;
            contacts = (contacts.0 + c.0, contacts.1 + c.1);
        }
    }
    contacts
}

#[test]
fn sphere_pairs_and_walls_are_the_cells_bits() {
    let (all, _) = check_against_cell(lattice_cell(ContactLaw::PAPER, false, 7), 6);
    assert!(all > 6 * 100, "only {all} contacts compared");
}

#[test]
fn the_peer_scene_law_is_the_cells_bits() {
    let (all, _) = check_against_cell(lattice_cell(ContactLaw::PEER_SCENE, false, 11), 4);
    assert!(all > 4 * 100, "only {all} contacts compared");
}

#[test]
fn polyhedron_pairs_and_walls_are_the_cells_bits() {
    let (all, shapes) = check_against_cell(lattice_cell(ContactLaw::PAPER, true, 5), 6);
    std::eprintln!("compared {all} contacts, {shapes} with a polyhedron");
    assert!(
        shapes > 6 * 50,
        "only {shapes} polyhedron contacts of {all} compared"
    );
}

#[test]
fn single_point_manifolds_are_the_cells_bits() {
    let mut cell = lattice_cell(ContactLaw::PAPER, true, 9);
    cell.set_manifold_mode(ManifoldMode::SinglePoint);
    let (all, shapes) = check_against_cell(cell, 3);
    assert!(
        shapes > 3 * 50,
        "only {shapes} polyhedron contacts of {all} compared"
    );
}

fn two_spheres(gap: f64, approach: f64) -> (PairBody, PairBody) {
    let m = 2600.0 * crate::shape::sphere::volume(1e-3);
    let mut a = PairBody::sphere(DVec3::new(2e-3 + gap, 0.0, 0.0), 1e-3, m, 0.4 * m * 1e-6);
    let b = PairBody::sphere(DVec3::ZERO, 1e-3, m, 0.4 * m * 1e-6);
    a.velocity = DVec3::new(-approach, 0.01, 0.0);
    a.half_velocity = a.velocity;
    (a, b)
}

#[test]
fn evaluating_without_advancing_leaves_the_history() {
    let params = PairParams::new(&ContactLaw::PAPER, 1e-6, ManifoldMode::MultiPoint, true).unwrap();
    let (a, b) = two_spheres(-1e-5, 0.1);
    let mut h = SphereHistory::default();
    let first = sphere_sphere(&params, &a, &b, &mut h, true).unwrap();
    assert!(h.touching && h.tangential.y > 0.0);
    let kept = h;
    let again = sphere_sphere(&params, &a, &b, &mut h, false).unwrap();
    assert_eq!(h, kept);
    assert!(first.force.x > 0.0 && again.force.x > 0.0);
    // Apart: an advancing call erases the history.
    let (far, b) = two_spheres(1e-4, 0.1);
    assert!(sphere_sphere(&params, &far, &b, &mut h, true).is_none());
    assert_eq!(h, SphereHistory::default());
}

#[test]
fn without_corrections_a_sphere_contact_is_the_plain_spring_dashpot() {
    let law = ContactLaw::PEER_SCENE;
    let dt = 6e-5;
    let plain = PairParams::new(&law, dt, ManifoldMode::MultiPoint, false).unwrap();
    let corrected = PairParams::new(&law, dt, ManifoldMode::MultiPoint, true).unwrap();
    // A first touch: the corrected law scales the dashpot, the plain one does not.
    let (a, b) = two_spheres(-1e-6, 0.05);
    let (mut h1, mut h2) = (SphereHistory::default(), SphereHistory::default());
    let f_plain = sphere_sphere(&plain, &a, &b, &mut h1, true).unwrap();
    let f_corr = sphere_sphere(&corrected, &a, &b, &mut h2, true).unwrap();
    let m = a.mass * 0.5;
    let NormalDamping::Rate(gamma) = law.damping else {
        unreachable!()
    };
    let expected = law.normal_stiffness * 1e-6 + m * gamma * 0.05;
    assert!(
        (f_plain.force.x - expected).abs() < 1e-12 * expected,
        "{f_plain:?}"
    );
    assert!(f_corr.force.x != f_plain.force.x);
    // Just released: the plain law exerts nothing, the corrected one a dashpot tail.
    let (mut a, b) = two_spheres(1e-7, -0.05);
    a.half_velocity = a.velocity;
    let (mut h1, mut h2) = (
        SphereHistory {
            touching: true,
            ..h1
        },
        SphereHistory {
            touching: true,
            ..h2
        },
    );
    assert!(sphere_sphere(&plain, &a, &b, &mut h1, true).is_none());
    assert!(sphere_sphere(&corrected, &a, &b, &mut h2, true).is_some());
    assert_eq!(h1, SphereHistory::default());
}

#[test]
fn shape_history_bytes_round_trip_and_any_bytes_are_safe() {
    let cell = lattice_cell(ContactLaw::PAPER, true, 3);
    let mut cell = cell;
    cell.step_n(30).unwrap();
    let e = cell.buf.shape_pairs[..cell.state.n_shape_pairs]
        .iter()
        .find(|p| p.points > 1)
        .expect("a multi-point contact");
    let h = ShapeHistory {
        cache: e.cache,
        sphere_cache: e.sphere_cache,
        points: e.points,
        history: e.history,
        rolling_torque: e.rolling.torque,
    };
    assert_eq!(ShapeHistory::from_bytes(&h.to_bytes()), h);
    let mut rng = Lcg(1);
    let params = PairParams::new(&ContactLaw::PAPER, 1e-6, ManifoldMode::MultiPoint, true).unwrap();
    let t = ConvexPolyhedron::tetrahedron(1.0e-3, 0.25e-3).unwrap();
    let m = t.mass(2600.0);
    let a = PairBody {
        orientation: DQuat::IDENTITY,
        inertia: t.principal_inertia(2600.0),
        ..PairBody::sphere(DVec3::ZERO, 0.0, m, 0.0)
    };
    let b = PairBody {
        position: DVec3::new(1.0e-3, 0.2e-3, 0.1e-3),
        ..a
    };
    for _ in 0..200 {
        let mut bytes = [0u8; ShapeHistory::BYTES];
        for x in bytes.iter_mut() {
            *x = (rng.next() * 256.0) as u8;
        }
        let mut h = ShapeHistory::from_bytes(&bytes);
        assert!(h.points() <= MAX_MANIFOLD_POINTS);
        let _ = shape_pair(&params, &a, Some(&t), &b, Some(&t), &mut h, true);
        assert!(h.points() <= MAX_MANIFOLD_POINTS);
    }
}

#[test]
fn params_refuse_a_bad_law_or_time_step() {
    let mode = ManifoldMode::MultiPoint;
    assert!(PairParams::new(&ContactLaw::PAPER, 0.0, mode, true).is_err());
    assert!(PairParams::new(&ContactLaw::PAPER, f64::NAN, mode, true).is_err());
    let bad = ContactLaw {
        friction: -1.0,
        ..ContactLaw::PAPER
    };
    assert!(PairParams::new(&bad, 1e-6, mode, true).is_err());
}
