//! One step of the cell: the pipeline of phases, written once.
//!
//! walls' half kick and drift → particles' half kick and drift (by particle chunk) → the
//! neighbour check and, when needed, the build ([`super::rebuild`]) → contact forces (pair
//! blocks one colour at a time, then the wall contacts by particle chunk) → particles' second
//! half kick (by particle chunk) → walls' second half kick.
//!
//! Every phase is a set of work items run through a [`Schedule`]: the serial step runs them
//! in order on the calling thread, the parallel step on the host's threads. Items of one phase
//! touch disjoint particles (particle chunks, or blocks of one colour: see [`crate::blocks`]),
//! and their results are folded in item order, so any number of threads gives the serial
//! bits.

use super::{ChunkStats, ShearCell, StepDiagnostics};
use crate::blocks::{self, COLOURS};
use crate::error::{Error, Result};
use crate::forces::{ForceScene, LoopParams, LoopStats, ShapeScene, SharedWrenches};
use crate::integrate;
use crate::parallel::{self, PARTICLE_CHUNK, ParallelFor, Schedule, SharedSlice};
use crate::particle::Wrench;
use crate::storage::Storage;
use crate::wall::{WALL_COUNT, WallControl};
use glam::DVec3;

impl<S: Storage> ShearCell<S> {
    /// Advance `count` steps.
    pub fn step_n(&mut self, count: usize) -> Result<()> {
        for _ in 0..count {
            self.step()?;
        }
        Ok(())
    }

    /// Advance one time step on the calling thread.
    ///
    /// Refused before anything changes when the time step is above the stable limit. A
    /// failure detected during the step (non-finite state, a full neighbour list) is
    /// reported with the state as it was at detection.
    pub fn step(&mut self) -> Result<()> {
        self.step_scheduled(&mut Schedule::Serial)
    }

    /// Advance one time step using the host's threads (see [`crate::parallel`]). The result
    /// is bit-identical to [`ShearCell::step`] whatever the number of threads. A one-thread
    /// pool, or a cell without parallel buffers (e.g. [`super::FixedBuffers`]), steps on the
    /// calling thread.
    pub fn step_parallel(&mut self, pool: &dyn ParallelFor) -> Result<()> {
        // The result slots are moved out for the step (a pointer move, no allocation) so that
        // the schedule can hold them while the phases borrow the rest of the cell.
        match (pool.threads() > 1)
            .then(|| self.buf.parallel.take())
            .flatten()
        {
            Some(mut par) => {
                let result = self.step_scheduled(&mut Schedule::Pool {
                    pool,
                    slots: &mut par.chunk_stats,
                });
                self.buf.parallel = Some(par);
                result
            }
            None => self.step(),
        }
    }

    /// Advance `count` steps with the host's threads.
    pub fn step_n_parallel(&mut self, count: usize, pool: &dyn ParallelFor) -> Result<()> {
        for _ in 0..count {
            self.step_parallel(pool)?;
        }
        Ok(())
    }

    /// Refuse a step before anything changes: the time step is unset or above the stable
    /// limit.
    pub fn check_time_step(&self) -> Result<()> {
        let dt = self.state.dt;
        if dt.is_nan() || dt <= 0.0 {
            return Err(Error::TimeStepNotSet);
        }
        let limit = self.stable_time_step();
        if dt > limit {
            return Err(Error::UnstableTimeStep {
                requested: dt,
                limit,
            });
        }
        Ok(())
    }

