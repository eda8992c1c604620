//! The fault harness every scenario runs in: it starts the real processes, watches both
//! services as a passive monitor (what states and commands were seen, when), reads the
//! processes' final reports, and judges the result (`ScenarioResult`, the state accounting,
//! whether the motors stayed safe). The scenarios are `scenarios.rs`, the suite
//! `mod.rs`.

use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use serde::Serialize;
use tinker_shared::clock::monotonic_ns;
use tinker_shared::transport::MonitorPorts;

use crate::record::Recording;
use crate::supervisor::{
    Argv, ChildFailed, ControllerReport, Pacing, SimReport, finish, last_line_of, signal,
};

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

    /// `tinker sim` for this robot, its faults drawn from the harness's seed.
    pub fn sim(&self, pacing: Pacing, seconds: f64, extra: &[&str]) -> anyhow::Result<Child> {
        Argv::sim(&self.robot, pacing, seconds)
            .opt("--fault-seed", self.seed)
            .args(extra.iter().copied())
            .start(self.stderr_log("simulator")?)
    }

    /// `tinker controller` for this robot.
    pub fn controller(&self, pacing: Pacing, extra: &[&str]) -> anyhow::Result<Child> {
        Argv::controller(&self.robot, pacing)
            .args(extra.iter().copied())
            .args(self.recording.map(Recording::flags).into_iter().flatten())
            .start(self.stderr_log("controller")?)
    }

    /// Where a child's stderr goes: a file of this harness's, read back for the child's last
    /// words when it leaves no report (the drills' children warn by design; nobody reads them
    /// otherwise).
    fn stderr_path(&self, which: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("tinker-{}-{which}.stderr", self.robot))
    }

    fn stderr_log(&self, which: &str) -> anyhow::Result<Stdio> {
        let path = self.stderr_path(which);
        let file = std::fs::File::create(&path)
            .with_context(|| format!("creating the {which}'s log {}", path.display()))?;
        Ok(Stdio::from(file))
    }

    /// Waits for a child to end (SIGTERM after `grace`); its report is required: without
    /// one, the error says how the child ended and what it last wrote.
    fn finish_required<T: serde::de::DeserializeOwned>(
        &self,
        child: Child,
        grace: Duration,
        which: &str,
    ) -> anyhow::Result<T> {
        let (report, status) = finish(child, grace, which)?;
        report.ok_or_else(|| {
            ChildFailed::ended(which, &status, last_line_of(&self.stderr_path(which))).into()
        })
    }

    /// Waits for the simulator to end (SIGTERM after `grace`); its report is required.
    pub fn finish_sim(&self, child: Child, grace: Duration) -> anyhow::Result<SimReport> {
        self.finish_required(child, grace, "simulator")
    }

    /// Waits for the controller to end (SIGTERM after `grace`); its report is required.
    pub fn finish_controller(
        &self,
        child: Child,
        grace: Duration,
    ) -> anyhow::Result<ControllerReport> {
        self.finish_required(child, grace, "controller")
    }

    /// Waits for a child that was killed to be gone; what it printed is not read.
    pub fn discard(&self, mut child: Child, grace: Duration) {
        let end = Instant::now() + grace;
        while Instant::now() < end && matches!(child.try_wait(), Ok(None)) {
            std::thread::sleep(Duration::from_millis(5));
        }
        crate::supervisor::terminate(&child);
        let _ = child.wait();
        crate::supervisor::forget_report(&child);
    }

    /// The start every drill shares: a monitor on both services, the controller, a wait until
    /// its state subscriber exists, then the simulator for `seconds` with `sim_flags`.
    pub fn start(
        &self,
        pacing: Pacing,
        seconds: f64,
        sim_flags: &[&str],
    ) -> anyhow::Result<Drill<'_, 'r>> {
        let monitor = MonitorPorts::open(&self.robot, &format!("{}-monitor", self.robot))?;
        let mut controller = self.controller(pacing, &[])?;
        wait_for_controller(&monitor, &mut controller)?;
        let sim = self.sim(pacing, seconds, sim_flags)?;
        Ok(Drill {
            harness: self,
            controller: Some(controller),
            sim: Some(sim),
            monitor,
            states: Vec::new(),
            commands: Vec::new(),
        })
    }
}

impl Drop for Harness<'_> {
    fn drop(&mut self) {
        for which in ["simulator", "controller"] {
            let _ = std::fs::remove_file(self.stderr_path(which));
        }
    }
}

/// How long a controller may take to open its services before the drill gives up on it.
const CONTROLLER_START_LIMIT: Duration = Duration::from_secs(20);

