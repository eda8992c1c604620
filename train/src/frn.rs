//! The fall-recovery task (FRN).
//!
//! Episodes (10 s) start lying on the back, front or a side with random joint angles, or
//! standing and knocked down by a push. The oscillator runs in recovery mode (d_h = 0, k ×1.25).
//!
//! Reward per step, the paper's two terms plus one:
//! - R_up = u·v, the torso's up axis against world up (1 upright, 0 on a side);
//! - R_act = −2 if u·v < 0.7, else −0.3·Σ|u_i| (u = filtered action);
//! - R_height = clamp((z − 0.15) / 0.16, 0, 1), the torso-origin height from lying (0.15 m) to
//!   standing (0.31 m). Added because with R_up + R_act alone PPO settles in a half-up "sit"
//!   (tilt 25–34°, torso 0.20–0.24 m) and never leaves the assist: R_up = cos(tilt) is flat near
//!   upright, so the last 30° pay less than they cost in action (measured, STACK.md A8: three runs
//!   stalled at 60–70 N; with this term the assist reached 0 after ~7 M steps).
//!
//! Assist: an upward force on the torso, from 90 N (A7: 85–90 N lifts the robot from every side
//! with the crouch held; above the 96.9 N weight it floats) lowered by a success-driven
//! curriculum: −10 N whenever an iteration's upright share (steps with u·v > 0.9) exceeds 0.7.

use std::f64::consts::FRAC_PI_2;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use tinker_controller::TickConfig;
use tinker_controller::observation::gravity_in_body;
use tinker_shared::NUM_JOINTS;
use tinker_sim::{Placement, SensorReadings, SimWorld};

use crate::env::{Task, recovery_config};

/// Shared curriculum state: the current assist force, N.
#[derive(Debug, Clone)]
pub struct Assist(pub std::sync::Arc<std::sync::atomic::AtomicU32>);

impl Assist {
    pub fn new(newtons: f32) -> Self {
        Self(std::sync::Arc::new(std::sync::atomic::AtomicU32::new(
            newtons.to_bits(),
        )))
    }
    pub fn get(&self) -> f32 {
        f32::from_bits(self.0.load(std::sync::atomic::Ordering::Relaxed))
    }
    pub fn set(&self, newtons: f32) {
        self.0
            .store(newtons.to_bits(), std::sync::atomic::Ordering::Relaxed);
    }
}

/// Per-step figures the curriculum and the logs use.
#[derive(Debug, Clone, Copy, Default)]
pub struct FrnStepInfo {
    pub upright: bool,
}

pub struct FrnTask {
    pub assist: Assist,
    /// Whether this episode starts standing and is pushed over.
    knock_down: Option<[f64; 3]>,
    pub upright_steps: u64,
    pub steps: u64,
    /// Share of episodes that start standing and get knocked down.
    pub knock_down_share: f64,
    pub height_weight: f32,
}

impl FrnTask {
    pub fn new(assist: Assist) -> Self {
        Self {
            assist,
            knock_down: None,
            upright_steps: 0,
            steps: 0,
            knock_down_share: 0.25,
            height_weight: 1.0,
        }
    }
}

/// R_up = torso up axis · world up.
pub fn uprightness(r: &SensorReadings) -> f64 {
    -gravity_in_body(r.imu.orientation)[2]
}

impl Task for FrnTask {
    fn reset(&mut self, world: &mut SimWorld, rng: &mut ChaCha8Rng) {
        let mut joints = tinker_shared::joints::nominal_pose();
        let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        if rng.random_bool(self.knock_down_share) {
            // Standing, then a knock-down push (A7: ~1.25x the measured thresholds).
            for (q, j) in joints.iter_mut().zip(tinker_shared::JOINTS.iter()) {
                *q = j.clamp(*q + rng.random_range(-0.05..0.05));
            }
            world.place(&Placement {
                joints,
                yaw,
                ..Placement::default()
            });
            let dir = rng.random_range(0..4);
            let j = match dir {
                0 => [0.0, 10.0, 0.0],
                1 => [0.0, -10.0, 0.0],
                2 => [5.0, 0.0, 0.0],
                _ => [-5.0, 0.0, 0.0],
            };
            self.knock_down = Some(j);
        } else {
            for (q, j) in joints.iter_mut().zip(tinker_shared::JOINTS.iter()) {
                *q = j.clamp(*q + rng.random_range(-0.3..0.3));
            }
            let tilt = FRAC_PI_2 + rng.random_range(-0.25..0.25);
            let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let (roll, pitch) = if rng.random_bool(0.5) {
                (side * tilt, 0.0)
            } else {
                (0.0, side * tilt)
            };
            world.place(&Placement {
                joints,
                yaw,
                roll,
                pitch,
                clearance: 0.02,
                ..Placement::default()
            });
            self.knock_down = None;
        }
    }

    fn before_step(&mut self, world: &mut SimWorld, step: u32) {
        world.set_sustained_force([0.0, 0.0, self.assist.get() as f64]);
        if step == 20
            && let Some(j) = self.knock_down
        {
            world.push(j);
        }
    }

    fn reward(&mut self, r: &SensorReadings, u: &[f64; NUM_JOINTS]) -> (f32, bool) {
        let up = uprightness(r);
        let act = if up < 0.7 {
            -2.0
        } else {
            -0.3 * u.iter().map(|v| v.abs()).sum::<f64>()
        };
        let z = r.truth.base_position[2];
        let height = ((z - 0.15) / 0.16).clamp(0.0, 1.0);
        self.steps += 1;
        if up > 0.9 {
            self.upright_steps += 1;
        }
        (
            (up + act) as f32 + self.height_weight * height as f32,
            false,
        )
    }

    fn tick_config(&self) -> TickConfig {
        recovery_config()
    }
}
