//! The commanded walk: 20 s episodes on the soccer field in which the robot is told how fast to
//! walk forward and sideways and how fast to turn (`tinker_controller::walk_command`), and is
//! paid for doing it without falling — on the walk oscillator (d_h = 40°), under the domain
//! randomisation (pushes included) and, in a share of the environments, bumped by an opponent.
//! Part of the episodes are commanded by the runtime's own law from the plan toward the ball,
//! so the walk meets the ball, the walls and the other robot the way it will in a match; the
//! rest draw random commands, held 1.5–4 s each, so it learns the whole range.
//!
//! The reward follows the legged-locomotion practice (legged_gym, humanoid-gym): a Gaussian of
//! the speed error and of the turn error, the paper's stability and effort prices, an alive pay
//! and a price on a fall; the sum clipped at ≥ 0 as the BSKN's (docs/training.md "The commanded walk").

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tinker_controller::getup::GetUp;
use tinker_controller::plan::{Phase, Plan, PlanConfig, Scene, field_plan};
use tinker_controller::posture::{RiseRule, is_fallen_raw};
use tinker_controller::walk_command::{CommandLaw, WalkCommand};
use tinker_controller::{Policy, TickConfig};
use tinker_shared::NUM_JOINTS;
use tinker_sim::soccer::field::ground_distance;
use tinker_sim::soccer::perception::{heading, to_heading_frame};
use tinker_sim::{FieldSpec, GoalSide, SimWorld};

use crate::env::{Outcome, Task};
use crate::frn::lying;
use crate::frozen::FrozenPolicy;
use crate::handover::{HandOver, walking_tick};
use crate::opponent::{OPPONENT, Opponent};
use crate::posture_terms::{height_shortfall, pitch_and_roll};
use crate::randomize::Randomizer;
use crate::starts::{random_ball, random_robot, robot_by_a_wall};

/// Reward weights, one per term (speeds in m/s, angles in rad, u the filtered action).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkWeights {
    /// R_speed = speed·exp(−|v − c|² / SPEED_SIGMA²), v the torso's horizontal velocity in the
    /// heading frame averaged over a stride, c the commanded one.
    pub speed: f64,
    /// R_turn = turn·exp(−(ω − c_ω)² / TURN_SIGMA²), ω the yaw rate averaged the same way.
    pub turn: f64,
    /// R_stability = −stability·(|pitch| + |roll|).
    pub stability: f64,
    /// R_efficiency = −efficiency·Σ|u_i|.
    pub efficiency: f64,
    /// R_alive, paid every step the robot is up.
    pub alive: f64,
    /// R_height = −height·clamp((0.26 − z) / (0.26 − 0.22), 0, 1): the price on sinking
    /// toward the fall line (the BSKN's height term).
    pub height: f64,
    /// R_kick = kick·clamp(ball velocity along the plan's kick direction, 0, 1.5), paid while
    /// the law has the robot in the plan's `Kick` (the BSKN's kick term; 0: off).
    pub kick: f64,
    /// Paid (negative) on the step that ends the episode with a fall.
    pub fall: f64,
}

impl Default for WalkWeights {
    fn default() -> Self {
        Self {
            speed: 1.5,
            turn: 1.0,
            stability: 0.5,
            efficiency: 0.02,
            alive: 0.5,
            height: 1.0,
            kick: 0.0,
            fall: 20.0,
        }
    }
}

/// Width of the speed term's Gaussian, m/s: 0.1 m/s off pays 61 %.
const SPEED_SIGMA: f64 = 0.14;
/// Width of the turn term's Gaussian, rad/s (legged_gym's 0.5: at 0.3 a robot 0.5 rad/s off
/// was paid 6 %, too little for the gradient to lead it to turn).
const TURN_SIGMA: f64 = 0.5;
/// Time constant of the velocity average the terms judge, s (the stride is 0.6 s: the sway
/// within it is not an error).
const AVERAGE_S: f64 = 0.3;
/// How long a drawn command is held, s.
const HOLD_S: std::ops::Range<f64> = 1.5..4.0;

