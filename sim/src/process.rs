//! The simulator as a process: it plays the robot hardware on the iceoryx2 services.
//!
//! Every physics step it publishes a `RobotState` and applies the newest `JointCommand`, through
//! the servo watchdog. `Realtime`: steps on wall-clock deadlines and applies whatever command has
//! arrived. `Lockstep`: after publishing state k it waits for the command answering k, so a run
//! is deterministic; if no answer comes within 3 control periods it steps anyway and the
//! watchdog takes over, exactly as when a real bus goes quiet. Before the first answer it keeps
//! re-sending the first state (the start-up handshake: iceoryx2 keeps no history).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use hdrhistogram::Histogram;
use serde::Serialize;
use tinker_controller::clock;
use tinker_controller::transport::{RobotPorts, TransportError};
use tinker_shared::messages::state_flags;
use tinker_shared::{JOINTS, JointCommand, NUM_JOINTS};

use crate::bridge;
use crate::servo::{ServoCommand, ServoMode};
use crate::watchdog::{ServoWatchdog, WatchdogConfig};
use crate::world::SimWorld;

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
}

/// Percentiles in µs.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Default)]
pub struct Percentiles {
    pub p50: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
    pub count: u64,
}

impl Percentiles {
    pub fn of(h: &Histogram<u64>) -> Self {
        let us = |ns: u64| ns as f64 / 1e3;
        if h.is_empty() {
            return Self::default();
        }
        Self {
            p50: us(h.value_at_quantile(0.5)),
            p99: us(h.value_at_quantile(0.99)),
            p999: us(h.value_at_quantile(0.999)),
            max: us(h.max()),
            count: h.len(),
        }
    }
}

/// What the simulator process reports at the end.
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct SimReport {
    pub steps: u64,
    pub sim_time_s: f64,
    pub states_published: u64,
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
    pub fell: bool,
    pub stopped_by_signal: bool,
}

