//! `tinker falls FILE.tlog`: every fall in a recording, and what was around the robot in the
//! second before it (`tinker_lab::falls`).

use std::path::PathBuf;

use tinker_lab::falls::{self, FallsOptions};

use super::print_report;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The recording (`--record` of match, run, faults, eval, controller).
    pub file: PathBuf,
    /// A fall this soon after the robot was last handed back up counts as a get-up that did not
    /// hold, s.
    #[arg(long, default_value_t = 2.0)]
    pub after_getup_s: f64,
    /// Print one JSON object (with every fall).
    #[arg(long)]
    pub json: bool,
    /// Write the robot's pose through every spell down longer than --poses-after-s into this
    /// JSON file, every --poses-every-s from then to the hand-over: starts for the fall-recovery
    /// network's check and training (`frn_check --recorded`, `train frn --recorded-starts`).
    /// Where the robot never saw the field (a recovery evaluation's recording), at its centre.
    #[arg(long)]
    pub poses: Option<PathBuf>,
    /// How long into a spell down the first pose is taken, s.
    #[arg(long, default_value_t = 3.0)]
    pub poses_after_s: f64,
    /// Time between the poses of one spell, s.
    #[arg(long, default_value_t = 1.0)]
    pub poses_every_s: f64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let report = falls::run(FallsOptions {
        file: args.file,
        after_getup_s: args.after_getup_s,
        poses: args.poses,
        poses_after_s: args.poses_after_s,
        poses_every_s: args.poses_every_s,
    })?;
    print_report(&report, args.json)
}
