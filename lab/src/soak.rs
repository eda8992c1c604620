//! `tinker soak`: one robot, or a match with no goal limit, for a number of wall-clock minutes,
//! sampling every child process's memory and open files and the iceoryx2 files on the machine,
//! so that a leak shows as growth between the one-minute sample and the end.

use std::fmt;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::ensure;
use serde::Serialize;
use tinker_shared::transport::{self, IpcFiles};

use crate::SimFiles;
use crate::run::{self, RunOptions};
use crate::soccer_match::{self, MatchOptions};
use crate::supervisor::ChildFailed;

/// The longest play a soak asks the simulator for; the wall-clock limit ends it first.
const SOAK_SIM_SECONDS: f64 = crate::options::MAX_SECONDS;
/// Allowed growth of a process's resident memory from the one-minute sample to the end.
pub const RSS_GROWTH_LIMIT_KB: u64 = 1024;

/// What to soak.
#[derive(Debug, Clone, PartialEq)]
pub struct SoakOptions {
    pub sim: SimFiles,
    /// Wall-clock minutes.
    pub minutes: f64,
    /// Lockstep (as fast as the machine allows) or real time.
    pub lockstep: bool,
    /// A match of two robots with no goal limit, instead of one robot.
    pub play_match: bool,
    /// Wall seconds between samples.
    pub sample_every_s: f64,
    /// Robot id (a match: the base id).
    pub robot: String,
}

impl Default for SoakOptions {
    fn default() -> Self {
        Self {
            sim: SimFiles::default(),
            minutes: 60.0,
            lockstep: false,
            play_match: false,
            sample_every_s: 10.0,
            robot: format!("soak{}", std::process::id()),
        }
    }
}

/// One child process at one sample.
#[derive(Debug, Clone, Serialize)]
pub struct ProcessSample {
    /// "sim" or "controller <robot>".
    pub role: String,
    pub pid: u32,
    pub rss_kb: u64,
    pub fds: u64,
}

/// Everything sampled at one moment.
#[derive(Debug, Clone, Serialize)]
pub struct Sample {
    pub wall_s: f64,
    pub processes: Vec<ProcessSample>,
    /// iceoryx2 segments in /dev/shm.
    pub shm_files: u64,
    /// Entries under iceoryx2's root directory (service and node records).
    pub service_files: u64,
    /// iceoryx2 nodes on the machine that are not this soak's (not named after its pid or a
    /// child's): another iceoryx2 program. The file counts are machine-wide, so they judge the
    /// soak only while this stays constant.
    pub other_nodes: u64,
}

/// A figure over the soak: at the first sample at or after one minute (the last sample if the
/// soak was shorter), at the end, and its extremes.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Over {
    pub at_1min: u64,
    pub end: u64,
    pub min: u64,
    pub max: u64,
}

impl Over {
    fn of(values: &[(f64, u64)]) -> Option<Self> {
        let (_, end) = *values.last()?;
        let at_1min = values
            .iter()
            .find(|(t, _)| *t >= 60.0)
            .map_or(end, |(_, v)| *v);
        let all = values.iter().map(|(_, v)| *v);
        Some(Self {
            at_1min,
            end,
            min: all.clone().min().unwrap_or(end),
            max: all.max().unwrap_or(end),
        })
    }

    /// Growth from the one-minute sample to the end (0 if it shrank).
    pub fn growth(&self) -> u64 {
        self.end.saturating_sub(self.at_1min)
    }

    /// Unchanged from the one-minute sample on.
    fn constant_after_1min(values: &[(f64, u64)]) -> bool {
        let from: Vec<u64> = values
            .iter()
            .filter(|(t, _)| *t >= 60.0)
            .map(|(_, v)| *v)
            .collect();
        from.windows(2).all(|w| w[0] == w[1])
    }
}

/// One figure per process: the simulator's and each controller's.
#[derive(Debug, Clone, Serialize)]
pub struct PerProcess {
    pub sim: Option<Over>,
    pub controllers: Vec<Over>,
}

/// What the soak measured, and whether it held.
#[derive(Debug, Clone, Serialize)]
pub struct SoakReport {
    pub minutes: f64,
    pub mode: &'static str,
    pub play_match: bool,
    pub sim_seconds: f64,
    pub rss_kb: PerProcess,
    pub fds: PerProcess,
    pub shm_files: Option<Over>,
    pub service_files: Option<Over>,
    /// States never answered plus commands never applied, all robots.
    pub lost: u64,
    /// Real time only (None in lockstep, or without a controller report).
    pub missed_ticks: Option<u64>,
    pub ticks: u64,
    pub leftover_services: Vec<String>,
    pub failure: Option<ChildFailed>,
    /// Why the soak failed (empty: it held): RSS growth over the limit, fds or iceoryx2 files
    /// not constant after the first minute, a loss, a leftover service, a child's death.
    pub problems: Vec<String>,
    pub samples: Vec<Sample>,
}

