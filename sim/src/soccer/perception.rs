//! The exteroception a robot's perception would report — ball, goals, opponent relative to the
//! robot in its heading frame — computed here from the scene's truth. It is the one place the
//! simulator plays the camera pipeline; the controller only ever sees the result on the wire,
//! so on the real robot the same fields come from perception instead.

use crate::robot::sensors::{Exteroception, GroundTruth};
use crate::soccer::field::{FieldSpec, GoalSide};

/// Heading (yaw about world z) of a torso orientation `[w, x, y, z]`: the direction its x axis
/// points, projected on the ground.
pub fn heading(q: [f64; 4]) -> f64 {
    let [w, x, y, z] = q;
    let fx = 1.0 - 2.0 * (y * y + z * z);
    let fy = 2.0 * (x * y + w * z);
    fy.atan2(fx)
}

/// A world ground vector in the heading frame of yaw `yaw`.
pub fn to_heading_frame(yaw: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = yaw.sin_cos();
    [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
}

/// A heading-frame ground vector of yaw `yaw` in the world: the inverse of
/// [`to_heading_frame`].
pub fn from_heading_frame(yaw: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = yaw.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// The inverse of [`observe`]'s goal fields: where a robot attacking `side` stands on the
/// field and which way it heads, from where it saw the goal it attacks and the one it defends
/// (heading frame). Lets a recording — which holds only what the controller saw — say where on
/// the field each tick happened (the Rerun view, `tinker falls`).
pub fn pose_from_goals(
    spec: &FieldSpec,
    side: GoalSide,
    target_goal: [f64; 2],
    own_goal: [f64; 2],
) -> ([f64; 2], f64) {
    let (gt, go) = (spec.goal_centre(side), spec.goal_centre(side.other()));
    let world = (gt[1] - go[1]).atan2(gt[0] - go[0]);
    let seen = (target_goal[1] - own_goal[1]).atan2(target_goal[0] - own_goal[0]);
    let yaw = world - seen;
    let r = from_heading_frame(yaw, target_goal);
    ([gt[0] - r[0], gt[1] - r[1]], yaw)
}

/// The ball as the scene has it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BallTruth {
    /// Centre, world, m.
    pub position: [f64; 3],
    /// Velocity, world, m/s.
    pub velocity: [f64; 3],
}

/// Robot `index`'s view of the scene: the ball and goals of `field`, and `opponent` if present.
pub fn observe(
    index: usize,
    me: &GroundTruth,
    field: Option<(&FieldSpec, &BallTruth)>,
    opponent: Option<&GroundTruth>,
) -> Exteroception {
    let yaw = heading(me.base_orientation);
    let [mx, my, _] = me.base_position;
    let rel = |p: [f64; 2]| to_heading_frame(yaw, [p[0] - mx, p[1] - my]);
    let mut e = Exteroception::default();
    if let Some((spec, ball)) = field {
        let target = GoalSide::attacked_by(index);
        e.ball_valid = true;
        e.ball_position = rel([ball.position[0], ball.position[1]]);
        e.ball_velocity = to_heading_frame(yaw, [ball.velocity[0], ball.velocity[1]]);
        e.target_goal = rel(spec.goal_centre(target));
        e.own_goal = rel(spec.goal_centre(target.other()));
    }
    if let Some(o) = opponent {
        e.opponent_valid = true;
        e.opponent_position = rel([o.base_position[0], o.base_position[1]]);
        e.opponent_velocity =
            to_heading_frame(yaw, [o.base_linear_velocity[0], o.base_linear_velocity[1]]);
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    fn facing(yaw: f64, xy: [f64; 2]) -> GroundTruth {
        let (s, c) = (yaw / 2.0).sin_cos();
        GroundTruth {
            base_position: [xy[0], xy[1], 0.3],
            base_orientation: [c, 0.0, 0.0, s],
            ..GroundTruth::default()
        }
    }

    #[test]
    fn a_ball_ahead_is_ahead_whatever_the_heading() {
        let spec = FieldSpec::default();
        // Robot at (1, 1) facing +y; ball at (1, 2): 1 m straight ahead.
        let me = facing(std::f64::consts::FRAC_PI_2, [1.0, 1.0]);
        let ball = BallTruth {
            position: [1.0, 2.0, 0.07],
            velocity: [0.0, 0.5, 0.0],
        };
        let e = observe(0, &me, Some((&spec, &ball)), None);
        assert!(e.ball_valid && !e.opponent_valid);
        assert!((e.ball_position[0] - 1.0).abs() < 1e-12 && e.ball_position[1].abs() < 1e-12);
        assert!((e.ball_velocity[0] - 0.5).abs() < 1e-12);
        // Robot 0 attacks +x: the east goal (3, 0) is 1 m to its right, 2 m ahead... in its
        // frame: dx = 2 (world x) is to the right (−y), dy = −1 (world y) is behind (−x).
        assert!((e.target_goal[0] + 1.0).abs() < 1e-12);
        assert!((e.target_goal[1] + 2.0).abs() < 1e-12);
        assert!((heading(me.base_orientation) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn the_pose_comes_back_from_the_goals() {
        let spec = FieldSpec::default();
        let me = facing(2.0, [1.2, -0.7]);
        let ball = BallTruth::default();
        for robot in [0, 1] {
            let e = observe(robot, &me, Some((&spec, &ball)), None);
            let side = GoalSide::attacked_by(robot);
            let (xy, yaw) = pose_from_goals(&spec, side, e.target_goal, e.own_goal);
            assert!(
                (xy[0] - 1.2).abs() < 1e-9 && (xy[1] + 0.7).abs() < 1e-9,
                "{xy:?}"
            );
            assert!(
                (yaw - 2.0).sin().abs() < 1e-9 && (yaw - 2.0).cos() > 0.0,
                "{yaw}"
            );
            assert!((spec.distance_to_walls(xy) - 1.3).abs() < 1e-9);
        }
    }

    #[test]
    fn robot_one_attacks_west_and_sees_its_opponent() {
        let spec = FieldSpec::default();
        let me = facing(std::f64::consts::PI, [0.0, 0.0]);
        let other = facing(0.0, [-1.0, 0.0]);
        let e = observe(1, &me, Some((&spec, &BallTruth::default())), Some(&other));
        assert!((e.target_goal[0] - 3.0).abs() < 1e-9, "{:?}", e.target_goal);
        assert!((e.opponent_position[0] - 1.0).abs() < 1e-9);
        assert!(e.opponent_valid);
    }
}
