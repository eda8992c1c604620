//! `tinker train frn|bskn`: PPO for the fall-recovery network (with the assist-force
//! curriculum) and the ball-seeking-and-kicking network; one loop writes the ONNX policy, the
//! reward curve (CSV + PNG) and resumable checkpoints for both. Here the options every run
//! takes and that loop; each network's own options, episode figures and curve in `frn.rs` and
//! `bskn.rs`.

mod bskn;
mod curve;
mod frn;

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, ensure};
use tinker_controller::mlp::{Mlp, MlpPolicy};
use tinker_controller::onnx::{load_mlp, model_doc};
use tinker_train::env::{Env, Task};
use tinker_train::export::mlp_to_onnx;
use tinker_train::ppo::{IterationStats, PpoConfig, Trainer};

use super::{RiseArgs, SimOptions};
use bskn::{BSKN_HEADER, BsknArgs, plot_bskn_curve};
use curve::{plot_csv, resumed_curve};
use frn::{FrnArgs, plot_curve};

#[derive(clap::Subcommand, Debug)]
pub enum Train {
    /// The fall-recovery network (FRN).
    Frn(FrnArgs),
    /// The ball-seeking-and-kicking network (BSKN).
    Bskn(BsknArgs),
    /// Redraw a training curve PNG from its CSV (FRN or BSKN; e.g. after trimming or merging runs).
    Curve {
        /// The curve CSV `tinker train frn` wrote.
        csv: PathBuf,
        /// The PNG to write (default: the CSV's path with .png).
        png: Option<PathBuf>,
    },
}

/// What every training run takes.
#[derive(clap::Args, Debug)]
pub struct CommonArgs {
    #[command(flatten)]
    sim: SimOptions,
    #[command(flatten)]
    rise: RiseArgs,
    /// Environment steps to train for (in total, counting a resumed run's steps).
    #[arg(long)]
    steps: Option<u64>,
    /// Parallel environments.
    #[arg(long, default_value_t = 24)]
    envs: usize,
    /// Where to write the policy (default: assets/policies/<network>.onnx).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Reward curve CSV (default: next to --out, `<name>_curve.csv`; the PNG beside it).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Checkpoint directory (default: next to --out, `<name>_ckpt/`).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Resume from the checkpoint directory, appending to the curve.
    #[arg(long)]
    resume: bool,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Entropy bonus coefficient (on Σ log-std). 0: FRN run 1 with 0.005 saw the std grow from
    /// 1.0 to 1.12 over 12 M steps, noise too large to balance with.
    #[arg(long, default_value_t = 0.0)]
    entropy: f32,
    /// Initial log-std of the Gaussian policy (0 = std 1.0, as the reference setup).
    #[arg(long, allow_hyphen_values = true)]
    init_log_std: Option<f32>,
    /// Ceiling on the policy's std, applied before every rollout (also to a resumed run's):
    /// a late fine-tune with less exploration noise, closer to the mean the runtime acts on.
    #[arg(long)]
    max_std: Option<f32>,
    /// Start from this trained policy (a plain-MLP ONNX, e.g. the shipped one) instead of fresh
    /// weights: its actor and observation normaliser, a fresh critic, the log-std of
    /// --init-log-std. The curve and the step count start at 0. Not with --resume.
    #[arg(long)]
    init_policy: Option<PathBuf>,
    /// Iterations at the start of the run in which only the critic learns (default: 200 with
    /// --init-policy, whose fresh critic's first advantages are noise; else 0; a resumed run:
    /// the checkpoint's). Counted from the run's first iteration, a resumed run's too.
    #[arg(long)]
    critic_warmup: Option<usize>,
    /// Adam's learning rate at iteration 0, decaying linearly to 30 % of it over 800
    /// iterations, then held (default 3e-4; a resumed run: the checkpoint's). A fine-tune from
    /// --init-policy wants the rate the run it continues ended at (9e-5 for the default).
    #[arg(long)]
    lr: Option<f64>,
    /// The critic's learning rate, on the same decay (default: --lr's; a resumed run: the
    /// checkpoint's). For a fine-tune from --init-policy: a small actor rate with a fresh
    /// critic at a fresh run's rate (BENCHMARKS.md "A torso-height term").
    #[arg(long)]
    critic_lr: Option<f64>,
    /// Write the ONNX, the curve and the checkpoint every this many iterations.
    #[arg(long, default_value_t = 10)]
    save_every: usize,
}

pub fn run(cmd: Train) -> anyhow::Result<()> {
    match cmd {
        Train::Frn(args) => frn::run(args),
        Train::Bskn(args) => bskn::run(args),
        Train::Curve { csv, png } => {
            let png = png.unwrap_or_else(|| csv.with_extension("png"));
            let header = std::fs::read_to_string(&csv)
                .with_context(|| format!("reading {}", csv.display()))?;
            if header.starts_with(BSKN_HEADER) {
                plot_bskn_curve(&csv, &png)?;
            } else {
                plot_curve(&csv, &png)?;
            }
            eprintln!("wrote {}", png.display());
            Ok(())
        }
    }
}

