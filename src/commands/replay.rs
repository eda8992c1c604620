//! `tinker replay FILE.tlog`: the recorded states through the controller's tick, rebuilt from
//! the recording's own header (configuration, session, embedded networks), and every command
//! compared byte for byte with the one recorded.

use std::path::PathBuf;

use anyhow::{Context, bail};
use tinker_controller::replay::replay_file;

use super::print_json;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The recording (`--record` of run, match, faults, eval, controller).
    pub file: PathBuf,
    /// Also convert the recording into a Rerun `.rrd` (needs the `rerun` feature).
    #[arg(long)]
    pub rrd: Option<PathBuf>,
    #[command(flatten)]
    pub sim: super::SimOptions,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let report =
        replay_file(&args.file).with_context(|| format!("replaying {}", args.file.display()))?;
    if let Some(rrd) = &args.rrd {
        tinker_lab::record::to_rrd(&args.file, rrd, &args.sim.files())?;
    }
    if args.json {
        print_json(&report)?;
    } else {
        println!(
            "{} ticks in {} streams, {} commands compared, {} mismatches",
            report.ticks, report.streams, report.commands_compared, report.mismatches
        );
        if let Some(m) = &report.first_mismatch {
            println!(
                "first mismatch: stream {} tick {}, field {} (byte {})",
                m.stream, m.tick, m.field, m.byte_offset
            );
        }
        if report.dropped_records > 0 || report.cut_streams > 0 {
            println!(
                "incomplete recording: {} records dropped by the recorder, {} streams cut short",
                report.dropped_records, report.cut_streams
            );
        }
    }
    if report.mismatches > 0 {
        bail!("{} commands differ from the recording", report.mismatches);
    }
    Ok(())
}
