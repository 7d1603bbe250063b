//! The evaluation hot path (assemble K, modal solve, KED) allocates nothing: checked with
//! a counting global allocator around repeated evaluations.

use mountopt::analysis::evaluate;
use mountopt::modal::ModalSolver;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // Count only on the thread under test (the harness's own threads allocate freely).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn evaluate_does_not_allocate() {
    let p = mountopt::problem::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/thesis.toml"),
    )
    .unwrap();
    let solver = ModalSolver::new(&p.mass_matrix()).unwrap();
    let cg = p.powertrain.cg;
    let mut layout = p.layout.clone();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    let mut acc = 0.0;
    for i in 0..100 {
        layout.mounts[0].rates.x = 1.5e5 + i as f64;
        let (modal, ked) = evaluate(&solver, &layout, &cg);
        acc += modal.frequencies_hz[0] + ked[(0, 0)];
    }
    COUNTING.with(|c| c.set(false));
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(acc.is_finite());
    // The counter works: a deliberate allocation is seen.
    COUNTING.with(|c| c.set(true));
    let v = std::hint::black_box(vec![1u8; 16]);
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst) - after, 1);
    drop(v);
    assert_eq!(
        after - before,
        0,
        "the hot path allocated {} times",
        after - before
    );
}
