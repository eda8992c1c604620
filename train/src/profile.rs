//! Where a training run's time goes. Every thread the trainer runs on is one slot; each slot's
//! wall time is split into [`Phase`]s, so the shares of a run add up to 100 % with the time a
//! slot waits or has nothing to do counted too. The rollout threads time their physics steps,
//! controller ticks and action draws in thread-local counters (a clock read costs ~25 ns, a
//! step ~100 µs); the rest of a step is the task's bookkeeping.

use std::cell::Cell;
use std::time::{Duration, Instant};

/// What a thread slot spends its time on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Physics steps of the simulated worlds (every robot, preludes and hold ticks included).
    Physics,
    /// The controller's tick (state in, commands out), without the action draws in it.
    ControllerTick,
    /// The policy under training: its forward pass and the Gaussian draw.
    ActionSampling,
    /// The task's reward, episode ends and resets, and the transitions' hand-out.
    Bookkeeping,
    /// A rollout thread done with its environments, waiting for the others.
    BarrierWait,
    /// The critic's values of the rollout and the advantages.
    Gae,
    ActorUpdate,
    CriticUpdate,
    /// The ONNX export, the checkpoint and the curve PNG.
    ExportCheckpoint,
    /// A slot with no work while another runs a one-thread phase.
    Idle,
    /// The main thread's remainder: the observation normaliser, the curve row, the samplers'
    /// refresh, the figures of the iteration.
    Other,
}

impl Phase {
    pub const ALL: [Phase; 11] = [
        Phase::Physics,
        Phase::ControllerTick,
        Phase::ActionSampling,
        Phase::Bookkeeping,
        Phase::BarrierWait,
        Phase::Gae,
        Phase::ActorUpdate,
        Phase::CriticUpdate,
        Phase::ExportCheckpoint,
        Phase::Idle,
        Phase::Other,
    ];

    /// The phase's key in reports.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Physics => "physics",
            Phase::ControllerTick => "controller_tick",
            Phase::ActionSampling => "action_sampling",
            Phase::Bookkeeping => "bookkeeping",
            Phase::BarrierWait => "barrier_wait",
            Phase::Gae => "gae",
            Phase::ActorUpdate => "actor_update",
            Phase::CriticUpdate => "critic_update",
            Phase::ExportCheckpoint => "export_checkpoint",
            Phase::Idle => "idle",
            Phase::Other => "other",
        }
    }
}

/// Thread-seconds per phase and the robot-steps simulated, summed over slots.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseTimes {
    seconds: [f64; Phase::ALL.len()],
    /// Physics steps × robots in the world.
    pub robot_steps: u64,
}

impl PhaseTimes {
    pub fn get(&self, phase: Phase) -> f64 {
        self.seconds[phase as usize]
    }

    pub fn add(&mut self, phase: Phase, seconds: f64) {
        self.seconds[phase as usize] += seconds;
    }

    pub fn merge(&mut self, other: &PhaseTimes) {
        for (a, b) in self.seconds.iter_mut().zip(&other.seconds) {
            *a += b;
        }
        self.robot_steps += other.robot_steps;
    }

    /// All phases' thread-seconds.
    pub fn total(&self) -> f64 {
        self.seconds.iter().sum()
    }

    /// The figures accumulated since `earlier` (a snapshot of the same counter).
    pub fn since(&self, earlier: &PhaseTimes) -> PhaseTimes {
        let mut out = *self;
        for (a, b) in out.seconds.iter_mut().zip(&earlier.seconds) {
            *a -= b;
        }
        out.robot_steps -= earlier.robot_steps;
        out
    }

    /// Each phase's share of the total, in [`Phase::ALL`]'s order.
    pub fn shares(&self) -> Vec<(Phase, f64)> {
        let total = self.total().max(f64::MIN_POSITIVE);
        Phase::ALL
            .iter()
            .map(|&p| (p, self.get(p) / total))
            .collect()
    }
}

thread_local! {
    static TIMED: [Cell<Duration>; 3] = const { [const { Cell::new(Duration::ZERO) }; 3] };
    static ROBOT_STEPS: Cell<u64> = const { Cell::new(0) };
}

/// The phases a rollout thread times itself; the rest of its busy time is bookkeeping.
#[derive(Debug, Clone, Copy)]
pub enum Timed {
    Physics = 0,
    /// A whole controller tick, the action draws in it included.
    Tick = 1,
    ActionSampling = 2,
}

/// Runs `f`, adding its wall time to this thread's `what` counter.
#[inline]
pub fn timed<R>(what: Timed, f: impl FnOnce() -> R) -> R {
    let start = Instant::now();
    let out = f();
    let spent = start.elapsed();
    TIMED.with(|t| {
        let c = &t[what as usize];
        c.set(c.get() + spent);
    });
    out
}

/// Counts `n` robot-steps simulated on this thread.
#[inline]
pub fn count_robot_steps(n: usize) {
    ROBOT_STEPS.with(|c| c.set(c.get() + n as u64));
}

/// This thread's phase times for `busy` seconds of rollout work, counters reset: the timed
/// phases, the tick without its action draws, bookkeeping the rest.
pub fn take_rollout(busy: f64) -> PhaseTimes {
    let [physics, tick, sampling] = TIMED.with(|t| t.each_ref().map(|c| c.take().as_secs_f64()));
    let mut out = PhaseTimes {
        robot_steps: ROBOT_STEPS.with(Cell::take),
        ..PhaseTimes::default()
    };
    out.add(Phase::Physics, physics);
    out.add(Phase::ActionSampling, sampling);
    out.add(Phase::ControllerTick, (tick - sampling).max(0.0));
    out.add(
        Phase::Bookkeeping,
        (busy - physics - tick.max(sampling)).max(0.0),
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rollout_thread_splits_its_busy_time_and_adds_up() {
        let _ = take_rollout(0.0);
        let start = Instant::now();
        timed(Timed::Physics, || {
            std::thread::sleep(Duration::from_millis(20))
        });
        timed(Timed::Tick, || {
            std::thread::sleep(Duration::from_millis(5));
            timed(Timed::ActionSampling, || {
                std::thread::sleep(Duration::from_millis(10))
            });
        });
        count_robot_steps(2);
        std::thread::sleep(Duration::from_millis(5));
        let busy = start.elapsed().as_secs_f64();
        let t = take_rollout(busy);
        assert!(t.get(Phase::Physics) >= 0.020);
        assert!(t.get(Phase::ActionSampling) >= 0.010);
        assert!(t.get(Phase::ControllerTick) >= 0.005);
        assert!(t.get(Phase::ControllerTick) < t.get(Phase::Physics));
        assert!(t.get(Phase::Bookkeeping) >= 0.004);
        assert!(
            (t.total() - busy).abs() < 1e-6,
            "the phases add up to the busy time"
        );
        assert_eq!(t.robot_steps, 2);
        assert_eq!(
            take_rollout(0.0).robot_steps,
            0,
            "taking resets the counters"
        );
    }

    #[test]
    fn shares_add_up_to_one() {
        let mut t = PhaseTimes::default();
        t.add(Phase::Physics, 3.0);
        t.add(Phase::Idle, 1.0);
        let shares = t.shares();
        assert_eq!(shares.len(), Phase::ALL.len());
        assert!((shares.iter().map(|s| s.1).sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(shares[0], (Phase::Physics, 0.75));
    }
}
