//! `tinker eval`: the policies measured through the real two-process runtime, the way they will
//! run on the robot — not in the trainer's in-process environment.
//!
//! `eval recovery`: per trial a fresh simulator and controller in lockstep; the robot stands on
//! its standing network — the shipped BSKN on the walk oscillator, as in a match (on open ground
//! it sees no ball and walks in place), or with `--zero-stand` the zero-residual stand — a push
//! drawn from the seed knocks it down, the posture FSM hands over to the FRN, and the trial
//! measures the ticks from the FSM entering fallen to the FSM returning to standing — counted
//! only if the robot then stays standing for 1 s, and failed if that has not happened within
//! 10 s. A push the robot catches is redrawn, and so is one it catches only to fall more than
//! 2 s later on its own (walking in place): that fall is not the knock-down being measured.
//! The stand that takes the robot back matters: the zero stand holds a fixed pose and cannot
//! balance, so a robot handed over still tilting topples again; the BSKN balances.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, bail, ensure};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use serde_json::Value;
use tinker_train::frn::knock_down_impulse;

use super::fault_harness::{Harness, finish, n};
use super::print_json;
use super::record::Recording;
use super::switches::{HOLD_TICKS, LIMIT_TICKS, Switches, TICKS_PER_S};

#[derive(clap::Subcommand, Debug)]
pub enum Eval {
    /// Knock the standing robot down and time the fall-recovery network getting it back up.
    Recovery(RecoveryArgs),
    /// The corner scenario: the ball near each corner, shots and goals counted.
    Corners(super::corners::CornersArgs),
}

#[derive(clap::Args, Debug)]
pub struct RecoveryArgs {
    /// Trials (each one knock-down).
    #[arg(long, default_value_t = 100)]
    trials: u32,
    /// Seed of the pushes (direction, magnitude, time).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Fall-recovery policy. Default: the shipped assets/policies/frn.onnx.
    #[arg(long)]
    frn: Option<PathBuf>,
    /// Standing policy. Default: the shipped assets/policies/bskn.onnx.
    #[arg(long, conflicts_with = "zero_stand")]
    bskn: Option<PathBuf>,
    /// Stand on the zero-residual stand instead of a BSKN (a fixed pose, no balance feedback:
    /// how the FRN was measured before the BSKN shipped).
    #[arg(long)]
    zero_stand: bool,
    #[command(flatten)]
    rise: super::RiseArgs,
    #[command(flatten)]
    retry: super::RetryArgs,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Write a histogram of the recovery times (PNG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Record every trial's controller into this `.tlog` (a stream per attempt, including
    /// pushes that did not knock the robot down); `tinker replay` checks it.
    #[arg(long)]
    record: Option<PathBuf>,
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

#[derive(Debug, Serialize)]
struct Report {
    trials: usize,
    recovered: usize,
    success_rate: f64,
    mean_s: Option<f64>,
    p50_s: Option<f64>,
    p90_s: Option<f64>,
    max_s: Option<f64>,
    times_s: Vec<f64>,
    seed: u64,
    /// Drawn pushes that did not knock the robot down (redrawn; not trials).
    pushes_not_knocking_down: u64,
    /// Of those, pushes the robot caught but fell later than 2 s after, on its own (redrawn).
    falls_long_after_push: u64,
    policies: Vec<String>,
    nonfinite_commands: u64,
    limit_violations: u64,
    failures: Vec<Trial>,
}

pub fn run(cmd: Eval) -> anyhow::Result<()> {
    match cmd {
        Eval::Recovery(args) => recovery(args),
        Eval::Corners(args) => super::corners::run(args),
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
    let shipped = super::default_asset(shipped);
    if shipped.exists() {
        return Ok(Some(shipped));
    }
    eprintln!("warning: no {name} found: its slot runs the zero residual");
    Ok(None)
}

fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    Some(sorted[rank - 1])
}

fn recovery(args: RecoveryArgs) -> anyhow::Result<()> {
    ensure!(
        (1..=10_000).contains(&args.trials),
        "--trials must be in 1..=10000"
    );
    args.rise.rule()?; // refused here, not in every trial's controller
    args.retry.retry()?;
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
        nonfinite += n(&sim, &["nonfinite_commands"]);
        violations += n(&sim, &["limit_violations"]);
        if policies.is_empty()
            && let Some(p) = ctl["policies"].as_array()
        {
            policies = p
                .iter()
                .filter_map(|v| v.as_str().map(String::from))
                .collect();
        }
        let switches = Switches::from_report(&ctl)
            .context("the controller report has no posture_switch_ticks")?;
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
        let last_tick = n(&sim, &["steps"]);
        let trial = Trial {
            push_time_s,
            push_impulse_n_s: push,
            recovery_s: switches
                .recovery_ticks(last_tick)
                .map(|t| t as f64 / TICKS_PER_S as f64),
            final_tilt_deg: sim["final_tilt_deg"].as_f64().unwrap_or(f64::NAN),
            final_base_height_m: sim["final_base_height_m"].as_f64().unwrap_or(f64::NAN),
            posture_switch_ticks: switches.ticks,
        };
        if !args.json {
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
    let report = Report {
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
    if args.json {
        print_json(&report)?;
    } else {
        println!(
            "{} of {} recovered ({:.0} %), mean {} s, p50 {} s, p90 {} s, max {} s; policies {:?}; {} pushes redrawn ({} of them falls > 2 s after the push)",
            report.recovered,
            report.trials,
            100.0 * report.success_rate,
            fmt(report.mean_s),
            fmt(report.p50_s),
            fmt(report.p90_s),
            fmt(report.max_s),
            report.policies,
            report.pushes_not_knocking_down,
            report.falls_long_after_push
        );
    }
    if nonfinite > 0 || violations > 0 {
        bail!("{nonfinite} non-finite and {violations} out-of-limit commands reached the motors");
    }
    Ok(())
}

fn fmt(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into())
}

/// One knock-down on fresh processes: the sim's and the controller's reports.
fn run_trial(
    args: &RecoveryArgs,
    recording: Option<&Recording>,
    attempt: u32,
    push_time_s: f64,
    push: [f64; 3],
) -> anyhow::Result<(Value, Value)> {
    let h = Harness::new(&format!("eval{attempt}"), args.seed, recording);
    let mut ctl_flags = vec![
        "--lockstep".to_string(),
        "--rise-tilt-deg".into(),
        args.rise.rise_tilt_deg.to_string(),
        "--getup-retry-s".into(),
        args.retry.getup_retry_s.to_string(),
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
    let controller = h.controller(&ctl_refs)?;
    std::thread::sleep(Duration::from_millis(150));
    let seconds = push_time_s + (LIMIT_TICKS + HOLD_TICKS) as f64 / TICKS_PER_S as f64 + 1.5;
    let push_flag = format!(
        "{push_time_s:.3}:{:.4},{:.4},{:.4}",
        push[0], push[1], push[2]
    );
    let sim = h.sim("--lockstep", seconds, &["--push", &push_flag])?;
    let sim_report = finish(sim, Duration::from_secs(60))?;
    let ctl_report = finish(controller, Duration::from_millis(300))?;
    ensure!(!sim_report.is_null(), "the simulator produced no report");
    ensure!(!ctl_report.is_null(), "the controller produced no report");
    Ok((sim_report, ctl_report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let v = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];
        assert_eq!(percentile(&v, 0.5), Some(0.5));
        assert_eq!(percentile(&v, 0.9), Some(0.9));
        assert_eq!(percentile(&[], 0.5), None);
    }
}
