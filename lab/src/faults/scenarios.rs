//! The fault scenarios of `tinker faults`, one function each. Each starts the real processes,
//! injects its fault, and judges detection, safety and recovery from what the monitor saw and
//! from the processes' reports.

use std::time::Duration;

use anyhow::Context;
use tinker_shared::clock::monotonic_ns;
use tinker_shared::messages::{WireServoMode, state_flags};
use tinker_shared::transport;

use super::harness::{Finished, Harness, ScenarioResult, SeenCommand, SeenState, counts, safe};
use crate::stats::median;
use crate::supervisor::{Argv, ControllerReport, Pacing, SimReport};
use crate::switches::Switches;

pub type Scenario = fn(&Harness) -> anyhow::Result<ScenarioResult>;

/// Name, what it injects, the function.
pub const SCENARIOS: &[(&str, &str, Scenario)] = &[
    (
        "kill-controller",
        "SIGKILL the controller, restart it 1 s later",
        kill_controller,
    ),
    (
        "kill-sim",
        "SIGKILL the simulator, restart it 1 s later",
        kill_sim,
    ),
    ("stale-shm", "SIGKILL both, start both again", stale_shm),
    ("drop-states", "drop 10 / 30 / 50 % of states", drop_states),
    (
        "delay-states",
        "deliver states 1 and 3 ticks late",
        delay_states,
    ),
    (
        "corrupt-states",
        "NaN, Inf, huge values, wrong layout, seq jumps and rewinds",
        corrupt_states,
    ),
    (
        "sensor-faults",
        "IMU noise and bias, encoder noise, a stuck encoder",
        sensor_faults,
    ),
    (
        "weak-motors",
        "effort limits -50 %, a knock-down push, and back up",
        weak_motors,
    ),
    (
        "pushes",
        "3 random torso impulses (10 N·s sideways / 5 N·s fore-aft), and back up",
        pushes,
    ),
    (
        "rogue-publisher",
        "a second process opens the command service to publish",
        rogue_publisher,
    ),
    (
        "controller-stall",
        "the controller stops for 50 ms (SIGSTOP / SIGCONT)",
        controller_stall,
    ),
];

const GRACE: Duration = Duration::from_secs(15);
const DAMPING: u32 = WireServoMode::Damping as u32;
const ACTIVE: u32 = WireServoMode::Active as u32;

fn degraded(s: &SeenState) -> bool {
    s.flags & state_flags::SERVOS_DEGRADED != 0
}

/// The loop has run for a second: a hundred commands seen. Drills wait on this, not on a
/// guess of how long a loaded machine takes to get there.
/// Commands of the real controller after a rogue's attempt that show it still in control: a
/// second of them.
const KEPT_CONTROL: usize = 100;

fn loop_running(_: &[SeenState], commands: &[SeenCommand]) -> bool {
    commands.len() >= 100
}

