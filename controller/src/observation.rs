//! The 58-value observation, built by one function used by the runtime and by training alike.
//!
//! | range | content |
//! |---|---|
//! | 0–2 | gravity direction in the torso frame (unit vector) |
//! | 3–5 | torso angular velocity, torso frame, rad/s |
//! | 6–8 | torso linear velocity, torso frame, m/s |
//! | 9–18 | joint positions relative to the nominal pose, rad |
//! | 19–28 | joint velocities, rad/s |
//! | 29–38 | previous filtered action u |
//! | 39–40 | phase encoding sin, cos |
//! | 41–42 | ball position, heading frame, m |
//! | 43–44 | ball velocity, heading frame, m/s |
//! | 45–46 | target goal centre, heading frame, m |
//! | 47–48 | own goal centre, heading frame, m |
//! | 49–50 | opponent position, heading frame, m |
//! | 51–52 | opponent velocity, heading frame, m/s |
//! | 53 | ball valid (1 / 0) |
//! | 54 | ball distance, m |
//! | 55–56 | ball bearing sin, cos |
//! | 57 | opponent valid (1 / 0) |
//!
//! Proprioception first, exteroception last: FRN sees the same vector with 41..58 zeroed.
//! Exteroceptive values are zero whenever their valid flag is clear.

use tinker_shared::messages::state_flags;
use tinker_shared::{NUM_JOINTS, RobotState};

/// Observation length.
pub const OBS_DIM: usize = 58;
/// First exteroceptive index.
pub const EXTERO_START: usize = 41;

/// Gravity direction (world −z) in the torso frame, from a unit quaternion `[w, x, y, z]`.
pub fn gravity_in_body(q: [f64; 4]) -> [f64; 3] {
    rotate_to_body(q, [0.0, 0.0, -1.0])
}

/// Rotates a world vector into the body frame: R(q)ᵀ·v.
pub fn rotate_to_body(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let [w, x, y, z] = q;
    // Rotation matrix of q; Rᵀ·v.
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    [
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    ]
}

/// Builds the observation. `u` is the previous filtered action, `phase` the encoding.
/// `proprio_only` zeroes the exteroceptive block (the FRN view).
pub fn build(
    state: &RobotState,
    nominal: &[f64; NUM_JOINTS],
    u: &[f64; NUM_JOINTS],
    phase: [f64; 2],
    proprio_only: bool,
    out: &mut [f32; OBS_DIM],
) {
    let q = state.imu_orientation;
    let mut i = 0;
    let mut put = |v: f64| {
        out[i] = v as f32;
        i += 1;
    };
    for v in gravity_in_body(q) {
        put(v);
    }
    for v in state.imu_gyro {
        put(v);
    }
    for v in rotate_to_body(q, state.base_linear_velocity) {
        put(v);
    }
    for j in 0..NUM_JOINTS {
        put(state.joint_q[j] - nominal[j]);
    }
    for v in state.joint_dq {
        put(v);
    }
    for v in u {
        put(*v);
    }
    for v in phase {
        put(v);
    }
    let ball = state.flags & state_flags::BALL_VALID != 0 && !proprio_only;
    let opponent = state.flags & state_flags::OPPONENT_VALID != 0 && !proprio_only;
    let gate = |valid: bool, v: f64| if valid { v } else { 0.0 };
    for v in state.ball_position.iter().chain(&state.ball_velocity) {
        put(gate(ball, *v));
    }
    for v in state.target_goal.iter().chain(&state.own_goal) {
        put(gate(ball, *v));
    }
    for v in state
        .opponent_position
        .iter()
        .chain(&state.opponent_velocity)
    {
        put(gate(opponent, *v));
    }
    put(gate(ball, 1.0));
    let [bx, by] = state.ball_position;
    let dist = bx.hypot(by);
    put(gate(ball, dist));
    let (s, c) = if dist > 1e-9 {
        (by / dist, bx / dist)
    } else {
        (0.0, 1.0)
    };
    put(gate(ball, s));
    put(gate(ball, c));
    put(gate(opponent, 1.0));
    debug_assert_eq!(i, OBS_DIM);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upright_gravity_points_down_and_frn_sees_no_ball() {
        let mut s = RobotState::zeroed();
        s.flags = state_flags::BALL_VALID;
        s.ball_position = [1.0, 1.0];
        let mut out = [0.0f32; OBS_DIM];
        build(
            &s,
            &[0.0; NUM_JOINTS],
            &[0.0; NUM_JOINTS],
            [0.0, 1.0],
            false,
            &mut out,
        );
        assert_eq!(&out[0..3], &[0.0, 0.0, -1.0]);
        assert_eq!(out[41], 1.0);
        assert_eq!(out[53], 1.0);
        assert!((out[54] - 2f32.sqrt()).abs() < 1e-6);
        build(
            &s,
            &[0.0; NUM_JOINTS],
            &[0.0; NUM_JOINTS],
            [0.0, 1.0],
            true,
            &mut out,
        );
        assert!(out[EXTERO_START..].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn pitched_torso_sees_gravity_forward() {
        // Rotated +90° about y (nose down): world down is body +x... check sign by hand:
        // R_y(90°) maps body x to world -z, so world -z is body +x.
        let h = std::f64::consts::FRAC_PI_4;
        let g = gravity_in_body([h.cos(), 0.0, h.sin(), 0.0]);
        assert!((g[0] - 1.0).abs() < 1e-12 && g[1].abs() < 1e-12 && g[2].abs() < 1e-12);
    }
}
