//! The walk command: how fast to walk forward and sideways and how fast to turn, in the robot's
//! heading frame — what a commanded walking network reads in place of the ball
//! ([`crate::observation::ObservationLayout::Commanded`]) — and the law that turns this tick's
//! plan into one. The plan says where to go; the law says how: face the point and walk to it
//! when it is far, step to it facing the kick direction when it is near, and walk through the
//! ball along the kick line once aligned behind it. Pure, allocation-free and deterministic.

use serde::{Deserialize, Serialize};

use crate::plan::{Phase, Plan};

/// A walk command in the heading frame (x forward, y left, turn counter-clockwise).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WalkCommand {
    /// Forward speed, m/s.
    pub forward: f64,
    /// Sideways speed, m/s (positive: to the left).
    pub lateral: f64,
    /// Turn rate, rad/s (positive: to the left).
    pub turn: f64,
}

/// The command's range: what the walking network is trained to follow.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CommandRange {
    /// Fastest forward speed, m/s (the paper's walk: 0.3).
    pub forward_max: f64,
    /// Fastest backward speed, m/s.
    pub backward_max: f64,
    /// Fastest sideways speed, m/s.
    pub lateral_max: f64,
    /// Fastest turn, rad/s.
    pub turn_max: f64,
}

impl CommandRange {
    /// The trained range: 0.3 m/s forward (the paper's walk), 0.1 m/s back, 0.15 m/s to the
    /// side, 1 rad/s of turn.
    pub const TRAINED: Self = Self {
        forward_max: 0.3,
        backward_max: 0.1,
        lateral_max: 0.15,
        turn_max: 1.0,
    };

    /// `c` clamped into the range (a non-finite part becomes 0).
    pub fn clamp(&self, c: WalkCommand) -> WalkCommand {
        let bound = |v: f64, lo: f64, hi: f64| if v.is_finite() { v.clamp(lo, hi) } else { 0.0 };
        WalkCommand {
            forward: bound(c.forward, -self.backward_max, self.forward_max),
            lateral: bound(c.lateral, -self.lateral_max, self.lateral_max),
            turn: bound(c.turn, -self.turn_max, self.turn_max),
        }
    }
}

/// The law's settings (lengths in m, speeds in m/s, gains in 1/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CommandLaw {
    pub range: CommandRange,
    /// Turn rate per radian of heading error.
    pub turn_gain: f64,
    /// Beyond this distance the robot faces the point it walks to; within `near_m` it faces
    /// the kick direction and steps to the point; between, a blend of the two.
    pub far_m: f64,
    pub near_m: f64,
    /// Speed per metre of distance to the point when near (a proportional step).
    pub step_gain: f64,
    /// Forward speed through the ball once aligned behind it and near it (a step through, not
    /// a lunge); farther off the robot walks at full speed.
    pub kick_speed: f64,
    /// Kicking, the robot walks at the point this far past the ball on the kick line.
    pub kick_through_m: f64,
    /// Sideways speed per metre of the ball's offset from straight ahead while kicking near it.
    pub kick_lateral_gain: f64,
}

impl Default for CommandLaw {
    fn default() -> Self {
        Self {
            range: CommandRange::TRAINED,
            turn_gain: 2.0,
            far_m: 0.6,
            near_m: 0.25,
            step_gain: 1.0,
            kick_speed: 0.25,
            kick_through_m: 0.5,
            kick_lateral_gain: 1.5,
        }
    }
}

/// Heading angle of a heading-frame vector, rad (0 straight ahead).
fn bearing(v: [f64; 2]) -> f64 {
    v[1].atan2(v[0])
}

