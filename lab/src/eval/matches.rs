//! `tinker eval matches`: many lockstep matches on consecutive seeds, two at a time on the two
//! cores, and what they add up to — the play figures the soccer targets are stated in.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU32, Ordering};

use anyhow::{Context, bail, ensure};
use serde::Serialize;
use tinker_controller::app::{DEFAULT_BSKN, DEFAULT_FRN, stop_flag};
use tinker_controller::getup::{GetUp, GetUpReach};
use tinker_sim::soccer::field::FieldSpec;

use crate::SimFiles;
use crate::eval::own_goals::OwnGoalKinds;
use crate::options::required_policy;
use crate::soccer_match::{self, MatchOptions, MatchReport};

/// Which matches to play.
#[derive(Debug, Clone, PartialEq)]
pub struct MatchesOptions {
    pub sim: SimFiles,
    /// Matches, on seeds `seed` … `seed + matches − 1`.
    pub matches: u32,
    /// Simulated seconds per match (a match also ends at its goals to win).
    pub seconds: f64,
    pub seed: u64,
    /// Matches played at once.
    pub parallel: u32,
    /// Both controllers show their BSKN the real ball, not the planned approach.
    pub no_plan: bool,
    /// Both controllers contest every ball (`plan::GiveWay` off).
    pub no_give_way: bool,
    /// Both robots' networks (None: the shipped ones).
    pub bskn: Option<PathBuf>,
    pub frn: Option<PathBuf>,
    /// How both controllers run their FRN: what it was trained with.
    pub get_up: GetUp,
    /// A line per match on stderr.
    pub progress: bool,
}

/// One match, as the aggregate counts it.
#[derive(Debug, Clone, Serialize)]
pub struct MatchLine {
    pub seed: u64,
    pub minutes: f64,
    pub score: [u32; 2],
    pub goals: u64,
    pub own_goals: u64,
    pub own_goal_kinds: OwnGoalKinds,
    pub falls: u64,
    pub unrecovered_falls: u64,
    pub mean_recovery_s: Option<f64>,
    pub sim_exit: String,
}

/// What the matches add up to.
#[derive(Debug, Clone, Serialize)]
pub struct MatchesReport {
    pub matches: usize,
    pub minutes: f64,
    pub goals: u64,
    pub goals_per_min: f64,
    /// As each match counts them: a re-fall before the robot has held 1 s is the same fall.
    pub falls: u64,
    /// falls ÷ 2 robots ÷ minutes.
    pub falls_per_robot_min: f64,
    pub unrecovered_falls: u64,
    pub matches_with_unrecovered: usize,
    pub own_goals: u64,
    /// The own goals by how the defender's last touch came about (`eval::own_goals`).
    pub own_goal_kinds: OwnGoalKinds,
    /// Over every recovered fall of every match, s.
    pub mean_recovery_s: Option<f64>,
    pub seed: u64,
    pub plan: bool,
    /// A robot gave way to an opponent at the ball first (`plan::GiveWay`).
    pub give_way: bool,
    pub config: Option<String>,
    /// The networks both robots played with.
    pub bskn: String,
    pub frn: String,
    /// The settle after a get-up both controllers ran with, ticks.
    pub settle_ticks: u32,
    /// The action low-pass α on the FRN's ticks both controllers ran with.
    pub getup_filter: f64,
    /// The reach of the FRN's residual both controllers ran with.
    pub getup_reach: GetUpReach,
    /// The joints' damping on the FRN's ticks both controllers ran with, N·m·s/rad.
    pub getup_kd: f64,
    pub per_match: Vec<MatchLine>,
}

impl fmt::Display for MatchesReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} matches, {:.1} min: {} goals ({:.2}/min, {} own: {} by a defender down, {} deflected, {} walked in), {} falls ({:.2} per robot-min), {} unrecovered in {} matches, mean recovery {}",
            self.matches,
            self.minutes,
            self.goals,
            self.goals_per_min,
            self.own_goals,
            self.own_goal_kinds.defender_down,
            self.own_goal_kinds.deflected,
            self.own_goal_kinds.walked_in,
            self.falls,
            self.falls_per_robot_min,
            self.unrecovered_falls,
            self.matches_with_unrecovered,
            self.mean_recovery_s
                .map_or("-".into(), |s| format!("{s:.2} s"))
        )
    }
}

