//! `tinker faults`: break the system the ways the real robot breaks, on the real processes, and
//! report in numbers that the controller noticed, kept the motors safe, and recovered.
//!
//! Faults are injected where they happen on the robot: in the simulator (sensors, motors,
//! pushes), on the wire (the simulator's publisher drops, delays or corrupts states), or to the
//! processes (signals). The controller is never told a fault is coming; this harness watches
//! both services as a passive monitor and reads both processes' final reports.

use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use serde::Serialize;
use serde_json::Value;
use tinker_shared::clock::monotonic_ns;
use tinker_shared::transport::MonitorPorts;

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

/// One scenario's outcome, in the documented shape.
#[derive(Debug, Clone, Serialize, Default)]
pub struct ScenarioResult {
    pub name: String,
    pub passed: bool,
    /// Ticks from the fault to its detection (None: not detected, or nothing to detect).
    pub detected_after_ticks: Option<u64>,
    /// What the system did to stay safe.
    pub safe_action: String,
    pub recovered: bool,
    pub recovery_ticks: Option<u64>,
    pub nonfinite_commands: u64,
    pub limit_violations: u64,
    pub states_published: u64,
    pub states_received: u64,
    pub states_rejected: u64,
    pub states_dropped_injected: u64,
    /// Why it passed or failed, in words.
    pub notes: Vec<String>,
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

/// A state or command as the monitor saw it.
#[derive(Debug, Clone, Copy)]
pub struct SeenState {
    pub at_ns: u64,
    pub seq: u64,
    pub flags: u32,
    pub servo_mode: u32,
    /// Commands the simulator had applied when it published this state.
    pub commands_applied: u64,
}

#[derive(Debug, Clone, Copy)]
pub struct SeenCommand {
    pub at_ns: u64,
    pub tick: u64,
    pub mode: u32,
    pub rejected_states: u64,
    pub publish_time_ns: u64,
}

/// Processes, signals and a monitor for one scenario.
pub struct Harness<'r> {
    pub robot: String,
    pub seed: u64,
    /// Every controller started records a part of this (`--record`).
    pub recording: Option<&'r Recording>,
}

impl<'r> Harness<'r> {
    pub fn new(name: &str, seed: u64, recording: Option<&'r Recording>) -> Self {
        Self {
            robot: format!("f{}-{}", std::process::id(), name.replace('_', "-")),
            seed,
            recording,
        }
    }

    fn spawn(&self, args: &[String]) -> anyhow::Result<Child> {
        let exe = std::env::current_exe().context("locating the tinker binary")?;
        Command::new(exe)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .with_context(|| format!("starting tinker {}", args.join(" ")))
    }

    /// `tinker sim` for this robot, with its JSON report on stdout.
    pub fn sim(&self, pacing: &str, seconds: f64, extra: &[&str]) -> anyhow::Result<Child> {
        let mut args: Vec<String> = vec![
            "sim".into(),
            "--robot".into(),
            self.robot.clone(),
            pacing.into(),
            "--seconds".into(),
            seconds.to_string(),
            "--json".into(),
            "--fault-seed".into(),
            self.seed.to_string(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        self.spawn(&args)
    }

    /// `tinker controller` for this robot, with its JSON report on stdout.
    pub fn controller(&self, extra: &[&str]) -> anyhow::Result<Child> {
        let mut args: Vec<String> = vec![
            "controller".into(),
            "--robot".into(),
            self.robot.clone(),
            "--json".into(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        if let Some(r) = self.recording {
            args.extend(r.flags());
        }
        self.spawn(&args)
    }

    pub fn monitor(&self) -> anyhow::Result<MonitorPorts> {
        Ok(MonitorPorts::open(
            &self.robot,
            &format!("{}-monitor", self.robot),
        )?)
    }

    /// Drains the monitor for `duration`, appending what it sees.
    pub fn watch(
        &self,
        monitor: &mut MonitorPorts,
        duration: Duration,
        states: &mut Vec<SeenState>,
        commands: &mut Vec<SeenCommand>,
    ) -> anyhow::Result<()> {
        let end = Instant::now() + duration;
        while Instant::now() < end {
            let now = monotonic_ns();
            monitor.drain_states(|s| {
                states.push(SeenState {
                    at_ns: now,
                    seq: s.seq,
                    flags: s.flags,
                    servo_mode: s.servo_mode,
                    commands_applied: s.commands_applied,
                })
            })?;
            monitor.drain_commands(|c| {
                commands.push(SeenCommand {
                    at_ns: now,
                    tick: c.tick,
                    mode: c.mode,
                    rejected_states: c.rejected_states,
                    publish_time_ns: c.publish_time_ns,
                })
            })?;
            std::thread::sleep(Duration::from_micros(500));
        }
        Ok(())
    }
}

/// Sends `signal` to a child.
pub fn signal(child: &Child, signal: i32) {
    // SAFETY: kill(2) on our own child's pid.
    unsafe {
        libc::kill(child.id() as libc::pid_t, signal);
    }
}

/// Waits for a child to end (SIGTERM after `grace`), returning its JSON report (Null if none).
pub fn finish(mut child: Child, grace: Duration) -> anyhow::Result<Value> {
    let end = Instant::now() + grace;
    loop {
        if child.try_wait()?.is_some() {
            break;
        }
        if Instant::now() > end {
            signal(&child, libc::SIGTERM);
            let _ = child.wait();
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let mut text = String::new();
    if let Some(out) = child.stdout.as_mut() {
        let _ = out.read_to_string(&mut text);
    }
    Ok(serde_json::from_str(text.trim()).unwrap_or(Value::Null))
}

/// Reads a u64 field (0 if absent).
pub fn n(v: &Value, path: &[&str]) -> u64 {
    let mut cur = v;
    for p in path {
        cur = &cur[*p];
    }
    cur.as_u64().unwrap_or(0)
}

/// Fills the counting fields common to every scenario from the two reports.
pub fn counts(r: &mut ScenarioResult, sim: &Value, ctl: &Value) {
    r.nonfinite_commands += n(sim, &["nonfinite_commands"]);
    r.limit_violations += n(sim, &["limit_violations"]);
    r.states_published += n(sim, &["states_published"]);
    r.states_received += n(ctl, &["states_received"]);
    r.states_rejected += n(ctl, &["rejected_states"]);
    r.states_dropped_injected += n(sim, &["injected", "dropped"]);
}

/// The common safety bar: nothing non-finite or out of limits reached a motor.
pub fn safe(r: &ScenarioResult) -> bool {
    r.nonfinite_commands == 0 && r.limit_violations == 0
}
