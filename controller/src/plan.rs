//! The planned approach to the ball: which way to kick it, where to stand for that kick, and a
//! way round the ball when the robot is on the wrong side of it — run every tick before the
//! BSKN's observation is built, from the exteroception alone.
//!
//! The BSKN was trained to walk to the ball and kick; it reaches the ball from whatever side it
//! comes. The plan shows it a *target* in place of the ball until the robot stands behind the
//! ball on the ball → goal line: the approach point behind the ball, or a side point to walk
//! round it, with zero velocity. Once aligned the BSKN sees the real ball and kicks through it.
//! When the opponent is at the ball first, the robot gives way: it is shown a point
//! goal-side of the ball, out of the kick line, instead of walking into the other robot.
//! Everything is in the robot's heading frame (x forward, y left), as the state carries it; the
//! field's frame comes from the two goal centres. Pure, allocation-free and deterministic.

use serde::{Deserialize, Serialize};
use tinker_shared::RobotState;
use tinker_shared::messages::state_flags;

/// The planner's settings (lengths in m, angles in degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanConfig {
    /// The robot is aligned (it sees the real ball) when robot → ball is within this angle of
    /// the kick direction.
    pub align_deg: f64,
    /// The approach point lies this far behind the ball on the kick line.
    pub approach_m: f64,
    /// Walking round the ball: the side point lies this far to the robot's side of the ball…
    pub side_m: f64,
    /// …and this far behind it.
    pub behind_m: f64,
    /// Half the field's inside width (its half length comes from the goal centres).
    pub half_width_m: f64,
    /// Planned points keep this far from the walls (the robot's body).
    pub wall_margin_m: f64,
    /// Give way to an opponent nearer the ball (the default; `None`: contest every ball, what
    /// every recording made before this field existed ran with, `--no-give-way`).
    #[serde(default)]
    pub give_way: Option<GiveWay>,
    /// Never send the ball toward the own goal's mouth (the default; `None`: what every
    /// recording made before this field existed ran with).
    #[serde(default)]
    pub own_goal_mouth: Option<GoalMouth>,
}

/// The own goal's mouth, kept clear by the kick direction: along the own end line, the wall
/// turns the kick sideways, and the side toward the middle walks the ball into the own goal
/// (docs/soccer.md "The planned approach").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GoalMouth {
    /// Half the goal's width, m (the goal line runs ± this about the goal centre).
    pub half_width_m: f64,
    /// A kick direction is refused if, within `reach_m` of the ball along it, the ball would
    /// come nearer the goal line than both this and where it lies now.
    pub zone_m: f64,
    pub reach_m: f64,
}

impl Default for GoalMouth {
    /// The field's 1.5 m goal; a zone of 0.5 m and a reach of 1 m: a push, not a shot.
    fn default() -> Self {
        Self {
            half_width_m: 0.75,
            zone_m: 0.5,
            reach_m: 1.0,
        }
    }
}

impl GoalMouth {
    /// Whether the ball at `ball` (field frame), sent along `dir` (field frame, unit), comes
    /// nearer the goal line at `x = -half_length` than both the zone and it lies now.
    fn entered_by(&self, ball: [f64; 2], dir: [f64; 2], half_length: f64) -> bool {
        const SAMPLES: u32 = 20;
        let to_mouth = |p: [f64; 2]| {
            let dy = (p[1].abs() - self.half_width_m).max(0.0);
            (p[0] + half_length).max(0.0).hypot(dy)
        };
        let limit = self.zone_m.min(to_mouth(ball));
        (1..=SAMPLES).any(|k| {
            let s = self.reach_m * f64::from(k) / f64::from(SAMPLES);
            to_mouth(add(ball, scale(dir, s))) < limit - 1e-9
        })
    }
}

/// When the opponent is at the ball first, wait goal-side of it instead of walking into it:
/// two robots at one ball is where most falls come from (docs/soccer.md "Giving way").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GiveWay {
    /// The opponent contests the ball when it is within this distance of it and nearer to it
    /// than the robot…
    pub contest_m: f64,
    /// …and the robot then waits this far from the ball toward the own goal…
    pub guard_m: f64,
    /// …and this far to the side of the ball → own-goal line, on the robot's side of it: out
    /// of the line the opponent kicks along, where a shot would glance off it.
    pub aside_m: f64,
}

