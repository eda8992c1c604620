//! A training run from its options to its files: the trainer built from the settings every run
//! takes, and the loop every network shares — iterate, write a curve row, and every
//! `save_every` iterations and at the end the ONNX policy, the checkpoint and (through
//! [`Progress::saved`]) the curve's picture. `tinker train frn|bskn` and `tinker bench train`
//! run this one code path; each network's own options and figures are in `frn.rs` and
//! `bskn.rs`.

pub mod bskn;
pub mod curve;
pub mod frn;
pub mod walk;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tinker_controller::mlp::Mlp;
use tinker_controller::observation::ObservationLayout;

use crate::frozen::FrozenPolicy;
use crate::handover::walking_tick;
use crate::opponent::Opponents;
use tinker_controller::app::{DEFAULT_BSKN, DEFAULT_FRN, shipped_asset};
use tinker_controller::getup::GetUp;
use tinker_controller::onnx::{load_mlp, model_doc};
use tinker_controller::plan::PlanConfig;
use tinker_controller::posture::RiseRule;
use tinker_sim::{FieldSpec, Placement, RobotModel, Scene, SimConfig};

use crate::checkpoint::{self, CheckpointError};
use crate::env::{Env, Sampler, Task};
use crate::export::mlp_to_onnx;
use crate::ppo::{IterationStats, PpoConfig, Trainer};
use crate::profile::{Phase, PhaseTimes};
use crate::warm_start::WarmStartError;

/// Why a run could not start or carry on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// An option out of its range, or two that do not go together; the message names them.
    #[error("{0}")]
    Option(String),
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{role} {path}: {message}")]
    Policy {
        role: &'static str,
        path: String,
        message: String,
    },
    #[error("--init-policy {path}: {source}")]
    WarmStart {
        path: String,
        source: WarmStartError,
    },
    #[error("{context} {dir}: {source}")]
    Checkpoint {
        context: &'static str,
        dir: String,
        source: CheckpointError,
    },
    #[error(transparent)]
    RecordedStarts(#[from] crate::recorded::RecordedStartsError),
    #[error("training: {0}")]
    Trainer(String),
    /// The caller's [`Progress::saved`] failed (drawing the curve, say).
    #[error("{0}")]
    Progress(String),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
    move |source| TrainError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Fails with `message` unless `ok`.
pub(crate) fn ensure(ok: bool, message: impl FnOnce() -> String) -> Result<(), TrainError> {
    if ok {
        Ok(())
    } else {
        Err(TrainError::Option(message()))
    }
}

/// What every training run takes (the `tinker train` options, resolved).
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub model: RobotModel,
    pub config: SimConfig,
    /// The controller's rise rule, in the trained tick.
    pub rise: RiseRule,
    /// How the trained tick runs the FRN (settle, action filter, reach, damping).
    pub get_up: GetUp,
    /// Environment steps to train for, in total (a resumed run's counted); None: the network's
    /// default.
    pub steps: Option<u64>,
    pub envs: usize,
    /// The ONNX policy to write; None: the network's shipped path.
    pub out: Option<PathBuf>,
    /// The curve CSV; None: beside `out`, `<name>_curve.csv` (the PNG beside it).
    pub csv: Option<PathBuf>,
    /// The checkpoint directory; None: beside `out`, `<name>_ckpt/`.
    pub checkpoint: Option<PathBuf>,
    /// Carry on from the checkpoint, appending to the curve.
    pub resume: bool,
    pub seed: u64,
    /// Entropy bonus coefficient (on Σ log-std).
    pub entropy: f32,
    /// Initial log-std of the Gaussian policy; None: the network's default.
    pub init_log_std: Option<f32>,
    /// Ceiling on the policy's std, applied before every rollout.
    pub max_std: Option<f32>,
    /// Start from this trained policy (a plain-MLP ONNX) instead of fresh weights.
    pub init_policy: Option<PathBuf>,
    /// Iterations in which only the critic learns (None: 200 with `init_policy`, else 0; a
    /// resumed run: the checkpoint's).
    pub critic_warmup: Option<usize>,
    /// Adam's rate at iteration 0 (None: 3e-4; a resumed run: the checkpoint's).
    pub lr: Option<f64>,
    /// The critic's rate (None: `lr`'s; a resumed run: the checkpoint's).
    pub critic_lr: Option<f64>,
    /// Passes over each rollout in the update (default: [`PpoConfig`]'s; a resumed run: the
    /// checkpoint's).
    pub epochs: Option<usize>,
    /// Learn from each transition's mirror image too (given again to a resumed run, like the
    /// task's options; the checkpoint records it).
    pub mirror: bool,
    /// Write the ONNX, the curve and the checkpoint every this many iterations.
    pub save_every: usize,
    /// Stop after this much wall time even if `steps` are not reached (the bench's limit).
    pub wall_limit: Option<Duration>,
}

