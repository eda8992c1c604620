//! `tinker train bskn`: the ball-seeking-and-kicking network.

use std::path::{Path, PathBuf};

use anyhow::ensure;
use tinker_controller::TickConfig;
use tinker_controller::app::{DEFAULT_BSKN, DEFAULT_FRN};
use tinker_controller::mlp::MlpPolicy;
use tinker_sim::{FieldSpec, Placement, Scene, SimWorld};
use tinker_train::bskn::{BsknTask, BsknWeights};
use tinker_train::env::Env;
use tinker_train::opponent::Opponent;
use tinker_train::ppo::{IterationStats, Trainer};

use super::{CommonArgs, Run, RunFiles, load_frozen, plot_csv, train_loop, trainer};
use crate::commands::default_asset;

#[derive(clap::Args, Debug)]
pub struct BsknArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// Share of episodes with the ball within 0.3 m of a corner.
    #[arg(long, default_value_t = 1.0 / 3.0)]
    corner_share: f64,
    /// Of the corner starts, the share with the ball by the attacked goal's two corners
    /// (default: the four corners alike, as the shipped run).
    #[arg(long)]
    attacked_corner_share: Option<f64>,
    /// Share of the standing starts with the robot 0.2–0.4 m from a wall (default 0: at least
    /// 0.4 m in, as the shipped run; get-up starts always stay 0.4 m in).
    #[arg(long, default_value_t = 0.0)]
    wall_start_share: f64,
    /// Share of the environments with an opponent robot on the field (the frozen runtime stack
    /// of --opponent-bskn and --opponent-frn, attacking the other goal).
    #[arg(long, default_value_t = 1.0 / 3.0)]
    opponent_share: f64,
    /// The opponent's ball-seeking policy (default: the shipped BSKN; a plain-MLP ONNX).
    #[arg(long)]
    opponent_bskn: Option<PathBuf>,
    /// The opponent's fall-recovery policy (default: the shipped FRN; a plain-MLP ONNX).
    #[arg(long)]
    opponent_frn: Option<PathBuf>,
    /// Share of episodes that start lying: the frozen --frn gets the robot up and hands it over
    /// as the runtime does, and the episode begins there (see train/src/bskn.rs).
    #[arg(long, default_value_t = 0.25)]
    getup_share: f64,
    /// The fall-recovery policy of the get-up starts (default: the shipped FRN; a plain-MLP
    /// ONNX).
    #[arg(long)]
    frn: Option<PathBuf>,
    /// Price of a fall, paid on the step that ends the episode (default: BsknWeights'; see
    /// train/src/bskn.rs).
    #[arg(long)]
    fall_penalty: Option<f64>,
    /// Price of an own goal, paid on the step the ball enters the defended goal (default 0, as
    /// the shipped run: the lost future reward was the only price; see train/src/bskn.rs).
    #[arg(long)]
    own_goal_penalty: Option<f64>,
    /// Keep the seek term's point (0.25 m behind the ball) this far inside the walls, m
    /// (default: unclamped, as the shipped run's stages before its last; see train/src/bskn.rs).
    #[arg(long)]
    seek_clearance: Option<f64>,
    /// Weight of the torso-height term: up to this much per step off the reward as the torso
    /// sinks from 0.26 m to the fall line, 0.22 m (default 0, as the shipped run; see
    /// train/src/bskn.rs).
    #[arg(long)]
    height_weight: Option<f64>,
}

pub(super) const BSKN_HEADER: &str = "iteration,env_steps,wall_s,steps_per_s,mean_reward_per_step,mean_episode_return,episodes,goal_rate,shot_rate,fall_rate,own_goal_rate,corner_goal_rate,mean_closest_ball_m,mean_std,opponent_fall_rate";

/// The BSKN run's own part: the episode figures.
struct BsknRun;

impl Run<BsknTask> for BsknRun {
    const HEADER: &'static str = BSKN_HEADER;
    const NAME: &'static str = "BSKN";

