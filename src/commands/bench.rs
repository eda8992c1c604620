//! `tinker bench …`: measurements that print figures (never timed tests).

use std::time::Instant;

use anyhow::ensure;
use serde::Serialize;
use tinker_sim::SimWorld;

use super::{SimOptions, print_json};

#[derive(clap::Subcommand, Debug)]
pub enum Bench {
    /// Physics speed: steps per second and real-time factor for one robot standing.
    Physics(PhysicsArgs),
    /// Control-loop latency: every hop of the real two-process loop, plus same-run baselines.
    Latency(super::latency::Args),
    /// Training speed per task: env steps/s end to end and where the time goes.
    Train(super::bench_train::TrainBenchArgs),
    /// The far end of a baseline ping-pong (started by `bench latency`).
    #[command(hide = true)]
    Peer(PeerArgs),
}

#[derive(clap::Args, Debug)]
pub struct PeerArgs {
    #[arg(long, value_enum)]
    transport: super::pingpong::Transport,
    #[arg(long)]
    tag: String,
    #[arg(long)]
    port: Option<u16>,
}

#[derive(clap::Args, Debug)]
pub struct PhysicsArgs {
    #[command(flatten)]
    sim: SimOptions,
    /// Simulated seconds per repetition.
    #[arg(long, default_value_t = 30.0)]
    seconds: f64,
    /// Repetitions (a fresh world each).
    #[arg(long, default_value_t = 3)]
    repeat: u32,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct PhysicsReport {
    scene: &'static str,
    dt_s: f64,
    solver_iterations: usize,
    internal_pgs_iterations: usize,
    steps_per_repeat: u64,
    repeats: u32,
    /// Per-step wall time over all repetitions, µs.
    step_us_p50: f64,
    step_us_p99: f64,
    step_us_max: f64,
    /// Whole-run throughput of each repetition.
    steps_per_s: Vec<f64>,
    steps_per_s_median: f64,
    real_time_factor_median: f64,
    world_build_ms_median: f64,
}

pub fn run(bench: Bench) -> anyhow::Result<()> {
    match bench {
        Bench::Physics(args) => physics(args),
        Bench::Latency(args) => super::latency::run(args),
        Bench::Train(args) => super::bench_train::run(args),
        Bench::Peer(args) => super::pingpong::peer(args.transport, &args.tag, args.port),
    }
}

/// The middle value (the upper of the two for an even count); sorts `v` in place.
pub(crate) fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * q).round() as usize;
    sorted[i]
}

fn physics(args: PhysicsArgs) -> anyhow::Result<()> {
    ensure!(args.repeat >= 1, "--repeat must be at least 1");
    ensure!(
        args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 3600.0,
        "--seconds must be in (0, 3600], got {}",
        args.seconds
    );
    let model = args.sim.load_model()?;
    let config = args.sim.load_config()?;
    let dt = config.physics.dt;
    let steps = (args.seconds / dt).round() as u64;
    let mut step_us = Vec::with_capacity((steps * args.repeat as u64) as usize);
    let mut rates = Vec::new();
    let mut builds = Vec::new();
    for _ in 0..args.repeat {
        let t = Instant::now();
        let mut world = SimWorld::new(&model, &config)?;
        builds.push(t.elapsed().as_secs_f64() * 1e3);
        let run = Instant::now();
        for _ in 0..steps {
            let s = Instant::now();
            world.step();
            step_us.push(s.elapsed().as_secs_f64() * 1e6);
        }
        rates.push(steps as f64 / run.elapsed().as_secs_f64());
    }
    step_us.sort_by(f64::total_cmp);
    let steps_per_s_median = median(&mut rates.clone());
    let report = PhysicsReport {
        scene: "one robot standing (nominal crouch, servos holding)",
        dt_s: dt,
        solver_iterations: config.physics.solver_iterations,
        internal_pgs_iterations: config.physics.internal_pgs_iterations,
        steps_per_repeat: steps,
        repeats: args.repeat,
        step_us_p50: percentile(&step_us, 0.5),
        step_us_p99: percentile(&step_us, 0.99),
        step_us_max: *step_us.last().expect("at least one step"),
        steps_per_s: rates,
        steps_per_s_median,
        real_time_factor_median: steps_per_s_median * dt,
        world_build_ms_median: median(&mut builds),
    };
    if args.json {
        return print_json(&report);
    }
    println!(
        "{}: {} x {} steps at dt {} s ({} iterations, {} PGS)",
        report.scene,
        report.repeats,
        report.steps_per_repeat,
        report.dt_s,
        report.solver_iterations,
        report.internal_pgs_iterations
    );
    println!(
        "step wall time p50 {:.1} µs, p99 {:.1} µs, max {:.0} µs",
        report.step_us_p50, report.step_us_p99, report.step_us_max
    );
    println!(
        "throughput median {:.0} steps/s = {:.0}x real time; world build {:.2} ms",
        report.steps_per_s_median, report.real_time_factor_median, report.world_build_ms_median
    );
    Ok(())
}