impl fmt::Display for SoakReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "soak: {:.1} min {} {}, {:.0} s simulated, {} ticks, {} lost, missed ticks {}",
            self.minutes,
            self.mode,
            if self.play_match { "match" } else { "robot" },
            self.sim_seconds,
            self.ticks,
            self.lost,
            self.missed_ticks
                .map_or("n/a".to_string(), |m| m.to_string())
        )?;
        writeln!(
            f,
            "{:<20} {:>10} {:>10} {:>10} {:>10}",
            "what", "at 1 min", "end", "max", "growth"
        )?;
        let mut row = |name: String, o: &Over| {
            writeln!(
                f,
                "{name:<20} {:>10} {:>10} {:>10} {:>10}",
                o.at_1min,
                o.end,
                o.max,
                o.growth()
            )
        };
        if let Some(o) = &self.rss_kb.sim {
            row("sim RSS kB".into(), o)?;
        }
        for (i, o) in self.rss_kb.controllers.iter().enumerate() {
            row(format!("controller {i} RSS kB"), o)?;
        }
        if let Some(o) = &self.fds.sim {
            row("sim fds".into(), o)?;
        }
        for (i, o) in self.fds.controllers.iter().enumerate() {
            row(format!("controller {i} fds"), o)?;
        }
        if let Some(o) = &self.shm_files {
            row("/dev/shm files".into(), o)?;
        }
        if let Some(o) = &self.service_files {
            row("iceoryx2 records".into(), o)?;
        }
        if self.problems.is_empty() {
            write!(f, "held: nothing grew, nothing lost, nothing left behind")
        } else {
            write!(f, "FAILED: {}", self.problems.join("; "))
        }
    }
}

/// The children of this process, with their roles, read from /proc.
fn children() -> Vec<(u32, String)> {
    let me = std::process::id();
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    let mut found = Vec::new();
    for entry in dir.flatten() {
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<u32>().ok())
        else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // The parent pid is the second field after the parenthesised command name.
        let ppid = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1))
            .and_then(|p| p.parse::<u32>().ok());
        if ppid != Some(me) {
            continue;
        }
        let Ok(cmdline) = std::fs::read(format!("/proc/{pid}/cmdline")) else {
            continue;
        };
        let args: Vec<String> = cmdline
            .split(|b| *b == 0)
            .map(|a| String::from_utf8_lossy(a).into_owned())
            .collect();
        let robot = args
            .iter()
            .position(|a| a == "--robot")
            .and_then(|i| args.get(i + 1))
            .cloned()
            .unwrap_or_default();
        let role = match args.get(1).map(String::as_str) {
            Some("sim") => "sim".to_string(),
            Some("controller") => format!("controller {robot}"),
            _ => continue,
        };
        found.push((pid, role));
    }
    found.sort_by(|a, b| a.1.cmp(&b.1));
    found
}

fn rss_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

fn fd_count(pid: u32) -> Option<u64> {
    Some(std::fs::read_dir(format!("/proc/{pid}/fd")).ok()?.count() as u64)
}

fn sample(started: Instant) -> Sample {
    let processes: Vec<ProcessSample> = children()
        .into_iter()
        .filter_map(|(pid, role)| {
            Some(ProcessSample {
                rss_kb: rss_kb(pid)?,
                fds: fd_count(pid)?,
                role,
                pid,
            })
        })
        .collect();
    let files = IpcFiles::now();
    let ours: Vec<u32> = processes
        .iter()
        .map(|p| p.pid)
        .chain(std::iter::once(std::process::id()))
        .collect();
    let other_nodes = transport::node_names()
        .iter()
        .filter(|name| !ours.iter().any(|&pid| transport::is_node_of(name, pid)))
        .count() as u64;
    Sample {
        wall_s: started.elapsed().as_secs_f64(),
        processes,
        shm_files: files.shm,
        service_files: files.root,
        other_nodes,
    }
}

/// Samples are taken until this long before the wall-clock limit: after it the children are
/// being stopped, and a process closing its ports is not a leak.
const SAMPLING_ENDS_BEFORE_LIMIT: Duration = Duration::from_secs(1);

