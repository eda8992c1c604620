//! The ball-seeking-and-kicking task (BSKN): 20 s episodes on the soccer field, the robot
//! standing at a random point and heading (or lying, getting up under a frozen FRN, in a share
//! of them) and the ball placed by [`crate::starts`], on the walk oscillator (d_h = 40°). Robot
//! 0 learns and attacks the east (+x) goal; in part of the environments an [`crate::opponent`]
//! attacks the other. The policy fills both slots, and a fall ends the episode: in a match the
//! FRN takes over there.
//!
//! The reward is the paper's four terms plus the ball terms the task needs, the sum clipped at
//! ≥ 0 (docs/sources.md §9); each term is a field of [`BsknWeights`]. Why each is there:
//! docs/training.md "The BSKN"; the measurements behind them: docs/experiments.md.

use crate::frozen::FrozenPolicy;
use crate::randomize::Randomizer;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tinker_controller::getup::GetUp;
use tinker_controller::plan::{PlanConfig, Scene, field_plan};
use tinker_controller::posture::{RiseRule, is_fallen_raw};
use tinker_controller::{Policy, TickConfig};
use tinker_shared::NUM_JOINTS;
use tinker_sim::soccer::field::ground_distance;
use tinker_sim::soccer::perception::heading;
use tinker_sim::{FieldSpec, GoalSide, SimWorld};

use crate::env::{Outcome, Task};
use crate::frn::lying;
use crate::handover::{HandOver, walking_tick};
use crate::opponent::Opponent;
use crate::posture_terms::{height_shortfall, pitch_and_roll};
use crate::starts::{random_ball, random_robot, robot_by_a_wall, weighted_corner_ball};

/// Reward weights, one per term. The per-step terms (v_fwd, d in m, angles in rad, speeds in
/// m/s, u the filtered action) are summed and clipped at ≥ 0; the last three end the episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BsknWeights {
    /// R_progress = progress·clamp(v_fwd, −0.3, 0.3), the forward speed along the heading.
    pub progress: f64,
    /// R_approach = approach·(1 − d_goal / d_max): the ball's distance to the target goal's
    /// centre against the field's diagonal.
    pub approach: f64,
    /// R_stability = −stability·(|pitch| + |roll|).
    pub stability: f64,
    /// R_efficiency = −efficiency·Σ|u_i|.
    pub efficiency: f64,
    /// R_alive, paid every step the robot is up: with the clip, a fall costs what it forgoes.
    pub alive: f64,
    /// R_seek = seek·clamp(rate of closing on the point 0.25 m behind the ball on the goal line,
    /// −0.3, 0.3): leads the robot to the ball, from the side that kicks it toward the goal.
    pub seek: f64,
    /// R_face = face·cos(bearing of the ball).
    pub face: f64,
    /// R_kick = kick·clamp(ball velocity toward the goal, 0, 1.5).
    pub kick: f64,
    /// R_height = −height·clamp((0.26 − z) / (0.26 − 0.22), 0, 1), z the torso height: a
    /// price on sinking toward the fall line (0: off, as the shipped run).
    pub height: f64,
    /// Paid on the step the ball enters the attacked goal (success).
    pub goal: f64,
    /// Paid (negative) on the step that ends the episode with a fall.
    pub fall: f64,
    /// Paid (negative) on the step the ball enters the goal robot 0 defends (failure). 0 in the
    /// shipped run, where the lost future reward was the only price.
    pub own_goal: f64,
    /// R_away = −away·clamp(ball velocity toward the own goal's centre, 0, 1.5): the price on
    /// walking the ball the wrong way (0: off, as the shipped run).
    pub away: f64,
}

impl Default for BsknWeights {
    fn default() -> Self {
        Self {
            progress: 1.0,
            approach: 1.0,
            stability: 1.0,
            efficiency: 0.02,
            alive: 0.5,
            seek: 2.0,
            face: 0.3,
            kick: 3.0,
            height: 0.0,
            goal: 50.0,
            fall: 20.0,
            own_goal: 0.0,
            away: 0.0,
        }
    }
}

/// Speed cap of the progress and seek terms, m/s (the walk's speed, docs/sources.md §9).
const SPEED_CAP: f64 = 0.3;
/// A shot: the ball brought this much closer to the target goal's centre, m (the corner
/// scenario's definition; training counts the same).
pub const SHOT_GAIN_M: f64 = 1.0;
/// How far behind the ball (away from the goal) the seek term aims, m.
const BEHIND_BALL: f64 = 0.25;