    fn iteration(
        &mut self,
        trainer: &mut Trainer<BsknTask>,
        stats: &IterationStats,
    ) -> (String, String) {
        let episodes: Vec<_> = trainer
            .envs
            .iter_mut()
            .flat_map(|e| {
                e.outcomes.clear();
                std::mem::take(&mut e.task.ended)
            })
            .collect();
        let n = episodes.len().max(1) as f64;
        let rate = |f: &dyn Fn(&tinker_train::bskn::BsknEpisode) -> bool| {
            episodes.iter().filter(|e| f(e)).count() as f64 / n
        };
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

    fn checkpoint_state(&self) -> serde_json::Value {
        serde_json::json!({})
    }

    fn resume(&mut self, _state: &serde_json::Value) {}

    fn plot(csv: &Path, png: &Path) -> anyhow::Result<()> {
        plot_bskn_curve(csv, png)
    }
}

/// Largest price the reward may pay on an episode's last step (a fall, an own goal).
const MAX_PRICE: f64 = 200.0;
/// Largest weight of the per-step height term (at 10 it outweighs every other term).
const MAX_HEIGHT_WEIGHT: f64 = 10.0;

/// A reward weight or price from its option, in [0, `max`].
fn reward_weight(option: &str, value: f64, max: f64) -> anyhow::Result<f64> {
    ensure!(
        value.is_finite() && (0.0..=max).contains(&value),
        "{option} must be in [0, {max}], got {value}"
    );
    Ok(value)
}

pub(super) fn run(args: BsknArgs) -> anyhow::Result<()> {
    ensure!(
        (0.0..=1.0).contains(&args.corner_share),
        "--corner-share must be in [0, 1]"
    );
    if let Some(share) = args.attacked_corner_share {
        ensure!(
            (0.0..=1.0).contains(&share),
            "--attacked-corner-share must be in [0, 1], got {share}"
        );
    }
    ensure!(
        (0.0..=1.0).contains(&args.wall_start_share),
        "--wall-start-share must be in [0, 1], got {}",
        args.wall_start_share
    );
    let common = &args.common;
    let files = RunFiles::new(common, DEFAULT_BSKN)?;
    let model = common.sim.load_model()?;
    let config = common.sim.load_config()?;
    ensure!(
        (0.0..=1.0).contains(&args.opponent_share),
        "--opponent-share must be in [0, 1]"
    );
    ensure!(
        (0.0..=1.0).contains(&args.getup_share),
        "--getup-share must be in [0, 1]"
    );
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
    if let Some(c) = args.seek_clearance {
        ensure!(
            c.is_finite() && (0.0..=0.5).contains(&c),
            "--seek-clearance must be in [0, 0.5] m, got {c}"
        );
    }
    let rise = common.rise.rule()?;
    let field = FieldSpec::default();
    let load = |given: &Option<PathBuf>, default: &str| -> anyhow::Result<MlpPolicy> {
        load_frozen(&given.clone().unwrap_or_else(|| default_asset(default)))
    };
    let with_opponent = (common.envs as f64 * args.opponent_share).round() as usize;
    let opponent = if with_opponent > 0 {
        Some((
            load(&args.opponent_bskn, DEFAULT_BSKN)?,
            load(&args.opponent_frn, DEFAULT_FRN)?,
        ))
    } else {
        None
    };
    let getup_frn = if args.getup_share > 0.0 {
        Some(load(&args.frn, DEFAULT_FRN)?)
    } else {
        None
    };
    // std 0.61 as the reference walk and ball probes (STACK.md A9, A10).
    let (trainer, steps) = trainer(common, 30_000_000, -0.5, |i, sampler| {
        // The first environments have the opponent: robot 1 of a two-robot scene.
        let opponent = opponent
            .as_ref()
            .filter(|_| i < with_opponent)
            .map(|(bskn, frn)| {
                let config = TickConfig {
                    rise,
                    ..TickConfig::walking()
                };
                Opponent::new(bskn.clone(), frn.clone(), config)
            });
        let robots = if opponent.is_some() { 2 } else { 1 };
        let scene = Scene {
            robots: vec![Placement::default(); robots],
            field: Some(field),
        };
        let world =
            SimWorld::build(&model, &config, &scene).expect("world builds from a validated model");
        let mut task = BsknTask::new(field);
        task.corner_share = args.corner_share;
        task.attacked_corner_share = args.attacked_corner_share;
        task.wall_start_share = args.wall_start_share;
        task.seek_clearance = args.seek_clearance;
        task.rise = rise;
        task.weights = weights;
        task.opponent = opponent;
        task.getup = getup_frn.clone().map(|frn| (frn, args.getup_share));
        Env::new(
            world,
            task,
            sampler,
            2000,
            common.seed.wrapping_mul(7919).wrapping_add(i as u64),
        )
    })?;
    train_loop(trainer, BsknRun, common, steps, files)
}

/// The paper's Fig. 6 from the BSKN curve CSV: reward per step and the goal rate.
pub fn plot_bskn_curve(csv: &Path, png: &Path) -> anyhow::Result<()> {
    plot_csv(
        csv,
        png,
        "BSKN training: mean reward per step and goal rate",
        "mean reward per step",
        (7, "share of episodes scoring"),
    )
}
