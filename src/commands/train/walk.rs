//! `tinker train walk`: the commanded walking network.

use tinker_train::randomize::Randomization;
use tinker_train::run::walk::{WalkOptions, train_walk};

use super::{CommonArgs, FieldArgs, on_terminal};

#[derive(clap::Args, Debug)]
pub struct WalkArgs {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    field: FieldArgs,
    /// Share of episodes commanded by the runtime's law from the plan toward the ball (the
    /// rest draw random commands; see train/src/walk.rs).
    #[arg(long, default_value_t = 0.5)]
    law_share: f64,
    /// Share of the starts with the robot 0.2–0.4 m from a wall.
    #[arg(long, default_value_t = 0.25)]
    wall_start_share: f64,
    /// Price of a fall, paid on the step that ends the episode (default: WalkWeights'; see
    /// train/src/walk.rs).
    #[arg(long)]
    fall_penalty: Option<f64>,
    /// Weight of the kick term: this much per m/s of ball speed along the plan's kick
    /// direction while the law has the robot kicking (default 0: off; the BSKN's is 3).
    #[arg(long)]
    kick_weight: Option<f64>,
    /// Train on the nominal world only (default: the robot's own randomisation, pushes
    /// included; see docs/training.md "Domain randomisation").
    #[arg(long)]
    nominal: bool,
}

pub(super) fn run(args: WalkArgs) -> anyhow::Result<()> {
    let options = WalkOptions {
        law_share: args.law_share,
        wall_start_share: args.wall_start_share,
        opponent_share: args.field.opponent_share,
        opponent_bskn: args.field.opponent_bskn,
        opponent_frn: args.field.opponent_frn,
        getup_share: args.field.getup_share,
        frn: args.field.frn,
        fall_penalty: args.fall_penalty,
        kick_weight: args.kick_weight,
        randomize: (!args.nominal).then(Randomization::default),
        ..WalkOptions::new(args.common.options()?)
    };
    on_terminal(|terminal| train_walk(&options, terminal))
}
