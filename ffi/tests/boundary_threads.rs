//! The boundary discipline of threads: host callbacks and thread counts are checked, a host
//! that breaks the contract poisons the handle instead of corrupting memory, handles are
//! independent across threads, and concurrent calls on one handle are BUSY.

// Tables of (field name, accessor) pairs read best with their types spelled out.
#![allow(clippy::type_complexity)]

mod common;

use common::boundary::*;
use shearcell::*;
use std::ptr::{null, null_mut};

// ----- threads -----------------------------------------------------------------------------

/// Hosts that break the contract: item 0 never runs / every item twice / an extra index.
unsafe extern "C" fn host_skips_one(
    _user: *mut std::ffi::c_void,
    count: usize,
    task: ShearcellTaskFn,
    ctx: *mut std::ffi::c_void,
) {
    for k in 1..count {
        unsafe { task(ctx, k) };
    }
}

unsafe extern "C" fn host_runs_twice(
    _user: *mut std::ffi::c_void,
    count: usize,
    task: ShearcellTaskFn,
    ctx: *mut std::ffi::c_void,
) {
    for k in (0..count).chain(0..count) {
        unsafe { task(ctx, k) };
    }
}

unsafe extern "C" fn host_overruns(
    _user: *mut std::ffi::c_void,
    count: usize,
    task: ShearcellTaskFn,
    ctx: *mut std::ffi::c_void,
) {
    for k in 0..=count {
        unsafe { task(ctx, k) };
    }
}

#[test]
fn parallel_steps_refuse_bad_callbacks_and_thread_counts() {
    let h = stepped_lattice();
    let good = ShearcellParallelFor {
        run: Some(host_in_order),
        threads: 2,
        user: null_mut(),
    };
    for f in [
        "shearcell_cell_step_parallel",
        "shearcell_cell_protocol_step_parallel",
    ] {
        let call = |count: usize, pool: *const ShearcellParallelFor, done: *mut usize| unsafe {
            if f == "shearcell_cell_step_parallel" {
                shearcell_cell_step_parallel(h.ptr(), count, pool, done)
            } else {
                shearcell_cell_protocol_step_parallel(h.ptr(), count, pool, done)
            }
        };
        let mut done = 77;
        refused(&h, S::NullPointer, f, "pool is NULL", || {
            call(1, null(), &mut done)
        });
        let no_run = ShearcellParallelFor { run: None, ..good };
        refused(&h, S::NullPointer, f, "pool->run is NULL", || {
            call(1, &no_run, &mut done)
        });
        for threads in [0, SHEARCELL_MAX_THREADS + 1, usize::MAX] {
            let bad = ShearcellParallelFor { threads, ..good };
            refused(&h, S::OutOfRange, f, "pool->threads", || {
                call(1, &bad, &mut done)
            });
        }
        for n in [0, SHEARCELL_MAX_STEPS_PER_CALL + 1, -1isize as usize] {
            refused(&h, S::OutOfRange, f, "count", || call(n, &good, &mut done));
        }
        refused(&h, S::Misaligned, f, "steps_done", || {
            call(1, &good, std::ptr::without_provenance_mut::<usize>(1))
        });
        refused(&h, S::Misaligned, f, "pool", || {
            call(
                1,
                std::ptr::without_provenance::<ShearcellParallelFor>(4),
                &mut done,
            )
        });
        assert_eq!(done, 77, "steps_done untouched when refused up front");
    }
    refused(
        &h,
        S::InvalidState,
        "shearcell_cell_protocol_step_parallel",
        "no protocol",
        || unsafe { shearcell_cell_protocol_step_parallel(h.ptr(), 1, &good, null_mut()) },
    );
    // A good host steps like the serial step.
    let twin = stepped_lattice();
    let mut done = 0;
    unsafe {
        assert_eq!(
            shearcell_cell_step_parallel(h.ptr(), 5, &good, &mut done),
            S::Ok
        );
        assert_eq!(done, 5);
        assert_eq!(shearcell_cell_step(twin.ptr(), 5, null_mut()), S::Ok);
    }
    assert_eq!(hash(&h), hash(&twin));

    // The handle's pool.
    let f = "shearcell_cell_set_threads";
    for n in [SHEARCELL_MAX_THREADS + 1, usize::MAX] {
        refused(&h, S::OutOfRange, f, "threads", || unsafe {
            shearcell_cell_set_threads(h.ptr(), n)
        });
    }
    refused(
        &h,
        S::NullPointer,
        "shearcell_cell_threads",
        "out is NULL",
        || unsafe { shearcell_cell_threads(h.ptr(), null_mut()) },
    );
    let threads = |h: &Handle| {
        let mut n = 0;
        assert_eq!(unsafe { shearcell_cell_threads(h.ptr(), &mut n) }, S::Ok);
        n
    };
    assert_eq!(threads(&h), 1, "serial by default");
    unsafe {
        assert_eq!(shearcell_cell_set_threads(h.ptr(), 0), S::Ok);
        assert!(threads(&h) >= 1);
        assert_eq!(shearcell_cell_set_threads(h.ptr(), 3), S::Ok);
        assert_eq!(threads(&h), 3);
        assert_eq!(shearcell_cell_step(h.ptr(), 5, null_mut()), S::Ok);
        assert_eq!(shearcell_cell_set_threads(h.ptr(), 1), S::Ok);
        assert_eq!(threads(&h), 1);
        assert_eq!(shearcell_cell_step(twin.ptr(), 5, null_mut()), S::Ok);
    }
    assert_eq!(hash(&h), hash(&twin), "the pool steps like the serial step");
}

