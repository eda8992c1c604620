//! The get-up retry: a fall-recovery network that has not got the robot up in a few seconds is
//! stopped for a moment and started again.
//!
//! Why: in matches most falls counted unrecovered were a robot down without a break for tens of
//! seconds, on a side or face down: the FRN, a deterministic network, held a pose that hardly
//! moved the robot, saw much the same state again, and so held the pose again — a fixed point
//! of the closed loop that its training (10 s episodes from starts around the crouch, with
//! exploration noise) never had to leave. Holding the FRN's action at zero for a moment brings
//! the joints back to the recovery oscillator's crouch, a start like the ones it was trained
//! from, and the next attempt starts from there (the measurements: docs/experiments.md "The
//! get-up retry").
//!
//! Only while fallen, only the FRN's action, and never in training (PPO must record the action
//! applied, and the shipped policies were trained without it).

/// After this long fallen, the FRN's action is held at zero for [`RELAX_TICKS`]; then it acts
/// again, and the pair repeats while the robot stays fallen, s (why 5: see [`GetUpRetry`]).
pub const RETRY_AFTER_S: f64 = 5.0;
/// [`RETRY_AFTER_S`] in ticks of the 100 Hz loop.
pub const RETRY_AFTER_TICKS: u32 = (RETRY_AFTER_S * 100.0) as u32;
/// How long the action is held at zero, ticks: the action filter brings u within 2 % of zero in
/// 40 ticks at α = 0.9 (18 at the get-up's 0.8), and the rate limit (20 rad/s) lets the
/// targets reach the crouch from any joint limit in under 20.
pub const RELAX_TICKS: u32 = 60;
/// Longest wait a retry may be given, s: past the match's and the recovery evaluation's 10 s
/// limit it could not save a fall.
pub const RETRY_AFTER_MAX_S: f64 = 10.0;

/// When a get-up is retried. After 5 s it halved the unrecovered falls in matches and left the
/// goals as they were; 3 or 4 s cut short get-ups that were coming (docs/experiments.md "The
/// get-up retry").
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct GetUpRetry {
    /// Ticks fallen before the first retry, and between the end of one and the next.
    pub after_ticks: u32,
    /// Ticks the FRN's action is held at zero per retry.
    pub relax_ticks: u32,
}

impl Default for GetUpRetry {
    fn default() -> Self {
        Self {
            after_ticks: RETRY_AFTER_TICKS,
            relax_ticks: RELAX_TICKS,
        }
    }
}

/// A retry wait that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GetUpRetryError {
    #[error("get-up retry wait must be 0 (off) or in [1, {RETRY_AFTER_MAX_S}] s, got {0}")]
    After(f64),
}

impl GetUpRetryError {
    /// The command-line option that sets the wait, so that every binary taking it names the
    /// same one.
    pub fn option_name(&self) -> &'static str {
        "--getup-retry-s"
    }
}

impl GetUpRetry {
    /// The retry after `after_s` seconds fallen at a control period of `period_s`, or `None`
    /// for 0 (off: the paper's FRN alone).
    pub fn after_seconds(after_s: f64, period_s: f64) -> Result<Option<Self>, GetUpRetryError> {
        if after_s == 0.0 {
            return Ok(None);
        }
        if !(after_s.is_finite() && (1.0..=RETRY_AFTER_MAX_S).contains(&after_s)) {
            return Err(GetUpRetryError::After(after_s));
        }
        Ok(Some(Self {
            after_ticks: (after_s / period_s).round() as u32,
            relax_ticks: RELAX_TICKS,
        }))
    }

    /// Whether the FRN's action is held at zero on the `fallen_ticks`-th tick fallen (1 = the
    /// tick the posture turned fallen).
    pub fn relaxing(&self, fallen_ticks: u32) -> bool {
        let (after, relax) = (self.after_ticks.max(1), self.relax_ticks);
        fallen_ticks > after && (fallen_ticks - after - 1) % (after + relax) < relax
    }

    /// Whether a retry starts on this tick (for the count).
    pub fn starts(&self, fallen_ticks: u32) -> bool {
        self.relax_ticks > 0 && self.relaxing(fallen_ticks) && !self.relaxing(fallen_ticks - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relaxes_after_the_wait_then_acts_again_then_relaxes_again() {
        let r = GetUpRetry {
            after_ticks: 5,
            relax_ticks: 2,
        };
        let pattern: String = (1..=20)
            .map(|t| if r.relaxing(t) { 'z' } else { '.' })
            .collect();
        // Ticks 1–5 act, 6–7 relax, 8–12 act, 13–14 relax, …
        assert_eq!(pattern, ".....zz.....zz.....z");
        let starts: Vec<u32> = (1..=20).filter(|&t| r.starts(t)).collect();
        assert_eq!(starts, [6, 13, 20]);
    }

    #[test]
    fn the_default_waits_five_seconds_and_relaxes_for_0_6() {
        let r = GetUpRetry::default();
        assert!(!(1..=500).any(|t| r.relaxing(t)));
        assert!((501..=560).all(|t| r.relaxing(t)));
        assert!(!(561..=1060).any(|t| r.relaxing(t)));
        assert!(r.relaxing(1061));
        assert_eq!(GetUpRetry::after_seconds(RETRY_AFTER_S, 0.01), Ok(Some(r)));
    }

    #[test]
    fn zero_is_off_and_bad_waits_are_refused_with_the_value() {
        assert_eq!(GetUpRetry::after_seconds(0.0, 0.01), Ok(None));
        for bad in [0.5, 10.5, -1.0, f64::NAN, f64::INFINITY] {
            let e = GetUpRetry::after_seconds(bad, 0.01).unwrap_err();
            assert!(e.to_string().contains(&format!("{bad}")), "{e}");
        }
    }

    #[test]
    fn a_zero_relax_never_relaxes() {
        let r = GetUpRetry {
            after_ticks: 3,
            relax_ticks: 0,
        };
        assert!(!(0..100).any(|t| r.relaxing(t) || r.starts(t)));
    }
}