    /// Refuse a step before anything changes when it could take an overlap beyond
    /// [`ShearCell::admissible_overlap`]. The most the step can add to any overlap (its
    /// growth) is twice the largest motion of a particle point, plus the walls' normal motion
    /// and the change of the periodic length. A step is refused when its growth alone
    /// exceeds the limit, or when the deepest overlap is deepening (it grew over the last
    /// step) and the step could take it past the limit. Overlaps the host created, or a
    /// deepest overlap that is decreasing, may relax from beyond the limit.
    fn check_overlap_growth(&mut self) -> Result<()> {
        let n = self.state.n;
        let st = &self.state;
        let motion = match self.next_motion {
            Some(m) => m,
            None => {
                let b = &self.buf;
                integrate::motion_bound(
                    &b.bodies[..n],
                    &b.props[..n],
                    &b.orientations[..n],
                    &b.wrenches[..n],
                    st.dt,
                    st.gravity,
                )
            }
        };
        self.next_motion = Some(motion);
        let dt = st.dt;
        let (walls, stretch) = match st.imposed_gradient {
            None => {
                let mut walls = 0.0f64;
                for w in st.walls.iter().filter(|w| w.enabled) {
                    let normal = w.plane.normal;
                    let accel = match w.control {
                        WallControl::Load { mass, load } => (load + w.force.dot(normal)) / mass,
                        WallControl::Kinematic => 0.0,
                    };
                    let speed = (w.velocity.dot(normal) + 0.5 * accel * dt).abs();
                    walls = if speed * dt > walls || speed.is_nan() {
                        speed * dt
                    } else {
                        walls
                    };
                }
                (walls, 0.0)
            }
            Some(l) => {
                // The walls move at the gradient's velocity of their centres (as the step
                // sets them), the periodic length at its rate.
                let (half_h, half_y) = (0.5 * self.gap(), 0.5 * self.length_y());
                let centres = [
                    DVec3::new(0.0, 0.0, -half_h),
                    DVec3::new(0.0, 0.0, half_h),
                    DVec3::new(0.0, -half_y, 0.0),
                    DVec3::new(0.0, half_y, 0.0),
                ];
                let mut walls = 0.0f64;
                for (w, d) in st.walls.iter().zip(centres) {
                    if w.enabled {
                        let speed = (l * d).dot(w.plane.normal).abs();
                        walls = if speed * dt > walls || speed.is_nan() {
                            speed * dt
                        } else {
                            walls
                        };
                    }
                }
                (walls, st.lx * libm::expm1(libm::fabs(l.col(0).x) * dt))
            }
        };
        // The deepest overlap of the last step, and whether it deepened since the step
        // before (both known only for overlaps that steps produced: after creation, a
        // restore or an edit, overlaps given by the host may relax).
        let current = st.last.max_overlap_ratio * st.min_radius;
        let deepening = self.steps_since_change >= 2 && current > self.overlap_before;
        self.overlap_before = current;
        let limit = self.admissible_overlap();
        let growth = 2.0 * motion + walls + stretch;
        // NaN (a non-finite motion) refuses.
        let within = |x: f64| x <= limit;
        let too_far = !within(growth);
        if (too_far || (deepening && !within(current + growth))) && n > 0 {
            return Err(Error::NumericalInstability(
                "the step could take an overlap past the admissible limit (particles or walls \
                 move too far in one step: lower the time step, or the forces or velocities)",
            ));
        }
        Ok(())
    }

    /// Forget what the last steps said about motion and overlaps: the host changed the
    /// state (particles, velocities, gravity, time step, a restore).
    pub(crate) fn motion_changed(&mut self) {
        self.next_motion = None;
        self.steps_since_change = 0;
    }

