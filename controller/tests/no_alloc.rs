//! The tick allocates nothing after warm-up: a counting global allocator proves it.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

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
fn tick_allocates_nothing_in_steady_state() {
    let mut c = common::controller();
    // Pre-build the inputs: standing, falling, fallen, bad, back up — every path of the tick.
    let mut states = Vec::new();
    for k in 1..=3000u64 {
        let s = match (k / 100) % 5 {
            0 | 4 => common::standing(k),
            1 | 2 => common::tilted(k, 60.0),
            _ => {
                let mut s = common::standing(k);
                s.imu_gyro[0] = f64::NAN;
                s
            }
        };
        states.push(s);
    }
    for s in &states[..200] {
        common::tick(&mut c, s);
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut checksum = 0.0;
    for s in &states[200..] {
        let cmd = common::tick(&mut c, s);
        checksum += cmd.q_target[0];
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert!(checksum.is_finite());
    assert!(c.stats().posture_switches >= 4, "{:?}", c.stats());
    assert!(c.stats().damping_ticks > 0);
    assert_eq!(
        after - before,
        0,
        "the tick allocated {} times in 2800 ticks",
        after - before
    );
}
