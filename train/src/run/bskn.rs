//! The ball-seeking-and-kicking network's run: its options, the environments on the soccer
//! field (a share with an opponent robot, a share starting lying), and its curve's columns.

use std::path::PathBuf;

use tinker_controller::app::DEFAULT_BSKN;
use tinker_sim::FieldSpec;

use super::curve::CurveKind;
use super::{
    MAX_PRICE, Progress, Run, RunFiles, RunOptions, RunSummary, TrainError, check_shares,
    ended_episodes, ensure, field_scene, load_getup_frn, load_opponents, resuming, reward_weight,
    train_loop, trainer,
};
use crate::bskn::{BsknEpisode, BsknTask, BsknWeights};
use crate::env::{Env, scene_builder};
use crate::ppo::{IterationStats, Trainer};
use crate::randomize::{Randomization, Randomizer};
use tinker_controller::observation::ObservationLayout;
use tinker_controller::plan::PlanConfig;

/// The BSKN run's options (`tinker train bskn`).
#[derive(Debug, Clone)]
pub struct BsknOptions {
    pub common: RunOptions,
    /// Share of episodes with the ball within 0.3 m of a corner.
    pub corner_share: f64,
    /// Of the corner starts, the share by the attacked goal's two corners (None: all alike).
    pub attacked_corner_share: Option<f64>,
    /// Share of the standing starts 0.2–0.4 m from a wall.
    pub wall_start_share: f64,
    /// Share of the environments with an opponent robot.
    pub opponent_share: f64,
    /// The opponent's policies (None: the shipped ones).
    pub opponent_bskn: Option<PathBuf>,
    pub opponent_frn: Option<PathBuf>,
    /// Share of episodes that start lying, got up by the frozen `frn`.
    pub getup_share: f64,
    pub frn: Option<PathBuf>,
    /// Reward weights that differ from [`BsknWeights::default`].
    pub fall_penalty: Option<f64>,
    pub own_goal_penalty: Option<f64>,
    pub seek_clearance: Option<f64>,
    pub height_weight: Option<f64>,
    /// Train on the planned approach (`BsknTask::plan`), the opponent's BSKN behind the plan too.
    pub plan: bool,
    /// The price on ball speed toward the own goal (`BsknWeights::away`).
    pub away_weight: Option<f64>,
    /// Domain randomisation of the learner (None: the nominal world).
    pub randomize: Option<Randomization>,
}

impl BsknOptions {
    /// `tinker train bskn`'s defaults.
    pub fn new(common: RunOptions) -> Self {
        Self {
            common,
            corner_share: 1.0 / 3.0,
            attacked_corner_share: None,
            wall_start_share: 0.0,
            opponent_share: 1.0 / 3.0,
            opponent_bskn: None,
            opponent_frn: None,
            getup_share: 0.25,
            frn: None,
            fall_penalty: None,
            own_goal_penalty: None,
            seek_clearance: None,
            height_weight: None,
            plan: false,
            away_weight: None,
            randomize: None,
        }
    }
}

pub const BSKN_HEADER: &str = "iteration,env_steps,wall_s,steps_per_s,mean_reward_per_step,mean_episode_return,episodes,goal_rate,shot_rate,fall_rate,own_goal_rate,corner_goal_rate,mean_closest_ball_m,mean_std,opponent_fall_rate,rollout_s,update_s";

/// The BSKN run's own part: the episode figures.
struct BsknRun;

impl Run<BsknTask> for BsknRun {
    const HEADER: &'static str = BSKN_HEADER;
    const NAME: &'static str = "BSKN";
    const CURVE: CurveKind = CurveKind::Bskn;

