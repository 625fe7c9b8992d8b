//! Status codes, their static text, and the mapping from kernel errors.

use core::ffi::c_char;
use shearcell_kernel::Error;

/// Result of every call but shearcell_status_string: 0 is success, every other value a failure.
///
/// After a failed call the state is unchanged (except where a function documents otherwise:
/// a step that fails part-way through a run of steps), and `shearcell_cell_last_error`
/// gives a readable message.
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ShearcellStatus {
    /// Success.
    Ok = 0,
    /// A required pointer argument was NULL.
    NullPointer = 1,
    /// A pointer argument was not aligned for its type.
    Misaligned = 2,
    /// A floating-point argument (or a field of a definition struct) was NaN or infinite.
    NotFinite = 3,
    /// A value was out of range: a negative size, a bad count, enum value or flag.
    ///
    /// A zero or oversize count, an unknown wall/scenario/enum value, a flag other than 0 or 1.
    OutOfRange = 4,
    /// A fixed-capacity store of the cell is full (particles, pairs, wall contacts, bins).
    CapacityExceeded = 5,
    /// The time step exceeds the stable limit, or no time step is set (an empty cell).
    UnstableTimeStep = 6,
    /// The state became non-finite or overlaps grew past the admissible limit during a step.
    NumericalInstability = 7,
    /// A shape definition is degenerate (reserved for polyhedra).
    DegenerateShape = 8,
    /// A measurement cannot be formed (empty or ill-conditioned region).
    IllConditioned = 9,
    /// A caller buffer is too small; the count/size argument now holds what is needed.
    BufferTooSmall = 10,
    /// A caller buffer has the wrong size (it must match exactly, e.g. one entry per particle).
    WrongBufferSize = 11,
    /// A particle (or other object) index does not exist.
    NoSuchObject = 12,
    /// A snapshot buffer is not a valid snapshot for this cell.
    BadSnapshot = 13,
    /// The call is not valid in the current state (e.g. a protocol step without a protocol).
    InvalidState = 14,
    /// Memory for the requested capacity could not be allocated.
    OutOfMemory = 15,
    /// Another thread is using this handle right now (a handle serves one thread at a time).
    Busy = 16,
    /// An earlier call on this handle panicked; the handle can only be destroyed.
    Poisoned = 17,
    /// A panic inside the library was caught at the boundary. The handle, if any, is now poisoned.
    Panic = 18,
}

impl ShearcellStatus {
    /// Every status, in value order.
    pub(crate) const ALL: [ShearcellStatus; 19] = [
        ShearcellStatus::Ok,
        ShearcellStatus::NullPointer,
        ShearcellStatus::Misaligned,
        ShearcellStatus::NotFinite,
        ShearcellStatus::OutOfRange,
        ShearcellStatus::CapacityExceeded,
        ShearcellStatus::UnstableTimeStep,
        ShearcellStatus::NumericalInstability,
        ShearcellStatus::DegenerateShape,
        ShearcellStatus::IllConditioned,
        ShearcellStatus::BufferTooSmall,
        ShearcellStatus::WrongBufferSize,
        ShearcellStatus::NoSuchObject,
        ShearcellStatus::BadSnapshot,
        ShearcellStatus::InvalidState,
        ShearcellStatus::OutOfMemory,
        ShearcellStatus::Busy,
        ShearcellStatus::Poisoned,
        ShearcellStatus::Panic,
    ];

    /// The status with this value, if any.
    pub fn from_i32(value: i32) -> Option<ShearcellStatus> {
        usize::try_from(value)
            .ok()
            .and_then(|i| Self::ALL.get(i).copied())
    }

