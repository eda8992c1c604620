//! `tinker faults`: the fault drills on the real processes (`tinker_lab::faults`).

use anyhow::bail;
use tinker_lab::faults::{self, FaultsOptions, SCENARIOS};

use super::print_report;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// A scenario name, or `all`. `--list` shows the names.
    #[arg(default_value = "all")]
    scenario: String,
    /// Seed of every injected fault (same seed, same faults).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// List the scenarios and exit.
    #[arg(long)]
    list: bool,
    /// Record every controller the drills start into this `.tlog` (a stream per controller
    /// run; a controller the drill kills is kept up to the cut).
    #[arg(long)]
    record: Option<std::path::PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.list {
        for (name, about, _) in SCENARIOS {
            println!("{name:<18} {about}");
        }
        return Ok(());
    }
    let report = faults::run(FaultsOptions {
        scenario: args.scenario,
        seed: args.seed,
        record: args.record,
    })?;
    print_report(&report, args.json)?;
    if report.failed > 0 {
        bail!("{} fault scenario(s) failed", report.failed);
    }
    Ok(())
}
