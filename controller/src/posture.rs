//! Posture: the raw fall rule (`tinker_shared::fall`, shared with the simulator's own fall
//! count), the rise rule's hysteresis under it, and the debounced posture state machine.

pub use tinker_shared::fall::{FALL_HEIGHT_M, FALL_TILT_DEG, is_fallen_raw, tilt_deg, tilt_rad};

/// Tilt below which a fallen robot counts as up again, degrees: [`FALL_TILT_DEG`] less 3°.
///
/// Why: the paper's rule alone hands the walking network a robot that has just crossed 25° on
/// its way up, mostly mid-swing, and most of those fell again within 2 s; 22° scored more
/// goals in matches with no more unrecovered falls (the measurements: docs/experiments.md "The
/// hand-over: the rise rule").
pub const RISE_TILT_DEG: f64 = 22.0;

/// Highest base height a rise rule may ask for, m: the oscillator's stance is 0.29–0.32 m
/// (docs/sources.md §6) and its mean as low as 0.29, so a line above 0.28 could keep a standing robot
/// "fallen".
pub const RISE_HEIGHT_MAX_M: f64 = 0.28;

/// A rise rule that is not hysteresis under the fall rule, or that a standing robot cannot meet.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RiseRuleError {
    #[error("rise tilt must be in (0, {FALL_TILT_DEG}] degrees, got {0}")]
    Tilt(f64),
    #[error("rise height must be in [{FALL_HEIGHT_M}, {RISE_HEIGHT_MAX_M}] m, got {0}")]
    Height(f64),
}

impl RiseRuleError {
    /// The command-line option that sets the refused line, so that every binary taking the
    /// rule (controller, match, trainers, evaluations) names the same one.
    pub fn option_name(&self) -> &'static str {
        match self {
            Self::Tilt(_) => "--rise-tilt-deg",
            Self::Height(_) => "--rise-height-m",
        }
    }
}

/// What counts as up again once fallen: hysteresis under the fall rule, which is still the
/// paper's (tilt > 25° or torso below 0.22 m).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RiseRule {
    /// Tilt the torso must be back below, degrees (≤ [`FALL_TILT_DEG`]).
    pub tilt_deg: f64,
    /// Base height the torso must be back above, metres (≥ [`FALL_HEIGHT_M`]).
    pub height_m: f64,
}

impl Default for RiseRule {
    /// Up again below [`RISE_TILT_DEG`] and above the fall rule's height.
    fn default() -> Self {
        Self {
            tilt_deg: RISE_TILT_DEG,
            height_m: FALL_HEIGHT_M,
        }
    }
}

impl RiseRule {
    /// The paper's rule alone: up again as soon as no longer fallen (what every recording made
    /// before the rise rule existed ran with).
    pub const PAPER: Self = Self {
        tilt_deg: FALL_TILT_DEG,
        height_m: FALL_HEIGHT_M,
    };

    /// The recorded configuration's rule when a recording has none (see [`Self::PAPER`]).
    pub fn paper() -> Self {
        Self::PAPER
    }

    /// A rule from its two lines: at least as strict as the fall rule (else a robot could be
    /// "up" where the fall rule says fallen, and switch back and forth), and one a standing
    /// robot meets.
    pub fn new(tilt_deg: f64, height_m: f64) -> Result<Self, RiseRuleError> {
        if !(tilt_deg.is_finite() && tilt_deg > 0.0 && tilt_deg <= FALL_TILT_DEG) {
            return Err(RiseRuleError::Tilt(tilt_deg));
        }
        if !(height_m.is_finite() && (FALL_HEIGHT_M..=RISE_HEIGHT_MAX_M).contains(&height_m)) {
            return Err(RiseRuleError::Height(height_m));
        }
        Ok(Self { tilt_deg, height_m })
    }

    /// Whether the torso is up by this rule: not fallen by the fall rule (which reads
    /// non-finite input as fallen), and within this rule's lines.
    pub fn is_up(&self, q_wxyz: [f64; 4], base_height_m: f64) -> bool {
        !is_fallen_raw(q_wxyz, base_height_m)
            && tilt_deg(q_wxyz) <= self.tilt_deg
            && base_height_m >= self.height_m
    }

    /// The raw test the posture state machine is fed from `current`: standing falls by the
    /// paper's rule, fallen rises by this one.
    pub fn raw_fallen(&self, current: Posture, q_wxyz: [f64; 4], base_height_m: f64) -> bool {
        match current {
            Posture::Standing => is_fallen_raw(q_wxyz, base_height_m),
            Posture::Fallen => !self.is_up(q_wxyz, base_height_m),
        }
    }
}

/// Debounced posture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Posture {
    Standing,
    Fallen,
}

/// Consecutive agreeing ticks needed before the posture switches (the paper's 3).
pub const DEBOUNCE_TICKS: u32 = 3;

/// The posture state machine: the state follows the raw test only after
/// [`DEBOUNCE_TICKS`] consecutive ticks agree with the change, so one noisy sample never
/// swaps the policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PostureFsm {
    state: Posture,
    streak: u32,
}

impl PostureFsm {
    pub fn new(initial: Posture) -> Self {
        Self {
            state: initial,
            streak: 0,
        }
    }

    /// The current debounced posture.
    pub fn state(&self) -> Posture {
        self.state
    }

