//! `tinker train frn`: PPO for the fall-recovery network, with the assist-force curriculum;
//! writes the ONNX policy, the reward curve (CSV + PNG) and resumable checkpoints.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, ensure};
use tinker_sim::SimWorld;
use tinker_train::curriculum::{Assist, AssistCurriculum};
use tinker_train::env::Env;
use tinker_train::export::mlp_to_onnx;
use tinker_train::frn::{FrnTask, Start};
use tinker_train::ppo::{PpoConfig, Trainer};

use super::SimOptions;

#[derive(clap::Subcommand, Debug)]
pub enum Train {
    /// The fall-recovery network (FRN).
    Frn(FrnArgs),
    /// Redraw a training curve PNG from its CSV (e.g. after trimming or merging runs).
    Curve {
        /// The curve CSV `tinker train frn` wrote.
        csv: PathBuf,
        /// The PNG to write (default: the CSV's path with .png).
        png: Option<PathBuf>,
    },
}

#[derive(clap::Args, Debug)]
pub struct FrnArgs {
    #[command(flatten)]
    sim: SimOptions,
    /// Environment steps to train for (in total, counting a resumed run's steps).
    #[arg(long, default_value_t = 8_000_000)]
    steps: u64,
    /// Parallel environments.
    #[arg(long, default_value_t = 24)]
    envs: usize,
    /// Where to write the policy.
    #[arg(long, default_value = "assets/policies/frn.onnx")]
    out: PathBuf,
    /// Reward curve CSV (default: next to --out, `<name>_curve.csv`; the PNG beside it).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Checkpoint directory (default: next to --out, `<name>_ckpt/`).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Resume from the checkpoint directory, appending to the curve.
    #[arg(long)]
    resume: bool,
    /// Initial assist force, N.
    #[arg(long, default_value_t = 90.0)]
    assist: f32,
    /// Assist step, N: down when a start's success rate over its last 20 episodes exceeds
    /// --promote-at, up (to --assist at most) when it is below 0.2.
    #[arg(long, default_value_t = 10.0)]
    assist_step: f32,
    /// Success rate (up, and held 1 s by the stand) over a start's last 20 episodes that
    /// lowers its assist.
    #[arg(long, default_value_t = 0.8)]
    promote_at: f64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Entropy bonus coefficient (on Σ log-std). 0: run 1 with 0.005 saw the std grow from 1.0
    /// to 1.12 over 12 M steps, noise too large to balance with.
    #[arg(long, default_value_t = 0.0)]
    entropy: f32,
    /// Initial log-std of the Gaussian policy (0 = std 1.0, as the reference setup).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    init_log_std: f32,
    /// Cost per step while the posture test says fallen (0 keeps the paper's reward plus the
    /// height and standing terms; see train/src/frn.rs).
    #[arg(long, default_value_t = 0.0)]
    fallen_cost: f32,
    /// Write the ONNX, the curve and the checkpoint every this many iterations.
    #[arg(long, default_value_t = 10)]
    save_every: usize,
}

pub fn run(cmd: Train) -> anyhow::Result<()> {
    match cmd {
        Train::Frn(args) => frn(args),
        Train::Curve { csv, png } => {
            let png = png.unwrap_or_else(|| csv.with_extension("png"));
            plot_curve(&csv, &png)?;
            eprintln!("wrote {}", png.display());
            Ok(())
        }
    }
}

const CSV_HEADER: &str = "iteration,env_steps,wall_s,steps_per_s,mean_reward_per_action,mean_episode_return,episodes,standing_share,assist_n,mean_std,success_rate,assist_knock_down,assist_roll_pos,assist_roll_neg,assist_pitch_pos,assist_pitch_neg";

/// `dir/<stem of out><suffix>`.
fn beside(out: &Path, suffix: &str) -> PathBuf {
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("policy");
    out.with_file_name(format!("{stem}{suffix}"))
}

