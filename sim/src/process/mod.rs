//! The simulator as a process: it plays the robot hardware on the iceoryx2 services.
//!
//! Every physics step it publishes a `RobotState` and applies the newest `JointCommand`, through
//! the servo watchdog. `Realtime`: steps on wall-clock deadlines and applies whatever command has
//! arrived. `Lockstep`: after publishing state k it waits for the command answering k, so a run
//! is deterministic; if no answer comes within 3 control periods it steps anyway and the
//! watchdog takes over, exactly as when a real bus goes quiet. Before the first answer it keeps
//! re-sending the first state (the start-up handshake: iceoryx2 keeps no history).

pub mod bridge;
pub mod faults;
pub mod hops;
pub mod watchdog;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use hdrhistogram::Histogram;
use serde::Serialize;
use tinker_shared::clock;
use tinker_shared::messages::{WirePolicy, WirePosture, state_flags};
use tinker_shared::transport::{RobotPorts, TransportError};
use tinker_shared::{JOINTS, JointCommand, NUM_JOINTS};

use crate::robot::servo::{ServoCommand, ServoMode};
use crate::world::SimWorld;
use faults::{SensorFaults, WireFaultCounts, WireFaultPlan, WireFaults};
use hops::record_hops;
pub use hops::{HopHistograms, HopSummary, Percentiles};
use watchdog::{ServoWatchdog, WatchdogConfig};

/// How the simulator is paced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SimPacing {
    Realtime,
    Lockstep,
}

/// Run options.
#[derive(Debug, Clone, PartialEq)]
pub struct SimRun {
    pub pacing: SimPacing,
    /// Physics steps to run (None = until stopped).
    pub max_steps: Option<u64>,
    /// Lockstep: how long to wait for the controller's first answer.
    pub startup_timeout: Duration,
    /// Lockstep: how long to wait for each answer after the first (3 control periods).
    pub answer_timeout: Duration,
    /// Pushes: (sim time s, impulse N·s world frame).
    pub pushes: Vec<(f64, [f64; 3])>,
    /// Realtime: how often to look for commands between steps, ns.
    pub poll_ns: u64,
    /// Realtime: busy-poll for this long after each publish, until the answer arrives, ns
    /// (0 = never: command arrival is then timed to `poll_ns` plus the wake-up cost).
    pub spin_window_ns: u64,
    /// Include the raw hop histograms (value ns, count) in the report, for plots.
    pub hop_samples: bool,
    /// Faults on the published states.
    pub wire_faults: WireFaultPlan,
    /// Faults of the sensors.
    pub sensor_faults: SensorFaults,
    /// Seed of every injected fault.
    pub fault_seed: u64,
    /// This process's session id (sent in every state).
    pub session: u32,
}

/// What the simulator process reports at the end.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq, Default)]
pub struct SimReport {
    pub steps: u64,
    pub sim_time_s: f64,
    /// States produced (one per step).
    pub states_generated: u64,
    /// States actually sent (generated − dropped − still held back by a delay).
    pub states_published: u64,
    /// What the wire fault layer injected.
    pub injected: WireFaultCounts,
    pub session: u32,
    /// Extra publications of a state during the start-up handshake.
    pub handshake_resends: u64,
    pub commands_received: u64,
    pub commands_applied: u64,
    /// Commands that answered an older state (late or duplicate), not applied.
    pub commands_stale: u64,
    /// Commands refused: wrong layout, unknown mode, non-finite values or negative gains.
    pub commands_rejected: u64,
    pub nonfinite_commands: u64,
    /// Commands with a position target outside the joint's range (applied clamped).
    pub limit_violations: u64,
    /// Command seqs never seen (displaced or never sent).
    pub commands_skipped: u64,
    /// Lockstep: states stepped past without an answer.
    pub unanswered_states: u64,
    pub watchdog_trips: u64,
    /// Steps the servos spent not fully following commands (watchdog ramp or damping).
    pub degraded_steps: u64,
    /// The servo mode at the end.
    pub final_servo_mode: String,
    /// State publish → answering command received, µs.
    pub round_trip_us: Percentiles,
    /// Every hop, from the messages' timestamps.
    pub hops: HopSummary,
    /// With `hop_samples`: each hop's histogram as (value ns, count) pairs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hop_samples: Option<std::collections::BTreeMap<String, Vec<[u64; 2]>>>,
    pub fell: bool,
    /// Resources of dead iceoryx2 nodes removed at start-up.
    pub cleaned_dead_nodes: u64,
    /// Torso tilt and base height at the end of the run.
    pub final_tilt_deg: f64,
    pub final_base_height_m: f64,
    /// First physics step whose state met the raw fallen rule (tilt > 25° or base < 0.22 m).
    pub first_fallen_step: Option<u64>,
    /// Pushes delivered: (physics step, impulse N·s world frame).
    pub pushes_applied: Vec<(u64, [f64; 3])>,
    pub stopped_by_signal: bool,
}