/// How one episode went, for the curve and the evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct BsknEpisode {
    /// The ball started within 0.3 m of a corner.
    pub corner: bool,
    /// An opponent robot was on the field.
    pub opponent: bool,
    pub goal: bool,
    /// The ball went into the goal robot 0 defends (kicked there by either robot).
    pub own_goal: bool,
    pub fell: bool,
    /// The ball came at least [`SHOT_GAIN_M`] closer to the goal's centre than it started (a shot).
    pub shot: bool,
    /// Ball–goal distance at the start and the least reached, m.
    pub start_goal_distance: f64,
    pub best_goal_distance: f64,
    /// Least torso–ball distance, m.
    pub closest_ball: f64,
    /// The episode started lying (a get-up start).
    pub getup: bool,
}

pub struct BsknTask {
    pub field: FieldSpec,
    pub weights: BsknWeights,
    /// Share of episodes with the ball near a corner.
    pub corner_share: f64,
    /// Of those, the share by the attacked goal (None: the four corners alike, as the shipped
    /// run). Why: in the corner scenario the two corners by the attacked goal gave about half
    /// the shots the other two did (`tinker eval corners`): the ball has to come out along the
    /// end line there, a push the uniform draw shows a quarter as often as the open field.
    pub attacked_corner_share: Option<f64>,
    /// Share of the standing starts with the robot 0.2–0.4 m from a wall
    /// (`starts::WALL_STRIP_M`; the rest, and every get-up start, at least 0.4 m in). Why: in
    /// matches the robots spend much of the play by the walls, where the ball goes, and the
    /// falls that chain into an unrecovered one were there — a strip no start covered
    /// (docs/experiments.md "The reward terms' evidence"). Standing starts only, so it reaches
    /// those chains at one remove: the walking near a wall, not the hand-over there.
    pub wall_start_share: f64,
    /// Keep the seek point this far inside the walls, m (None: as the first runs, unclamped).
    pub seek_clearance: Option<f64>,
    /// The controller's rise rule (when a fallen robot counts as up again; the shipped BSKN's
    /// runs were trained under `RiseRule::PAPER`).
    pub rise: RiseRule,
    /// How the tick runs the frozen FRN of the get-up starts (`tinker_controller::getup`):
    /// what it was trained with, as in the runtime.
    pub get_up: GetUp,
    /// The second robot, when this environment's scene has one.
    pub opponent: Option<Opponent>,
    /// The frozen FRN in the fallen slot, and the share of episodes that start lying.
    pub getup: Option<(FrozenPolicy, f64)>,
    /// Train on the planned approach (`tinker_controller::plan`): the tick shows the policy the
    /// plan's target as the runtime does, and the seek, face and kick terms follow the plan —
    /// close on its target, face it, drive the ball along its kick direction. None: the ball
    /// itself and the point behind it on the goal line, as the shipped run.
    pub plan: Option<PlanConfig>,
    /// Domain randomisation of robot 0, drawn each episode (None: the nominal world).
    pub randomizer: Option<Randomizer>,
    /// The randomiser's own stream (pushes come between resets), seeded from the episode's.
    randomizer_rng: ChaCha8Rng,
    /// This episode's hand-over from the FRN (a standing start: none to wait for).
    getting_up: HandOver,
    steps: u32,
    /// Distance to the seek point after the previous step, m.
    previous_seek: f64,
    episode: BsknEpisode,
    /// Episodes ended since last read.
    pub ended: Vec<BsknEpisode>,
    dt: f64,
}

impl BsknTask {
    pub fn new(field: FieldSpec) -> Self {
        Self {
            field,
            weights: BsknWeights::default(),
            corner_share: 1.0 / 3.0,
            attacked_corner_share: None,
            wall_start_share: 0.0,
            seek_clearance: None,
            rise: RiseRule::default(),
            get_up: GetUp::SHIPPED,
            opponent: None,
            getup: None,
            plan: None,
            randomizer: None,
            randomizer_rng: ChaCha8Rng::seed_from_u64(0),
            getting_up: HandOver::standing(),
            steps: 0,
            previous_seek: 0.0,
            episode: BsknEpisode::default(),
            ended: Vec::new(),
            dt: 0.01,
        }
    }
}

