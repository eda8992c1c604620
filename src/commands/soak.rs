//! `tinker soak`: a long run or match, sampled for leaks (`tinker_lab::soak`).

use anyhow::bail;
use tinker_lab::soak::{self, SoakOptions};

use super::{SimOptions, print_report};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    sim: SimOptions,
    /// Wall-clock minutes.
    #[arg(long, default_value_t = 60.0)]
    minutes: f64,
    /// Real time (the default): the controller's missed ticks are counted.
    #[arg(long, conflicts_with = "lockstep")]
    realtime: bool,
    /// Lockstep: as fast as the machine allows, so an hour is many hours of play.
    #[arg(long)]
    lockstep: bool,
    /// A match of two robots with no goal limit, instead of one robot.
    #[arg(long = "match")]
    play_match: bool,
    /// Wall seconds between samples.
    #[arg(long, default_value_t = 10.0)]
    sample_every_s: f64,
    /// Print one JSON object (with every sample) instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let report = soak::run(SoakOptions {
        sim: args.sim.files(),
        minutes: args.minutes,
        // Real time is the default; --realtime only says so (clap refuses both).
        lockstep: args.lockstep && !args.realtime,
        play_match: args.play_match,
        sample_every_s: args.sample_every_s,
        ..SoakOptions::default()
    })?;
    print_report(&report, args.json)?;
    if let Some(f) = report.failure {
        return Err(f.into());
    }
    if !report.problems.is_empty() {
        bail!("the soak did not hold: {}", report.problems.join("; "));
    }
    Ok(())
}
