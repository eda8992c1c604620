//! The left–right mirror image of what the networks see and do: reflect the world in a vertical
//! plane and the robot becomes itself with its legs swapped (Tinker is built mirror-symmetric).
//! A trainer can learn from each transition and its image — twice the data, neither side learned
//! worse than the other. One map for the observation, one for the action, and the state's image,
//! against which the first two are tested: the observation of the mirrored state is the
//! mirrored observation.

use tinker_shared::joints::mirror_legs;
use tinker_shared::{NUM_JOINTS, RobotState};

use crate::observation::OBS_DIM;
use crate::plan::Plan;

/// The y of the torso- and heading-frame vectors (gravity, linear velocity, ball, goals,
/// opponent, the ball's bearing sine, the plan's three): reflected in the x–z plane, y flips.
const Y_FLIPS: [usize; 12] = [1, 7, 42, 44, 46, 48, 50, 52, 55, 59, 61, 63];
/// Angular velocity is an axial vector: under a reflection its x and z flip, y stays.
const ANGULAR: [usize; 2] = [3, 5];
/// Where the per-joint blocks start: positions, velocities, the previous action.
const JOINT_BLOCKS: [usize; 3] = [9, 19, 29];
/// The gait phase's sine and cosine.
const PHASE: [usize; 2] = [39, 40];

/// The observation of the mirror image (see `observation.rs` for the layout): gravity and the
/// torso's linear velocity with y negated, the angular velocity with x and z negated, joint
/// positions, velocities and the previous action on the other leg negated
/// ([`mirror_legs`]), the gait phase half a period on (the other leg swings first), every
/// heading-frame point with y negated and the ball's bearing sine negated; distances, flags
/// and the plan's phase unchanged. Its own inverse.
pub fn observation(obs: &[f32; OBS_DIM]) -> [f32; OBS_DIM] {
    let mut out = *obs;
    // Half a period on: sin and cos of φ + π.
    for i in Y_FLIPS.into_iter().chain(ANGULAR).chain(PHASE) {
        out[i] = -obs[i];
    }
    for start in JOINT_BLOCKS {
        let legs: [f32; NUM_JOINTS] = std::array::from_fn(|j| obs[start + j]);
        out[start..start + NUM_JOINTS].copy_from_slice(&mirror_legs(&legs));
    }
    out
}

/// The action of the mirror image: each leg's residuals on the other leg, negated (the
/// oscillator's crouch is mirrored the same way, so the targets are the image's).
pub fn action(a: &[f32; NUM_JOINTS]) -> [f32; NUM_JOINTS] {
    mirror_legs(a)
}

/// The state of the robot's mirror image in the world's x–z plane: what its sensors would
/// read. Orientation `[w, x, y, z]` → `[w, −x, y, −z]`; the torso frame's vectors as in
/// [`observation`] (the specific force is a vector, the gyro axial); world velocity with y
/// negated; joints on the other leg negated; heading-frame points with y negated. Times,
/// counters and flags unchanged.
pub fn state(s: &RobotState) -> RobotState {
    let mut m = *s;
    let [w, x, y, z] = s.imu_orientation;
    m.imu_orientation = [w, -x, y, -z];
    let [gx, gy, gz] = s.imu_gyro;
    m.imu_gyro = [-gx, gy, -gz];
    let [ax, ay, az] = s.imu_accel;
    m.imu_accel = [ax, -ay, az];
    m.joint_q = mirror_legs(&s.joint_q);
    m.joint_dq = mirror_legs(&s.joint_dq);
    m.joint_tau = mirror_legs(&s.joint_tau);
    let [vx, vy, vz] = s.base_linear_velocity;
    m.base_linear_velocity = [vx, -vy, vz];
    let flip = |[a, b]: [f64; 2]| [a, -b];
    m.ball_position = flip(s.ball_position);
    m.ball_velocity = flip(s.ball_velocity);
    m.target_goal = flip(s.target_goal);
    m.own_goal = flip(s.own_goal);
    m.opponent_position = flip(s.opponent_position);
    m.opponent_velocity = flip(s.opponent_velocity);
    m
}

