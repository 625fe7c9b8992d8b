//! The boundary discipline: the opaque handle, the guard that every exported body runs in
//! (NULL and alignment checks, one thread at a time per handle, `catch_unwind`, last-error
//! text), and checked access to caller memory.

use crate::status::{Failure, FfiResult, ShearcellStatus};
use crate::types::{SHEARCELL_MESSAGE_CAPACITY, ShearcellMessage};
use core::cell::UnsafeCell;
use core::ffi::c_char;
use core::sync::atomic::{AtomicBool, Ordering};
use shearcell_kernel::{Heap, ProtocolRun, ShearCell};
use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Protocol-run states remembered per handle for snapshot restore (see `snapshot.rs`).
pub(crate) const REMEMBERED_RUNS: usize = 64;

/// An opaque shear-cell handle. Create it with `shearcell_cell_create` or
/// `shearcell_cell_create_scenario`, destroy it with `shearcell_cell_destroy`. A handle may
/// be used from any thread, by one thread at a time: a call that overlaps another call on
/// the same handle returns `SHEARCELL_STATUS_BUSY` and does nothing. Different handles are
/// independent and may be used concurrently.
pub struct ShearcellCell {
    /// Set while a call runs on this handle.
    in_use: AtomicBool,
    /// Only touched by the thread that set `in_use`.
    inner: UnsafeCell<Inner>,
}

// SAFETY: `inner` is only accessed by the thread that won the `in_use` flag (acquire on
// entry, release on exit), so the handle may be shared between threads; `Inner` is `Send`.
unsafe impl Sync for ShearcellCell {}

/// Everything a handle owns.
pub(crate) struct Inner {
    /// The kernel cell.
    pub cell: ShearCell<Heap>,
    /// The paper's protocol, when one drives this cell.
    pub protocol: Option<ProtocolRun>,
    /// Distinct protocol-run states this handle has been in, most recent last (at most
    /// [`REMEMBERED_RUNS`]): a snapshot records which one it was taken in.
    pub seen_runs: Vec<ProtocolRun>,
    /// Message of the most recent failed call ("" if none).
    pub last_error: String,
    /// Set when a call panicked: the state may be inconsistent.
    pub poisoned: bool,
    /// Reused buffer for the rollback snapshot of `shearcell_cell_apply_strain_increment`.
    pub scratch: Vec<u8>,
    /// The handle's thread pool (`shearcell_cell_set_threads`), used by every stepping call
    /// that is not given a host callback; `None`: serial.
    pub pool: Option<crate::pool::SpinPool>,
    /// Per-item flags of a host callback's phase (`shearcell_cell_step_parallel`).
    pub task_flags: std::sync::Mutex<Vec<core::sync::atomic::AtomicBool>>,
}

impl Inner {
    /// Remember the current protocol-run state if it is new.
    pub fn remember_run(&mut self) {
        if let Some(run) = self.protocol {
            remember(&mut self.seen_runs, run);
        }
    }
}

/// Add `run` to the remembered protocol-run states if it is new (at most
/// [`REMEMBERED_RUNS`], oldest dropped first).
pub(crate) fn remember(seen: &mut Vec<ProtocolRun>, run: ProtocolRun) {
    if seen.last() == Some(&run) || seen.contains(&run) {
        return;
    }
    if seen.len() == REMEMBERED_RUNS {
        seen.remove(0);
    }
    seen.push(run);
}

fn _assert_send() {
    fn send<T: Send>() {}
    send::<Inner>();
}

impl ShearcellCell {
    /// A new handle owning `cell`.
    pub(crate) fn boxed(cell: ShearCell<Heap>, protocol: Option<ProtocolRun>) -> *mut Self {
        let mut inner = Inner {
            cell,
            protocol,
            seen_runs: Vec::new(),
            last_error: String::new(),
            poisoned: false,
            scratch: Vec::new(),
            pool: None,
            task_flags: std::sync::Mutex::new(Vec::new()),
        };
        inner.remember_run();
        Box::into_raw(Box::new(ShearcellCell {
            in_use: AtomicBool::new(false),
            inner: UnsafeCell::new(inner),
        }))
    }
}

