//! Faults injected where they happen on a real robot: on the wire (a fault layer in the state
//! publisher: drops, delays, corruption) and in the sensors (bias, a stuck encoder). Everything
//! is drawn from one seeded generator, so a seed gives the same faults every run, and every
//! injected fault is counted.

use std::collections::VecDeque;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use tinker_shared::{NUM_JOINTS, RobotState};

/// What to do to the published states.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WireFaultPlan {
    /// Probability that a state is never sent.
    pub drop_probability: f64,
    /// Every state is sent this many steps late (its timestamps unchanged, as a slow link).
    pub delay_steps: u32,
    /// Probability that a state is corrupted (one of [`Corruption`], uniformly).
    pub corrupt_probability: f64,
}

/// The corruptions a broken link or driver produces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corruption {
    Nan,
    Infinity,
    Huge,
    WrongLayout,
    SeqJump,
    SeqRewind,
}

const CORRUPTIONS: [Corruption; 6] = [
    Corruption::Nan,
    Corruption::Infinity,
    Corruption::Huge,
    Corruption::WrongLayout,
    Corruption::SeqJump,
    Corruption::SeqRewind,
];

/// Counts of what was injected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
pub struct WireFaultCounts {
    /// States handed to the fault layer.
    pub states_in: u64,
    /// States actually sent.
    pub states_sent: u64,
    pub dropped: u64,
    pub delayed: u64,
    /// Corrupted so that a correct reader must reject them (NaN, Inf, huge, layout, rewind).
    pub corrupted_rejectable: u64,
    /// Seq jumps forward (the data is valid; a reader sees a gap).
    pub seq_jumps: u64,
    pub nan: u64,
    pub infinity: u64,
    pub huge: u64,
    pub wrong_layout: u64,
    pub seq_rewind: u64,
}

/// The fault layer in front of the state publisher.
pub struct WireFaults {
    plan: WireFaultPlan,
    rng: ChaCha8Rng,
    queue: VecDeque<RobotState>,
    /// Added to every seq after a seq jump.
    seq_offset: u64,
    pub counts: WireFaultCounts,
}

impl WireFaults {
    pub fn new(plan: WireFaultPlan, seed: u64) -> Self {
        Self {
            plan,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_FA17),
            queue: VecDeque::with_capacity(plan.delay_steps as usize + 1),
            seq_offset: 0,
            counts: WireFaultCounts::default(),
        }
    }

    /// True when the plan injects nothing.
    pub fn is_clean(&self) -> bool {
        self.plan == WireFaultPlan::default()
    }

    /// Takes the state of this step; returns the state to send now, if any.
    pub fn process(&mut self, state: RobotState) -> Option<RobotState> {
        self.counts.states_in += 1;
        if self.plan.drop_probability > 0.0
            && self.rng.random_bool(self.plan.drop_probability.min(1.0))
        {
            self.counts.dropped += 1;
            return None;
        }
        let mut state = state;
        state.seq += self.seq_offset;
        if self.plan.corrupt_probability > 0.0
            && self.rng.random_bool(self.plan.corrupt_probability.min(1.0))
        {
            let kind = CORRUPTIONS[self.rng.random_range(0..CORRUPTIONS.len())];
            self.corrupt(&mut state, kind);
        }
        let out = if self.plan.delay_steps > 0 {
            self.queue.push_back(state);
            if self.queue.len() > self.plan.delay_steps as usize {
                self.counts.delayed += 1;
                self.queue.pop_front()
            } else {
                None
            }
        } else {
            Some(state)
        };
        if out.is_some() {
            self.counts.states_sent += 1;
        }
        out
    }

    fn corrupt(&mut self, s: &mut RobotState, kind: Corruption) {
        let j = self.rng.random_range(0..NUM_JOINTS);
        let c = &mut self.counts;
        match kind {
            Corruption::Nan => {
                s.joint_q[j] = f64::NAN;
                c.nan += 1;
            }
            Corruption::Infinity => {
                s.imu_gyro[j % 3] = f64::INFINITY;
                c.infinity += 1;
            }
            Corruption::Huge => {
                s.joint_dq[j] = 1e12;
                c.huge += 1;
            }
            Corruption::WrongLayout => {
                s.layout_version = s.layout_version.wrapping_add(7);
                c.wrong_layout += 1;
            }
            Corruption::SeqJump => {
                // The counter skips ahead for good (a reset or overflowing driver counter): the
                // data stays valid, a reader sees a gap of 1000.
                self.seq_offset += 1_000;
                s.seq += 1_000;
                c.seq_jumps += 1;
                return;
            }
            // A rewind must land strictly below the previous seq, or a reader rightly takes it
            // for a harmless duplicate; too early in a run for that, it becomes a NaN instead.
            Corruption::SeqRewind if s.seq > 51 => {
                s.seq -= 50;
                c.seq_rewind += 1;
            }
            Corruption::SeqRewind if s.seq > 3 => {
                s.seq -= 3;
                c.seq_rewind += 1;
            }
            Corruption::SeqRewind => {
                s.joint_q[j] = f64::NAN;
                c.nan += 1;
            }
        }
        c.corrupted_rejectable += 1;
    }
}

