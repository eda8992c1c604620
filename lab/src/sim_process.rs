//! `tinker sim`: the simulator process, playing the robot hardware on iceoryx2 — its options
//! checked, its world built (one robot, or the match scene), its run and its report.

use std::time::Duration;

use anyhow::{Context, bail, ensure};
use tinker_controller::app::stop_flag;
use tinker_shared::transport::{self, RobotPorts};
use tinker_sim::process::faults::{SensorFaults, WireFaultPlan};
use tinker_sim::process::{self, SimPacing, SimRun};
use tinker_sim::soccer::match_hook::{MatchHook, SoccerReport};
use tinker_sim::soccer::referee::{MatchRules, kickoff_placement};
use tinker_sim::{FieldSpec, Scene, SimWorld};

use crate::SimFiles;
use tinker_sim::robot::lying::{self, Lying};

#[derive(Debug, Clone, PartialEq)]
pub struct SimProcessOptions {
    pub sim: SimFiles,
    /// Robot id: the services are tinker/<id>/state and tinker/<id>/command.
    pub robot: String,
    /// Wait for the command answering each state before stepping (deterministic).
    pub lockstep: bool,
    /// Step on the wall clock, applying whatever command is newest (the default).
    pub realtime: bool,
    /// Simulated seconds to run. Default: until SIGINT/SIGTERM.
    pub seconds: Option<f64>,
    /// A push on the torso: TIME:JX,JY,JZ (sim seconds, impulse N·s, world frame). Repeatable.
    pub push: Vec<String>,
    /// Lockstep: how long to wait for the controller's first answer, s.
    pub startup_timeout: f64,
    /// Lockstep: how long to wait for each answer after the first, s (default 3 control
    /// periods: a silent controller then meets the servo watchdog, as on a real bus). A match
    /// that must replay exactly on a loaded machine waits longer.
    pub answer_timeout: Option<f64>,
    /// Request SCHED_FIFO, mlockall and CPU affinity for the simulator (warns if refused).
    pub rt: bool,
    /// CPU to pin to with --rt.
    pub cpu: usize,
    /// Realtime: look for commands every this many µs between steps.
    pub poll_us: u64,
    /// Realtime: busy-poll for up to this many µs after each publish, until the answer arrives
    /// (times command arrival to the µs; 0 = never).
    pub spin_window_us: u64,
    /// Include raw hop histograms in the report (for plots).
    pub hop_samples: bool,
    /// Start robot 0 lying this way (its body jittered by `seed`) instead of standing.
    pub lying: Option<Lying>,
    pub faults: FaultOptions,
    /// Play a 1v1 match: the soccer field with its ball and two robots, on the services of
    /// robot ids <robot>-0 (attacks +x) and <robot>-1, with the referee. The run ends at
    /// --seconds or when a robot reaches --goals-to-win.
    pub soccer: bool,
    /// Soccer: goals that win the match.
    pub goals_to_win: u32,
    /// Soccer: a status line per wall second on stderr (score, time, each robot's posture and
    /// network).
    pub status: bool,
    /// Soccer: a `view {json}` line on stderr this often, ms (robots, ball, score): what the
    /// live view of `tinker match` draws.
    pub view_every_ms: Option<u64>,
    /// Soccer: seed of the kick-off jitter (±5 cm, ±3°) and the sensor noise.
    pub seed: u64,
}

/// Fault injection in the simulator (see `tinker faults`). All drawn from `--fault-seed`.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultOptions {
    /// Drop each published state with this probability.
    pub drop_states: f64,
    /// Send every state this many steps late.
    pub delay_states: u32,
    /// Corrupt each state with this probability (NaN, Inf, huge, wrong layout, seq jump, rewind).
    pub corrupt_states: f64,
    /// Gyro noise std, rad/s.
    pub imu_noise: f64,
    /// Constant gyro bias, rad/s: BX,BY,BZ.
    pub gyro_bias: Option<String>,
    /// Encoder noise std, rad.
    pub encoder_noise: f64,
    /// Freeze joint J's encoder from sim time T on: J:T.
    pub stuck_encoder: Option<String>,
    /// Motors deliver this share of their rated effort.
    pub effort_scale: f64,
    /// This many random torso pushes (10 N·s sideways or 5 N·s fore-aft) at random times between
    /// 1 s and the run's midpoint.
    pub random_pushes: u32,
    /// Seed of every injected fault (same seed, same faults).
    pub fault_seed: u64,
}

