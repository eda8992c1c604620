//! The fault harness every scenario runs in: it starts the real processes, watches both
//! services as a passive monitor (what states and commands were seen, when), reads the
//! processes' final reports, and judges the result (`ScenarioResult`, the state accounting,
//! whether the motors stayed safe). The scenarios are `fault_scenarios.rs`; the command
//! `faults.rs`.

use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use serde::Serialize;
use serde_json::Value;
use tinker_shared::clock::monotonic_ns;
use tinker_shared::transport::MonitorPorts;

use super::record::Recording;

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
