//! `tinker match`: a fully autonomous 1v1 match through the real runtime — the simulator process
//! (field, ball, two robots, referee) and two controller processes, each with the whole stack
//! (oscillator, posture FSM, BSKN ↔ FRN with the interpolated switch) — supervised like
//! `tinker run`: a status line per second, Ctrl-C stops all three cleanly.

use std::io::IsTerminal;
use std::process::{Child, ExitStatus, Stdio};
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, bail, ensure};
use serde::Serialize;
use serde_json::Value;
use tinker_controller::app::{DEFAULT_BSKN, DEFAULT_FRN, stop_flag};
use tinker_shared::services::validate_robot_id;
use tinker_shared::transport;

use super::record::Recording;
use super::run::{describe, read_report, spawn, spawn_with_stderr, terminate};
use super::{SimOptions, print_json, required_policy};
use crate::live_view::{Feed, LiveView, follow};
use tinker_shared::services::match_robot_ids;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    #[command(flatten)]
    pub sim: SimOptions,
    /// Simulated seconds of play (the match also ends when a robot scores --goals-to-win).
    #[arg(long, default_value_t = 300.0)]
    pub seconds: f64,
    /// Goals that win the match.
    #[arg(long, default_value_t = 3)]
    pub goals_to_win: u32,
    /// Lockstep: the sim waits for both controllers each step (deterministic, as fast as the
    /// machine allows). Default: real time.
    #[arg(long)]
    pub lockstep: bool,
    /// Seed of the kick-off jitter and the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Base robot id: the robots are <robot>-0 and <robot>-1.
    #[arg(long, default_value = "match")]
    pub robot: String,
    /// Ball-seeking-and-kicking policy of both robots (default: the shipped one).
    #[arg(long)]
    pub bskn: Option<std::path::PathBuf>,
    /// Fall-recovery policy of both robots (default: the shipped one).
    #[arg(long)]
    pub frn: Option<std::path::PathBuf>,
    /// Record both controllers' every tick into this `.tlog` (a stream per robot);
    /// `tinker replay` checks it.
    #[arg(long)]
    pub record: Option<std::path::PathBuf>,
    /// Write a Rerun recording of the match (robots, ball, field and goals; posture, network,
    /// blend, score and latency timelines) to this `.rrd` (needs the `rerun` feature).
    #[arg(long)]
    pub rrd: Option<std::path::PathBuf>,
    /// Both controllers' policy-switch window, ticks (default: the controller's, 20 — what the
    /// BSKN's get-up starts were trained with).
    #[arg(long)]
    pub blend_ticks: Option<u32>,
    /// Both controllers: fallen counts as up again only below this tilt, degrees (default:
    /// the controller's 22°; 25 is the paper's rule alone).
    #[arg(long)]
    pub rise_tilt_deg: Option<f64>,
    /// Both controllers: …and only above this base height, m (default: the controller's 0.22).
    #[arg(long)]
    pub rise_height_m: Option<f64>,
    /// Both controllers: a get-up not done after this long fallen is retried, s (default: the
    /// controller's 5; 0: off, the paper's FRN alone).
    #[arg(long)]
    pub getup_retry_s: Option<f64>,
    /// No status lines.
    #[arg(long)]
    pub quiet: bool,
    /// Print the result as one JSON object.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    /// What `cargo run --release` plays: a real-time match of up to 5 minutes.
    pub fn default_match() -> Self {
        Self {
            sim: SimOptions {
                urdf: None,
                config: None,
            },
            seconds: 300.0,
            goals_to_win: 3,
            lockstep: false,
            seed: 1,
            robot: "match".into(),
            bskn: None,
            frn: None,
            record: None,
            rrd: None,
            blend_ticks: None,
            rise_tilt_deg: None,
            rise_height_m: None,
            getup_retry_s: None,
            quiet: false,
            json: false,
        }
    }
}