/// How one episode went, for the curve.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct WalkEpisode {
    /// Commanded by the plan's law toward the ball (else random commands).
    pub law: bool,
    /// The episode started lying (a get-up start).
    pub getup: bool,
    /// An opponent robot was on the field.
    pub opponent: bool,
    pub fell: bool,
    /// Steps the robot was up.
    pub steps: u32,
    /// Summed speed error |v − c| and turn error |ω − c_ω| over those steps.
    pub speed_error: f64,
    pub turn_error: f64,
    /// The ball was brought at least 1 m closer to the target goal than it started (law
    /// episodes: the walk drives the ball as the plan asks).
    pub shot: bool,
    /// Goals scored (the ball is put back on the field after each).
    pub goals: u32,
}

/// The commanded walk's task.
pub struct WalkTask {
    pub field: FieldSpec,
    pub weights: WalkWeights,
    /// Share of episodes commanded by the plan's law toward the ball.
    pub law_share: f64,
    /// Share of the starts 0.2–0.4 m from a wall.
    pub wall_start_share: f64,
    /// The law and the plan it follows (the runtime's defaults).
    pub law: CommandLaw,
    pub plan: PlanConfig,
    /// The second robot, when this environment's scene has one.
    pub opponent: Option<Opponent>,
    /// Domain randomisation of robot 0, drawn each episode (None: the nominal world).
    pub randomizer: Option<Randomizer>,
    /// The frozen FRN in the fallen slot, and the share of episodes that start lying: the walk
    /// is handed the robot it got up, as in a match.
    pub getup: Option<(FrozenPolicy, f64)>,
    /// The controller's rise rule and the get-up's settings, as the runtime runs the FRN.
    pub rise: RiseRule,
    pub get_up: GetUp,
    hand_over: HandOver,
    steps: u32,
    /// The task's own stream (commands, pushes, ball replacements), seeded from the episode's.
    rng: ChaCha8Rng,
    command: WalkCommand,
    /// The plan's kick direction (field frame) while the law has the robot in `Kick`.
    kicking: Option<[f64; 2]>,
    /// Steps until the next random command.
    hold_left: u32,
    /// The velocity average: forward, sideways (heading frame), yaw rate.
    average: [f64; 3],
    ball_start_goal_distance: f64,
    episode: WalkEpisode,
    /// Episodes ended since last read.
    pub ended: Vec<WalkEpisode>,
    dt: f64,
}

impl WalkTask {
    pub fn new(field: FieldSpec) -> Self {
        Self {
            field,
            weights: WalkWeights::default(),
            law_share: 0.5,
            wall_start_share: 0.25,
            law: CommandLaw::default(),
            plan: PlanConfig::default(),
            opponent: None,
            randomizer: None,
            getup: None,
            rise: RiseRule::default(),
            get_up: GetUp::SHIPPED,
            hand_over: HandOver::standing(),
            steps: 0,
            rng: ChaCha8Rng::seed_from_u64(0),
            command: WalkCommand::default(),
            kicking: None,
            hold_left: 0,
            average: [0.0; 3],
            ball_start_goal_distance: 0.0,
            episode: WalkEpisode::default(),
            ended: Vec::new(),
            dt: 0.01,
        }
    }

    /// A random command of the trained range: a tenth standing still; otherwise forward or
    /// back, and half the time sideways, three in five turning.
    fn draw_command(&mut self) -> WalkCommand {
        let r = self.law.range;
        let rng = &mut self.rng;
        if rng.random_bool(0.1) {
            return WalkCommand::default();
        }
        let lateral = if rng.random_bool(0.5) {
            rng.random_range(-r.lateral_max..=r.lateral_max)
        } else {
            0.0
        };
        let turn = if rng.random_bool(0.6) {
            rng.random_range(-r.turn_max..=r.turn_max)
        } else {
            0.0
        };
        WalkCommand {
            forward: rng.random_range(-r.backward_max..=r.forward_max),
            lateral,
            turn,
        }
    }