fn frn(args: FrnArgs) -> anyhow::Result<()> {
    ensure!(
        args.envs >= 1 && args.envs <= 256,
        "--envs must be in 1..=256"
    );
    ensure!(args.steps >= 1, "--steps must be positive");
    ensure!(
        args.assist.is_finite() && (0.0..96.0).contains(&args.assist),
        "--assist must be in [0, 96) N (the robot weighs 96.9 N)"
    );
    ensure!(
        args.entropy.is_finite() && args.entropy >= 0.0,
        "--entropy must be finite and ≥ 0"
    );
    ensure!(
        args.fallen_cost.is_finite() && (0.0..=10.0).contains(&args.fallen_cost),
        "--fallen-cost must be in [0, 10]"
    );
    ensure!(
        args.init_log_std.is_finite() && (-5.0..=2.0).contains(&args.init_log_std),
        "--init-log-std must be in [-5, 2]"
    );
    let model = args.sim.load_model()?;
    let config = args.sim.load_config()?;
    let assist = Assist::new(args.assist);
    let mut ppo = PpoConfig {
        envs: args.envs,
        seed: args.seed,
        entropy_coef: args.entropy,
        init_log_std: args.init_log_std,
        ..PpoConfig::default()
    };
    if args.steps < (ppo.envs * ppo.horizon) as u64 {
        // Smoke runs: one short iteration.
        ppo.horizon = (args.steps as usize / ppo.envs).max(8);
    }
    let mut trainer = Trainer::new(ppo.clone(), |i, sampler| {
        let world = SimWorld::new(&model, &config).expect("world builds from a validated model");
        Env::new(
            world,
            {
                let mut task = FrnTask::new(assist.clone());
                task.fallen_cost = args.fallen_cost;
                task
            },
            sampler,
            1000,
            args.seed * 7919 + i as u64,
        )
    })
    .map_err(anyhow::Error::msg)?;

    if let Some(dir) = args.out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let csv_path = args
        .csv
        .clone()
        .unwrap_or_else(|| beside(&args.out, "_curve.csv"));
    let png_path = csv_path.with_extension("png");
    let ckpt_dir = args
        .checkpoint
        .clone()
        .unwrap_or_else(|| beside(&args.out, "_ckpt"));
    let mut csv = if args.resume {
        let curriculum = trainer
            .load_checkpoint(&ckpt_dir)
            .with_context(|| format!("resuming from {}", ckpt_dir.display()))?;
        match curriculum["assist_per_start"].as_array() {
            Some(per) if per.len() == Start::ALL.len() => {
                for (start, v) in Start::ALL.iter().zip(per) {
                    assist.set(*start, v.as_f64().unwrap_or(0.0) as f32);
                }
            }
            _ => {
                let n = curriculum["assist_n"].as_f64().unwrap_or(0.0) as f32;
                Start::ALL.iter().for_each(|s| assist.set(*s, n));
            }
        }
        eprintln!(
            "resumed {} at {} env steps, iteration {}, assist {:?} N",
            ckpt_dir.display(),
            trainer.env_steps,
            trainer.iteration,
            assist.all()
        );
        // A curve from an older build keeps its rows under today's header (new columns last).
        let text = std::fs::read_to_string(&csv_path)
            .with_context(|| format!("reading {}", csv_path.display()))?;
        if text.lines().next() != Some(CSV_HEADER) {
            let rows: Vec<&str> = text.lines().skip(1).collect();
            std::fs::write(&csv_path, format!("{CSV_HEADER}\n{}\n", rows.join("\n")))
                .with_context(|| format!("rewriting {}", csv_path.display()))?;
        }
        std::fs::OpenOptions::new()
            .append(true)
            .open(&csv_path)
            .with_context(|| format!("appending to {}", csv_path.display()))?
    } else {
        let mut f = std::fs::File::create(&csv_path)
            .with_context(|| format!("creating {}", csv_path.display()))?;
        writeln!(f, "{CSV_HEADER}")?;
        f
    };

    let bar = indicatif::ProgressBar::new(args.steps);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} steps {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_position(trainer.env_steps.min(args.steps));
    let mut curriculum = AssistCurriculum::new(
        assist.clone(),
        args.promote_at,
        args.assist_step,
        args.assist,
    );
    let save = |trainer: &Trainer<FrnTask>, assist: &Assist| -> anyhow::Result<()> {
        let assist_n = assist.mean();
        let layers = trainer
            .net
            .actor_dense()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let doc = format!(
            "Tinker FRN, PPO, {} env steps, assist at save {assist_n} N",
            trainer.env_steps
        );
        let bytes = mlp_to_onnx(&layers, &trainer.norm.mean_f32(), &trainer.norm.std(), &doc);
        std::fs::write(&args.out, bytes)
            .with_context(|| format!("writing {}", args.out.display()))?;
        trainer
            .save_checkpoint(
                &ckpt_dir,
                serde_json::json!({ "assist_n": assist_n, "assist_per_start": assist.all() }),
            )
            .with_context(|| format!("writing the checkpoint {}", ckpt_dir.display()))?;
        plot_curve(&csv_path, &png_path)
    };
    while trainer.env_steps < args.steps {
        let stats = trainer.iterate().map_err(anyhow::Error::msg)?;
        // The iteration's figures, read from every environment and reset for the next one.
        let current = assist.mean();
        let (mut standing, mut total) = (0u64, 0u64);
        let (mut ended, mut succeeded) = (0usize, 0usize);
        for e in &mut trainer.envs {
            standing += std::mem::take(&mut e.task.standing_steps);
            total += std::mem::take(&mut e.task.steps);
            e.outcomes.clear();
            for (start, ok) in e.task.ended.drain(..) {
                ended += 1;
                succeeded += ok as usize;
                curriculum.record(start, ok);
            }
        }
        let share = standing as f64 / total.max(1) as f64;
        let success = succeeded as f64 / ended.max(1) as f64;
        let per = assist.all();
        writeln!(
            csv,
            "{},{},{:.1},{:.0},{:.4},{:.2},{},{:.3},{:.1},{:.3},{:.3},{},{},{},{},{}",
            stats.iteration,
            stats.env_steps,
            stats.wall_s,
            stats.steps_per_s,
            stats.mean_reward_per_step,
            stats.mean_episode_return,
            stats.episodes,
            share,
            current,
            stats.mean_std,
            success,
            per[0],
            per[1],
            per[2],
            per[3],
            per[4]
        )?;
        csv.flush()?;
        bar.set_position(stats.env_steps.min(args.steps));
        bar.set_message(format!(
            "{:.0} steps/s, reward/action {:.3}, standing {:.2}, success {:.2}, assist {per:?} N",
            stats.steps_per_s, stats.mean_reward_per_step, share, success
        ));
        if bar.is_hidden() {
            eprintln!(
                "iter {} steps {} {:.0}/s reward/action {:.3} standing {:.2} success {:.2} ({ended}) assist {per:?} N std {:.2}",
                stats.iteration,
                stats.env_steps,
                stats.steps_per_s,
                stats.mean_reward_per_step,
                share,
                success,
                stats.mean_std
            );
        }
        if stats.iteration % args.save_every.max(1) == 0 {
            save(&trainer, &assist)?;
        }
    }
    save(&trainer, &assist)?;
    bar.finish();
    eprintln!(
        "wrote {}, {}, {} and {}",
        args.out.display(),
        csv_path.display(),
        png_path.display(),
        ckpt_dir.display()
    );
    Ok(())
}

/// The paper's Fig. 5 from the curve CSV: reward per step and the assist force over env steps.
pub fn plot_curve(csv: &Path, png: &Path) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(csv).with_context(|| format!("reading {}", csv.display()))?;
    let mut reward = Vec::new();
    let mut assist = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok());
        if let (Some(steps), Some(r), Some(a)) = (num(1), num(4), num(8)) {
            reward.push((steps, r));
            assist.push((steps, a));
        }
    }
    crate::plot::training_curve(
        png,
        "FRN training: mean reward per policy action and assist force",
        "mean reward per action",
        &reward,
        Some(("assist force (N)", &assist)),
    )
    .with_context(|| format!("writing {}", png.display()))
}