impl Default for GiveWay {
    /// 0.6 m, 0.8 m and 0.4 m: measured in matches (docs/soccer.md "Giving way").
    fn default() -> Self {
        Self {
            contest_m: 0.6,
            guard_m: 0.8,
            aside_m: 0.4,
        }
    }
}

impl Default for PlanConfig {
    /// θ 35°, r 0.3 m, s 0.4 m: measured in front of the shipped BSKN (docs/soccer.md "The
    /// planned approach"; figures in BENCHMARKS.md "Soccer: corners").
    fn default() -> Self {
        Self {
            align_deg: 35.0,
            approach_m: 0.3,
            side_m: 0.4,
            behind_m: 0.15,
            half_width_m: 2.0,
            wall_margin_m: 0.25,
            give_way: Some(GiveWay::default()),
            own_goal_mouth: Some(GoalMouth::default()),
        }
    }
}

/// What the plan asks of the robot now.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// Behind the ball on the kick line: go through the ball.
    Kick,
    /// Behind the ball but off the line: walk to the approach point.
    Approach,
    /// Level with or ahead of the ball: walk round it by the side point.
    GoAround,
    /// The opponent is at the ball first: wait goal-side of it (`GiveWay`).
    GiveWay,
}

/// The plan of one tick, in the heading frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    pub phase: Phase,
    /// Unit kick direction (ball → target goal, turned out of a corner or off a wall).
    pub kick_dir: [f64; 2],
    /// Where the robot should stand to kick, facing `kick_dir`.
    pub approach: [f64; 2],
    /// The point the BSKN is shown in place of the ball (the ball itself when kicking).
    pub target: [f64; 2],
}

/// The field's frame seen from the robot: origin midway between the goal centres, x toward
/// the target goal.
#[derive(Debug, Clone, Copy)]
struct FieldFrame {
    origin: [f64; 2],
    ex: [f64; 2],
    half_length: f64,
}

impl FieldFrame {
    fn new(target_goal: [f64; 2], own_goal: [f64; 2]) -> Self {
        let axis = sub(target_goal, own_goal);
        let length = norm(axis);
        Self {
            origin: scale(add(target_goal, own_goal), 0.5),
            ex: if length > 1e-9 {
                scale(axis, 1.0 / length)
            } else {
                [1.0, 0.0]
            },
            half_length: length / 2.0,
        }
    }

    fn field_of(&self, p: [f64; 2]) -> [f64; 2] {
        let d = sub(p, self.origin);
        [dot(d, self.ex), dot(d, perp(self.ex))]
    }

    fn heading_of(&self, f: [f64; 2]) -> [f64; 2] {
        add(
            self.origin,
            add(scale(self.ex, f[0]), scale(perp(self.ex), f[1])),
        )
    }

    /// How far `p` lies outside the planned area (0 inside), and `p` moved into it.
    fn clamp(&self, p: [f64; 2], cfg: &PlanConfig) -> (f64, [f64; 2]) {
        let f = self.field_of(p);
        let hx = (self.half_length - cfg.wall_margin_m).max(0.0);
        let hy = (cfg.half_width_m - cfg.wall_margin_m).max(0.0);
        let c = [f[0].clamp(-hx, hx), f[1].clamp(-hy, hy)];
        (norm(sub(f, c)), self.heading_of(c))
    }
}

/// Turns of the ideal kick line tried when a wall blocks its approach point, radians
/// (alternating sides, smallest first; up to 90°).
const TURNS: [f64; 19] = {
    let step = std::f64::consts::PI / 18.0;
    let mut t = [0.0; 19];
    let mut i: usize = 1;
    while i < 19 {
        let k = i.div_ceil(2) as f64;
        t[i] = if i % 2 == 1 { k * step } else { -k * step };
        i += 1;
    }
    t
};

/// What the plan is made from, seen from the robot (in its heading frame, or any frame with
/// the robot at `me`): the ball, the goal it attacks, the goal it defends and the opponent if
/// it is seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scene {
    pub ball: [f64; 2],
    pub target_goal: [f64; 2],
    pub own_goal: [f64; 2],
    pub opponent: Option<[f64; 2]>,
}

impl Scene {
    /// The scene of a robot state, if the ball is seen (the opponent where it is seen).
    pub fn of_state(state: &RobotState) -> Option<Self> {
        (state.flags & state_flags::BALL_VALID != 0).then(|| Self {
            ball: state.ball_position,
            target_goal: state.target_goal,
            own_goal: state.own_goal,
            opponent: (state.flags & state_flags::OPPONENT_VALID != 0)
                .then_some(state.opponent_position),
        })
    }