/// The simulator's intake of one wire command: the servo mode and commands to apply, or None
/// (counted in `report`) if the command must not reach a servo.
pub fn apply_wire_command(
    cmd: &JointCommand,
    report: &mut SimReport,
) -> Option<(ServoMode, [ServoCommand; NUM_JOINTS])> {
    if !cmd.joint_floats().all(f64::is_finite) {
        report.nonfinite_commands += 1;
        report.commands_rejected += 1;
        return None;
    }
    match bridge::servo_commands(cmd) {
        Ok((mode, servo)) => {
            if servo
                .iter()
                .zip(JOINTS.iter())
                .any(|(c, j)| c.q_target < j.lower || c.q_target > j.upper)
            {
                report.limit_violations += 1;
            }
            if servo.iter().any(|c| c.kp < 0.0 || c.kd < 0.0) {
                report.commands_rejected += 1;
                return None;
            }
            Some((mode, servo))
        }
        Err(_) => {
            report.commands_rejected += 1;
            None
        }
    }
}

/// Where received commands go: timing, checks, and the command in force.
struct Intake {
    last_command_seq: u64,
    /// Session of the controller whose commands are in force.
    session: Option<u32>,
    active: Option<(ServoMode, [ServoCommand; NUM_JOINTS])>,
    rtt: Histogram<u64>,
    hops: HopHistograms,
    /// Sample time of the state the newest applied command answers, until its step starts.
    pending_actuation: Option<u64>,
    /// The posture and policy codes the newest applied command reports.
    posture: u32,
    policy: u32,
}

impl Intake {
    fn new() -> Self {
        Self {
            last_command_seq: 0,
            session: None,
            active: None,
            rtt: Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds"),
            hops: HopHistograms::new(),
            pending_actuation: None,
            posture: WirePosture::Standing as u32,
            policy: WirePolicy::Bskn as u32,
        }
    }

    /// Whether `cmd` is newer than the command in force: a higher seq, or a new controller
    /// session (a restarted controller counts from 1 again).
    fn is_new(&self, cmd: &JointCommand) -> bool {
        self.session != Some(cmd.session) || cmd.seq > self.last_command_seq
    }

    /// Takes a new command received at `now`; true if it was applied.
    fn accept(
        &mut self,
        cmd: &JointCommand,
        now: u64,
        sampled_at: &[(u64, u64)],
        report: &mut SimReport,
    ) -> bool {
        self.last_command_seq = cmd.seq;
        self.session = Some(cmd.session);
        if cmd.state_seq > 0 && cmd.state_publish_time_ns > 0 {
            HopHistograms::record(&mut self.rtt, now.saturating_sub(cmd.state_publish_time_ns));
        }
        let sampled = record_hops(&mut self.hops, cmd, now, sampled_at);
        match apply_wire_command(cmd, report) {
            Some(c) => {
                self.active = Some(c);
                report.commands_applied += 1;
                self.pending_actuation = sampled;
                self.posture = cmd.posture;
                self.policy = cmd.active_policy;
                true
            }
            None => false,
        }
    }
}

/// What a scene does after each physics step beyond the physics (a referee, a recorder).
pub trait SceneHook {
    /// Called after every step; true ends the run (e.g. full time).
    fn after_step(&mut self, world: &mut SimWorld) -> bool;
    /// Called before every step with the posture and policy codes (`WirePosture`,
    /// `WirePolicy`) each robot's newest applied command reports.
    fn controller_said(&mut self, _robot: usize, _posture: u32, _policy: u32, _time: f64) {}
}