    /// The law's command for robot 0 now, from the truth (the runtime's is from its
    /// perception): the plan in the field's frame, turned into the robot's heading frame.
    fn law_command(&mut self, world: &SimWorld) -> WalkCommand {
        let Some(ball) = world.ball() else {
            return WalkCommand::default();
        };
        let r = world.readings();
        let [x, y, _] = r.truth.base_position;
        let me = [x, y];
        let yaw = heading(r.imu.orientation);
        let target = GoalSide::attacked_by(0);
        let opponent = self.opponent.as_ref().map(|_| {
            let [ox, oy, _] = world.robot(OPPONENT).readings().truth.base_position;
            [ox, oy]
        });
        let b = [ball.position[0], ball.position[1]];
        let scene = Scene {
            ball: b,
            target_goal: self.field.goal_centre(target),
            own_goal: self.field.goal_centre(target.other()),
            opponent,
        };
        let p = field_plan(me, &scene, &self.plan);
        let local = |q: [f64; 2]| to_heading_frame(yaw, [q[0] - me[0], q[1] - me[1]]);
        let seen = Plan {
            phase: p.phase,
            kick_dir: to_heading_frame(yaw, p.kick_dir),
            approach: local(p.approach),
            target: local(p.target),
        };
        self.kicking = (p.phase == Phase::Kick).then_some(p.kick_dir);
        self.law.command(&seen, local(b))
    }

    fn ball_goal_distance(&self, ball: [f64; 2]) -> f64 {
        ground_distance(ball, self.field.goal_centre(GoalSide::attacked_by(0)))
    }
}

impl Task for WalkTask {
    fn reset(&mut self, world: &mut SimWorld, rng: &mut ChaCha8Rng) {
        self.rng = ChaCha8Rng::seed_from_u64(rng.random());
        let corner = rng.random_bool(0.2);
        let ball = random_ball(&self.field, rng, corner);
        let getup = self
            .getup
            .as_ref()
            .is_some_and(|(_, share)| rng.random_bool(*share));
        // Lying robots stay 0.4 m in: a body laid down nearer could reach into the wall.
        let robot = if !getup && rng.random_bool(self.wall_start_share) {
            robot_by_a_wall(&self.field, rng, ball, 0.5)
        } else {
            random_robot(&self.field, rng, ball, 0.5)
        };
        world.place_ball(ball, [0.0, 0.0]);
        if getup {
            world.place(&lying(rng, robot.xy, robot.yaw).0);
            self.hand_over = HandOver::lying();
        } else {
            world.place(&robot);
            self.hand_over = HandOver::standing();
        }
        self.steps = 0;
        if let Some(r) = &mut self.randomizer {
            r.reset(world, &mut self.rng);
        }
        if let Some(o) = &mut self.opponent {
            o.reset(world, &self.field, rng, ball, robot.xy);
        }
        self.dt = world.config().physics.dt;
        self.hold_left = 0;
        self.command = WalkCommand::default();
        self.kicking = None;
        self.average = [0.0; 3];
        self.ball_start_goal_distance = self.ball_goal_distance(ball);
        self.episode = WalkEpisode {
            law: rng.random_bool(self.law_share),
            opponent: self.opponent.is_some(),
            getup,
            ..WalkEpisode::default()
        };
    }

    fn before_step(&mut self, world: &mut SimWorld, _step: u32) {
        if let Some(o) = &mut self.opponent {
            o.control(world);
        }
        if let Some(r) = &mut self.randomizer {
            r.before_step(world, &mut self.rng);
        }
        // A ball in a goal is put back on the field: the walk goes on.
        if let Some(side) = world
            .ball()
            .and_then(|ball| self.field.goal_containing(ball.position))
        {
            if side == GoalSide::attacked_by(0) {
                self.episode.goals += 1;
            }
            let b = random_ball(&self.field, &mut self.rng, false);
            world.place_ball(b, [0.0, 0.0]);
            self.ball_start_goal_distance = self.ball_goal_distance(b);
        }
    }