/// Waits until the controller reads the state service, so the simulator's first states are
/// not published to nobody; an error if it exits or does not get there in time.
fn wait_for_controller(monitor: &MonitorPorts, controller: &mut Child) -> anyhow::Result<()> {
    let end = Instant::now() + CONTROLLER_START_LIMIT;
    while monitor.other_state_readers() == 0 {
        if let Some(status) = controller.try_wait()? {
            anyhow::bail!("the controller exited before it opened its services ({status})");
        }
        if Instant::now() > end {
            anyhow::bail!(
                "the controller did not open its services within {} s",
                CONTROLLER_START_LIMIT.as_secs()
            );
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    Ok(())
}

/// One drill under way: its two processes and what the monitor has seen of them.
pub struct Drill<'h, 'r> {
    harness: &'h Harness<'r>,
    controller: Option<Child>,
    sim: Option<Child>,
    monitor: MonitorPorts,
    pub states: Vec<SeenState>,
    pub commands: Vec<SeenCommand>,
}

/// What a drill left: both reports and everything the monitor saw.
pub struct Finished {
    pub sim: SimReport,
    pub controller: ControllerReport,
    pub states: Vec<SeenState>,
    pub commands: Vec<SeenCommand>,
}

impl Drill<'_, '_> {
    /// Watches until `seen` holds for what the monitor has seen, or `timeout` passes: a drill
    /// waits on the event it needs, not on a guess of how long a loaded machine takes to get
    /// there. True if it held.
    pub fn watch_until(
        &mut self,
        timeout: Duration,
        seen: impl Fn(&[SeenState], &[SeenCommand]) -> bool,
    ) -> anyhow::Result<bool> {
        let end = Instant::now() + timeout;
        while Instant::now() < end {
            self.watch(Duration::from_millis(10))?;
            if seen(&self.states, &self.commands) {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Drains the monitor for `duration`, keeping what it sees.
    pub fn watch(&mut self, duration: Duration) -> anyhow::Result<()> {
        let end = Instant::now() + duration;
        while Instant::now() < end {
            let now = monotonic_ns();
            let states = &mut self.states;
            self.monitor.drain_states(|s| {
                states.push(SeenState {
                    at_ns: now,
                    seq: s.seq,
                    flags: s.flags,
                    servo_mode: s.servo_mode,
                    commands_applied: s.commands_applied,
                })
            })?;
            let commands = &mut self.commands;
            self.monitor.drain_commands(|c| {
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

    /// The process ids of the simulator and the controller now running (0: none).
    pub fn pids(&self) -> (u32, u32) {
        let id = |c: &Option<Child>| c.as_ref().map_or(0, Child::id);
        (id(&self.sim), id(&self.controller))
    }

    /// Sends `sig` to the controller (if one runs).
    pub fn signal_controller(&self, sig: i32) {
        if let Some(c) = &self.controller {
            signal(c, sig);
        }
    }

    /// Whether the controller is still running.
    pub fn controller_alive(&mut self) -> anyhow::Result<bool> {
        match self.controller.as_mut() {
            Some(c) => Ok(c.try_wait()?.is_none()),
            None => Ok(false),
        }
    }

    /// SIGKILLs the controller and reaps it; returns when (monotonic ns).
    pub fn kill_controller(&mut self) -> u64 {
        kill(&mut self.controller, self.harness)
    }

    /// SIGKILLs the simulator and reaps it; returns when (monotonic ns).
    pub fn kill_sim(&mut self) -> u64 {
        kill(&mut self.sim, self.harness)
    }

    /// A new controller in place of a killed one; returns when it was started (monotonic ns).
    pub fn restart_controller(&mut self, pacing: Pacing) -> anyhow::Result<u64> {
        let at = monotonic_ns();
        self.controller = Some(self.harness.controller(pacing, &[])?);
        Ok(at)
    }

    /// A new simulator for `seconds` in place of a killed one; returns when it was started.
    pub fn restart_sim(&mut self, pacing: Pacing, seconds: f64) -> anyhow::Result<u64> {
        let at = monotonic_ns();
        self.sim = Some(self.harness.sim(pacing, seconds, &[])?);
        Ok(at)
    }

    /// Ends the drill: waits `sim_grace` for the simulator to finish its run, then gives the
    /// controller `controller_grace` (it has read the last state within a period, so its report
    /// covers the run only). Both reports are required.
    pub fn finish(
        self,
        sim_grace: Duration,
        controller_grace: Duration,
    ) -> anyhow::Result<Finished> {
        let (Some(sim), Some(controller)) = (self.sim, self.controller) else {
            anyhow::bail!("the drill ended with a process killed and not restarted");
        };
        let sim = self.harness.finish_sim(sim, sim_grace)?;
        let controller = self
            .harness
            .finish_controller(controller, controller_grace)?;
        Ok(Finished {
            sim,
            controller,
            states: self.states,
            commands: self.commands,
        })
    }
}

fn kill(child: &mut Option<Child>, harness: &Harness) -> u64 {
    let at = monotonic_ns();
    if let Some(c) = child.take() {
        signal(&c, libc::SIGKILL);
        harness.discard(c, KILLED);
    }
    at
}

/// How long a killed child is given to be gone before it is reaped.
const KILLED: Duration = Duration::from_millis(200);

/// Fills the counting fields common to every scenario from the two reports.
pub fn counts(r: &mut ScenarioResult, sim: &SimReport, ctl: &ControllerReport) {
    r.nonfinite_commands += sim.nonfinite_commands;
    r.limit_violations += sim.limit_violations;
    r.states_published += sim.states_published;
    r.states_received += ctl.states_received;
    r.states_rejected += ctl.rejected_states;
    r.states_dropped_injected += sim.injected.dropped;
}

/// The common safety bar: nothing non-finite or out of limits reached a motor.
pub fn safe(r: &ScenarioResult) -> bool {
    r.nonfinite_commands == 0 && r.limit_violations == 0
}