/// Plays the matches and adds them up; an error if a match could not be played or its
/// simulator failed.
pub fn run(args: MatchesOptions) -> anyhow::Result<MatchesReport> {
    ensure!(
        (1..=10_000).contains(&args.matches),
        "--matches must be in 1..=10000"
    );
    ensure!(
        (1..=16).contains(&args.parallel),
        "--parallel must be in 1..=16"
    );
    // A bad file is refused once, here, not by every match's simulator.
    args.sim.load_config()?;
    args.sim.load_model()?;
    let bskn = required_policy(&args.bskn, DEFAULT_BSKN, "bskn")?;
    let frn = required_policy(&args.frn, DEFAULT_FRN, "frn")?;
    // Ctrl-C / SIGTERM stops the matches under way (each stops its processes) and starts no
    // more; the run then ends with an error, not a partial aggregate.
    let stop = stop_flag().context("installing the signal handler")?;
    let next = AtomicU32::new(0);
    let played: Mutex<Vec<(u64, anyhow::Result<MatchReport>)>> = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..args.parallel.min(args.matches) {
            scope.spawn(|| {
                loop {
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= args.matches {
                        break;
                    }
                    let seed = args.seed + u64::from(i);
                    let report = soccer_match::run(MatchOptions {
                        sim: args.sim.clone(),
                        seconds: args.seconds,
                        lockstep: true,
                        seed,
                        robot: format!("em{}-{seed}", std::process::id()),
                        no_plan: args.no_plan,
                        no_give_way: args.no_give_way,
                        bskn: Some(bskn.clone()),
                        frn: Some(frn.clone()),
                        get_up: args.get_up,
                        quiet: true,
                        ..MatchOptions::default()
                    });
                    if args.progress {
                        match &report {
                            Ok(r) => eprintln!("match seed {seed}: {r}"),
                            Err(e) => eprintln!("match seed {seed}: {e:#}"),
                        }
                    }
                    played
                        .lock()
                        .expect("no panic holds it")
                        .push((seed, report));
                }
            });
        }
    });
    let mut played = played.into_inner().expect("no panic held it");
    if stop.load(Ordering::Relaxed) {
        bail!(
            "stopped by a signal after {} of {} matches",
            played.len(),
            args.matches
        );
    }
    played.sort_by_key(|(seed, _)| *seed);
    let mut reports = Vec::with_capacity(played.len());
    for (seed, r) in played {
        let r = r.map_err(|e| e.context(format!("match seed {seed}")))?;
        if let Some(failure) = r.failure.clone() {
            return Err(anyhow::Error::new(failure).context(format!("match seed {seed}")));
        }
        reports.push(r);
    }
    Ok(aggregate(&args, [&bskn, &frn], &reports))
}

/// `networks`: the BSKN and FRN files both robots played with.
fn aggregate(
    args: &MatchesOptions,
    networks: [&Path; 2],
    reports: &[MatchReport],
) -> MatchesReport {
    let per_match: Vec<MatchLine> = reports
        .iter()
        .map(|r| MatchLine {
            seed: r.seed,
            minutes: r.sim_seconds / 60.0,
            score: r.score,
            goals: r.goals.len() as u64,
            own_goals: r.own_goals,
            own_goal_kinds: OwnGoalKinds::of(&r.goals, &FieldSpec::default()),
            falls: r.falls,
            unrecovered_falls: r.unrecovered_falls,
            mean_recovery_s: r.mean_recovery_s,
            sim_exit: r.sim_exit.clone(),
        })
        .collect();
    let minutes: f64 = per_match.iter().map(|m| m.minutes).sum();
    let goals: u64 = per_match.iter().map(|m| m.goals).sum();
    let falls: u64 = per_match.iter().map(|m| m.falls).sum();
    let times: Vec<f64> = reports
        .iter()
        .flat_map(|r| r.robots.iter())
        .flat_map(|robot| robot.falls.recovery_times_s.iter().copied())
        .collect();
    let per_min = |n: f64| if minutes > 0.0 { n / minutes } else { 0.0 };
    MatchesReport {
        matches: per_match.len(),
        minutes,
        goals,
        goals_per_min: per_min(goals as f64),
        falls,
        falls_per_robot_min: per_min(falls as f64 / 2.0),
        unrecovered_falls: per_match.iter().map(|m| m.unrecovered_falls).sum(),
        matches_with_unrecovered: per_match.iter().filter(|m| m.unrecovered_falls > 0).count(),
        own_goals: per_match.iter().map(|m| m.own_goals).sum(),
        own_goal_kinds: per_match
            .iter()
            .fold(OwnGoalKinds::default(), |sum, m| sum.plus(m.own_goal_kinds)),
        mean_recovery_s: (!times.is_empty())
            .then(|| times.iter().sum::<f64>() / times.len() as f64),
        seed: args.seed,
        plan: !args.no_plan,
        give_way: !args.no_plan && !args.no_give_way,
        config: args.sim.config.as_ref().map(|p| p.display().to_string()),
        bskn: networks[0].display().to_string(),
        frn: networks[1].display().to_string(),
        settle_ticks: args.get_up.settle_ticks,
        getup_filter: args.get_up.action_filter,
        getup_reach: args.get_up.reach,
        getup_kd: args.get_up.damping,
        per_match,
    }
}
