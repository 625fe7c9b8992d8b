//! The boundary discipline: the inside of every opaque handle, the guard that every
//! exported body that can fail runs in (NULL and alignment checks, one thread at a time per
//! handle, `catch_unwind`, last-error text, poisoning), and checked access to caller memory.
//! The value getters (`shearcell_version`, `shearcell_*_def_default`, the contact laws) need
//! none of it: no argument, no pointer, and a body that only copies constants.
//!
//! The rules every call relies on (`docs/c-api.md`, "Rules for every call"): a handle
//! argument is NULL or a live handle of its type; every other pointer is NULL (refused with
//! `SHEARCELL_STATUS_NULL_POINTER`, unless the call documents it as optional) or points to
//! memory of the documented size, readable for `const` arguments and writable for outputs,
//! not aliased by another argument for the duration of the call. The library keeps no
//! pointer after a call returns.

use crate::status::{Failure, FfiResult, ShearcellStatus};
use crate::types::{SHEARCELL_MAX_STEPS_PER_CALL, SHEARCELL_MESSAGE_CAPACITY, ShearcellMessage};
use core::cell::UnsafeCell;
use core::ffi::c_char;
use core::sync::atomic::{AtomicBool, Ordering};
use shearcell_pool::panic_text;
use std::panic::{AssertUnwindSafe, catch_unwind};

// ----- handles -----------------------------------------------------------------------------

/// The inside of every opaque handle: an in-use flag and the state it guards.
pub(crate) struct Guarded<S> {
    /// Set while a call runs on this handle.
    in_use: AtomicBool,
    /// Only touched by the thread that set `in_use`.
    slot: UnsafeCell<Slot<S>>,
}

/// A handle's state and what the guard keeps beside it.
struct Slot<S> {
    state: S,
    /// Message of the most recent failed call ("" if none).
    last_error: String,
    /// Set when a call panicked or returned `PANIC`: the state may be inconsistent.
    poisoned: bool,
}

// SAFETY: `slot` is only accessed by the thread that won the `in_use` flag (acquire on
// entry, release on exit), so a handle may be shared between threads when its state may be
// sent between them.
unsafe impl<S: Send> Sync for Guarded<S> {}

impl<S> Guarded<S> {
    /// A free handle owning `state`.
    pub(crate) fn new(state: S) -> Self {
        Guarded {
            in_use: AtomicBool::new(false),
            slot: UnsafeCell::new(Slot {
                state,
                last_error: String::new(),
                poisoned: false,
            }),
        }
    }
}

/// An opaque handle type of the C ABI (`ShearcellCell`, `ShearcellContinuum`).
pub(crate) trait Handle {
    /// What the handle owns.
    type State;
    /// The flag and the state.
    fn guarded(&self) -> &Guarded<Self::State>;
}

/// Holds a handle's in-use flag; clears it when dropped.
struct Claim<'a>(&'a AtomicBool);

impl Drop for Claim<'_> {
    fn drop(&mut self) {
        self.0.store(false, Ordering::Release);
    }
}

/// Claim `handle` for this thread: its slot, exclusively, while the claim lives. A NULL or
/// misaligned handle, or one another thread is inside, gives the status.
fn claim<'a, H: Handle + 'a>(
    handle: *const H,
) -> Result<(Claim<'a>, &'a mut Slot<H::State>), ShearcellStatus> {
    if handle.is_null() {
        return Err(ShearcellStatus::NullPointer);
    }
    if !handle.is_aligned() {
        return Err(ShearcellStatus::Misaligned);
    }
    // SAFETY: the rules of every handle call: a non-NULL handle is live.
    let guarded = unsafe { &*handle }.guarded();
    guarded
        .in_use
        .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
        .map_err(|_| ShearcellStatus::Busy)?;
    let claimed = Claim(&guarded.in_use);
    // SAFETY: this thread holds the in-use flag, so it has exclusive access until `claimed`
    // is dropped.
    Ok((claimed, unsafe { &mut *guarded.slot.get() }))
}

/// The status and the message (`"{func}: ..."`, empty on success) of a body's outcome.
fn outcome(
    func: &str,
    result: std::thread::Result<FfiResult>,
    panic_note: &str,
) -> (ShearcellStatus, String) {
    match result {
        Ok(Ok(())) => (ShearcellStatus::Ok, String::new()),
        Ok(Err(failure)) => (failure.status, format!("{func}: {}", failure.message)),
        Err(payload) => (
            ShearcellStatus::Panic,
            format!(
                "{func}: panic{panic_note}: {}",
                panic_text(payload.as_ref())
            ),
        ),
    }
}

