//! Stepping and measuring a loaded cell allocates nothing (a counting global allocator).

use shearcell_kernel::{ProtocolRun, SampleDef, Scenario, ShearProtocol};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_a_loaded_cell_allocates_nothing() {
    let def = SampleDef::scaled(Scenario::SpheresDense, 300);
    let mut cell = shearcell_tests::cell(&def.cell_def(), def.capacity());
    def.populate(&mut cell).unwrap();
    // A quick protocol: compress, switch friction on, shear.
    let protocol = ShearProtocol {
        load_change_time: 0.15,
        friction_start_time: 0.15,
        shear_start_time: 0.2,
        approach_velocity: 0.5,
        ..def.protocol()
    };
    let mut run = ProtocolRun::start(protocol, &mut cell).unwrap();
    while cell.time() < 0.21 {
        run.step(&mut cell).unwrap();
    }
    assert!(cell.diagnostics().pair_contacts > 300, "the cell is loaded");
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let builds = cell.neighbour_builds();
    let region = cell.central_region(0.8).unwrap();
    // At least 3000 steps and two neighbour-list rebuilds (bounded).
    let mut k = 0;
    while k < 3000 || (cell.neighbour_builds() < builds + 2 && k < 60_000) {
        run.step(&mut cell).unwrap();
        if k % 100 == 0 {
            std::hint::black_box(cell.measure(&region).unwrap());
        }
        k += 1;
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert!(
        cell.neighbour_builds() > builds,
        "the window includes neighbour-list rebuilds"
    );
    assert_eq!(
        after - before,
        0,
        "allocations while stepping and measuring"
    );
}