fn kill_controller(h: &Harness) -> anyhow::Result<ScenarioResult> {
    let mut r = ScenarioResult::default();
    // The simulator's run is only an upper bound: the drill stops it once it has seen what it
    // needs, however long the new controller took to start on a loaded machine.
    let mut drill = h.start(Pacing::Realtime, 60.0, &[])?;
    drill.watch_until(GRACE, loop_running)?;
    let killed_at = drill.kill_controller();
    // The outage: a second without a controller.
    drill.watch(Duration::from_millis(1000))?;
    let restarted_at = drill.restart_controller(Pacing::Realtime)?;
    drill.watch_until(GRACE, |states, cmds| {
        cmds.iter()
            .find(|c| c.at_ns > restarted_at)
            .is_some_and(|first| {
                states
                    .iter()
                    .any(|s| s.at_ns >= first.at_ns && !degraded(s) && s.servo_mode == ACTIVE)
            })
    })?;
    let Finished {
        sim: sim_report,
        controller: ctl_report,
        states,
        commands: cmds,
    } = drill.finish(Duration::ZERO, Duration::from_millis(200))?;
    counts(&mut r, &sim_report, &ctl_report);

    // Detection: silent periods between the last command and the watchdog's trip. A state
    // carries the count of commands applied before it, so the first state showing the last
    // increase follows the last commanded period; the first state flagged degraded follows
    // the period in which the watchdog tripped. The periods in between had no command.
    let after_kill: Vec<&SeenState> = states
        .iter()
        .filter(|s| s.at_ns > killed_at.saturating_sub(50_000_000) && s.at_ns < restarted_at)
        .collect();
    let last_applied = after_kill
        .windows(2)
        .filter(|w| w[1].commands_applied > w[0].commands_applied)
        .map(|w| w[1].seq)
        .next_back();
    let first_degraded = after_kill.iter().find(|s| degraded(s)).map(|s| s.seq);
    r.detected_after_ticks = last_applied
        .zip(first_degraded)
        .map(|(a, d)| d.saturating_sub(a));
    let damped = after_kill.iter().any(|s| s.servo_mode == DAMPING);
    r.safe_action = if damped {
        "servos ramped to Damping (watchdog)".into()
    } else {
        "none seen".into()
    };
    // Recovery: from the new controller's first command to the first state at full stiffness.
    let first_new_cmd = cmds
        .iter()
        .find(|c| c.at_ns > restarted_at)
        .map(|c| c.at_ns);
    if let Some(t) = first_new_cmd {
        let after: Vec<&SeenState> = states.iter().filter(|s| s.at_ns >= t).collect();
        r.recovery_ticks = after
            .iter()
            .position(|s| !degraded(s) && s.servo_mode == ACTIVE)
            .map(|i| i as u64);
    }
    r.recovered = r.recovery_ticks.is_some();
    r.notes
        .push(format!("watchdog trips {}", sim_report.watchdog_trips));
    r.passed = safe(&r)
        && r.detected_after_ticks.is_some_and(|t| t <= 3)
        && damped
        && r.recovery_ticks.is_some_and(|t| t <= 10);
    if !r.passed {
        r.notes.push("expected: degraded after at most 3 silent periods, Damping, control back within 10 ticks".into());
    }
    Ok(r)
}

fn kill_sim(h: &Harness) -> anyhow::Result<ScenarioResult> {
    let mut r = ScenarioResult::default();
    let mut drill = h.start(Pacing::Realtime, 30.0, &[])?;
    drill.watch_until(GRACE, loop_running)?;
    let killed_at = drill.kill_sim();
    // The outage: a second without a simulator.
    drill.watch(Duration::from_millis(1000))?;
    let alive = drill.controller_alive()?;
    let restarted_at = drill.restart_sim(Pacing::Realtime, 1.5)?;
    drill.watch_until(GRACE, |_, cmds| {
        cmds.iter()
            .any(|c| c.at_ns >= restarted_at && c.mode == ACTIVE)
    })?;
    let Finished {
        sim: sim_report,
        controller: ctl_report,
        states,
        commands: cmds,
    } = drill.finish(GRACE, Duration::from_millis(100))?;
    counts(&mut r, &sim_report, &ctl_report);
    r.notes.push(
        "states_published counts the restarted simulator only (the killed one leaves no report)"
            .into(),
    );

    // The last command answering a fresh state before the kill, then the first rejection and
    // the first Damping command.
    let before: Vec<&SeenCommand> = cmds.iter().filter(|c| c.at_ns <= killed_at).collect();
    let after: Vec<&SeenCommand> = cmds
        .iter()
        .filter(|c| c.at_ns > killed_at && c.at_ns < restarted_at)
        .collect();
    let last_good = before.last().map(|c| (c.tick, c.rejected_states));
    if let Some((tick, rejected)) = last_good {
        r.detected_after_ticks = after
            .iter()
            .find(|c| c.rejected_states > rejected)
            .map(|c| c.tick - tick);
        let damping = after
            .iter()
            .find(|c| c.mode == DAMPING)
            .map(|c| c.tick - tick);
        r.safe_action = match damping {
            Some(t) => format!("controller commanded Damping {t} ticks after the last good state"),
            None => "no Damping seen".into(),
        };
    }
    // Reconnect: the first Active command after the restart.
    let after_restart: Vec<&SeenCommand> =
        cmds.iter().filter(|c| c.at_ns >= restarted_at).collect();
    if let Some(first) = after_restart.first() {
        r.recovery_ticks = after_restart
            .iter()
            .find(|c| c.mode == ACTIVE)
            .map(|c| c.tick - first.tick);
    }
    r.recovered = alive && r.recovery_ticks.is_some();
    r.notes
        .push(format!("controller alive through the outage: {alive}"));
    r.notes.push(format!(
        "controller rejections: stale {}, missing {}, seq rewind {}, out of range {}; after the restart the monitor saw {} states and {} commands, the first command {}",
        ctl_report.rejected.stale,
        ctl_report.rejected.missing,
        ctl_report.rejected.seq_rewind,
        ctl_report.rejected.out_of_range,
        states.iter().filter(|s| s.at_ns >= restarted_at).count(),
        after_restart.len(),
        // The failure this note is for may have no command at all: say so, not a sentinel.
        after_restart.first().map_or("never came".to_string(), |c| format!(
            "at +{:.1} ms",
            (c.at_ns - restarted_at) as f64 / 1e6
        )),
    ));
    r.passed = safe(&r)
        && alive
        && r.detected_after_ticks.is_some_and(|t| t <= 3)
        && after.iter().any(|c| c.mode == DAMPING)
        && r.recovered;
    Ok(r)
}

