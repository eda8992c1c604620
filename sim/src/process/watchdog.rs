//! The servo watchdog, as motor drivers have on a lost bus: when no fresh command arrives for
//! a few control periods, the stiffness ramps down to zero (damping kept) over a fixed time;
//! a fresh command ramps it back up, so control resumes without a jolt.

use crate::robot::servo::{ServoCommand, ServoMode};
use tinker_shared::NUM_JOINTS;

/// Watchdog timing, in physics steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WatchdogConfig {
    /// Steps without a fresh command before the ramp starts (3 control periods).
    pub timeout_steps: u32,
    /// Steps of the ramp down to `Damping` (~0.5 s).
    pub ramp_down_steps: u32,
    /// Steps of the ramp back up on fresh commands (50 ms).
    pub ramp_up_steps: u32,
}

impl Default for WatchdogConfig {
    fn default() -> Self {
        Self {
            timeout_steps: 3,
            ramp_down_steps: 50,
            ramp_up_steps: 5,
        }
    }
}

/// Watchdog state: `stiffness` is the share of kp the servos apply (1 = full control).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoWatchdog {
    config: WatchdogConfig,
    steps_since_fresh: u32,
    stiffness: f64,
    /// Whether any command was ever received (before that, the sim's own hold pose rules).
    armed: bool,
    /// Times the watchdog fired (ramp started).
    pub trips: u64,
}

impl ServoWatchdog {
    pub fn new(config: WatchdogConfig) -> Self {
        Self {
            config,
            steps_since_fresh: 0,
            stiffness: 1.0,
            armed: false,
            trips: 0,
        }
    }

    /// A fresh command arrived this step.
    pub fn fresh(&mut self) {
        self.armed = true;
        self.steps_since_fresh = 0;
    }

    /// Advances one physics step; returns the stiffness share to apply this step.
    pub fn step(&mut self) -> f64 {
        if !self.armed {
            return 1.0;
        }
        self.steps_since_fresh = self.steps_since_fresh.saturating_add(1);
        if self.steps_since_fresh > self.config.timeout_steps {
            if self.stiffness == 1.0 {
                self.trips += 1;
            }
            self.stiffness -= 1.0 / self.config.ramp_down_steps.max(1) as f64;
        } else {
            self.stiffness += 1.0 / self.config.ramp_up_steps.max(1) as f64;
        }
        // Snap the ends so float steps land exactly on full control / full damping.
        const SNAP: f64 = 1e-9;
        self.stiffness = match self.stiffness {
            s if s >= 1.0 - SNAP => 1.0,
            s if s <= SNAP => 0.0,
            s => s,
        };
        self.stiffness
    }

    /// True while the servos are not fully following commands.
    pub fn degraded(&self) -> bool {
        self.armed && self.stiffness < 1.0
    }

    /// The mode and commands actually applied: kp scaled by the stiffness share; at zero the
    /// servos are in `Damping`.
    pub fn apply(
        &self,
        mode: ServoMode,
        commands: &[ServoCommand; NUM_JOINTS],
    ) -> (ServoMode, [ServoCommand; NUM_JOINTS]) {
        if !self.armed || self.stiffness >= 1.0 {
            return (mode, *commands);
        }
        let mut out = *commands;
        for c in &mut out {
            c.kp *= self.stiffness;
            c.tau_ff *= self.stiffness;
        }
        let mode = if self.stiffness <= 0.0 && mode == ServoMode::Active {
            ServoMode::Damping
        } else {
            mode
        };
        (mode, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_to_damping_after_the_timeout_and_back_up() {
        let mut w = ServoWatchdog::new(WatchdogConfig::default());
        assert_eq!(w.step(), 1.0, "not armed before the first command");
        w.fresh();
        for _ in 0..3 {
            assert_eq!(w.step(), 1.0);
        }
        let first = w.step();
        assert!(first < 1.0 && first > 0.9);
        for _ in 0..60 {
            w.step();
        }
        let cmds = [ServoCommand::hold(0.1, 100.0, 3.0); NUM_JOINTS];
        let (mode, out) = w.apply(ServoMode::Active, &cmds);
        assert_eq!(mode, ServoMode::Damping);
        assert_eq!(out[0].kp, 0.0);
        assert_eq!(out[0].kd, 3.0);
        assert_eq!(w.trips, 1);
        w.fresh();
        let mut s = 0.0;
        for _ in 0..5 {
            s = w.step();
            w.fresh();
        }
        assert!((s - 1.0).abs() < 1e-9, "{s}");
        assert!(!w.degraded());
    }
}
