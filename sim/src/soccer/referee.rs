//! The referee: watches the ball, awards goals, calls the kick-off and the end of the match.
//!
//! A goal is scored when the whole ball is past the end line inside a goal's mouth
//! ([`FieldSpec::goal_containing`]); the robot attacking that goal gets it. `kickoff_delay_s`
//! after a goal the ball goes back to the centre and both robots to their kick-off poses
//! ([`kickoff_placement`]). The match ends when a robot reaches `goals_to_win` or at the time
//! limit. Pure logic over (time, ball), so it is tested without physics and replays exactly.
//!
//! The one other teleport: a robot standing off the field — the walls are low, and one walked
//! over a wall and played 110 s outside it (docs/experiments.md "Where a get-up fails") — is put back
//! inside by the wall it crossed ([`put_back_placement`]), counted. Never a fallen one: falls are
//! the FRN's business.

use serde::Serialize;

use crate::robot::Placement;
use crate::soccer::field::{FieldSpec, GoalSide};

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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Goal {
    /// Sim time, s.
    pub t: f64,
    /// The robot credited (0 attacks east, 1 west): the attacker of the goal scored in.
    pub by: usize,
    /// The last robot to touch the ball before it went in was the defending one.
    #[serde(default)]
    pub own_goal: bool,
    /// That last touch (None: nobody touched the ball since the kick-off; absent in reports
    /// from before it was recorded).
    #[serde(default)]
    pub last_touch: Option<Touch>,
}

/// A robot's spell of contact with the ball, as the referee saw it begin: what tells a ball
/// walked into a goal from a shot that glanced off the robot on its way in.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Touch {
    pub robot: usize,
    /// When the spell began, sim s.
    pub t: f64,
    /// The ball's ground position then, m.
    pub ball_xy: [f64; 2],
    /// The ball's ground velocity in the step before the contact, m/s.
    pub ball_velocity: [f64; 2],
    /// The toucher's torso, ground position, m.
    pub toucher_xy: [f64; 2],
    /// The toucher's controller said it was fallen.
    pub toucher_down: bool,
    /// The other robot's torso then, if there is one.
    #[serde(default)]
    pub other_xy: Option<[f64; 2]>,
}

/// Contact gaps shorter than this are one spell of touching, s (a foot that rolls the ball
/// loses and regains contact within a few steps).
pub const TOUCH_GAP_S: f64 = 0.05;

impl Goal {
    /// How fast the ball was rolling toward the centre of the goal it went into, m/s, in the
    /// step before the last touch began (None without one). Positive: already on its way in.
    pub fn ball_goalward_before_touch(&self, field: &FieldSpec) -> Option<f64> {
        let touch = self.last_touch?;
        let goal = field.goal_centre(GoalSide::attacked_by(self.by));
        let d = [goal[0] - touch.ball_xy[0], goal[1] - touch.ball_xy[1]];
        let n = d[0].hypot(d[1]);
        if n < 1e-9 {
            return Some(0.0);
        }
        Some((touch.ball_velocity[0] * d[0] + touch.ball_velocity[1] * d[1]) / n)
    }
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
    /// The last spell of contact since the last goal (None: nobody yet), and when it was last
    /// seen going on.
    last_touch: Option<(Touch, f64)>,
}

impl Referee {
    pub fn new(rules: MatchRules) -> Self {
        Self {
            rules,
            score: [0; 2],
            goals: Vec::new(),
            kickoff_at: None,
            over: false,
            last_touch: None,
        }
    }

