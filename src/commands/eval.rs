//! `tinker eval`: the policies measured as they will run on the robot
//! (`tinker_lab::eval`).

use std::path::PathBuf;

use tinker_lab::eval::corners::{self, CornersOptions};
use tinker_lab::eval::matches::{self, MatchesOptions};
use tinker_lab::eval::recovery::{self, RecoveryOptions, Starts};

use super::{RetryArgs, RiseArgs, SimOptions, print_report};

#[derive(clap::Subcommand, Debug)]
pub enum Eval {
    /// Knock the standing robot down and time the fall-recovery network getting it back up.
    Recovery(RecoveryArgs),
    /// The corner scenario: the ball near each corner, shots and goals counted.
    Corners(CornersArgs),
    /// Many lockstep matches on consecutive seeds, two at a time: goals, falls, own goals.
    Matches(MatchesArgs),
}
#[derive(clap::Args, Debug)]
pub struct RecoveryArgs {
    #[command(flatten)]
    sim: SimOptions,
    /// Trials, split evenly across the classes of --starts.
    #[arg(long, default_value_t = 100)]
    trials: u32,
    /// Which starts: knockdown (pushed over from standing), lying (on the back, the front, the
    /// left and the right side, as the trainer's get-up starts) or all (the five classes).
    #[arg(long, default_value = "knockdown")]
    starts: Starts,
    /// Motors deliver this share of their rated effort, on top of the config's (0..=1).
    #[arg(long, default_value_t = 1.0)]
    effort_scale: f64,
    /// Seed of the pushes (direction, magnitude, time) and of the lying poses' jitter.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Fall-recovery policy. Default: the shipped assets/policies/frn.onnx.
    #[arg(long)]
    frn: Option<PathBuf>,
    /// Standing policy. Default: the shipped assets/policies/bskn.onnx.
    #[arg(long, conflicts_with = "zero_stand")]
    bskn: Option<PathBuf>,
    /// Stand on the zero-residual stand instead of a BSKN (a fixed pose, no balance feedback:
    /// how the FRN was measured before the BSKN shipped).
    #[arg(long)]
    zero_stand: bool,
    #[command(flatten)]
    rise: RiseArgs,
    #[command(flatten)]
    retry: RetryArgs,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Write a histogram of the recovery times (PNG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Record every trial's controller into this `.tlog` (a stream per attempt, including
    /// pushes that did not knock the robot down); `tinker replay` checks it.
    #[arg(long)]
    record: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct CornersArgs {
    #[command(flatten)]
    sim: SimOptions,
    #[command(flatten)]
    rise: RiseArgs,
    #[command(flatten)]
    retry: RetryArgs,
    /// Show the BSKN the real ball, not the planned approach.
    #[arg(long)]
    no_plan: bool,
    /// Trials per corner.
    #[arg(long, default_value_t = 5)]
    trials_per_corner: u32,
    /// Seed of the ball and robot placements.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Ball-seeking-and-kicking policy (default: the shipped one).
    #[arg(long)]
    bskn: Option<PathBuf>,
    /// Fall-recovery policy (default: the shipped one).
    #[arg(long)]
    frn: Option<PathBuf>,
    /// Record every trial's tick (the in-process controller's input and command) into this
    /// `.tlog`, a stream per trial; `tinker replay` checks it.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Draw every trial's ball and robot paths, a panel per corner, into this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args, Debug)]
pub struct MatchesArgs {
    #[command(flatten)]
    sim: SimOptions,
    /// Matches, on seeds --seed … --seed + N − 1.
    #[arg(long, default_value_t = 100)]
    matches: u32,
    /// Simulated seconds per match (it also ends when a robot scores 3).
    #[arg(long, default_value_t = 300.0)]
    seconds: f64,
    /// The first match's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Matches played at once (each is three processes).
    #[arg(long, default_value_t = 2)]
    parallel: u32,
    /// Both controllers show their BSKN the real ball, not the planned approach.
    #[arg(long)]
    no_plan: bool,
    /// Both controllers contest every ball: neither gives way to an opponent at it first.
    #[arg(long)]
    no_give_way: bool,
    /// Ball-seeking-and-kicking policy of both robots (default: the shipped one).
    #[arg(long)]
    bskn: Option<PathBuf>,
    /// Fall-recovery policy of both robots (default: the shipped one).
    #[arg(long)]
    frn: Option<PathBuf>,
    /// Both controllers: the get-up's settle, action filter, reach and damping (default: what the
    /// shipped FRN was trained with).
    #[command(flatten)]
    get_up: tinker_controller::getup::GetUpArgs,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn run(cmd: Eval) -> anyhow::Result<()> {
    match cmd {
        Eval::Recovery(a) => {
            let report = recovery::run(RecoveryOptions {
                sim: a.sim.files(),
                trials: a.trials,
                starts: a.starts,
                effort_scale: a.effort_scale,
                seed: a.seed,
                frn: a.frn,
                bskn: a.bskn,
                zero_stand: a.zero_stand,
                rise_tilt_deg: a.rise.rise_tilt_deg,
                get_up: a.rise.get_up.get_up(),
                getup_retry_s: a.retry.getup_retry_s,
                progress: !a.json,
                plot: a.plot,
                record: a.record,
            })?;
            print_report(&report, a.json)
        }
        Eval::Corners(a) => {
            let report = corners::run(CornersOptions {
                sim: a.sim.files(),
                rise_tilt_deg: a.rise.rise_tilt_deg,
                get_up: a.rise.get_up.get_up(),
                getup_retry_s: a.retry.getup_retry_s,
                no_plan: a.no_plan,
                trials_per_corner: a.trials_per_corner,
                seed: a.seed,
                bskn: a.bskn,
                frn: a.frn,
                record: a.record,
                plot: a.plot,
            })?;
            print_report(&report, a.json)
        }
        Eval::Matches(a) => {
            let report = matches::run(MatchesOptions {
                sim: a.sim.files(),
                matches: a.matches,
                seconds: a.seconds,
                seed: a.seed,
                parallel: a.parallel,
                no_plan: a.no_plan,
                no_give_way: a.no_give_way,
                bskn: a.bskn,
                frn: a.frn,
                get_up: a.get_up.get_up(),
                progress: !a.json,
            })?;
            print_report(&report, a.json)
        }
    }
}