#[test]
fn a_host_that_breaks_the_contract_poisons_the_handle_instead_of_corrupting_memory() {
    let cases: [(ShearcellRunFn, &str); 3] = [
        (Some(host_skips_one), "items not run"),
        (Some(host_runs_twice), "an item run twice"),
        (Some(host_overruns), "an index >= count"),
    ];
    for (run, needle) in cases {
        let h = stepped_lattice();
        let pool = ShearcellParallelFor {
            run,
            threads: 2,
            user: null_mut(),
        };
        let mut done = 77;
        let s = unsafe { shearcell_cell_step_parallel(h.ptr(), 3, &pool, &mut done) };
        assert_eq!(s, S::Panic, "{needle}");
        let msg = last_error(&h);
        assert!(
            msg.starts_with("shearcell_cell_step_parallel: panic")
                && msg.contains("broke its contract"),
            "{msg}"
        );
        assert!(msg.contains(needle), "{msg}");
        assert_eq!(
            unsafe { shearcell_cell_step(h.ptr(), 1, null_mut()) },
            S::Poisoned
        );
    }
}

#[test]
fn handles_are_independent_across_threads() {
    let steps = if cfg!(miri) { 2 } else { 300 };
    let run = move || {
        let h = scenario();
        assert_eq!(
            unsafe { shearcell_cell_protocol_step(h.ptr(), steps, null_mut()) },
            S::Ok
        );
        hash(&h)
    };
    let sequential = run();
    let threads: Vec<_> = (0..2).map(|_| std::thread::spawn(run)).collect();
    for t in threads {
        assert_eq!(
            t.join().unwrap(),
            sequential,
            "same scene, same bits, any thread"
        );
    }
}

/// Raw handle that may cross threads (the library serialises access itself).
#[derive(Clone, Copy)]
struct Shared(*mut ShearcellCell);
unsafe impl Send for Shared {}

#[test]
fn concurrent_calls_on_one_handle_are_busy_not_a_data_race() {
    let h = stepped_lattice();
    let shared = Shared(h.ptr());
    let rounds = if cfg!(miri) { 5 } else { 2000 };
    let worker = move || {
        let shared = shared;
        let mut counts = [0usize; 2];
        for _ in 0..rounds {
            let mut x = 0;
            match unsafe { shearcell_cell_state_hash(shared.0, &mut x) } {
                S::Ok => counts[0] += 1,
                S::Busy => counts[1] += 1,
                other => panic!("unexpected {other:?}"),
            }
            let status = unsafe { shearcell_cell_step(shared.0, 1, null_mut()) };
            assert!(matches!(status, S::Ok | S::Busy), "{status:?}");
        }
        counts
    };
    let a = std::thread::spawn(worker);
    let b = std::thread::spawn(worker);
    let (ca, cb) = (a.join().unwrap(), b.join().unwrap());
    assert_eq!(ca[0] + ca[1], rounds);
    assert_eq!(cb[0] + cb[1], rounds);
    // The handle is intact afterwards.
    assert_eq!(
        unsafe { shearcell_cell_step(h.ptr(), 1, null_mut()) },
        S::Ok
    );
}