impl RunOptions {
    /// The defaults of `tinker train` for this robot and simulator.
    pub fn new(model: RobotModel, config: SimConfig) -> Self {
        Self {
            model,
            config,
            rise: RiseRule::default(),
            get_up: GetUp::SHIPPED,
            steps: None,
            envs: 24,
            out: None,
            csv: None,
            checkpoint: None,
            resume: false,
            seed: 1,
            entropy: 0.0,
            init_log_std: None,
            max_std: None,
            init_policy: None,
            critic_warmup: None,
            lr: None,
            critic_lr: None,
            epochs: None,
            mirror: false,
            save_every: 10,
            wall_limit: None,
        }
    }
}

/// What a run reports as it goes (the CLI: a progress bar, the curve's picture).
pub trait Progress {
    /// A one-off message (resumed, warm start, dropped rows).
    fn note(&mut self, message: &str);
    /// An iteration is done; `message` sums its figures up; `steps` is the run's target.
    fn iteration(&mut self, stats: &IterationStats, message: &str, steps: u64);
    /// The policy, checkpoint and curve CSV of `files` were just written.
    fn saved(&mut self, files: &RunFiles, curve: curve::CurveKind) -> Result<(), String>;
}

/// A [`Progress`] that reports nothing.
pub struct Silent;

impl Progress for Silent {
    fn note(&mut self, _: &str) {}
    fn iteration(&mut self, _: &IterationStats, _: &str, _: u64) {}
    fn saved(&mut self, _: &RunFiles, _: curve::CurveKind) -> Result<(), String> {
        Ok(())
    }
}

/// What a finished run did.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub iterations: usize,
    /// Env steps of this process (a resumed run's earlier ones not counted).
    pub env_steps: u64,
    /// This process's wall time, s.
    pub wall_s: f64,
    /// Where this process's time went, summed over the trainer's thread slots.
    pub profile: PhaseTimes,
    /// The trainer's thread slots.
    pub threads: usize,
    pub files: RunFiles,
}

/// A fresh run's learning rate.
const DEFAULT_LR: f64 = 3e-4;
/// Critic-only iterations after a warm start (1.9 M steps at 24 × 400). A fine-tune of the
/// shipped BSKN with 20 lost play fast; with 200 its curve held level.
const DEFAULT_CRITIC_WARMUP: usize = 200;

/// Keys the shared loop adds to the run's checkpoint state.
const STARTED_FROM: &str = "started_from";
const LR: &str = "lr";
const CRITIC_LR: &str = "critic_lr";
const CRITIC_WARMUP: &str = "critic_warmup";
const EPOCHS: &str = "epochs";
const MIRROR: &str = "mirror";

/// Whether `a` and `b` name one file (false when either does not exist yet).
fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// `dir/<stem of out><suffix>`.
fn beside(out: &Path, suffix: &str) -> PathBuf {
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("policy");
    out.with_file_name(format!("{stem}{suffix}"))
}

/// One network's training run, as the shared loop sees it.
pub(crate) trait Run<T: Task> {
    /// The curve CSV's header.
    const HEADER: &'static str;
    /// The network's name in the ONNX doc string and the messages.
    const NAME: &'static str;
    const CURVE: curve::CurveKind;
    /// Called once per iteration: reads (and resets) the environments' episode records,
    /// returns the CSV fields after the common ones and a progress message.
    fn iteration(&mut self, trainer: &mut Trainer<T>, stats: &IterationStats) -> (String, String);
    /// The run's own state for the checkpoint (none by default).
    fn checkpoint_state(&self) -> serde_json::Value {
        serde_json::json!({})
    }
    /// Restores what `checkpoint_state` saved; returns a message for the log (nothing to
    /// restore by default).
    fn resume(&mut self, _state: &serde_json::Value) -> Option<String> {
        None
    }
}

