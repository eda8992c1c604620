//! `tinker match`: a fully autonomous 1v1 match through the real runtime — the simulator process
//! (field, ball, two robots, referee) and two controller processes, each with the whole stack
//! (oscillator, posture FSM, BSKN ↔ FRN with the interpolated switch) — supervised like
//! `tinker run`: a status line per second (or the live view in a terminal), Ctrl-C stops all
//! three cleanly.

use std::fmt;
use std::path::PathBuf;
use std::process::{Child, ExitStatus, Stdio};
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, ensure};
use serde::Serialize;
use tinker_controller::app::{DEFAULT_BSKN, DEFAULT_FRN, Lateness, stop_flag};
use tinker_controller::getup::GetUp;
use tinker_controller::plan::PlanConfig;
use tinker_shared::services::{match_robot_ids, validate_robot_id};
use tinker_shared::transport;
use tinker_sim::soccer::falls::FallTracker;
use tinker_sim::soccer::referee::Goal;

use crate::SimFiles;
use crate::live_view::{Feed, LiveView, follow};
use crate::load::CpuLoad;
use crate::options::{check_seconds, getup_retry, required_policy, rise_rule};
use crate::record::{Recording, finish_rrd, tlog_for};
use crate::supervisor::{
    Argv, ChildFailed, ControllerReport, Pacing, SimReport, SoccerReport, describe, read_report,
    terminate,
};

/// What match to play.
#[derive(Debug, Clone, PartialEq)]
pub struct MatchOptions {
    pub sim: SimFiles,
    /// Simulated seconds of play (the match also ends at `goals_to_win`).
    pub seconds: f64,
    pub goals_to_win: u32,
    /// Lockstep: deterministic, as fast as the machine allows. Else real time.
    pub lockstep: bool,
    /// Seed of the kick-off jitter and the sensor noise.
    pub seed: u64,
    /// Base robot id: the robots are <robot>-0 and <robot>-1.
    pub robot: String,
    /// Both robots' policies (None: the shipped ones).
    pub bskn: Option<PathBuf>,
    pub frn: Option<PathBuf>,
    /// Record both controllers' every tick into this `.tlog`.
    pub record: Option<PathBuf>,
    /// Write a Rerun recording of the match to this `.rrd` (the `rerun` feature).
    pub rrd: Option<PathBuf>,
    /// Both controllers' switch window, rise rule and get-up retry (None: the controller's).
    pub blend_ticks: Option<u32>,
    pub rise_tilt_deg: Option<f64>,
    pub rise_height_m: Option<f64>,
    pub getup_retry_s: Option<f64>,
    /// How both controllers run their FRN: what it was trained with.
    pub get_up: GetUp,
    /// Both controllers show their BSKN the real ball, not the planned approach.
    pub no_plan: bool,
    /// Both controllers contest every ball (`plan::GiveWay` off).
    pub no_give_way: bool,
    /// No status lines.
    pub quiet: bool,
    /// Draw the match in the terminal (ratatui) instead of status lines.
    pub live_view: bool,
    /// Stop the match (as Ctrl-C does) after this many wall-clock seconds.
    pub wall_limit_s: Option<f64>,
    /// Run a CPU-load generator (one busy thread per core) for the whole match.
    pub load: bool,
}

impl Default for MatchOptions {
    /// What `cargo run --release` plays: a real-time match of up to 5 minutes.
    fn default() -> Self {
        Self {
            sim: SimFiles::default(),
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
            get_up: GetUp::SHIPPED,
            no_plan: false,
            no_give_way: false,
            quiet: false,
            live_view: false,
            wall_limit_s: None,
            load: false,
        }
    }
}

/// One robot's controller, counted.
#[derive(Debug, Clone, Serialize)]
pub struct ControllerCounts {
    pub ticks: u64,
    pub rejected_states: u64,
    pub damping_ticks: u64,
    pub posture_switches: u64,
    pub nonfinite_actions: u64,
    pub getup_retries: u64,
    pub missed_ticks: u64,
    /// Real time only.
    pub wake_lateness_us: Option<Lateness>,
}

impl From<&ControllerReport> for ControllerCounts {
    fn from(c: &ControllerReport) -> Self {
        Self {
            ticks: c.ticks,
            rejected_states: c.rejected_states,
            damping_ticks: c.damping_ticks,
            posture_switches: c.posture_switches,
            nonfinite_actions: c.nonfinite_actions,
            getup_retries: c.getup_retries,
            missed_ticks: c.missed_ticks,
            wake_lateness_us: c.wake_lateness_us,
        }
    }
}

