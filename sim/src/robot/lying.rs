//! The ways of lying the robot is put down in to get up from: on its back, its front, or either
//! side — one definition for the trainer's get-up starts and the simulator's `--lying` spawn, so
//! the evaluation tests the starts the FRN was trained on.

use std::f64::consts::FRAC_PI_2;
use std::fmt;
use std::str::FromStr;

use rand::Rng;
use tinker_shared::NUM_JOINTS;

use super::Placement;

/// Which way the robot lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Lying {
    /// Face up: rotated about body y by −90° (± the tilt jitter).
    Back,
    /// Face down: about body y by +90°.
    Front,
    /// Left side down: about body x by −90°.
    Left,
    /// Right side down: about body x by +90°.
    Right,
}

impl Lying {
    pub const ALL: [Lying; 4] = [Lying::Back, Lying::Front, Lying::Left, Lying::Right];

    pub fn name(self) -> &'static str {
        match self {
            Lying::Back => "back",
            Lying::Front => "front",
            Lying::Left => "left",
            Lying::Right => "right",
        }
    }

    /// The torso's (roll, pitch) for this way of lying, tilted `tilt` rad from upright.
    pub fn roll_pitch(self, tilt: f64) -> (f64, f64) {
        match self {
            Lying::Back => (0.0, -tilt),
            Lying::Front => (0.0, tilt),
            Lying::Left => (-tilt, 0.0),
            Lying::Right => (tilt, 0.0),
        }
    }

    /// From a rotation axis (roll: about x, else about y) and its sign.
    pub fn from_axis(about_x: bool, sign: f64) -> Self {
        match (about_x, sign > 0.0) {
            (true, true) => Lying::Right,
            (true, false) => Lying::Left,
            (false, true) => Lying::Front,
            (false, false) => Lying::Back,
        }
    }
}

impl fmt::Display for Lying {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Lying {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Lying::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| format!("unknown way of lying {s:?}: back, front, left or right"))
    }
}

/// Joint jitter around the crouch, rad, and tilt jitter around 90°, rad.
const JOINT_JITTER: f64 = 0.3;
const TILT_JITTER: f64 = 0.25;

/// A jittered body for lying: the crouch ± 0.3 rad per joint (clamped into the limits), and a
/// tilt of 90° ± 14°. Drawn in this order (joints, then tilt) so that every user of it sees the
/// same stream.
pub fn jitter(rng: &mut impl Rng) -> ([f64; NUM_JOINTS], f64) {
    let mut joints = tinker_shared::joints::nominal_pose();
    for (q, j) in joints.iter_mut().zip(tinker_shared::JOINTS.iter()) {
        *q = j.clamp(*q + rng.random_range(-JOINT_JITTER..JOINT_JITTER));
    }
    let tilt = FRAC_PI_2 + rng.random_range(-TILT_JITTER..TILT_JITTER);
    (joints, tilt)
}

/// The placement of a robot lying `lying` at `xy`, heading `yaw`, with the jittered `joints`
/// and `tilt`, 2 cm above the ground.
pub fn placement(
    lying: Lying,
    joints: [f64; NUM_JOINTS],
    tilt: f64,
    xy: [f64; 2],
    yaw: f64,
) -> Placement {
    let (roll, pitch) = lying.roll_pitch(tilt);
    Placement {
        joints,
        xy,
        yaw,
        roll,
        pitch,
        clearance: 0.02,
    }
}

/// Lying `lying` with a jitter drawn from `rng`.
pub fn draw(rng: &mut impl Rng, lying: Lying, xy: [f64; 2], yaw: f64) -> Placement {
    let (joints, tilt) = jitter(rng);
    placement(lying, joints, tilt, xy, yaw)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn each_way_of_lying_parses_from_its_name_and_nothing_else_does() {
        for l in Lying::ALL {
            assert_eq!(l.name().parse::<Lying>(), Ok(l));
        }
        assert!(
            "sideways"
                .parse::<Lying>()
                .unwrap_err()
                .contains("sideways")
        );
    }

    #[test]
    fn the_axis_and_sign_name_the_way_of_lying_the_roll_and_pitch_put_it_in() {
        for l in Lying::ALL {
            let (roll, pitch) = l.roll_pitch(FRAC_PI_2);
            let about_x = roll != 0.0;
            let sign = if about_x { roll } else { pitch };
            assert_eq!(Lying::from_axis(about_x, sign), l);
        }
    }

    #[test]
    fn a_drawn_pose_is_within_the_jitter_and_the_limits() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for l in Lying::ALL {
            let p = draw(&mut rng, l, [0.0, 0.0], 0.0);
            let tilt = p.roll.abs().max(p.pitch.abs());
            assert!((tilt - FRAC_PI_2).abs() <= TILT_JITTER);
            for (q, j) in p.joints.iter().zip(tinker_shared::JOINTS.iter()) {
                assert!(*q >= j.lower && *q <= j.upper);
            }
        }
    }
}
