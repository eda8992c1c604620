//! What the robot's sensors report after a step: IMU, encoders and motor torques, plus the
//! ground truth a real robot would not have (kept apart and named as such).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use tinker_shared::NUM_JOINTS;

use crate::config::SensorConfig;

/// The IMU on the torso (base_link origin).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Imu {
    /// Orientation body → world, unit quaternion `[w, x, y, z]`.
    pub orientation: [f64; 4],
    /// Angular velocity in the torso frame, rad/s.
    pub gyro: [f64; 3],
    /// Specific force in the torso frame, m/s² (reads +g upward at rest, like a real
    /// accelerometer).
    pub accel: [f64; 3],
}

/// Encoders and motor torques, in joint-table order.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointSensors {
    pub q: [f64; NUM_JOINTS],
    pub dq: [f64; NUM_JOINTS],
    /// Torque the driver applied, N·m (see `servo::applied_torque`).
    pub tau: [f64; NUM_JOINTS],
}

/// Simulator-only truth about the torso.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GroundTruth {
    /// Base-link origin in the world, m (z = height above the ground plane).
    pub base_position: [f64; 3],
    /// Base-link orientation, `[w, x, y, z]`.
    pub base_orientation: [f64; 4],
    /// Base-link origin velocity, world frame, m/s.
    pub base_linear_velocity: [f64; 3],
    /// Base angular velocity, world frame, rad/s.
    pub base_angular_velocity: [f64; 3],
}

/// What perception reports of the scene, relative to the robot in its heading frame (x forward
/// along the torso's heading, y left; see `perception.rs`). On the real robot a camera pipeline
/// fills this; in the simulator it comes from the scene's truth.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Exteroception {
    /// The ball and goal fields hold an observation (there is a field).
    pub ball_valid: bool,
    /// The opponent fields hold an observation (there is a second robot).
    pub opponent_valid: bool,
    /// Ball centre relative to the torso, m.
    pub ball_position: [f64; 2],
    /// Ball velocity (world velocity expressed in the heading frame), m/s.
    pub ball_velocity: [f64; 2],
    /// Centre of the mouth of the goal to score in, m.
    pub target_goal: [f64; 2],
    /// Centre of the mouth of the goal to defend, m.
    pub own_goal: [f64; 2],
    /// Opponent torso relative to the torso, m.
    pub opponent_position: [f64; 2],
    /// Opponent torso velocity in the heading frame, m/s.
    pub opponent_velocity: [f64; 2],
}

/// One sample of everything.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorReadings {
    /// Simulated time of the sample, s.
    pub time: f64,
    pub imu: Imu,
    pub joints: JointSensors,
    pub truth: GroundTruth,
    pub extero: Exteroception,
}

/// Seeded white noise on the measured channels. With all std = 0 it draws nothing.
#[derive(Debug, Clone)]
pub struct SensorNoise {
    config: SensorConfig,
    rng: ChaCha8Rng,
}

impl SensorNoise {
    pub fn new(config: &SensorConfig) -> Self {
        Self {
            config: config.clone(),
            rng: ChaCha8Rng::seed_from_u64(config.seed),
        }
    }

    fn add(rng: &mut ChaCha8Rng, std: f64, values: &mut [f64]) {
        if std > 0.0 {
            // std > 0 and finite is checked by `SimConfig::validate`.
            let normal = Normal::new(0.0, std).expect("validated noise std");
            for v in values {
                *v += normal.sample(rng);
            }
        }
    }

    /// Adds noise to the IMU rates and the encoders (not to orientation: a real IMU's attitude
    /// filter output drifts slowly rather than jitters, and is not modelled here).
    pub fn apply(&mut self, readings: &mut SensorReadings) {
        let c = &self.config;
        Self::add(&mut self.rng, c.gyro_noise, &mut readings.imu.gyro);
        Self::add(&mut self.rng, c.accel_noise, &mut readings.imu.accel);
        Self::add(
            &mut self.rng,
            c.joint_position_noise,
            &mut readings.joints.q,
        );
        Self::add(
            &mut self.rng,
            c.joint_velocity_noise,
            &mut readings.joints.dq,
        );
    }
}
