//! `tinker eval recovery`: the FRN measured through the real two-process runtime, the way it
//! will run on the robot — not in the trainer's in-process environment. Per trial a fresh
//! simulator and controller in lockstep. Knock-down starts: the robot stands on
//! its standing network — the shipped BSKN on the walk oscillator, as in a match (on open ground
//! it sees no ball and walks in place), or with `--zero-stand` the zero-residual stand — a push
//! drawn from the seed knocks it down, the posture FSM hands over to the FRN, and the trial
//! measures the ticks from the FSM entering fallen to the FSM returning to standing — counted
//! only if the robot then stays standing for 1 s, and failed if that has not happened within
//! 10 s. A push the robot catches is redrawn, and so is one it catches only to fall more than
//! 2 s later on its own (walking in place): that fall is not the knock-down being measured.
//! The stand that takes the robot back matters: the zero stand holds a fixed pose and cannot
//! balance, so a robot handed over still tilting topples again; the BSKN balances.
//! Lying starts: the simulator places the robot on its back, front or a side (`tinker sim
//! --lying`, the trainer's own start poses, jittered from the seed) and the same clock runs.

use std::fmt;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, bail, ensure};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use tinker_controller::getup::GetUp;
use tinker_sim::robot::lying::Lying;
use tinker_train::frn::knock_down_impulse;

use crate::faults::harness::Harness;
use crate::options::{default_asset, getup_retry, rise_rule};
use crate::record::Recording;
use crate::stats::percentile;
use crate::supervisor::{ControllerReport, Pacing, SimReport};
use crate::switches::{HOLD_TICKS, LIMIT_TICKS, Switches, TICKS_PER_S};

/// What to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct RecoveryOptions {
    pub sim: crate::SimFiles,
    /// Trials, split evenly across the start classes of `starts`.
    pub trials: u32,
    /// Which starts: knock-downs from standing, lying (back, front, each side), or both.
    pub starts: Starts,
    /// Motors deliver this share of their rated effort (on top of the config's).
    pub effort_scale: f64,
    /// Seed of the pushes (direction, magnitude, time).
    pub seed: u64,
    /// Fall-recovery policy (None: the shipped one).
    pub frn: Option<PathBuf>,
    /// Standing policy (None: the shipped BSKN).
    pub bskn: Option<PathBuf>,
    /// Stand on the zero-residual stand instead of a BSKN.
    pub zero_stand: bool,
    /// The controller's rise rule tilt, degrees, and get-up retry, s.
    pub rise_tilt_deg: f64,
    pub getup_retry_s: f64,
    /// How the controller runs the FRN: what it was trained with.
    pub get_up: GetUp,
    /// A line per trial on stderr.
    pub progress: bool,
    /// Write a histogram of the recovery times (PNG).
    pub plot: Option<PathBuf>,
    /// Record every trial's controller into this `.tlog`.
    pub record: Option<PathBuf>,
}

/// The starts a recovery evaluation draws from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Starts {
    /// Pushed over from standing on the BSKN (the default, as before lying starts existed).
    #[default]
    Knockdown,
    /// Lying on the back, the front, the left and the right side (the trainer's get-up starts).
    Lying,
    /// Both: five classes.
    All,
}

/// One class of start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartClass {
    KnockDown,
    Lying(Lying),
}

impl StartClass {
    pub fn name(self) -> &'static str {
        match self {
            StartClass::KnockDown => "knockdown",
            StartClass::Lying(l) => l.name(),
        }
    }
}

impl std::str::FromStr for Starts {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "knockdown" => Ok(Starts::Knockdown),
            "lying" => Ok(Starts::Lying),
            "all" => Ok(Starts::All),
            _ => Err(format!("unknown starts {s:?}: knockdown, lying or all")),
        }
    }
}

impl Starts {
    /// Its classes, in the report's order.
    pub fn classes(self) -> Vec<StartClass> {
        let lying = Lying::ALL.into_iter().map(StartClass::Lying);
        match self {
            Starts::Knockdown => vec![StartClass::KnockDown],
            Starts::Lying => lying.collect(),
            Starts::All => std::iter::once(StartClass::KnockDown)
                .chain(lying)
                .collect(),
        }
    }
}

/// A fall this long after the push is not the push's: the walking robot caught the push and
/// fell later on its own — and the trial, sized for a fall at the push, would end before such a
/// fall could be judged. Redrawn like a push that did not knock it down, and counted.
const KNOCK_DOWN_WITHIN_TICKS: u64 = 2 * TICKS_PER_S;