    /// The step pipeline.
    fn step_scheduled(&mut self, schedule: &mut Schedule<'_>) -> Result<()> {
        self.check_time_step()?;
        self.check_overlap_growth()?;
        let dt = self.state.dt;
        let lx_before = self.state.lx;
        if let Some(l) = self.state.imposed_gradient {
            self.apply_gradient_to_walls();
            // The periodic length stretches at L_xx (exponential over the step).
            self.state.lx *= libm::exp(l.col(0).x * dt);
        }
        self.walls_half_kick_and_drift(dt);
        self.follow_walls();
        let stretch = libm::fabs(self.state.lx - lx_before);
        let max_disp = libm::sqrt(self.kick_drift(schedule, stretch));
        let mut wall_drift = 0.0f64;
        for (w, o) in self
            .state
            .walls
            .iter()
            .zip(&self.state.wall_offsets_at_build)
        {
            wall_drift = wall_drift.max(libm::fabs(w.plane.offset - o));
        }
        // A changing periodic length moves the images like a wall.
        wall_drift = wall_drift.max(libm::fabs(self.state.lx - self.state.lx_at_build));
        let skin = self.state.skin;
        let rebuilt =
            !self.state.lists_valid || 2.0 * max_disp > skin || max_disp + wall_drift > skin;
        if rebuilt {
            self.rebuild_scheduled(schedule)?;
        }
        let (pair_stats, wall_stats, on_walls) = self.compute_forces(schedule);
        for (w, f) in self.state.walls.iter_mut().zip(on_walls) {
            w.force = f;
        }
        self.transfer_bound_forces();
        let (finite_state, next_motion) = self.kick(schedule);
        self.next_motion = Some(next_motion);
        self.walls_half_kick(dt);
        self.steps_since_change = self.steps_since_change.saturating_add(1);
        self.state.time += dt;
        self.state.steps += 1;
        self.state.last = StepDiagnostics {
            pair_contacts: pair_stats.contacts,
            wall_contacts: wall_stats.contacts,
            max_overlap_ratio: pair_stats.max_overlap.max(wall_stats.max_overlap)
                / self.state.min_radius,
            rebuilt,
        };
        if !finite_state {
            return Err(Error::NumericalInstability(
                "a particle velocity became non-finite",
            ));
        }

        for w in &self.state.walls {
            if !(w.plane.offset.is_finite() && w.velocity.is_finite()) {
                return Err(Error::NumericalInstability(
                    "a wall state became non-finite",
                ));
            }
        }
        Ok(())
    }

    /// First half kick and drift of every particle, by particle chunk, clearing the
    /// accumulators for this step's forces; the largest squared displacement since the last
    /// neighbour build. With polyhedra, each particle's running motion sum grows by how far
    /// any point of it moved, plus `stretch` (the change of the periodic length, which moves
    /// a pair's image by at most that).
    fn kick_drift(&mut self, schedule: &mut Schedule<'_>, stretch: f64) -> f64 {
        let n = self.state.n;
        let (dt, g) = (self.state.dt, self.state.gravity);
        let mixed = self.state.n_polyhedra > 0;
        let units = self.vector_units;
        let b = &mut self.buf;
        let bodies = SharedSlice::new(&mut b.bodies[..n]);
        let orientations = SharedSlice::new(&mut b.orientations[..n]);
        let wrenches = SharedSlice::new(&mut b.wrenches[..n]);
        let travel = SharedSlice::new(&mut b.travel[..n]);
        let (props, reference) = (&b.props[..n], &b.reference_positions[..n]);
        let mut max = 0.0f64;
        schedule.run(
            parallel::chunks(n, PARTICLE_CHUNK),
            &|k| {
                let r = parallel::chunk_range(k, n, PARTICLE_CHUNK);
                // SAFETY: chunk ranges are disjoint.
                let (bodies, wrenches) =
                    unsafe { (bodies.range(r.clone()), wrenches.range(r.clone())) };
                let (props, reference) = (&props[r.clone()], &reference[r.clone()]);
                let max = if mixed {
                    // SAFETY: as above.
                    let (q, travel) = unsafe { (orientations.range(r.clone()), travel.range(r)) };
                    let moved = integrate::Travel {
                        sums: travel,
                        stretch,
                    };
                    let max = integrate::kick_drift_mixed(
                        bodies, props, q, wrenches, reference, moved, dt, g,
                    );
                    // The accumulators are read; clear them for this step's forces.
                    wrenches.fill(Wrench::default());
                    max
                } else {
                    // Clears each accumulator once read.
                    integrate::kick_drift_spheres(units, bodies, props, wrenches, reference, dt, g)
                };
                ChunkStats {
                    max,
                    ..ChunkStats::default()
                }
            },
            |s| max = max.max(s.max),
        );
        max
    }

