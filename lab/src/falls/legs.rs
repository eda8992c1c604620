//! The legs in the half second before a fall: did the joints follow their targets down (a
//! commanded crouch, the walking network's doing), or give way under load (torque at the
//! limit, targets not reached)? A sink — the torso below the fall rule's height line with the
//! robot upright — can be either, and the cure differs: a different walk, or more torque.

use serde::Serialize;
use tinker_shared::{JOINTS, JointKind, NUM_JOINTS};

/// How far back [`Legs`] looks, ticks at 100 Hz.
pub const LEGS_WINDOW_TICKS: usize = 50;
/// A joint counts as torque-limited at this share of its rated peak torque.
const LIMITED_SHARE_OF_PEAK: f64 = 0.95;

/// One tick of the legs, from the state and the command of that tick.
#[derive(Debug, Clone, Copy)]
pub struct LegSample {
    /// The two knees' mean flexion, measured and commanded, rad (positive = bent, whatever the
    /// leg's sign convention).
    knee_flexion_rad: f64,
    knee_target_rad: f64,
    /// How many of the ten joints were at the torque limit.
    limited_joints: u32,
}

impl LegSample {
    pub fn new(
        q: &[f64; NUM_JOINTS],
        q_target: &[f64; NUM_JOINTS],
        tau: &[f64; NUM_JOINTS],
    ) -> Self {
        let knees = JOINTS
            .iter()
            .enumerate()
            .filter(|(_, j)| j.kind == JointKind::Knee);
        let (mut flexion, mut target, mut n) = (0.0, 0.0, 0.0);
        for (i, j) in knees {
            let sign = j.crouch_gain.signum();
            flexion += sign * q[i];
            target += sign * q_target[i];
            n += 1.0;
        }
        let limited_joints = JOINTS
            .iter()
            .zip(tau)
            .filter(|(j, t)| t.abs() >= LIMITED_SHARE_OF_PEAK * j.effort)
            .count() as u32;
        Self {
            knee_flexion_rad: flexion / n,
            knee_target_rad: target / n,
            limited_joints,
        }
    }
}

/// The legs over the [`LEGS_WINDOW_TICKS`] before a fall's onset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Legs {
    /// How much more the knees were bent at the onset than at the window's start, measured
    /// and commanded, rad.
    pub knee_flexion_change_rad: f64,
    pub knee_target_change_rad: f64,
    /// Commanded minus measured knee flexion at the onset, rad (positive: the knees were bent
    /// less than asked).
    pub knee_tracking_error_rad: f64,
    /// Share of the window's joint samples (all ten joints) at ≥ 95 % of their rated torque.
    pub torque_limited_share: f64,
}

impl Legs {
    /// From the samples oldest first; `None` with fewer than two.
    pub fn over(samples: impl DoubleEndedIterator<Item = LegSample> + Clone) -> Option<Self> {
        let first = samples.clone().next()?;
        let last = samples.clone().next_back()?;
        let (mut limited, mut count) = (0u32, 0u32);
        for s in samples {
            limited += s.limited_joints;
            count += 1;
        }
        (count >= 2).then(|| Self {
            knee_flexion_change_rad: last.knee_flexion_rad - first.knee_flexion_rad,
            knee_target_change_rad: last.knee_target_rad - first.knee_target_rad,
            knee_tracking_error_rad: last.knee_target_rad - last.knee_flexion_rad,
            torque_limited_share: limited as f64 / (count as f64 * NUM_JOINTS as f64),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tinker_shared::joints::crouch_pose;

    /// The legs over two ticks, each (position, target, torque).
    fn two_ticks(
        first: ([f64; NUM_JOINTS], [f64; NUM_JOINTS], [f64; NUM_JOINTS]),
        last: ([f64; NUM_JOINTS], [f64; NUM_JOINTS], [f64; NUM_JOINTS]),
    ) -> Legs {
        let sample = |(q, t, tau): ([f64; NUM_JOINTS], _, _)| LegSample::new(&q, &t, &tau);
        Legs::over([sample(first), sample(last)].into_iter()).expect("two samples")
    }

    #[test]
    fn a_crouch_that_the_joints_follow_reads_as_commanded_and_tracked() {
        let q0 = crouch_pose(0.5);
        let q1 = crouch_pose(0.7);
        let quiet = [0.0; NUM_JOINTS];
        let legs = two_ticks((q0, q0, quiet), (q1, q1, quiet));
        // The knee's crouch gain is 2: 0.2 rad deeper crouch is 0.4 rad more knee, both legs.
        assert!(
            (legs.knee_flexion_change_rad - 0.4).abs() < 1e-12,
            "{legs:?}"
        );
        assert!(
            (legs.knee_target_change_rad - 0.4).abs() < 1e-12,
            "{legs:?}"
        );
        assert!(legs.knee_tracking_error_rad.abs() < 1e-12, "{legs:?}");
        assert_eq!(legs.torque_limited_share, 0.0);
    }

    #[test]
    fn knees_that_give_way_at_the_torque_limit_read_as_untracked_and_limited() {
        let asked = crouch_pose(0.5);
        let sagged = crouch_pose(0.6);
        let peak: [f64; NUM_JOINTS] = std::array::from_fn(|i| JOINTS[i].effort);
        let legs = two_ticks((asked, asked, peak), (sagged, asked, peak));
        assert!(
            (legs.knee_flexion_change_rad - 0.2).abs() < 1e-12,
            "{legs:?}"
        );
        assert_eq!(legs.knee_target_change_rad, 0.0);
        assert!(
            (legs.knee_tracking_error_rad + 0.2).abs() < 1e-12,
            "{legs:?}"
        );
        assert_eq!(legs.torque_limited_share, 1.0);
    }

    #[test]
    fn one_sample_is_not_a_window() {
        let q = crouch_pose(0.5);
        let s = LegSample::new(&q, &q, &[0.0; NUM_JOINTS]);
        assert_eq!(Legs::over([s].into_iter()), None);
    }
}