    /// A robot touches the ball, as `now` describes it at `now.t`: a new spell of contact
    /// unless the same robot touched it within [`TOUCH_GAP_S`], when the spell's start is kept.
    pub fn touched(&mut self, now: Touch) {
        match &mut self.last_touch {
            Some((touch, seen)) if touch.robot == now.robot && now.t - *seen <= TOUCH_GAP_S => {
                *seen = now.t;
            }
            _ => self.last_touch = Some((now, now.t)),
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
        let by = side.scorer();
        let last_touch = self.last_touch.map(|(touch, _)| touch);
        let goal = Goal {
            t: time,
            by,
            own_goal: last_touch.is_some_and(|touch| touch.robot != by),
            last_touch,
        };
        self.last_touch = None;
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

/// How far past a wall line a standing robot's torso must be to have left the field, m: past
/// the 0.1 m wall and more, where no robot on the field can reach with its torso (its base box
/// is 0.18 m from the torso origin at most).
pub const OFF_FIELD_MARGIN_M: f64 = 0.25;
/// How far inside the wall it crossed a robot that left the field is put back, m (the open
/// field's margin, where the training's starts begin).
pub const PUT_BACK_INSET_M: f64 = 0.4;

/// Whether a robot's torso at ground point `xy` is off the field: more than
/// [`OFF_FIELD_MARGIN_M`] past a wall line, and not in a goal (a robot may walk into one).
pub fn is_off_field(field: &FieldSpec, xy: [f64; 2]) -> bool {
    let in_a_goal = xy[0].abs() <= field.length / 2.0 + field.goal_depth
        && xy[1].abs() <= field.goal_width / 2.0;
    !in_a_goal && !field.contains(xy, -OFF_FIELD_MARGIN_M)
}

/// Where robot `index`, off the field at `xy`, is put back: the nearest point
/// [`PUT_BACK_INSET_M`] inside the walls, standing, facing the goal it attacks.
pub fn put_back_placement(field: &FieldSpec, index: usize, xy: [f64; 2]) -> Placement {
    let (hx, hy) = (
        field.length / 2.0 - PUT_BACK_INSET_M,
        field.width / 2.0 - PUT_BACK_INSET_M,
    );
    Placement {
        xy: [xy[0].clamp(-hx, hx), xy[1].clamp(-hy, hy)],
        ..kickoff_placement(index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_past_a_wall_is_off_the_field_and_put_back_inside_by_it() {
        let field = FieldSpec::default();
        // On the field, by a wall, leaning over it, and in a goal: not off.
        for xy in [[0.0, 0.0], [2.9, 1.9], [0.5, 2.2], [3.4, 0.3]] {
            assert!(!is_off_field(&field, xy), "{xy:?}");
        }
        // Beyond a side wall, beyond an end wall beside the goal, behind a goal.
        for xy in [[0.8, 2.49], [3.5, 1.2], [-3.7, 0.0], [-1.0, -3.0]] {
            assert!(is_off_field(&field, xy), "{xy:?}");
            let p = put_back_placement(&field, 1, xy);
            assert!(field.contains(p.xy, PUT_BACK_INSET_M - 1e-9), "{:?}", p.xy);
            assert!(!is_off_field(&field, p.xy));
            assert_eq!(p.yaw, kickoff_placement(1).yaw);
        }
        // By the wall it crossed: only the coordinate across that wall moves.
        assert_eq!(put_back_placement(&field, 0, [0.8, 2.49]).xy, [0.8, 1.6]);
    }

    fn touch(
        robot: usize,
        t: f64,
        ball_xy: [f64; 2],
        ball_velocity: [f64; 2],
        toucher_down: bool,
    ) -> Touch {
        Touch {
            robot,
            t,
            ball_xy,
            ball_velocity,
            toucher_xy: [ball_xy[0] - 0.2, ball_xy[1]],
            toucher_down,
            other_xy: None,
        }
    }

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
            Call::Goal(Goal {
                t: 2.0,
                by: 0,
                own_goal: false,
                last_touch: None,
            })
        );
        // The ball still sits in the goal: no second goal, and no kick-off before 1 s.
        assert_eq!(r.observe(&f, 2.5, IN_EAST), Call::Play);
        assert_eq!(r.observe(&f, 3.0, IN_EAST), Call::KickOff);
        assert_eq!(r.observe(&f, 3.01, CENTRE), Call::Play);
        assert_eq!(
            r.observe(&f, 9.0, IN_WEST),
            Call::Goal(Goal {
                t: 9.0,
                by: 1,
                own_goal: false,
                last_touch: None,
            })
        );
        assert_eq!(r.score(), [1, 1]);
        assert_eq!(r.goals().len(), 2);
    }

    #[test]
    fn a_goal_last_touched_by_the_defender_is_an_own_goal() {
        let f = FieldSpec::default();
        let mut r = Referee::new(MatchRules::default());
        // Robot 1 defends the east goal; it touched the ball last.
        r.touched(touch(0, 1.0, [0.0, 0.0], [0.0, 0.0], false));
        r.touched(touch(1, 1.5, [2.0, 0.0], [1.0, 0.0], false));
        let Call::Goal(g) = r.observe(&f, 2.0, IN_EAST) else {
            panic!("a goal")
        };
        assert_eq!((g.by, g.own_goal), (0, true));
        assert_eq!(g.last_touch.map(|t| (t.robot, t.t)), Some((1, 1.5)));
        // After the kick-off nobody has touched the ball: not an own goal.
        assert_eq!(r.observe(&f, 3.0, IN_EAST), Call::KickOff);
        let Call::Goal(g) = r.observe(&f, 9.0, IN_WEST) else {
            panic!("a goal")
        };
        assert_eq!((g.by, g.own_goal), (1, false));
        // The attacker's own touch: a goal like any other.
        r.observe(&f, 10.0, IN_WEST);
        r.observe(&f, 10.01, CENTRE);
        r.touched(touch(0, 11.0, [0.0, 0.0], [0.0, 0.0], false));
        let Call::Goal(g) = r.observe(&f, 12.0, IN_EAST) else {
            panic!("a goal")
        };
        assert_eq!((g.by, g.own_goal), (0, false));
    }

    #[test]
    fn a_touch_is_dated_from_its_first_contact_and_says_how_the_ball_came() {
        let f = FieldSpec::default();
        let mut r = Referee::new(MatchRules::default());
        // Robot 1 (defending east) meets a ball rolling east at 0.8 m/s and stays on it.
        for k in 0..10 {
            let t = 1.0 + 0.01 * k as f64;
            r.touched(touch(1, t, [2.0, 0.0], [0.8, 0.0], false));
        }
        // A gap longer than a spell's: a new touch, by the same robot, of a still ball.
        r.touched(touch(1, 1.2, [2.5, 0.0], [0.0, 0.0], true));
        let Call::Goal(g) = r.observe(&f, 2.0, IN_EAST) else {
            panic!("a goal")
        };
        let last = g.last_touch.unwrap();
        assert_eq!((last.t, last.toucher_down), (1.2, true));
        assert_eq!(g.ball_goalward_before_touch(&f), Some(0.0));

        r.observe(&f, 3.0, IN_EAST);
        r.observe(&f, 3.01, CENTRE);
        for k in 0..10 {
            let t = 4.0 + 0.01 * k as f64;
            r.touched(touch(1, t, [2.0, 0.0], [0.8, 0.0], false));
        }
        let Call::Goal(g) = r.observe(&f, 5.0, IN_EAST) else {
            panic!("a goal")
        };
        assert_eq!(g.last_touch.unwrap().t, 4.0);
        let goalward = g.ball_goalward_before_touch(&f).unwrap();
        assert!((goalward - 0.8).abs() < 1e-9, "{goalward}");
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