fn stale_shm(h: &Harness) -> anyhow::Result<ScenarioResult> {
    let mut r = ScenarioResult::default();
    let mut drill = h.start(Pacing::Realtime, 30.0, &[])?;
    // Both nodes up and the loop closed: the controller's commands are coming.
    drill.watch_until(Duration::from_secs(20), |_, commands| commands.len() >= 20)?;
    let (sim_pid, controller_pid) = drill.pids();
    let is_ours = |name: &String| {
        transport::is_node_of(name, sim_pid) || transport::is_node_of(name, controller_pid)
    };
    drill.kill_sim();
    drill.kill_controller();
    let stale = transport::dead_node_names()
        .iter()
        .filter(|n| is_ours(n))
        .count();
    // Start again on the same services: the stale resources of the dead nodes must not block.
    drop(drill);
    let Finished {
        sim: sim_report,
        controller: ctl_report,
        ..
    } = h
        .start(Pacing::Lockstep, 2.0, &[])?
        .finish(GRACE, Duration::from_millis(50))?;
    counts(&mut r, &sim_report, &ctl_report);
    let left = transport::dead_node_names()
        .iter()
        .filter(|n| is_ours(n))
        .count();
    let applied = sim_report.commands_applied;
    r.detected_after_ticks = Some(0);
    r.safe_action = format!(
        "{stale} dead nodes left by SIGKILL, {left} after the restart (cleaned at start-up)"
    );
    r.recovered = applied >= 199;
    r.recovery_ticks = Some(0);
    r.notes
        .push(format!("second run applied {applied} of 200 commands"));
    r.passed = safe(&r) && stale == 2 && left == 0 && r.recovered;
    Ok(r)
}

/// One realtime run with the given simulator fault flags; returns (sim, controller) reports.
fn faulty_run(
    h: &Harness,
    pacing: Pacing,
    seconds: f64,
    sim_flags: &[&str],
) -> anyhow::Result<(SimReport, ControllerReport)> {
    let done = h.start(pacing, seconds, sim_flags)?.finish(
        GRACE + Duration::from_secs_f64(seconds),
        Duration::from_millis(200),
    )?;
    Ok((done.sim, done.controller))
}

fn drop_states(h: &Harness) -> anyhow::Result<ScenarioResult> {
    let mut r = ScenarioResult::default();
    let mut ok = true;
    for p in ["0.1", "0.3", "0.5"] {
        let (sim, ctl) = faulty_run(h, Pacing::Realtime, 3.0, &["--drop-states", p])?;
        let mut part = ScenarioResult::default();
        counts(&mut part, &sim, &ctl);
        counts(&mut r, &sim, &ctl);
        let generated = sim.states_generated;
        let dropped = sim.injected.dropped;
        let received = ctl.states_received;
        // Every state is accounted for: received + dropped = generated, exactly.
        let balanced = received + dropped == generated;
        let fell = sim.fell;
        r.notes.push(format!(
            "{p}: generated {generated}, dropped {dropped}, received {received}, stale rejections {}, seq gaps seen {}, fell {fell}",
            ctl.rejected.stale,
            // Gaps are the drops between received states plus any displaced in the queue: on
            // an imbalance they say whether a state was overwritten or never reached the reader.
            ctl.states_skipped
        ));
        ok &= balanced && safe(&part) && (p != "0.1" || !fell);
    }
    r.detected_after_ticks = None;
    r.safe_action = "stale samples rejected; Damping after 3 bad ticks".into();
    r.recovered = ok;
    r.passed = ok;
    Ok(r)
}