    fn iteration(
        &mut self,
        trainer: &mut Trainer<BsknTask>,
        stats: &IterationStats,
    ) -> (String, String) {
        let episodes = ended_episodes(trainer, |task| &mut task.ended);
        let n = episodes.len().max(1) as f64;
        let rate =
            |f: &dyn Fn(&BsknEpisode) -> bool| episodes.iter().filter(|e| f(e)).count() as f64 / n;
        let (goal, shot, fell, own) = (
            rate(&|e| e.goal),
            rate(&|e| e.shot),
            rate(&|e| e.fell),
            rate(&|e| e.own_goal),
        );
        let corners = episodes.iter().filter(|e| e.corner).count();
        let corner_goal =
            episodes.iter().filter(|e| e.corner && e.goal).count() as f64 / corners.max(1) as f64;
        let closest = episodes.iter().map(|e| e.closest_ball).sum::<f64>() / n;
        let contested = episodes.iter().filter(|e| e.opponent).count();
        let contested_fell = episodes.iter().filter(|e| e.opponent && e.fell).count() as f64
            / contested.max(1) as f64;
        (
            format!(
                "{goal:.3},{shot:.3},{fell:.3},{own:.3},{corner_goal:.3},{closest:.3},{:.3},{contested_fell:.3}",
                stats.mean_std
            ),
            format!(
                "goals {goal:.2}, shots {shot:.2}, falls {fell:.2} ({} episodes)",
                episodes.len()
            ),
        )
    }
}

/// Largest weight of a per-step price term (at 10 the height term outweighs every other term).
const MAX_HEIGHT_WEIGHT: f64 = 10.0;

/// Trains the BSKN as `options` say; returns what the run did.
pub fn train_bskn(
    options: &BsknOptions,
    progress: &mut dyn Progress,
) -> Result<RunSummary, TrainError> {
    let args = options;
    check_shares(&[
        ("--corner-share", Some(args.corner_share)),
        ("--attacked-corner-share", args.attacked_corner_share),
        ("--wall-start-share", Some(args.wall_start_share)),
        ("--opponent-share", Some(args.opponent_share)),
        ("--getup-share", Some(args.getup_share)),
    ])?;
    let common = &args.common;
    let files = RunFiles::new(common, DEFAULT_BSKN)?;
    let mut weights = BsknWeights::default();
    if let Some(fall) = args.fall_penalty {
        weights.fall = reward_weight("--fall-penalty", fall, MAX_PRICE)?;
    }
    if let Some(own) = args.own_goal_penalty {
        weights.own_goal = reward_weight("--own-goal-penalty", own, MAX_PRICE)?;
    }
    if let Some(h) = args.height_weight {
        weights.height = reward_weight("--height-weight", h, MAX_HEIGHT_WEIGHT)?;
    }
    if let Some(a) = args.away_weight {
        weights.away = reward_weight("--away-weight", a, MAX_HEIGHT_WEIGHT)?;
    }
    if let Some(c) = args.seek_clearance {
        ensure(c.is_finite() && (0.0..=0.5).contains(&c), || {
            format!("--seek-clearance must be in [0, 0.5] m, got {c}")
        })?;
    }
    let field = FieldSpec::default();
    let getup_frn = load_getup_frn(args.getup_share, &args.frn)?;
    let plan = args.plan.then(PlanConfig::default);
    let opponents = load_opponents(
        common,
        args.opponent_share,
        &args.opponent_bskn,
        &args.opponent_frn,
        plan,
    )?;
    // std 0.61, as the reference walk and ball-pushing probes.
    let observation = if args.plan {
        ObservationLayout::Planned
    } else {
        ObservationLayout::Base
    };
    let (trainer, steps) = trainer(
        common,
        resuming(common, &files),
        30_000_000,
        -0.5,
        observation,
        progress,
        |i, sampler| {
            // The first environments have the opponent: robot 1 of a two-robot scene.
            let opponent = opponents.for_env(i);
            let scene = field_scene(field, opponent.is_some());
            let world = scene_builder(&common.model, &common.config, scene);
            let mut task = BsknTask::new(field);
            task.corner_share = args.corner_share;
            task.attacked_corner_share = args.attacked_corner_share;
            task.wall_start_share = args.wall_start_share;
            task.seek_clearance = args.seek_clearance;
            task.rise = common.rise;
            task.get_up = common.get_up;
            task.weights = weights;
            task.opponent = opponent;
            task.getup = getup_frn.clone().map(|frn| (frn, args.getup_share));
            task.plan = plan;
            task.randomizer = args.randomize.map(Randomizer::new);
            Env::new(
                world,
                task,
                sampler,
                2000,
                common.seed.wrapping_mul(7919).wrapping_add(i as u64),
            )
        },
    )?;
    train_loop(trainer, BsknRun, common, steps, files, progress)
}
