//! What kind each own goal was, from the referee's record of the last touch: a defender lying
//! where the ball ran into it, a ball already rolling in that glanced off a standing defender,
//! or a ball the defender itself moved into its goal. The first two are not the walk's or the
//! plan's doing in the same way as the third; the own-goal figure alone does not tell them apart.

use serde::Serialize;
use tinker_sim::soccer::field::FieldSpec;
use tinker_sim::soccer::referee::Goal;

/// A ball rolling toward the goal's centre at least this fast before the touch was going in
/// already, m/s (a shot or a pass; the BSKN's own pushes of a ball it walks with start it from
/// below this).
pub const GOALWARD_MPS: f64 = 0.3;

/// Own goals by how the last touch came about.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct OwnGoalKinds {
    /// The defender's controller said it was fallen when the touch began.
    pub defender_down: u64,
    /// Standing, it met a ball already rolling toward its goal at ≥ [`GOALWARD_MPS`].
    pub deflected: u64,
    /// Standing, it met a slower ball, or one going elsewhere: it moved the ball in itself
    /// (also: no touch recorded, as in reports from before touches were).
    pub walked_in: u64,
}

impl OwnGoalKinds {
    /// The own goals among `goals`, by kind.
    pub fn of<'g>(goals: impl IntoIterator<Item = &'g Goal>, field: &FieldSpec) -> Self {
        let mut kinds = Self::default();
        for goal in goals.into_iter().filter(|g| g.own_goal) {
            match goal.last_touch {
                Some(touch) if touch.toucher_down => kinds.defender_down += 1,
                Some(_)
                    if goal
                        .ball_goalward_before_touch(field)
                        .is_some_and(|v| v >= GOALWARD_MPS) =>
                {
                    kinds.deflected += 1
                }
                _ => kinds.walked_in += 1,
            }
        }
        kinds
    }

    /// These and `other` together.
    pub fn plus(self, other: Self) -> Self {
        Self {
            defender_down: self.defender_down + other.defender_down,
            deflected: self.deflected + other.deflected,
            walked_in: self.walked_in + other.walked_in,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tinker_sim::soccer::referee::Touch;

    fn own_goal(ball_velocity: [f64; 2], toucher_down: bool) -> Goal {
        // Robot 0 scores in the east goal; robot 1, defending it, touched last.
        Goal {
            t: 10.0,
            by: 0,
            own_goal: true,
            last_touch: Some(Touch {
                robot: 1,
                t: 9.0,
                ball_xy: [2.0, 0.0],
                ball_velocity,
                toucher_xy: [1.8, 0.0],
                toucher_down,
                other_xy: None,
            }),
        }
    }

    #[test]
    fn own_goals_split_by_the_defender_and_the_ball_it_met() {
        let field = FieldSpec::default();
        let goals = [
            own_goal([0.0, 0.0], true),
            own_goal([0.8, 0.0], false),
            own_goal([0.05, 0.0], false),
            own_goal([-0.8, 0.0], false),
            Goal {
                own_goal: false,
                ..own_goal([0.8, 0.0], false)
            },
        ];
        let kinds = OwnGoalKinds::of(&goals, &field);
        assert_eq!(
            kinds,
            OwnGoalKinds {
                defender_down: 1,
                deflected: 1,
                walked_in: 2,
            }
        );
        assert_eq!(kinds.plus(kinds).walked_in, 4);
    }
}
