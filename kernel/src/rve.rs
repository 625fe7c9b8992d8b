//! The cell driven by a host: counted runs of steps (how far a run got when a step fails)
//! and the transactional strain increment of a representative volume (RVE) under a
//! continuum (FEM) host. Both check up front what every step checks first
//! ([`ShearCell::check_time_step`]).
//!
//! Sign conventions. What a host imposes is plain kinematics, **tension positive**: the
//! velocity gradient `L_ij = ∂v_i/∂x_j` (1/s) and the displacement-gradient increment
//! `Δh_ij = ∂(Δu_i)/∂x_j` (dimensionless; for a symmetric small-strain increment it is the
//! strain increment). What the cell measures is soil mechanics, **compression positive**:
//! [`Measurement::stress`] and [`Measurement::strain_rate`]. A host in the
//! compression-positive convention negates its strain increment before passing it in.

use crate::cell::ShearCell;
use crate::error::{Error, Result};
use crate::measure::Measurement;
use crate::parallel::ParallelFor;
use crate::storage::Storage;
use core::fmt;
use glam::DMat3;

/// A run of steps stopped by a failure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepsError {
    /// What stopped the run.
    pub error: Error,
    /// Steps completed before it (0 when the run was refused before its first step).
    pub done: usize,
    /// Steps asked for.
    pub requested: usize,
}

impl fmt::Display for StepsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} (after {} of {} steps)",
            self.error, self.done, self.requested
        )
    }
}

impl core::error::Error for StepsError {}

/// Why [`ShearCell::apply_strain_increment`] failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IncrementError {
    /// Refused before anything changed: a bad argument, a time step that cannot be taken, a
    /// scratch buffer too small for the rollback snapshot.
    Refused(Error),
    /// Failed after the rollback snapshot was taken (imposing the gradient, a step or the
    /// measurement); the cell was restored to its state before the call.
    RolledBack {
        /// What failed.
        error: Error,
        /// Steps completed before the failure (all undone).
        done: usize,
        /// Steps asked for.
        requested: usize,
    },
    /// Failed, and restoring the rollback snapshot failed too, so the state is undefined.
    /// Not reachable unless the kernel has a bug (the snapshot was written by this cell).
    RollbackFailed {
        /// What failed first.
        error: Error,
        /// Why the rollback failed.
        rollback: Error,
    },
}

impl IncrementError {
    /// The error that stopped the increment.
    pub fn error(&self) -> Error {
        match *self {
            IncrementError::Refused(error)
            | IncrementError::RolledBack { error, .. }
            | IncrementError::RollbackFailed { error, .. } => error,
        }
    }
}

impl fmt::Display for IncrementError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IncrementError::Refused(e) => write!(f, "{e}"),
            IncrementError::RolledBack {
                error,
                done,
                requested,
            } => write!(
                f,
                "{error} (after {done} of {requested} steps; the cell was restored to its \
                 state before the call)"
            ),
            IncrementError::RollbackFailed { error, rollback } => write!(
                f,
                "{error}; restoring the state before the call failed too ({rollback})"
            ),
        }
    }
}

impl core::error::Error for IncrementError {}

impl<S: Storage> ShearCell<S> {
    /// Advance `count` steps on `pool` ([`crate::Serial`] for the serial step; any pool
    /// gives the serial bits), counting them. Refused before the first step when
    /// [`ShearCell::check_time_step`] fails; a failure during a step (non-finite state, a
    /// full neighbour list) leaves the state reached at detection, and the error says how
    /// many steps were completed.
    pub fn run_steps(
        &mut self,
        count: usize,
        pool: &dyn ParallelFor,
    ) -> core::result::Result<(), StepsError> {
        self.run_steps_with(count, pool, |_| Ok(()))
    }

    /// [`ShearCell::run_steps`] with `before` called before each step (a protocol's
    /// update); its failure stops the run like a step's.
    pub(crate) fn run_steps_with(
        &mut self,
        count: usize,
        pool: &dyn ParallelFor,
        mut before: impl FnMut(&mut Self) -> Result<()>,
    ) -> core::result::Result<(), StepsError> {
        let stop = |error, done| StepsError {
            error,
            done,
            requested: count,
        };
        self.check_time_step().map_err(|e| stop(e, 0))?;
        for done in 0..count {
            before(self)
                .and_then(|()| self.step_parallel(pool))
                .map_err(|e| stop(e, done))?;
        }
        Ok(())
    }

    /// One increment of a continuum host, all or nothing: impose the velocity gradient
    /// `L = Δh / (steps · time_step)` (1/s; each entry divided by the product) with
    /// [`ShearCell::impose_velocity_gradient`] (`affine` as there), take `steps` steps on
    /// `pool`, and return [`ShearCell::measure_cell`], the whole sample's stress over the
    /// cell volume (Pa, **compression positive**).
    ///
    /// `dh` is the displacement-gradient increment over the increment, `dh_ij = ∂(Δu_i)/∂x_j`,
    /// dimensionless, **tension positive**; its x column other than `dh_xx` must be zero
    /// (walls normal to y and z cannot impose `∂v_y/∂x`, `∂v_z/∂x`). The gradient stays
    /// imposed afterwards (the next increment replaces it).
    ///
    /// `scratch` holds the rollback snapshot: at least [`ShearCell::snapshot_size`] bytes
    /// (it grows with the contacts, so size it just before the call). Nothing allocates.
    ///
    /// # Errors
    /// [`IncrementError::Refused`], with the cell unchanged, for a non-finite `dh`, 0 steps,
    /// a time step that cannot be taken ([`ShearCell::check_time_step`]), a gradient that
    /// overflows, or a short `scratch`. Any later failure is [`IncrementError::RolledBack`]:
    /// the cell is back in its state before the call, bit for bit.
    pub fn apply_strain_increment(
        &mut self,
        dh: DMat3,
        steps: usize,
        affine: bool,
        scratch: &mut [u8],
        pool: &dyn ParallelFor,
    ) -> core::result::Result<Measurement, IncrementError> {
        if !dh.is_finite() {
            return Err(IncrementError::Refused(Error::NotFinite(
                "displacement-gradient increment dh",
            )));
        }
        if steps == 0 {
            return Err(IncrementError::Refused(Error::OutOfRange(
                "steps (at least 1)",
            )));
        }
        self.check_time_step().map_err(IncrementError::Refused)?;
        let duration = steps as f64 * self.time_step();
        let l = DMat3::from_cols(
            dh.x_axis / duration,
            dh.y_axis / duration,
            dh.z_axis / duration,
        );
        if !l.is_finite() {
            return Err(IncrementError::Refused(Error::NotFinite(
                "the velocity gradient dh / (steps * time_step)",
            )));
        }
        let size = self
            .write_snapshot(scratch)
            .map_err(IncrementError::Refused)?;
        let mut done = 0;
        let run = self.increment(l, affine, steps, pool, &mut done);
        run.map_err(|error| match self.restore_snapshot(&scratch[..size]) {
            Ok(_) => IncrementError::RolledBack {
                error,
                done,
                requested: steps,
            },
            Err(rollback) => IncrementError::RollbackFailed { error, rollback },
        })
    }

    /// The part of an increment that a failure rolls back; `done` counts the steps taken.
    fn increment(
        &mut self,
        l: DMat3,
        affine: bool,
        steps: usize,
        pool: &dyn ParallelFor,
        done: &mut usize,
    ) -> Result<Measurement> {
        self.impose_velocity_gradient(l, affine)?;
        while *done < steps {
            self.step_parallel(pool)?;
            *done += 1;
        }
        self.measure_cell()
    }
}
