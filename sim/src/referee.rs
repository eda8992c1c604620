//! The referee: watches the ball, awards goals, calls the kick-off and the end of the match.
//!
//! A goal is scored when the whole ball is past the end line inside a goal's mouth
//! ([`FieldSpec::goal_containing`]); the robot attacking that goal gets it. `kickoff_delay_s`
//! after a goal the ball goes back to the centre and both robots to their kick-off poses
//! ([`kickoff_placement`]) — the only teleport in a match: falls are the FRN's business. The match
//! ends when a robot reaches `goals_to_win` or at the time limit. Pure logic over (time, ball),
//! so it is tested without physics and replays exactly.

use serde::Serialize;

use crate::field::{FieldSpec, GoalSide};
use crate::robot::Placement;

/// The rules of a match.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchRules {
    pub goals_to_win: u32,
    /// Sim seconds; `None` plays until `goals_to_win`.
    pub time_limit_s: Option<f64>,
    /// Pause between a goal and the kick-off, s.
    pub kickoff_delay_s: f64,
}

impl Default for MatchRules {
    fn default() -> Self {
        Self {
            goals_to_win: 3,
            time_limit_s: None,
            kickoff_delay_s: 1.0,
        }
    }
}

/// A goal: when and by whom.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Goal {
    /// Sim time, s.
    pub t: f64,
    /// The scoring robot (0 attacks east, 1 west).
    pub by: usize,
}

/// What the referee says after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Call {
    /// Play on.
    Play,
    Goal(Goal),
    /// Put the ball and robots back for the kick-off now.
    KickOff,
    /// The match is over (goals or time).
    FullTime,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Referee {
    rules: MatchRules,
    score: [u32; 2],
    goals: Vec<Goal>,
    kickoff_at: Option<f64>,
    over: bool,
}

impl Referee {
    pub fn new(rules: MatchRules) -> Self {
        Self {
            rules,
            score: [0; 2],
            goals: Vec::new(),
            kickoff_at: None,
            over: false,
        }
    }

    /// Looks at the ball after the step that ended at `time`.
    pub fn observe(&mut self, field: &FieldSpec, time: f64, ball: [f64; 3]) -> Call {
        if self.over {
            return Call::Play;
        }
        if self.rules.time_limit_s.is_some_and(|limit| time >= limit) {
            self.over = true;
            return Call::FullTime;
        }
        if let Some(at) = self.kickoff_at {
            if time >= at {
                self.kickoff_at = None;
                return Call::KickOff;
            }
            // Between a goal and the kick-off the ball is dead.
            return Call::Play;
        }
        let Some(side) = field.goal_containing(ball) else {
            return Call::Play;
        };
        let goal = Goal {
            t: time,
            by: side.scorer(),
        };
        self.score[goal.by] += 1;
        self.goals.push(goal);
        if self.score[goal.by] >= self.rules.goals_to_win {
            self.over = true;
        } else {
            self.kickoff_at = Some(time + self.rules.kickoff_delay_s);
        }
        Call::Goal(goal)
    }

    /// Calls the pending kick-off again at `at` instead of now (robots still down).
    pub fn postpone_kickoff(&mut self, at: f64) {
        if !self.over {
            self.kickoff_at = Some(at);
        }
    }

    pub fn score(&self) -> [u32; 2] {
        self.score
    }

    pub fn goals(&self) -> &[Goal] {
        &self.goals
    }

    pub fn is_over(&self) -> bool {
        self.over
    }
}

/// Robot `index`'s kick-off pose: 1 m from the centre on its own half, facing the goal it
/// attacks.
pub fn kickoff_placement(index: usize) -> Placement {
    let side = GoalSide::attacked_by(index);
    Placement {
        xy: [-side.sign() * 1.0, 0.0],
        yaw: if side == GoalSide::East {
            0.0
        } else {
            std::f64::consts::PI
        },
        ..Placement::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const IN_EAST: [f64; 3] = [3.2, 0.0, 0.07];
    const IN_WEST: [f64; 3] = [-3.2, 0.0, 0.07];
    const CENTRE: [f64; 3] = [0.0, 0.0, 0.07];

    #[test]
    fn a_goal_counts_once_then_kick_off_after_the_delay() {
        let f = FieldSpec::default();
        let mut r = Referee::new(MatchRules::default());
        assert_eq!(r.observe(&f, 1.0, CENTRE), Call::Play);
        assert_eq!(
            r.observe(&f, 2.0, IN_EAST),
            Call::Goal(Goal { t: 2.0, by: 0 })
        );
        // The ball still sits in the goal: no second goal, and no kick-off before 1 s.
        assert_eq!(r.observe(&f, 2.5, IN_EAST), Call::Play);
        assert_eq!(r.observe(&f, 3.0, IN_EAST), Call::KickOff);
        assert_eq!(r.observe(&f, 3.01, CENTRE), Call::Play);
        assert_eq!(
            r.observe(&f, 9.0, IN_WEST),
            Call::Goal(Goal { t: 9.0, by: 1 })
        );
        assert_eq!(r.score(), [1, 1]);
        assert_eq!(r.goals().len(), 2);
    }

    #[test]
    fn three_goals_or_the_clock_end_it() {
        let f = FieldSpec::default();
        let mut r = Referee::new(MatchRules::default());
        let mut t = 0.0;
        for _ in 0..3 {
            t += 5.0;
            assert!(matches!(r.observe(&f, t, IN_WEST), Call::Goal(_)));
            assert!(matches!(
                r.observe(&f, t + 1.0, IN_WEST),
                Call::KickOff | Call::Play
            ));
        }
        assert!(r.is_over());
        assert_eq!(r.score(), [0, 3]);
        let mut timed = Referee::new(MatchRules {
            time_limit_s: Some(60.0),
            ..MatchRules::default()
        });
        assert_eq!(timed.observe(&f, 59.99, CENTRE), Call::Play);
        assert_eq!(timed.observe(&f, 60.0, IN_EAST), Call::FullTime);
        assert_eq!(timed.score(), [0, 0]);
    }

    #[test]
    fn kick_off_poses_face_the_attacked_goal_from_their_own_half() {
        let p0 = kickoff_placement(0);
        let p1 = kickoff_placement(1);
        assert_eq!(p0.xy, [-1.0, 0.0]);
        assert_eq!(p0.yaw, 0.0);
        assert_eq!(p1.xy, [1.0, 0.0]);
        assert!((p1.yaw - std::f64::consts::PI).abs() < 1e-12);
    }
}
