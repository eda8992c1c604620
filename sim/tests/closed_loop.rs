//! The real controller tick closing the loop on the simulator in one process (no IPC):
//! the zero-residual stand holds, a push knocks Tinker over and the posture machine notices.

mod common;

use tinker_controller::posture::{self, Posture};
use tinker_controller::{Controller, TickConfig, TickInput, ZeroPolicy};
use tinker_shared::messages::WirePosture;
use tinker_shared::{JOINTS, JointCommand};
use tinker_sim::SimWorld;
use tinker_sim::process::bridge;

const PERIOD_NS: u64 = 10_000_000;

struct Loop {
    world: SimWorld,
    controller: Controller,
    k: u64,
}

impl Loop {
    fn new() -> Self {
        Self {
            world: common::world(),
            controller: Controller::new(
                TickConfig::default(),
                Box::new(ZeroPolicy),
                Box::new(ZeroPolicy),
            ),
            k: 0,
        }
    }

    /// One control period: state k → tick → command applied → physics step.
    fn period(&mut self) -> (JointCommand, bool) {
        self.k += 1;
        let now = self.k * PERIOD_NS;
        let mut state = bridge::state_from_readings(self.world.readings(), self.k, now);
        state.publish_time_ns = now;
        let raw_fallen = posture::is_fallen_raw(state.imu_orientation, state.base_height);
        let cmd = self.controller.tick(&TickInput {
            state: Some(&state),
            now_ns: now,
            tick: self.k,
            missed_ticks: 0,
        });
        let (mode, servo) = bridge::servo_commands(&cmd).expect("the controller speaks our layout");
        self.world
            .set_commands(mode, &servo)
            .expect("the controller sends valid commands");
        self.world.step();
        (cmd, raw_fallen)
    }
}

#[test]
fn zero_policy_stand_holds_ten_seconds() {
    let mut l = Loop::new();
    let mut max_tilt: f64 = 0.0;
    for _ in 0..1000 {
        let (cmd, _) = l.period();
        assert_eq!(cmd.posture, WirePosture::Standing as u32);
        for (i, j) in JOINTS.iter().enumerate() {
            assert!(cmd.q_target[i] >= j.lower && cmd.q_target[i] <= j.upper);
        }
        max_tilt = max_tilt.max(posture::tilt_deg(l.world.readings().imu.orientation));
    }
    assert!(max_tilt < 5.0, "max tilt {max_tilt}");
    assert_eq!(l.controller.stats().rejected.total(), 0);
}

#[test]
fn push_knocks_it_over_and_the_fsm_reports_fallen_on_the_third_raw_tick() {
    let mut l = Loop::new();
    for _ in 0..100 {
        l.period();
    }
    l.world.push([0.0, 10.0, 0.0]);
    let mut raw_streak = 0;
    let mut switched_at_streak = None;
    for _ in 0..300 {
        let (cmd, raw) = l.period();
        raw_streak = if raw { raw_streak + 1 } else { 0 };
        if cmd.posture == WirePosture::Fallen as u32 && switched_at_streak.is_none() {
            switched_at_streak = Some(raw_streak);
        }
    }
    assert_eq!(
        switched_at_streak,
        Some(3),
        "fallen exactly on the 3rd consecutive raw-fallen tick"
    );
    assert_eq!(l.controller.posture(), Posture::Fallen);
    assert_eq!(l.controller.stats().posture_switches, 1);
}
