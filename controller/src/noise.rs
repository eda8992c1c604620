//! The get-up's own noise: the fall-recovery network acting as it was trained, its mean action
//! plus Gaussian noise of the std it ended training at, instead of the mean action alone.
//!
//! Why: PPO trains a stochastic policy, and the runtime runs its mean. For the shipped FRN the
//! two differ where it matters: in the training environment (no assist, 10 s) the mean action
//! got up from 393 of 480 of its own training starts and 320 of 365 poses taken from the
//! matches' long spells down, the policy with its trained std (0.72) from 457 and 349
//! (BENCHMARKS.md "Where a get-up fails"). The mean holds poses the noisy policy moves out of —
//! the fixed points the get-up retry (`retry`) was built to break.
//!
//! Only the FRN's action and only while it is the active policy (not while it fades out at a
//! hand-over); the BSKN runs its mean. The generator is seeded from the configuration, so a
//! lockstep run is a function of its seed and a recording replays exactly. Drawing a sample
//! allocates nothing.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use tinker_shared::NUM_JOINTS;

/// The std the shipped FRN ended training at (`assets/policies/frn_curve.csv`, `mean_std`).
pub const SHIPPED_FRN_STD: f64 = 0.72;
/// Largest std a run may ask for: the FRN started training at 1.0, and past that the noise is
/// not the policy's any more.
pub const MAX_STD: f64 = 1.0;

/// How the FRN's action is perturbed (serialisable: a recording's header carries it).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrnNoise {
    /// Std of the Gaussian added to each action component.
    pub std: f64,
    /// Seed of the generator.
    pub seed: u64,
    /// Ticks fallen before the noise starts (0: from the fall on).
    #[serde(default)]
    pub after_ticks: u32,
}

/// Longest wait before the noise starts, s: the match's and the recovery evaluation's 10 s
/// limit (later could not save a fall).
pub const MAX_AFTER_S: f64 = 10.0;

/// A noise setting that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FrnNoiseError {
    #[error("FRN noise std must be 0 (off) or in (0, {MAX_STD}], got {0}")]
    Std(f64),
    #[error("FRN noise start must be in [0, {MAX_AFTER_S}] s fallen, got {0}")]
    After(f64),
}

impl FrnNoiseError {
    /// The command-line option at fault, so that every binary names the same one.
    pub fn option_name(&self) -> &'static str {
        match self {
            FrnNoiseError::Std(_) => "--frn-noise",
            FrnNoiseError::After(_) => "--frn-noise-after-s",
        }
    }
}

impl FrnNoise {
    /// Noise of `std` from `after_s` seconds fallen on (at a control period of `period_s`),
    /// seeded with `seed`; `None` for a std of 0 (off: the mean action).
    pub fn new(
        std: f64,
        after_s: f64,
        seed: u64,
        period_s: f64,
    ) -> Result<Option<Self>, FrnNoiseError> {
        if !(after_s.is_finite() && (0.0..=MAX_AFTER_S).contains(&after_s)) {
            return Err(FrnNoiseError::After(after_s));
        }
        if std == 0.0 {
            return Ok(None);
        }
        if !(std.is_finite() && std > 0.0 && std <= MAX_STD) {
            return Err(FrnNoiseError::Std(std));
        }
        Ok(Some(Self {
            std,
            seed,
            after_ticks: (after_s / period_s).round() as u32,
        }))
    }

    /// A run's `seed` mixed with a robot's index, so that the two robots of a match draw
    /// different noise and the match stays a function of its seed.
    pub fn seed_for(robot_index: usize, seed: u64) -> u64 {
        seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .wrapping_add(robot_index as u64 + 1)
    }
}

/// The generator the tick draws from.
pub struct NoiseSource {
    rng: ChaCha8Rng,
    std: f64,
    after_ticks: u32,
}

impl NoiseSource {
    pub fn new(noise: &FrnNoise) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(noise.seed),
            std: noise.std,
            after_ticks: noise.after_ticks,
        }
    }

    /// Adds one draw to each component of `action`, `fallen_ticks` into a fall (nothing
    /// before the noise's start).
    pub fn perturb(&mut self, fallen_ticks: u32, action: &mut [f32; NUM_JOINTS]) {
        if fallen_ticks <= self.after_ticks {
            return;
        }
        for a in action {
            let eps: f64 = StandardNormal.sample(&mut self.rng);
            *a += (self.std * eps) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_is_off_and_a_bad_std_is_refused() {
        assert_eq!(FrnNoise::new(0.0, 5.0, 1, 0.01), Ok(None));
        assert_eq!(
            FrnNoise::new(0.72, 5.0, 3, 0.01),
            Ok(Some(FrnNoise {
                std: 0.72,
                seed: 3,
                after_ticks: 500
            }))
        );
        for bad in [-0.1, 1.5, f64::NAN, f64::INFINITY] {
            let e = FrnNoise::new(bad, 0.0, 1, 0.01).unwrap_err();
            assert!(e.to_string().contains(&format!("{bad}")), "{e}");
            assert_eq!(e.option_name(), "--frn-noise");
        }
        for bad in [-1.0, 12.0, f64::NAN] {
            let e = FrnNoise::new(0.5, bad, 1, 0.01).unwrap_err();
            assert_eq!(e.option_name(), "--frn-noise-after-s", "{e}");
        }
    }

    #[test]
    fn the_draws_are_the_seeds_and_of_the_std() {
        let noise = FrnNoise {
            std: 0.5,
            seed: 9,
            after_ticks: 0,
        };
        let draw = |n: usize| {
            let mut s = NoiseSource::new(&noise);
            let mut all = Vec::new();
            for _ in 0..n {
                let mut a = [0.0f32; NUM_JOINTS];
                s.perturb(1, &mut a);
                all.extend(a);
            }
            all
        };
        assert_eq!(draw(50), draw(50), "one seed, one stream");
        let all = draw(2000);
        let n = all.len() as f64;
        let mean = all.iter().map(|v| *v as f64).sum::<f64>() / n;
        let std = (all.iter().map(|v| (*v as f64 - mean).powi(2)).sum::<f64>() / n).sqrt();
        assert!(mean.abs() < 0.02, "mean {mean}");
        assert!((std - 0.5).abs() < 0.02, "std {std}");
        assert_ne!(FrnNoise::seed_for(0, 1), FrnNoise::seed_for(1, 1));
        assert_ne!(FrnNoise::seed_for(0, 1), FrnNoise::seed_for(0, 2));
    }
}
