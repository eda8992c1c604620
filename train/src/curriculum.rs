//! The FRN's assist-force curriculum: an upward force on the torso that helps the robot up early
//! in training and is taken away as the policy learns — per start, driven by success.
//!
//! Per start (knock-down, lying on each side, front, back), because one global force let the
//! easy starts carry the average while the hard ones never learned (docs/experiments.md "The
//! reward terms' evidence"). Each start keeps its own force and its last `window` outcomes:
//! above `promote_at` success the force drops a step; below `demote_below` it rises a step (up
//! to the start value), so a start the policy cannot do at 0 N gets help again instead of
//! starving. The window restarts after every change; judging on a window, not on one
//! iteration, stops a lucky iteration from lowering the force. A run that learns from mirror
//! images pairs each start with its image (the two sides): one window, one force, so an
//! image is never trained with the other side's help.

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

use crate::recovery_start::Start;

/// The assist force per start, N, shared by every environment.
#[derive(Debug, Clone)]
pub struct Assist(Arc<[AtomicU32; 5]>);

impl Assist {
    /// The same force for every start.
    pub fn new(newtons: f32) -> Self {
        Self(Arc::new(std::array::from_fn(|_| {
            AtomicU32::new(newtons.to_bits())
        })))
    }
    pub fn get(&self, start: Start) -> f32 {
        f32::from_bits(self.0[start.index()].load(Ordering::Relaxed))
    }
    pub fn set(&self, start: Start, newtons: f32) {
        self.0[start.index()].store(newtons.to_bits(), Ordering::Relaxed);
    }
    /// Forces in `Start::ALL` order.
    pub fn all(&self) -> [f32; 5] {
        Start::ALL.map(|s| self.get(s))
    }
    pub fn mean(&self) -> f32 {
        self.all().iter().sum::<f32>() / 5.0
    }
}

/// The rule that moves the forces.
#[derive(Debug)]
pub struct AssistCurriculum {
    pub assist: Assist,
    /// Outcomes judged at a time, per start.
    pub window: usize,
    pub promote_at: f64,
    pub demote_below: f64,
    pub step: f32,
    pub max: f32,
    /// Judge a start and its mirror image as one (`Start::image`): for a run with `mirror`.
    pub pair_images: bool,
    outcomes: [VecDeque<bool>; 5],
}

impl AssistCurriculum {
    pub fn new(assist: Assist, promote_at: f64, step: f32, max: f32) -> Self {
        Self {
            assist,
            window: 20,
            promote_at,
            demote_below: 0.2,
            step,
            max,
            pair_images: false,
            outcomes: Default::default(),
        }
    }

    /// Records one episode's outcome; changes that start's force if its window is full and
    /// decisive. Returns the new force if it changed.
    pub fn record(&mut self, start: Start, success: bool) -> Option<f32> {
        let start = if self.pair_images && start.image().index() < start.index() {
            start.image()
        } else {
            start
        };
        let w = &mut self.outcomes[start.index()];
        w.push_back(success);
        if w.len() > self.window {
            w.pop_front();
        }
        if w.len() < self.window {
            return None;
        }
        let rate = w.iter().filter(|s| **s).count() as f64 / w.len() as f64;
        let now = self.assist.get(start);
        let next = if rate > self.promote_at && now > 0.0 {
            (now - self.step).max(0.0)
        } else if rate < self.demote_below && now < self.max {
            (now + self.step).min(self.max)
        } else {
            return None;
        };
        self.assist.set(start, next);
        if self.pair_images {
            self.assist.set(start.image(), next);
        }
        w.clear();
        Some(next)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forces_move_per_start_on_full_decisive_windows() {
        let mut c = AssistCurriculum::new(Assist::new(30.0), 0.8, 10.0, 90.0);
        let side = Start::LyingRoll(1);
        // 19 successes: window not full, nothing moves.
        for _ in 0..19 {
            assert_eq!(c.record(side, true), None);
        }
        assert_eq!(c.record(side, true), Some(20.0));
        assert_eq!(c.assist.get(side), 20.0);
        // Other starts untouched.
        assert_eq!(c.assist.get(Start::KnockDown), 30.0);
        // A start that fails gets help back, up to the maximum.
        let back = Start::LyingPitch(-1);
        for _ in 0..19 {
            c.record(back, false);
        }
        assert_eq!(c.record(back, false), Some(40.0));
        // Half success: undecided, stays.
        for i in 0..40 {
            assert_eq!(c.record(Start::KnockDown, i % 2 == 0), None);
        }
        assert_eq!(c.assist.get(Start::KnockDown), 30.0);
        // Never below zero.
        let mut z = AssistCurriculum::new(Assist::new(5.0), 0.8, 10.0, 90.0);
        for _ in 0..20 {
            z.record(side, true);
        }
        assert_eq!(z.assist.get(side), 0.0);
        for _ in 0..20 {
            assert_eq!(z.record(side, true), None);
        }
    }

    #[test]
    fn paired_images_share_one_window_and_one_force() {
        let mut c = AssistCurriculum::new(Assist::new(30.0), 0.8, 10.0, 90.0);
        c.pair_images = true;
        // Ten successes on each side fill the one window of the pair.
        for i in 0..19 {
            let side = if i % 2 == 0 { 1 } else { -1 };
            assert_eq!(c.record(Start::LyingRoll(side), true), None);
        }
        assert_eq!(c.record(Start::LyingRoll(-1), true), Some(20.0));
        assert_eq!(c.assist.get(Start::LyingRoll(1)), 20.0);
        assert_eq!(c.assist.get(Start::LyingRoll(-1)), 20.0);
        // The back is its own image: alone as before.
        for _ in 0..20 {
            c.record(Start::LyingPitch(-1), false);
        }
        assert_eq!(c.assist.get(Start::LyingPitch(-1)), 40.0);
        assert_eq!(c.assist.get(Start::LyingPitch(1)), 30.0);
    }
}
