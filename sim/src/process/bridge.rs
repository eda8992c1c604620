//! Between the simulated hardware and the wire: sensor readings → `RobotState`,
//! `JointCommand` → servo commands. The hardware bridge on the real robot does the same job.

use tinker_shared::messages::{WireServoMode, state_flags};
use tinker_shared::{JointCommand, LAYOUT_VERSION, NUM_JOINTS, RobotState};

use crate::robot::sensors::SensorReadings;
use crate::robot::servo::{ServoCommand, ServoMode};

/// Why a command from the wire was not applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WireError {
    #[error("command layout version {found}, this simulator speaks {expected}")]
    Layout { found: u32, expected: u32 },
    #[error("command has unknown servo mode code {0}")]
    Mode(u32),
}

/// Fills a `RobotState` from a sensor sample. Timestamps are the caller's (CLOCK_MONOTONIC).
pub fn state_from_readings(r: &SensorReadings, seq: u64, sample_time_ns: u64) -> RobotState {
    let mut s = RobotState::zeroed();
    s.layout_version = LAYOUT_VERSION;
    s.flags = state_flags::BASE_IS_GROUND_TRUTH;
    s.seq = seq;
    s.robot_time_ns = (r.time * 1e9).round() as u64;
    s.sample_time_ns = sample_time_ns;
    s.imu_orientation = r.imu.orientation;
    s.imu_gyro = r.imu.gyro;
    s.imu_accel = r.imu.accel;
    s.joint_q = r.joints.q;
    s.joint_dq = r.joints.dq;
    s.joint_tau = r.joints.tau;
    s.base_height = r.truth.base_position[2];
    s.base_linear_velocity = r.truth.base_linear_velocity;
    let e = &r.extero;
    if e.ball_valid {
        s.flags |= state_flags::BALL_VALID;
        s.ball_position = e.ball_position;
        s.ball_velocity = e.ball_velocity;
        s.target_goal = e.target_goal;
        s.own_goal = e.own_goal;
    }
    if e.opponent_valid {
        s.flags |= state_flags::OPPONENT_VALID;
        s.opponent_position = e.opponent_position;
        s.opponent_velocity = e.opponent_velocity;
    }
    s
}

/// Decodes a wire command into the servo mode and ten servo commands (values are checked by
/// `SimWorld::set_commands`).
pub fn servo_commands(
    cmd: &JointCommand,
) -> Result<(ServoMode, [ServoCommand; NUM_JOINTS]), WireError> {
    if cmd.layout_version != LAYOUT_VERSION {
        return Err(WireError::Layout {
            found: cmd.layout_version,
            expected: LAYOUT_VERSION,
        });
    }
    let mode = match WireServoMode::from_code(cmd.mode) {
        Some(WireServoMode::Active) => ServoMode::Active,
        Some(WireServoMode::Damping) => ServoMode::Damping,
        Some(WireServoMode::ZeroTorque) => ServoMode::ZeroTorque,
        None => return Err(WireError::Mode(cmd.mode)),
    };
    let mut out = [ServoCommand::default(); NUM_JOINTS];
    for (i, c) in out.iter_mut().enumerate() {
        *c = ServoCommand {
            q_target: cmd.q_target[i],
            dq_target: cmd.dq_target[i],
            kp: cmd.kp[i],
            kd: cmd.kd[i],
            tau_ff: cmd.tau_ff[i],
        };
    }
    Ok((mode, out))
}

/// The wire code of a servo mode.
pub fn wire_mode(mode: ServoMode) -> WireServoMode {
    match mode {
        ServoMode::Active => WireServoMode::Active,
        ServoMode::Damping => WireServoMode::Damping,
        ServoMode::ZeroTorque => WireServoMode::ZeroTorque,
    }
}
