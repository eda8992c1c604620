//! One spell down, tallied tick by tick: the other robot near it (standing or down) and the
//! least distances to it and to a wall.

use serde::Serialize;

use super::{NEAR_OPPONENT_M, Seen};

/// What was around a robot through one spell down, counted in ticks: whether the other robot
/// lay near it (a scrum, both down), stood near it (over it, or pushing it), or was away. Why: a
/// long spell's pose alone got up in the training environment as often as any (`frn_check
/// --recorded`), so what held the robot down was looked for in what the recording can tell —
/// and over 100 matches the opponent stood near through most of one long spell of eight, and
/// lay near in none (docs/experiments.md "Where a get-up fails").
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Spell {
    pub ticks: u64,
    /// Robot time of its last tick down, s (for a spell the recording ends in).
    pub until_t: f64,
    /// Ticks with the opponent within [`NEAR_OPPONENT_M`] and standing, and down too.
    pub opponent_near_standing: u64,
    pub opponent_near_down: u64,
    /// Ticks with the opponent down, near or not.
    pub opponent_down: u64,
    /// Least distances through the spell, m.
    pub least_opponent_m: Option<f64>,
    pub least_wall_m: Option<f64>,
    /// The torso's lowest height through the spell, m, and the robot time it was reached, s:
    /// a spell splits into the fall (to the lowest) and the get-up (from it to the hand-over).
    pub least_height_m: Option<f64>,
    pub lowest_t: f64,
    /// The most the torso tilted through the spell, degrees (a robot that sank below the
    /// height line without tipping stays near the fall rule's 25°).
    pub most_tilt_deg: f64,
}

impl Spell {
    /// One tick down at robot time `t`: what was seen, the opponent's posture, the torso's
    /// height (m) and tilt (degrees).
    pub(super) fn add(
        &mut self,
        t: f64,
        seen: Seen,
        opponent_fallen: Option<bool>,
        (height_m, tilt_deg): (f64, f64),
    ) {
        self.ticks += 1;
        self.until_t = t;
        if self.least_height_m.is_none_or(|h| height_m < h) {
            self.least_height_m = Some(height_m);
            self.lowest_t = t;
        }
        self.most_tilt_deg = self.most_tilt_deg.max(tilt_deg);
        let near = seen.opponent_m.is_some_and(|d| d < NEAR_OPPONENT_M);
        let down = opponent_fallen == Some(true);
        self.opponent_near_standing += (near && opponent_fallen == Some(false)) as u64;
        self.opponent_near_down += (near && down) as u64;
        self.opponent_down += down as u64;
        let min = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        self.least_opponent_m = min(self.least_opponent_m, seen.opponent_m);
        self.least_wall_m = min(self.least_wall_m, seen.wall_m);
    }

    /// Share of the spell's ticks, 0 for an empty spell.
    pub fn share(&self, ticks: u64) -> f64 {
        if self.ticks == 0 {
            0.0
        } else {
            ticks as f64 / self.ticks as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::falls::legs::LegSample;

    fn seen(opponent_m: f64) -> Seen {
        Seen {
            opponent_m: Some(opponent_m),
            wall_m: Some(1.0),
            ball_m: None,
            ball_wall_m: None,
            legs: LegSample::new(
                &[0.0; 10],
                &[0.0; 10],
                &[0.0; 10],
                &tinker_controller::oscillator::phase(0, 30),
            ),
        }
    }

    #[test]
    fn a_spell_counts_the_opponent_near_standing_and_near_down_apart() {
        let mut spell = Spell::default();
        assert_eq!(
            spell.share(spell.ticks),
            0.0,
            "an empty spell has no shares"
        );
        spell.add(1.00, seen(0.3), Some(false), (0.25, 30.0)); // near, standing
        spell.add(1.01, seen(0.4), Some(true), (0.15, 95.0)); // near, down
        spell.add(1.02, seen(2.0), Some(true), (0.16, 90.0)); // away, down
        spell.add(1.03, seen(0.2), None, (0.20, 40.0)); // near, posture unknown (one stream)
        assert_eq!((spell.ticks, spell.until_t), (4, 1.03));
        assert_eq!(spell.opponent_near_standing, 1);
        assert_eq!(spell.opponent_near_down, 1);
        assert_eq!(spell.opponent_down, 2);
        assert_eq!(spell.least_opponent_m, Some(0.2));
        assert_eq!(spell.least_wall_m, Some(1.0));
        assert_eq!(spell.share(spell.opponent_down), 0.5);
        // The lowest torso and when, the most tilt.
        assert_eq!((spell.least_height_m, spell.lowest_t), (Some(0.15), 1.01));
        assert_eq!(spell.most_tilt_deg, 95.0);
    }
}