/// No hook: the world's physics only.
pub struct NoHook;

impl SceneHook for NoHook {
    fn after_step(&mut self, _world: &mut SimWorld) -> bool {
        false
    }
}

/// Runs the simulator process loop for a one-robot world.
pub fn run(
    world: &mut SimWorld,
    ports: &mut RobotPorts,
    run: &SimRun,
    stop: &AtomicBool,
) -> Result<SimReport, TransportError> {
    let mut reports = run_scene(world, vec![ports], run, stop, &mut NoHook)?;
    Ok(reports.remove(0))
}

/// Samples a state's sample time is remembered for, by seq (to time sensor-to-actuation).
const RING: usize = 256;

/// Periods a realtime run keeps its ports open after the last step (the watchdog's 3 periods: a
/// controller later than that has missed ticks anyway, and counts them).
const LINGER_PERIODS: u64 = 3;

/// One robot's end of the wire inside the simulator process: its ports, what it received, its
/// servo watchdog, its faults, its report.
struct Link<'a> {
    ports: &'a mut RobotPorts,
    intake: Intake,
    watchdog: ServoWatchdog,
    seq: u64,
    ever_answered: bool,
    sampled_at: Box<[(u64, u64); RING]>,
    wire_faults: WireFaults,
    frozen_encoder: Option<f64>,
    report: SimReport,
    /// What this step published (after faults), and when.
    sent: Option<tinker_shared::RobotState>,
    published_at: u64,
    fresh: bool,
}

impl<'a> Link<'a> {
    fn new(ports: &'a mut RobotPorts, run: &SimRun, index: usize) -> Self {
        Self {
            ports,
            intake: Intake::new(),
            watchdog: ServoWatchdog::new(WatchdogConfig::default()),
            seq: 0,
            ever_answered: false,
            sampled_at: Box::new([(0u64, 0u64); RING]),
            wire_faults: WireFaults::new(
                run.wire_faults,
                run.fault_seed.wrapping_add(index as u64),
            ),
            frozen_encoder: None,
            report: SimReport::default(),
            sent: None,
            published_at: 0,
            fresh: false,
        }
    }

    /// Publishes robot `index`'s state for physics step `step` (through the wire faults).
    fn publish(
        &mut self,
        world: &SimWorld,
        index: usize,
        step: u64,
        run: &SimRun,
    ) -> Result<(), TransportError> {
        self.seq += 1;
        self.fresh = false;
        let hw = world.robot(index);
        let sample_time = clock::monotonic_ns();
        let mut state = bridge::state_from_readings(hw.readings(), self.seq, sample_time);
        if self.watchdog.degraded() {
            state.flags |= state_flags::SERVOS_DEGRADED;
        }
        state.servo_mode = bridge::wire_mode(hw.mode()) as u32;
        state.last_command_seq = self.intake.last_command_seq;
        state.commands_applied = self.report.commands_applied;
        state.commands_rejected = self.report.commands_rejected;
        state.session = run.session;
        if tinker_shared::fall::is_fallen_raw(state.imu_orientation, state.base_height) {
            self.report.fell = true;
            self.report.first_fallen_step.get_or_insert(step);
        }
        run.sensor_faults
            .apply(&mut state, world.time(), &mut self.frozen_encoder);
        state.publish_time_ns = clock::monotonic_ns();
        self.published_at = state.publish_time_ns;
        self.report.states_generated += 1;
        // The wire fault layer may drop, delay or corrupt what is sent.
        self.sent = self.wire_faults.process(state);
        if let Some(s) = &self.sent {
            self.ports.send_state(s)?;
            self.sampled_at[(s.seq as usize) % RING] = (s.seq, s.sample_time_ns);
            self.report.states_published += 1;
        }
        Ok(())
    }

    /// Realtime: takes the newest command if one has arrived.
    fn poll(&mut self) -> Result<(), TransportError> {
        if let Some(cmd) = self.ports.newest_command()? {
            let now = clock::monotonic_ns();
            self.report.commands_received += 1;
            if self.intake.is_new(&cmd) {
                self.fresh |= self
                    .intake
                    .accept(&cmd, now, &self.sampled_at[..], &mut self.report);
            } else {
                self.report.commands_stale += 1;
            }
        }
        Ok(())
    }