/// What the simulator process reports: one robot's link, or a match.
#[derive(Debug, Clone, serde::Serialize)]
#[serde(untagged)]
pub enum SimProcessReport {
    Robot(Box<process::SimReport>),
    Match(SoccerReport),
}

impl Default for FaultOptions {
    /// No fault.
    fn default() -> Self {
        Self {
            drop_states: 0.0,
            delay_states: 0,
            corrupt_states: 0.0,
            imu_noise: 0.0,
            gyro_bias: None,
            encoder_noise: 0.0,
            stuck_encoder: None,
            effort_scale: 1.0,
            random_pushes: 0,
            fault_seed: 0,
        }
    }
}

/// A push: (sim time s, impulse N·s world frame).
type Push = (f64, [f64; 3]);

fn parse_list(text: &str, what: &str) -> anyhow::Result<Vec<f64>> {
    text.split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<Vec<_>, _>>()
        .with_context(|| format!("{what} {text:?}"))
}

impl FaultOptions {
    fn plans(
        &self,
        seconds: Option<f64>,
    ) -> anyhow::Result<(WireFaultPlan, SensorFaults, Vec<Push>)> {
        for (name, p) in [
            ("--drop-states", self.drop_states),
            ("--corrupt-states", self.corrupt_states),
        ] {
            ensure!(
                (0.0..=1.0).contains(&p),
                "{name} must be a probability in [0, 1], got {p}"
            );
        }
        ensure!(
            self.delay_states <= 100,
            "--delay-states must be at most 100 steps"
        );
        for (name, v) in [
            ("--imu-noise", self.imu_noise),
            ("--encoder-noise", self.encoder_noise),
        ] {
            ensure!(
                v.is_finite() && (0.0..=10.0).contains(&v),
                "{name} must be in [0, 10], got {v}"
            );
        }
        ensure!(
            self.effort_scale.is_finite() && (0.0..=1.0).contains(&self.effort_scale),
            "--effort-scale must be in [0, 1], got {}",
            self.effort_scale
        );
        let mut sensor = SensorFaults::default();
        if let Some(b) = &self.gyro_bias {
            let v = parse_list(b, "--gyro-bias")?;
            ensure!(
                v.len() == 3 && v.iter().all(|x| x.is_finite() && x.abs() <= 10.0),
                "--gyro-bias needs three values within ±10 rad/s"
            );
            sensor.gyro_bias = [v[0], v[1], v[2]];
        }
        if let Some(st) = &self.stuck_encoder {
            let (j, t) = st
                .split_once(':')
                .with_context(|| format!("--stuck-encoder {st:?} is not J:T"))?;
            let j: usize = j
                .trim()
                .parse()
                .with_context(|| format!("--stuck-encoder joint {j:?}"))?;
            let t: f64 = t
                .trim()
                .parse()
                .with_context(|| format!("--stuck-encoder time {t:?}"))?;
            ensure!(
                j < tinker_shared::NUM_JOINTS && t.is_finite() && t >= 0.0,
                "--stuck-encoder: joint 0..9 and a time >= 0"
            );
            sensor.stuck_encoder = Some((j, t));
        }
        let wire = WireFaultPlan {
            drop_probability: self.drop_states,
            delay_steps: self.delay_states,
            corrupt_probability: self.corrupt_states,
        };
        // Random pushes: uniformly in time from 1 s to the run's midpoint (the second half is
        // left for getting up), direction at random.
        let mut pushes = Vec::new();
        if self.random_pushes > 0 {
            use rand::{Rng, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.fault_seed ^ 0x9054);
            let span = (seconds.unwrap_or(10.0) / 2.0 - 1.0).max(0.5);
            for _ in 0..self.random_pushes {
                let t = 1.0 + rng.random_range(0.0..span);
                let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                let j = if rng.random_bool(0.5) {
                    [0.0, 10.0 * sign, 0.0]
                } else {
                    [5.0 * sign, 0.0, 0.0]
                };
                pushes.push((t, j));
            }
        }
        Ok((wire, sensor, pushes))
    }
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

pub fn run(args: SimProcessOptions) -> anyhow::Result<SimProcessReport> {
    let max_steps = match args.seconds {
        None => None,
        Some(s) => {
            crate::options::check_seconds(s)?;
            Some(s)
        }
    };
    ensure!(
        args.startup_timeout.is_finite() && args.startup_timeout > 0.0,
        "--startup-timeout must be positive"
    );
    if let Some(t) = args.answer_timeout {
        ensure!(
            t.is_finite() && t > 0.0 && t <= 60.0,
            "--answer-timeout must be in (0, 60] s, got {t}"
        );
    }
    let mut pushes = args
        .push
        .iter()
        .map(|p| parse_push(p))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let (wire_faults, sensor_faults, random_pushes) = args.faults.plans(max_steps)?;
    pushes.extend(random_pushes);
    let model = args.sim.load_model()?;
    let mut config = args.sim.load_config()?;
    config.sensors.gyro_noise += args.faults.imu_noise;
    config.sensors.joint_position_noise += args.faults.encoder_noise;
    config.sensors.seed ^= args.faults.fault_seed;
    let dt = config.physics.dt;
    let mut world = if args.soccer {
        config.sensors.seed ^= args.seed;
        SimWorld::build(&model, &config, &match_scene(args.seed))?
    } else {
        SimWorld::new(&model, &config)?
    };
    if let Some(way) = args.lying {
        ensure!(!args.soccer, "--lying starts one robot, not a match");
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
        world.place(&lying::draw(&mut rng, way, [0.0, 0.0], 0.0));
    }
    for i in 0..world.robot_count() {
        let rated = config.servo.effort_scale;
        world
            .robot_mut(i)
            .set_effort_scale(rated * args.faults.effort_scale);
    }
    let stop = stop_flag().context("installing the signal handler")?;
    if args.rt {
        let setup = tinker_shared::clock::setup_realtime(80, Some(args.cpu));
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
    let node = transport::process_node_name("sim");
    let run = SimRun {
        pacing: if args.lockstep {
            SimPacing::Lockstep
        } else {
            SimPacing::Realtime
        },
        max_steps: max_steps.map(|s| (s / dt).round() as u64),
        startup_timeout: Duration::from_secs_f64(args.startup_timeout),
        answer_timeout: Duration::from_secs_f64(args.answer_timeout.unwrap_or(3.0 * dt)),
        pushes,
        poll_ns: args.poll_us.max(1) * 1000,
        spin_window_ns: args.spin_window_us * 1000,
        hop_samples: args.hop_samples,
        wire_faults,
        sensor_faults,
        fault_seed: args.faults.fault_seed,
        // A new session per process start: the controller accepts its seq restarting at 1.
        session: (std::process::id() ^ (tinker_shared::clock::monotonic_ns() as u32)) | 1,
    };
    if args.soccer {
        ensure!(args.goals_to_win >= 1, "--goals-to-win must be at least 1");
        let ids = tinker_shared::services::match_robot_ids(&args.robot);
        let mut ports = ids
            .iter()
            .map(|id| RobotPorts::open(id, &format!("{node}-{id}")))
            .collect::<Result<Vec<_>, _>>()?;
        let field = *world.field().expect("the match scene has a field");
        let rules = MatchRules {
            goals_to_win: args.goals_to_win,
            ..MatchRules::default()
        };
        let mut hook = MatchHook::new(field, rules, ids.len());
        if args.status {
            hook.status_every = Some(Duration::from_secs(1));
        }
        hook.view_every = args.view_every_ms.map(Duration::from_millis);
        let reports = process::run_scene(
            &mut world,
            ports.iter_mut().collect(),
            &run,
            &stop,
            &mut hook,
        )?;
        let report = SoccerReport {
            result: hook.result(&world),
            robots: reports,
        };
        return Ok(SimProcessReport::Match(report));
    }
    let mut ports = RobotPorts::open(&args.robot, &node)?;
    let report = process::run(&mut world, &mut ports, &run, &stop)?;
    Ok(SimProcessReport::Robot(Box::new(report)))
}

/// The field, the ball at the centre, both robots in their kick-off poses jittered by `seed`.
pub fn match_scene(seed: u64) -> Scene {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let robots = (0..2)
        .map(|i| {
            let mut p = kickoff_placement(i);
            p.xy[0] += rng.random_range(-0.05..0.05);
            p.xy[1] += rng.random_range(-0.05..0.05);
            p.yaw += rng.random_range(-0.05..0.05);
            p
        })
        .collect();
    Scene {
        robots,
        field: Some(FieldSpec::default()),
    }
}