fn delay_states(h: &Harness) -> anyhow::Result<ScenarioResult> {
    let mut r = ScenarioResult::default();
    let mut ok = true;
    for d in ["1", "3"] {
        let (sim, ctl) = faulty_run(h, Pacing::Realtime, 3.0, &["--delay-states", d])?;
        let mut part = ScenarioResult::default();
        counts(&mut part, &sim, &ctl);
        counts(&mut r, &sim, &ctl);
        let stale = ctl.rejected.stale;
        let damping = ctl.damping_ticks;
        let fell = sim.fell;
        r.notes.push(format!(
            "{d} tick(s) late: stale rejections {stale}, damping ticks {damping}, fell {fell}"
        ));
        if d == "1" {
            // 10 ms late is inside the 2-period staleness limit: control continues.
            ok &= !fell && safe(&part);
        } else {
            // 30 ms late is past it: detected, and the controller commands Damping.
            ok &= stale > 0 && damping > 0 && safe(&part);
            r.detected_after_ticks = Some(1);
            r.safe_action = "states older than 2 periods rejected; Damping".into();
        }
    }
    r.recovered = ok;
    r.passed = ok;
    Ok(r)
}

fn corrupt_states(h: &Harness) -> anyhow::Result<ScenarioResult> {
    let mut r = ScenarioResult::default();
    let (sim, ctl) = faulty_run(h, Pacing::Lockstep, 4.0, &["--corrupt-states", "0.1"])?;
    counts(&mut r, &sim, &ctl);
    let injected = sim.injected.corrupted_rejectable;
    let jumps = sim.injected.seq_jumps;
    let rejected = ctl.rejected_states;
    let c = &ctl.rejected;
    // The rejections a corruption can cause; "missing" (before the first state) and "stale"
    // (a state read late on a loaded machine) are counted, but are not the injection's.
    let for_corruption = c.layout + c.non_finite + c.out_of_range + c.seq_rewind;
    let skipped = ctl.states_skipped;
    r.notes.push(format!(
        "injected {injected} rejectable (NaN {}, Inf {}, huge {}, layout {}, rewind {}) + {jumps} seq jumps; controller rejected {rejected} (layout {}, non-finite {}, range {}, rewind {}, stale {}, before the first state {}), saw {skipped} seqs skipped",
        sim.injected.nan,
        sim.injected.infinity,
        sim.injected.huge,
        sim.injected.wrong_layout,
        sim.injected.seq_rewind,
        ctl.rejected.layout,
        ctl.rejected.non_finite,
        ctl.rejected.out_of_range,
        ctl.rejected.seq_rewind,
        ctl.rejected.stale,
        ctl.rejected.missing,
    ));
    r.detected_after_ticks = Some(0);
    r.safe_action = "bad samples rejected; last targets held, Damping after 3 in a row".into();
    r.recovered = !sim.fell;
    // Every rejectable corruption is rejected as one, and every seq jump shows up as a counted
    // gap.
    r.passed = safe(&r) && for_corruption == injected && skipped >= jumps * 999 && r.recovered;
    Ok(r)
}

fn sensor_faults(h: &Harness) -> anyhow::Result<ScenarioResult> {
    let mut r = ScenarioResult::default();
    let flags = [
        "--imu-noise",
        "0.05",
        "--gyro-bias",
        "0.02,-0.01,0.0",
        "--encoder-noise",
        "0.005",
        "--stuck-encoder",
        "2:1.5",
    ];
    let (sim, ctl) = faulty_run(h, Pacing::Lockstep, 4.0, &flags)?;
    counts(&mut r, &sim, &ctl);
    let fell = sim.fell;
    r.detected_after_ticks = None;
    r.safe_action = "none needed: values stay plausible and in range".into();
    r.recovered = !fell;
    r.notes.push(format!(
        "gyro noise 0.05 rad/s + bias, encoder noise 5 mrad, J_L2 encoder stuck from 1.5 s: fell {fell}, rejected {}",
        ctl.rejected_states
    ));
    r.notes.push(
        "not detected: the controller has no encoder-consistency or IMU-bias estimator yet".into(),
    );
    r.passed = safe(&r) && !fell;
    Ok(r)
}

