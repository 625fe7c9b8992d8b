//! Errors reported by the kernel. Every fallible call returns one of these and leaves the
//! state it was given unchanged unless the variant says otherwise.

use core::fmt;

/// What went wrong. The `&'static str` fields name the offending input or buffer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// A value was NaN or infinite.
    NotFinite(&'static str),
    /// A value was outside its admissible range (negative size, zero mass, friction < 0, ...).
    OutOfRange(&'static str),
    /// A fixed-capacity store is full.
    CapacityExceeded(&'static str),
    /// The requested time step exceeds the stable limit (both in seconds).
    UnstableTimeStep {
        /// The time step that was asked for, s.
        requested: f64,
        /// The largest accepted time step for the current particles and stiffness, s.
        limit: f64,
    },
    /// No time step is set (an empty cell with the automatic time step, which is chosen when
    /// particles are added): nothing can step.
    TimeStepNotSet,
    /// The state went non-finite or overlaps grew past the admissible limit during a step.
    /// The state is the one reached when the problem was detected.
    NumericalInstability(&'static str),
    /// A shape definition is degenerate (coplanar points, too few vertices, zero volume...).
    DegenerateShape(&'static str),
    /// A measurement cannot be formed (for example an empty or ill-conditioned region).
    IllConditioned(&'static str),
    /// A caller buffer is too small or of the wrong size.
    BufferSize {
        /// What the buffer was for.
        what: &'static str,
        /// Elements (or bytes) needed.
        needed: usize,
        /// Elements (or bytes) given.
        given: usize,
    },
    /// A particle or object index does not exist.
    NoSuchObject(&'static str),
    /// A snapshot buffer is not a valid snapshot of a cell of this layout.
    BadSnapshot(&'static str),
    /// The operation is not valid in the current state (e.g. adding particles after stepping
    /// started in a way that would invalidate the neighbour list).
    InvalidState(&'static str),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NotFinite(what) => write!(f, "{what} is NaN or infinite"),
            Error::OutOfRange(what) => write!(f, "{what} is out of range"),
            Error::CapacityExceeded(what) => write!(f, "capacity exceeded: {what}"),
            Error::UnstableTimeStep { requested, limit } => write!(
                f,
                "time step {requested:e} s exceeds the stable limit {limit:e} s"
            ),
            Error::TimeStepNotSet => write!(
                f,
                "no time step is set (add particles for the automatic one, or set one)"
            ),
            Error::NumericalInstability(what) => write!(f, "numerical instability: {what}"),
            Error::DegenerateShape(what) => write!(f, "degenerate shape: {what}"),
            Error::IllConditioned(what) => write!(f, "ill-conditioned: {what}"),
            Error::BufferSize {
                what,
                needed,
                given,
            } => write!(f, "buffer for {what} holds {given}, needs {needed}"),
            Error::NoSuchObject(what) => write!(f, "no such object: {what}"),
            Error::BadSnapshot(what) => write!(f, "bad snapshot: {what}"),
            Error::InvalidState(what) => write!(f, "invalid state: {what}"),
        }
    }
}

impl core::error::Error for Error {}

/// Result alias used across the kernel.
pub type Result<T> = core::result::Result<T, Error>;

/// Check that `x` is finite, naming it in the error.
#[inline]
pub fn finite(x: f64, what: &'static str) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::NotFinite(what))
    }
}

/// Check that `x` is finite and strictly positive.
#[inline]
pub fn positive(x: f64, what: &'static str) -> Result<f64> {
    finite(x, what)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(Error::OutOfRange(what))
    }
}

/// Check that `x` is finite and not negative.
#[inline]
pub fn non_negative(x: f64, what: &'static str) -> Result<f64> {
    finite(x, what)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(Error::OutOfRange(what))
    }
}

/// Check that every component of `v` is finite.
#[inline]
pub fn finite_vec(v: glam::DVec3, what: &'static str) -> Result<glam::DVec3> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::NotFinite(what))
    }
}
