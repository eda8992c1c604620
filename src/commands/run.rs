//! `tinker run`: the simulator and the controller as two supervised processes
//! (`tinker_lab::run`).

use tinker_lab::run::{self, RunOptions};
use tinker_shared::services::DEFAULT_ROBOT_ID;

use super::{SimOptions, print_report};

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    #[command(flatten)]
    pub sim: SimOptions,
    /// Simulated seconds to run.
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// Lockstep: the sim waits for each answer (deterministic, faster than real time).
    #[arg(long, conflicts_with = "realtime")]
    pub lockstep: bool,
    /// Real-time pacing on the wall clock (the default).
    #[arg(long)]
    pub realtime: bool,
    /// Robot id (services tinker/<id>/…); give each concurrent run its own.
    #[arg(long, default_value = DEFAULT_ROBOT_ID)]
    pub robot: String,
    /// Pushes on the torso, TIME:JX,JY,JZ (forwarded to the simulator). Repeatable.
    #[arg(long, value_name = "T:JX,JY,JZ")]
    pub push: Vec<String>,
    /// Controller: walking oscillator while standing.
    #[arg(long)]
    pub walk: bool,
    /// Controller: SCHED_FIFO + mlockall + CPU affinity.
    #[arg(long)]
    pub rt: bool,
    /// Controller: sleep-then-spin before each deadline.
    #[arg(long)]
    pub spin: bool,
    /// Fault drill: SIGKILL the controller after it has been in control this many wall seconds
    /// (counted from its first command, so a slow start — loading the policies on a loaded
    /// machine — cannot make the kill land before the controller ever ran).
    #[arg(long)]
    pub kill_controller_after: Option<f64>,
    /// Record the controller's every tick (states, commands, configuration, networks) to this
    /// `.tlog`; `tinker replay` checks it.
    #[arg(long)]
    pub record: Option<std::path::PathBuf>,
    /// Write a Rerun recording of the run (robot, timelines, latency hops) to this `.rrd`
    /// (needs the `rerun` feature); open it with `rerun FILE`.
    #[arg(long)]
    pub rrd: Option<std::path::PathBuf>,
    /// No status lines on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Print the final report as one JSON object.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    pub fn options(self) -> RunOptions {
        RunOptions {
            sim: self.sim.files(),
            seconds: self.seconds,
            lockstep: self.lockstep,
            robot: self.robot,
            push: self.push,
            walk: self.walk,
            rt: self.rt,
            spin: self.spin,
            kill_controller_after: self.kill_controller_after,
            record: self.record,
            rrd: self.rrd,
            quiet: self.quiet,
            wall_limit_s: None,
        }
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let json = args.json;
    let report = run::run(args.options())?;
    print_report(&report, json)?;
    match report.failure {
        Some(failure) => Err(failure.into()),
        None => Ok(()),
    }
}