/// The trainer built from the common settings, and the run's target in env steps. Fresh
/// networks read `observation`; a warm start reads what its policy reads — a 58-input one also
/// under a planned task (the tick then shows it the plan's target in place of the ball), a
/// 68-input one only there; a resumed run (`resume_from`: its checkpoint) what it read before.
pub(crate) fn trainer<T: Task>(
    common: &RunOptions,
    resume_from: Option<&Path>,
    default_steps: u64,
    init_log_std: f32,
    observation: ObservationLayout,
    progress: &mut dyn Progress,
    make_env: impl FnMut(usize, Arc<Mutex<Sampler>>) -> Env<T>,
) -> Result<(Trainer<T>, u64), TrainError> {
    ensure((1..=256).contains(&common.envs), || {
        "--envs must be in 1..=256".into()
    })?;
    let steps = common.steps.unwrap_or(default_steps);
    ensure(steps >= 1, || "--steps must be positive".into())?;
    ensure(common.entropy.is_finite() && common.entropy >= 0.0, || {
        "--entropy must be finite and ≥ 0".into()
    })?;
    let init_log_std = common.init_log_std.unwrap_or(init_log_std);
    ensure(
        init_log_std.is_finite() && (-5.0..=2.0).contains(&init_log_std),
        || "--init-log-std must be in [-5, 2]".into(),
    )?;
    if let Some(max_std) = common.max_std {
        ensure(
            max_std.is_finite() && (0.01..=5.0).contains(&max_std),
            || format!("--max-std must be in [0.01, 5], got {max_std}"),
        )?;
    }
    for (option, lr) in [("--lr", common.lr), ("--critic-lr", common.critic_lr)] {
        if let Some(lr) = lr {
            ensure(lr.is_finite() && lr > 0.0 && lr <= 0.01, || {
                format!("{option} must be in (0, 0.01], got {lr}")
            })?;
        }
    }
    let mut ppo = PpoConfig {
        envs: common.envs,
        lr: common.lr.unwrap_or(DEFAULT_LR),
        critic_lr: common.critic_lr,
        critic_warmup: common
            .critic_warmup
            .unwrap_or(if common.init_policy.is_some() {
                DEFAULT_CRITIC_WARMUP
            } else {
                0
            }),
        seed: common.seed,
        entropy_coef: common.entropy,
        init_log_std,
        max_std: common.max_std,
        ..PpoConfig::default()
    };
    if let Some(epochs) = common.epochs {
        ensure((1..=32).contains(&epochs), || {
            format!("--epochs must be in [1, 32], got {epochs}")
        })?;
        ppo.epochs = epochs;
    }
    ppo.mirror = common.mirror;
    let init = match &common.init_policy {
        Some(path) => Some((
            path,
            load_plain_mlp(
                path,
                "--init-policy",
                "only this project's own exports warm-start",
            )?,
        )),
        None => None,
    };
    ppo.observation = observation;
    // A resumed warm start of a 58-input policy under a planned task carries on reading 58.
    if observation == ObservationLayout::Planned
        && resume_from.and_then(checkpoint::saved_inputs) == Some(ObservationLayout::Base.dim())
    {
        ppo.observation = ObservationLayout::Base;
    }
    if let Some((path, policy)) = &init {
        let base_under_plan =
            observation == ObservationLayout::Planned && policy.layout() == ObservationLayout::Base;
        ensure(
            policy.layout() == observation || base_under_plan,
            || match (policy.layout(), observation) {
                (ObservationLayout::Planned, ObservationLayout::Base) => format!(
                    "--init-policy {} reads the plan block ({} inputs): train it with --plan",
                    path.display(),
                    policy.inputs()
                ),
                (layout, _) => format!(
                    "--init-policy {} reads {} inputs ({layout:?}); this network reads {} ({observation:?})",
                    path.display(),
                    policy.inputs(),
                    observation.dim()
                ),
            },
        )?;
        ppo.observation = policy.layout();
    }
    if steps < (ppo.envs * ppo.horizon) as u64 {
        // Smoke runs: one short iteration.
        ppo.horizon = (steps as usize / ppo.envs).max(8);
    }
    let mut trainer = Trainer::new(ppo, make_env).map_err(TrainError::Trainer)?;
    if let Some((path, policy)) = &init {
        trainer
            .warm_start(policy)
            .map_err(|source| TrainError::WarmStart {
                path: path.display().to_string(),
                source,
            })?;
        progress.note(&format!(
            "warm start from {} (critic alone for {} iterations)",
            path.display(),
            trainer.config.critic_warmup
        ));
    }
    Ok((trainer, steps))
}

