//! `tinker run`: starts the simulator and the controller as two processes (this binary,
//! re-executed), watches them, prints a status line per second, stops both cleanly on
//! Ctrl-C / SIGTERM, and leaves no iceoryx2 service behind.

use std::io::Read;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::{Context, bail, ensure};
use hdrhistogram::Histogram;
use serde::Serialize;
use serde_json::Value;
use tinker_controller::app::stop_flag;
use tinker_shared::messages::{WirePolicy, WirePosture};
use tinker_shared::services::{DEFAULT_ROBOT_ID, validate_robot_id};
use tinker_shared::transport::{self, MonitorPorts};

use super::{SimOptions, print_json};

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    #[command(flatten)]
    pub sim: SimOptions,
    /// Simulated seconds to run.
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// Lockstep: the sim waits for each answer (deterministic, faster than real time).
    #[arg(long, conflicts_with = "realtime")]
    pub lockstep: bool,
    /// Real-time pacing on the wall clock (the default).
    #[arg(long)]
    pub realtime: bool,
    /// Robot id (services tinker/<id>/…); give each concurrent run its own.
    #[arg(long, default_value = DEFAULT_ROBOT_ID)]
    pub robot: String,
    /// Pushes on the torso, TIME:JX,JY,JZ (forwarded to the simulator). Repeatable.
    #[arg(long, value_name = "T:JX,JY,JZ")]
    pub push: Vec<String>,
    /// Controller: walking oscillator while standing.
    #[arg(long)]
    pub walk: bool,
    /// Controller: SCHED_FIFO + mlockall + CPU affinity.
    #[arg(long)]
    pub rt: bool,
    /// Controller: sleep-then-spin before each deadline.
    #[arg(long)]
    pub spin: bool,
    /// Fault drill: SIGKILL the controller after it has been in control this many wall seconds
    /// (counted from its first command, so a slow start — loading the policies on a loaded
    /// machine — cannot make the kill land before the controller ever ran).
    #[arg(long)]
    pub kill_controller_after: Option<f64>,
    /// Record the controller's every tick (states, commands, configuration, networks) to this
    /// `.tlog`; `tinker replay` checks it.
    #[arg(long)]
    pub record: Option<std::path::PathBuf>,
    /// Write a Rerun recording of the run (robot, timelines, latency hops) to this `.rrd`
    /// (needs the `rerun` feature); open it with `rerun FILE`.
    #[arg(long)]
    pub rrd: Option<std::path::PathBuf>,
    /// No status lines on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Print the final report as one JSON object.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    /// The defaults `cargo run --release` gets: 10 s in real time.
    pub fn default_run() -> Self {
        Self {
            sim: SimOptions {
                urdf: None,
                config: None,
            },
            seconds: 10.0,
            lockstep: false,
            realtime: true,
            robot: DEFAULT_ROBOT_ID.to_string(),
            push: Vec::new(),
            walk: false,
            rt: false,
            spin: false,
            kill_controller_after: None,
            record: None,
            rrd: None,
            quiet: false,
            json: false,
        }
    }
}

#[derive(Serialize)]
struct RunReport {
    mode: &'static str,
    ticks: u64,
    states_published: u64,
    commands_applied: u64,
    /// States never answered plus commands never seen (displaced or unsent).
    lost: u64,
    missed_ticks: u64,
    posture_switches: u64,
    nonfinite_commands: u64,
    limit_violations: u64,
    round_trip_us: Value,
    watchdog_trips: u64,
    final_servo_mode: Value,
    fell: Value,
    /// How each child ended ("ok", "exit code N", "killed by signal N").
    sim_exit: String,
    controller_exit: String,
    /// iceoryx2 services of this run still present after it ended (should be none).
    leftover_services: Vec<String>,
    wall_s: f64,
    sim: Value,
    controller: Value,
}

pub(crate) fn describe(status: &ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    if status.success() {
        "ok".into()
    } else if let Some(sig) = status.signal() {
        format!("killed by signal {sig}")
    } else {
        format!("exit code {}", status.code().unwrap_or(-1))
    }
}

pub(crate) fn spawn(args: &[String]) -> anyhow::Result<Child> {
    spawn_with_stderr(args, Stdio::inherit())
}

