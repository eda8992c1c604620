//! The controller process's loop: a clock drives the tick, the `RobotIo` carries its messages.
//!
//! Two clocks, one code path. `Realtime`: absolute deadlines t0 + k·10 ms with
//! `clock_nanosleep(TIMER_ABSTIME)` (optionally sleep-then-spin); a late wake-up skips the missed
//! deadlines and counts them, it never bursts to catch up. `Lockstep`: the tick runs when a new
//! state arrives (the simulator waits for the answer), so a run is deterministic and as fast as
//! the CPUs allow. Either way the tick index k gives the gait phase.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use tinker_shared::{JointCommand, RobotState};

use crate::io::RobotIo;
use crate::tick::{Controller, TickInput, TickStats};
use tinker_shared::clock;
use tinker_shared::transport::TransportError;

/// How the loop is paced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// Wall-clock periods; `spin_ns` > 0 spins that long before each deadline.
    Realtime { spin_ns: u64, phase_ns: u64 },
    /// One tick per new state; stop after `idle_timeout` without one.
    Lockstep { idle_timeout: Duration },
}

/// Loop limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunLimits {
    /// Stop after this many ticks (None = until stopped).
    pub max_ticks: Option<u64>,
    /// Realtime only: give up if no state at all arrives within this time.
    pub first_state_timeout: Duration,
}

/// Posture switch ticks kept per run (fixed, so recording them allocates nothing).
pub const MAX_SWITCH_TICKS: usize = 256;

/// What the loop did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunReport {
    pub ticks: u64,
    pub missed_ticks: u64,
    pub commands_sent: u64,
    pub states_received: u64,
    /// States displaced before the controller read them (newest wins), from seq gaps.
    pub states_skipped: u64,
    /// Worst wake-up lateness, ns (realtime).
    pub max_lateness_ns: u64,
    pub tick: TickStats,
    /// Tick indices of the first posture switches (up to `MAX_SWITCH_TICKS`), for fault
    /// analysis and the recovery evaluation (a robot that chatters at the threshold switches
    /// dozens of times in a few seconds; 16 were not enough to judge it).
    pub posture_switch_ticks: [u64; MAX_SWITCH_TICKS],
    pub stopped_by_signal: bool,
}

impl Default for RunReport {
    fn default() -> Self {
        Self {
            ticks: 0,
            missed_ticks: 0,
            commands_sent: 0,
            states_received: 0,
            states_skipped: 0,
            max_lateness_ns: 0,
            tick: TickStats::default(),
            posture_switch_ticks: [0; MAX_SWITCH_TICKS],
            stopped_by_signal: false,
        }
    }
}

/// When and how a tick woke.
#[derive(Debug, Clone, Copy)]
struct Wake {
    at_ns: u64,
    tick: u64,
    missed_ticks: u64,
    lateness_ns: u64,
}

/// What one tick was given and what it said: for a recorder watching the loop.
#[derive(Debug, Clone, Copy)]
pub struct Ticked<'a> {
    pub input: &'a TickInput<'a>,
    /// The command as the tick returned it.
    pub produced: &'a JointCommand,
    /// The command as sent: `produced` with the runner's timing stamps.
    pub sent: &'a JointCommand,
}

