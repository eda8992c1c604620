//! `tinker run`: starts the simulator and the controller as two processes, watches them, prints
//! a status line per second, stops both cleanly on Ctrl-C / SIGTERM, and leaves no iceoryx2
//! service behind.

use std::fmt;
use std::path::PathBuf;
use std::process::{ExitStatus, Stdio};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::Context;
use hdrhistogram::Histogram;
use serde::Serialize;
use tinker_controller::app::stop_flag;
use tinker_shared::messages::{WirePolicy, WirePosture};
use tinker_shared::services::{DEFAULT_ROBOT_ID, validate_robot_id};
use tinker_shared::transport::{self, MonitorPorts};
use tinker_sim::process::hops::Percentiles;

use crate::SimFiles;
use crate::options::check_seconds;
use crate::record::{finish_rrd, tlog_for};
use crate::supervisor::{
    Argv, ChildFailed, ControllerReport, Pacing, SimReport, describe, read_report, signal,
    terminate,
};

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    pub sim: SimFiles,
    /// Simulated seconds to run.
    pub seconds: f64,
    /// Lockstep (deterministic, waits out stalls) or real time.
    pub lockstep: bool,
    /// Robot id (services tinker/<id>/…).
    pub robot: String,
    /// Pushes on the torso, TIME:JX,JY,JZ (forwarded to the simulator).
    pub push: Vec<String>,
    /// Controller: walking oscillator while standing.
    pub walk: bool,
    /// Controller: SCHED_FIFO + mlockall + CPU affinity.
    pub rt: bool,
    /// Controller: sleep-then-spin before each deadline.
    pub spin: bool,
    /// SIGKILL the controller this many wall seconds after its first command.
    pub kill_controller_after: Option<f64>,
    /// Record the controller's every tick to this `.tlog`.
    pub record: Option<PathBuf>,
    /// Write a Rerun recording to this `.rrd` (the `rerun` feature).
    pub rrd: Option<PathBuf>,
    /// No status lines on stderr.
    pub quiet: bool,
    /// Stop both processes (as Ctrl-C does) after this many wall-clock seconds.
    pub wall_limit_s: Option<f64>,
}

impl Default for RunOptions {
    /// What `cargo run --release` gets: 10 s in real time.
    fn default() -> Self {
        Self {
            sim: SimFiles::default(),
            seconds: 10.0,
            lockstep: false,
            robot: DEFAULT_ROBOT_ID.to_string(),
            push: Vec::new(),
            walk: false,
            rt: false,
            spin: false,
            kill_controller_after: None,
            record: None,
            rrd: None,
            quiet: false,
            wall_limit_s: None,
        }
    }
}

impl RunOptions {
    pub fn pacing(&self) -> Pacing {
        if self.lockstep {
            Pacing::ExactLockstep
        } else {
            Pacing::Realtime
        }
    }
}

/// What a run did, from both processes' reports.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    pub mode: &'static str,
    /// The controller's figures: None if it left no report (it was killed).
    pub ticks: Option<u64>,
    pub states_published: u64,
    pub commands_applied: u64,
    /// States never answered plus commands never seen (displaced or unsent).
    pub lost: u64,
    pub missed_ticks: Option<u64>,
    pub posture_switches: Option<u64>,
    pub nonfinite_commands: u64,
    pub limit_violations: u64,
    pub round_trip_us: Percentiles,
    pub watchdog_trips: u64,
    pub final_servo_mode: String,
    pub fell: bool,
    /// How each child ended ("ok", "exit code N", "killed by signal N").
    pub sim_exit: String,
    pub controller_exit: String,
    /// A child that died unexpectedly (a kill asked for with `--kill-controller-after` is
    /// expected) or left no report: the run failed, whatever its figures say.
    pub failure: Option<ChildFailed>,
    /// iceoryx2 services of this run still present after it ended (should be none).
    pub leftover_services: Vec<String>,
    pub wall_s: f64,
    pub sim: SimReport,
    /// None if the controller left no report (it was killed).
    pub controller: Option<ControllerReport>,
}