/// Where a run writes: the ONNX policy, the curve CSV and PNG, the checkpoint directory.
#[derive(Debug, Clone)]
pub struct RunFiles {
    pub out: PathBuf,
    pub csv: PathBuf,
    pub png: PathBuf,
    pub ckpt: PathBuf,
}

impl RunFiles {
    /// The paths from the options (the curve and checkpoint beside `out` unless given),
    /// checked before any work: a run starts from a policy or from its checkpoint, not both,
    /// and must not overwrite the policy it starts from.
    pub fn new(common: &RunOptions, default_out: &str) -> Result<Self, TrainError> {
        ensure(!(common.resume && common.init_policy.is_some()), || {
            "--init-policy starts a new run; --resume carries on a checkpoint: give one of them"
                .into()
        })?;
        let out = common
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from(default_out));
        if let Some(init) = &common.init_policy {
            ensure(!same_file(init, &out), || {
                format!(
                    "--out {} is the --init-policy file: the run would overwrite what it starts from (and its curve); give another --out",
                    out.display()
                )
            })?;
        }
        let csv = common
            .csv
            .clone()
            .unwrap_or_else(|| beside(&out, "_curve.csv"));
        let png = csv.with_extension("png");
        let ckpt = common
            .checkpoint
            .clone()
            .unwrap_or_else(|| beside(&out, "_ckpt"));
        Ok(Self {
            out,
            csv,
            png,
            ckpt,
        })
    }
}

/// The checkpoint a run carries on from, if it resumes.
pub(crate) fn resuming<'f>(common: &RunOptions, files: &'f RunFiles) -> Option<&'f Path> {
    common.resume.then_some(files.ckpt.as_path())
}

/// The curve file to write to: a fresh one with `header`, or (resuming) the old one with the
/// rows past the checkpoint's iteration dropped.
fn open_curve(
    files: &RunFiles,
    header: &str,
    resumed_at: Option<usize>,
    progress: &mut dyn Progress,
) -> Result<std::fs::File, TrainError> {
    let path = &files.csv;
    let Some(iteration) = resumed_at else {
        let mut f = std::fs::File::create(path).map_err(io(path))?;
        writeln!(f, "{header}").map_err(io(path))?;
        return Ok(f);
    };
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    let (text, dropped) = curve::resumed_curve(&text, header, iteration as u64);
    std::fs::write(path, text).map_err(io(path))?;
    if dropped > 0 {
        progress.note(&format!(
            "dropped {dropped} rows of {} past the checkpoint's iteration {iteration} (they run again)",
            path.display()
        ));
    }
    std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(io(path))
}

