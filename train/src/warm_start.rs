//! Starting a run from a trained policy — a plain-MLP ONNX as `tinker train` writes it — instead
//! of fresh weights: the actor and the observation normaliser come from the file, the critic
//! starts fresh. Why: a checkpoint directory is a by-product of one machine's run (gitignored,
//! gone with the checkout), while the ONNX ships; a fine-tune of the shipped policy on a fresh
//! clone has to start from what ships.
//!
//! A fresh critic makes the first advantages noise, so `PpoConfig::critic_warmup` iterations
//! train the critic alone before the actor moves.

use tinker_controller::mlp::{Activation, Mlp};

use crate::env::Task;
use crate::net::{OBS_CLIP, RunningNorm};
use crate::ppo::Trainer;

/// How many samples a warm-started normaliser counts as seen: more than a long run's (the
/// shipped BSKN saw 45 M), so the statistics the actor was trained on barely move (0.01 % per
/// 9 600-sample iteration). Why: the first fine-tune counted 1e7 and lost play over its first
/// 4.4 M steps, by when a third of its statistics came from the new starts; a shifted
/// normaliser is one way that happens (it changes what every input means to the actor with no
/// gradient behind it), so a fine-tune now keeps the actor's statistics nearly as they were.
pub const WARM_NORM_COUNT: f64 = 1e8;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WarmStartError {
    #[error("the policy has {found} layers, the trainer's actor {expected}")]
    Layers { found: usize, expected: usize },
    #[error(
        "the policy's layer {layer} is {found_outputs}×{found_inputs}, the trainer's actor has {expected_outputs}×{expected_inputs}"
    )]
    Shape {
        layer: usize,
        found_outputs: usize,
        found_inputs: usize,
        expected_outputs: usize,
        expected_inputs: usize,
    },
    #[error("the policy's hidden activation is {found:?}, the trainer's actor uses tanh")]
    Activation { found: Activation },
    #[error("the policy scales its outputs (an ML-Agents export); the trainer's actor does not")]
    OutputScale,
    #[error(
        "the policy clips its normalised observations at ±{found}, the trainer's actor at ±{OBS_CLIP}"
    )]
    Clip { found: f32 },
    #[error("setting the weights: {0}")]
    Weights(String),
}

impl<T: Task> Trainer<T> {
    /// Replaces the actor's weights and the normaliser by `policy`'s. The log-std stays the
    /// configured one (an ONNX holds the mean action only).
    pub fn warm_start(&mut self, policy: &Mlp) -> Result<(), WarmStartError> {
        if policy.activation() != Activation::Tanh {
            return Err(WarmStartError::Activation {
                found: policy.activation(),
            });
        }
        if policy.output_clamp().is_some() {
            return Err(WarmStartError::OutputScale);
        }
        if policy.clip() != OBS_CLIP {
            return Err(WarmStartError::Clip {
                found: policy.clip(),
            });
        }
        let ours = self.net.actor_dense();
        let theirs = policy.layers();
        if theirs.len() != ours.len() {
            return Err(WarmStartError::Layers {
                found: theirs.len(),
                expected: ours.len(),
            });
        }
        for (layer, (a, b)) in theirs.iter().zip(&ours).enumerate() {
            if (a.outputs, a.inputs) != (b.outputs, b.inputs) {
                return Err(WarmStartError::Shape {
                    layer,
                    found_outputs: a.outputs,
                    found_inputs: a.inputs,
                    expected_outputs: b.outputs,
                    expected_inputs: b.inputs,
                });
            }
        }
        self.net
            .set_actor_dense(theirs)
            .map_err(WarmStartError::Weights)?;
        let (mean, std) = policy.normalisation();
        self.norm = RunningNorm::from_mean_std(&mean, &std, WARM_NORM_COUNT);
        Ok(())
    }
}
