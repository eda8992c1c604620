//! Synthetic states for tick tests.
#![allow(dead_code)]

use tinker_controller::{Controller, TickConfig, TickInput, ZeroPolicy};
use tinker_shared::{JointCommand, RobotState};

pub const PERIOD: u64 = 10_000_000;

pub fn controller() -> Controller {
    Controller::new(
        TickConfig::default(),
        Box::new(ZeroPolicy),
        Box::new(ZeroPolicy),
    )
}

/// An upright robot standing in the nominal pose, sample `seq` published at `seq` periods.
pub fn standing(seq: u64) -> RobotState {
    let mut s = RobotState::zeroed();
    s.seq = seq;
    s.publish_time_ns = seq * PERIOD;
    s.joint_q = tinker_shared::joints::nominal_pose();
    s.base_height = 0.31;
    s
}

/// The same robot tilted by `deg` about its x axis.
pub fn tilted(seq: u64, deg: f64) -> RobotState {
    let mut s = standing(seq);
    let h = deg.to_radians() / 2.0;
    s.imu_orientation = [h.cos(), h.sin(), 0.0, 0.0];
    s
}

/// One tick on `state` at its own publish time (+1 ms).
pub fn tick(c: &mut Controller, state: &RobotState) -> JointCommand {
    c.tick(&TickInput {
        state: Some(state),
        now_ns: state.publish_time_ns + 1_000_000,
        tick: state.seq,
        missed_ticks: 0,
    })
}

/// A global allocator that counts allocations (declare it with `#[global_allocator]` in a test
/// binary of its own: the count is process-wide).
pub struct Counting;

pub static ALLOCATIONS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        unsafe { std::alloc::System.realloc(ptr, layout, new_size) }
    }
}