/// Clears the in-use flag when dropped.
struct Release<'a>(&'a AtomicBool);
impl Drop for Release<'_> {
    fn drop(&mut self) {
        self.0.store(false, Ordering::Release);
    }
}

/// Text of a panic payload.
pub(crate) fn panic_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".to_string()
    }
}

/// What the guard needs of a handle's state.
pub(crate) trait HandleState {
    /// Message of the most recent failed call.
    fn last_error(&mut self) -> &mut String;
    /// Set when a call panicked.
    fn poisoned(&mut self) -> &mut bool;
}

impl HandleState for Inner {
    fn last_error(&mut self) -> &mut String {
        &mut self.last_error
    }
    fn poisoned(&mut self) -> &mut bool {
        &mut self.poisoned
    }
}

/// An opaque handle: an in-use flag and the state it guards.
pub(crate) trait Guarded {
    /// The state.
    type State: HandleState;
    /// The in-use flag and the state.
    fn parts(&self) -> (&AtomicBool, &UnsafeCell<Self::State>);
}

impl Guarded for ShearcellCell {
    type State = Inner;
    fn parts(&self) -> (&AtomicBool, &UnsafeCell<Inner>) {
        (&self.in_use, &self.inner)
    }
}

/// Run `f` on the handle's state: the guard of every call on a cell handle.
pub(crate) fn with_cell<F>(cell: *const ShearcellCell, func: &'static str, f: F) -> ShearcellStatus
where
    F: FnOnce(&mut Inner) -> FfiResult,
{
    with_handle(cell, func, f)
}

/// Run `f` on a handle's state: the guard of every call on a handle.
///
/// NULL or misaligned handle: the status and nothing else. Handle busy: `BUSY`. Poisoned:
/// `POISONED`. A failure stores `"{func}: {message}"` as the last error; a panic is caught,
/// poisons the handle and is reported as `PANIC`.
pub(crate) fn with_handle<H, F>(handle: *const H, func: &'static str, f: F) -> ShearcellStatus
where
    H: Guarded,
    F: FnOnce(&mut H::State) -> FfiResult,
{
    let outer = catch_unwind(AssertUnwindSafe(|| {
        if handle.is_null() {
            return ShearcellStatus::NullPointer;
        }
        if !handle.is_aligned() {
            return ShearcellStatus::Misaligned;
        }
        // SAFETY: the caller passes a live handle (documented on every function).
        let (in_use, state) = unsafe { &*handle }.parts();
        if in_use
            .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
            .is_err()
        {
            return ShearcellStatus::Busy;
        }
        let _release = Release(in_use);
        // SAFETY: this thread holds the in-use flag, so it has exclusive access.
        let inner = unsafe { &mut *state.get() };
        if *inner.poisoned() {
            return ShearcellStatus::Poisoned;
        }
        match catch_unwind(AssertUnwindSafe(|| f(&mut *inner))) {
            Ok(Ok(())) => ShearcellStatus::Ok,
            Ok(Err(failure)) => {
                *inner.last_error() = format!("{func}: {}", failure.message);
                failure.status
            }
            Err(payload) => {
                *inner.poisoned() = true;
                *inner.last_error() = format!(
                    "{func}: panic (the handle is now poisoned): {}",
                    panic_text(payload.as_ref())
                );
                ShearcellStatus::Panic
            }
        }
    }));
    outer.unwrap_or(ShearcellStatus::Panic)
}

/// Read the state of a handle without the poison check (its last error stays readable
/// after a panic) and without changing it.
pub(crate) fn with_cell_unpoisoned<H, F>(cell: *const H, f: F) -> ShearcellStatus
where
    H: Guarded,
    F: FnOnce(&H::State) -> FfiResult,
{
    let outer = catch_unwind(AssertUnwindSafe(|| {
        if cell.is_null() {
            return ShearcellStatus::NullPointer;
        }
        if !cell.is_aligned() {
            return ShearcellStatus::Misaligned;
        }
        // SAFETY: as in `with_handle`.
        let (in_use, state) = unsafe { &*cell }.parts();
        if in_use
            .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
            .is_err()
        {
            return ShearcellStatus::Busy;
        }
        let _release = Release(in_use);
        // SAFETY: exclusive access as above; only read.
        let inner = unsafe { &*state.get() };
        match catch_unwind(AssertUnwindSafe(|| f(inner))) {
            Ok(Ok(())) => ShearcellStatus::Ok,
            Ok(Err(failure)) => failure.status,
            Err(_) => ShearcellStatus::Panic,
        }
    }));
    outer.unwrap_or(ShearcellStatus::Panic)
}

/// Destroy a handle made by `Box::into_raw`: the body of the `*_destroy` functions.
pub(crate) fn destroy<H: Guarded>(cell: *mut H) -> ShearcellStatus {
    catch_unwind(AssertUnwindSafe(|| {
        if cell.is_null() {
            return ShearcellStatus::NullPointer;
        }
        if !cell.is_aligned() {
            return ShearcellStatus::Misaligned;
        }
        // SAFETY: the caller passes a live handle it owns.
        let (in_use, _) = unsafe { &*cell }.parts();
        if in_use
            .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
            .is_err()
        {
            return ShearcellStatus::Busy;
        }
        // SAFETY: created by `Box::into_raw` (`ShearcellCell::boxed`,
        // `shearcell_continuum_create`); no other call is running on it (we hold the flag) and
        // the caller gives up the handle.
        drop(unsafe { Box::from_raw(cell) });
        ShearcellStatus::Ok
    }))
    .unwrap_or(ShearcellStatus::Panic)
}

/// Run a body that has no handle (defaults, creation). Its failure message goes to
/// `message` when that is not NULL (the message is cleared on success).
pub(crate) fn with_message<F>(
    func: &'static str,
    message: *mut ShearcellMessage,
    f: F,
) -> ShearcellStatus
where
    F: FnOnce() -> FfiResult,
{
    catch_unwind(AssertUnwindSafe(|| {
        let (status, text) = match catch_unwind(AssertUnwindSafe(f)) {
            Ok(Ok(())) => (ShearcellStatus::Ok, String::new()),
            Ok(Err(failure)) => (failure.status, format!("{func}: {}", failure.message)),
            Err(payload) => (
                ShearcellStatus::Panic,
                format!("{func}: panic: {}", panic_text(payload.as_ref())),
            ),
        };
        if !message.is_null() && message.is_aligned() {
            let mut m = ShearcellMessage {
                text: [0; SHEARCELL_MESSAGE_CAPACITY],
            };
            copy_c_string(&text, &mut m.text);
            // SAFETY: the caller passes NULL or a writable `ShearcellMessage`.
            unsafe { message.write(m) };
        }
        status
    }))
    .unwrap_or(ShearcellStatus::Panic)
}

/// The `*_last_error` contract shared by every handle type: copy `text` (NUL-terminated,
/// truncated to fit) into `buffer` and its full size including the NUL into `*written`;
/// `BufferTooSmall` when it did not fit.
///
/// # Safety
/// `buffer` is NULL (refused unless `length` is 0) or points to `length` writable bytes;
/// `written` is NULL (refused) or points to a writable `size_t`.
pub(crate) unsafe fn write_last_error(
    text: &str,
    buffer: *mut c_char,
    length: usize,
    written: *mut usize,
) -> FfiResult {
    check_ptr(written, "written")?;
    // SAFETY: the caller's contract.
    let out = unsafe { slice_mut(buffer, length, "buffer") }?;
    let needed = text.len() + 1;
    if !out.is_empty() {
        copy_c_string(text, out);
    }
    // SAFETY: checked.
    unsafe { write(written, needed) };
    if length < needed {
        return Err(Failure::new(ShearcellStatus::BufferTooSmall, ""));
    }
    Ok(())
}

/// Copy `text` into `out` NUL-terminated, truncated at a character boundary to fit; returns
/// the bytes copied excluding the NUL. `out` must not be empty.
pub(crate) fn copy_c_string(text: &str, out: &mut [c_char]) -> usize {
    let room = out.len().saturating_sub(1);
    let mut n = text.len().min(room);
    while !text.is_char_boundary(n) {
        n -= 1;
    }
    for (o, b) in out.iter_mut().zip(&text.as_bytes()[..n]) {
        *o = *b as c_char;
    }
    if let Some(o) = out.get_mut(n) {
        *o = 0;
    }
    n
}

// ----- caller memory ----------------------------------------------------------------------

fn null(what: &str) -> Failure {
    Failure::new(ShearcellStatus::NullPointer, format!("{what} is NULL"))
}

fn misaligned(what: &str) -> Failure {
    Failure::new(
        ShearcellStatus::Misaligned,
        format!("{what} is not aligned for its type"),
    )
}

/// Check a pointer the call will write through.
pub(crate) fn check_ptr<T>(p: *const T, what: &str) -> FfiResult {
    if p.is_null() {
        Err(null(what))
    } else if !p.is_aligned() {
        Err(misaligned(what))
    } else {
        Ok(())
    }
}

/// Read a value the caller passes by pointer.
///
/// # Safety
/// `p` is NULL or points to a readable `T` (any bit pattern of `T`'s fields is valid: the
/// FFI structs hold only numbers).
pub(crate) unsafe fn read<T: Copy>(p: *const T, what: &str) -> FfiResult<T> {
    check_ptr(p, what)?;
    // SAFETY: checked non-NULL and aligned; readable by the caller's contract.
    Ok(unsafe { p.read() })
}

/// Read `N` doubles.
///
/// # Safety
/// `p` is NULL or points to `N` readable doubles.
pub(crate) unsafe fn read_doubles<const N: usize>(
    p: *const f64,
    what: &str,
) -> FfiResult<[f64; N]> {
    check_ptr(p, what)?;
    let mut out = [0.0; N];
    // SAFETY: as documented.
    unsafe { core::ptr::copy_nonoverlapping(p, out.as_mut_ptr(), N) };
    Ok(out)
}

/// Write a value through a checked pointer.
///
/// # Safety
/// `p` passed [`check_ptr`] and points to writable memory for a `T`.
pub(crate) unsafe fn write<T>(p: *mut T, value: T) {
    // SAFETY: as documented.
    unsafe { p.write(value) }
}

/// A caller slice of `len` elements.
///
/// # Safety
/// `p` is NULL or points to `len` readable `T`.
pub(crate) unsafe fn slice<'a, T>(p: *const T, len: usize, what: &str) -> FfiResult<&'a [T]> {
    check_ptr(p, what)?;
    if len
        .checked_mul(size_of::<T>())
        .is_none_or(|b| b > isize::MAX as usize)
    {
        return Err(Failure::new(
            ShearcellStatus::OutOfRange,
            format!("{what}: length {len} is too large"),
        ));
    }
    // SAFETY: as documented; the byte length fits in isize.
    Ok(unsafe { core::slice::from_raw_parts(p, len) })
}

/// A writable caller slice of `len` elements.
///
/// # Safety
/// `p` is NULL or points to `len` writable `T`, not aliased for the duration of the call.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, len: usize, what: &str) -> FfiResult<&'a mut [T]> {
    check_ptr(p, what)?;
    if len
        .checked_mul(size_of::<T>())
        .is_none_or(|b| b > isize::MAX as usize)
    {
        return Err(Failure::new(
            ShearcellStatus::OutOfRange,
            format!("{what}: length {len} is too large"),
        ));
    }
    // SAFETY: as documented.
    Ok(unsafe { core::slice::from_raw_parts_mut(p, len) })
}

/// A finite double, or `NOT_FINITE` naming it.
pub(crate) fn finite(x: f64, what: &str) -> FfiResult<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Failure::new(
            ShearcellStatus::NotFinite,
            format!("{what} is {x} (must be finite)"),
        ))
    }
}