/// Samples on a thread of its own until stopped, or until the run's end is near; returns the
/// samples taken.
struct Sampler {
    stop: Arc<AtomicBool>,
    thread: std::thread::JoinHandle<Vec<Sample>>,
}

impl Sampler {
    fn start(every: Duration, limit: Duration) -> Self {
        let until = limit.saturating_sub(SAMPLING_ENDS_BEFORE_LIMIT);
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let thread = std::thread::spawn(move || {
            let started = Instant::now();
            let mut samples = Vec::new();
            let mut next = started + every;
            while !flag.load(Ordering::Relaxed) && started.elapsed() < until {
                if Instant::now() >= next {
                    let s = sample(started);
                    // Before the children are up, or after they ended, there is nothing to see.
                    if !s.processes.is_empty() {
                        samples.push(s);
                    }
                    next += every;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            samples
        });
        Self { stop, thread }
    }

    fn finish(self) -> Vec<Sample> {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().unwrap_or_default()
    }
}

/// Every sample's figure for `role`, over wall time.
fn series(samples: &[Sample], role: &str, pick: fn(&ProcessSample) -> u64) -> Vec<(f64, u64)> {
    samples
        .iter()
        .filter_map(|s| {
            s.processes
                .iter()
                .find(|p| p.role == role)
                .map(|p| (s.wall_s, pick(p)))
        })
        .collect()
}

fn per_process(
    samples: &[Sample],
    controllers: &[String],
    pick: fn(&ProcessSample) -> u64,
) -> PerProcess {
    PerProcess {
        sim: Over::of(&series(samples, "sim", pick)),
        controllers: controllers
            .iter()
            .filter_map(|role| Over::of(&series(samples, role, pick)))
            .collect(),
    }
}

/// What the soak's run or match reported.
struct Outcome {
    sim_seconds: f64,
    lost: u64,
    missed_ticks: Option<u64>,
    ticks: u64,
    leftover_services: Vec<String>,
    failure: Option<ChildFailed>,
    controllers: Vec<String>,
}

fn play(options: &SoakOptions, wall_s: f64) -> anyhow::Result<Outcome> {
    if options.play_match {
        let m = soccer_match::run(MatchOptions {
            sim: options.sim.clone(),
            seconds: SOAK_SIM_SECONDS,
            goals_to_win: u32::MAX,
            lockstep: options.lockstep,
            robot: options.robot.clone(),
            quiet: true,
            wall_limit_s: Some(wall_s),
            ..MatchOptions::default()
        })?;
        let counts: Vec<_> = m
            .robots
            .iter()
            .filter_map(|r| r.controller.as_ref())
            .collect();
        Ok(Outcome {
            sim_seconds: m.sim_seconds,
            lost: m
                .robots
                .iter()
                .map(|r| r.link.unanswered_states + r.link.commands_skipped)
                .sum(),
            missed_ticks: (!options.lockstep && counts.len() == m.robots.len())
                .then(|| counts.iter().map(|c| c.missed_ticks).sum()),
            ticks: counts.iter().map(|c| c.ticks).sum(),
            leftover_services: m.leftover_services,
            failure: m.failure,
            controllers: tinker_shared::services::match_robot_ids(&options.robot)
                .iter()
                .map(|id| format!("controller {id}"))
                .collect(),
        })
    } else {
        let r = run::run(RunOptions {
            sim: options.sim.clone(),
            seconds: SOAK_SIM_SECONDS,
            lockstep: options.lockstep,
            robot: options.robot.clone(),
            quiet: true,
            wall_limit_s: Some(wall_s),
            ..RunOptions::default()
        })?;
        Ok(Outcome {
            sim_seconds: r.sim.sim_time_s,
            lost: r.lost,
            missed_ticks: if options.lockstep {
                None
            } else {
                r.missed_ticks
            },
            ticks: r.ticks.unwrap_or(0),
            leftover_services: r.leftover_services,
            failure: r.failure,
            controllers: vec![format!("controller {}", options.robot)],
        })
    }
}

/// Runs the soak and judges it.
pub fn run(options: SoakOptions) -> anyhow::Result<SoakReport> {
    ensure!(
        options.minutes.is_finite() && options.minutes > 0.0 && options.minutes <= 24.0 * 60.0,
        "--minutes must be in (0, 1440], got {}",
        options.minutes
    );
    ensure!(
        options.sample_every_s.is_finite()
            && options.sample_every_s >= 0.5
            && options.sample_every_s <= options.minutes * 60.0,
        "--sample-every-s must be at least 0.5 and at most the soak's length, got {}",
        options.sample_every_s
    );
    let sampler = Sampler::start(
        Duration::from_secs_f64(options.sample_every_s),
        Duration::from_secs_f64(options.minutes * 60.0),
    );
    let outcome = play(&options, options.minutes * 60.0);
    let samples = sampler.finish();
    let outcome = outcome?;

    let rss_kb = per_process(&samples, &outcome.controllers, |p| p.rss_kb);
    let fds = per_process(&samples, &outcome.controllers, |p| p.fds);
    let shm: Vec<(f64, u64)> = samples.iter().map(|s| (s.wall_s, s.shm_files)).collect();
    let service: Vec<(f64, u64)> = samples
        .iter()
        .map(|s| (s.wall_s, s.service_files))
        .collect();

    let mut problems = Vec::new();
    if samples.is_empty() {
        problems.push("no sample was taken while the processes ran".to_string());
    }
    let roles = std::iter::once("sim".to_string()).chain(outcome.controllers.iter().cloned());
    for role in roles {
        let rss = series(&samples, &role, |p| p.rss_kb);
        if let Some(o) = Over::of(&rss)
            && o.growth() > RSS_GROWTH_LIMIT_KB
        {
            problems.push(format!(
                "{role}: RSS grew {} kB after the first minute (limit {RSS_GROWTH_LIMIT_KB})",
                o.growth()
            ));
        }
        if !Over::constant_after_1min(&series(&samples, &role, |p| p.fds)) {
            problems.push(format!("{role}: open files changed after the first minute"));
        }
    }
    let others: Vec<(f64, u64)> = samples.iter().map(|s| (s.wall_s, s.other_nodes)).collect();
    if !Over::constant_after_1min(&others) {
        let (min, max) = Over::of(&others).map_or((0, 0), |o| (o.min, o.max));
        problems.push(format!(
            "the iceoryx2 file counts could not be judged: other iceoryx2 programs came and went \
             during the soak ({min}–{max} nodes not the soak's); run it on an otherwise idle machine"
        ));
    } else {
        if !Over::constant_after_1min(&shm) {
            problems.push("iceoryx2 files in /dev/shm changed after the first minute".into());
        }
        if !Over::constant_after_1min(&service) {
            problems.push("iceoryx2 service records changed after the first minute".into());
        }
    }
    if outcome.lost > 0 {
        problems.push(format!("{} samples lost", outcome.lost));
    }
    if !outcome.leftover_services.is_empty() {
        problems.push(format!(
            "services left behind: {}",
            outcome.leftover_services.join(", ")
        ));
    }
    if let Some(f) = &outcome.failure {
        problems.push(f.to_string());
    }
    Ok(SoakReport {
        minutes: options.minutes,
        mode: if options.lockstep {
            "lockstep"
        } else {
            "realtime"
        },
        play_match: options.play_match,
        sim_seconds: outcome.sim_seconds,
        shm_files: Over::of(&shm),
        service_files: Over::of(&service),
        rss_kb,
        fds,
        lost: outcome.lost,
        missed_ticks: outcome.missed_ticks,
        ticks: outcome.ticks,
        leftover_services: outcome.leftover_services,
        failure: outcome.failure,
        problems,
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn growth_is_measured_from_the_first_minute() {
        let v = [(10.0, 500), (60.0, 900), (120.0, 950), (180.0, 940)];
        let o = Over::of(&v).unwrap();
        assert_eq!((o.at_1min, o.end, o.min, o.max), (900, 940, 500, 950));
        assert_eq!(o.growth(), 40);
        assert!(Over::of(&[]).is_none());
    }

    #[test]
    fn a_soak_shorter_than_a_minute_judges_its_last_sample() {
        let o = Over::of(&[(10.0, 5), (20.0, 7)]).unwrap();
        assert_eq!((o.at_1min, o.growth()), (7, 0));
    }

    #[test]
    fn constancy_ignores_the_warm_up() {
        assert!(Over::constant_after_1min(&[
            (10.0, 3),
            (60.0, 9),
            (70.0, 9)
        ]));
        assert!(!Over::constant_after_1min(&[(60.0, 9), (70.0, 10)]));
    }

    #[test]
    fn the_children_of_this_process_are_found_by_role() {
        let mut child = std::process::Command::new("sleep")
            .arg("5")
            .spawn()
            .unwrap();
        // `sleep` is neither sim nor controller: it is not counted.
        assert!(children().iter().all(|(pid, _)| *pid != child.id()));
        let _ = child.kill();
        let _ = child.wait();
        assert!(rss_kb(std::process::id()).is_some_and(|kb| kb > 0));
        assert!(fd_count(std::process::id()).is_some_and(|n| n >= 3));
    }
}
