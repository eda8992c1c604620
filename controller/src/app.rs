//! The controller process: command-line options, set-up, the loop, the report.
//!
//! `tinker-controller` (this crate's own binary, the one that goes on the robot) and
//! `tinker controller` (the workspace CLI) both call [`run_app`].

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use serde::Serialize;
use tinker_shared::services::DEFAULT_ROBOT_ID;

use std::path::{Path, PathBuf};

use crate::getup::GetUpArgs;
use crate::onnx::{PolicyError, load_policy_bytes, read_policy_file};
use crate::posture::RiseRule;
use crate::recorder::Recorder;
use crate::retry::GetUpRetry;
use crate::runner::{self, Pacing, RunLimits, RunReport};
use crate::safety::RejectionCounts;
use crate::tick::{Controller, TickConfig};
use crate::tlog::{PolicySource, StreamHeader, TickRecord, TlogError};
use crate::{Policy, ZeroPolicy};
use tinker_shared::clock;
use tinker_shared::transport::{ControllerPorts, TransportError};

/// Options of the controller process.
#[derive(clap::Args, Debug, Clone)]
pub struct ControllerArgs {
    /// Robot id: the services are tinker/<id>/state and tinker/<id>/command.
    #[arg(long, default_value = DEFAULT_ROBOT_ID)]
    pub robot: String,
    /// Tick when a new state arrives instead of on the wall clock (deterministic runs).
    #[arg(long)]
    pub lockstep: bool,
    /// Stop after this many seconds of ticks (100 ticks per second). Default: until SIGINT/SIGTERM.
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Run the walking oscillator (d_h = 40°) while standing. With the zero-residual policy it
    /// falls within a second; the default stand mode has d_h = 0.
    #[arg(long)]
    pub walk: bool,
    /// Request SCHED_FIFO, mlockall and CPU affinity (warns and continues if refused).
    #[arg(long)]
    pub rt: bool,
    /// CPU to pin the loop to with --rt.
    #[arg(long, default_value_t = 1)]
    pub cpu: usize,
    /// Sleep to 0.5 ms before each deadline, then spin (realtime pacing only).
    #[arg(long)]
    pub spin: bool,
    /// Realtime: tick this many µs after each multiple of the period (where the simulator
    /// publishes), so the state read is fresh.
    #[arg(long, default_value_t = 500)]
    pub phase_us: u64,
    /// Policy switch interpolation window, ticks.
    #[arg(long, default_value_t = 20)]
    pub blend_ticks: u32,
    /// Fallen counts as up again only at or below this tilt, degrees (hysteresis under the
    /// fall rule's 25°; 25 is the paper's rule alone; why 22: `posture::RISE_TILT_DEG`).
    #[arg(long, default_value_t = crate::posture::RISE_TILT_DEG)]
    pub rise_tilt_deg: f64,
    /// …and only above this base height, m (default 0.22: the fall rule's).
    #[arg(long, default_value_t = crate::posture::FALL_HEIGHT_M)]
    pub rise_height_m: f64,
    /// The get-up's settle, action filter, reach and damping: what the FRN was trained with.
    #[command(flatten)]
    pub get_up: GetUpArgs,
    /// A get-up not done after this long fallen is retried: the FRN's action held at zero for
    /// 0.6 s, then the FRN again, s (0: off, the paper's FRN alone; why 5: `retry`).
    #[arg(long, default_value_t = crate::retry::RETRY_AFTER_S)]
    pub getup_retry_s: f64,
    /// Show the BSKN the real ball always, not the planned approach (`plan`): the BSKN alone.
    #[arg(long)]
    pub no_plan: bool,
    /// Contest every ball: never give way to an opponent at the ball first (`plan::GiveWay`).
    #[arg(long)]
    pub no_give_way: bool,
    /// States older than this when read are stale and rejected, ms (default 2 control
    /// periods). `tinker match --lockstep` widens it with the simulator's answer timeout, so a
    /// loaded machine's stall does not change a replay.
    #[arg(long)]
    pub max_state_age_ms: Option<f64>,
    /// Lockstep: exit after this long without a new state, s.
    #[arg(long, default_value_t = 2.0)]
    pub idle_timeout: f64,
    /// Fall-recovery policy (ONNX). Default: assets/policies/frn.onnx (in the working
    /// directory, else in the source tree) if it exists, else the zero residual.
    #[arg(long)]
    pub frn: Option<PathBuf>,
    /// Ball-seeking-and-kicking policy (ONNX), e.g. the shipped assets/policies/bskn.onnx.
    /// With one, the robot walks (d_h = 40°) while standing, led by the ball, goals and
    /// opponent on the wire — a soccer scene (`tinker match` passes it). Without one (the
    /// default) it stands on the zero residual: a BSKN with no ball in sight has nothing to do.
    #[arg(long)]
    pub bskn: Option<PathBuf>,
    /// Record every tick's input and command (and the configuration and networks) to this
    /// `.tlog` file, off the real-time path; `tinker replay` checks it.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Print the final report as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Where the shipped policies live, relative to the repository root (see [`shipped_asset`]).
pub const DEFAULT_FRN: &str = "assets/policies/frn.onnx";
pub const DEFAULT_BSKN: &str = "assets/policies/bskn.onnx";

/// A shipped file: `relative` under the working directory if it is there (a deployed robot's
/// layout), else under the source tree this binary was built from — so that a `tinker` started
/// from another directory still finds the shipped policies instead of quietly running the zero
/// residual in their slots.
pub fn shipped_asset(relative: &str) -> PathBuf {
    let local = Path::new(relative);
    if local.exists() {
        return local.to_path_buf();
    }
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    crate_dir.parent().unwrap_or(crate_dir).join(relative)
}

/// A loaded policy slot: the policy, what it is, and (for a file) its path and bytes, which a
/// recording embeds.
struct Slot {
    policy: Box<dyn Policy>,
    name: String,
    file: Option<(PathBuf, Vec<u8>)>,
}

/// The rise rule from its two options, refused with the option's name.
fn rise_rule(tilt_deg: f64, height_m: f64) -> Result<RiseRule, AppError> {
    RiseRule::new(tilt_deg, height_m).map_err(|e| AppError::Option {
        option: e.option_name(),
        reason: e.to_string(),
    })
}

/// The policy for a slot: the given file, else the default file if there is one and it exists,
/// else zero.
fn policy_slot(given: &Option<PathBuf>, default: Option<&str>) -> Result<Slot, AppError> {
    let path = match given {
        Some(p) => Some(p.clone()),
        None => default.map(shipped_asset).filter(|p| p.exists()),
    };
    match path {
        Some(p) => {
            let bytes = read_policy_file(&p)?;
            let (policy, runtime) = load_policy_bytes(&p, &bytes)?;
            Ok(Slot {
                policy,
                name: format!("{} ({runtime:?})", p.display()),
                file: Some((p, bytes)),
            })
        }
        None => Ok(Slot {
            policy: Box::new(ZeroPolicy),
            name: "zero residual".to_string(),
            file: None,
        }),
    }
}

impl Slot {
    /// The slot as a recording names it.
    fn source<'a>(&'a self, slot: &'a str) -> PolicySource<'a> {
        PolicySource {
            slot,
            name: &self.name,
            file: self.file.as_ref().map(|(p, b)| (p.as_path(), b.as_slice())),
        }
    }
}

/// Why the controller could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AppError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("invalid option {option}: {reason}")]
    Option {
        option: &'static str,
        reason: String,
    },
    #[error("cannot install the signal handler: {0}")]
    Signal(std::io::Error),
    #[error(transparent)]
    Policy(#[from] PolicyError),
    #[error("recording: {0}")]
    Record(#[from] TlogError),
}

/// The final report of a controller run.
#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
pub struct ControllerReport {
    pub ticks: u64,
    pub missed_ticks: u64,
    pub commands_sent: u64,
    pub states_received: u64,
    pub states_skipped: u64,
    pub rejected_states: u64,
    pub damping_ticks: u64,
    pub posture_switches: u64,
    pub nonfinite_actions: u64,
    pub rate_limited_targets: u64,
    /// Get-ups the FRN was stopped and restarted on (`retry`).
    pub getup_retries: u64,
    pub max_lateness_us: f64,
    /// Wake-up lateness against each deadline, µs (real time only; None in lockstep).
    pub wake_lateness_us: Option<Lateness>,
    /// Tick indices of the first posture switches.
    pub posture_switch_ticks: Vec<u64>,
    /// Rejections by reason.
    pub rejected: RejectionCounts,
    /// Resources of dead iceoryx2 nodes removed at start-up.
    pub cleaned_dead_nodes: u64,
    pub realtime: Vec<String>,
    /// The policy in each slot and how it runs.
    pub policies: Vec<String>,
    /// Tick records written to the recording (with --record).
    pub recorded_ticks: Option<u64>,
    /// Tick records the recorder had to drop (its ring was full).
    pub dropped_records: u64,
    pub stopped_by_signal: bool,
}

/// Percentiles of the wake-up lateness, µs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct Lateness {
    pub p50: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
    pub count: u64,
}

impl Lateness {
    fn of(h: &hdrhistogram::Histogram<u64>) -> Option<Self> {
        let us = |q: f64| h.value_at_quantile(q) as f64 / 1e3;
        (!h.is_empty()).then(|| Self {
            p50: us(0.5),
            p99: us(0.99),
            p999: us(0.999),
            max: h.max() as f64 / 1e3,
            count: h.len(),
        })
    }
}

/// The highest lateness the histogram resolves, ns (a later wake is counted at this value).
const LATENESS_CAP_NS: u64 = 10_000_000_000;

impl ControllerReport {
    fn new(r: &RunReport, realtime: Vec<String>, cleaned_dead_nodes: u64) -> Self {
        let n = (r.tick.posture_switches as usize).min(r.posture_switch_ticks.len());
        Self {
            ticks: r.ticks,
            missed_ticks: r.missed_ticks,
            commands_sent: r.commands_sent,
            states_received: r.states_received,
            states_skipped: r.states_skipped,
            rejected_states: r.tick.rejected.total(),
            damping_ticks: r.tick.damping_ticks,
            posture_switches: r.tick.posture_switches,
            nonfinite_actions: r.tick.nonfinite_actions,
            rate_limited_targets: r.tick.rate_limited,
            getup_retries: r.tick.getup_retries,
            max_lateness_us: r.max_lateness_ns as f64 / 1e3,
            wake_lateness_us: None,
            posture_switch_ticks: r.posture_switch_ticks[..n].to_vec(),
            rejected: r.tick.rejected,
            cleaned_dead_nodes,
            realtime,
            policies: Vec::new(),
            recorded_ticks: None,
            dropped_records: 0,
            stopped_by_signal: r.stopped_by_signal,
        }
    }
}

/// Installs SIGINT/SIGTERM handlers that set the returned flag.
pub fn stop_flag() -> Result<Arc<AtomicBool>, std::io::Error> {
    let stop = Arc::new(AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&stop))?;
    signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&stop))?;
    Ok(stop)
}