    /// Realtime: whether to keep busy-polling for this step's answer at `now`.
    fn answering(&self, now: u64, run: &SimRun) -> bool {
        now < self.published_at + run.spin_window_ns && !self.fresh
    }

    /// Lockstep: waits for the answer to the state sent this step (nothing to wait for if none
    /// was sent), resending it during the start-up handshake.
    fn await_answer(&mut self, run: &SimRun, stop: &AtomicBool) -> Result<(), TransportError> {
        let Some(mut state) = self.sent else {
            return Ok(());
        };
        let answer_seq = state.seq;
        let wait_start = clock::monotonic_ns();
        let mut last_send = wait_start;
        loop {
            if let Some(cmd) = self.ports.newest_command()? {
                let now = clock::monotonic_ns();
                self.report.commands_received += 1;
                if cmd.state_seq == answer_seq && self.intake.is_new(&cmd) {
                    self.ever_answered = true;
                    self.fresh |=
                        self.intake
                            .accept(&cmd, now, &self.sampled_at[..], &mut self.report);
                    break;
                }
                self.report.commands_stale += 1;
            }
            if stop.load(Ordering::Relaxed) {
                break;
            }
            let now = clock::monotonic_ns();
            let waited = Duration::from_nanos(now - wait_start);
            if !self.ever_answered {
                if waited > run.startup_timeout {
                    break;
                }
                // Handshake: a controller that subscribed after our send missed it.
                if now - last_send > 5_000_000 {
                    state.publish_time_ns = clock::monotonic_ns();
                    self.ports.send_state(&state)?;
                    self.report.handshake_resends += 1;
                    last_send = now;
                }
            } else if waited > run.answer_timeout {
                self.report.unanswered_states += 1;
                break;
            }
            if waited < Duration::from_micros(200) {
                std::thread::yield_now();
            } else {
                std::thread::sleep(Duration::from_micros(50));
            }
        }
        if !self.ever_answered && !stop.load(Ordering::Relaxed) {
            return Err(TransportError::Receive {
                service: "command".into(),
                message: format!(
                    "no controller answered within {:.1} s",
                    run.startup_timeout.as_secs_f64()
                ),
            });
        }
        Ok(())
    }

    /// Servo watchdog, then the command in force to robot `index`'s servos.
    fn actuate(&mut self, world: &mut SimWorld, index: usize) {
        if self.fresh {
            self.watchdog.fresh();
        }
        self.watchdog.step();
        if self.watchdog.degraded() {
            self.report.degraded_steps += 1;
        }
        if let Some((mode, cmds)) = &self.intake.active {
            let (mode, cmds) = self.watchdog.apply(*mode, cmds);
            // Values were checked in apply_wire_command; a failure here is counted, not fatal.
            if world.robot_mut(index).set_commands(mode, &cmds).is_err() {
                self.report.commands_rejected += 1;
            }
        }
    }

    /// Timestamps the newest applied command's actuation: it takes effect as the step starts.
    fn actuated(&mut self) {
        if let Some(sampled) = self.intake.pending_actuation.take() {
            let applied = clock::monotonic_ns();
            HopHistograms::record(
                &mut self.intake.hops.sensor_to_actuation,
                applied.saturating_sub(sampled),
            );
        }
    }

    fn finish(
        mut self,
        world: &SimWorld,
        index: usize,
        run: &SimRun,
        steps: u64,
        stop: bool,
    ) -> SimReport {
        let report = &mut self.report;
        report.steps = steps;
        report.watchdog_trips = self.watchdog.trips;
        report.injected = self.wire_faults.counts;
        report.session = run.session;
        report.commands_skipped = self.ports.command_seq.gaps;
        report.sim_time_s = world.time();
        let hw = world.robot(index);
        report.final_servo_mode = format!("{:?}", hw.mode());
        report.round_trip_us = Percentiles::of(&self.intake.rtt);
        report.hops = self.intake.hops.summary();
        if run.hop_samples {
            report.hop_samples = Some(self.intake.hops.samples());
        }
        let last = hw.readings();
        report.final_tilt_deg = tinker_shared::fall::tilt_deg(last.imu.orientation);
        report.final_base_height_m = last.truth.base_position[2];
        report.cleaned_dead_nodes = self.ports.cleaned_dead_nodes;
        report.stopped_by_signal = stop;
        self.report
    }
}