    /// Second half kick of every particle, by particle chunk; whether every velocity stayed
    /// finite, and how far a particle point can move in the next step.
    fn kick(&mut self, schedule: &mut Schedule<'_>) -> (bool, f64) {
        let n = self.state.n;
        let (dt, g) = (self.state.dt, self.state.gravity);
        let mixed = self.state.n_polyhedra > 0;
        let units = self.vector_units;
        let b = &mut self.buf;
        let bodies = SharedSlice::new(&mut b.bodies[..n]);
        let (props, wrenches, q) = (&b.props[..n], &b.wrenches[..n], &b.orientations[..n]);
        let mut finite = true;
        let mut motion = 0.0f64;
        schedule.run(
            parallel::chunks(n, PARTICLE_CHUNK),
            &|k| {
                let r = parallel::chunk_range(k, n, PARTICLE_CHUNK);
                // SAFETY: chunk ranges are disjoint.
                let bodies = unsafe { bodies.range(r.clone()) };
                let (props, wrenches) = (&props[r.clone()], &wrenches[r.clone()]);
                let (ok, motion) = if mixed {
                    integrate::kick_mixed(bodies, props, &q[r], wrenches, dt, g)
                } else {
                    integrate::kick_spheres(units, bodies, props, wrenches, dt, g)
                };
                ChunkStats {
                    contacts: usize::from(!ok),
                    max: motion,
                    ..ChunkStats::default()
                }
            },
            |s| {
                finite &= s.contacts == 0;
                motion = if s.max > motion || s.max.is_nan() {
                    s.max
                } else {
                    motion
                };
            },
        );
        (finite, motion)
    }