/// Runs the controller process to completion.
pub fn run_app(args: &ControllerArgs) -> Result<ControllerReport, AppError> {
    let max_ticks = match args.seconds {
        None => None,
        Some(s) if s.is_finite() && s > 0.0 => Some((s * 100.0).round() as u64),
        Some(s) => {
            return Err(AppError::Option {
                option: "--seconds",
                reason: format!("must be a positive number, got {s}"),
            });
        }
    };
    if !(args.idle_timeout.is_finite() && args.idle_timeout > 0.0) {
        return Err(AppError::Option {
            option: "--idle-timeout",
            reason: format!("must be a positive number, got {}", args.idle_timeout),
        });
    }
    let stop = stop_flag().map_err(AppError::Signal)?;
    let mut realtime = Vec::new();
    if args.rt {
        let setup = clock::setup_realtime(80, Some(args.cpu));
        for (what, r) in [
            ("SCHED_FIFO 80", setup.sched_fifo.map(|_| ())),
            ("mlockall", setup.mlockall),
            ("CPU affinity", setup.affinity.map(|_| ())),
        ] {
            match r {
                Ok(()) => realtime.push(format!("{what}: on")),
                Err(e) => {
                    eprintln!("warning: {what} refused ({e}); running without it");
                    realtime.push(format!("{what}: refused ({e})"));
                }
            }
        }
    }
    let base = if args.walk || args.bskn.is_some() {
        TickConfig::walking()
    } else {
        TickConfig::default()
    };
    let mut config = args.get_up.get_up().onto(TickConfig {
        blend_ticks: args.blend_ticks,
        rise: rise_rule(args.rise_tilt_deg, args.rise_height_m)?,
        ..base
    });
    config.getup_retry =
        GetUpRetry::after_seconds(args.getup_retry_s, config.period_s()).map_err(|e| {
            AppError::Option {
                option: e.option_name(),
                reason: e.to_string(),
            }
        })?;
    if args.no_plan {
        config.plan = None;
    }
    if args.no_give_way
        && let Some(plan) = &mut config.plan
    {
        plan.give_way = None;
    }
    if let Some(ms) = args.max_state_age_ms {
        if !(ms.is_finite() && ms > 0.0 && ms <= 60_000.0) {
            return Err(AppError::Option {
                option: "--max-state-age-ms",
                reason: format!("must be in (0, 60000], got {ms}"),
            });
        }
        config.max_state_age_ns = (ms * 1e6) as u64;
    }
    let bskn = policy_slot(&args.bskn, None)?;
    let frn = policy_slot(&args.frn, Some(DEFAULT_FRN))?;
    let session = (std::process::id() ^ (clock::monotonic_ns() as u32)) | 1;
    let mut recorder = match &args.record {
        Some(path) => {
            let (header, blobs) = StreamHeader::new(
                &args.robot,
                session,
                args.lockstep,
                &config,
                &[bskn.source("bskn"), frn.source("frn")],
                bskn.policy.layout(),
            );
            Some(Recorder::create(path, header, blobs)?)
        }
        None => None,
    };
    let policies = vec![format!("bskn: {}", bskn.name), format!("frn: {}", frn.name)];
    let mut controller = Controller::new(config, bskn.policy, frn.policy);
    controller.set_session(session);
    let node_name = tinker_shared::transport::process_node_name("controller");
    let mut ports = ControllerPorts::open(&args.robot, &node_name)?;
    let pacing = if args.lockstep {
        Pacing::Lockstep {
            idle_timeout: Duration::from_secs_f64(args.idle_timeout),
        }
    } else {
        Pacing::Realtime {
            spin_ns: if args.spin { 500_000 } else { 0 },
            phase_ns: args.phase_us * 1000,
        }
    };
    let limits = RunLimits {
        max_ticks,
        first_state_timeout: Duration::from_secs_f64(args.idle_timeout.max(5.0)),
    };
    // Sized once here: recording a value inside its bounds does not allocate.
    let mut lateness = hdrhistogram::Histogram::<u64>::new_with_bounds(1, LATENESS_CAP_NS, 3)
        .expect("valid histogram bounds");
    let report = runner::run(&mut controller, &mut ports, pacing, limits, &stop, |t| {
        if let Some(r) = recorder.as_mut() {
            r.push(TickRecord::of(t));
        }
        if !args.lockstep {
            let _ = lateness.record(t.sent.wake_lateness_ns.min(LATENESS_CAP_NS));
        }
    })?;
    let mut r = ControllerReport::new(&report, realtime, ports.cleaned_dead_nodes);
    r.wake_lateness_us = Lateness::of(&lateness);
    r.policies = policies;
    if let Some(rec) = recorder {
        let end = rec.finish()?;
        r.recorded_ticks = Some(end.ticks);
        r.dropped_records = end.dropped;
    }
    Ok(r)
}