/// What one trial measured.
#[derive(Debug, Clone, Serialize)]
pub struct Trial {
    /// "knockdown", or the way the robot lay: "back", "front", "left", "right".
    pub start: &'static str,
    /// Knock-downs: the push (zero for lying starts).
    pub push_time_s: f64,
    pub push_impulse_n_s: [f64; 3],
    /// FSM fallen → standing (held 1 s), s; None: not recovered within 10 s.
    pub recovery_s: Option<f64>,
    pub final_tilt_deg: f64,
    pub final_base_height_m: f64,
    pub posture_switch_ticks: Vec<u64>,
}

/// What the evaluation measured.
#[derive(Debug, Clone, Serialize)]
pub struct RecoveryReport {
    pub trials: usize,
    pub recovered: usize,
    pub success_rate: f64,
    pub mean_s: Option<f64>,
    pub p50_s: Option<f64>,
    pub p90_s: Option<f64>,
    pub max_s: Option<f64>,
    pub times_s: Vec<f64>,
    /// The same per start class.
    pub by_start: Vec<ByStart>,
    pub seed: u64,
    /// Drawn pushes that did not knock the robot down (redrawn; not trials).
    pub pushes_not_knocking_down: u64,
    /// Of those, pushes the robot caught but fell later than 2 s after, on its own (redrawn).
    pub falls_long_after_push: u64,
    pub policies: Vec<String>,
    /// How the controller ran the FRN (settle, action filter, reach, damping).
    pub get_up: GetUp,
    pub nonfinite_commands: u64,
    pub limit_violations: u64,
    pub failures: Vec<Trial>,
}

/// One start class's figures.
#[derive(Debug, Clone, Serialize)]
pub struct ByStart {
    pub start: &'static str,
    pub effort_scale: f64,
    pub trials: usize,
    pub recovered: usize,
    pub mean_s: Option<f64>,
    pub p90_s: Option<f64>,
}

impl ByStart {
    fn of(start: &'static str, effort_scale: f64, trials: &[Trial]) -> Self {
        let mut times: Vec<f64> = trials
            .iter()
            .filter(|t| t.start == start)
            .filter_map(|t| t.recovery_s)
            .collect();
        times.sort_by(f64::total_cmp);
        Self {
            start,
            effort_scale,
            trials: trials.iter().filter(|t| t.start == start).count(),
            recovered: times.len(),
            mean_s: (!times.is_empty()).then(|| times.iter().sum::<f64>() / times.len() as f64),
            p90_s: percentile(&times, 0.9),
        }
    }
}

impl fmt::Display for RecoveryReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
        write!(
            f,
            "{} of {} recovered ({:.0} %), mean {} s, p50 {} s, p90 {} s, max {} s; policies {:?}; {} pushes redrawn ({} of them falls > 2 s after the push)",
            self.recovered,
            self.trials,
            100.0 * self.success_rate,
            s(self.mean_s),
            s(self.p50_s),
            s(self.p90_s),
            s(self.max_s),
            self.policies,
            self.pushes_not_knocking_down,
            self.falls_long_after_push
        )?;
        if self.by_start.len() > 1 {
            for b in &self.by_start {
                write!(
                    f,
                    "\n  {:<9} {} of {} up, mean {} s, p90 {} s",
                    b.start,
                    b.recovered,
                    b.trials,
                    s(b.mean_s),
                    s(b.p90_s)
                )?;
            }
        }
        Ok(())
    }
}

/// The policy file given, which must exist, or else the shipped one (from the working
/// directory or the source tree) if there is one; without either the slot runs the zero
/// residual, with a warning.
fn policy_or_shipped(
    given: &Option<PathBuf>,
    shipped: &str,
    name: &str,
) -> anyhow::Result<Option<PathBuf>> {
    // Loaded here, before any trial's controller starts, so a bad file is named.
    if let Some(f) = given {
        ensure!(f.exists(), "no policy at {}", f.display());
        tinker_controller::onnx::load_policy(f)?;
        return Ok(Some(f.clone()));
    }
    let shipped = default_asset(shipped);
    if shipped.exists() {
        tinker_controller::onnx::load_policy(&shipped)?;
        return Ok(Some(shipped));
    }
    eprintln!("warning: no {name} found: its slot runs the zero residual");
    Ok(None)
}

