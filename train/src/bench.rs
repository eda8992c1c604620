//! `tinker bench train`: the trainer of `tinker train` run for a fixed wall time per task
//! (fixed seed, fresh weights unless given a policy, its files in a scratch directory), and
//! what it did — env steps and robot-steps per second end to end, and each phase's share of
//! the thread slots' time ([`crate::profile`]).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use serde::Serialize;
use serde::ser::SerializeMap;

use crate::profile::PhaseTimes;
use crate::run::bskn::{BsknOptions, train_bskn};
use crate::run::frn::{FrnOptions, train_frn};
use crate::run::{Progress, RunOptions, RunSummary, TrainError};

/// The seed every bench run trains with.
pub const BENCH_SEED: u64 = 1;

/// Which network's training to time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchTask {
    Frn,
    Bskn,
}

/// A bench run's settings.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// The robot, simulator and the rest of `tinker train`'s defaults; `seed`, `out`, `csv`,
    /// `checkpoint` and `wall_limit` are the bench's own.
    pub common: RunOptions,
    pub wall_seconds: f64,
    /// Where the runs write their files (removed after).
    pub scratch: PathBuf,
}

/// Each phase's share of the slots' time, in the profile's order.
#[derive(Debug, Clone)]
pub struct Shares(pub Vec<(&'static str, f64)>);

impl Serialize for Shares {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (name, share) in &self.0 {
            map.serialize_entry(name, share)?;
        }
        map.end()
    }
}

/// What one task's bench run did.
#[derive(Debug, Clone, Serialize)]
pub struct TaskBench {
    pub env_steps_per_s: f64,
    /// Physics steps × robots per second (preludes, hold ticks and opponents included).
    pub robot_steps_per_s: f64,
    /// The env steps per second if every slot did nothing but this run's physics: the cap the
    /// simulation alone puts on the task.
    pub physics_cap_env_steps_per_s: f64,
    pub shares: Shares,
    pub iterations: usize,
    pub env_steps: u64,
    pub robot_steps: u64,
    /// The training loop's wall time, s (the environments' construction not counted).
    pub wall_s: f64,
    /// Building the trainer and its environments, s.
    pub setup_s: f64,
    pub threads: usize,
    pub envs: usize,
}

impl TaskBench {
    fn from_summary(summary: &RunSummary, setup_s: f64, envs: usize) -> Self {
        let profile: &PhaseTimes = &summary.profile;
        let wall = summary.wall_s.max(f64::MIN_POSITIVE);
        let physics = profile.get(crate::profile::Phase::Physics);
        let threads = summary.threads as f64;
        Self {
            env_steps_per_s: summary.env_steps as f64 / wall,
            robot_steps_per_s: profile.robot_steps as f64 / wall,
            physics_cap_env_steps_per_s: summary.env_steps as f64 * threads
                / physics.max(f64::MIN_POSITIVE),
            shares: Shares(
                profile
                    .shares()
                    .into_iter()
                    .map(|(phase, share)| (phase.name(), share))
                    .collect(),
            ),
            iterations: summary.iterations,
            env_steps: summary.env_steps,
            robot_steps: profile.robot_steps,
            wall_s: summary.wall_s,
            setup_s,
            threads: summary.threads,
            envs,
        }
    }
}

/// Trains `task` for the options' wall time and reports what it did.
pub fn bench_task(
    task: BenchTask,
    options: &BenchOptions,
    progress: &mut dyn Progress,
) -> Result<TaskBench, TrainError> {
    crate::run::ensure(
        options.wall_seconds.is_finite() && options.wall_seconds > 0.0,
        || {
            format!(
                "--wall-seconds must be positive, got {}",
                options.wall_seconds
            )
        },
    )?;
    let name = match task {
        BenchTask::Frn => "frn",
        BenchTask::Bskn => "bskn",
    };
    let dir = options.scratch.join(name);
    std::fs::create_dir_all(&dir).map_err(|source| TrainError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let common = RunOptions {
        seed: BENCH_SEED,
        steps: Some(u64::MAX),
        resume: false,
        out: Some(dir.join(format!("{name}.onnx"))),
        csv: None,
        checkpoint: None,
        wall_limit: Some(Duration::from_secs_f64(options.wall_seconds)),
        ..options.common.clone()
    };
    let envs = common.envs;
    let start = Instant::now();
    let summary = match task {
        BenchTask::Frn => train_frn(&FrnOptions::new(common), progress)?,
        BenchTask::Bskn => train_bskn(&BsknOptions::new(common), progress)?,
    };
    let setup_s = (start.elapsed().as_secs_f64() - summary.wall_s).max(0.0);
    let _ = std::fs::remove_dir_all(&dir);
    Ok(TaskBench::from_summary(&summary, setup_s, envs))
}