/// A fresh run's learning rate (STACK.md A8's working set).
const DEFAULT_LR: f64 = 3e-4;
/// Critic-only iterations after a warm start (1.9 M steps at 24 × 400). A fine-tune of the
/// shipped BSKN with 20 lost play fast (training fall share 0.67 → 0.80 in 4.4 M steps); with
/// 200 (and the normaliser held, `WARM_NORM_COUNT`) its curve held level (BENCHMARKS.md).
const DEFAULT_CRITIC_WARMUP: usize = 200;

/// Keys the shared loop adds to the run's checkpoint state.
const STARTED_FROM: &str = "started_from";
const LR: &str = "lr";
const CRITIC_LR: &str = "critic_lr";
const CRITIC_WARMUP: &str = "critic_warmup";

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
trait Run<T: Task> {
    /// The curve CSV's header.
    const HEADER: &'static str;
    /// The network's name in the ONNX doc string and the messages.
    const NAME: &'static str;
    /// Called once per iteration: reads (and resets) the environments' episode records,
    /// returns the CSV fields after the common ones and a progress message.
    fn iteration(&mut self, trainer: &mut Trainer<T>, stats: &IterationStats) -> (String, String);
    /// The run's own state for the checkpoint.
    fn checkpoint_state(&self) -> serde_json::Value;
    /// Restores what `checkpoint_state` saved.
    fn resume(&mut self, state: &serde_json::Value);
    /// Redraws the curve PNG from the CSV.
    fn plot(csv: &Path, png: &Path) -> anyhow::Result<()>;
}

