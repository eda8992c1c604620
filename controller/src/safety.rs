//! Input checks: a state sample is used only if it has the right layout, finite values, values a
//! real Tinker could report, and is fresh. Every rejection has a reason, and each is counted.

use tinker_shared::{JOINTS, LAYOUT_VERSION, RobotState};

/// Why a state sample was not used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// `layout_version` differs from ours.
    Layout,
    /// A NaN or infinity somewhere in the sample.
    NonFinite,
    /// A value no real robot reports (joint far outside its range, absurd rates, non-unit
    /// quaternion, …).
    OutOfRange,
    /// Older than the staleness limit.
    Stale,
    /// No sample at all yet.
    Missing,
    /// `seq` went backwards within one robot session.
    SeqRewind,
}

/// Bounds of plausible sensor values.
pub const MAX_JOINT_RANGE_EXCESS_RAD: f64 = 0.5;
pub const MAX_JOINT_SPEED: f64 = 100.0;
pub const MAX_GYRO: f64 = 60.0;
pub const MAX_ACCEL: f64 = 500.0;
pub const MAX_QUAT_NORM_ERROR: f64 = 0.05;
pub const MAX_ABS_POSITION_M: f64 = 1000.0;

/// Checks a sample; `now_ns` and `max_age_ns` decide freshness (age = now − publish time).
pub fn check_state(state: &RobotState, now_ns: u64, max_age_ns: u64) -> Result<(), Rejection> {
    if state.layout_version != LAYOUT_VERSION {
        return Err(Rejection::Layout);
    }
    if !state.floats().all(f64::is_finite) {
        return Err(Rejection::NonFinite);
    }
    let q = state.imu_orientation;
    let norm = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let in_range = (norm - 1.0).abs() <= MAX_QUAT_NORM_ERROR
        && state.imu_gyro.iter().all(|v| v.abs() <= MAX_GYRO)
        && state.imu_accel.iter().all(|v| v.abs() <= MAX_ACCEL)
        && state.joint_dq.iter().all(|v| v.abs() <= MAX_JOINT_SPEED)
        && state.joint_q.iter().zip(JOINTS.iter()).all(|(q, j)| {
            *q >= j.lower - MAX_JOINT_RANGE_EXCESS_RAD && *q <= j.upper + MAX_JOINT_RANGE_EXCESS_RAD
        })
        && state.base_height.abs() <= MAX_ABS_POSITION_M
        && state
            .base_linear_velocity
            .iter()
            .all(|v| v.abs() <= MAX_ABS_POSITION_M)
        && [
            state.ball_position,
            state.ball_velocity,
            state.target_goal,
            state.own_goal,
            state.opponent_position,
            state.opponent_velocity,
        ]
        .iter()
        .flatten()
        .all(|v| v.abs() <= MAX_ABS_POSITION_M);
    if !in_range {
        return Err(Rejection::OutOfRange);
    }
    if now_ns.saturating_sub(state.publish_time_ns) > max_age_ns {
        return Err(Rejection::Stale);
    }
    Ok(())
}

/// Rejections counted by reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct RejectionCounts {
    pub layout: u64,
    pub non_finite: u64,
    pub out_of_range: u64,
    pub stale: u64,
    pub missing: u64,
    pub seq_rewind: u64,
}

impl RejectionCounts {
    pub fn count(&mut self, r: Rejection) {
        match r {
            Rejection::Layout => self.layout += 1,
            Rejection::NonFinite => self.non_finite += 1,
            Rejection::OutOfRange => self.out_of_range += 1,
            Rejection::Stale => self.stale += 1,
            Rejection::Missing => self.missing += 1,
            Rejection::SeqRewind => self.seq_rewind += 1,
        }
    }

    pub fn total(&self) -> u64 {
        self.layout
            + self.non_finite
            + self.out_of_range
            + self.stale
            + self.missing
            + self.seq_rewind
    }
}
