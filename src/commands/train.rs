//! `tinker train frn`: PPO for the fall-recovery network, with the assist-force curriculum;
//! writes the ONNX policy, the reward curve (CSV + PNG) and resumable checkpoints.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, ensure};
use tinker_sim::SimWorld;
use tinker_train::env::Env;
use tinker_train::export::mlp_to_onnx;
use tinker_train::frn::{Assist, FrnTask};
use tinker_train::ppo::{PpoConfig, Trainer};

use super::SimOptions;

#[derive(clap::Subcommand, Debug)]
pub enum Train {
    /// The fall-recovery network (FRN).
    Frn(FrnArgs),
}

#[derive(clap::Args, Debug)]
pub struct FrnArgs {
    #[command(flatten)]
    sim: SimOptions,
    /// Environment steps to train for.
    #[arg(long, default_value_t = 8_000_000)]
    steps: u64,
    /// Parallel environments.
    #[arg(long, default_value_t = 24)]
    envs: usize,
    /// Where to write the policy.
    #[arg(long, default_value = "assets/policies/frn.onnx")]
    out: PathBuf,
    /// Reward curve CSV (default: next to --out, `<name>_curve.csv`).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Initial assist force, N.
    #[arg(long, default_value_t = 90.0)]
    assist: f32,
    /// Assist decrement when an iteration's upright share exceeds --promote-at, N.
    #[arg(long, default_value_t = 10.0)]
    assist_step: f32,
    /// Upright share (steps with u·v > 0.9) that lowers the assist.
    #[arg(long, default_value_t = 0.7)]
    promote_at: f64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the ONNX and the curve every this many iterations.
    #[arg(long, default_value_t = 10)]
    save_every: usize,
}

pub fn run(cmd: Train) -> anyhow::Result<()> {
    match cmd {
        Train::Frn(args) => frn(args),
    }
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
    let model = args.sim.load_model()?;
    let config = args.sim.load_config()?;
    let assist = Assist::new(args.assist);
    let mut ppo = PpoConfig {
        envs: args.envs,
        seed: args.seed,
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
            FrnTask::new(assist.clone()),
            sampler,
            1000,
            args.seed * 7919 + i as u64,
        )
    })
    .map_err(anyhow::Error::msg)?;

    if let Some(dir) = args.out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let csv_path = args.csv.clone().unwrap_or_else(|| {
        let stem = args
            .out
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("policy");
        args.out.with_file_name(format!("{stem}_curve.csv"))
    });
    let mut csv = std::fs::File::create(&csv_path)
        .with_context(|| format!("creating {}", csv_path.display()))?;
    writeln!(
        csv,
        "iteration,env_steps,wall_s,steps_per_s,mean_reward_per_step,mean_episode_return,episodes,upright_share,assist_n,mean_std"
    )?;

    let bar = indicatif::ProgressBar::new(args.steps);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} steps {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let save = |trainer: &Trainer<FrnTask>, assist_n: f32| -> anyhow::Result<()> {
        let layers = trainer
            .net
            .actor_dense()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let doc = format!(
            "Tinker FRN, PPO, {} env steps, assist at save {assist_n} N",
            trainer.env_steps
        );
        let bytes = mlp_to_onnx(&layers, &trainer.norm.mean_f32(), &trainer.norm.std(), &doc);
        std::fs::write(&args.out, bytes).with_context(|| format!("writing {}", args.out.display()))
    };
    while trainer.env_steps < args.steps {
        let stats = trainer.iterate().map_err(anyhow::Error::msg)?;
        let (mut up, mut total) = (0u64, 0u64);
        for e in &mut trainer.envs {
            up += e.task.upright_steps;
            total += e.task.steps;
            e.task.upright_steps = 0;
            e.task.steps = 0;
        }
        let share = up as f64 / total.max(1) as f64;
        let current = assist.get();
        writeln!(
            csv,
            "{},{},{:.1},{:.0},{:.4},{:.2},{},{:.3},{:.1},{:.3}",
            stats.iteration,
            stats.env_steps,
            stats.wall_s,
            stats.steps_per_s,
            stats.mean_reward_per_step,
            stats.mean_episode_return,
            stats.episodes,
            share,
            current,
            stats.mean_std
        )?;
        csv.flush()?;
        if share > args.promote_at && current > 0.0 {
            assist.set((current - args.assist_step).max(0.0));
        }
        bar.set_position(stats.env_steps.min(args.steps));
        bar.set_message(format!(
            "{:.0} steps/s, reward/step {:.3}, upright {:.2}, assist {:.0} N",
            stats.steps_per_s, stats.mean_reward_per_step, share, current
        ));
        if !bar.is_hidden() {
        } else {
            eprintln!(
                "iter {} steps {} {:.0}/s reward/step {:.3} upright {:.2} assist {:.0} N std {:.2}",
                stats.iteration,
                stats.env_steps,
                stats.steps_per_s,
                stats.mean_reward_per_step,
                share,
                current,
                stats.mean_std
            );
        }
        if stats.iteration % args.save_every.max(1) == 0 {
            save(&trainer, assist.get())?;
        }
    }
    save(&trainer, assist.get())?;
    bar.finish();
    eprintln!("wrote {} and {}", args.out.display(), csv_path.display());
    Ok(())
}