impl CommandLaw {
    /// The command for this tick's plan (heading frame). `ball` is where the ball is seen.
    pub fn command(&self, plan: &Plan, ball: [f64; 2]) -> WalkCommand {
        let kick_heading = bearing(plan.kick_dir);
        let c = match plan.phase {
            Phase::Kick => {
                // Walk at a point past the ball on the kick line: from behind the ball that is
                // through it, along the line, and its bearing stays steady as the ball comes
                // under the feet (the ball's own does not).
                let aim = [
                    ball[0] + self.kick_through_m * plan.kick_dir[0],
                    ball[1] + self.kick_through_m * plan.kick_dir[1],
                ];
                let to_aim = bearing(aim);
                let near = ball[0].hypot(ball[1]) < self.far_m;
                let speed = if near {
                    self.kick_speed
                } else {
                    self.range.forward_max
                };
                WalkCommand {
                    // Slower the more the robot must still turn onto the line.
                    forward: speed * to_aim.cos().max(0.0).powi(2),
                    // Near the ball, a step to the side keeps it in front of the robot.
                    lateral: if near {
                        self.kick_lateral_gain * ball[1]
                    } else {
                        0.0
                    },
                    turn: self.turn_gain * to_aim,
                }
            }
            Phase::Approach | Phase::GoAround | Phase::GiveWay => {
                let p = plan.target;
                let distance = p[0].hypot(p[1]);
                let to_point = bearing(p);
                // Far: face the point and walk on, slower while it is off to the side.
                let far = WalkCommand {
                    forward: self.range.forward_max * to_point.cos().max(0.0).powi(2),
                    lateral: 0.0,
                    turn: self.turn_gain * to_point,
                };
                // Near: step onto the point facing the kick direction (giving way: facing the
                // ball, to be ready for it).
                let face = match plan.phase {
                    Phase::GiveWay => bearing(ball),
                    _ => kick_heading,
                };
                let near = WalkCommand {
                    forward: self.step_gain * p[0],
                    lateral: self.step_gain * p[1],
                    turn: self.turn_gain * face,
                };
                let w = ((distance - self.near_m) / (self.far_m - self.near_m)).clamp(0.0, 1.0);
                WalkCommand {
                    forward: w * far.forward + (1.0 - w) * near.forward,
                    lateral: w * far.lateral + (1.0 - w) * near.lateral,
                    turn: w * far.turn + (1.0 - w) * near.turn,
                }
            }
        };
        self.range.clamp(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(phase: Phase, target: [f64; 2], kick_dir: [f64; 2]) -> Plan {
        Plan {
            phase,
            kick_dir,
            approach: target,
            target,
        }
    }

    #[test]
    fn a_far_point_ahead_is_walked_to_at_full_speed_without_turning() {
        let law = CommandLaw::default();
        let c = law.command(&plan(Phase::Approach, [2.0, 0.0], [1.0, 0.0]), [2.3, 0.0]);
        assert_eq!(c.forward, law.range.forward_max);
        assert_eq!((c.lateral, c.turn), (0.0, 0.0));
    }

    #[test]
    fn a_far_point_to_the_left_turns_left_and_slows() {
        let law = CommandLaw::default();
        let c = law.command(&plan(Phase::GoAround, [1.0, 1.0], [1.0, 0.0]), [1.0, 0.0]);
        assert!(c.turn > 0.5 && c.forward < law.range.forward_max, "{c:?}");
    }

    #[test]
    fn a_point_behind_is_turned_to_not_walked_back_to() {
        let law = CommandLaw::default();
        let c = law.command(&plan(Phase::Approach, [-2.0, 0.1], [1.0, 0.0]), [-1.7, 0.1]);
        assert_eq!(c.forward, 0.0);
        assert_eq!(c.turn, law.range.turn_max, "{c:?}");
    }

    #[test]
    fn near_the_approach_point_it_steps_sideways_facing_the_kick() {
        let law = CommandLaw::default();
        // The point 0.1 m to the right, the kick straight ahead.
        let c = law.command(&plan(Phase::Approach, [0.0, -0.1], [1.0, 0.0]), [0.3, -0.1]);
        assert!(
            c.lateral < 0.0 && c.forward.abs() < 1e-12 && c.turn.abs() < 1e-12,
            "{c:?}"
        );
    }

    #[test]
    fn kicking_walks_through_the_ball_and_keeps_it_ahead() {
        let law = CommandLaw::default();
        let c = law.command(&plan(Phase::Kick, [0.3, 0.0], [1.0, 0.0]), [0.3, 0.0]);
        assert_eq!(
            c,
            WalkCommand {
                forward: law.kick_speed,
                lateral: 0.0,
                turn: 0.0
            }
        );
        // The ball a little to the left: step left, turn a little toward the line past it.
        let c = law.command(&plan(Phase::Kick, [0.3, 0.05], [1.0, 0.0]), [0.3, 0.05]);
        assert!(
            c.lateral > 0.0 && c.turn > 0.0 && c.forward <= law.kick_speed,
            "{c:?}"
        );
        // Kick line to the left: turn onto it, slower.
        let d = [0.8f64.cos(), 0.8f64.sin()];
        let c = law.command(&plan(Phase::Kick, [0.3, 0.0], d), [0.3, 0.0]);
        assert!(c.turn > 0.0 && c.forward < law.kick_speed, "{c:?}");
    }

    #[test]
    fn kicking_from_afar_walks_at_the_ball_not_along_the_line_beside_it() {
        let law = CommandLaw::default();
        // Aligned within the plan's tolerance but 2 m off, facing 70° left of the kick line:
        // the ball is to the right; turn right toward it at full speed once facing it.
        let yaw = 70f64.to_radians();
        let ball = [2.0 * (-yaw).cos(), 2.0 * (-yaw).sin() + 0.3];
        let d = [(-yaw).cos(), (-yaw).sin()];
        let c = law.command(&plan(Phase::Kick, ball, d), ball);
        assert!(c.turn < -0.9 && c.lateral == 0.0, "{c:?}");
        let ahead = law.command(&plan(Phase::Kick, [2.0, 0.0], [1.0, 0.0]), [2.0, 0.0]);
        assert_eq!(ahead.forward, law.range.forward_max);
    }

    #[test]
    fn every_command_is_inside_the_trained_range_and_finite() {
        let law = CommandLaw::default();
        let r = law.range;
        for phase in [
            Phase::Kick,
            Phase::Approach,
            Phase::GoAround,
            Phase::GiveWay,
        ] {
            for &x in &[-5.0, -0.3, 0.0, 0.2, 5.0, f64::NAN] {
                for &y in &[-5.0, -0.1, 0.0, 0.1, 5.0] {
                    let c = law.command(&plan(phase, [x, y], [0.0, -1.0]), [x, y]);
                    assert!(c.forward.is_finite() && c.lateral.is_finite() && c.turn.is_finite());
                    assert!(
                        (-r.backward_max..=r.forward_max).contains(&c.forward),
                        "{c:?}"
                    );
                    assert!(c.lateral.abs() <= r.lateral_max && c.turn.abs() <= r.turn_max);
                }
            }
        }
    }
}
