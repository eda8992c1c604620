//! `tinker train frn`: the fall-recovery network with the assist-force curriculum.

use std::path::PathBuf;

use tinker_train::run::frn::{FrnOptions, train_frn};

use super::{CommonArgs, on_terminal};

#[derive(clap::Args, Debug)]
pub struct FrnArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// Initial assist force, N.
    #[arg(long, default_value_t = 90.0)]
    assist: f32,
    /// Assist step, N: down when a start's success rate over its last 20 episodes exceeds
    /// --promote-at, up (to --assist at most) when it is below 0.2.
    #[arg(long, default_value_t = 10.0)]
    assist_step: f32,
    /// Success rate (up, and held 1 s by the stand) over a start's last 20 episodes that
    /// lowers its assist.
    #[arg(long, default_value_t = 0.8)]
    promote_at: f64,
    /// Cost per step while the posture test says fallen (0 keeps the paper's reward plus the
    /// height and standing terms; see train/src/frn.rs).
    #[arg(long, default_value_t = 0.0)]
    fallen_cost: f32,
    /// Weight of the paper's action term once nearly up (torso up-axis·world up ≥ 0.7):
    /// −w·Σ|u_i|. Lower lets the last of the get-up move faster.
    #[arg(long, default_value_t = 0.3)]
    action_weight: f64,
    /// Share of episodes on weakened motors (effort uniform in [0.5, 1) of rated).
    #[arg(long, default_value_t = 0.0)]
    weak_share: f64,
    /// Sole–ground friction drawn per episode, uniform in [LO, HI] (e.g. 0.3,2.5, the range of
    /// the robot's own training setup). Default: the config's floor for every episode.
    #[arg(long, value_name = "LO,HI", value_parser = parse_range)]
    friction_range: Option<(f64, f64)>,
    /// Poses from matches' spells down (`tinker falls --poses`) for --recorded-envs of the
    /// environments to start every episode from, on the soccer field, where they lay: a pose
    /// reaching past a wall line is dropped onto the wall (`recorded::where_it_lay`; the
    /// shipped FRN got up from 51 of 95 long-spell poses so, from 71 moved clear).
    #[arg(long)]
    recorded_starts: Option<PathBuf>,
    /// How many of the environments start from --recorded-starts (the others from the open
    /// ground's starts).
    #[arg(long, default_value_t = 8)]
    recorded_envs: usize,
    /// Hand the robot, once up, to this frozen BSKN on the walk oscillator (as a match does)
    /// instead of the zero stand, every environment on the soccer field; success is then the
    /// walking network holding it 1 s. E.g. the shipped `assets/policies/bskn.onnx`.
    #[arg(long)]
    handover_bskn: Option<PathBuf>,
    /// Ticks the standing slot must hold the robot, once up, for an episode to succeed (the
    /// recovery evaluation's 1 s by default). Fewer asks only for the line: a first stage that
    /// finds a fast get-up, to refine with the full hold after (docs/training.md "The FRN").
    #[arg(long, default_value_t = tinker_train::frn::SUCCESS_HOLD_TICKS)]
    success_hold_ticks: u32,
}

pub(super) fn run(args: FrnArgs) -> anyhow::Result<()> {
    let options = FrnOptions {
        common: args.common.options()?,
        assist: args.assist,
        assist_step: args.assist_step,
        promote_at: args.promote_at,
        fallen_cost: args.fallen_cost,
        action_weight: args.action_weight,
        weak_share: args.weak_share,
        friction: args.friction_range,
        recorded_starts: args.recorded_starts,
        recorded_envs: args.recorded_envs,
        handover_bskn: args.handover_bskn,
        success_hold_ticks: args.success_hold_ticks,
    };
    on_terminal(|terminal| train_frn(&options, terminal))
}

/// `LO,HI` as two numbers (their bounds are checked by the trainer, which names the flag).
fn parse_range(s: &str) -> Result<(f64, f64), String> {
    let (lo, hi) = s
        .split_once(',')
        .ok_or_else(|| format!("expected LO,HI, got {s:?}"))?;
    let number = |x: &str| {
        x.trim()
            .parse::<f64>()
            .map_err(|e| format!("{x:?} is not a number: {e}"))
    };
    Ok((number(lo)?, number(hi)?))
}