/// Run `f` on a handle's state: the guard of every call on a handle.
///
/// NULL or misaligned handle: the status and nothing else. Handle busy: `BUSY`. Poisoned:
/// `POISONED`. A failure stores `"{func}: {message}"` as the last error (success leaves it);
/// a panic is caught and reported as `PANIC`; a `PANIC` (caught or returned) poisons the
/// handle.
pub(crate) fn with_handle<H, F>(handle: *const H, func: &'static str, f: F) -> ShearcellStatus
where
    H: Handle,
    F: FnOnce(&mut H::State) -> FfiResult,
{
    catch_unwind(AssertUnwindSafe(|| {
        let (_claimed, slot) = match claim(handle) {
            Ok(claimed) => claimed,
            Err(status) => return status,
        };
        if slot.poisoned {
            return ShearcellStatus::Poisoned;
        }
        let result = catch_unwind(AssertUnwindSafe(|| f(&mut slot.state)));
        let (status, text) = outcome(func, result, " (the handle is now poisoned)");
        if status != ShearcellStatus::Ok {
            slot.poisoned |= status == ShearcellStatus::Panic;
            slot.last_error = text;
        }
        status
    }))
    .unwrap_or(ShearcellStatus::Panic)
}

/// The `*_last_error` calls: copy the handle's last message (NUL-terminated, truncated to
/// fit) into `buffer` and its full size including the NUL into `*written`;
/// `BUFFER_TOO_SMALL` when it did not fit. Readable on a poisoned handle; records nothing.
///
/// # Safety
/// The rules of every handle call; `buffer` points to `length` writable bytes.
pub(crate) unsafe fn last_error<H: Handle>(
    handle: *const H,
    buffer: *mut c_char,
    length: usize,
    written: *mut usize,
) -> ShearcellStatus {
    catch_unwind(AssertUnwindSafe(|| {
        let (_claimed, slot) = match claim(handle) {
            Ok(claimed) => claimed,
            Err(status) => return status,
        };
        check_ptr(written, "written")
            // SAFETY: the caller's contract.
            .and_then(|()| unsafe { slice_mut(buffer, length, "buffer") })
            .and_then(|out| {
                let needed = slot.last_error.len() + 1;
                if !out.is_empty() {
                    copy_c_string(&slot.last_error, out);
                }
                // SAFETY: checked.
                unsafe { written.write(needed) };
                if length < needed {
                    Err(Failure::new(ShearcellStatus::BufferTooSmall, ""))
                } else {
                    Ok(())
                }
            })
            .map_or_else(|f| f.status, |()| ShearcellStatus::Ok)
    }))
    .unwrap_or(ShearcellStatus::Panic)
}

/// The `*_destroy` calls: free a handle made by `Box::into_raw`. A handle in use by another
/// thread is refused with `BUSY` and stays alive.
///
/// # Safety
/// The rules of every handle call; the caller gives the handle up on `SHEARCELL_STATUS_OK`.
pub(crate) unsafe fn destroy<H: Handle>(handle: *mut H) -> ShearcellStatus {
    catch_unwind(AssertUnwindSafe(|| {
        let claimed = match claim(handle) {
            Ok((claimed, _)) => claimed,
            Err(status) => return status,
        };
        // The flag stays set: nothing may enter the handle while it is freed.
        core::mem::forget(claimed);
        // SAFETY: handles are made by `Box::into_raw`; no other call is inside it (this
        // thread holds the flag) and the caller gives it up.
        drop(unsafe { Box::from_raw(handle) });
        ShearcellStatus::Ok
    }))
    .unwrap_or(ShearcellStatus::Panic)
}

/// Run a body that has no handle (creation). Its failure message goes to `message` when that
/// is not NULL (the message is cleared on success).
pub(crate) fn with_message<F>(
    func: &'static str,
    message: *mut ShearcellMessage,
    f: F,
) -> ShearcellStatus
where
    F: FnOnce() -> FfiResult,
{
    catch_unwind(AssertUnwindSafe(|| {
        let (status, text) = outcome(func, catch_unwind(AssertUnwindSafe(f)), "");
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

/// A body with an output and no handle (the `*_default` calls with an argument, the
/// capacities): they fail only on a bad pointer or argument, and report through the status
/// alone.
pub(crate) fn fill<T>(
    func: &'static str,
    out: *mut T,
    value: impl FnOnce() -> FfiResult<T>,
) -> ShearcellStatus {
    with_message(func, core::ptr::null_mut(), || {
        check_ptr(out, "out")?;
        let v = value()?;
        // SAFETY: checked; writable by the caller's contract.
        unsafe { out.write(v) };
        Ok(())
    })
}

// ----- panic output -------------------------------------------------------------------------

/// Whether panics print nothing (`shearcell_set_quiet_panics`).
static QUIET_PANICS: AtomicBool = AtomicBool::new(false);

/// Keep panics quiet or not. The first call replaces the process's panic hook, once, by one
/// that prints nothing while [`QUIET_PANICS`] is set and otherwise calls the hook that was in
/// place before (the default hook prints the message and location to stderr). A caught panic
/// still becomes `PANIC` with its message in the handle's last error.
pub(crate) fn set_quiet_panics(quiet: bool) {
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET_PANICS.load(Ordering::Relaxed) {
                previous(info);
            }
        }));
    });
    QUIET_PANICS.store(quiet, Ordering::Relaxed);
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

/// Check a pointer the call will read or write through.
pub(crate) fn check_ptr<T>(p: *const T, what: &str) -> FfiResult {
    if p.is_null() {
        Err(Failure::new(
            ShearcellStatus::NullPointer,
            format!("{what} is NULL"),
        ))
    } else if !p.is_aligned() {
        Err(Failure::new(
            ShearcellStatus::Misaligned,
            format!("{what} is not aligned for its type"),
        ))
    } else {
        Ok(())
    }
}

/// Check a pointer the caller may leave NULL ("not wanted").
pub(crate) fn check_optional<T>(p: *const T, what: &str) -> FfiResult {
    if p.is_null() {
        Ok(())
    } else {
        check_ptr(p, what)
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

/// Write a value through a pointer that passed [`check_ptr`].
///
/// # Safety
/// `p` passed [`check_ptr`] and points to writable memory for a `T`.
pub(crate) unsafe fn write<T>(p: *mut T, value: T) {
    // SAFETY: as documented.
    unsafe { p.write(value) }
}

/// Check the output `out` (named "out") and write `value` to it: the body of the getters.
///
/// # Safety
/// `out` is NULL or points to writable memory for a `T`.
pub(crate) unsafe fn put<T>(out: *mut T, value: T) -> FfiResult {
    check_ptr(out, "out")?;
    // SAFETY: checked; writable by the caller's contract.
    unsafe { out.write(value) };
    Ok(())
}

/// `OUT_OF_RANGE` unless `len` elements of `T` fit in `isize::MAX` bytes.
fn fits<T>(len: usize, what: &str) -> FfiResult {
    if len
        .checked_mul(size_of::<T>())
        .is_none_or(|b| b > isize::MAX as usize)
    {
        return Err(Failure::new(
            ShearcellStatus::OutOfRange,
            format!("{what}: length {len} is too large"),
        ));
    }
    Ok(())
}

/// A caller slice of `len` elements.
///
/// # Safety
/// `p` is NULL or points to `len` readable `T`.
pub(crate) unsafe fn slice<'a, T>(p: *const T, len: usize, what: &str) -> FfiResult<&'a [T]> {
    check_ptr(p, what)?;
    fits::<T>(len, what)?;
    // SAFETY: as documented; the byte length fits in isize.
    Ok(unsafe { core::slice::from_raw_parts(p, len) })
}

/// A writable caller slice of `len` elements.
///
/// # Safety
/// `p` is NULL or points to `len` writable `T`, not aliased for the duration of the call.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, len: usize, what: &str) -> FfiResult<&'a mut [T]> {
    check_ptr(p, what)?;
    fits::<T>(len, what)?;
    // SAFETY: as documented; the byte length fits in isize.
    Ok(unsafe { core::slice::from_raw_parts_mut(p, len) })
}

/// The size query of the buffer calls (Box2D style): with a NULL `out`, `*count` receives
/// `needed` and the call is done (`Ok(true)`); otherwise `out` is checked like any output
/// and the copy goes on (`Ok(false)`). `count` itself must not be NULL.
///
/// # Safety
/// `count` is NULL or points to a writable `size_t`.
pub(crate) unsafe fn size_query<T>(
    out: *const T,
    count: *mut usize,
    needed: impl FnOnce() -> FfiResult<usize>,
    what: &str,
) -> FfiResult<bool> {
    check_ptr(count, "count")?;
    if out.is_null() {
        let n = needed()?;
        // SAFETY: checked; writable by the caller's contract.
        unsafe { count.write(n) };
        return Ok(true);
    }
    check_ptr(out, what)?;
    Ok(false)
}

/// The `count` in/out argument of the buffer calls: checks it and reads the caller's room.
/// When `needed` items do not fit, `*count` receives `needed` and the call fails with
/// `BUFFER_TOO_SMALL` (`"{buffer} {room} {items}, {owner} has {needed} (now in *count)"`).
///
/// # Safety
/// `count` is NULL or points to a readable and writable `size_t`.
pub(crate) unsafe fn room_for(
    count: *mut usize,
    needed: usize,
    buffer: &str,
    items: &str,
    owner: &str,
) -> FfiResult {
    check_ptr(count, "count")?;
    // SAFETY: checked.
    let room = unsafe { count.read() };
    if room < needed {
        // SAFETY: checked.
        unsafe { count.write(needed) };
        return Err(Failure::new(
            ShearcellStatus::BufferTooSmall,
            format!("{buffer} {room} {items}, {owner} has {needed} (now in *count)"),
        ));
    }
    Ok(())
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

/// Read `N` finite doubles (a matrix or quaternion argument).
///
/// # Safety
/// `p` is NULL or points to `N` readable doubles.
pub(crate) unsafe fn read_finite<const N: usize>(p: *const f64, what: &str) -> FfiResult<[f64; N]> {
    // SAFETY: the caller's contract.
    let values = unsafe { read(p.cast::<[f64; N]>(), what) }?;
    finite_all(&values, what)?;
    Ok(values)
}

/// A step count in `1 ..= SHEARCELL_MAX_STEPS_PER_CALL`.
pub(crate) fn step_count(count: usize, what: &str) -> FfiResult<usize> {
    let max = SHEARCELL_MAX_STEPS_PER_CALL;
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

    /// A handle of a plain number.
    struct Probe(Guarded<u32>);
    impl Handle for Probe {
        type State = u32;
        fn guarded(&self) -> &Guarded<u32> {
            &self.0
        }
    }

    fn handle() -> *mut Probe {
        Box::into_raw(Box::new(Probe(Guarded::new(7))))
    }

    fn message(h: *const Probe) -> String {
        let mut buf = [0 as c_char; 256];
        let mut written = 0;
        let s = unsafe { last_error(h, buf.as_mut_ptr(), buf.len(), &mut written) };
        assert_eq!(s, ShearcellStatus::Ok);
        let bytes: Vec<u8> = buf[..written - 1].iter().map(|c| *c as u8).collect();
        String::from_utf8(bytes).unwrap()
    }

    #[test]
    fn a_panic_becomes_a_status_and_poisons_the_handle() {
        let h = handle();
        let status = with_handle(h, "test_panic", |_| panic!("provoked"));
        assert_eq!(status, ShearcellStatus::Panic);
        let text = message(h);
        assert!(text.contains("test_panic: panic"), "{text}");
        assert!(text.contains("provoked"), "{text}");
        // Every later call is refused; destroy still works.
        assert_eq!(
            with_handle(h, "after", |_| Ok(())),
            ShearcellStatus::Poisoned
        );
        assert_eq!(unsafe { destroy(h) }, ShearcellStatus::Ok);
    }

    #[test]
    fn a_returned_panic_status_poisons_too_and_failures_keep_their_message() {
        let h = handle();
        let fail = |s: ShearcellStatus| {
            with_handle(h, "test_fail", move |x| {
                *x += 1;
                Err(Failure::new(s, "it went wrong"))
            })
        };
        assert_eq!(
            fail(ShearcellStatus::OutOfRange),
            ShearcellStatus::OutOfRange
        );
        assert_eq!(message(h), "test_fail: it went wrong");
        assert_eq!(with_handle(h, "ok", |_| Ok(())), ShearcellStatus::Ok);
        assert_eq!(message(h), "test_fail: it went wrong", "success keeps it");
        assert_eq!(fail(ShearcellStatus::Panic), ShearcellStatus::Panic);
        assert_eq!(
            with_handle(h, "after", |_| Ok(())),
            ShearcellStatus::Poisoned
        );
        assert_eq!(unsafe { destroy(h) }, ShearcellStatus::Ok);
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
        let outer = with_handle(h, "outer", |_| {
            inner_status = with_handle(h, "inner", |_| Ok(()));
            // Destroying a busy handle is refused too, and so is reading its message.
            assert_eq!(unsafe { destroy(h) }, ShearcellStatus::Busy);
            let mut written = 0;
            let mut buf = [0 as c_char; 4];
            let s = unsafe { last_error(h, buf.as_mut_ptr(), 4, &mut written) };
            assert_eq!(s, ShearcellStatus::Busy);
            Ok(())
        });
        assert_eq!(outer, ShearcellStatus::Ok);
        assert_eq!(inner_status, ShearcellStatus::Busy);
        assert_eq!(with_handle(h, "after", |_| Ok(())), ShearcellStatus::Ok);
        assert_eq!(unsafe { destroy(h) }, ShearcellStatus::Ok);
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
