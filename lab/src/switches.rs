//! The posture state machine's switches as a controller's report lists them, and the
//! recovery they show: when the robot first got up, and whether every fall was followed by a
//! stand that held. Read by the recovery evaluation and by the fault scenarios.

use crate::supervisor::ControllerReport;

/// Control ticks per second (lockstep: one tick per 10 ms physics step).
pub(crate) const TICKS_PER_S: u64 = 100;
/// A recovery counts once the robot has stood this long.
pub(crate) const HOLD_TICKS: u64 = TICKS_PER_S;
/// A trial fails if the robot is not back up within this long of the fall.
pub(crate) const LIMIT_TICKS: u64 = 10 * TICKS_PER_S;

/// The posture FSM's switches as a controller report gives them: the ticks (alternating
/// fallen, standing, …, the first a fall) and whether they are all there — the report lists the
/// first 256, and a longer history cannot be judged from its start.
#[derive(Debug, Clone, PartialEq)]
pub struct Switches {
    pub ticks: Vec<u64>,
    pub complete: bool,
}

impl Switches {
    /// From a controller's report.
    pub fn from_report(ctl: &ControllerReport) -> Self {
        Self {
            ticks: ctl.posture_switch_ticks.clone(),
            complete: ctl.posture_switches <= ctl.posture_switch_ticks.len() as u64,
        }
    }

    /// No switch at all (a report without a list: nothing seen to fall).
    pub fn none() -> Self {
        Self {
            ticks: Vec::new(),
            complete: true,
        }
    }

    /// Ticks from the first fall to the first return to standing, if any.
    fn first_recovery(&self) -> Option<u64> {
        self.ticks.get(1).map(|up| up - self.ticks[0])
    }

    /// Recovery time in ticks: the first return to standing that then holds for `HOLD_TICKS`,
    /// measured from the first fall, if within `LIMIT_TICKS`. A stand that is the last one
    /// listed while more happened is not known to have held. `last_tick`: the run's last tick.
    pub fn recovery_ticks(&self, last_tick: u64) -> Option<u64> {
        let t = &self.ticks;
        let fell = *t.first()?;
        t.iter()
            .enumerate()
            .skip(1)
            .step_by(2)
            .find(|(i, up)| match t.get(i + 1) {
                Some(next) => next - **up >= HOLD_TICKS,
                None => self.complete && (last_tick + 1).saturating_sub(**up) >= HOLD_TICKS,
            })
            .map(|(_, up)| up - fell)
            .filter(|t| *t <= LIMIT_TICKS)
    }

    /// Whether the robot ended the run up: every fall followed by a return to standing within
    /// 10 s, and the last return held at least 1 s before `last_tick` (an incomplete history:
    /// not up). Also the ticks of the first recovery (None if it never fell).
    pub fn ended_up(&self, last_tick: u64) -> (bool, Option<u64>) {
        let t = &self.ticks;
        let pairs_ok = t.len().is_multiple_of(2)
            && t.chunks(2)
                .all(|p| p[1].saturating_sub(p[0]) <= LIMIT_TICKS);
        let held = t.last().is_none_or(|up| last_tick + 1 >= up + HOLD_TICKS);
        (self.complete && pairs_ok && held, self.first_recovery())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sw(ticks: &[u64], total: u64) -> Switches {
        Switches {
            ticks: ticks.to_vec(),
            complete: total <= ticks.len() as u64,
        }
    }

    #[test]
    fn recovery_counts_only_a_stand_that_holds() {
        // Fell at 100, up at 180 and held to the end.
        assert_eq!(sw(&[100, 180], 2).recovery_ticks(2000), Some(80));
        // Up at 180 for 0.5 s only, down, up again at 400 for good: measured to 400.
        assert_eq!(sw(&[100, 180, 230, 400], 4).recovery_ticks(2000), Some(300));
        // Never up.
        assert_eq!(sw(&[100], 1).recovery_ticks(2000), None);
        // Up, but the run ends before it held 1 s.
        assert_eq!(sw(&[100, 1950], 2).recovery_ticks(2000), None);
        // Up after more than 10 s.
        assert_eq!(sw(&[100, 1200], 2).recovery_ticks(3000), None);
        // Exactly at the limit and the hold.
        assert_eq!(sw(&[100, 1100], 2).recovery_ticks(1199), Some(1000));
        // The last listed stand, with more switches than listed: unknown, not counted; a
        // listed stand confirmed by the next listed switch still counts.
        assert_eq!(sw(&[100, 180], 9).recovery_ticks(2000), None);
        assert_eq!(sw(&[100, 180, 400, 500], 9).recovery_ticks(2000), Some(80));
    }

    #[test]
    fn ended_up_needs_every_fall_recovered_and_held() {
        assert_eq!(sw(&[], 0).ended_up(500), (true, None));
        assert_eq!(sw(&[100, 180], 2).ended_up(500), (true, Some(80)));
        assert_eq!(sw(&[100, 180, 300], 3).ended_up(500), (false, Some(80)));
        assert_eq!(
            sw(&[100, 180, 300, 450], 4).ended_up(500),
            (false, Some(80))
        );
        assert_eq!(sw(&[100, 1200], 2).ended_up(3000), (false, Some(1100)));
        // More switches than the list holds: not judged up.
        assert_eq!(sw(&[100, 180], 5).ended_up(3000), (false, Some(80)));
    }

    #[test]
    fn switches_read_from_a_report_know_when_they_are_cut_off() {
        let report = |ticks: &[u64], switches: u64| ControllerReport {
            posture_switch_ticks: ticks.to_vec(),
            posture_switches: switches,
            ..ControllerReport::default()
        };
        assert_eq!(Switches::from_report(&report(&[5, 9], 2)), sw(&[5, 9], 2));
        assert!(!Switches::from_report(&report(&[5, 9], 300)).complete);
        assert_eq!(Switches::from_report(&report(&[], 0)), sw(&[], 0));
    }
}