/// [`spawn`] with the child's stderr going to `stderr` (piped for the live view).
pub(crate) fn spawn_with_stderr(args: &[String], stderr: Stdio) -> anyhow::Result<Child> {
    let exe = std::env::current_exe().context("locating the tinker binary")?;
    Command::new(exe)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(stderr)
        .spawn()
        .with_context(|| format!("starting tinker {}", args.join(" ")))
}

pub(crate) fn terminate(child: &Child) {
    // SAFETY: plain kill(2) on our own child's pid.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
    }
}

pub(crate) fn read_report(child: &mut Child) -> Value {
    let mut text = String::new();
    if let Some(out) = child.stdout.as_mut() {
        let _ = out.read_to_string(&mut text);
    }
    serde_json::from_str(text.trim()).unwrap_or(Value::Null)
}

fn u(v: &Value, key: &str) -> u64 {
    v.get(key).and_then(Value::as_u64).unwrap_or(0)
}

#[derive(Default)]
struct Status {
    sim_time: f64,
    posture: u32,
    policy: u32,
    tick: u64,
    missed: u64,
}

/// What a supervised run produced.
pub struct Supervised {
    pub sim_report: Value,
    pub controller_report: Value,
    pub sim_status: ExitStatus,
    pub controller_status: ExitStatus,
    pub leftover_services: Vec<String>,
    pub wall_s: f64,
}