/// Finite doubles, or `NOT_FINITE` naming the first bad entry.
pub(crate) fn finite_all(xs: &[f64], what: &str) -> FfiResult {
    match xs.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Failure::new(
            ShearcellStatus::NotFinite,
            format!("{what}[{i}] is {} (must be finite)", xs[i]),
        )),
    }
}

/// A step count in `1 ..= SHEARCELL_MAX_STEPS_PER_CALL`.
pub(crate) fn step_count(count: usize, what: &str) -> FfiResult<usize> {
    let max = crate::types::SHEARCELL_MAX_STEPS_PER_CALL;
    if count == 0 || count > max {
        Err(Failure::new(
            ShearcellStatus::OutOfRange,
            format!("{what} = {count} is outside 1 ..= {max}"),
        ))
    } else {
        Ok(count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shearcell_kernel::{Buffers, Capacity, CellDef};

    fn handle() -> *mut ShearcellCell {
        let cell = ShearCell::new(
            &CellDef::default(),
            Buffers::allocate(&Capacity::spheres(4)),
        )
        .unwrap();
        ShearcellCell::boxed(cell, None)
    }

    #[test]
    fn a_panic_becomes_a_status_and_poisons_the_handle() {
        let h = handle();
        let status = with_cell(h, "test_panic", |_| panic!("provoked"));
        assert_eq!(status, ShearcellStatus::Panic);
        let mut text = String::new();
        with_cell_unpoisoned(h, |inner| {
            text = inner.last_error.clone();
            Ok(())
        });
        assert!(text.contains("test_panic: panic"), "{text}");
        assert!(text.contains("provoked"), "{text}");
        // Every later call is refused; destroy still works.
        assert_eq!(with_cell(h, "after", |_| Ok(())), ShearcellStatus::Poisoned);
        assert_eq!(destroy(h), ShearcellStatus::Ok);
    }

    #[test]
    fn a_panic_without_a_handle_becomes_a_status_and_a_message() {
        let mut m = ShearcellMessage {
            text: [1; SHEARCELL_MESSAGE_CAPACITY],
        };
        let status = with_message("test_create", &mut m, || panic!("no handle yet"));
        assert_eq!(status, ShearcellStatus::Panic);
        let bytes: Vec<u8> = m
            .text
            .iter()
            .take_while(|c| **c != 0)
            .map(|c| *c as u8)
            .collect();
        let text = String::from_utf8(bytes).unwrap();
        assert!(text.contains("test_create: panic: no handle yet"), "{text}");
    }

    #[test]
    fn a_call_during_another_call_on_the_same_handle_is_busy() {
        let h = handle();
        let mut inner_status = ShearcellStatus::Ok;
        let outer = with_cell(h, "outer", |_| {
            inner_status = with_cell(h, "inner", |_| Ok(()));
            // Destroying a busy handle is refused too.
            assert_eq!(destroy(h), ShearcellStatus::Busy);
            Ok(())
        });
        assert_eq!(outer, ShearcellStatus::Ok);
        assert_eq!(inner_status, ShearcellStatus::Busy);
        assert_eq!(with_cell(h, "after", |_| Ok(())), ShearcellStatus::Ok);
        assert_eq!(destroy(h), ShearcellStatus::Ok);
    }

    #[test]
    fn strings_are_truncated_at_character_boundaries() {
        let mut out = [7 as c_char; 5];
        assert_eq!(copy_c_string("abcdef", &mut out), 4);
        assert_eq!(out[4], 0);
        let mut out = [7 as c_char; 4];
        // "aé" is 3 bytes; "aéb" 4: only "aé" fits with the NUL.
        assert_eq!(copy_c_string("aéb", &mut out), 3);
        let mut out = [7 as c_char; 3];
        assert_eq!(copy_c_string("aé", &mut out), 1);
        assert_eq!(out[1], 0);
    }
}