/// The plan of the mirror image: its points and direction with y negated, the same phase.
pub fn plan(p: &Plan) -> Plan {
    let flip = |[a, b]: [f64; 2]| [a, -b];
    Plan {
        phase: p.phase,
        kick_dir: flip(p.kick_dir),
        approach: flip(p.approach),
        target: flip(p.target),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observation;
    use crate::plan::Phase;
    use proptest::prelude::*;
    use tinker_shared::joints::nominal_pose;
    use tinker_shared::messages::state_flags;

    fn arb_state() -> impl Strategy<Value = RobotState> {
        (
            prop::array::uniform4(-1.0f64..1.0),
            prop::array::uniform3(-5.0f64..5.0),
            prop::array::uniform3(-2.0f64..2.0),
            prop::array::uniform10(-1.0f64..1.0),
            prop::array::uniform10(-8.0f64..8.0),
            prop::array::uniform4(-3.0f64..3.0),
            prop::array::uniform4(-3.0f64..3.0),
            prop::array::uniform4(-3.0f64..3.0),
            0u32..4,
        )
            .prop_filter_map("a unit quaternion", |(q, w, v, jq, jdq, b, g, o, f)| {
                let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
                (n > 0.1).then(|| {
                    let mut s = RobotState::zeroed();
                    s.imu_orientation = q.map(|x| x / n);
                    s.imu_gyro = w;
                    s.base_linear_velocity = v;
                    s.joint_q = jq;
                    s.joint_dq = jdq;
                    s.ball_position = [b[0], b[1]];
                    s.ball_velocity = [b[2], b[3]];
                    s.target_goal = [g[0], g[1]];
                    s.own_goal = [g[2], g[3]];
                    s.opponent_position = [o[0], o[1]];
                    s.opponent_velocity = [o[2], o[3]];
                    s.flags = ((f & 1) * state_flags::BALL_VALID)
                        | ((f >> 1) * state_flags::OPPONENT_VALID);
                    s
                })
            })
    }

    proptest! {
        /// The observation of the mirrored state, with the mirrored previous action, phase and
        /// plan, is the mirrored observation — for the walking view and the FRN's alike.
        #[test]
        fn the_image_observation_is_the_observation_of_the_image(
            s in arb_state(),
            u in prop::array::uniform10(-1.0f64..1.0),
            phi in 0.0f64..std::f64::consts::TAU,
            proprio in any::<bool>(),
            with_plan in any::<bool>(),
        ) {
            let nominal = nominal_pose();
            let p = Plan { phase: Phase::Approach, kick_dir: [0.6, -0.8], approach: [0.3, 0.4], target: [0.5, -0.2] };
            let plan_of = |p: Plan| with_plan.then_some(p);
            let mut seen = [0.0f32; OBS_DIM];
            observation::build(&s, &nominal, &u, [phi.sin(), phi.cos()], plan_of(p).as_ref(), proprio, &mut seen);
            let mut of_image = [0.0f32; OBS_DIM];
            let psi = phi + std::f64::consts::PI;
            observation::build(&state(&s), &nominal, &mirror_legs(&u), [psi.sin(), psi.cos()], plan_of(plan(&p)).as_ref(), proprio, &mut of_image);
            let image = observation(&seen);
            for i in 0..OBS_DIM {
                prop_assert!((image[i] - of_image[i]).abs() < 1e-5, "value {i}: {} vs {}", image[i], of_image[i]);
            }
            prop_assert_eq!(observation(&image), seen);
        }
    }

    #[test]
    fn the_action_goes_to_the_other_leg_negated() {
        let a: [f32; NUM_JOINTS] = std::array::from_fn(|i| i as f32);
        let m = action(&a);
        assert_eq!(m[0], -5.0);
        assert_eq!(m[9], -4.0);
        assert_eq!(action(&m), a);
    }
}