/// The training loop every network shares: iterate, log the curve, save the ONNX, the curve
/// and the checkpoint every `save_every` iterations and at the end.
pub(crate) fn train_loop<T: Task, R: Run<T>>(
    mut trainer: Trainer<T>,
    mut run: R,
    common: &RunOptions,
    steps: u64,
    files: RunFiles,
    progress: &mut dyn Progress,
) -> Result<RunSummary, TrainError> {
    let started = Instant::now();
    let profile_before = trainer.profile;
    let out = files.out.as_path();
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    // What the run started from, carried in the checkpoint so a resumed fine-tune's ONNX
    // still says it is one (None: fresh weights).
    let mut started_from = common.init_policy.as_ref().map(|p| {
        let doc = model_doc(p).unwrap_or_default();
        format!("{} ({doc})", p.display())
    });
    let resumed_at = if common.resume {
        let state =
            trainer
                .load_checkpoint(&files.ckpt)
                .map_err(|source| TrainError::Checkpoint {
                    context: "resuming from",
                    dir: files.ckpt.display().to_string(),
                    source,
                })?;
        if let Some(message) = run.resume(&state) {
            progress.note(&message);
        }
        started_from = state[STARTED_FROM].as_str().map(str::to_string);
        // The rate and the warm-up the run was started with, unless given again.
        if let (None, Some(lr)) = (common.lr, state[LR].as_f64()) {
            trainer.config.lr = lr;
        }
        if let (None, Some(lr)) = (common.critic_lr, state[CRITIC_LR].as_f64()) {
            trainer.config.critic_lr = Some(lr);
        }
        if let (None, Some(w)) = (common.critic_warmup, state[CRITIC_WARMUP].as_u64()) {
            trainer.config.critic_warmup = w as usize;
        }
        if let (None, Some(e)) = (common.epochs, state[EPOCHS].as_u64()) {
            trainer.config.epochs = e as usize;
        }
        if state[MIRROR].as_bool() == Some(true) && !common.mirror {
            progress.note(
                "the checkpoint's run learned from mirror images; this one does not (--mirror to go on)",
            );
        }
        progress.note(&format!(
            "resumed {} at {} env steps, iteration {}",
            files.ckpt.display(),
            trainer.env_steps,
            trainer.iteration,
        ));
        Some(trainer.iteration)
    } else {
        None
    };
    let steps_before = trainer.env_steps;
    let iterations_before = trainer.iteration;
    let mut csv = open_curve(&files, R::HEADER, resumed_at, progress)?;

    let save = |trainer: &mut Trainer<T>,
                run: &R,
                progress: &mut dyn Progress|
     -> Result<(), TrainError> {
        let t = Instant::now();
        let layers = trainer.net.actor_dense();
        let mut state = run.checkpoint_state();
        let start = match &started_from {
            Some(from) => format!(" of a fine-tune of {from}"),
            None => String::new(),
        };
        let doc = format!(
            "Tinker {}, PPO, {} env steps{start}, {state}",
            R::NAME,
            trainer.env_steps
        );
        if let Some(from) = &started_from {
            state[STARTED_FROM] = serde_json::json!(from);
        }
        state[LR] = serde_json::json!(trainer.config.lr);
        state[CRITIC_LR] = serde_json::json!(trainer.config.critic_lr);
        state[CRITIC_WARMUP] = serde_json::json!(trainer.config.critic_warmup);
        state[EPOCHS] = serde_json::json!(trainer.config.epochs);
        state[MIRROR] = serde_json::json!(trainer.config.mirror);
        let bytes = mlp_to_onnx(&layers, &trainer.norm.mean_f32(), &trainer.norm.std(), &doc);
        std::fs::write(out, bytes).map_err(io(out))?;
        trainer
            .save_checkpoint(&files.ckpt, state)
            .map_err(|source| TrainError::Checkpoint {
                context: "writing the checkpoint",
                dir: files.ckpt.display().to_string(),
                source,
            })?;
        let drawn = progress
            .saved(&files, R::CURVE)
            .map_err(TrainError::Progress);
        trainer.charge(Phase::ExportCheckpoint, t.elapsed().as_secs_f64());
        drawn
    };
    let out_of_time = || {
        common
            .wall_limit
            .is_some_and(|limit| started.elapsed() >= limit)
    };
    while trainer.env_steps < steps && !out_of_time() {
        let stats = trainer.iterate().map_err(TrainError::Trainer)?;
        let t = Instant::now();
        let (fields, message) = run.iteration(&mut trainer, &stats);
        writeln!(
            csv,
            "{},{},{:.1},{:.0},{:.4},{:.2},{},{fields},{:.3},{:.3}",
            stats.iteration,
            stats.env_steps,
            stats.wall_s,
            stats.steps_per_s,
            stats.mean_reward_per_step,
            stats.mean_episode_return,
            stats.episodes,
            stats.rollout_s,
            stats.update_s,
        )
        .and_then(|()| csv.flush())
        .map_err(io(&files.csv))?;
        let mut message = format!(
            "{:.0} steps/s, reward/step {:.3}, {message}, std {:.2}",
            stats.steps_per_s, stats.mean_reward_per_step, stats.mean_std
        );
        if stats.rebuilt_worlds > 0 {
            message.push_str(&format!(
                ", {} stalled worlds rebuilt",
                stats.rebuilt_worlds
            ));
        }
        progress.iteration(&stats, &message, steps);
        trainer.charge(Phase::Other, t.elapsed().as_secs_f64());
        if stats.iteration % common.save_every.max(1) == 0 {
            save(&mut trainer, &run, progress)?;
        }
    }
    save(&mut trainer, &run, progress)?;
    let wall_s = started.elapsed().as_secs_f64();
    let threads = trainer.config.threads.max(1);
    let mut profile = trainer.profile.since(&profile_before);
    // The loop's own gaps (between the timed parts) on the main thread, the others idle: the
    // shares then add up to every slot's whole wall time.
    let gap = (wall_s * threads as f64 - profile.total()).max(0.0);
    profile.add(Phase::Other, gap / threads as f64);
    profile.add(Phase::Idle, gap - gap / threads as f64);
    Ok(RunSummary {
        iterations: trainer.iteration - iterations_before,
        env_steps: trainer.env_steps - steps_before,
        wall_s,
        profile,
        threads,
        files,
    })
}

