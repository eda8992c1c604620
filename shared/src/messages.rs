//! The two messages on the wire: `RobotState` (robot → controller) and `JointCommand`
//! (controller → robot). Fixed size, `#[repr(C)]`, plain numbers only, so iceoryx2 can hand them
//! across processes without copying or serialising.
//!
//! Every message carries [`LAYOUT_VERSION`]; iceoryx2 also compares the type name (which embeds
//! the version), size and alignment when a port opens a service, so a process built with another
//! layout is refused at connect time, and a sample whose `layout_version` field disagrees is
//! rejected and counted at read time. Timestamps are CLOCK_MONOTONIC nanoseconds, so every hop
//! can be timed by subtraction on one machine.

use bytemuck::{Pod, Zeroable};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::joints::NUM_JOINTS;

/// Bumped whenever either message changes shape or meaning.
pub const LAYOUT_VERSION: u32 = 4;

/// `RobotState::flags` bits.
pub mod state_flags {
    /// Base height and linear velocity are ground truth (simulator), not an estimate.
    pub const BASE_IS_GROUND_TRUTH: u32 = 1 << 0;
    /// The exteroception block (ball, goals, opponent) holds a valid observation.
    pub const BALL_VALID: u32 = 1 << 1;
    /// The opponent fields hold a valid observation.
    pub const OPPONENT_VALID: u32 = 1 << 2;
    /// The servos are not following commands (watchdog ramp or damping).
    pub const SERVOS_DEGRADED: u32 = 1 << 3;
}

/// Servo mode codes, as carried in `JointCommand::mode` and `RobotState::servo_mode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum WireServoMode {
    Active = 0,
    Damping = 1,
    ZeroTorque = 2,
}

impl WireServoMode {
    /// Decodes a wire code; unknown codes are `None` (and must be treated as a bad sample).
    pub fn from_code(code: u32) -> Option<Self> {
        match code {
            0 => Some(Self::Active),
            1 => Some(Self::Damping),
            2 => Some(Self::ZeroTorque),
            _ => None,
        }
    }
}

/// Posture codes, as carried in `JointCommand::posture`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum WirePosture {
    Standing = 0,
    Fallen = 1,
}

impl WirePosture {
    /// The name a status line shows for a posture code (any code but `Fallen` stands).
    pub fn name_of(code: u32) -> &'static str {
        if code == Self::Fallen as u32 {
            "fallen"
        } else {
            "standing"
        }
    }
}

/// Policy codes, as carried in `JointCommand::active_policy`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum WirePolicy {
    /// Ball seeking and kicking (standing).
    Bskn = 0,
    /// Fall recovery (fallen).
    Frn = 1,
}

impl WirePolicy {
    /// The name a status line shows for a policy code (any code but `Frn` is the BSKN slot).
    pub fn name_of(code: u32) -> &'static str {
        if code == Self::Frn as u32 {
            "FRN"
        } else {
            "BSKN"
        }
    }
}