/// Runs the simulator process loop for a scene: robot `i` of `world` on `ports[i]`. Pushes go
/// to robot 0. `hook` runs after every step (a referee) and may end the run.
pub fn run_scene(
    world: &mut SimWorld,
    ports: Vec<&mut RobotPorts>,
    run: &SimRun,
    stop: &AtomicBool,
    hook: &mut dyn SceneHook,
) -> Result<Vec<SimReport>, TransportError> {
    assert_eq!(
        ports.len(),
        world.robot_count(),
        "one set of ports per robot of the scene"
    );
    let dt_ns = (world.config().physics.dt * 1e9).round() as u64;
    let mut links: Vec<Link> = ports
        .into_iter()
        .enumerate()
        .map(|(i, p)| Link::new(p, run, i))
        .collect();
    let mut pushes = run.pushes.clone();
    pushes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut next_push = 0;
    let mut pushes_applied = Vec::new();
    let mut steps = 0u64;
    // Deadlines on multiples of the period, so a controller can phase its ticks just after them.
    let start = clock::monotonic_ns();
    let t0 = start - start % dt_ns;

    while !stop.load(Ordering::Relaxed) && run.max_steps.is_none_or(|m| steps < m) {
        for (i, link) in links.iter_mut().enumerate() {
            link.publish(world, i, steps, run)?;
        }
        // Realtime: wait for this step's deadline, then take whatever command is newest.
        // Lockstep: wait for the answer to this state.
        match run.pacing {
            SimPacing::Realtime => {
                // Until this step's deadline, poll for commands every 100 µs so each one's
                // arrival is timed to that resolution; the newest is applied at the deadline.
                let deadline = t0 + links[0].seq * dt_ns;
                loop {
                    for link in links.iter_mut() {
                        link.poll()?;
                    }
                    let now = clock::monotonic_ns();
                    if now >= deadline || stop.load(Ordering::Relaxed) {
                        break;
                    }
                    // Busy-poll only while an answer to this state is due (a window after the
                    // publish), then nap: a busy-polling SCHED_FIFO process would starve its
                    // core and be throttled by the kernel (50 ms stalls, measured).
                    if links.iter().any(|l| l.answering(now, run)) {
                        std::hint::spin_loop();
                    } else {
                        clock::sleep_until_ns(deadline.min(now + run.poll_ns));
                    }
                }
            }
            SimPacing::Lockstep => {
                for link in links.iter_mut() {
                    link.await_answer(run, stop)?;
                }
            }
        }

        for (i, link) in links.iter_mut().enumerate() {
            link.actuate(world, i);
            hook.controller_said(i, link.intake.posture, link.intake.policy, world.time());
        }
        while next_push < pushes.len() && pushes[next_push].0 <= world.time() {
            world.push(pushes[next_push].1);
            pushes_applied.push((steps, pushes[next_push].1));
            next_push += 1;
        }
        for link in links.iter_mut() {
            link.actuated();
        }
        world.step();
        steps += 1;
        if hook.after_step(world) {
            break;
        }
    }
    let stopped = stop.load(Ordering::Relaxed);
    if run.pacing == SimPacing::Realtime && !stopped {
        // Linger before the ports close: a sample still queued when its publisher goes away is
        // lost to the subscriber (iceoryx2 #39), and the last state was published one period
        // ago — a controller whose tick came late would never see it, uncounted.
        clock::sleep_until_ns(clock::monotonic_ns() + LINGER_PERIODS * dt_ns);
    }
    Ok(links
        .into_iter()
        .enumerate()
        .map(|(i, mut link)| {
            if i == 0 {
                link.report.pushes_applied = std::mem::take(&mut pushes_applied);
            }
            link.finish(world, i, run, steps, stopped)
        })
        .collect())
}