/// Largest price the reward may pay on an episode's last step (a fall, an own goal).
pub(crate) const MAX_PRICE: f64 = 200.0;

/// A reward weight or price from its option, in [0, `max`].
pub(crate) fn reward_weight(option: &str, value: f64, max: f64) -> Result<f64, TrainError> {
    ensure(value.is_finite() && (0.0..=max).contains(&value), || {
        format!("{option} must be in [0, {max}], got {value}")
    })?;
    Ok(value)
}

/// Checks the options' shares, each in [0, 1] where given.
pub(crate) fn check_shares(shares: &[(&str, Option<f64>)]) -> Result<(), TrainError> {
    for (option, share) in shares {
        if let Some(share) = share {
            ensure((0.0..=1.0).contains(share), || {
                format!("{option} must be in [0, 1], got {share}")
            })?;
        }
    }
    Ok(())
}

/// The frozen FRN of a run's get-up starts (`frn`, default the shipped one), if any episode
/// starts lying (`share` > 0).
pub(crate) fn load_getup_frn(
    share: f64,
    frn: &Option<PathBuf>,
) -> Result<Option<FrozenPolicy>, TrainError> {
    if share <= 0.0 {
        return Ok(None);
    }
    let path = frn.clone().unwrap_or_else(|| shipped_asset(DEFAULT_FRN));
    load_frozen(&path).map(Some)
}

/// The soccer field's scene for an environment: robot 0, and robot 1 when it has an opponent.
pub(crate) fn field_scene(field: FieldSpec, opponent: bool) -> Scene {
    Scene {
        robots: vec![Placement::default(); if opponent { 2 } else { 1 }],
        field: Some(field),
    }
}

/// The episodes the environments ended since the last call (each task's own record of them,
/// taken out by `ended`), the environments' outcome lists cleared: what a run's curve row is
/// made of.
pub(crate) fn ended_episodes<T: Task, E>(
    trainer: &mut Trainer<T>,
    ended: impl Fn(&mut T) -> &mut Vec<E>,
) -> Vec<E> {
    trainer
        .envs
        .iter_mut()
        .flat_map(|e| {
            e.outcomes.clear();
            std::mem::take(ended(&mut e.task))
        })
        .collect()
}

/// The opponents of a run: a share `share` of its environments (rounded), each with the frozen
/// BSKN and FRN given (default: the shipped ones), on the runtime's walking tick with the run's
/// rise rule and get-up, `plan` in front of their BSKN.
pub(crate) fn load_opponents(
    common: &RunOptions,
    share: f64,
    bskn: &Option<PathBuf>,
    frn: &Option<PathBuf>,
    plan: Option<PlanConfig>,
) -> Result<Opponents, TrainError> {
    let envs = (common.envs as f64 * share).round() as usize;
    let load = |given: &Option<PathBuf>, default: &str| {
        load_frozen(&given.clone().unwrap_or_else(|| shipped_asset(default)))
    };
    let policies = if envs > 0 {
        Some((load(bskn, DEFAULT_BSKN)?, load(frn, DEFAULT_FRN)?))
    } else {
        None
    };
    Ok(Opponents::new(
        envs,
        policies,
        walking_tick(common.rise, common.get_up),
        plan,
    ))
}

/// A frozen policy for a training environment (the other network of a hand-over, an opponent's):
/// a plain-MLP ONNX, loaded for the fast in-process path.
pub fn load_frozen(path: &Path) -> Result<FrozenPolicy, TrainError> {
    let mlp = load_plain_mlp(path, "loading", "a frozen policy must be one")?;
    Ok(FrozenPolicy::new(path.display().to_string(), mlp))
}

/// A plain-MLP ONNX (this project's own 58 → … → 10 export, which the trainers run in process),
/// or an error naming `role` and the file, saying `why` a plain one is needed.
fn load_plain_mlp(path: &Path, role: &'static str, why: &str) -> Result<Mlp, TrainError> {
    let policy = |message: String| TrainError::Policy {
        role,
        path: path.display().to_string(),
        message,
    };
    load_mlp(path)
        .map_err(|e| policy(e.to_string()))?
        .ok_or_else(|| policy(format!("not a plain 58 → … → 10 MLP ({why})")))
}
