//! `tinker bench …`: measurements that print figures (never timed tests), over
//! `tinker_lab::bench` and `tinker_train::bench`.

use std::path::PathBuf;

use tinker_lab::bench::latency::{self, LatencyOptions};
use tinker_lab::bench::physics::{self, PhysicsOptions};
use tinker_lab::bench::pingpong::{self, Transport};

use super::{SimOptions, print_json, print_report};

#[derive(clap::Subcommand, Debug)]
pub enum Bench {
    /// Physics speed: steps per second and real-time factor for one robot standing.
    Physics(PhysicsArgs),
    /// Control-loop latency: every hop of the real two-process loop, plus same-run baselines.
    Latency(LatencyArgs),
    /// Training speed per task: env steps/s end to end and where the time goes.
    Train(super::bench_train::TrainBenchArgs),
    /// The far end of a baseline ping-pong (started by `bench latency`).
    #[command(hide = true)]
    Peer(PeerArgs),
}

fn transport(name: &str) -> Result<Transport, String> {
    Transport::from_arg(name).ok_or_else(|| {
        let names: Vec<&str> = Transport::ALL.iter().map(|t| t.arg()).collect();
        format!("one of {}", names.join(", "))
    })
}

#[derive(clap::Args, Debug)]
pub struct PeerArgs {
    #[arg(long, value_parser = transport)]
    transport: Transport,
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

#[derive(clap::Args, Debug)]
pub struct LatencyArgs {
    /// Seconds of the real loop (100 ticks per second).
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// SCHED_FIFO + mlockall + CPU affinity (sim on CPU 0, controller on CPU 1).
    #[arg(long)]
    rt: bool,
    /// Controller sleeps to 0.5 ms before each deadline, then spins.
    #[arg(long)]
    spin: bool,
    /// Run a CPU-load generator (one busy thread per core) during all measurements.
    #[arg(long)]
    load: bool,
    /// Round trips per polling baseline (blocking ones get a quarter).
    #[arg(long, default_value_t = 20_000)]
    round_trips: u64,
    /// Skip the baselines.
    #[arg(long)]
    no_baselines: bool,
    /// Tick a BSKN instead of the zero residual: the shipped one, or the given ONNX file.
    #[arg(long, value_name = "FILE", num_args = 0..=1)]
    bskn: Option<Option<PathBuf>>,
    /// Write the latency CDF of every hop and baseline to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Append a markdown table of the results to this file (e.g. BENCHMARKS.md).
    #[arg(long)]
    markdown: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn run(bench: Bench) -> anyhow::Result<()> {
    match bench {
        Bench::Physics(a) => print_report(
            &physics::run(PhysicsOptions {
                sim: a.sim.files(),
                seconds: a.seconds,
                repeat: a.repeat,
            })?,
            a.json,
        ),
        Bench::Latency(a) => {
            let report = latency::run(LatencyOptions {
                seconds: a.seconds,
                rt: a.rt,
                spin: a.spin,
                load: a.load,
                round_trips: a.round_trips,
                no_baselines: a.no_baselines,
                // `--bskn` alone: the shipped network (checked by the benchmark).
                bskn: a.bskn.map(|given| {
                    given.unwrap_or_else(|| {
                        tinker_lab::options::default_asset(tinker_controller::app::DEFAULT_BSKN)
                    })
                }),
                plot: a.plot,
                markdown: a.markdown,
            })?;
            if a.json {
                print_json(&report)
            } else {
                println!("{}", serde_json::to_string_pretty(&report)?);
                Ok(())
            }
        }
        Bench::Train(a) => super::bench_train::run(a),
        Bench::Peer(a) => pingpong::peer(a.transport, &a.tag, a.port),
    }
}
