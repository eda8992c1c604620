//! `tinker sim`: the simulator process, playing the robot hardware on iceoryx2.

use std::time::Duration;

use anyhow::{Context, bail, ensure};
use tinker_controller::app::stop_flag;
use tinker_controller::transport::RobotPorts;
use tinker_shared::services::DEFAULT_ROBOT_ID;
use tinker_sim::SimWorld;
use tinker_sim::process::{self, SimPacing, SimRun};

use super::{SimOptions, print_json};

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    #[command(flatten)]
    pub sim: SimOptions,
    /// Robot id: the services are tinker/<id>/state and tinker/<id>/command.
    #[arg(long, default_value = DEFAULT_ROBOT_ID)]
    pub robot: String,
    /// Wait for the command answering each state before stepping (deterministic).
    #[arg(long, conflicts_with = "realtime")]
    pub lockstep: bool,
    /// Step on the wall clock, applying whatever command is newest (the default).
    #[arg(long)]
    pub realtime: bool,
    /// Simulated seconds to run. Default: until SIGINT/SIGTERM.
    #[arg(long)]
    pub seconds: Option<f64>,
    /// A push on the torso: TIME:JX,JY,JZ (sim seconds, impulse N·s, world frame). Repeatable.
    #[arg(long, value_name = "T:JX,JY,JZ")]
    pub push: Vec<String>,
    /// Lockstep: how long to wait for the controller's first answer, s.
    #[arg(long, default_value_t = 10.0)]
    pub startup_timeout: f64,
    /// Request SCHED_FIFO, mlockall and CPU affinity for the simulator (warns if refused).
    #[arg(long)]
    pub rt: bool,
    /// CPU to pin to with --rt.
    #[arg(long, default_value_t = 0)]
    pub cpu: usize,
    /// Realtime: look for commands every this many µs between steps.
    #[arg(long, default_value_t = 100)]
    pub poll_us: u64,
    /// Realtime: busy-poll for up to this many µs after each publish, until the answer arrives
    /// (times command arrival to the µs; 0 = never).
    #[arg(long, default_value_t = 0)]
    pub spin_window_us: u64,
    /// Include raw hop histograms in the report (for plots).
    #[arg(long)]
    pub hop_samples: bool,
    /// Print the final report as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Parses `T:JX,JY,JZ`.
pub fn parse_push(text: &str) -> anyhow::Result<(f64, [f64; 3])> {
    let (t, j) = text
        .split_once(':')
        .with_context(|| format!("push {text:?} is not TIME:JX,JY,JZ"))?;
    let t: f64 = t
        .trim()
        .parse()
        .with_context(|| format!("push time {t:?}"))?;
    let parts: Vec<f64> = j
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("push impulse {j:?}"))?;
    if parts.len() != 3 {
        bail!("push impulse {j:?} needs three components");
    }
    ensure!(
        t.is_finite() && t >= 0.0 && parts.iter().all(|v| v.is_finite() && v.abs() <= 100.0),
        "push {text:?}: time must be >= 0 and each impulse component within ±100 N·s"
    );
    Ok((t, [parts[0], parts[1], parts[2]]))
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let max_steps = match args.seconds {
        None => None,
        Some(s) if s.is_finite() && s > 0.0 && s <= 86_400.0 => Some(s),
        Some(s) => bail!("--seconds must be in (0, 86400], got {s}"),
    };
    ensure!(
        args.startup_timeout.is_finite() && args.startup_timeout > 0.0,
        "--startup-timeout must be positive"
    );
    let pushes = args
        .push
        .iter()
        .map(|p| parse_push(p))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let model = args.sim.load_model()?;
    let config = args.sim.load_config()?;
    let dt = config.physics.dt;
    let mut world = SimWorld::new(&model, &config)?;
    let stop = stop_flag().context("installing the signal handler")?;
    if args.rt {
        let setup = tinker_controller::clock::setup_realtime(80, Some(args.cpu));
        for (what, r) in [
            ("SCHED_FIFO 80", setup.sched_fifo.map(|_| ())),
            ("mlockall", setup.mlockall),
            ("CPU affinity", setup.affinity.map(|_| ())),
        ] {
            if let Err(e) = r {
                eprintln!("warning: simulator {what} refused ({e}); running without it");
            }
        }
    }
    let node = format!("tinker-sim-{}", std::process::id());
    let mut ports = RobotPorts::open(&args.robot, &node)?;
    let run = SimRun {
        pacing: if args.lockstep {
            SimPacing::Lockstep
        } else {
            SimPacing::Realtime
        },
        max_steps: max_steps.map(|s| (s / dt).round() as u64),
        startup_timeout: Duration::from_secs_f64(args.startup_timeout),
        answer_timeout: Duration::from_secs_f64(3.0 * dt),
        pushes,
        poll_ns: args.poll_us.max(1) * 1000,
        spin_window_ns: args.spin_window_us * 1000,
        hop_samples: args.hop_samples,
    };
    let report = process::run(&mut world, &mut ports, &run, &stop)?;
    if args.json {
        print_json(&report)
    } else {
        eprintln!("{report:?}");
        Ok(())
    }
}