/// Runs the trials; an error if the options are refused, a trial could not run, or a
/// non-finite or out-of-limit command reached the motors.
pub fn run(args: RecoveryOptions) -> anyhow::Result<RecoveryReport> {
    ensure!(
        (1..=10_000).contains(&args.trials),
        "--trials must be in 1..=10000"
    );
    // Refused here, not in every trial's controller.
    rise_rule(
        args.rise_tilt_deg,
        tinker_controller::posture::FALL_HEIGHT_M,
    )?;
    getup_retry(args.getup_retry_s)?;
    args.sim.load_model()?;
    args.sim.load_config()?;
    let mut args = args;
    args.frn = policy_or_shipped(&args.frn, tinker_controller::app::DEFAULT_FRN, "FRN")?;
    if !args.zero_stand {
        args.bskn = policy_or_shipped(&args.bskn, tinker_controller::app::DEFAULT_BSKN, "BSKN")?;
    }
    ensure!(
        args.effort_scale.is_finite() && (0.0..=1.0).contains(&args.effort_scale),
        "--effort-scale must be in [0, 1], got {}",
        args.effort_scale
    );
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut trials = Vec::new();
    let mut tally = Tally::default();
    let recording = args.record.as_deref().map(Recording::new).transpose()?;
    let classes = args.starts.classes();
    for (i, &class) in classes.iter().enumerate() {
        // An even split, the remainder to the first classes.
        let n = args.trials as usize / classes.len()
            + usize::from(i < args.trials as usize % classes.len());
        let first = trials.len();
        while trials.len() - first < n {
            let Some(trial) = next_trial(&args, recording.as_ref(), class, &mut rng, &mut tally)?
            else {
                continue;
            };
            if args.progress {
                eprintln!("trial {:>3}: {}", trials.len() + 1, describe(&trial));
            }
            trials.push(trial);
        }
    }
    let Tally {
        not_knocked,
        late_falls,
        policies,
        nonfinite,
        violations,
        ..
    } = tally;
    if let Some(r) = recording {
        r.finish()?;
    }
    let mut times: Vec<f64> = trials.iter().filter_map(|t| t.recovery_s).collect();
    let recovered = times.len();
    let mean_s = (recovered > 0).then(|| times.iter().sum::<f64>() / recovered as f64);
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let report = RecoveryReport {
        trials: trials.len(),
        recovered,
        success_rate: recovered as f64 / trials.len() as f64,
        mean_s,
        p50_s: percentile(&sorted, 0.5),
        p90_s: percentile(&sorted, 0.9),
        max_s: sorted.last().copied(),
        times_s: std::mem::take(&mut times),
        by_start: classes
            .iter()
            .map(|c| ByStart::of(c.name(), args.effort_scale, &trials))
            .collect(),
        seed: args.seed,
        pushes_not_knocking_down: not_knocked,
        falls_long_after_push: late_falls,
        policies,
        get_up: args.get_up,
        nonfinite_commands: nonfinite,
        limit_violations: violations,
        failures: trials
            .iter()
            .filter(|t| t.recovery_s.is_none())
            .cloned()
            .collect(),
    };
    if let Some(path) = &args.plot {
        crate::plot::histogram(
            path,
            &format!(
                "Fall recovery: {} of {} knock-downs back up (seed {})",
                report.recovered, report.trials, args.seed
            ),
            "recovery time: FSM fallen → standing, held 1 s (s)",
            &report.times_s,
        )
        .with_context(|| format!("writing {}", path.display()))?;
    }
    if nonfinite > 0 || violations > 0 {
        bail!("{nonfinite} non-finite and {violations} out-of-limit commands reached the motors");
    }
    Ok(report)
}

/// What the trials add up besides themselves.
#[derive(Default)]
struct Tally {
    attempts: u32,
    not_knocked: u64,
    late_falls: u64,
    policies: Vec<String>,
    nonfinite: u64,
    violations: u64,
}