/// One tick on `state` and its command sent with its timings; `on_tick` sees it all.
fn answer<Io: RobotIo>(
    controller: &mut Controller,
    io: &mut Io,
    state: Option<&RobotState>,
    wake: Wake,
    report: &mut RunReport,
    on_tick: &mut impl FnMut(&Ticked<'_>),
) -> Result<(), TransportError> {
    let input = TickInput {
        state,
        now_ns: clock::monotonic_ns(),
        tick: wake.tick,
        missed_ticks: wake.missed_ticks,
    };
    let produced = controller.tick(&input);
    let mut cmd = produced;
    cmd.publish_time_ns = clock::monotonic_ns();
    cmd.compute_ns = cmd.publish_time_ns.saturating_sub(wake.at_ns);
    cmd.wake_lateness_ns = wake.lateness_ns;
    io.write_command(&cmd)?;
    report.commands_sent += 1;
    report.ticks += 1;
    let switches = controller.stats().posture_switches;
    if switches > report.tick.posture_switches
        && (switches as usize) <= report.posture_switch_ticks.len()
    {
        report.posture_switch_ticks[switches as usize - 1] = wake.tick;
    }
    report.tick = *controller.stats();
    on_tick(&Ticked {
        input: &input,
        produced: &produced,
        sent: &cmd,
    });
    Ok(())
}

/// Runs the loop until `stop` is set, the limits are reached, or (lockstep) the robot goes quiet.
pub fn run<Io: RobotIo>(
    controller: &mut Controller,
    io: &mut Io,
    pacing: Pacing,
    limits: RunLimits,
    stop: &AtomicBool,
    mut on_tick: impl FnMut(&Ticked<'_>),
) -> Result<RunReport, TransportError> {
    let mut report = RunReport::default();
    let period = controller.config().period_ns;
    let mut newest: Option<RobotState> = None;
    let done = |r: &RunReport| limits.max_ticks.is_some_and(|m| r.ticks >= m);
    match pacing {
        Pacing::Realtime { spin_ns, phase_ns } => {
            // Deadlines at multiples of the period plus a phase: a robot publishing on the
            // multiples (as the simulator does) has its state ready `phase_ns` before each tick.
            let start = clock::monotonic_ns();
            let t0 = start - start % period + period + phase_ns % period;
            let mut k: u64 = 0;
            let mut seen_state = false;
            while !stop.load(Ordering::Relaxed) && !done(&report) {
                let deadline = t0 + k * period;
                clock::sleep_then_spin_until_ns(deadline, spin_ns);
                let now = clock::monotonic_ns();
                let late = now.saturating_sub(deadline);
                report.max_lateness_ns = report.max_lateness_ns.max(late);
                if late >= period {
                    // Woke a whole period (or more) late: skip those deadlines, do not burst.
                    let skipped = late / period;
                    report.missed_ticks += skipped;
                    k += skipped;
                }
                if let Some(s) = io.read_state()? {
                    report.states_received += 1;
                    newest = Some(s);
                    seen_state = true;
                }
                if !seen_state && now - t0 > limits.first_state_timeout.as_nanos() as u64 {
                    break;
                }
                let wake = Wake {
                    at_ns: now,
                    tick: k,
                    missed_ticks: report.missed_ticks,
                    lateness_ns: late,
                };
                answer(
                    controller,
                    io,
                    newest.as_ref(),
                    wake,
                    &mut report,
                    &mut on_tick,
                )?;
                k += 1;
            }
        }
        Pacing::Lockstep { idle_timeout } => {
            let mut k: u64 = 0;
            let mut last_answered = 0u64;
            'outer: while !stop.load(Ordering::Relaxed) && !done(&report) {
                // Wait for a state we have not answered yet: spin briefly, then sleep in short
                // naps (two busy processes on two cores would starve everything else).
                let wait_start = clock::monotonic_ns();
                let state = loop {
                    if let Some(s) = io.read_state()? {
                        report.states_received += 1;
                        // A re-sent state (start-up handshake) that was already answered is not
                        // ticked again: one tick per state.
                        if s.seq != last_answered {
                            break s;
                        }
                    }
                    if stop.load(Ordering::Relaxed) {
                        break 'outer;
                    }
                    let waited = clock::monotonic_ns() - wait_start;
                    if waited > idle_timeout.as_nanos() as u64 {
                        break 'outer;
                    }
                    if waited < 200_000 {
                        std::thread::yield_now();
                    } else {
                        std::thread::sleep(Duration::from_micros(50));
                    }
                };
                let read_at = clock::monotonic_ns();
                last_answered = state.seq;
                newest = Some(state);
                let wake = Wake {
                    at_ns: read_at,
                    tick: k,
                    missed_ticks: 0,
                    lateness_ns: 0,
                };
                answer(
                    controller,
                    io,
                    newest.as_ref(),
                    wake,
                    &mut report,
                    &mut on_tick,
                )?;
                k += 1;
            }
        }
    }
    report.tick = *controller.stats();
    report.states_skipped = io.skipped_states();
    // The transport counts every sample it took, even two read in one tick.
    report.states_received = report.states_received.max(io.received_states());
    report.stopped_by_signal = stop.load(Ordering::Relaxed);
    Ok(report)
}
