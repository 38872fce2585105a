//! The preview inverse never allocates after construction: a counting global allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use stinv::plants::linear::mimo::{MimoPlant, MimoStateSpace};
use stinv::plants::linear::DiscretePlant;
use stinv::preview::{MimoPreviewInverse, PreviewInverse};

/// The system allocator, counting the allocations and reallocations of each thread (the test
/// harness's own threads allocate at times of their own: a process-wide count made the test
/// fail about one run in two).
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: no count (and no panic) while a thread's locals are torn down.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

/// This thread's allocations so far.
fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn push_and_reset_never_allocate() {
    // A zero at 2 (delay 1) and a plant with stable and complex unstable zeros (delay 2).
    let small = DiscretePlant::from_tf(&[1.0, -2.0], &[1.0, -1.3, 0.4], 0.01).unwrap();
    let mixed = DiscretePlant::from_tf(
        &[1.0, -3.3, 3.4, -0.75],
        &[1.0, -1.9, 1.48, -0.47, -0.02, 0.03],
        0.01,
    )
    .unwrap();
    for plant in [small, mixed] {
        let mut inv = PreviewInverse::new(&plant, 50).unwrap();
        let before = allocations();
        let mut outputs = 0usize;
        let mut sum = 0.0;
        for k in 0..100_000u32 {
            let y = (f64::from(k) * 1e-3).sin();
            if let Some(u) = inv.push(y).unwrap() {
                outputs += 1;
                sum += u;
            }
            if k == 60_000 {
                inv.reset();
            }
        }
        // A rejected sample is an error value: no allocation either.
        assert!(inv.push(f64::NAN).is_err());
        let after = allocations();
        assert!(outputs > 99_000 && sum.is_finite());
        assert_eq!(after - before, 0, "{} allocations", after - before);
    }
}

#[test]
fn the_mimo_push_and_reset_never_allocate() {
    // Delays (1, 2), a zero at 1.91 and one at -0.41 (stable and unstable parts both).
    let ss = MimoStateSpace::from_rows(
        &[
            vec![0.5, 0.1, 0.0, 0.0, 0.2],
            vec![0.0, 0.3, 1.0, 0.0, 0.0],
            vec![0.0, 0.0, 0.6, 0.2, 0.0],
            vec![0.1, 0.0, 0.0, 0.7, 0.0],
            vec![0.0, 0.0, 0.3, 0.0, -0.4],
        ],
        &[
            vec![1.0, 0.0],
            vec![0.0, 0.0],
            vec![0.0, 1.0],
            vec![0.5, 0.0],
            vec![0.0, 0.3],
        ],
        &[
            vec![1.0, 0.0, 0.0, -1.5, 0.0],
            vec![0.0, 1.0, 0.0, 0.0, 0.0],
        ],
        &[],
    )
    .unwrap();
    let plant = MimoPlant::discrete(ss, 0.01).unwrap();
    assert_eq!(plant.relative_degrees(), &[1, 2]);
    let mut inv = MimoPreviewInverse::new(&plant, 50).unwrap();
    let before = allocations();
    let mut outputs = 0usize;
    let mut sum = 0.0;
    for k in 0..100_000u32 {
        let t = f64::from(k) * 1e-3;
        if let Some(u) = inv.push(&[t.sin(), t.cos()]).unwrap() {
            outputs += 1;
            sum += u[0] + u[1];
        }
        if k == 60_000 {
            inv.reset();
        }
    }
    // Rejected samples are error values: no allocation either.
    assert!(inv.push(&[f64::NAN, 0.0]).is_err());
    assert!(inv.push(&[0.0]).is_err());
    let after = allocations();
    assert!(outputs > 99_000 && sum.is_finite());
    assert_eq!(after - before, 0, "{} allocations", after - before);
}
