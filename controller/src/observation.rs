//! The observation, built by one function used by the runtime and by training alike: the
//! paper's 58 values, then the plan block a BSKN trained on the planned approach reads.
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
//! | 58–59 | plan: the point to walk to now (approach point, side point, or the ball), heading frame, m |
//! | 60–61 | plan: the approach point behind the ball, heading frame, m |
//! | 62–63 | plan: the kick direction, heading frame, unit |
//! | 64–66 | plan: phase kick, approach, go-around or give-way (one-hot) |
//! | 67 | plan valid (1 / 0) |
//!
//! Proprioception first, exteroception last: FRN sees the same vector with 41.. zeroed.
//! Exteroceptive values are zero whenever their valid flag is clear.
//!
//! A network reads the first [`ObservationLayout::dim`] values for its input width: 58 (the
//! FRN, and a BSKN trained before the plan block) or 68. A commanded walking network reads 44:
//! the proprioception, then the walk command (`walk_command`) in place of the exteroception:
//!
//! | range | content |
//! |---|---|
//! | 41 | command: forward speed, m/s |
//! | 42 | command: sideways speed, m/s (left) |
//! | 43 | command: turn rate, rad/s (left) |

use serde::{Deserialize, Serialize};
use tinker_shared::messages::state_flags;
use tinker_shared::{NUM_JOINTS, RobotState};

use crate::plan::{Phase, Plan};
use crate::walk_command::WalkCommand;

/// The paper's observation: proprioception and exteroception (the FRN's input).
pub const BASE_OBS_DIM: usize = 58;
/// The plan block's length.
pub const PLAN_DIM: usize = 10;
/// The whole observation: the base, then the plan block.
pub const OBS_DIM: usize = BASE_OBS_DIM + PLAN_DIM;
/// First exteroceptive index.
pub const EXTERO_START: usize = 41;
/// A commanded walking network's input: the proprioception and the walk command.
pub const COMMANDED_DIM: usize = EXTERO_START + 3;

/// Which observation a network reads, told by its input width.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ObservationLayout {
    /// The first 58 values: the FRN, and a BSKN trained before the plan block (which the tick
    /// shows the plan by putting its target in place of the ball).
    Base,
    /// All 68: the ball as it is, and the plan block.
    Planned,
    /// The first 44: the proprioception and the walk command the tick makes of the plan
    /// (a walking network that follows commands; it sees neither ball nor goals).
    Commanded,
}

impl ObservationLayout {
    /// The layout a network with `inputs` inputs reads, if any.
    pub fn of_inputs(inputs: usize) -> Option<Self> {
        match inputs {
            BASE_OBS_DIM => Some(Self::Base),
            OBS_DIM => Some(Self::Planned),
            COMMANDED_DIM => Some(Self::Commanded),
            _ => None,
        }
    }

    /// Values read.
    pub fn dim(self) -> usize {
        match self {
            Self::Base => BASE_OBS_DIM,
            Self::Planned => OBS_DIM,
            Self::Commanded => COMMANDED_DIM,
        }
    }

    /// The version a recording carries for it (1: the 58 values of the first recordings).
    pub fn version(self) -> u32 {
        match self {
            Self::Base => 1,
            Self::Planned => 2,
            Self::Commanded => 3,
        }
    }
}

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

/// Builds the observation. `u` is the previous filtered action, `phase` the encoding, `plan`
/// this tick's plan (None: the block is zero, its valid flag clear). `proprio_only` zeroes the
/// exteroceptive values and the plan block (the FRN view).
pub fn build(
    state: &RobotState,
    nominal: &[f64; NUM_JOINTS],
    u: &[f64; NUM_JOINTS],
    phase: [f64; 2],
    plan: Option<&Plan>,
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
    match plan.filter(|_| !proprio_only) {
        Some(p) => {
            for v in p.target.iter().chain(&p.approach).chain(&p.kick_dir) {
                put(*v);
            }
            // Giving way is walking to a point off the ball, as going round it is.
            let shown = match p.phase {
                Phase::GiveWay => Phase::GoAround,
                other => other,
            };
            for phase in [Phase::Kick, Phase::Approach, Phase::GoAround] {
                put(if shown == phase { 1.0 } else { 0.0 });
            }
            put(1.0);
        }
        None => (0..PLAN_DIM).for_each(|_| put(0.0)),
    }
    debug_assert_eq!(i, OBS_DIM);
}

/// Writes the walk command into an observation built for the FRN's view (exteroception
/// zeroed): the [`ObservationLayout::Commanded`] network's input.
pub fn put_command(command: &WalkCommand, out: &mut [f32; OBS_DIM]) {
    out[EXTERO_START] = command.forward as f32;
    out[EXTERO_START + 1] = command.lateral as f32;
    out[EXTERO_START + 2] = command.turn as f32;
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
            None,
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
            None,
            true,
            &mut out,
        );
        assert!(out[EXTERO_START..].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn the_plan_block_follows_the_base_and_the_frn_never_sees_it() {
        let mut s = RobotState::zeroed();
        s.flags = state_flags::BALL_VALID;
        s.ball_position = [1.0, 0.5];
        let p = Plan {
            phase: Phase::GoAround,
            kick_dir: [0.6, 0.8],
            approach: [0.82, 0.26],
            target: [1.1, 0.9],
        };
        let mut out = [0.0f32; OBS_DIM];
        let (nominal, u) = ([0.0; NUM_JOINTS], [0.0; NUM_JOINTS]);
        build(&s, &nominal, &u, [0.0, 1.0], None, false, &mut out);
        let base = out;
        assert!(
            out[BASE_OBS_DIM..].iter().all(|&v| v == 0.0),
            "no plan: zeros"
        );
        build(&s, &nominal, &u, [0.0, 1.0], Some(&p), false, &mut out);
        assert_eq!(
            out[..BASE_OBS_DIM],
            base[..BASE_OBS_DIM],
            "the base is the ball's"
        );
        assert_eq!(
            out[BASE_OBS_DIM..],
            [1.1, 0.9, 0.82, 0.26, 0.6, 0.8, 0.0, 0.0, 1.0, 1.0]
        );
        build(&s, &nominal, &u, [0.0, 1.0], Some(&p), true, &mut out);
        assert!(out[EXTERO_START..].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn a_layout_is_told_by_the_input_width() {
        assert_eq!(
            ObservationLayout::of_inputs(58),
            Some(ObservationLayout::Base)
        );
        assert_eq!(
            ObservationLayout::of_inputs(68),
            Some(ObservationLayout::Planned)
        );
        assert_eq!(
            ObservationLayout::of_inputs(44),
            Some(ObservationLayout::Commanded)
        );
        assert_eq!(ObservationLayout::of_inputs(57), None);
        for l in [
            ObservationLayout::Base,
            ObservationLayout::Planned,
            ObservationLayout::Commanded,
        ] {
            assert_eq!(ObservationLayout::of_inputs(l.dim()), Some(l));
        }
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
