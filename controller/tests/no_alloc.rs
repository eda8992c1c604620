//! The tick allocates nothing after warm-up: a counting global allocator proves it.

mod common;

use std::sync::atomic::Ordering;

use common::ALLOCATIONS;

#[global_allocator]
static GLOBAL: common::Counting = common::Counting;

/// A walking network that reads the walk command (and acts nothing).
struct Commanded;

impl tinker_controller::Policy for Commanded {
    fn name(&self) -> &str {
        "commanded"
    }
    fn act(
        &mut self,
        _obs: &[f32; tinker_controller::observation::OBS_DIM],
        a: &mut [f32; tinker_shared::NUM_JOINTS],
    ) {
        a.fill(0.0);
    }
    fn layout(&self) -> tinker_controller::observation::ObservationLayout {
        tinker_controller::observation::ObservationLayout::Commanded
    }
}

/// One test for both walking networks' layouts: the counter is the process's, so two tests
/// running side by side would count each other's warm-up.
#[test]
fn tick_allocates_nothing_in_steady_state() {
    every_path_without_allocating(common::controller());
    // A commanded walk: the law's command made of the plan every tick.
    every_path_without_allocating(tinker_controller::Controller::new(
        tinker_controller::TickConfig::default(),
        Box::new(Commanded),
        Box::new(tinker_controller::ZeroPolicy),
    ));
}

/// Runs `c` through every path of the tick (standing, falling, fallen, bad input, back up, the
/// ball all round, a get-up retry) and checks nothing was allocated after warm-up.
fn every_path_without_allocating(mut c: tinker_controller::Controller) {
    common::count_this_thread();
    assert!(
        c.config().plan.is_some_and(|p| p.give_way.is_some()),
        "giving way is on, so the ball phase runs it"
    );
    // Pre-build the inputs: standing, falling, fallen, bad, back up, and down long enough for
    // a get-up retry — every path of the tick.
    let mut states = Vec::new();
    for k in 1..=3700u64 {
        let s = match (k / 100) % 5 {
            _ if k > 3000 => common::tilted(k, 90.0),
            0 => common::standing(k),
            // The ball seen, all round the robot: every phase of the planned approach.
            4 => common::with_ball(common::standing(k), k),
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
    let mut planned_ticks = 0;
    for s in &states[200..] {
        let cmd = common::tick(&mut c, s);
        checksum += cmd.q_target[0];
        planned_ticks += usize::from(c.last_plan().is_some());
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert!(checksum.is_finite());
    assert!(c.stats().posture_switches >= 4, "{:?}", c.stats());
    assert!(c.stats().damping_ticks > 0);
    assert!(c.stats().getup_retries > 0, "{:?}", c.stats());
    assert!(planned_ticks > 0, "the plan ran");
    assert_eq!(
        after - before,
        0,
        "the tick allocated {} times in 3500 ticks",
        after - before
    );
}