    /// Static, NUL-terminated description.
    pub(crate) fn text(self) -> &'static [u8] {
        match self {
            ShearcellStatus::Ok => b"SHEARCELL_STATUS_OK: success\0",
            ShearcellStatus::NullPointer => {
                b"SHEARCELL_STATUS_NULL_POINTER: a required pointer argument was NULL\0"
            }
            ShearcellStatus::Misaligned => {
                b"SHEARCELL_STATUS_MISALIGNED: a pointer argument was not aligned for its type\0"
            }
            ShearcellStatus::NotFinite => {
                b"SHEARCELL_STATUS_NOT_FINITE: a floating-point value was NaN or infinite\0"
            }
            ShearcellStatus::OutOfRange => {
                b"SHEARCELL_STATUS_OUT_OF_RANGE: a value was outside its admissible range\0"
            }
            ShearcellStatus::CapacityExceeded => {
                b"SHEARCELL_STATUS_CAPACITY_EXCEEDED: a fixed-capacity store is full\0"
            }
            ShearcellStatus::UnstableTimeStep => {
                b"SHEARCELL_STATUS_UNSTABLE_TIME_STEP: the time step exceeds the stable limit \
                  or is not set\0"
            }
            ShearcellStatus::NumericalInstability => {
                b"SHEARCELL_STATUS_NUMERICAL_INSTABILITY: the state became non-finite or \
                  overlaps grew too large during a step\0"
            }
            ShearcellStatus::DegenerateShape => {
                b"SHEARCELL_STATUS_DEGENERATE_SHAPE: a shape definition is degenerate\0"
            }
            ShearcellStatus::IllConditioned => {
                b"SHEARCELL_STATUS_ILL_CONDITIONED: the measurement cannot be formed\0"
            }
            ShearcellStatus::BufferTooSmall => {
                b"SHEARCELL_STATUS_BUFFER_TOO_SMALL: a caller buffer is too small; the size \
                  argument holds what is needed\0"
            }
            ShearcellStatus::WrongBufferSize => {
                b"SHEARCELL_STATUS_WRONG_BUFFER_SIZE: a caller buffer has the wrong size\0"
            }
            ShearcellStatus::NoSuchObject => {
                b"SHEARCELL_STATUS_NO_SUCH_OBJECT: no object with that index\0"
            }
            ShearcellStatus::BadSnapshot => {
                b"SHEARCELL_STATUS_BAD_SNAPSHOT: not a valid snapshot for this cell\0"
            }
            ShearcellStatus::InvalidState => {
                b"SHEARCELL_STATUS_INVALID_STATE: the call is not valid in the current state\0"
            }
            ShearcellStatus::OutOfMemory => {
                b"SHEARCELL_STATUS_OUT_OF_MEMORY: the requested capacity could not be allocated\0"
            }
            ShearcellStatus::Busy => {
                b"SHEARCELL_STATUS_BUSY: another thread is using this handle\0"
            }
            ShearcellStatus::Poisoned => {
                b"SHEARCELL_STATUS_POISONED: an earlier call on this handle panicked; destroy it\0"
            }
            ShearcellStatus::Panic => {
                b"SHEARCELL_STATUS_PANIC: a panic inside the library was caught\0"
            }
        }
    }
}

/// Text for a value that is not a status.
pub(crate) const UNKNOWN_STATUS: &[u8] = b"unknown shearcell status\0";

/// A failed call: its status and a message (without the function name).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Failure {
    pub status: ShearcellStatus,
    pub message: String,
}

impl Failure {
    pub fn new(status: ShearcellStatus, message: impl Into<String>) -> Self {
        Failure {
            status,
            message: message.into(),
        }
    }
}

/// The status a kernel error maps to.
pub(crate) fn status_of(e: &Error) -> ShearcellStatus {
    match e {
        Error::NotFinite(_) => ShearcellStatus::NotFinite,
        Error::OutOfRange(_) => ShearcellStatus::OutOfRange,
        Error::CapacityExceeded(_) => ShearcellStatus::CapacityExceeded,
        Error::UnstableTimeStep { .. } | Error::TimeStepNotSet => ShearcellStatus::UnstableTimeStep,
        Error::NumericalInstability(_) => ShearcellStatus::NumericalInstability,
        Error::DegenerateShape(_) => ShearcellStatus::DegenerateShape,
        Error::IllConditioned(_) => ShearcellStatus::IllConditioned,
        Error::BufferSize { needed, given, .. } => {
            if given < needed {
                ShearcellStatus::BufferTooSmall
            } else {
                ShearcellStatus::WrongBufferSize
            }
        }
        Error::NoSuchObject(_) => ShearcellStatus::NoSuchObject,
        Error::BadSnapshot(_) => ShearcellStatus::BadSnapshot,
        Error::InvalidState(_) => ShearcellStatus::InvalidState,
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::new(status_of(&e), e.to_string())
    }
}

/// Result of a boundary body.
pub(crate) type FfiResult<T = ()> = Result<T, Failure>;

/// The static name and description of a status (never NULL; the caller must not free it).
///
/// Returns a pointer to a static, NUL-terminated ASCII string that starts with the
/// status's name (e.g. `"SHEARCELL_STATUS_NULL_POINTER: ..."`), or `"unknown shearcell
/// status"` for a value that is not a status. Never NULL; the caller must not free it.
#[unsafe(no_mangle)]
pub extern "C" fn shearcell_status_string(status: i32) -> *const c_char {
    ShearcellStatus::from_i32(status)
        .map_or(UNKNOWN_STATUS, ShearcellStatus::text)
        .as_ptr()
        .cast()
}
