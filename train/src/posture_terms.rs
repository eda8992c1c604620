//! The reward terms about the robot's posture that the walking networks' tasks share (the
//! BSKN's and the commanded walk's): the tilt the stability price is paid on, and how far the
//! torso has sunk toward the fall line, which the height price is paid on.

use tinker_controller::observation::gravity_in_body;
use tinker_controller::posture::FALL_HEIGHT_M;

/// Torso height below which the height term starts to cost, m: the walk's lower tail (in
/// matches the standing torso is below it 6 % of the ticks).
pub const HEIGHT_FLOOR_M: f64 = 0.26;

/// The height term's shortfall: 0 at or above [`HEIGHT_FLOOR_M`], 1 at the posture test's line.
pub fn height_shortfall(z: f64) -> f64 {
    ((HEIGHT_FLOOR_M - z) / (HEIGHT_FLOOR_M - FALL_HEIGHT_M)).clamp(0.0, 1.0)
}

/// The torso's pitch and roll, rad, from its orientation `[w, x, y, z]` (through the gravity
/// direction in the torso frame): what R_stability = −w·(|pitch| + |roll|) prices.
pub fn pitch_and_roll(q: [f64; 4]) -> (f64, f64) {
    let g = gravity_in_body(q);
    (g[0].clamp(-1.0, 1.0).asin(), g[1].clamp(-1.0, 1.0).asin())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_height_term_costs_only_the_walks_lower_tail_and_all_of_it_at_the_fall_line() {
        assert_eq!(height_shortfall(0.31), 0.0);
        assert_eq!(height_shortfall(HEIGHT_FLOOR_M), 0.0);
        assert!((height_shortfall(0.24) - 0.5).abs() < 1e-9);
        assert_eq!(height_shortfall(FALL_HEIGHT_M), 1.0);
        assert_eq!(height_shortfall(0.1), 1.0);
    }

    #[test]
    fn upright_is_level_and_a_pitched_torso_pitches() {
        assert_eq!(pitch_and_roll([1.0, 0.0, 0.0, 0.0]), (0.0, 0.0));
        // 0.3 rad about y.
        let h = 0.15f64;
        let (pitch, roll) = pitch_and_roll([h.cos(), 0.0, h.sin(), 0.0]);
        assert!(
            (pitch.abs() - 0.3).abs() < 1e-9 && roll.abs() < 1e-9,
            "{pitch} {roll}"
        );
    }
}