/// The match result (the documented shape first, then the details).
#[derive(Serialize)]
struct MatchReport {
    sim_seconds: f64,
    score: Value,
    goals: Value,
    falls: u64,
    recoveries: u64,
    unrecovered_falls: u64,
    real_time_factor: f64,
    /// Falls still going on at the end, younger than the 10 s limit (not judged).
    falls_pending: u64,
    /// States the simulator stepped past without an answer, both robots (0 in lockstep).
    unanswered_states: u64,
    /// Mean recovery time of the recovered falls, s.
    mean_recovery_s: Option<f64>,
    kickoffs: u64,
    /// Per robot: times the referee put it back after it left the field (standing off it).
    robots_put_back: Value,
    seed: u64,
    mode: &'static str,
    policies: Vec<Value>,
    wall_s: f64,
    sim_exit: String,
    controller_exits: Vec<String>,
    leftover_services: Vec<String>,
    /// Per robot: falls, recoveries, recovery times, its controller's counts, and the sim's
    /// link report.
    robots: Value,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    // Refused here with the option's name, not in both controllers.
    tinker_controller::posture::RiseRule::new(
        args.rise_tilt_deg
            .unwrap_or(tinker_controller::posture::RISE_TILT_DEG),
        args.rise_height_m
            .unwrap_or(tinker_controller::posture::FALL_HEIGHT_M),
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", e.option_name()))?;
    if let Some(getup_retry_s) = args.getup_retry_s {
        super::RetryArgs { getup_retry_s }.retry()?;
    }
    ensure!(
        args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 86_400.0,
        "--seconds must be in (0, 86400], got {}",
        args.seconds
    );
    ensure!(args.goals_to_win >= 1, "--goals-to-win must be at least 1");
    validate_robot_id(&args.robot).map_err(anyhow::Error::msg)?;
    let ids = match_robot_ids(&args.robot);
    for id in &ids {
        validate_robot_id(id).map_err(anyhow::Error::msg)?;
    }
    // Both resolved here, not left to the controllers' own defaults, and both required: a match
    // without the FRN would have no fall recovery at all.
    let bskn = required_policy(&args.bskn, DEFAULT_BSKN, "bskn")?;
    let frn = required_policy(&args.frn, DEFAULT_FRN, "frn")?;
    let stop = stop_flag().context("installing the signal handler")?;
    let supervisor = format!("tinker-match-{}", std::process::id());
    transport::cleanup_dead_nodes(&supervisor)?;

    let mut sim_args: Vec<String> = vec![
        "sim".into(),
        "--soccer".into(),
        "--robot".into(),
        args.robot.clone(),
        if args.lockstep {
            "--lockstep"
        } else {
            "--realtime"
        }
        .into(),
        "--seconds".into(),
        args.seconds.to_string(),
        "--goals-to-win".into(),
        args.goals_to_win.to_string(),
        "--seed".into(),
        args.seed.to_string(),
        "--json".into(),
    ];
    // In a terminal the match is drawn (ratatui); otherwise a status line per second.
    let live = !args.quiet && !args.json && std::io::stdout().is_terminal();
    if live {
        sim_args.extend(["--view-every-ms".into(), "200".into()]);
    } else if !args.quiet {
        sim_args.push("--status".into());
    }
    if args.lockstep {
        // Lockstep is for exact replay: wait out a loaded machine's stalls instead of stepping
        // past a late answer (which the default 30 ms would, changing the match).
        sim_args.extend(["--answer-timeout".into(), "1".into()]);
    }
    if let Some(p) = &args.sim.urdf {
        sim_args.extend(["--urdf".into(), p.display().to_string()]);
    }
    if let Some(p) = &args.sim.config {
        sim_args.extend(["--config".into(), p.display().to_string()]);
    }
    let tlog = super::record::tlog_for(&args.record, &args.rrd);
    let recording = tlog.as_ref().map(|(p, _)| Recording::new(p)).transpose()?;
    let controller_args = |id: &str| {
        let mut a: Vec<String> = vec![
            "controller".into(),
            "--robot".into(),
            id.into(),
            "--bskn".into(),
            bskn.display().to_string(),
            "--frn".into(),
            frn.display().to_string(),
            "--json".into(),
        ];
        if let Some(n) = args.blend_ticks {
            a.extend(["--blend-ticks".into(), n.to_string()]);
        }
        if let Some(d) = args.rise_tilt_deg {
            a.extend(["--rise-tilt-deg".into(), d.to_string()]);
        }
        if let Some(m) = args.rise_height_m {
            a.extend(["--rise-height-m".into(), m.to_string()]);
        }
        if let Some(s) = args.getup_retry_s {
            a.extend(["--getup-retry-s".into(), s.to_string()]);
        }
        if args.lockstep {
            // As the simulator's answer timeout: a stall of the machine is not a stale state.
            a.extend([
                "--lockstep".into(),
                "--max-state-age-ms".into(),
                "1000".into(),
            ]);
        }
        if let Some(r) = &recording {
            a.extend(r.flags());
        }
        a
    };

    let started = Instant::now();
    let feed = Arc::new(Mutex::new(Feed::default()));
    let start = |a: &[String]| -> anyhow::Result<Child> {
        if !live {
            return spawn(a);
        }
        let mut child = spawn_with_stderr(a, Stdio::piped())?;
        if let Some(err) = child.stderr.take() {
            follow(err, Arc::clone(&feed));
        }
        Ok(child)
    };
    let mut sim = start(&sim_args)?;
    let mut controllers = Vec::new();
    for id in &ids {
        match start(&controller_args(id)) {
            Ok(c) => controllers.push(c),
            Err(e) => {
                terminate(&sim);
                controllers.iter().for_each(terminate);
                let _ = sim.wait();
                return Err(e);
            }
        }
    }
    let mut exited: Vec<Option<ExitStatus>> = vec![None; controllers.len()];
    let mut view = if live { LiveView::start().ok() } else { None };
    let mut last_frame = Instant::now() - Duration::from_secs(1);
    let sim_status = loop {
        if let Some(st) = sim.try_wait()? {
            break st;
        }
        for (i, c) in controllers.iter_mut().enumerate() {
            if exited[i].is_none()
                && let Some(st) = c.try_wait()?
            {
                eprintln!(
                    "tinker match: controller {} exited ({}) while the simulator runs",
                    ids[i],
                    describe(&st)
                );
                exited[i] = Some(st);
            }
        }
        if let Some(v) = view.as_mut()
            && last_frame.elapsed() >= Duration::from_millis(100)
        {
            last_frame = Instant::now();
            if v.frame(&feed).unwrap_or(false) {
                stop.store(true, Ordering::Relaxed);
            }
        }
        if stop.load(Ordering::Relaxed) {
            terminate(&sim);
            controllers.iter().for_each(terminate);
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    drop(view);
    for (i, c) in controllers.iter().enumerate() {
        if exited[i].is_none() {
            terminate(c);
        }
    }
    let sim_report = read_report(&mut sim);
    let mut policies = Vec::new();
    let mut controller_exits = Vec::new();
    let mut controller_counts = Vec::new();
    for (i, c) in controllers.iter_mut().enumerate() {
        let report = read_report(c);
        policies.push(report.get("policies").cloned().unwrap_or(Value::Null));
        controller_counts.push(serde_json::json!({
            "ticks": report.get("ticks"),
            "rejected_states": report.get("rejected_states"),
            "damping_ticks": report.get("damping_ticks"),
            "posture_switches": report.get("posture_switches"),
            "nonfinite_actions": report.get("nonfinite_actions"),
            "getup_retries": report.get("getup_retries"),
        }));
        let status = match exited[i] {
            Some(s) => s,
            None => c.wait()?,
        };
        controller_exits.push(describe(&status));
    }
    transport::cleanup_dead_nodes(&supervisor)?;
    if let Some(r) = recording {
        r.finish()?;
    }
    let leftover: Vec<String> = ids
        .iter()
        .flat_map(|id| transport::services_of(id))
        .collect();
    let wall_s = started.elapsed().as_secs_f64();
    if sim_report.is_null() {
        bail!(
            "the simulator ended ({}) without a report",
            describe(&sim_status)
        );
    }
    let m = &sim_report["match"];
    if let Some((path, _)) = &tlog {
        // The goals are the referee's, which no controller saw: the recording gets them as an
        // event (the score timeline of the .rrd).
        tinker_controller::tlog::append_event(
            path,
            &serde_json::json!({ "goals": m["goals"], "score": m["score"] }),
        )?;
    }
    super::record::finish_rrd(tlog.clone(), &args.rrd, &args.sim)?;
    let falls = m["falls"].as_array().cloned().unwrap_or_default();
    let sum = |key: &str| falls.iter().filter_map(|f| f[key].as_u64()).sum::<u64>();
    let times: Vec<f64> = falls
        .iter()
        .flat_map(|f| {
            f["recovery_times_s"]
                .as_array()
                .cloned()
                .unwrap_or_default()
        })
        .filter_map(|v| v.as_f64())
        .collect();
    let sim_seconds = m["sim_seconds"].as_f64().unwrap_or(0.0);
    let robots: Vec<Value> = falls
        .iter()
        .zip(sim_report["robots"].as_array().cloned().unwrap_or_default())
        .zip(&controller_counts)
        .map(|((f, link), ctl)| serde_json::json!({ "falls": f, "controller": ctl, "link": link }))
        .collect();
    let report = MatchReport {
        sim_seconds,
        score: m["score"].clone(),
        goals: m["goals"].clone(),
        falls: sum("falls"),
        recoveries: sum("recoveries"),
        unrecovered_falls: sum("unrecovered"),
        real_time_factor: sim_seconds / wall_s.max(1e-9),
        falls_pending: m["falls_pending"].as_u64().unwrap_or(0),
        unanswered_states: sim_report["robots"]
            .as_array()
            .map(|r| {
                r.iter()
                    .filter_map(|l| l["unanswered_states"].as_u64())
                    .sum()
            })
            .unwrap_or(0),
        mean_recovery_s: (!times.is_empty())
            .then(|| times.iter().sum::<f64>() / times.len() as f64),
        kickoffs: m["kickoffs"].as_u64().unwrap_or(0),
        robots_put_back: m["put_back"].clone(),
        seed: args.seed,
        mode: if args.lockstep {
            "lockstep"
        } else {
            "realtime"
        },
        policies,
        wall_s,
        sim_exit: describe(&sim_status),
        controller_exits,
        leftover_services: leftover,
        robots: Value::Array(robots),
    };
    if args.json {
        print_json(&report)?;
    } else {
        println!(
            "match: {:.1} s, score {}, {} falls, {} recovered, {} unrecovered, {} pending; real-time factor {:.2}",
            report.sim_seconds,
            report.score,
            report.falls,
            report.recoveries,
            report.unrecovered_falls,
            report.falls_pending,
            report.real_time_factor
        );
    }
    if !sim_status.success() {
        bail!("the simulator failed ({})", report.sim_exit);
    }
    Ok(())
}
