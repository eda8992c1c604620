//! `tinker train bskn`: the ball-seeking-and-kicking network.

use tinker_train::randomize::Randomization;
use tinker_train::run::bskn::{BsknOptions, train_bskn};

use super::{CommonArgs, FieldArgs, on_terminal};

#[derive(clap::Args, Debug)]
pub struct BsknArgs {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    field: FieldArgs,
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
    /// Train behind the planned approach, as the runtime plays: the policy (and the opponent's)
    /// is shown the plan's target, and the seek, face and kick terms follow the plan (default:
    /// the ball itself, as the shipped run; see docs/training.md "Training on the plan").
    #[arg(long)]
    plan: bool,
    /// Price on ball speed toward the own goal, per m/s per step (default 0, as the shipped run).
    #[arg(long)]
    away_weight: Option<f64>,
    /// Randomise the learner's world each episode: friction 0.3–2.5, motor effort 0.8–1.0,
    /// servo gains ×0.8–1.2, pushes up to 0.5 m/s every ~6 s (see docs/training.md "Domain
    /// randomisation"). Sensor noise comes from --config (e.g. assets/sim_rough.toml).
    #[arg(long)]
    randomize: bool,
}

pub(super) fn run(args: BsknArgs) -> anyhow::Result<()> {
    let options = BsknOptions {
        common: args.common.options()?,
        corner_share: args.corner_share,
        attacked_corner_share: args.attacked_corner_share,
        wall_start_share: args.wall_start_share,
        opponent_share: args.field.opponent_share,
        opponent_bskn: args.field.opponent_bskn,
        opponent_frn: args.field.opponent_frn,
        getup_share: args.field.getup_share,
        frn: args.field.frn,
        fall_penalty: args.fall_penalty,
        own_goal_penalty: args.own_goal_penalty,
        seek_clearance: args.seek_clearance,
        height_weight: args.height_weight,
        plan: args.plan,
        away_weight: args.away_weight,
        randomize: args.randomize.then(Randomization::default),
    };
    on_terminal(|terminal| train_bskn(&options, terminal))
}