/// One attempt at a trial of `class`: None when a drawn push did not knock the robot down (or
/// it fell too late to be the push's), which is redrawn.
fn next_trial(
    args: &RecoveryOptions,
    recording: Option<&Recording>,
    class: StartClass,
    rng: &mut ChaCha8Rng,
    tally: &mut Tally,
) -> anyhow::Result<Option<Trial>> {
    ensure!(
        tally.attempts < 3 * args.trials,
        "only a third of {} attempts gave a trial: the pushes do not knock the robot down",
        tally.attempts
    );
    tally.attempts += 1;
    let (push_time_s, push, lying) = match class {
        StartClass::KnockDown => (
            rng.random_range(1.0..1.5),
            knock_down_impulse(rng, 0.0),
            None,
        ),
        StartClass::Lying(way) => (0.0, [0.0; 3], Some((way, rng.random::<u64>()))),
    };
    let start = TrialStart {
        push: lying.is_none().then_some((push_time_s, push)),
        lying,
    };
    let (sim, ctl) = run_trial(args, recording, tally.attempts, start)?;
    tally.nonfinite += sim.nonfinite_commands;
    tally.violations += sim.limit_violations;
    if tally.policies.is_empty() {
        tally.policies = ctl.policies.clone();
    }
    let mut switches = Switches::from_report(&ctl);
    if lying.is_some() {
        // The controller judges its first state fresh (as after an outage): a robot lying from
        // the start is fallen from tick 0 without a switch, so the list begins with the rise.
        switches.ticks.insert(0, 0);
    } else if switches.ticks.is_empty() {
        tally.not_knocked += 1;
        return Ok(None);
    }
    let push_tick = (push_time_s * TICKS_PER_S as f64) as u64;
    if lying.is_none() && switches.ticks[0] > push_tick + KNOCK_DOWN_WITHIN_TICKS {
        tally.not_knocked += 1;
        tally.late_falls += 1;
        return Ok(None);
    }
    Ok(Some(Trial {
        start: class.name(),
        push_time_s,
        push_impulse_n_s: push,
        recovery_s: switches
            .recovery_ticks(sim.steps)
            .map(|t| t as f64 / TICKS_PER_S as f64),
        final_tilt_deg: sim.final_tilt_deg,
        final_base_height_m: sim.final_base_height_m,
        posture_switch_ticks: switches.ticks,
    }))
}

/// A trial's progress line.
fn describe(t: &Trial) -> String {
    let how = match t.start {
        "knockdown" => format!(
            "push {:+.1},{:+.1} N·s at {:.2} s",
            t.push_impulse_n_s[0], t.push_impulse_n_s[1], t.push_time_s
        ),
        way => format!("lying {way}"),
    };
    let outcome = t
        .recovery_s
        .map(|s| format!("up in {s:.2} s"))
        .unwrap_or_else(|| {
            format!(
                "not up (tilt {:.0}°, torso {:.2} m)",
                t.final_tilt_deg, t.final_base_height_m
            )
        });
    format!("{how} → {outcome}")
}

/// How a trial begins: a push at a time (from standing), or lying a way (jittered by a seed).
#[derive(Debug, Clone, Copy)]
struct TrialStart {
    push: Option<(f64, [f64; 3])>,
    lying: Option<(Lying, u64)>,
}

/// One knock-down on fresh processes: the sim's and the controller's reports. Both wait out a
/// loaded machine's stalls (a timeout would change the trial, not measure the robot).
fn run_trial(
    args: &RecoveryOptions,
    recording: Option<&Recording>,
    attempt: u32,
    start: TrialStart,
) -> anyhow::Result<(SimReport, ControllerReport)> {
    let h = Harness::new(&format!("eval{attempt}"), args.seed, recording);
    let mut ctl_flags = vec![
        "--rise-tilt-deg".to_string(),
        args.rise_tilt_deg.to_string(),
        "--getup-retry-s".into(),
        args.getup_retry_s.to_string(),
    ];
    ctl_flags.extend(args.get_up.controller_args());
    if let Some(f) = &args.frn {
        ctl_flags.push("--frn".into());
        ctl_flags.push(f.display().to_string());
    }
    if let Some(f) = &args.bskn {
        ctl_flags.push("--bskn".into());
        ctl_flags.push(f.display().to_string());
    }
    let ctl_refs: Vec<&str> = ctl_flags.iter().map(String::as_str).collect();
    let controller = h.controller(Pacing::ExactLockstep, &ctl_refs)?;
    std::thread::sleep(Duration::from_millis(150));
    let push_time_s = start.push.map_or(0.0, |(t, _)| t);
    let seconds = push_time_s + (LIMIT_TICKS + HOLD_TICKS) as f64 / TICKS_PER_S as f64 + 1.5;
    let mut sim_flags = vec!["--effort-scale".to_string(), args.effort_scale.to_string()];
    if let Some((t, push)) = start.push {
        sim_flags.push("--push".into());
        sim_flags.push(format!(
            "{t:.3}:{:.4},{:.4},{:.4}",
            push[0], push[1], push[2]
        ));
    }
    if let Some((way, seed)) = start.lying {
        sim_flags.extend(["--lying".into(), way.name().into(), "--seed".into()]);
        sim_flags.push(seed.to_string());
    }
    sim_flags.extend(args.sim.flags());
    let sim_refs: Vec<&str> = sim_flags.iter().map(String::as_str).collect();
    let sim = h.sim(Pacing::ExactLockstep, seconds, &sim_refs)?;
    let sim_report = h.finish_sim(sim, Duration::from_secs(60))?;
    let ctl_report = h.finish_controller(controller, Duration::from_millis(300))?;
    Ok((sim_report, ctl_report))
}