/// What the robot (simulator or hardware bridge) reports every physics step or control period.
#[repr(C)]
// `Pod` proves at compile time that there is no padding, so a state is its bytes: the
// recorder writes them and the replay compares them (`layout.rs` names every field).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("tinker::RobotState/v4")]
pub struct RobotState {
    pub layout_version: u32,
    /// `state_flags` bits.
    pub flags: u32,
    /// Increments by one per published state.
    pub seq: u64,
    /// Robot time of the sample (simulated time in the sim), ns.
    pub robot_time_ns: u64,
    /// CLOCK_MONOTONIC when the sensors were sampled, ns.
    pub sample_time_ns: u64,
    /// CLOCK_MONOTONIC just before publishing, ns.
    pub publish_time_ns: u64,
    /// IMU orientation body → world, `[w, x, y, z]`.
    pub imu_orientation: [f64; 4],
    /// IMU angular velocity, torso frame, rad/s.
    pub imu_gyro: [f64; 3],
    /// IMU specific force, torso frame, m/s².
    pub imu_accel: [f64; 3],
    /// Joint positions, rad, joint-table order.
    pub joint_q: [f64; NUM_JOINTS],
    /// Joint velocities, rad/s.
    pub joint_dq: [f64; NUM_JOINTS],
    /// Joint torques, N·m.
    pub joint_tau: [f64; NUM_JOINTS],
    /// Torso origin height above the ground, m (flag says truth or estimate).
    pub base_height: f64,
    /// Torso origin velocity, world frame, m/s.
    pub base_linear_velocity: [f64; 3],
    /// Ball position relative to the torso, in the torso's heading frame (x forward, y left), m.
    pub ball_position: [f64; 2],
    /// Ball velocity in the heading frame, m/s.
    pub ball_velocity: [f64; 2],
    /// Centre of the goal to score in, heading frame, m.
    pub target_goal: [f64; 2],
    /// Centre of the goal to defend, heading frame, m.
    pub own_goal: [f64; 2],
    /// Opponent torso position, heading frame, m.
    pub opponent_position: [f64; 2],
    /// Opponent torso velocity, heading frame, m/s.
    pub opponent_velocity: [f64; 2],
    /// The servo mode the robot is actually in (`WireServoMode` code; the watchdog may differ
    /// from what was commanded).
    pub servo_mode: u32,
    /// Random per start of the robot process: a new session restarts `seq` legitimately, while a
    /// seq that goes backwards within one session is a fault.
    pub session: u32,
    /// `seq` of the last command the robot applied (0 = none yet).
    pub last_command_seq: u64,
    /// Commands applied so far.
    pub commands_applied: u64,
    /// Commands refused so far (bad layout, non-finite, stale, second publisher…).
    pub commands_rejected: u64,
}

/// What the controller sends back: one MIT-mode command per joint plus telemetry.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("tinker::JointCommand/v4")]
pub struct JointCommand {
    pub layout_version: u32,
    /// `WireServoMode` code.
    pub mode: u32,
    /// Increments by one per published command.
    pub seq: u64,
    /// Random per start of the controller process: a restarted controller's seq restarts at 1.
    pub session: u32,
    pub reserved: u32,
    /// `seq` of the state this command answers (0 = none).
    pub state_seq: u64,
    /// `publish_time_ns` of that state.
    pub state_publish_time_ns: u64,
    /// CLOCK_MONOTONIC when the controller read that state, ns.
    pub state_read_time_ns: u64,
    /// CLOCK_MONOTONIC just before publishing, ns.
    pub publish_time_ns: u64,
    /// Position targets, rad.
    pub q_target: [f64; NUM_JOINTS],
    /// Velocity targets, rad/s.
    pub dq_target: [f64; NUM_JOINTS],
    /// Stiffness, N·m/rad.
    pub kp: [f64; NUM_JOINTS],
    /// Damping, N·m·s/rad.
    pub kd: [f64; NUM_JOINTS],
    /// Feed-forward torque, N·m.
    pub tau_ff: [f64; NUM_JOINTS],
    // Telemetry.
    /// `WirePosture` code.
    pub posture: u32,
    /// `WirePolicy` code of the incoming (or only) policy.
    pub active_policy: u32,
    /// Share of the incoming policy in the blended action, 0..1 (1 = no switch in progress).
    pub blend: f64,
    /// Controller tick index.
    pub tick: u64,
    /// Wall time of the tick's computation, ns.
    pub compute_ns: u64,
    /// Ticks skipped because the loop woke late, so far.
    pub missed_ticks: u64,
    /// How late this tick's wake-up was against its deadline, ns (0 in lockstep).
    pub wake_lateness_ns: u64,
    /// States rejected by input checks, so far.
    pub rejected_states: u64,
}

