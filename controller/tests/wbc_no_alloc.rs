//! A steady-state tick allocates nothing in our code: formulation build plus the reused
//! and reduced solve paths, counted with a global allocator. The one allocation left per
//! clarabel `solve()` is clarabel's own: its timer map re-inserts a sub-timer after the
//! reset at the start of every solve (clarabel 0.11.1, `SubTimersMap::start_subtimer`).
//! The tests pin that count exactly, so any new allocation fails them. (The dense path
//! sets up a solver every call by design and is not included.)

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::{atlas_samples, input_from, wide_limits, ReferenceQp};
use controller::wbc::{
    QpSolverSettings, ReducedSolve, ReusedSolve, SolvePath, WbcSettings, WholeBodyQp,
};
use nalgebra::{Vector2, Vector3};

/// Allocations clarabel's `solve()` makes itself (its timers), per call.
const CLARABEL_ALLOCATIONS_PER_SOLVE: usize = 1;

struct Counting;

// Counted per thread: the test harness and other tests allocate on their own threads
// at any moment (result printing, parallel tests), and those are not ours to count.
// Const-initialised thread-locals need no allocation of their own.
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in(f: impl FnOnce()) -> usize {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn reused_and_reduced_paths_allocate_only_inside_clarabel_solve() {
    let r = ReferenceQp::load();
    let qp = r.structured();
    let mut reused = ReusedSolve::new(QpSolverSettings::default());
    let mut reduced = ReducedSolve::new(QpSolverSettings::default());
    reused.solve(&qp).expect("setup tick");
    reduced.solve(&qp).expect("setup tick");
    let ticks = 10;
    let n = allocations_in(|| {
        for _ in 0..ticks {
            reused.solve(&qp).expect("solves");
        }
    });
    assert_eq!(n, ticks * CLARABEL_ALLOCATIONS_PER_SOLVE, "reused path");
    let mut solves = 0;
    let n = allocations_in(|| {
        for _ in 0..ticks {
            solves += reduced.solve(&qp).expect("solves").solves as usize;
        }
    });
    assert_eq!(n, solves * CLARABEL_ALLOCATIONS_PER_SOLVE, "reduced path");
}

#[test]
fn a_whole_tick_from_input_to_contact_wrenches_allocates_only_inside_clarabel_solve() {
    let sample = &atlas_samples()[0];
    let mut input = input_from(sample, Vector3::new(5.0, 0.0, 0.0));
    input.feet[0].cop_desired_sole = Some(Vector2::new(0.02, 0.0));
    let mut settings = WbcSettings::default();
    settings.solver.path = SolvePath::Reduced;
    let mut wbc = WholeBodyQp::new(settings, wide_limits(), common::NV).expect("setup");
    wbc.solve(&input).expect("setup tick");
    let mut solves = 0;
    let n = allocations_in(|| {
        for k in 0..10 {
            input.momentum_rate_linear_desired.y = k as f64;
            solves += wbc.solve(&input).expect("solves").qp.solves as usize;
        }
    });
    assert_eq!(n, solves * CLARABEL_ALLOCATIONS_PER_SOLVE);
    // Building the QP alone allocates nothing at all.
    let n = allocations_in(|| {
        wbc.build(&input).expect("builds");
    });
    assert_eq!(n, 0, "formulation build");
}