/// One robot in the match: its falls, its controller (None: it left no report), its link.
#[derive(Debug, Clone, Serialize)]
pub struct RobotInMatch {
    pub falls: FallTracker,
    pub controller: Option<ControllerCounts>,
    pub link: SimReport,
}

/// The match result (the documented shape first, then the details).
#[derive(Debug, Clone, Serialize)]
pub struct MatchReport {
    pub sim_seconds: f64,
    pub score: [u32; 2],
    pub goals: Vec<Goal>,
    /// Goals the defending robot touched last (`Goal::own_goal`).
    pub own_goals: u64,
    pub falls: u64,
    pub recoveries: u64,
    pub unrecovered_falls: u64,
    pub real_time_factor: f64,
    /// Falls still going on at the end, younger than the 10 s limit (not judged).
    pub falls_pending: u64,
    /// States the simulator stepped past without an answer, both robots (0 in lockstep).
    pub unanswered_states: u64,
    /// Mean recovery time of the recovered falls, s.
    pub mean_recovery_s: Option<f64>,
    pub kickoffs: u64,
    /// Per robot: times the referee put it back after it left the field (standing off it).
    pub robots_put_back: Vec<u32>,
    pub seed: u64,
    pub mode: &'static str,
    /// Per robot: the policy in each slot and how it runs (None: no controller report).
    pub policies: Vec<Option<Vec<String>>>,
    pub wall_s: f64,
    pub sim_exit: String,
    pub controller_exits: Vec<String>,
    /// The first child that died unexpectedly or left no report: the match failed.
    pub failure: Option<ChildFailed>,
    pub leftover_services: Vec<String>,
    pub robots: Vec<RobotInMatch>,
}

impl fmt::Display for MatchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "match: {:.1} s, score {:?}, {} falls, {} recovered, {} unrecovered, {} pending; real-time factor {:.2}",
            self.sim_seconds,
            self.score,
            self.falls,
            self.recoveries,
            self.unrecovered_falls,
            self.falls_pending,
            self.real_time_factor
        )?;
        for (i, r) in self.robots.iter().enumerate() {
            if let Some(c) = &r.controller
                && let Some(l) = &c.wake_lateness_us
            {
                write!(
                    f,
                    "; controller {i}: {} missed ticks, wake-up lateness p99 {:.0} µs, p99.9 {:.0} µs",
                    c.missed_ticks, l.p99, l.p999
                )?;
            }
        }
        Ok(())
    }
}