impl fmt::Display for RunReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} run: {} ticks, {} states, {} commands applied, {} lost, {} missed ticks, round trip p99 {} µs; sim {}, controller {}",
            self.mode,
            or_none(self.ticks),
            self.states_published,
            self.commands_applied,
            self.lost,
            or_none(self.missed_ticks),
            self.round_trip_us.p99,
            self.sim_exit,
            self.controller_exit
        )
    }
}

fn or_none(v: Option<u64>) -> String {
    v.map_or("no".into(), |v| v.to_string())
}

/// What a supervised run produced.
pub struct Supervised {
    pub sim_report: Option<SimReport>,
    pub controller_report: Option<ControllerReport>,
    pub sim_status: ExitStatus,
    pub controller_status: ExitStatus,
    pub leftover_services: Vec<String>,
    pub wall_s: f64,
}

#[derive(Default)]
struct Status {
    sim_time: f64,
    posture: u32,
    policy: u32,
    tick: u64,
    missed: u64,
}

/// Starts, watches and stops the two processes; `extra_sim` / `extra_controller` are appended
/// to their command lines.
pub fn supervise(
    options: &RunOptions,
    extra_sim: &[String],
    extra_controller: &[String],
) -> anyhow::Result<Supervised> {
    check_seconds(options.seconds)?;
    validate_robot_id(&options.robot).map_err(anyhow::Error::msg)?;
    for p in &options.push {
        crate::sim_process::parse_push(p)?;
    }
    // Checked before anything is spawned, so a bad file is named, not a child's death.
    options.sim.load_model()?;
    options.sim.load_config()?;
    let stop = stop_flag().context("installing the signal handler")?;
    let supervisor_node = format!("tinker-run-{}", std::process::id());
    transport::cleanup_dead_nodes(&supervisor_node)?;
    let pacing = options.pacing();
    let sim_argv = Argv::sim(&options.robot, pacing, options.seconds)
        .args(options.sim.flags())
        .args(
            options
                .push
                .iter()
                .flat_map(|p| ["--push".to_string(), p.clone()]),
        )
        .args(extra_sim.iter().cloned());
    let ctl_argv = Argv::controller(&options.robot, pacing)
        .flag_if("--walk", options.walk)
        .flag_if("--rt", options.rt)
        .flag_if("--spin", options.spin)
        .opt_some("--record", options.record.as_ref().map(|p| p.display()))
        .args(extra_controller.iter().cloned());

    let started = Instant::now();
    let mut sim = sim_argv.start(Stdio::inherit())?;
    let mut controller = match ctl_argv.start(Stdio::inherit()) {
        Ok(c) => c,
        Err(e) => {
            terminate(&sim);
            let _ = sim.wait();
            return Err(e);
        }
    };
    let monitor_node = format!("tinker-run-monitor-{}", std::process::id());
    let mut monitor = MonitorPorts::open(&options.robot, &monitor_node).ok();

    let mut status = Status::default();
    let mut rtt_window =
        Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds");
    let mut last_print = Instant::now();
    let mut controller_status: Option<ExitStatus> = None;
    let mut killed = false;
    // When the controller's first command showed up: the kill drill's clock starts there (a
    // slow start on a loaded machine cannot make the kill land before the controller ran).
    // Without a monitor (it could not open) the drill falls back to the start of the run.
    let mut first_command: Option<Instant> = monitor.is_none().then_some(started);
    let sim_status = loop {
        if let Some(st) = sim.try_wait()? {
            break st;
        }
        if controller_status.is_none()
            && let Some(st) = controller.try_wait()?
        {
            eprintln!(
                "tinker run: controller exited ({}) while the simulator runs",
                describe(&st)
            );
            controller_status = Some(st);
        }
        if let Some(after) = options.kill_controller_after
            && !killed
            && first_command.is_some_and(|t| t.elapsed().as_secs_f64() >= after)
        {
            signal(&controller, libc::SIGKILL);
            killed = true;
        }
        if stop.load(Ordering::Relaxed) || past(started, options.wall_limit_s) {
            terminate(&sim);
            terminate(&controller);
        }
        if let Some(m) = monitor.as_mut() {
            let _ = m.drain_states(|s| status.sim_time = s.robot_time_ns as f64 * 1e-9);
            let _ = m.drain_commands(|c| {
                first_command.get_or_insert_with(Instant::now);
                status.posture = c.posture;
                status.policy = c.active_policy;
                status.tick = c.tick;
                status.missed = c.missed_ticks;
                if c.state_publish_time_ns > 0 && c.publish_time_ns > c.state_publish_time_ns {
                    let _ = rtt_window.record(c.publish_time_ns - c.state_publish_time_ns);
                }
            });
        }
        if !options.quiet && last_print.elapsed() >= Duration::from_secs(1) {
            let posture = WirePosture::name_of(status.posture);
            let policy = WirePolicy::name_of(status.policy);
            let p99 = if rtt_window.is_empty() {
                0.0
            } else {
                rtt_window.value_at_quantile(0.99) as f64 / 1e3
            };
            eprintln!(
                "t={:7.2} s  posture={posture:<8} policy={policy:<4} ticks={:<7} missed={:<4} state->command p99={p99:.0} µs",
                status.sim_time, status.tick, status.missed
            );
            rtt_window.reset();
            last_print = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    // The simulator is done: stop the controller (lockstep would otherwise idle out).
    if controller_status.is_none() {
        terminate(&controller);
    }
    let sim_report = read_report(&mut sim, "simulator")?;
    let controller_report = read_report(&mut controller, "controller")?;
    let controller_status = match controller_status {
        Some(s) => s,
        None => controller.wait()?,
    };
    drop(monitor);
    transport::cleanup_dead_nodes(&supervisor_node)?;
    Ok(Supervised {
        sim_report,
        controller_report,
        sim_status,
        controller_status,
        leftover_services: transport::services_of(&options.robot),
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// Whether a wall-clock limit started at `started` has passed.
pub fn past(started: Instant, limit_s: Option<f64>) -> bool {
    limit_s.is_some_and(|l| started.elapsed().as_secs_f64() >= l)
}

/// Runs the two processes and reports; an error if the simulator left no report (a report
/// whose `sim_exit` is not "ok" is a failed run the caller should say so of).
pub fn run(mut options: RunOptions) -> anyhow::Result<RunReport> {
    let tlog = tlog_for(&options.record, &options.rrd);
    options.record = tlog.as_ref().map(|(p, _)| p.clone());
    let s = supervise(&options, &[], &[])?;
    let Some(sim) = s.sim_report else {
        return Err(ChildFailed::ended("simulator", &s.sim_status, None).into());
    };
    let controller = s.controller_report;
    let kill_asked = options.kill_controller_after.is_some();
    let failure = if !s.sim_status.success() {
        Some(ChildFailed::ended("simulator", &s.sim_status, None))
    } else if !kill_asked && (!s.controller_status.success() || controller.is_none()) {
        Some(ChildFailed::ended("controller", &s.controller_status, None))
    } else {
        None
    };
    let ctl = |pick: fn(&ControllerReport) -> u64| controller.as_ref().map(pick);
    let report = RunReport {
        mode: options.pacing().mode(),
        ticks: ctl(|c| c.ticks),
        states_published: sim.states_published,
        commands_applied: sim.commands_applied,
        lost: sim.unanswered_states + sim.commands_skipped,
        missed_ticks: ctl(|c| c.missed_ticks),
        posture_switches: ctl(|c| c.posture_switches),
        nonfinite_commands: sim.nonfinite_commands,
        limit_violations: sim.limit_violations,
        round_trip_us: sim.round_trip_us,
        watchdog_trips: sim.watchdog_trips,
        final_servo_mode: sim.final_servo_mode.clone(),
        fell: sim.fell,
        sim_exit: describe(&s.sim_status),
        controller_exit: describe(&s.controller_status),
        failure,
        leftover_services: s.leftover_services,
        wall_s: s.wall_s,
        sim,
        controller,
    };
    finish_rrd(tlog, &options.rrd, &options.sim)?;
    Ok(report)
}