    fn moved(&self, by: [f64; 2]) -> Self {
        Self {
            ball: add(self.ball, by),
            target_goal: add(self.target_goal, by),
            own_goal: add(self.own_goal, by),
            opponent: self.opponent.map(|o| add(o, by)),
        }
    }
}

/// The plan for a robot at the origin of its heading frame.
pub fn plan(scene: &Scene, cfg: &PlanConfig) -> Plan {
    let Scene {
        ball,
        target_goal,
        own_goal,
        opponent,
    } = *scene;
    let field = FieldFrame::new(target_goal, own_goal);
    let ideal = unit_or(sub(target_goal, ball), field.ex);
    // The kick direction whose approach point the robot can reach: the ideal one if its
    // approach point is inside the walls (or less than a third of the approach distance out:
    // it is then moved in), else the smallest turn that brings it inside — or, in a corner
    // where none does, the one that comes nearest — never toward the own goal, and, where
    // another will do, not along the own end line into its mouth.
    let tolerance = cfg.approach_m / 3.0;
    let ball_f = field.field_of(ball);
    let mut best = (f64::INFINITY, ideal);
    for turn in TURNS {
        let d = rotate(ideal, turn);
        if dot(d, field.ex) < 0.0 {
            continue;
        }
        let (outside, _) = field.clamp(sub(ball, scale(d, cfg.approach_m)), cfg);
        let excess = (outside - tolerance).max(0.0);
        let d_f = [dot(d, field.ex), dot(d, perp(field.ex))];
        let into_mouth = cfg
            .own_goal_mouth
            .is_some_and(|m| m.entered_by(ball_f, d_f, field.half_length));
        let cost = excess * 10.0 + turn.abs() * 1e-3 + if into_mouth { 100.0 } else { 0.0 };
        if cost < best.0 {
            best = (cost, d);
        }
        if excess == 0.0 && !into_mouth {
            break;
        }
    }
    let kick_dir = best.1;
    let (_, approach) = field.clamp(sub(ball, scale(kick_dir, cfg.approach_m)), cfg);

    let to_ball = ball;
    let aligned = angle_between(to_ball, kick_dir) < cfg.align_deg.to_radians();
    // The robot's offset from the ball along the kick line: negative behind the ball.
    let from_ball = scale(ball, -1.0);
    let along = dot(from_ball, kick_dir);
    let (phase, target) = if aligned && along < 0.0 {
        (Phase::Kick, ball)
    } else if along > -cfg.behind_m {
        let side = across_toward(kick_dir, from_ball);
        let point = add(
            ball,
            add(scale(side, cfg.side_m), scale(kick_dir, -cfg.behind_m)),
        );
        (Phase::GoAround, field.clamp(point, cfg).1)
    } else {
        (Phase::Approach, approach)
    };
    let contested = |gw: &GiveWay, o: [f64; 2]| {
        let d = norm(sub(ball, o));
        d < gw.contest_m && d < norm(ball)
    };
    let (phase, target) = match (cfg.give_way, opponent) {
        (Some(gw), Some(o)) if contested(&gw, o) => {
            let back = unit_or(sub(own_goal, ball), scale(field.ex, -1.0));
            let side = across_toward(back, from_ball);
            let guard = add(ball, add(scale(back, gw.guard_m), scale(side, gw.aside_m)));
            (Phase::GiveWay, field.clamp(guard, cfg).1)
        }
        _ => (phase, target),
    };
    Plan {
        phase,
        kick_dir,
        approach,
        target,
    }
}

/// The plan for a robot at `me` in the field's frame (the scene in that frame too): the
/// planner is given the scene relative to the robot — it needs no heading, being built from
/// vectors alone — and its points are moved back. For whoever sees the field from
/// above: the trainer's reward (from the truth), the live view and the recordings' drawing.
pub fn field_plan(me: [f64; 2], scene: &Scene, cfg: &PlanConfig) -> Plan {
    let p = plan(&scene.moved(scale(me, -1.0)), cfg);
    Plan {
        approach: add(p.approach, me),
        target: add(p.target, me),
        ..p
    }
}

fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + b[0], a[1] + b[1]]
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn scale(a: [f64; 2], k: f64) -> [f64; 2] {
    [a[0] * k, a[1] * k]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn norm(a: [f64; 2]) -> f64 {
    a[0].hypot(a[1])
}

/// `a` turned +90°.
fn perp(a: [f64; 2]) -> [f64; 2] {
    [-a[1], a[0]]
}

/// `d` turned 90° toward the side of the line along `d` that `p` lies on (+90° when on it).
fn across_toward(d: [f64; 2], p: [f64; 2]) -> [f64; 2] {
    let side = perp(d);
    if dot(p, side) >= 0.0 {
        side
    } else {
        scale(side, -1.0)
    }
}

fn rotate(a: [f64; 2], angle: f64) -> [f64; 2] {
    let (s, c) = angle.sin_cos();
    [c * a[0] - s * a[1], s * a[0] + c * a[1]]
}

fn unit_or(a: [f64; 2], fallback: [f64; 2]) -> [f64; 2] {
    let n = norm(a);
    if n > 1e-9 {
        scale(a, 1.0 / n)
    } else {
        fallback
    }
}

/// The angle between two vectors, [0, π] (π/2 if either is zero).
fn angle_between(a: [f64; 2], b: [f64; 2]) -> f64 {
    let n = norm(a) * norm(b);
    if n < 1e-12 {
        return std::f64::consts::FRAC_PI_2;
    }
    (dot(a, b) / n).clamp(-1.0, 1.0).acos()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A robot at field position `xy` heading `yaw` (attacking +x, the field 6 × 4 m): the
    /// heading-frame view of field points.
    struct View {
        xy: [f64; 2],
        yaw: f64,
    }

    impl View {
        fn see(&self, p: [f64; 2]) -> [f64; 2] {
            rotate(sub(p, self.xy), -self.yaw)
        }

        fn field(&self, p: [f64; 2]) -> [f64; 2] {
            add(rotate(p, self.yaw), self.xy)
        }

        fn plan(&self, ball: [f64; 2]) -> (Plan, [f64; 2], [f64; 2]) {
            self.plan_with(ball, None)
        }

        fn plan_with(
            &self,
            ball: [f64; 2],
            opponent: Option<[f64; 2]>,
        ) -> (Plan, [f64; 2], [f64; 2]) {
            let scene = Scene {
                ball: self.see(ball),
                target_goal: self.see([3.0, 0.0]),
                own_goal: self.see([-3.0, 0.0]),
                opponent: opponent.map(|o| self.see(o)),
            };
            let p = plan(&scene, &PlanConfig::default());
            let kick = rotate(p.kick_dir, self.yaw);
            (p, self.field(p.target), kick)
        }
    }

    fn inside(p: [f64; 2]) -> bool {
        p[0].abs() <= 2.75 + 1e-9 && p[1].abs() <= 1.75 + 1e-9
    }

    fn robot(x: f64, y: f64, yaw_deg: f64) -> View {
        View {
            xy: [x, y],
            yaw: yaw_deg.to_radians(),
        }
    }

    #[test]
    fn behind_the_ball_on_the_line_it_kicks_the_real_ball() {
        let (p, target, kick) = robot(-1.0, 0.0, 0.0).plan([0.0, 0.0]);
        assert_eq!(p.phase, Phase::Kick);
        assert!(norm(sub(target, [0.0, 0.0])) < 1e-9);
        assert!((kick[0] - 1.0).abs() < 1e-9 && kick[1].abs() < 1e-9);
    }

    #[test]
    fn behind_but_off_the_line_it_walks_to_the_approach_point() {
        // Ball at the centre, robot behind it but 1 m to the side: 45° off the line.
        let (p, target, _) = robot(-1.0, 1.0, 0.0).plan([0.0, 0.0]);
        assert_eq!(p.phase, Phase::Approach);
        assert!(norm(sub(target, [-0.3, 0.0])) < 1e-9, "{target:?}");
    }

    #[test]
    fn on_the_wrong_side_it_walks_round_the_ball_on_its_own_side() {
        // Robot between the ball and the target goal, a little to the left (+y) of the line.
        let (p, target, _) = robot(1.0, 0.2, 180.0).plan([0.0, 0.0]);
        assert_eq!(p.phase, Phase::GoAround);
        // The side point: 0.4 m to the robot's side, 0.15 m behind the ball.
        assert!(norm(sub(target, [-0.15, 0.4])) < 1e-9, "{target:?}");
        // Never the ball itself: walking at it from here would push it toward the own goal.
        let (p, target, _) = robot(1.0, -0.2, 180.0).plan([0.0, 0.0]);
        assert_eq!(p.phase, Phase::GoAround);
        assert!(
            target[1] < 0.0,
            "round the side the robot is on: {target:?}"
        );
    }

    #[test]
    fn in_front_of_its_own_goal_it_never_drives_the_ball_at_it() {
        // The ball just in front of the own goal, the robot between it and the target goal.
        let (p, target, kick) = robot(-1.5, 0.0, 180.0).plan([-2.5, 0.0]);
        assert_ne!(p.phase, Phase::Kick);
        assert!(kick[0] > 0.9, "the kick goes up the field: {kick:?}");
        assert!(inside(target), "{target:?}");
        // The ball on the own goal line's middle: the approach point stays in the field.
        let (_, target, _) = robot(-2.0, 1.0, 0.0).plan([-2.9, 0.0]);
        assert!(inside(target), "{target:?}");
    }

    #[test]
    fn against_a_side_wall_the_kick_turns_so_the_robot_can_get_behind_it() {
        // The ball 0.1 m from the north wall, level with the robot.
        let ball = [0.0, 1.9];
        let (p, target, kick) = robot(-1.0, 0.0, 0.0).plan(ball);
        // A ball 0.1 m from the wall can only be reached from the field side: the kick runs
        // up the field at the wall (it banks along it), from a point the robot can reach.
        assert!(kick[0] > 0.5, "up the field: {kick:?}");
        assert!(
            kick[1] > 0.0,
            "from the field side, so toward the wall: {kick:?}"
        );
        let approach = robot(-1.0, 0.0, 0.0).field(p.approach);
        assert!(inside(approach), "{approach:?}");
        assert!(
            norm(sub(approach, sub(ball, scale(kick, 0.3)))) <= 0.1 + 1e-9,
            "the approach point is behind the ball, moved in by at most 0.1 m: {approach:?}"
        );
        assert!(inside(target), "{target:?}");
        // Against the south wall, mirrored.
        let (_, target, kick) = robot(-1.0, 0.0, 0.0).plan([0.0, -1.9]);
        assert!(kick[0] > 0.5 && kick[1] < 0.0, "{kick:?}");
        assert!(inside(target), "{target:?}");
        // Against the target end wall beside the goal: the kick turns toward the goal mouth.
        let (_, target, kick) = robot(1.0, 1.0, 0.0).plan([2.9, 1.2]);
        assert!(kick[1] < 0.0, "{kick:?}");
        assert!(inside(target), "{target:?}");
    }

    #[test]
    fn along_its_own_end_line_the_kick_turns_away_from_the_own_goal() {
        // The ball 0.1 m in front of the own (west) end line, beside the goal mouth: the wall
        // behind it turns the kick along the line, and toward the middle is into the goal.
        let field_scene = |ball| Scene {
            ball,
            target_goal: [3.0, 0.0],
            own_goal: [-3.0, 0.0],
            opponent: None,
        };
        let without = PlanConfig {
            own_goal_mouth: None,
            ..PlanConfig::default()
        };
        for (ball, away) in [([-2.9, 1.0], 1.0), ([-2.9, -1.0], -1.0), ([-2.8, 1.5], 1.0)] {
            for robot in [robot(-2.0, 0.0, 0.0), robot(-2.5, 1.8 * away, 180.0)] {
                let (p, target, kick) = robot.plan(ball);
                assert!(
                    kick[1] * away > 0.0,
                    "ball {ball:?}: along the line away from the mouth, {kick:?}"
                );
                assert!(kick[0] >= -1e-9, "ball {ball:?}: {kick:?}");
                assert!(inside(robot.field(p.approach)), "ball {ball:?}");
                assert!(inside(target) || p.phase == Phase::Kick, "ball {ball:?}");
            }
            // What it did before the mouth was kept clear (a recording from before).
            let kick = field_plan([-2.0, 0.0], &field_scene(ball), &without).kick_dir;
            assert!(kick[1] * away < 0.0, "ball {ball:?}: {kick:?}");
        }
        // Far from the own goal the mouth changes nothing: the same plan with it and without.
        let scene = field_scene([2.9, 1.0]);
        assert_eq!(
            field_plan([1.0, 0.0], &scene, &PlanConfig::default()),
            field_plan([1.0, 0.0], &scene, &without)
        );
    }

    #[test]
    fn a_path_into_the_mouth_is_one_that_comes_nearer_its_line() {
        let m = GoalMouth::default();
        // Along the line toward the middle: in; away from it, or up the field: out.
        assert!(m.entered_by([-2.9, 1.0], [0.0, -1.0], 3.0));
        assert!(!m.entered_by([-2.9, 1.0], [0.0, 1.0], 3.0));
        assert!(!m.entered_by([-2.9, 1.0], [1.0, 0.0], 3.0));
        // From farther than the zone, a path that ends 0.6 m off the line never enters it.
        assert!(!m.entered_by([-1.4, 0.0], [-1.0, 0.0], 3.0));
        assert!(m.entered_by([-1.4, 0.0], [-1.0, 0.0], 2.0));
    }

    #[test]
    fn in_every_corner_the_planned_points_stay_inside_and_the_kick_leaves_the_corner() {
        for corner in [[2.8, 1.8], [2.8, -1.8], [-2.8, 1.8], [-2.8, -1.8]] {
            for robot in [
                robot(0.0, 0.0, 0.0),
                robot(0.0, 0.0, 180.0),
                robot(1.0, -1.0, 90.0),
            ] {
                let (p, target, kick) = robot.plan(corner);
                let approach = robot.field(p.approach);
                assert!(inside(approach), "corner {corner:?}: approach {approach:?}");
                assert!(
                    inside(target) || (p.phase == Phase::Kick && target == corner),
                    "corner {corner:?}: a planned target inside, or the ball itself: {target:?}"
                );
                assert!(
                    kick[0] >= -1e-9,
                    "corner {corner:?}: never toward the own goal {kick:?}"
                );
            }
            // From the middle of the field, the robot is shown a point, not sent into the
            // corner at the ball from the wrong side.
            let (p, _, _) = robot(0.0, 0.0, 0.0).plan(corner);
            if corner[0] < 0.0 {
                assert_ne!(p.phase, Phase::Kick, "corner {corner:?}: behind the robot");
            }
        }
    }

    #[test]
    fn between_the_ball_and_the_opponent_it_still_kicks_from_behind() {
        // The robot between the ball (it stands behind it) and the opponent (behind the robot):
        // the robot is nearer the ball, so it kicks, and does not turn back toward the opponent.
        let (p, target, _) = robot(-0.5, 0.0, 0.0).plan_with([0.0, 0.0], Some([-1.0, 0.3]));
        assert_eq!(p.phase, Phase::Kick);
        assert!(norm(target) < 1e-9);
    }

    #[test]
    fn with_the_opponent_at_the_ball_first_it_waits_goal_side() {
        // The opponent 0.3 m from the ball, the robot 1 m from it, behind it a little to the
        // left (+y) of the line.
        let (p, target, _) = robot(-1.0, 0.2, 0.0).plan_with([0.0, 0.0], Some([0.3, 0.0]));
        assert_eq!(p.phase, Phase::GiveWay);
        // 0.8 m from the ball toward the own goal (at -3, 0), 0.4 m to the robot's side.
        assert!(norm(sub(target, [-0.8, 0.4])) < 1e-9, "{target:?}");
        let (_, target, _) = robot(-1.0, -0.2, 0.0).plan_with([0.0, 0.0], Some([0.3, 0.0]));
        assert!(norm(sub(target, [-0.8, -0.4])) < 1e-9, "{target:?}");
        // Without an opponent, or with it farther than 0.6 m from the ball, or farther from
        // the ball than the robot: the robot plays the ball.
        for opponent in [None, Some([0.7, 0.0]), Some([0.0, 1.5])] {
            let (p, _, _) = robot(-1.0, 0.0, 0.0).plan_with([0.0, 0.0], opponent);
            assert_eq!(p.phase, Phase::Kick, "{opponent:?}");
        }
        // The robot nearer than the opponent plays the ball; the opponent, seeing the same
        // scene from its side, gives way: never both at it, never neither.
        let ball = [0.5, 0.5];
        let (me, them) = ([0.2, 0.4], [0.9, 0.6]);
        let (p, _, _) = robot(me[0], me[1], 0.0).plan_with(ball, Some(them));
        assert_ne!(p.phase, Phase::GiveWay);
        let (p, _, _) = robot(them[0], them[1], 180.0).plan_with(ball, Some(me));
        assert_eq!(p.phase, Phase::GiveWay);
    }

    #[test]
    fn giving_way_by_the_own_goal_the_guard_point_stays_inside() {
        let (p, target, _) = robot(-1.0, 1.0, 0.0).plan_with([-2.8, 0.1], Some([-2.6, 0.2]));
        assert_eq!(p.phase, Phase::GiveWay);
        assert!(inside(target), "{target:?}");
    }

    #[test]
    fn giving_way_is_on_by_default_and_off_in_a_recording_from_before_it() {
        let old = r#"{"align_deg":35.0,"approach_m":0.3,"side_m":0.4,"behind_m":0.15,
            "half_width_m":2.0,"wall_margin_m":0.25}"#;
        let cfg: PlanConfig = serde_json::from_str(old).unwrap();
        assert_eq!(cfg.give_way, None);
        assert_eq!(cfg.own_goal_mouth, None);
        let on = PlanConfig::default();
        assert_eq!(on.give_way, Some(GiveWay::default()));
        assert_eq!(on.own_goal_mouth, Some(GoalMouth::default()));
        let back: PlanConfig = serde_json::from_str(&serde_json::to_string(&on).unwrap()).unwrap();
        assert_eq!(back, on);
    }

    #[test]
    fn the_kick_turns_are_alternating_and_growing() {
        assert_eq!(TURNS[0], 0.0);
        for i in 1..TURNS.len() {
            assert!(TURNS[i].abs() >= TURNS[i - 1].abs() - 1e-12);
        }
        assert!((TURNS[18].abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    proptest::proptest! {
        /// Wherever the robot, the ball, the goals and the opponent are: finite output, a unit
        /// kick direction never toward the own goal, and planned points inside the walls.
        #[test]
        fn the_plan_is_finite_and_stays_inside(
            x in -2.9f64..2.9, y in -1.9f64..1.9, yaw in -3.2f64..3.2,
            bx in -2.93f64..2.93, by in -1.93f64..1.93,
            ox in -2.9f64..2.9, oy in -1.9f64..1.9, seen in proptest::bool::ANY,
        ) {
            let view = robot(x, y, yaw.to_degrees());
            let (p, target, kick) = view.plan_with([bx, by], seen.then_some([ox, oy]));
            proptest::prop_assert!(target.iter().chain(&kick).all(|v| v.is_finite()));
            proptest::prop_assert!((norm(kick) - 1.0).abs() < 1e-9);
            proptest::prop_assert!(kick[0] >= -1e-9);
            proptest::prop_assert!(inside(view.field(p.approach)));
            proptest::prop_assert!(p.phase == Phase::Kick || inside(target));
        }
    }

    #[test]
    fn the_field_plan_is_the_heading_frame_plan_turned_and_moved() {
        let cfg = PlanConfig::default();
        let (me, yaw) = ([0.7, -0.4], 2.1_f64);
        let (ball, goal, own) = ([1.6, 1.2], [2.5, 0.0], [-2.5, 0.0]);
        let opponent = Some([1.9, 1.0]);
        let scene = Scene {
            ball,
            target_goal: goal,
            own_goal: own,
            opponent,
        };
        let w = field_plan(me, &scene, &cfg);
        // The same scene in the robot's heading frame.
        let (s, c) = yaw.sin_cos();
        let to_heading = |p: [f64; 2]| {
            let d = [p[0] - me[0], p[1] - me[1]];
            [c * d[0] + s * d[1], -s * d[0] + c * d[1]]
        };
        let from_heading = |p: [f64; 2]| [me[0] + c * p[0] - s * p[1], me[1] + s * p[0] + c * p[1]];
        let seen = Scene {
            ball: to_heading(ball),
            target_goal: to_heading(goal),
            own_goal: to_heading(own),
            opponent: opponent.map(to_heading),
        };
        let h = plan(&seen, &cfg);
        assert_eq!(w.phase, Phase::GiveWay);
        assert_eq!(w.phase, h.phase);
        for (a, b) in [
            (w.target, from_heading(h.target)),
            (w.approach, from_heading(h.approach)),
        ] {
            assert!(
                (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9,
                "{a:?} {b:?}"
            );
        }
        let k = [
            c * h.kick_dir[0] - s * h.kick_dir[1],
            s * h.kick_dir[0] + c * h.kick_dir[1],
        ];
        assert!((w.kick_dir[0] - k[0]).abs() < 1e-9 && (w.kick_dir[1] - k[1]).abs() < 1e-9);
    }
}
