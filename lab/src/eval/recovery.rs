//! `tinker eval recovery`: the FRN measured through the real two-process runtime, the way it
//! will run on the robot — not in the trainer's in-process environment. Per trial a fresh simulator and controller in lockstep; the robot stands on
//! its standing network — the shipped BSKN on the walk oscillator, as in a match (on open ground
//! it sees no ball and walks in place), or with `--zero-stand` the zero-residual stand — a push
//! drawn from the seed knocks it down, the posture FSM hands over to the FRN, and the trial
//! measures the ticks from the FSM entering fallen to the FSM returning to standing — counted
//! only if the robot then stays standing for 1 s, and failed if that has not happened within
//! 10 s. A push the robot catches is redrawn, and so is one it catches only to fall more than
//! 2 s later on its own (walking in place): that fall is not the knock-down being measured.
//! The stand that takes the robot back matters: the zero stand holds a fixed pose and cannot
//! balance, so a robot handed over still tilting topples again; the BSKN balances.

use std::fmt;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, bail, ensure};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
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
    /// Trials (each one knock-down).
    pub trials: u32,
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
    /// A line per trial on stderr.
    pub progress: bool,
    /// Write a histogram of the recovery times (PNG).
    pub plot: Option<PathBuf>,
    /// Record every trial's controller into this `.tlog`.
    pub record: Option<PathBuf>,
}

/// A fall this long after the push is not the push's: the walking robot caught the push and
/// fell later on its own — and the trial, sized for a fall at the push, would end before such a
/// fall could be judged. Redrawn like a push that did not knock it down, and counted.
const KNOCK_DOWN_WITHIN_TICKS: u64 = 2 * TICKS_PER_S;

/// What one trial measured.
#[derive(Debug, Clone, Serialize)]
pub struct Trial {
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
    pub seed: u64,
    /// Drawn pushes that did not knock the robot down (redrawn; not trials).
    pub pushes_not_knocking_down: u64,
    /// Of those, pushes the robot caught but fell later than 2 s after, on its own (redrawn).
    pub falls_long_after_push: u64,
    pub policies: Vec<String>,
    pub nonfinite_commands: u64,
    pub limit_violations: u64,
    pub failures: Vec<Trial>,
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
        )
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
    if let Some(f) = given {
        ensure!(f.exists(), "no policy at {}", f.display());
        return Ok(Some(f.clone()));
    }
    let shipped = default_asset(shipped);
    if shipped.exists() {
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
    let mut args = args;
    args.frn = policy_or_shipped(&args.frn, tinker_controller::app::DEFAULT_FRN, "FRN")?;
    if !args.zero_stand {
        args.bskn = policy_or_shipped(&args.bskn, tinker_controller::app::DEFAULT_BSKN, "BSKN")?;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut trials = Vec::new();
    let mut not_knocked = 0u64;
    let mut late_falls = 0u64;
    let mut policies = Vec::new();
    let (mut nonfinite, mut violations) = (0u64, 0u64);
    let mut attempt = 0u32;
    let recording = args.record.as_deref().map(Recording::new).transpose()?;
    while trials.len() < args.trials as usize {
        ensure!(
            attempt < 3 * args.trials,
            "only {} of {attempt} pushes knocked the robot down",
            trials.len()
        );
        attempt += 1;
        let push_time_s = rng.random_range(1.0..1.5);
        let push = knock_down_impulse(&mut rng, 0.0);
        let (sim, ctl) = run_trial(&args, recording.as_ref(), attempt, push_time_s, push)?;
        nonfinite += sim.nonfinite_commands;
        violations += sim.limit_violations;
        if policies.is_empty() {
            policies = ctl.policies.clone();
        }
        let switches = Switches::from_report(&ctl);
        if switches.ticks.is_empty() {
            not_knocked += 1;
            continue;
        }
        let push_tick = (push_time_s * TICKS_PER_S as f64) as u64;
        if switches.ticks[0] > push_tick + KNOCK_DOWN_WITHIN_TICKS {
            not_knocked += 1;
            late_falls += 1;
            continue;
        }
        let last_tick = sim.steps;
        let trial = Trial {
            push_time_s,
            push_impulse_n_s: push,
            recovery_s: switches
                .recovery_ticks(last_tick)
                .map(|t| t as f64 / TICKS_PER_S as f64),
            final_tilt_deg: sim.final_tilt_deg,
            final_base_height_m: sim.final_base_height_m,
            posture_switch_ticks: switches.ticks,
        };
        if args.progress {
            eprintln!(
                "trial {:>3}: push {:+.1},{:+.1} N·s at {:.2} s → {}",
                trials.len() + 1,
                push[0],
                push[1],
                push_time_s,
                trial
                    .recovery_s
                    .map(|s| format!("up in {s:.2} s"))
                    .unwrap_or_else(|| format!(
                        "not up (tilt {:.0}°, torso {:.2} m)",
                        trial.final_tilt_deg, trial.final_base_height_m
                    ))
            );
        }
        trials.push(trial);
    }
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
        seed: args.seed,
        pushes_not_knocking_down: not_knocked,
        falls_long_after_push: late_falls,
        policies,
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

/// One knock-down on fresh processes: the sim's and the controller's reports. Both wait out a
/// loaded machine's stalls (a timeout would change the trial, not measure the robot).
fn run_trial(
    args: &RecoveryOptions,
    recording: Option<&Recording>,
    attempt: u32,
    push_time_s: f64,
    push: [f64; 3],
) -> anyhow::Result<(SimReport, ControllerReport)> {
    let h = Harness::new(&format!("eval{attempt}"), args.seed, recording);
    let mut ctl_flags = vec![
        "--rise-tilt-deg".to_string(),
        args.rise_tilt_deg.to_string(),
        "--getup-retry-s".into(),
        args.getup_retry_s.to_string(),
    ];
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
    let seconds = push_time_s + (LIMIT_TICKS + HOLD_TICKS) as f64 / TICKS_PER_S as f64 + 1.5;
    let push_flag = format!(
        "{push_time_s:.3}:{:.4},{:.4},{:.4}",
        push[0], push[1], push[2]
    );
    let mut sim_flags = vec!["--push".to_string(), push_flag];
    sim_flags.extend(args.sim.flags());
    let sim_refs: Vec<&str> = sim_flags.iter().map(String::as_str).collect();
    let sim = h.sim(Pacing::ExactLockstep, seconds, &sim_refs)?;
    let sim_report = h.finish_sim(sim, Duration::from_secs(60))?;
    let ctl_report = h.finish_controller(controller, Duration::from_millis(300))?;
    Ok((sim_report, ctl_report))
}