/// Validated common settings and the trainer built from them.
fn trainer<T: Task>(
    common: &CommonArgs,
    default_steps: u64,
    init_log_std: f32,
    make_env: impl FnMut(usize, std::sync::Arc<std::sync::Mutex<tinker_train::env::Sampler>>) -> Env<T>,
) -> anyhow::Result<(Trainer<T>, u64)> {
    ensure!(
        common.envs >= 1 && common.envs <= 256,
        "--envs must be in 1..=256"
    );
    let steps = common.steps.unwrap_or(default_steps);
    ensure!(steps >= 1, "--steps must be positive");
    ensure!(
        common.entropy.is_finite() && common.entropy >= 0.0,
        "--entropy must be finite and ≥ 0"
    );
    let init_log_std = common.init_log_std.unwrap_or(init_log_std);
    ensure!(
        init_log_std.is_finite() && (-5.0..=2.0).contains(&init_log_std),
        "--init-log-std must be in [-5, 2]"
    );
    if let Some(max_std) = common.max_std {
        ensure!(
            max_std.is_finite() && (0.01..=5.0).contains(&max_std),
            "--max-std must be in [0.01, 5], got {max_std}"
        );
    }
    for (option, lr) in [("--lr", common.lr), ("--critic-lr", common.critic_lr)] {
        if let Some(lr) = lr {
            ensure!(
                lr.is_finite() && lr > 0.0 && lr <= 0.01,
                "{option} must be in (0, 0.01], got {lr}"
            );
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
    if steps < (ppo.envs * ppo.horizon) as u64 {
        // Smoke runs: one short iteration.
        ppo.horizon = (steps as usize / ppo.envs).max(8);
    }
    let mut trainer = Trainer::new(ppo, make_env).map_err(anyhow::Error::msg)?;
    if let Some(path) = &common.init_policy {
        let policy = load_plain_mlp(
            path,
            "--init-policy",
            "only this project's own exports warm-start",
        )?;
        trainer
            .warm_start(&policy)
            .with_context(|| format!("--init-policy {}", path.display()))?;
        eprintln!(
            "warm start from {} (critic alone for {} iterations)",
            path.display(),
            trainer.config.critic_warmup
        );
    }
    Ok((trainer, steps))
}

/// Where a run writes: the ONNX policy, the curve CSV and PNG, the checkpoint directory.
struct RunFiles {
    out: PathBuf,
    csv: PathBuf,
    png: PathBuf,
    ckpt: PathBuf,
}

impl RunFiles {
    /// The paths from the options (the curve and checkpoint beside `--out` unless given),
    /// checked before any work: a run starts from a policy or from its checkpoint, not both,
    /// and must not overwrite the policy it starts from.
    fn new(common: &CommonArgs, default_out: &str) -> anyhow::Result<Self> {
        ensure!(
            !(common.resume && common.init_policy.is_some()),
            "--init-policy starts a new run; --resume carries on a checkpoint: give one of them"
        );
        let out = common
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from(default_out));
        if let Some(init) = &common.init_policy
            && same_file(init, &out)
        {
            anyhow::bail!(
                "--out {} is the --init-policy file: the run would overwrite what it starts from (and its curve); give another --out",
                out.display()
            );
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

/// The training loop every network shares: iterate, log the curve, save the ONNX, the curve
/// PNG and the checkpoint every `save_every` iterations and at the end.
fn train_loop<T: Task, R: Run<T>>(
    mut trainer: Trainer<T>,
    mut run: R,
    common: &CommonArgs,
    steps: u64,
    files: RunFiles,
) -> anyhow::Result<()> {
    let RunFiles {
        out,
        csv: csv_path,
        png: png_path,
        ckpt: ckpt_dir,
    } = files;
    let out = out.as_path();
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    // What the run started from, carried in the checkpoint so a resumed fine-tune's ONNX
    // still says it is one (None: fresh weights).
    let mut started_from = common.init_policy.as_ref().map(|p| {
        let doc = model_doc(p).unwrap_or_default();
        format!("{} ({doc})", p.display())
    });
    let mut csv = if common.resume {
        let state = trainer
            .load_checkpoint(&ckpt_dir)
            .with_context(|| format!("resuming from {}", ckpt_dir.display()))?;
        run.resume(&state);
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
        eprintln!(
            "resumed {} at {} env steps, iteration {}",
            ckpt_dir.display(),
            trainer.env_steps,
            trainer.iteration,
        );
        let text = std::fs::read_to_string(&csv_path)
            .with_context(|| format!("reading {}", csv_path.display()))?;
        let (text, dropped) = resumed_curve(&text, R::HEADER, trainer.iteration as u64);
        std::fs::write(&csv_path, text)
            .with_context(|| format!("rewriting {}", csv_path.display()))?;
        if dropped > 0 {
            eprintln!(
                "dropped {dropped} rows of {} past the checkpoint's iteration {} (they run again)",
                csv_path.display(),
                trainer.iteration
            );
        }
        std::fs::OpenOptions::new()
            .append(true)
            .open(&csv_path)
            .with_context(|| format!("appending to {}", csv_path.display()))?
    } else {
        let mut f = std::fs::File::create(&csv_path)
            .with_context(|| format!("creating {}", csv_path.display()))?;
        writeln!(f, "{}", R::HEADER)?;
        f
    };

    let bar = indicatif::ProgressBar::new(steps);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} steps {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_position(trainer.env_steps.min(steps));
    let save = |trainer: &Trainer<T>, run: &R| -> anyhow::Result<()> {
        let layers = trainer
            .net
            .actor_dense()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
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
        let bytes = mlp_to_onnx(&layers, &trainer.norm.mean_f32(), &trainer.norm.std(), &doc);
        std::fs::write(out, bytes).with_context(|| format!("writing {}", out.display()))?;
        trainer
            .save_checkpoint(&ckpt_dir, state)
            .with_context(|| format!("writing the checkpoint {}", ckpt_dir.display()))?;
        R::plot(&csv_path, &png_path)
    };
    while trainer.env_steps < steps {
        let stats = trainer.iterate().map_err(anyhow::Error::msg)?;
        let (fields, message) = run.iteration(&mut trainer, &stats);
        writeln!(
            csv,
            "{},{},{:.1},{:.0},{:.4},{:.2},{},{fields}",
            stats.iteration,
            stats.env_steps,
            stats.wall_s,
            stats.steps_per_s,
            stats.mean_reward_per_step,
            stats.mean_episode_return,
            stats.episodes,
        )?;
        csv.flush()?;
        bar.set_position(stats.env_steps.min(steps));
        let message = format!(
            "{:.0} steps/s, reward/step {:.3}, {message}, std {:.2}",
            stats.steps_per_s, stats.mean_reward_per_step, stats.mean_std
        );
        if bar.is_hidden() {
            eprintln!(
                "iter {} steps {} {message}",
                stats.iteration, stats.env_steps
            );
        } else {
            bar.set_message(message);
        }
        if stats.iteration % common.save_every.max(1) == 0 {
            save(&trainer, &run)?;
        }
    }
    save(&trainer, &run)?;
    bar.finish();
    eprintln!(
        "wrote {}, {}, {} and {}",
        out.display(),
        csv_path.display(),
        png_path.display(),
        ckpt_dir.display()
    );
    Ok(())
}

/// A frozen policy for a training environment (the other network of a hand-over, an opponent's):
/// a plain-MLP ONNX, loaded for the fast in-process path.
pub(super) fn load_frozen(path: &Path) -> anyhow::Result<MlpPolicy> {
    let mlp = load_plain_mlp(path, "loading", "a frozen policy must be one")?;
    Ok(MlpPolicy::new(path.display().to_string(), mlp))
}

/// A plain-MLP ONNX (this project's own 58 → … → 10 export, which the trainers run in process),
/// or an error naming `role` and the file, saying `why` a plain one is needed.
fn load_plain_mlp(path: &Path, role: &str, why: &str) -> anyhow::Result<Mlp> {
    load_mlp(path)
        .with_context(|| format!("{role} {}", path.display()))?
        .with_context(|| {
            format!(
                "{role} {}: not a plain 58 → … → 10 MLP ({why})",
                path.display()
            )
        })
}
