//! Falls and recoveries of one robot, judged from the posture its controller reports, by the
//! recovery evaluation's rule: a fall is recovered when the controller says standing again and
//! keeps saying it for 1 s, within 10 s of the fall. Falling again before that second is over is
//! the same fall going on (chatter at the threshold is not a recovery).

use serde::Serialize;

/// The robot must be back up within this long of a fall, s.
pub const RECOVERY_LIMIT_S: f64 = 10.0;
/// …and then stay up this long, s.
pub const HOLD_S: f64 = 1.0;

#[derive(Debug, Clone, Copy, PartialEq, Default)]
enum State {
    #[default]
    Up,
    Down {
        since: f64,
    },
    Rising {
        since: f64,
        up_at: f64,
    },
}

/// Counts one robot's falls and recoveries.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct FallTracker {
    #[serde(skip)]
    state: State,
    /// Whether the current fall has already been counted unrecovered.
    #[serde(skip)]
    late: bool,
    pub falls: u32,
    pub recoveries: u32,
    /// Falls not recovered within the limit.
    pub unrecovered: u32,
    /// Recovery times of the recovered falls (fall → standing), s.
    pub recovery_times_s: Vec<f64>,
}

impl Default for FallTracker {
    fn default() -> Self {
        Self {
            state: State::Up,
            late: false,
            falls: 0,
            recoveries: 0,
            unrecovered: 0,
            recovery_times_s: Vec::new(),
        }
    }
}

impl FallTracker {
    /// The posture at sim time `t` (call once per step).
    pub fn update(&mut self, fallen: bool, t: f64) {
        self.state = match (self.state, fallen) {
            (State::Up, false) => State::Up,
            (State::Up, true) => {
                self.falls += 1;
                self.late = false;
                State::Down { since: t }
            }
            (State::Down { since }, true) | (State::Rising { since, .. }, true) => {
                State::Down { since }
            }
            (State::Down { since }, false) => State::Rising { since, up_at: t },
            (State::Rising { since, up_at }, false) => {
                if t - up_at >= HOLD_S {
                    if !self.late {
                        self.recoveries += 1;
                        self.recovery_times_s.push(up_at - since);
                    }
                    State::Up
                } else {
                    State::Rising { since, up_at }
                }
            }
        };
        if let State::Down { since } | State::Rising { since, .. } = self.state {
            let limit_passed = match self.state {
                State::Rising { up_at, .. } => up_at - since > RECOVERY_LIMIT_S,
                _ => t - since > RECOVERY_LIMIT_S,
            };
            if limit_passed && !self.late {
                self.late = true;
                self.unrecovered += 1;
            }
        }
    }

    /// Whether the robot is down (or not yet held up for 1 s).
    pub fn is_down(&self) -> bool {
        self.state != State::Up
    }

    /// A fall still going on at the end, not yet judged (younger than the limit).
    pub fn pending(&self) -> bool {
        self.is_down() && !self.late
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feed(t: &mut FallTracker, from: f64, to: f64, fallen: bool) {
        let mut s = from;
        while s < to - 1e-9 {
            t.update(fallen, s);
            s += 0.01;
        }
    }

    #[test]
    fn a_fall_recovered_and_held_counts_with_its_time() {
        let mut t = FallTracker::default();
        feed(&mut t, 0.0, 1.0, false);
        feed(&mut t, 1.0, 3.0, true);
        feed(&mut t, 3.0, 4.5, false);
        assert_eq!((t.falls, t.recoveries, t.unrecovered), (1, 1, 0));
        assert!((t.recovery_times_s[0] - 2.0).abs() < 0.02);
        assert!(!t.is_down());
    }

    #[test]
    fn chatter_is_one_fall_and_not_a_recovery_until_held() {
        let mut t = FallTracker::default();
        feed(&mut t, 0.0, 1.0, true);
        for k in 0..5 {
            let s = 1.0 + k as f64;
            feed(&mut t, s, s + 0.5, false);
            feed(&mut t, s + 0.5, s + 1.0, true);
        }
        assert_eq!((t.falls, t.recoveries), (1, 0));
        assert!(t.pending());
        feed(&mut t, 6.0, 12.0, true);
        assert_eq!(t.unrecovered, 1);
        // Getting up after the limit is not a recovery.
        feed(&mut t, 12.0, 14.0, false);
        assert_eq!((t.falls, t.recoveries, t.unrecovered), (1, 0, 1));
    }
}
