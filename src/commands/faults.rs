//! `tinker faults`: break the system the ways the real robot breaks, on the real processes, and
//! report in numbers that the controller noticed, kept the motors safe, and recovered.
//!
//! Faults are injected where they happen on the robot: in the simulator (sensors, motors,
//! pushes), on the wire (the simulator's publisher drops, delays or corrupts states), or to the
//! processes (signals). The controller is never told a fault is coming; this harness watches
//! both services as a passive monitor and reads both processes' final reports.

use std::time::Instant;

use anyhow::bail;
use serde::Serialize;

use super::fault_harness::{Harness, ScenarioResult};
use super::fault_scenarios::SCENARIOS;
use super::print_json;
use super::record::Recording;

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

#[derive(Serialize)]
struct Report {
    seed: u64,
    scenarios: Vec<ScenarioResult>,
    passed: usize,
    failed: usize,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.list {
        for (name, about, _) in SCENARIOS {
            println!("{name:<18} {about}");
        }
        return Ok(());
    }
    let selected: Vec<_> = SCENARIOS
        .iter()
        .filter(|(name, _, _)| args.scenario == "all" || *name == args.scenario)
        .collect();
    if selected.is_empty() {
        let names: Vec<&str> = SCENARIOS.iter().map(|(n, _, _)| *n).collect();
        bail!(
            "unknown scenario {:?}; one of: all, {}",
            args.scenario,
            names.join(", ")
        );
    }
    let recording = args.record.as_deref().map(Recording::new).transpose()?;
    let mut results = Vec::new();
    for (name, _, f) in selected {
        eprintln!("faults: {name}…");
        let started = Instant::now();
        let mut r = match f(&Harness::new(name, args.seed, recording.as_ref())) {
            Ok(r) => r,
            Err(e) => ScenarioResult {
                name: name.to_string(),
                passed: false,
                notes: vec![format!("the scenario could not run: {e:#}")],
                ..ScenarioResult::default()
            },
        };
        r.name = name.to_string();
        eprintln!(
            "faults: {name}: {} in {:.1} s",
            if r.passed { "passed" } else { "FAILED" },
            started.elapsed().as_secs_f64()
        );
        results.push(r);
    }
    let passed = results.iter().filter(|r| r.passed).count();
    let failed = results.len() - passed;
    if let Some(r) = recording {
        r.finish()?;
    }
    let report = Report {
        seed: args.seed,
        scenarios: results,
        passed,
        failed,
    };
    if args.json {
        print_json(&report)?;
    } else {
        for r in &report.scenarios {
            println!(
                "{:<18} {:<6} detected after {:>5} ticks, safe: {}, recovered: {}{}",
                r.name,
                if r.passed { "ok" } else { "FAILED" },
                r.detected_after_ticks
                    .map(|t| t.to_string())
                    .unwrap_or("-".into()),
                r.safe_action,
                r.recovered,
                r.recovery_ticks
                    .map(|t| format!(" after {t} ticks"))
                    .unwrap_or_default()
            );
            for n in &r.notes {
                println!("{:<18}   {n}", "");
            }
        }
        println!("{} passed, {} failed", report.passed, report.failed);
    }
    if failed > 0 {
        bail!("{failed} fault scenario(s) failed");
    }
    Ok(())
}