/// Faults of the robot's own sensors.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorFaults {
    /// Constant gyro bias, rad/s (torso frame).
    pub gyro_bias: [f64; 3],
    /// An encoder that freezes: (joint index, from this simulated time on).
    pub stuck_encoder: Option<(usize, f64)>,
}

impl SensorFaults {
    /// Applies the faults to a state about to be published (sensor level: what the robot
    /// would report). `frozen` holds the stuck encoder's value once frozen.
    pub fn apply(&self, s: &mut RobotState, time_s: f64, frozen: &mut Option<f64>) {
        for (g, b) in s.imu_gyro.iter_mut().zip(self.gyro_bias) {
            *g += b;
        }
        if let Some((joint, from)) = self.stuck_encoder
            && joint < NUM_JOINTS
            && time_s >= from
        {
            let v = *frozen.get_or_insert(s.joint_q[joint]);
            s.joint_q[joint] = v;
            s.joint_dq[joint] = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(plan: WireFaultPlan, seed: u64, n: u64) -> (WireFaultCounts, Vec<u64>) {
        let mut f = WireFaults::new(plan, seed);
        let mut sent = Vec::new();
        for seq in 1..=n {
            let mut s = RobotState::zeroed();
            s.seq = seq;
            if let Some(out) = f.process(s) {
                sent.push(out.seq);
            }
        }
        (f.counts, sent)
    }

    #[test]
    fn drops_are_counted_and_repeat_with_the_seed() {
        let plan = WireFaultPlan {
            drop_probability: 0.3,
            ..Default::default()
        };
        let (c, sent) = run(plan, 1, 10_000);
        assert_eq!(c.states_sent + c.dropped, c.states_in);
        assert!((2_700..3_300).contains(&c.dropped), "{c:?}");
        assert_eq!(run(plan, 1, 10_000).1, sent, "same seed, same drops");
        assert_ne!(run(plan, 2, 10_000).1, sent);
    }

    #[test]
    fn delay_sends_states_late_in_order() {
        let plan = WireFaultPlan {
            delay_steps: 3,
            ..Default::default()
        };
        let (c, sent) = run(plan, 1, 10);
        assert_eq!(sent, vec![1, 2, 3, 4, 5, 6, 7]);
        assert_eq!(c.delayed, 7);
    }

    #[test]
    fn corruption_kinds_are_all_drawn_and_counted() {
        let plan = WireFaultPlan {
            corrupt_probability: 1.0,
            ..Default::default()
        };
        let (c, _) = run(plan, 3, 600);
        assert_eq!(c.corrupted_rejectable + c.seq_jumps, 600);
        for n in [
            c.nan,
            c.infinity,
            c.huge,
            c.wrong_layout,
            c.seq_rewind,
            c.seq_jumps,
        ] {
            assert!(n > 50, "{c:?}");
        }
    }

    #[test]
    fn stuck_encoder_freezes() {
        let f = SensorFaults {
            stuck_encoder: Some((2, 1.0)),
            ..Default::default()
        };
        let mut frozen = None;
        let mut s = RobotState::zeroed();
        s.joint_q[2] = 0.1;
        f.apply(&mut s, 0.5, &mut frozen);
        assert_eq!(s.joint_q[2], 0.1);
        s.joint_q[2] = 0.2;
        f.apply(&mut s, 1.0, &mut frozen);
        s.joint_q[2] = 0.3;
        f.apply(&mut s, 1.5, &mut frozen);
        assert_eq!(s.joint_q[2], 0.2);
    }
}