    fn walk_command(&mut self, world: &SimWorld) -> Option<WalkCommand> {
        if self.episode.law {
            self.command = self.law_command(world);
        } else if self.hold_left == 0 {
            self.command = self.draw_command();
            self.hold_left = (self.rng.random_range(HOLD_S) / self.dt) as u32;
        } else {
            self.hold_left -= 1;
        }
        Some(self.command)
    }

    fn reward(&mut self, world: &SimWorld, u: &[f64; NUM_JOINTS]) -> (f32, Outcome) {
        let w = self.weights;
        let r = world.readings();
        let q = r.imu.orientation;
        let z = r.truth.base_position[2];
        self.steps += 1;
        match self.hand_over.waiting(&self.rise, q, z, self.steps) {
            // The FRN's part: nothing is rewarded or judged until the FSM hands over.
            Err(outcome) => return (0.0, outcome),
            Ok(true) => self.average = [0.0; 3],
            Ok(false) => {}
        }
        if is_fallen_raw(q, z) {
            self.episode.fell = true;
            return (-w.fall as f32, Outcome::Failure);
        }
        let yaw = heading(q);
        let v = r.truth.base_linear_velocity;
        let v_h = to_heading_frame(yaw, [v[0], v[1]]);
        let k = (self.dt / AVERAGE_S).min(1.0);
        let now = [v_h[0], v_h[1], r.truth.base_angular_velocity[2]];
        for (a, n) in self.average.iter_mut().zip(now) {
            *a += k * (n - *a);
        }
        let c = self.command;
        let speed_error = (self.average[0] - c.forward).hypot(self.average[1] - c.lateral);
        let turn_error = (self.average[2] - c.turn).abs();
        // The ball's progress toward the attacked goal, and its speed along the kick line while
        // the law kicks.
        let (gain, kick_speed) = world.ball().map_or((0.0, 0.0), |ball| {
            let [x, y, _] = ball.position;
            let gain = self.ball_start_goal_distance - self.ball_goal_distance([x, y]);
            let along = self
                .kicking
                .map_or(0.0, |d| ball.velocity[0] * d[0] + ball.velocity[1] * d[1]);
            (gain, along.clamp(0.0, 1.5))
        });
        let e = &mut self.episode;
        e.steps += 1;
        e.speed_error += speed_error;
        e.turn_error += turn_error;
        e.shot |= gain >= crate::bskn::SHOT_GAIN_M;
        let (pitch, roll) = pitch_and_roll(q);
        let reward = w.speed * (-(speed_error / SPEED_SIGMA).powi(2)).exp()
            + w.turn * (-(turn_error / TURN_SIGMA).powi(2)).exp()
            - w.stability * (pitch.abs() + roll.abs())
            - w.efficiency * u.iter().map(|a| a.abs()).sum::<f64>()
            + w.alive
            - w.height * height_shortfall(z)
            + w.kick * kick_speed;
        (reward.max(0.0) as f32, Outcome::Continue)
    }

    fn tick_config(&self) -> TickConfig {
        walking_tick(self.rise, self.get_up)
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
    fn random_commands_stay_in_the_trained_range() {
        let mut task = WalkTask::new(FieldSpec::default());
        let r = task.law.range;
        let (mut still, mut turning) = (0, 0);
        for _ in 0..2000 {
            let c = task.draw_command();
            assert_eq!(r.clamp(c), c, "{c:?}");
            still += (c == WalkCommand::default()) as u32;
            turning += (c.turn != 0.0) as u32;
        }
        assert!((100..=300).contains(&still), "{still}");
        assert!((900..=1300).contains(&turning), "{turning}");
    }
}