/// Starts, watches and stops the two processes; `extra_sim` / `extra_controller` are appended
/// to their command lines.
pub fn supervise(
    args: &Args,
    extra_sim: &[String],
    extra_controller: &[String],
) -> anyhow::Result<Supervised> {
    ensure!(
        args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 86_400.0,
        "--seconds must be in (0, 86400], got {}",
        args.seconds
    );
    validate_robot_id(&args.robot).map_err(anyhow::Error::msg)?;
    for p in &args.push {
        super::sim::parse_push(p)?;
    }
    let stop = stop_flag().context("installing the signal handler")?;
    let supervisor_node = format!("tinker-run-{}", std::process::id());
    transport::cleanup_dead_nodes(&supervisor_node)?;
    let pacing = if args.lockstep {
        "--lockstep"
    } else {
        "--realtime"
    };

    let mut sim_args: Vec<String> = vec![
        "sim".into(),
        "--robot".into(),
        args.robot.clone(),
        pacing.into(),
        "--seconds".into(),
        args.seconds.to_string(),
        "--json".into(),
    ];
    if let Some(p) = &args.sim.urdf {
        sim_args.extend(["--urdf".into(), p.display().to_string()]);
    }
    if let Some(p) = &args.sim.config {
        sim_args.extend(["--config".into(), p.display().to_string()]);
    }
    for p in &args.push {
        sim_args.extend(["--push".into(), p.clone()]);
    }
    sim_args.extend(extra_sim.iter().cloned());
    let mut ctl_args: Vec<String> = vec![
        "controller".into(),
        "--robot".into(),
        args.robot.clone(),
        "--json".into(),
    ];
    if args.lockstep {
        // Lockstep is for exact replay, as in `tinker match`: wait out a loaded machine's
        // stalls instead of stepping past a late answer (the simulator's default 30 ms) or
        // rejecting a state as stale (the controller's default 20 ms) — either changes the run.
        // Seen: two recordings of one 5 s run differed from tick 434 on a CI-like load.
        ctl_args.extend([
            "--lockstep".into(),
            "--max-state-age-ms".into(),
            "1000".into(),
        ]);
        sim_args.extend(["--answer-timeout".into(), "1".into()]);
    }
    for (flag, on) in [
        ("--walk", args.walk),
        ("--rt", args.rt),
        ("--spin", args.spin),
    ] {
        if on {
            ctl_args.push(flag.into());
        }
    }
    if let Some(p) = &args.record {
        ctl_args.extend(["--record".into(), p.display().to_string()]);
    }
    ctl_args.extend(extra_controller.iter().cloned());

    let started = Instant::now();
    let mut sim = spawn(&sim_args)?;
    let mut controller = match spawn(&ctl_args) {
        Ok(c) => c,
        Err(e) => {
            terminate(&sim);
            let _ = sim.wait();
            return Err(e);
        }
    };
    let monitor_node = format!("tinker-run-monitor-{}", std::process::id());
    let mut monitor = MonitorPorts::open(&args.robot, &monitor_node).ok();

    let mut status = Status::default();
    let mut rtt_window =
        Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds");
    let mut last_print = Instant::now();
    let mut controller_status: Option<ExitStatus> = None;
    let mut killed = false;
    // When the controller's first command showed up: the kill drill's clock starts there. Without
    // a monitor (it could not open) the drill falls back to the start of the run.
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
        if let Some(after) = args.kill_controller_after
            && !killed
            && first_command.is_some_and(|t| t.elapsed().as_secs_f64() >= after)
        {
            // SAFETY: kill(2) on our own child's pid.
            unsafe {
                libc::kill(controller.id() as libc::pid_t, libc::SIGKILL);
            }
            killed = true;
        }
        if stop.load(Ordering::Relaxed) {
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
        if !args.quiet && last_print.elapsed() >= Duration::from_secs(1) {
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
    let sim_report = read_report(&mut sim);
    let ctl_report = read_report(&mut controller);
    let controller_status = match controller_status {
        Some(s) => s,
        None => controller.wait()?,
    };
    drop(monitor);
    transport::cleanup_dead_nodes(&supervisor_node)?;
    let leftover = transport::services_of(&args.robot);

    Ok(Supervised {
        sim_report,
        controller_report: ctl_report,
        sim_status,
        controller_status,
        leftover_services: leftover,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

pub fn run(mut args: Args) -> anyhow::Result<()> {
    let tlog = super::record::tlog_for(&args.record, &args.rrd);
    args.record = tlog.as_ref().map(|(p, _)| p.clone());
    let Supervised {
        sim_report,
        controller_report: ctl_report,
        sim_status,
        controller_status,
        leftover_services: leftover,
        wall_s,
    } = supervise(&args, &[], &[])?;
    if sim_report.is_null() {
        bail!(
            "the simulator ended ({}) without a report",
            describe(&sim_status)
        );
    }
    let report = RunReport {
        mode: if args.lockstep {
            "lockstep"
        } else {
            "realtime"
        },
        ticks: u(&ctl_report, "ticks"),
        states_published: u(&sim_report, "states_published"),
        commands_applied: u(&sim_report, "commands_applied"),
        lost: u(&sim_report, "unanswered_states") + u(&sim_report, "commands_skipped"),
        missed_ticks: u(&ctl_report, "missed_ticks"),
        posture_switches: u(&ctl_report, "posture_switches"),
        nonfinite_commands: u(&sim_report, "nonfinite_commands"),
        limit_violations: u(&sim_report, "limit_violations"),
        round_trip_us: sim_report
            .get("round_trip_us")
            .cloned()
            .unwrap_or(Value::Null),
        watchdog_trips: u(&sim_report, "watchdog_trips"),
        final_servo_mode: sim_report
            .get("final_servo_mode")
            .cloned()
            .unwrap_or(Value::Null),
        fell: sim_report.get("fell").cloned().unwrap_or(Value::Null),
        sim_exit: describe(&sim_status),
        controller_exit: describe(&controller_status),
        leftover_services: leftover,
        wall_s,
        sim: sim_report,
        controller: ctl_report,
    };
    super::record::finish_rrd(tlog, &args.rrd, &args.sim)?;
    if args.json {
        print_json(&report)?;
    } else {
        println!(
            "{} run: {} ticks, {} states, {} commands applied, {} lost, {} missed ticks, round trip p99 {} µs; sim {}, controller {}",
            report.mode,
            report.ticks,
            report.states_published,
            report.commands_applied,
            report.lost,
            report.missed_ticks,
            report
                .round_trip_us
                .get("p99")
                .and_then(Value::as_f64)
                .unwrap_or(f64::NAN),
            report.sim_exit,
            report.controller_exit
        );
    }
    if !sim_status.success() {
        bail!("the simulator failed ({})", report.sim_exit);
    }
    Ok(())
}