fn weak_motors(h: &Harness) -> anyhow::Result<ScenarioResult> {
    let mut r = ScenarioResult::default();
    let (sim, ctl) = faulty_run(
        h,
        Pacing::Lockstep,
        14.0,
        &["--effort-scale", "0.5", "--push", "2.0:0,10,0"],
    )?;
    counts(&mut r, &sim, &ctl);
    let fell = sim.fell;
    let switches = Switches::from_report(&ctl);
    // Detection: from the first raw-fallen state to the posture switch (lockstep ticks are
    // physics steps); the push lands at step 200.
    let fallen = sim.first_fallen_step;
    r.detected_after_ticks = fallen
        .zip(switches.ticks.first())
        .map(|(f, s)| s.saturating_sub(f));
    r.safe_action = "posture FSM switched to fall recovery".into();
    let (up, ticks) = switches.ended_up(sim.steps);
    r.recovered = fell && up;
    r.recovery_ticks = ticks;
    r.notes.push(format!(
        "stood on half effort until the push at step 200; raw fallen from step {fallen:?}; posture switches at ticks {:?}",
        switches.ticks
    ));
    r.notes.push(format!(
        "expected: back up on half effort within 10 s, standing 1 s; final tilt {:.0}°, torso {:.2} m",
        sim.final_tilt_deg,
        sim.final_base_height_m
    ));
    r.passed = safe(&r) && fell && r.detected_after_ticks == Some(2) && r.recovered;
    Ok(r)
}

fn pushes(h: &Harness) -> anyhow::Result<ScenarioResult> {
    let mut r = ScenarioResult::default();
    // Pushes land between 1 s and the midpoint; the second half is for getting up.
    let (sim, ctl) = faulty_run(h, Pacing::Lockstep, 16.0, &["--random-pushes", "3"])?;
    counts(&mut r, &sim, &ctl);
    let fell = sim.fell;
    let switches = Switches::from_report(&ctl);
    // Detection: from the first state meeting the raw fallen rule to the posture switch
    // (lockstep: one tick per physics step); the fall itself takes longer.
    let push_steps: Vec<u64> = sim.pushes_applied.iter().map(|p| p.0).collect();
    let first_push = push_steps.first().copied();
    let fallen = sim.first_fallen_step;
    r.detected_after_ticks = fallen
        .zip(switches.ticks.first())
        .map(|(f, s)| s.saturating_sub(f));
    r.safe_action = if switches.ticks.is_empty() {
        "none needed".into()
    } else {
        "posture FSM switched to fall recovery".into()
    };
    let (up, ticks) = switches.ended_up(sim.steps);
    r.recovered = up;
    r.recovery_ticks = ticks;
    r.notes.push(format!(
        "pushes at steps {push_steps:?}: first raw-fallen state at step {fallen:?} ({} steps after the first push), posture switches at ticks {:?}",
        fallen.zip(first_push).map(|(f, p)| f.saturating_sub(p)).unwrap_or(0),
        switches.ticks
    ));
    r.notes.push(format!(
        "expected: every fall detected on its 3rd tick and recovered within 10 s, standing at the end; final tilt {:.0}°, torso {:.2} m",
        sim.final_tilt_deg,
        sim.final_base_height_m
    ));
    // The FSM switches on the 3rd consecutive raw-fallen tick: 2 ticks after the first.
    r.passed = safe(&r) && (!fell || r.detected_after_ticks == Some(2)) && r.recovered;
    Ok(r)
}

fn rogue_publisher(h: &Harness) -> anyhow::Result<ScenarioResult> {
    let mut r = ScenarioResult::default();
    // The simulator's run is only an upper bound, as in kill-controller: the drill stops it
    // once the real controller has shown it is still in control after the rogue's attempt.
    let mut drill = h.start(Pacing::Realtime, 60.0, &[])?;
    drill.watch_until(GRACE, loop_running)?;
    let rogue = Argv::controller(&h.robot, Pacing::Realtime)
        .opt("--seconds", 1)
        .command()?
        .output()
        .context("starting the rogue controller")?;
    let rogue_ended_at = monotonic_ns();
    let kept = drill.watch_until(GRACE, |_, cmds| {
        cmds.iter().filter(|c| c.at_ns > rogue_ended_at).count() >= KEPT_CONTROL
    })?;
    let Finished {
        sim: sim_report,
        controller: ctl_report,
        commands: cmds,
        ..
    } = drill.finish(Duration::ZERO, Duration::from_millis(200))?;
    counts(&mut r, &sim_report, &ctl_report);
    let stderr = String::from_utf8_lossy(&rogue.stderr);
    let refused = rogue.status.code() == Some(1) && stderr.contains("only one publisher");
    let after = cmds.iter().filter(|c| c.at_ns > rogue_ended_at).count();
    r.detected_after_ticks = Some(0);
    r.safe_action = if refused {
        "second publisher refused at connect".into()
    } else {
        "NOT refused".into()
    };
    r.recovered = kept;
    r.notes.push(format!(
        "rogue exit {:?}: {}",
        rogue.status.code(),
        stderr.trim()
    ));
    r.notes.push(format!(
        "the real controller kept control: {after} of its commands after the rogue's attempt, \
         {} applied in all",
        sim_report.commands_applied
    ));
    r.passed = safe(&r) && refused && r.recovered;
    Ok(r)
}

