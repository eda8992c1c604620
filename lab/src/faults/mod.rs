//! `tinker faults`: break the system the ways the real robot breaks, on the real processes, and
//! report in numbers that the controller noticed, kept the motors safe, and recovered.
//!
//! Faults are injected where they happen on the robot: in the simulator (sensors, motors,
//! pushes), on the wire (the simulator's publisher drops, delays or corrupts states), or to the
//! processes (signals). The controller is never told a fault is coming; this harness watches
//! both services as a passive monitor and reads both processes' final reports.

pub mod harness;
pub mod scenarios;

use std::fmt;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;
use serde::Serialize;

use crate::record::Recording;
use harness::{Harness, ScenarioResult};
pub use scenarios::SCENARIOS;

/// Which drills to run.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultsOptions {
    /// A scenario name (see [`SCENARIOS`]), or `all`.
    pub scenario: String,
    /// Seed of every injected fault (same seed, same faults).
    pub seed: u64,
    /// Record every controller the drills start into this `.tlog`.
    pub record: Option<PathBuf>,
}

/// The suite's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct FaultsReport {
    pub seed: u64,
    pub scenarios: Vec<ScenarioResult>,
    pub passed: usize,
    pub failed: usize,
}

impl fmt::Display for FaultsReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for r in &self.scenarios {
            writeln!(
                f,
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
            )?;
            for n in &r.notes {
                writeln!(f, "{:<18}   {n}", "")?;
            }
        }
        write!(f, "{} passed, {} failed", self.passed, self.failed)
    }
}

/// Runs the selected drills, each on its own robot id, one after the other; a drill that
/// cannot run counts as failed with the reason in its notes.
pub fn run(args: FaultsOptions) -> anyhow::Result<FaultsReport> {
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
    Ok(FaultsReport {
        seed: args.seed,
        scenarios: results,
        passed,
        failed,
    })
}