/// The point `BEHIND_BALL` m behind the ball, on the line from the goal through the ball —
/// kept `clearance` m inside the walls when given. Why the option: with the ball in a corner by
/// the attacked goal, the unclamped point lies in or behind the side wall, where no robot can
/// stand, so the term pulled it into the wall beside the ball rather than to the one place a
/// push along the end line starts from (the corner figure, `tinker eval corners --plot`).
fn seek_point(
    ball: [f64; 2],
    goal: [f64; 2],
    field: &FieldSpec,
    clearance: Option<f64>,
) -> [f64; 2] {
    let d = ground_distance(ball, goal).max(1e-6);
    let p = [
        ball[0] - BEHIND_BALL * (goal[0] - ball[0]) / d,
        ball[1] - BEHIND_BALL * (goal[1] - ball[1]) / d,
    ];
    match clearance {
        Some(c) => {
            // max(0): a clearance wider than the field pins the point to the centre line.
            let (hx, hy) = (
                (field.length / 2.0 - c).max(0.0),
                (field.width / 2.0 - c).max(0.0),
            );
            [p[0].clamp(-hx, hx), p[1].clamp(-hy, hy)]
        }
        None => p,
    }
}

impl BsknTask {
    /// The seek term's point for this task's field and clearance.
    fn seek_point(&self, ball: [f64; 2], goal: [f64; 2]) -> [f64; 2] {
        seek_point(ball, goal, &self.field, self.seek_clearance)
    }
}

/// Ball velocity along the unit direction `d`, m/s.
fn along(v: [f64; 2], d: [f64; 2]) -> f64 {
    v[0] * d[0] + v[1] * d[1]
}

/// Unit vector from `a` to `b` (zero when they meet).
fn unit_from(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let d = [b[0] - a[0], b[1] - a[1]];
    let n = d[0].hypot(d[1]);
    if n > 1e-6 {
        [d[0] / n, d[1] / n]
    } else {
        [0.0, 0.0]
    }
}

impl Task for BsknTask {
    fn reset(&mut self, world: &mut SimWorld, rng: &mut ChaCha8Rng) {
        let corner = rng.random_bool(self.corner_share);
        let ball = match self.attacked_corner_share {
            Some(share) if corner => weighted_corner_ball(&self.field, rng, share),
            _ => random_ball(&self.field, rng, corner),
        };
        let getup = self
            .getup
            .as_ref()
            .is_some_and(|(_, share)| rng.random_bool(*share));
        // Lying robots stay 0.4 m in: a body laid down nearer could reach into the wall.
        let by_wall =
            !getup && self.wall_start_share > 0.0 && rng.random_bool(self.wall_start_share);
        let robot = if by_wall {
            robot_by_a_wall(&self.field, rng, ball, 0.5)
        } else {
            random_robot(&self.field, rng, ball, 0.5)
        };
        world.place_ball(ball, [0.0, 0.0]);
        if getup {
            world.place(&lying(rng, robot.xy, robot.yaw).0);
        } else {
            world.place(&robot);
        }
        self.getting_up = if getup {
            HandOver::lying()
        } else {
            HandOver::standing()
        };
        self.steps = 0;
        if let Some(r) = &mut self.randomizer {
            self.randomizer_rng = ChaCha8Rng::seed_from_u64(rng.random());
            r.reset(world, &mut self.randomizer_rng);
        }
        if let Some(o) = &mut self.opponent {
            o.reset(world, &self.field, rng, ball, robot.xy);
        }
        self.dt = world.config().physics.dt;
        let goal = self.field.goal_centre(GoalSide::attacked_by(0));
        self.previous_seek = ground_distance(robot.xy, self.seek_point(ball, goal));
        let d_goal = ground_distance(ball, goal);
        self.episode = BsknEpisode {
            corner,
            opponent: self.opponent.is_some(),
            start_goal_distance: d_goal,
            best_goal_distance: d_goal,
            closest_ball: ground_distance(robot.xy, ball),
            getup,
            ..BsknEpisode::default()
        };
    }

    fn before_step(&mut self, world: &mut SimWorld, _step: u32) {
        if let Some(o) = &mut self.opponent {
            o.control(world);
        }
        if let Some(r) = &mut self.randomizer {
            r.before_step(world, &mut self.randomizer_rng);
        }
    }