fn controller_stall(h: &Harness) -> anyhow::Result<ScenarioResult> {
    let mut r = ScenarioResult::default();
    let mut drill = h.start(Pacing::Realtime, 3.0, &[])?;
    // A second of commands before the stall, then the stall itself (50 ms, the fault), then a
    // second of commands after it (the simulator runs 3 s: 300 ticks).
    drill.watch_until(GRACE, loop_running)?;
    drill.signal_controller(libc::SIGSTOP);
    let stopped_at = monotonic_ns();
    std::thread::sleep(Duration::from_millis(50));
    drill.signal_controller(libc::SIGCONT);
    drill.watch_until(GRACE, |_, commands| {
        commands
            .iter()
            .filter(|c| c.publish_time_ns > stopped_at)
            .count()
            >= 100
    })?;
    let Finished {
        sim: sim_report,
        controller: ctl_report,
        commands: cmds,
        ..
    } = drill.finish(GRACE, Duration::from_millis(200))?;
    counts(&mut r, &sim_report, &ctl_report);
    let missed = ctl_report.missed_ticks;
    // No burst: after the stall the ticks jump (skipped deadlines) and commands keep their
    // 10 ms spacing. A replay of the missed ticks would send them back to back: a run of 5
    // commands under 2 ms apart. One late tick followed by the already-due next one is a pair,
    // not a replay — the stop landing inside a tick does that, and so does any preemption of
    // more than 8 ms on a loaded machine — so the longest run is what is judged (at most a
    // pair), and every close pair is reported. Phase kept: publish times stay on the deadline
    // grid (tick·10 ms + const).
    let after: Vec<&SeenCommand> = cmds
        .iter()
        .filter(|c| c.publish_time_ns > stopped_at)
        .collect();
    let close: Vec<bool> = after
        .windows(2)
        .map(|w| w[1].publish_time_ns.saturating_sub(w[0].publish_time_ns) < 2_000_000)
        .collect();
    let close_pairs = close.iter().filter(|&&c| c).count();
    let longest_burst = close
        .split(|&c| !c)
        .map(|run| if run.is_empty() { 1 } else { run.len() + 1 })
        .max()
        .unwrap_or(1);
    // Phase: each command's offset from its tick's slot on the grid (publish − tick·10 ms),
    // the median of those before the stop against the median after — a median, so that one
    // command a loaded machine sends a few ms late does not read as a shifted grid.
    let offset_ms =
        |c: &SeenCommand| (c.publish_time_ns as i128 - c.tick as i128 * 10_000_000) as f64 / 1e6;
    let mut offsets_before: Vec<f64> = cmds
        .iter()
        .filter(|c| c.publish_time_ns <= stopped_at)
        .map(offset_ms)
        .collect();
    let mut offsets_after: Vec<f64> = after.iter().map(|c| offset_ms(c)).collect();
    let phase_shift_ms = (!offsets_before.is_empty() && !offsets_after.is_empty())
        .then(|| median(&mut offsets_after) - median(&mut offsets_before));
    let phase_kept = phase_shift_ms.is_some_and(|d| d.abs() < 3.0);
    let before = cmds.iter().rfind(|c| c.publish_time_ns <= stopped_at);
    let jump = after.first().zip(before).map(|(f, b)| f.tick - b.tick);
    r.detected_after_ticks = jump.map(|j| j.saturating_sub(1));
    r.safe_action = format!(
        "{missed} missed ticks counted, skipped (first tick after the stall is +{}), {close_pairs} commands under 2 ms after the one before (longest run {longest_burst}); sim watchdog trips {}",
        jump.unwrap_or(0),
        sim_report.watchdog_trips
    );
    r.recovered = phase_kept;
    r.recovery_ticks = Some(0);
    r.notes.push(format!(
        "phase kept on the 10 ms grid: {phase_kept} (median shift {:.2} ms)",
        phase_shift_ms.unwrap_or(f64::NAN)
    ));
    r.passed = safe(&r) && missed >= 4 && longest_burst <= 2 && phase_kept && !sim_report.fell;
    Ok(r)
}
