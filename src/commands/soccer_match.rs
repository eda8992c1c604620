//! `tinker match`: a fully autonomous 1v1 match through the real runtime
//! (`tinker_lab::soccer_match`).

use std::io::IsTerminal;

use tinker_lab::soccer_match::{self, MatchOptions};

use super::{SimOptions, print_report};

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    #[command(flatten)]
    pub sim: SimOptions,
    /// Simulated seconds of play (the match also ends when a robot scores --goals-to-win).
    #[arg(long, default_value_t = 300.0)]
    pub seconds: f64,
    /// Goals that win the match.
    #[arg(long, default_value_t = 3)]
    pub goals_to_win: u32,
    /// Lockstep: the sim waits for both controllers each step (deterministic, as fast as the
    /// machine allows). Default: real time.
    #[arg(long)]
    pub lockstep: bool,
    /// Seed of the kick-off jitter and the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Base robot id: the robots are <robot>-0 and <robot>-1.
    #[arg(long, default_value = "match")]
    pub robot: String,
    /// Ball-seeking-and-kicking policy of both robots (default: the shipped one).
    #[arg(long)]
    pub bskn: Option<std::path::PathBuf>,
    /// Fall-recovery policy of both robots (default: the shipped one).
    #[arg(long)]
    pub frn: Option<std::path::PathBuf>,
    /// Record both controllers' every tick into this `.tlog` (a stream per robot);
    /// `tinker replay` checks it.
    #[arg(long)]
    pub record: Option<std::path::PathBuf>,
    /// Write a Rerun recording of the match (robots, ball, field and goals; posture, network,
    /// blend, score and latency timelines) to this `.rrd` (needs the `rerun` feature).
    #[arg(long)]
    pub rrd: Option<std::path::PathBuf>,
    /// Both controllers' policy-switch window, ticks (default: the controller's, 20 — what the
    /// BSKN's get-up starts were trained with).
    #[arg(long)]
    pub blend_ticks: Option<u32>,
    /// Both controllers: fallen counts as up again only below this tilt, degrees (default:
    /// the controller's 22°; 25 is the paper's rule alone).
    #[arg(long)]
    pub rise_tilt_deg: Option<f64>,
    /// Both controllers: …and only above this base height, m (default: the controller's 0.22).
    #[arg(long)]
    pub rise_height_m: Option<f64>,
    /// Both controllers: the get-up's settle, action filter, reach and damping (default: what the
    /// shipped FRN was trained with).
    #[command(flatten)]
    pub get_up: tinker_controller::getup::GetUpArgs,
    /// Both controllers: a get-up not done after this long fallen is retried, s (default: the
    /// controller's 5; 0: off, the paper's FRN alone).
    #[arg(long)]
    pub getup_retry_s: Option<f64>,
    /// Both controllers show their BSKN the real ball, not the planned approach.
    #[arg(long)]
    pub no_plan: bool,
    /// Both controllers contest every ball: neither gives way to an opponent at it first.
    #[arg(long)]
    pub no_give_way: bool,
    /// Run a CPU-load generator, one busy thread per core, for the whole match (real time
    /// under load: each controller's missed ticks and wake-up lateness are in the report).
    #[arg(long)]
    pub load: bool,
    /// No status lines.
    #[arg(long)]
    pub quiet: bool,
    /// Print the result as one JSON object.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    pub fn options(self) -> MatchOptions {
        MatchOptions {
            sim: self.sim.files(),
            seconds: self.seconds,
            goals_to_win: self.goals_to_win,
            lockstep: self.lockstep,
            seed: self.seed,
            robot: self.robot,
            bskn: self.bskn,
            frn: self.frn,
            record: self.record,
            rrd: self.rrd,
            blend_ticks: self.blend_ticks,
            rise_tilt_deg: self.rise_tilt_deg,
            rise_height_m: self.rise_height_m,
            get_up: self.get_up.get_up(),
            getup_retry_s: self.getup_retry_s,
            no_plan: self.no_plan,
            no_give_way: self.no_give_way,
            quiet: self.quiet,
            // In a terminal the match is drawn; otherwise a status line per second.
            live_view: !self.json && std::io::stdout().is_terminal(),
            wall_limit_s: None,
            load: self.load,
        }
    }
}

/// Plays `options` (`cargo run --release` without a subcommand: the defaults) and prints.
pub fn play(options: MatchOptions, json: bool) -> anyhow::Result<()> {
    let report = soccer_match::run(options)?;
    print_report(&report, json)?;
    match report.failure {
        Some(failure) => Err(failure.into()),
        None => Ok(()),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let json = args.json;
    play(args.options(), json)
}

/// What `cargo run --release` plays: the default match, drawn if in a terminal.
pub fn default_match() -> anyhow::Result<()> {
    let options = MatchOptions {
        live_view: std::io::stdout().is_terminal(),
        ..MatchOptions::default()
    };
    play(options, false)
}
