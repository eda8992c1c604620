//! Synthetic states for tick tests.
#![allow(dead_code)]

use tinker_controller::app::shipped_asset;
use tinker_controller::onnx::{Runtime, load_policy};
use tinker_controller::{Controller, Policy, TickConfig, TickInput, ZeroPolicy};
use tinker_shared::joints::JOINTS;
use tinker_shared::{JointCommand, RobotState};

pub const PERIOD: u64 = 10_000_000;

pub fn controller() -> Controller {
    Controller::new(
        TickConfig::default(),
        Box::new(ZeroPolicy),
        Box::new(ZeroPolicy),
    )
}

/// A shipped policy (`assets/policies/…`), which must load on the allocation-free MLP.
pub fn shipped_policy(relative: &str) -> Box<dyn Policy> {
    let path = shipped_asset(relative);
    let (policy, runtime) = load_policy(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        runtime,
        Runtime::FastMlp,
        "{} must run on the allocation-free MLP",
        path.display()
    );
    policy
}

/// The controller as a match runs it: walking, with the shipped BSKN and FRN.
pub fn shipped_controller() -> Controller {
    use tinker_controller::app::{DEFAULT_BSKN, DEFAULT_FRN};
    Controller::new(
        TickConfig::walking(),
        shipped_policy(DEFAULT_BSKN),
        shipped_policy(DEFAULT_FRN),
    )
}

/// What may reach a motor: finite, inside the joint's limits, non-negative gains, a real mode.
pub fn assert_safe(cmd: &JointCommand) {
    assert!(cmd.joint_floats().all(f64::is_finite), "{cmd:?}");
    assert!(cmd.blend.is_finite() && (0.0..=1.0).contains(&cmd.blend));
    for (i, j) in JOINTS.iter().enumerate() {
        assert!(
            cmd.q_target[i] >= j.lower && cmd.q_target[i] <= j.upper,
            "{}: {}",
            j.name,
            cmd.q_target[i]
        );
        assert!(cmd.kp[i] >= 0.0 && cmd.kd[i] >= 0.0);
    }
    assert!(tinker_shared::messages::WireServoMode::from_code(cmd.mode).is_some());
}

/// Ticks on each of `states` (whatever they hold) and checks every command is safe.
pub fn feed_safely(c: &mut Controller, states: &[RobotState]) {
    for (k, s) in states.iter().enumerate() {
        let cmd = c.tick(&TickInput {
            state: Some(s),
            now_ns: s.publish_time_ns.saturating_add(1_000_000),
            tick: k as u64 + 2,
            missed_ticks: 0,
        });
        assert_safe(&cmd);
    }
}

/// `s` with the ball seen 1.5 m away, at a bearing that turns with `k`, and both goals known;
/// on every third `k` the opponent is seen 0.2 m from the ball: every phase of the planned
/// approach, giving way included, comes up as `k` runs.
pub fn with_ball(mut s: RobotState, k: u64) -> RobotState {
    use tinker_shared::messages::state_flags;
    let a = k as f64 * 0.37;
    s.flags |= state_flags::BALL_VALID;
    s.ball_position = [1.5 * a.cos(), 1.5 * a.sin()];
    s.target_goal = [3.0, 0.5];
    s.own_goal = [-3.0, 0.5];
    if k.is_multiple_of(3) {
        s.flags |= state_flags::OPPONENT_VALID;
        s.opponent_position = [s.ball_position[0] + 0.2, s.ball_position[1]];
    }
    s
}

/// Cases per property over inputs from outside: `TINKER_FUZZ_CASES` if set (the long pass in
/// BENCHMARKS), else `default` (the short pass CI runs).
pub fn fuzz_cases(default: u32) -> u32 {
    std::env::var("TINKER_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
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

/// A global allocator that counts the allocations of the threads that asked for it
/// ([`count_this_thread`]; declare it with `#[global_allocator]` in a test binary of its own).
/// Only those threads: the test harness's own threads allocate when they like, and counting
/// them made the tests fail now and then (2–5 of 20 runs) with allocations the tick never made.
pub struct Counting;

pub static ALLOCATIONS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

thread_local! {
    static COUNTED_THREAD: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// From now on, the calling thread's allocations are counted in [`ALLOCATIONS`].
pub fn count_this_thread() {
    COUNTED_THREAD.with(|c| c.set(true));
}

fn counted() -> bool {
    COUNTED_THREAD.try_with(|c| c.get()).unwrap_or(false)
}

unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        if counted() {
            ALLOCATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        if counted() {
            ALLOCATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        unsafe { std::alloc::System.realloc(ptr, layout, new_size) }
    }
}