    fn reward(&mut self, world: &SimWorld, u: &[f64; NUM_JOINTS]) -> (f32, Outcome) {
        let w = self.weights;
        let r = world.readings();
        let Some(ball) = world.ball() else {
            return (0.0, Outcome::Failure);
        };
        let q = r.imu.orientation;
        let [x, y, z] = r.truth.base_position;
        let me = [x, y];
        let b = [ball.position[0], ball.position[1]];
        let target = GoalSide::attacked_by(0);
        let goal = self.field.goal_centre(target);
        self.steps += 1;
        match self.getting_up.waiting(&self.rise, q, z, self.steps) {
            // The FRN's part: nothing is rewarded or judged until the FSM hands over.
            Err(outcome) => return (0.0, outcome),
            Ok(true) => self.previous_seek = ground_distance(me, self.seek_point(b, goal)),
            Ok(false) => {}
        }
        let e = &mut self.episode;
        let d_goal = ground_distance(b, goal);
        e.best_goal_distance = e.best_goal_distance.min(d_goal);
        e.closest_ball = e.closest_ball.min(ground_distance(me, b));
        e.shot |= e.start_goal_distance - d_goal >= SHOT_GAIN_M;

        match self.field.goal_containing(ball.position) {
            Some(side) if side == target => {
                e.goal = true;
                return (w.goal as f32, Outcome::Success);
            }
            Some(_) => {
                e.own_goal = true;
                return (-w.own_goal as f32, Outcome::Failure);
            }
            None => {}
        }
        if is_fallen_raw(q, z) {
            e.fell = true;
            return (-w.fall as f32, Outcome::Failure);
        }

        let yaw = heading(q);
        let (s, c) = yaw.sin_cos();
        let v = r.truth.base_linear_velocity;
        let v_fwd = c * v[0] + s * v[1];
        let (pitch, roll) = pitch_and_roll(q);
        let d_max = self.field.length.hypot(self.field.width);

        let seek = ground_distance(me, self.seek_point(b, goal));
        let mut closing = (self.previous_seek - seek) / self.dt;
        self.previous_seek = seek;
        let to_ball = [b[0] - x, b[1] - y];
        let mut bearing_cos =
            (c * to_ball[0] + s * to_ball[1]) / to_ball[0].hypot(to_ball[1]).max(1e-6);
        let to_goal = [goal[0] - b[0], goal[1] - b[1]];
        let vb = [ball.velocity[0], ball.velocity[1]];
        let mut toward_goal = (vb[0] * to_goal[0] + vb[1] * to_goal[1]) / d_goal.max(1e-6);
        let own = self.field.goal_centre(target.other());
        if let Some(cfg) = &self.plan {
            // The plan's target jumps when its phase changes, so the closing rate is the
            // robot's speed toward it now rather than a difference of distances.
            let opponent = self.opponent.as_ref().map(|_| {
                let [ox, oy, _] = world.robot(1).readings().truth.base_position;
                [ox, oy]
            });
            let scene = Scene {
                ball: b,
                target_goal: goal,
                own_goal: own,
                opponent,
            };
            let p = field_plan(me, &scene, cfg);
            let to_target = unit_from(me, p.target);
            closing = along([v[0], v[1]], to_target);
            bearing_cos = c * to_target[0] + s * to_target[1];
            toward_goal = along(vb, p.kick_dir);
        }
        let toward_own = along(vb, unit_from(b, own));

        let reward = w.progress * v_fwd.clamp(-SPEED_CAP, SPEED_CAP)
            + w.approach * (1.0 - d_goal / d_max)
            - w.stability * (pitch.abs() + roll.abs())
            - w.efficiency * u.iter().map(|a| a.abs()).sum::<f64>()
            + w.alive
            + w.seek * closing.clamp(-SPEED_CAP, SPEED_CAP)
            + w.face * bearing_cos
            + w.kick * toward_goal.clamp(0.0, 1.5)
            - w.height * height_shortfall(z)
            - w.away * toward_own.clamp(0.0, 1.5);
        (reward.max(0.0) as f32, Outcome::Continue)
    }

    fn tick_config(&self) -> TickConfig {
        walking_tick(self.rise, self.get_up)
    }

    fn plan(&self) -> Option<PlanConfig> {
        self.plan
    }

    fn frozen_fallen_policy(&self) -> Option<Box<dyn Policy>> {
        self.getup
            .as_ref()
            .map(|(frn, _)| Box::new(frn.clone()) as Box<dyn Policy>)
    }

    fn episode_end(&mut self, _success: bool) {
        self.ended.push(self.episode);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_seek_point_of_a_corner_ball_by_the_goal_stays_where_a_robot_can_stand() {
        let field = FieldSpec::default();
        let goal = field.goal_centre(GoalSide::attacked_by(0));
        // 0.1 m from the side wall and the end line, next to the attacked goal.
        let ball = [field.length / 2.0 - 0.1, field.width / 2.0 - 0.1];
        let free = seek_point(ball, goal, &field, None);
        assert!(
            free[1] > field.width / 2.0 - 0.1,
            "behind the ball, by the wall: {free:?}"
        );
        let kept = seek_point(ball, goal, &field, Some(0.15));
        assert!(field.contains(kept, 0.15 - 1e-9), "{kept:?}");
        // In the open the clearance changes nothing.
        let open = [0.5, 0.3];
        assert_eq!(
            seek_point(open, goal, &field, None),
            seek_point(open, goal, &field, Some(0.15))
        );
    }
}
