//! The legs in the half second before a fall: did the joints follow their targets down (a
//! commanded crouch, the walking network's doing), or give way under load (torque at the
//! limit, targets not reached)? A sink — the torso below the fall rule's height line with the
//! robot upright — can be either, and the cure differs: a different walk, or more torque.

use serde::Serialize;
use tinker_controller::oscillator::{self, Phase, WALK};
use tinker_shared::{JOINTS, JointKind, NUM_JOINTS, Side};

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
    /// The stance leg's knee target beyond the walk oscillator's at this tick's phase, rad
    /// (positive = bent more): what the walking network itself asked of the leg carrying the
    /// robot, where the swing leg's bend is mostly the gait's.
    stance_knee_residual_rad: f64,
    /// How many of the ten joints were at the torque limit.
    limited_joints: u32,
}

impl LegSample {
    /// One tick's positions, targets and torques, at the gait phase of its tick index.
    pub fn new(
        q: &[f64; NUM_JOINTS],
        q_target: &[f64; NUM_JOINTS],
        tau: &[f64; NUM_JOINTS],
        phase: &Phase,
    ) -> Self {
        // The right leg swings while u_f1 > 0, the left while u_f2 > 0.
        let stance = if phase.u_f1 >= phase.u_f2 {
            Side::Left
        } else {
            Side::Right
        };
        let gait = oscillator::targets(&WALK, phase, &[0.0; NUM_JOINTS]);
        let stance_knee = JOINTS
            .iter()
            .position(|j| j.kind == JointKind::Knee && j.side == stance)
            .expect("a knee per leg");
        let stance_knee_residual_rad =
            JOINTS[stance_knee].crouch_gain.signum() * (q_target[stance_knee] - gait[stance_knee]);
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
            stance_knee_residual_rad,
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
    /// The stance knee's residual ([`LegSample`]) at the onset and averaged over the window, rad.
    pub stance_knee_residual_rad: f64,
    pub stance_knee_residual_mean_rad: f64,
}

impl Legs {
    /// From the samples oldest first; `None` with fewer than two.
    pub fn over(samples: impl DoubleEndedIterator<Item = LegSample> + Clone) -> Option<Self> {
        let first = samples.clone().next()?;
        let last = samples.clone().next_back()?;
        let (mut limited, mut count, mut residual) = (0u32, 0u32, 0.0);
        for s in samples {
            limited += s.limited_joints;
            residual += s.stance_knee_residual_rad;
            count += 1;
        }
        (count >= 2).then(|| Self {
            knee_flexion_change_rad: last.knee_flexion_rad - first.knee_flexion_rad,
            knee_target_change_rad: last.knee_target_rad - first.knee_target_rad,
            knee_tracking_error_rad: last.knee_target_rad - last.knee_flexion_rad,
            torque_limited_share: limited as f64 / (count as f64 * NUM_JOINTS as f64),
            stance_knee_residual_rad: last.stance_knee_residual_rad,
            stance_knee_residual_mean_rad: residual / count as f64,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tinker_shared::joints::crouch_pose;

    /// A phase with neither leg swinging: the left leg carries the robot.
    fn standing() -> Phase {
        Phase {
            u_f1: 0.0,
            u_f2: 0.0,
            encoding: [0.0, 1.0],
        }
    }

    /// The legs over two ticks, each (position, target, torque).
    fn two_ticks(
        first: ([f64; NUM_JOINTS], [f64; NUM_JOINTS], [f64; NUM_JOINTS]),
        last: ([f64; NUM_JOINTS], [f64; NUM_JOINTS], [f64; NUM_JOINTS]),
    ) -> Legs {
        let sample =
            |(q, t, tau): ([f64; NUM_JOINTS], _, _)| LegSample::new(&q, &t, &tau, &standing());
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
        let s = LegSample::new(&q, &q, &[0.0; NUM_JOINTS], &standing());
        assert_eq!(Legs::over([s].into_iter()), None);
    }

    #[test]
    fn the_stance_knees_residual_is_its_target_beyond_the_gait() {
        let t1 = 30;
        let mid_right_swing = oscillator::phase(14, t1);
        let mut asked = oscillator::targets(&WALK, &mid_right_swing, &[0.0; NUM_JOINTS]);
        let left_knee = 3;
        assert_eq!(JOINTS[left_knee].kind, JointKind::Knee);
        assert_eq!(JOINTS[left_knee].side, Side::Left);
        // The gait alone: no residual on the stance (left) leg, however bent the swing knee.
        let quiet = [0.0; NUM_JOINTS];
        let gait_only = LegSample::new(&asked, &asked, &quiet, &mid_right_swing);
        assert!(gait_only.stance_knee_residual_rad.abs() < 1e-12);
        // The network bends the stance knee 0.2 rad more.
        asked[left_knee] += JOINTS[left_knee].crouch_gain.signum() * 0.2;
        let bent = LegSample::new(&asked, &asked, &quiet, &mid_right_swing);
        assert!((bent.stance_knee_residual_rad - 0.2).abs() < 1e-12);
        let legs = Legs::over([gait_only, bent].into_iter()).expect("two samples");
        assert!(
            (legs.stance_knee_residual_rad - 0.2).abs() < 1e-12,
            "{legs:?}"
        );
        assert!(
            (legs.stance_knee_residual_mean_rad - 0.1).abs() < 1e-12,
            "{legs:?}"
        );
    }
}