impl RobotState {
    /// An all-zero state of the current layout (identity orientation).
    pub const fn zeroed() -> Self {
        Self {
            layout_version: LAYOUT_VERSION,
            flags: 0,
            seq: 0,
            robot_time_ns: 0,
            sample_time_ns: 0,
            publish_time_ns: 0,
            imu_orientation: [1.0, 0.0, 0.0, 0.0],
            imu_gyro: [0.0; 3],
            imu_accel: [0.0; 3],
            joint_q: [0.0; NUM_JOINTS],
            joint_dq: [0.0; NUM_JOINTS],
            joint_tau: [0.0; NUM_JOINTS],
            base_height: 0.0,
            base_linear_velocity: [0.0; 3],
            ball_position: [0.0; 2],
            ball_velocity: [0.0; 2],
            target_goal: [0.0; 2],
            own_goal: [0.0; 2],
            opponent_position: [0.0; 2],
            opponent_velocity: [0.0; 2],
            servo_mode: WireServoMode::Active as u32,
            session: 0,
            last_command_seq: 0,
            commands_applied: 0,
            commands_rejected: 0,
        }
    }

    /// Every floating-point field, for finiteness checks.
    pub fn floats(&self) -> impl Iterator<Item = f64> + '_ {
        self.imu_orientation
            .iter()
            .chain(&self.imu_gyro)
            .chain(&self.imu_accel)
            .chain(&self.joint_q)
            .chain(&self.joint_dq)
            .chain(&self.joint_tau)
            .chain(std::iter::once(&self.base_height))
            .chain(&self.base_linear_velocity)
            .chain(&self.ball_position)
            .chain(&self.ball_velocity)
            .chain(&self.target_goal)
            .chain(&self.own_goal)
            .chain(&self.opponent_position)
            .chain(&self.opponent_velocity)
            .copied()
    }
}

impl JointCommand {
    /// An all-zero `Damping` command of the current layout.
    pub const fn zeroed() -> Self {
        Self {
            layout_version: LAYOUT_VERSION,
            mode: WireServoMode::Damping as u32,
            seq: 0,
            session: 0,
            reserved: 0,
            state_seq: 0,
            state_publish_time_ns: 0,
            state_read_time_ns: 0,
            publish_time_ns: 0,
            q_target: [0.0; NUM_JOINTS],
            dq_target: [0.0; NUM_JOINTS],
            kp: [0.0; NUM_JOINTS],
            kd: [0.0; NUM_JOINTS],
            tau_ff: [0.0; NUM_JOINTS],
            posture: WirePosture::Standing as u32,
            active_policy: WirePolicy::Bskn as u32,
            blend: 1.0,
            tick: 0,
            compute_ns: 0,
            missed_ticks: 0,
            wake_lateness_ns: 0,
            rejected_states: 0,
        }
    }

    /// Every per-joint floating-point field, for finiteness checks.
    pub fn joint_floats(&self) -> impl Iterator<Item = f64> + '_ {
        self.q_target
            .iter()
            .chain(&self.dq_target)
            .chain(&self.kp)
            .chain(&self.kd)
            .chain(&self.tau_ff)
            .copied()
    }
}

/// Compile-time use of the trait, so a field that is not zero-copy fails the build here.
const fn assert_zero_copy<T: ZeroCopySend>() {}
const _: () = assert_zero_copy::<RobotState>();
const _: () = assert_zero_copy::<JointCommand>();

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_fixed_and_aligned() {
        // The layouts are part of the wire contract: a change must bump LAYOUT_VERSION.
        assert_eq!(std::mem::size_of::<RobotState>(), 520);
        assert_eq!(std::mem::size_of::<JointCommand>(), 512);
        assert_eq!(std::mem::align_of::<RobotState>(), 8);
        assert_eq!(std::mem::align_of::<JointCommand>(), 8);
    }

    #[test]
    fn mode_codes_round_trip() {
        for m in [
            WireServoMode::Active,
            WireServoMode::Damping,
            WireServoMode::ZeroTorque,
        ] {
            assert_eq!(WireServoMode::from_code(m as u32), Some(m));
        }
        assert_eq!(WireServoMode::from_code(7), None);
    }

    #[test]
    fn float_iterators_cover_the_fields() {
        assert_eq!(
            RobotState::zeroed().floats().count(),
            4 + 3 + 3 + 30 + 1 + 3 + 12
        );
        assert_eq!(JointCommand::zeroed().joint_floats().count(), 50);
    }
}
