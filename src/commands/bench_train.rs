//! `tinker bench train`: the trainer's speed and where its time goes, per task (the library's
//! `tinker_train::bench`); prints the figures, the summary or one JSON object.

use std::path::PathBuf;

use serde::Serialize;
use tinker_train::bench::{BenchOptions, BenchTask, TaskBench, bench_task};
use tinker_train::run::RunOptions;

use super::train::Terminal;
use super::{SimOptions, print_json};

#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskChoice {
    Frn,
    Bskn,
    Both,
}

#[derive(clap::Args, Debug)]
pub struct TrainBenchArgs {
    #[command(flatten)]
    sim: SimOptions,
    /// Which network's training to time.
    #[arg(long, value_enum, default_value_t = TaskChoice::Both)]
    task: TaskChoice,
    /// Wall-clock seconds of training per task (the iteration under way is finished).
    #[arg(long, default_value_t = 60.0)]
    wall_seconds: f64,
    /// Parallel environments.
    #[arg(long, default_value_t = 24)]
    envs: usize,
    /// Start from this trained policy (plain-MLP ONNX) instead of fresh weights.
    #[arg(long)]
    init_policy: Option<PathBuf>,
    /// Passes over each rollout in the PPO update (default: the trainer's, 4).
    #[arg(long)]
    epochs: Option<usize>,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Report {
    #[serde(skip_serializing_if = "Option::is_none")]
    frn: Option<TaskBench>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bskn: Option<TaskBench>,
    machine: tinker_lab::machine::Machine,
}

pub fn run(args: TrainBenchArgs) -> anyhow::Result<()> {
    let common = RunOptions {
        envs: args.envs,
        init_policy: args.init_policy.clone(),
        epochs: args.epochs,
        ..RunOptions::new(args.sim.load_model()?, args.sim.load_config()?)
    };
    let options = BenchOptions {
        common,
        wall_seconds: args.wall_seconds,
        scratch: std::env::temp_dir().join(format!("tinker-bench-train-{}", std::process::id())),
    };
    let mut terminal = Terminal::quiet();
    let mut bench = |task| bench_task(task, &options, &mut terminal);
    let frn = matches!(args.task, TaskChoice::Frn | TaskChoice::Both)
        .then(|| bench(BenchTask::Frn))
        .transpose()?;
    let bskn = matches!(args.task, TaskChoice::Bskn | TaskChoice::Both)
        .then(|| bench(BenchTask::Bskn))
        .transpose()?;
    let _ = std::fs::remove_dir_all(&options.scratch);
    let report = Report {
        frn,
        bskn,
        machine: tinker_lab::machine::Machine::this(),
    };
    if args.json {
        return print_json(&report);
    }
    for (name, bench) in [("FRN", &report.frn), ("BSKN", &report.bskn)] {
        let Some(b) = bench else { continue };
        println!(
            "{name}: {:.0} env steps/s, {:.0} robot-steps/s (physics alone would allow {:.0} env steps/s); {} iterations, {} env steps in {:.1} s on {} threads, {} envs",
            b.env_steps_per_s,
            b.robot_steps_per_s,
            b.physics_cap_env_steps_per_s,
            b.iterations,
            b.env_steps,
            b.wall_s,
            b.threads,
            b.envs
        );
        let shares: Vec<String> = b
            .shares
            .0
            .iter()
            .map(|(phase, share)| format!("{phase} {:.1} %", share * 100.0))
            .collect();
        println!("  {}", shares.join(", "));
    }
    println!(
        "machine: {} ({} cores)",
        report.machine.cpu, report.machine.cores
    );
    Ok(())
}