fn apply_wire_command(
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

/// Runs the simulator process loop.
pub fn run(
    world: &mut SimWorld,
    ports: &mut RobotPorts,
    run: &SimRun,
    stop: &AtomicBool,
) -> Result<SimReport, TransportError> {
    let dt_ns = (world.config().physics.dt * 1e9).round() as u64;
    let mut report = SimReport::default();
    let mut rtt = Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds");
    let mut watchdog = ServoWatchdog::new(WatchdogConfig::default());
    let mut last_command_seq = 0u64;
    let mut active: Option<(ServoMode, [ServoCommand; NUM_JOINTS])> = None;
    let mut pushes = run.pushes.clone();
    pushes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut next_push = 0;
    // Deadlines on multiples of the period, so a controller can phase its ticks just after them.
    let start = clock::monotonic_ns();
    let t0 = start - start % dt_ns;
    let mut seq = 0u64;
    let mut ever_answered = false;
    let mut fell = false;

    while !stop.load(Ordering::Relaxed) && run.max_steps.is_none_or(|m| report.steps < m) {
        // Publish state `seq`.
        seq += 1;
        let sample_time = clock::monotonic_ns();
        let mut state = bridge::state_from_readings(world.readings(), seq, sample_time);
        if watchdog.degraded() {
            state.flags |= state_flags::SERVOS_DEGRADED;
        }
        state.servo_mode = bridge::wire_mode(world.mode()) as u32;
        state.last_command_seq = last_command_seq;
        state.commands_applied = report.commands_applied;
        state.commands_rejected = report.commands_rejected;
        state.publish_time_ns = clock::monotonic_ns();
        ports.send_state(&state)?;
        report.states_published += 1;
        fell |= tinker_controller::posture::is_fallen_raw(state.imu_orientation, state.base_height);

        // Realtime: wait for this step's deadline, then take whatever command is newest.
        // Lockstep: wait for the answer to this state.
        let mut fresh = false;
        match run.pacing {
            SimPacing::Realtime => {
                // Until this step's deadline, poll for commands every 100 µs so each one's
                // arrival is timed to that resolution; the newest is applied at the deadline.
                let deadline = t0 + seq * dt_ns;
                loop {
                    if let Some(cmd) = ports.newest_command()? {
                        let now = clock::monotonic_ns();
                        report.commands_received += 1;
                        if cmd.seq > last_command_seq {
                            if cmd.state_seq > 0 && cmd.state_publish_time_ns > 0 {
                                let _ = rtt
                                    .record(now.saturating_sub(cmd.state_publish_time_ns).max(1));
                            }
                            last_command_seq = cmd.seq;
                            if let Some(c) = apply_wire_command(&cmd, &mut report) {
                                active = Some(c);
                                report.commands_applied += 1;
                                fresh = true;
                            }
                        } else {
                            report.commands_stale += 1;
                        }
                    }
                    let now = clock::monotonic_ns();
                    if now >= deadline || stop.load(Ordering::Relaxed) {
                        break;
                    }
                    clock::sleep_until_ns(deadline.min(now + 100_000));
                }
            }
            SimPacing::Lockstep => {
                let wait_start = clock::monotonic_ns();
                let mut last_send = wait_start;
                loop {
                    if let Some(cmd) = ports.newest_command()? {
                        let now = clock::monotonic_ns();
                        report.commands_received += 1;
                        if cmd.state_seq == seq && cmd.seq > last_command_seq {
                            let _ = rtt.record(now.saturating_sub(state.publish_time_ns).max(1));
                            last_command_seq = cmd.seq;
                            ever_answered = true;
                            if let Some(c) = apply_wire_command(&cmd, &mut report) {
                                active = Some(c);
                                report.commands_applied += 1;
                                fresh = true;
                            }
                            break;
                        }
                        report.commands_stale += 1;
                    }
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let now = clock::monotonic_ns();
                    let waited = Duration::from_nanos(now - wait_start);
                    if !ever_answered {
                        if waited > run.startup_timeout {
                            break;
                        }
                        // Handshake: a controller that subscribed after our send missed it.
                        if now - last_send > 5_000_000 {
                            state.publish_time_ns = clock::monotonic_ns();
                            ports.send_state(&state)?;
                            report.handshake_resends += 1;
                            last_send = now;
                        }
                    } else if waited > run.answer_timeout {
                        report.unanswered_states += 1;
                        break;
                    }
                    if waited < Duration::from_micros(200) {
                        std::thread::yield_now();
                    } else {
                        std::thread::sleep(Duration::from_micros(50));
                    }
                }
                if !ever_answered && !stop.load(Ordering::Relaxed) {
                    return Err(TransportError::Receive {
                        service: "command".into(),
                        message: format!(
                            "no controller answered within {:.1} s",
                            run.startup_timeout.as_secs_f64()
                        ),
                    });
                }
            }
        }

        // Servo watchdog, then physics.
        if fresh {
            watchdog.fresh();
        }
        watchdog.step();
        if watchdog.degraded() {
            report.degraded_steps += 1;
        }
        if let Some((mode, cmds)) = &active {
            let (mode, cmds) = watchdog.apply(*mode, cmds);
            // Values were checked in apply_wire_command; a failure here is counted, not fatal.
            if world.set_commands(mode, &cmds).is_err() {
                report.commands_rejected += 1;
            }
        }
        while next_push < pushes.len() && pushes[next_push].0 <= world.time() {
            world.push(pushes[next_push].1);
            next_push += 1;
        }
        world.step();
        report.steps += 1;
    }
    report.watchdog_trips = watchdog.trips;
    report.commands_skipped = ports.command_seq.gaps;
    report.sim_time_s = world.time();
    report.final_servo_mode = format!("{:?}", world.mode());
    report.round_trip_us = Percentiles::of(&rtt);
    report.fell = fell;
    report.stopped_by_signal = stop.load(Ordering::Relaxed);
    Ok(report)
}
