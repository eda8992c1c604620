//! `tinker sim`: the simulator process's command line (the process: `tinker_lab::sim_process`).

use tinker_lab::sim_process::{self, FaultOptions, SimProcessOptions, SimProcessReport};
use tinker_shared::services::DEFAULT_ROBOT_ID;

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
    /// Lockstep: how long to wait for each answer after the first, s (default 3 control
    /// periods: a silent controller then meets the servo watchdog, as on a real bus). A match
    /// that must replay exactly on a loaded machine waits longer.
    #[arg(long)]
    pub answer_timeout: Option<f64>,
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
    #[command(flatten)]
    pub faults: FaultArgs,
    /// Play a 1v1 match: the soccer field with its ball and two robots, on the services of
    /// robot ids <robot>-0 (attacks +x) and <robot>-1, with the referee. The run ends at
    /// --seconds or when a robot reaches --goals-to-win.
    #[arg(long)]
    pub soccer: bool,
    /// Soccer: goals that win the match.
    #[arg(long, default_value_t = 3)]
    pub goals_to_win: u32,
    /// Soccer: a status line per wall second on stderr (score, time, each robot's posture and
    /// network).
    #[arg(long)]
    pub status: bool,
    /// Soccer: a `view {json}` line on stderr this often, ms (robots, ball, score): what the
    /// live view of `tinker match` draws.
    #[arg(long)]
    pub view_every_ms: Option<u64>,
    /// Soccer: seed of the kick-off jitter (±5 cm, ±3°) and the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Start the robot lying: back, front, left or right (the trainer's get-up starts, its
    /// body jittered by --seed); not with --soccer.
    #[arg(long, conflicts_with = "soccer")]
    pub lying: Option<tinker_sim::robot::lying::Lying>,
    /// Print the final report as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Fault injection in the simulator (see `tinker faults`). All drawn from `--fault-seed`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct FaultArgs {
    /// Drop each published state with this probability.
    #[arg(long, default_value_t = 0.0)]
    pub drop_states: f64,
    /// Send every state this many steps late.
    #[arg(long, default_value_t = 0)]
    pub delay_states: u32,
    /// Corrupt each state with this probability (NaN, Inf, huge, wrong layout, seq jump, rewind).
    #[arg(long, default_value_t = 0.0)]
    pub corrupt_states: f64,
    /// Gyro noise std, rad/s.
    #[arg(long, default_value_t = 0.0)]
    pub imu_noise: f64,
    /// Constant gyro bias, rad/s: BX,BY,BZ.
    #[arg(long, value_name = "BX,BY,BZ")]
    pub gyro_bias: Option<String>,
    /// Encoder noise std, rad.
    #[arg(long, default_value_t = 0.0)]
    pub encoder_noise: f64,
    /// Freeze joint J's encoder from sim time T on: J:T.
    #[arg(long, value_name = "J:T")]
    pub stuck_encoder: Option<String>,
    /// Motors deliver this share of their rated effort.
    #[arg(long, default_value_t = 1.0)]
    pub effort_scale: f64,
    /// This many random torso pushes (10 N·s sideways or 5 N·s fore-aft) at random times between
    /// 1 s and the run's midpoint.
    #[arg(long, default_value_t = 0)]
    pub random_pushes: u32,
    /// Seed of every injected fault (same seed, same faults).
    #[arg(long, default_value_t = 0)]
    pub fault_seed: u64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let json = args.json;
    let f = args.faults;
    let report = sim_process::run(SimProcessOptions {
        sim: args.sim.files(),
        robot: args.robot,
        lockstep: args.lockstep,
        realtime: args.realtime,
        seconds: args.seconds,
        push: args.push,
        startup_timeout: args.startup_timeout,
        answer_timeout: args.answer_timeout,
        rt: args.rt,
        cpu: args.cpu,
        poll_us: args.poll_us,
        spin_window_us: args.spin_window_us,
        hop_samples: args.hop_samples,
        lying: args.lying,
        faults: FaultOptions {
            drop_states: f.drop_states,
            delay_states: f.delay_states,
            corrupt_states: f.corrupt_states,
            imu_noise: f.imu_noise,
            gyro_bias: f.gyro_bias,
            encoder_noise: f.encoder_noise,
            stuck_encoder: f.stuck_encoder,
            effort_scale: f.effort_scale,
            random_pushes: f.random_pushes,
            fault_seed: f.fault_seed,
        },
        soccer: args.soccer,
        goals_to_win: args.goals_to_win,
        status: args.status,
        view_every_ms: args.view_every_ms,
        seed: args.seed,
    })?;
    if json {
        return print_json(&report);
    }
    match &report {
        SimProcessReport::Robot(r) => eprintln!("{r:?}"),
        SimProcessReport::Match(m) => eprintln!("{m:?}"),
    }
    Ok(())
}