/// Plays the match and reports; an error if the options are refused or the simulator left no
/// report (a report whose `sim_exit` is not "ok" is a failed match the caller should say so of).
pub fn run(args: MatchOptions) -> anyhow::Result<MatchReport> {
    // Refused here with the option's name, not in both controllers.
    rise_rule(
        args.rise_tilt_deg
            .unwrap_or(tinker_controller::posture::RISE_TILT_DEG),
        args.rise_height_m
            .unwrap_or(tinker_controller::posture::FALL_HEIGHT_M),
    )?;
    if let Some(s) = args.getup_retry_s {
        getup_retry(s)?;
    }
    check_seconds(args.seconds)?;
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

    let pacing = if args.lockstep {
        Pacing::ExactLockstep
    } else {
        Pacing::Realtime
    };
    let live = !args.quiet && args.live_view;
    let mut sim_argv = Argv::sim(&args.robot, pacing, args.seconds)
        .flag("--soccer")
        .opt("--goals-to-win", args.goals_to_win)
        .opt("--seed", args.seed)
        .args(args.sim.flags());
    if live {
        sim_argv = sim_argv.opt("--view-every-ms", 200);
    } else if !args.quiet {
        sim_argv = sim_argv.flag("--status");
    }
    let tlog = tlog_for(&args.record, &args.rrd);
    let recording = tlog.as_ref().map(|(p, _)| Recording::new(p)).transpose()?;
    let controller_argv = |id: &str| {
        Argv::controller(id, pacing)
            .opt("--bskn", bskn.display())
            .opt("--frn", frn.display())
            .opt_some("--blend-ticks", args.blend_ticks)
            .opt_some("--rise-tilt-deg", args.rise_tilt_deg)
            .opt_some("--rise-height-m", args.rise_height_m)
            .opt_some("--getup-retry-s", args.getup_retry_s)
            .args(args.get_up.controller_args())
            .flag_if("--no-plan", args.no_plan)
            .flag_if("--no-give-way", args.no_give_way)
            .args(
                recording
                    .as_ref()
                    .map(Recording::flags)
                    .into_iter()
                    .flatten(),
            )
    };

    let load = args.load.then(CpuLoad::start);
    let started = Instant::now();
    let feed = Arc::new(Mutex::new(Feed::default()));
    let start = |argv: &Argv| -> anyhow::Result<Child> {
        if !live {
            return argv.start(Stdio::inherit());
        }
        let mut child = argv.start(Stdio::piped())?;
        if let Some(err) = child.stderr.take() {
            follow(err, Arc::clone(&feed));
        }
        Ok(child)
    };
    let mut sim = start(&sim_argv)?;
    let mut controllers = Vec::new();
    for id in &ids {
        match start(&controller_argv(id)) {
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
    let plan = (!args.no_plan).then(|| {
        let default = PlanConfig::default();
        PlanConfig {
            give_way: default.give_way.filter(|_| !args.no_give_way),
            ..default
        }
    });
    let mut view = if live {
        LiveView::start(plan).ok()
    } else {
        None
    };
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
        if stop.load(Ordering::Relaxed) || crate::run::past(started, args.wall_limit_s) {
            terminate(&sim);
            controllers.iter().for_each(terminate);
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    drop(view);
    drop(load);
    for (i, c) in controllers.iter().enumerate() {
        if exited[i].is_none() {
            terminate(c);
        }
    }
    let sim_report: Option<SoccerReport> = read_report(&mut sim, "simulator")?;
    let mut controller_reports: Vec<Option<ControllerReport>> = Vec::new();
    let mut controller_exits = Vec::new();
    let mut failure =
        (!sim_status.success()).then(|| ChildFailed::ended("simulator", &sim_status, None));
    for (i, c) in controllers.iter_mut().enumerate() {
        let report: Option<ControllerReport> = read_report(c, "controller")?;
        let status = match exited[i] {
            Some(s) => s,
            None => c.wait()?,
        };
        if failure.is_none() && (report.is_none() || !status.success()) {
            let which = format!("controller {}", ids[i]);
            failure = Some(ChildFailed::ended(&which, &status, None));
        }
        controller_reports.push(report);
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
    let Some(SoccerReport {
        result: m,
        robots: links,
    }) = sim_report
    else {
        return Err(ChildFailed::ended("simulator", &sim_status, None).into());
    };
    if let Some((path, _)) = &tlog {
        // The goals are the referee's, which no controller saw: the recording gets them as an
        // event (the score timeline of the .rrd).
        tinker_controller::tlog::append_event(
            path,
            &serde_json::json!({ "goals": m.goals, "score": m.score }),
        )?;
    }
    finish_rrd(tlog.clone(), &args.rrd, &args.sim)?;
    let sum = |pick: fn(&FallTracker) -> u32| m.falls.iter().map(|f| u64::from(pick(f))).sum();
    let times: Vec<f64> = m
        .falls
        .iter()
        .flat_map(|f| f.recovery_times_s.iter().copied())
        .collect();
    let robots: Vec<RobotInMatch> = m
        .falls
        .iter()
        .zip(&links)
        .zip(&controller_reports)
        .map(|((falls, link), ctl)| RobotInMatch {
            falls: falls.clone(),
            controller: ctl.as_ref().map(ControllerCounts::from),
            link: link.clone(),
        })
        .collect();
    Ok(MatchReport {
        sim_seconds: m.sim_seconds,
        score: m.score,
        goals: m.goals.clone(),
        own_goals: m.goals.iter().filter(|g| g.own_goal).count() as u64,
        falls: sum(|f| f.falls),
        recoveries: sum(|f| f.recoveries),
        unrecovered_falls: sum(|f| f.unrecovered),
        real_time_factor: m.sim_seconds / wall_s.max(1e-9),
        falls_pending: u64::from(m.falls_pending),
        unanswered_states: links.iter().map(|l| l.unanswered_states).sum(),
        mean_recovery_s: (!times.is_empty())
            .then(|| times.iter().sum::<f64>() / times.len() as f64),
        kickoffs: u64::from(m.kickoffs),
        robots_put_back: m.put_back.clone(),
        seed: args.seed,
        mode: pacing.mode(),
        policies: controller_reports
            .iter()
            .map(|c| c.as_ref().map(|c| c.policies.clone()))
            .collect(),
        wall_s,
        sim_exit: describe(&sim_status),
        controller_exits,
        failure,
        leftover_services: leftover,
        robots,
    })
}