    /// Feeds one raw sample; returns `true` when the state switched on this tick.
    pub fn update(&mut self, raw_fallen: bool) -> bool {
        let raw = if raw_fallen {
            Posture::Fallen
        } else {
            Posture::Standing
        };
        if raw == self.state {
            self.streak = 0;
            return false;
        }
        self.streak += 1;
        if self.streak >= DEBOUNCE_TICKS {
            self.state = raw;
            self.streak = 0;
            return true;
        }
        false
    }

    /// Restarts from a measured posture (after a data outage), with no pending streak.
    pub fn reset(&mut self, state: Posture) {
        self.state = state;
        self.streak = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switches_exactly_on_the_third_agreeing_tick() {
        let mut fsm = PostureFsm::new(Posture::Standing);
        assert!(!fsm.update(true));
        assert!(!fsm.update(true));
        assert!(fsm.update(true));
        assert_eq!(fsm.state(), Posture::Fallen);
        // Two standing ticks then a fallen one: the streak restarts.
        assert!(!fsm.update(false));
        assert!(!fsm.update(false));
        assert!(!fsm.update(true));
        assert_eq!(fsm.state(), Posture::Fallen);
        assert!(!fsm.update(false));
        assert!(!fsm.update(false));
        assert!(fsm.update(false));
        assert_eq!(fsm.state(), Posture::Standing);
    }

    #[test]
    fn upright_is_zero_tilt() {
        assert!(tilt_deg([1.0, 0.0, 0.0, 0.0]).abs() < 1e-9);
        // Pure yaw does not tilt.
        let h = 0.7_f64;
        assert!(tilt_deg([h.cos(), 0.0, 0.0, h.sin()]).abs() < 1e-6);
    }

    #[test]
    fn rotation_about_x_tilts_by_its_angle() {
        for deg in [10.0_f64, 30.0, 90.0, 170.0] {
            let h = deg.to_radians() / 2.0;
            let t = tilt_deg([h.cos(), h.sin(), 0.0, 0.0]);
            assert!((t - deg).abs() < 1e-6, "{deg} -> {t}");
        }
    }

    #[test]
    fn the_rise_rule_is_hysteresis_over_the_fall_rule() {
        let tilted = |deg: f64| {
            let h = deg.to_radians() / 2.0;
            [h.cos(), h.sin(), 0.0, 0.0]
        };
        let strict = RiseRule::new(FALL_TILT_DEG - 5.0, FALL_HEIGHT_M + 0.03).unwrap();
        let (upright_z, low_z) = (0.30, strict.height_m - 0.02);
        // Between the two rules: standing stays standing, fallen stays fallen.
        for (q, z) in [
            (tilted(FALL_TILT_DEG - 3.0), upright_z),
            (tilted(5.0), low_z),
        ] {
            assert!(!strict.raw_fallen(Posture::Standing, q, z));
            assert!(strict.raw_fallen(Posture::Fallen, q, z));
        }
        assert!(!strict.raw_fallen(Posture::Fallen, tilted(strict.tilt_deg - 5.0), upright_z));
        assert!(strict.raw_fallen(Posture::Standing, tilted(FALL_TILT_DEG + 5.0), upright_z));
        // The paper's rule is the same both ways.
        let paper = RiseRule::PAPER;
        for (q, z) in [
            (tilted(FALL_TILT_DEG - 3.0), upright_z),
            (tilted(5.0), low_z),
            (tilted(FALL_TILT_DEG + 5.0), upright_z),
        ] {
            let f = is_fallen_raw(q, z);
            assert_eq!(paper.raw_fallen(Posture::Standing, q, z), f);
            assert_eq!(paper.raw_fallen(Posture::Fallen, q, z), f);
        }
        assert!(paper.raw_fallen(Posture::Fallen, [f64::NAN, 0.0, 0.0, 0.0], upright_z));
    }

    #[test]
    fn a_rise_rule_looser_than_the_fall_rule_or_out_of_reach_is_refused() {
        assert!(RiseRule::new(RISE_TILT_DEG, FALL_HEIGHT_M).is_ok());
        assert_eq!(
            RiseRule::new(FALL_TILT_DEG + 1.0, FALL_HEIGHT_M),
            Err(RiseRuleError::Tilt(FALL_TILT_DEG + 1.0))
        );
        assert!(RiseRule::new(f64::NAN, FALL_HEIGHT_M).is_err());
        assert_eq!(
            RiseRule::new(RISE_TILT_DEG, FALL_HEIGHT_M - 0.01),
            Err(RiseRuleError::Height(FALL_HEIGHT_M - 0.01))
        );
        assert!(RiseRule::new(RISE_TILT_DEG, RISE_HEIGHT_MAX_M + 0.01).is_err());
    }

    #[test]
    fn fallen_rule() {
        let up = [1.0, 0.0, 0.0, 0.0];
        assert!(!is_fallen_raw(up, 0.31));
        assert!(is_fallen_raw(up, 0.15));
        let h = 30f64.to_radians() / 2.0;
        assert!(is_fallen_raw([h.cos(), 0.0, h.sin(), 0.0], 0.31));
        assert!(is_fallen_raw([f64::NAN, 0.0, 0.0, 0.0], 0.31));
        assert!(is_fallen_raw(up, f64::NAN));
    }
}
