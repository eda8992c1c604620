//! Domain randomisation: each episode draws the robot's grip, motor strength and servo gains,
//! and pushes it at random times, so the policy learns a walk that holds over the spread the
//! real robot and its field show rather than the one nominal world.
//!
//! Ranges from the Tinker's own humanoid-gym training setup (docs/training.md "Domain
//! randomisation" has the table and what is left out); drawn from the environment's own seeded
//! stream, so a run stays reproducible from its seed.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use tinker_sim::SimWorld;

/// The ranges one episode is drawn from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Randomization {
    /// Sole–ground friction coefficient, uniform in [lo, hi].
    pub friction: (f64, f64),
    /// Share of the rated motor effort, uniform in [lo, hi] (at most 1: a motor gives no more
    /// than its rating).
    pub effort: (f64, f64),
    /// Factor on the servo stiffness and damping, uniform in [lo, hi].
    pub gains: (f64, f64),
    /// Largest horizontal speed a push gives the robot, m/s (a random direction, uniform speed).
    pub push_speed: f64,
    /// Mean time between pushes, s (exponential gaps; 0: no pushes).
    pub push_interval_s: f64,
}

impl Default for Randomization {
    /// Friction 0.3–2.5, motor strength 0.8–1.0 (of ×0.8–1.2: the sim caps effort at the
    /// rating), kp/kd ×0.8–1.2, pushes up to 0.5 m/s every ~6 s.
    fn default() -> Self {
        Self {
            friction: (0.3, 2.5),
            effort: (0.8, 1.0),
            gains: (0.8, 1.2),
            push_speed: 0.5,
            push_interval_s: 6.0,
        }
    }
}

/// One environment's randomisation: the draw of this episode and the next push.
#[derive(Debug, Clone)]
pub struct Randomizer {
    pub ranges: Randomization,
    /// Steps until the next push.
    next_push: u32,
    dt: f64,
}

impl Randomizer {
    pub fn new(ranges: Randomization) -> Self {
        Self {
            ranges,
            next_push: u32::MAX,
            dt: 0.01,
        }
    }

    /// Draws this episode's world (robot 0) and schedules the first push.
    pub fn reset(&mut self, world: &mut SimWorld, rng: &mut ChaCha8Rng) {
        let r = self.ranges;
        world.set_friction(uniform(rng, r.friction));
        world.set_effort_scale(uniform(rng, r.effort));
        world.set_gain_scale(uniform(rng, r.gains));
        self.dt = world.config().physics.dt;
        self.next_push = self.gap(rng);
    }

    /// Before a physics step: a push on robot 0 when one is due.
    pub fn before_step(&mut self, world: &mut SimWorld, rng: &mut ChaCha8Rng) {
        if self.next_push > 0 {
            self.next_push -= 1;
            return;
        }
        let angle = rng.random_range(0.0..std::f64::consts::TAU);
        let speed = rng.random_range(0.0..=self.ranges.push_speed);
        let impulse = world.robot_mass() * speed;
        world.push([impulse * angle.cos(), impulse * angle.sin(), 0.0]);
        self.next_push = self.gap(rng);
    }

    /// Steps to the next push: exponential with the configured mean.
    fn gap(&self, rng: &mut ChaCha8Rng) -> u32 {
        if self.ranges.push_interval_s <= 0.0 || self.ranges.push_speed <= 0.0 {
            return u32::MAX;
        }
        let u: f64 = rng.random_range(f64::EPSILON..1.0);
        let seconds = -self.ranges.push_interval_s * u.ln();
        (seconds / self.dt).min(u32::MAX as f64 / 2.0) as u32
    }
}

/// A value uniform in [lo, hi] (`lo` itself, with no draw, when the range is empty or one
/// point).
pub(crate) fn uniform(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> f64 {
    if hi > lo {
        rng.random_range(lo..=hi)
    } else {
        lo
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn pushes_come_on_average_at_the_configured_interval() {
        let r = Randomizer::new(Randomization::default());
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let n = 2000;
        let mean_steps = (0..n).map(|_| r.gap(&mut rng) as f64).sum::<f64>() / n as f64;
        assert!((mean_steps * 0.01 - 6.0).abs() < 0.5, "{mean_steps}");
    }

    #[test]
    fn no_pushes_when_off() {
        let r = Randomizer::new(Randomization {
            push_interval_s: 0.0,
            ..Randomization::default()
        });
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        assert_eq!(r.gap(&mut rng), u32::MAX);
    }

    #[test]
    fn a_draw_stays_in_its_range() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..100 {
            let f = uniform(&mut rng, (0.3, 2.5));
            assert!((0.3..=2.5).contains(&f));
        }
        assert_eq!(uniform(&mut rng, (1.0, 1.0)), 1.0);
    }
}
