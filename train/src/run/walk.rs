//! The commanded walk's run: its options, the environments on the soccer field (a share with
//! an opponent robot, every one randomised unless told not to), and its curve's columns.

use std::path::PathBuf;

use tinker_controller::observation::ObservationLayout;
use tinker_controller::plan::PlanConfig;
use tinker_sim::FieldSpec;

use super::curve::CurveKind;
use super::{
    MAX_PRICE, Progress, Run, RunFiles, RunOptions, RunSummary, TrainError, check_shares,
    ended_episodes, ensure, field_scene, load_getup_frn, load_opponents, resuming, reward_weight,
    train_loop, trainer,
};
use crate::env::{Env, scene_builder};
use crate::ppo::{IterationStats, Trainer};
use crate::randomize::{Randomization, Randomizer};
use crate::walk::{WalkEpisode, WalkTask, WalkWeights};

/// Where `tinker train walk` writes by default.
pub const DEFAULT_WALK: &str = "assets/policies/walk.onnx";

/// The walk run's options (`tinker train walk`).
#[derive(Debug, Clone)]
pub struct WalkOptions {
    pub common: RunOptions,
    /// Share of episodes commanded by the plan's law toward the ball.
    pub law_share: f64,
    /// Share of the starts 0.2–0.4 m from a wall.
    pub wall_start_share: f64,
    /// Share of the environments with an opponent robot.
    pub opponent_share: f64,
    /// The opponent's policies (None: the shipped ones).
    pub opponent_bskn: Option<PathBuf>,
    pub opponent_frn: Option<PathBuf>,
    /// Share of episodes that start lying, got up by the frozen `frn`.
    pub getup_share: f64,
    pub frn: Option<PathBuf>,
    /// The price of a fall (None: [`WalkWeights::default`]'s).
    pub fall_penalty: Option<f64>,
    /// The kick term's weight (None: off).
    pub kick_weight: Option<f64>,
    /// Domain randomisation of the learner (None: the nominal world).
    pub randomize: Option<Randomization>,
}

impl WalkOptions {
    /// `tinker train walk`'s defaults: half the episodes on the law, a quarter by a wall, a
    /// third with an opponent, a quarter lying (the shipped FRN getting the robot up), the
    /// robot's own randomisation.
    pub fn new(common: RunOptions) -> Self {
        Self {
            common,
            law_share: 0.5,
            wall_start_share: 0.25,
            opponent_share: 1.0 / 3.0,
            opponent_bskn: None,
            opponent_frn: None,
            getup_share: 0.25,
            frn: None,
            fall_penalty: None,
            kick_weight: None,
            randomize: Some(Randomization::default()),
        }
    }
}

pub const WALK_HEADER: &str = "iteration,env_steps,wall_s,steps_per_s,mean_reward_per_step,mean_episode_return,episodes,fall_rate,speed_error_m_s,turn_error_rad_s,law_shot_rate,goals_per_law_episode,mean_std,opponent_fall_rate,rollout_s,update_s";

/// The walk run's own part: the episode figures.
struct WalkRun;

impl Run<WalkTask> for WalkRun {
    const HEADER: &'static str = WALK_HEADER;
    const NAME: &'static str = "commanded walk";
    const CURVE: CurveKind = CurveKind::Walk;

    fn iteration(
        &mut self,
        trainer: &mut Trainer<WalkTask>,
        stats: &IterationStats,
    ) -> (String, String) {
        let episodes = ended_episodes(trainer, |task| &mut task.ended);
        let share = |of: &dyn Fn(&WalkEpisode) -> bool, among: &dyn Fn(&WalkEpisode) -> bool| {
            let n = episodes.iter().filter(|e| among(e)).count();
            episodes.iter().filter(|e| among(e) && of(e)).count() as f64 / n.max(1) as f64
        };
        let fell = share(&|e| e.fell, &|_| true);
        let law_shots = share(&|e| e.shot, &|e| e.law);
        let contested_fell = share(&|e| e.fell, &|e| e.opponent);
        let steps: u64 = episodes.iter().map(|e| e.steps as u64).sum();
        let per_step = |f: &dyn Fn(&WalkEpisode) -> f64| {
            episodes.iter().map(f).sum::<f64>() / steps.max(1) as f64
        };
        let speed_error = per_step(&|e| e.speed_error);
        let turn_error = per_step(&|e| e.turn_error);
        let law: Vec<_> = episodes.iter().filter(|e| e.law).collect();
        let goals = law.iter().map(|e| e.goals as f64).sum::<f64>() / law.len().max(1) as f64;
        (
            format!(
                "{fell:.3},{speed_error:.4},{turn_error:.4},{law_shots:.3},{goals:.3},{:.3},{contested_fell:.3}",
                stats.mean_std
            ),
            format!(
                "falls {fell:.2}, speed error {speed_error:.3} m/s, turn error {turn_error:.3} rad/s ({} episodes)",
                episodes.len()
            ),
        )
    }
}

/// Largest weight of the kick term (at 10 a ball at 1.5 m/s outpays everything else fivefold).
const MAX_KICK_WEIGHT: f64 = 10.0;

/// Trains the commanded walk as `options` say; returns what the run did.
pub fn train_walk(
    options: &WalkOptions,
    progress: &mut dyn Progress,
) -> Result<RunSummary, TrainError> {
    let args = options;
    check_shares(&[
        ("--law-share", Some(args.law_share)),
        ("--wall-start-share", Some(args.wall_start_share)),
        ("--opponent-share", Some(args.opponent_share)),
        ("--getup-share", Some(args.getup_share)),
    ])?;
    let common = &args.common;
    ensure(!common.mirror, || {
        "--mirror is not available for the commanded walk yet (its command's mirror image is not mapped)".into()
    })?;
    let files = RunFiles::new(common, DEFAULT_WALK)?;
    let mut weights = WalkWeights::default();
    if let Some(fall) = args.fall_penalty {
        weights.fall = reward_weight("--fall-penalty", fall, MAX_PRICE)?;
    }
    if let Some(kick) = args.kick_weight {
        weights.kick = reward_weight("--kick-weight", kick, MAX_KICK_WEIGHT)?;
    }
    let field = FieldSpec::default();
    let getup_frn = load_getup_frn(args.getup_share, &args.frn)?;
    let opponents = load_opponents(
        common,
        args.opponent_share,
        &args.opponent_bskn,
        &args.opponent_frn,
        Some(PlanConfig::default()),
    )?;
    let (trainer, steps) = trainer(
        common,
        resuming(common, &files),
        30_000_000,
        -0.5,
        ObservationLayout::Commanded,
        progress,
        |i, sampler| {
            let opponent = opponents.for_env(i);
            let scene = field_scene(field, opponent.is_some());
            let world = scene_builder(&common.model, &common.config, scene);
            let mut task = WalkTask::new(field);
            task.weights = weights;
            task.law_share = args.law_share;
            task.wall_start_share = args.wall_start_share;
            task.opponent = opponent;
            task.randomizer = args.randomize.map(Randomizer::new);
            task.getup = getup_frn.clone().map(|frn| (frn, args.getup_share));
            task.rise = common.rise;
            task.get_up = common.get_up;
            Env::new(
                world,
                task,
                sampler,
                2000,
                common.seed.wrapping_mul(7919).wrapping_add(i as u64),
            )
        },
    )?;
    train_loop(trainer, WalkRun, common, steps, files, progress)
}