    /// The force phase: one colour of blocks at a time, the blocks of a colour as concurrent
    /// items (they touch disjoint particles), then the wall contacts by particle chunk. Every
    /// particle receives its forces in the same order whatever the schedule.
    fn compute_forces(
        &mut self,
        schedule: &mut Schedule<'_>,
    ) -> (LoopStats, LoopStats, [DVec3; WALL_COUNT]) {
        let st = &self.state;
        let (n, layout) = (st.n, st.blocks);
        let b = &mut self.buf;
        let scene = ForceScene {
            shapes: ShapeScene {
                bodies: &b.bodies[..n],
                props: &b.props[..n],
                orientations: &b.orientations[..n],
                shapes: &b.shapes,
                mode: st.manifold,
                travel: &b.travel[..n],
            },
            walls: &st.walls,
            p: LoopParams::new(&st.law, st.dt, st.lx),
            friction: st.law.has_friction(),
            wall_friction: st.law.has_wall_friction(),
            rolling: st.law.has_rolling(),
            polyhedra: st.n_polyhedra > 0,
            units: self.vector_units,
        };
        let wrenches = &mut b.wrenches[..n];
        let (sphere_ends, shape_ends) = (&b.sphere_block_end[..], &b.shape_block_end[..]);
        let sphere_pairs = SharedSlice::new(&mut b.sphere_pairs[..st.n_sphere_pairs]);
        let rolling = SharedSlice::new(&mut b.rolling[..st.n_sphere_pairs]);
        let shape_pairs = SharedSlice::new(&mut b.shape_pairs[..st.n_shape_pairs]);
        let sphere_walls = &mut b.sphere_walls[..st.n_sphere_walls];
        let shape_walls = &mut b.shape_walls[..st.n_shape_walls];
        // SAFETY: during this phase the accumulators are reached only through `sink`, and
        // concurrent items touch disjoint particles: the blocks of one colour have disjoint
        // footprints (see `crate::blocks`), particle chunks are disjoint.
        let sink = unsafe { SharedWrenches::new(wrenches) };
        let mut pair_stats = LoopStats::default();
        for colour in 0..COLOURS {
            let slots = layout.colour_slots(colour);
            if slots.is_empty() {
                continue;
            }
            schedule.run(
                slots.len(),
                &|t| {
                    let slot = slots.start + t;
                    let rs = blocks::slot_range(sphere_ends, slot);
                    let rq = blocks::slot_range(shape_ends, slot);
                    // SAFETY: slots are disjoint ranges of the lists.
                    let (pairs, roll, shapes) = unsafe {
                        (
                            sphere_pairs.range(rs.clone()),
                            rolling.range(rs),
                            shape_pairs.range(rq),
                        )
                    };
                    let mut sink = sink;
                    let s = scene.pair_block(pairs, roll, shapes, &mut sink);
                    ChunkStats {
                        contacts: s.contacts,
                        max: s.max_overlap,
                        ..ChunkStats::default()
                    }
                },
                |s| {
                    pair_stats.contacts += s.contacts;
                    pair_stats.max_overlap = pair_stats.max_overlap.max(s.max);
                },
            );
        }
        // Wall contacts by particle chunk: the lists are sorted by particle and each chunk's
        // start was recorded at the neighbour build.
        let chunks = parallel::chunks(n, PARTICLE_CHUNK);
        let (starts, ends) = (
            &b.wall_chunk_starts[..chunks],
            [st.n_sphere_walls, st.n_shape_walls],
        );
        let spans = |k: usize| {
            let end = |l: usize| starts.get(k + 1).map_or(ends[l], |s| s[l] as usize);
            (starts[k][0] as usize..end(0), starts[k][1] as usize..end(1))
        };
        let sphere_walls = SharedSlice::new(sphere_walls);
        let shape_walls = SharedSlice::new(shape_walls);
        let mut wall_stats = LoopStats::default();
        let mut on_walls = [DVec3::ZERO; WALL_COUNT];
        schedule.run(
            chunks,
            &|k| {
                let (rw, rq) = spans(k);
                // SAFETY: chunks own disjoint particle ranges, hence disjoint ranges of the
                // lists (sorted by particle).
                let (list, shapes) = unsafe { (sphere_walls.range(rw), shape_walls.range(rq)) };
                let mut sink = sink;
                let (on, s) = scene.wall_chunk(list, shapes, &mut sink);
                ChunkStats {
                    contacts: s.contacts,
                    max: s.max_overlap,
                    wall_force: on,
                    ..ChunkStats::default()
                }
            },
            |s| {
                wall_stats.contacts += s.contacts;
                wall_stats.max_overlap = wall_stats.max_overlap.max(s.max);
                for (w, f) in on_walls.iter_mut().zip(s.wall_force) {
                    *w += f;
                }
            },
        );
        (pair_stats, wall_stats, on_walls)
    }

    /// First half kick and drift of the walls; `velocity` becomes the end-of-step prediction.
    fn walls_half_kick_and_drift(&mut self, dt: f64) {
        for w in &mut self.state.walls {
            let n = w.plane.normal;
            let dv = match w.control {
                WallControl::Load { mass, load } => n * ((load + w.force.dot(n)) / mass * 0.5 * dt),
                WallControl::Kinematic => DVec3::ZERO,
            };
            w.half_velocity = w.velocity + dv;
            w.velocity = w.half_velocity + dv;
            w.plane.offset += w.half_velocity.dot(n) * dt;
            w.displacement += (w.half_velocity - n * w.half_velocity.dot(n)) * dt;
        }
    }

    /// Second half kick of the walls with the forces of this step.
    fn walls_half_kick(&mut self, dt: f64) {
        for w in &mut self.state.walls {
            if let WallControl::Load { mass, load } = w.control {
                let n = w.plane.normal;
                let accel = (load + w.force.dot(n)) / mass;
                w.velocity = w.half_velocity + n * (accel * 0.5 * dt);
            }
            w.half_velocity = w.velocity;
        }
    }
}
