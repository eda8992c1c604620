//! The real-time policy network: a plain MLP evaluated with preallocated buffers, no allocation.
//!
//! Observation normalisation (x − mean) / std, clipped to ±clip, then dense layers with one
//! hidden activation, the last layer linear. Weights are row-major `[out][in]`. 58 → 128 → 128
//! → 10 costs ~10 µs here (STACK.md A4), inside the 10 ms tick.

use crate::observation::OBS_DIM;
use crate::policy::Policy;
use tinker_shared::NUM_JOINTS;

/// Hidden-layer activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activation {
    Tanh,
    Elu,
    Relu,
}

impl Activation {
    fn apply(self, x: f32) -> f32 {
        match self {
            Activation::Tanh => x.tanh(),
            Activation::Elu => {
                if x > 0.0 {
                    x
                } else {
                    x.exp_m1()
                }
            }
            Activation::Relu => x.max(0.0),
        }
    }
}

/// One dense layer.
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    pub inputs: usize,
    pub outputs: usize,
    /// Row-major `[outputs][inputs]`.
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
}

/// Why a network was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MlpError {
    #[error("layer {layer}: weight has {found} values, expected {expected} ({outputs}×{inputs})")]
    WeightSize {
        layer: usize,
        found: usize,
        expected: usize,
        outputs: usize,
        inputs: usize,
    },
    #[error("layer {layer} takes {found} inputs but the previous layer gives {expected}")]
    Chain {
        layer: usize,
        found: usize,
        expected: usize,
    },
    #[error(
        "the network maps [1, {inputs}] to [1, {outputs}]; a policy must map [1, {OBS_DIM}] to [1, {NUM_JOINTS}]"
    )]
    Shape { inputs: usize, outputs: usize },
    #[error("normalisation has {found} values, expected {OBS_DIM}")]
    Normalisation { found: usize },
    #[error("the network has a non-finite parameter")]
    NonFinite,
}

/// The network plus its scratch buffers.
#[derive(Debug, Clone)]
pub struct Mlp {
    layers: Vec<Dense>,
    activation: Activation,
    mean: Vec<f32>,
    inv_std: Vec<f32>,
    clip: f32,
    /// Scale applied to the raw outputs (ML-Agents exports: clamp(x, −3, 3)/3).
    output_clamp: Option<f32>,
    a: Vec<f32>,
    b: Vec<f32>,
}

impl Mlp {
    /// Checks shapes (must be [1, 58] → [1, 10]) and finiteness.
    pub fn new(
        layers: Vec<Dense>,
        activation: Activation,
        mean: Vec<f32>,
        std: Vec<f32>,
        clip: f32,
        output_clamp: Option<f32>,
    ) -> Result<Self, MlpError> {
        let mut width = layers.first().map(|l| l.inputs).unwrap_or(0);
        let first_inputs = width;
        for (i, l) in layers.iter().enumerate() {
            if l.weight.len() != l.inputs * l.outputs || l.bias.len() != l.outputs {
                return Err(MlpError::WeightSize {
                    layer: i,
                    found: l.weight.len(),
                    expected: l.inputs * l.outputs,
                    outputs: l.outputs,
                    inputs: l.inputs,
                });
            }
            if l.inputs != width {
                return Err(MlpError::Chain {
                    layer: i,
                    found: l.inputs,
                    expected: width,
                });
            }
            width = l.outputs;
        }
        if first_inputs != OBS_DIM || width != NUM_JOINTS {
            return Err(MlpError::Shape {
                inputs: first_inputs,
                outputs: width,
            });
        }
        for v in [&mean, &std] {
            if v.len() != OBS_DIM {
                return Err(MlpError::Normalisation { found: v.len() });
            }
        }
        let finite = layers
            .iter()
            .all(|l| l.weight.iter().chain(&l.bias).all(|v| v.is_finite()))
            && mean.iter().chain(&std).all(|v| v.is_finite());
        if !finite {
            return Err(MlpError::NonFinite);
        }
        let max_width = layers
            .iter()
            .map(|l| l.outputs)
            .max()
            .unwrap_or(0)
            .max(OBS_DIM);
        let inv_std = std.iter().map(|s| 1.0 / s.max(1e-6)).collect();
        Ok(Self {
            layers,
            activation,
            mean,
            inv_std,
            clip,
            output_clamp,
            a: vec![0.0; max_width],
            b: vec![0.0; max_width],
        })
    }

    pub fn layers(&self) -> &[Dense] {
        &self.layers
    }

    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// The output scale of an ML-Agents export (None for this project's own).
    pub fn output_clamp(&self) -> Option<f32> {
        self.output_clamp
    }

    /// The clip of the normalised observations (f32::MAX for a graph without one).
    pub fn clip(&self) -> f32 {
        self.clip
    }

    /// The observation normaliser baked into the network: per-input mean and std — the std
    /// as the network divides by it, floored at 1e-6 (from the stored reciprocal, so within
    /// an ulp or two of the file's).
    pub fn normalisation(&self) -> (Vec<f32>, Vec<f32>) {
        let std = self.inv_std.iter().map(|i| 1.0 / i).collect();
        (self.mean.clone(), std)
    }

    /// Forward pass into `out`; allocation-free.
    pub fn forward(&mut self, obs: &[f32; OBS_DIM], out: &mut [f32; NUM_JOINTS]) {
        for i in 0..OBS_DIM {
            self.a[i] = ((obs[i] - self.mean[i]) * self.inv_std[i]).clamp(-self.clip, self.clip);
        }
        let n = self.layers.len();
        for (k, layer) in self.layers.iter().enumerate() {
            let (src, dst) = (&self.a, &mut self.b);
            for o in 0..layer.outputs {
                let row = &layer.weight[o * layer.inputs..(o + 1) * layer.inputs];
                let mut acc = layer.bias[o];
                for (w, x) in row.iter().zip(&src[..layer.inputs]) {
                    acc += w * x;
                }
                dst[o] = if k + 1 < n {
                    self.activation.apply(acc)
                } else {
                    acc
                };
            }
            std::mem::swap(&mut self.a, &mut self.b);
        }
        for (o, v) in out.iter_mut().zip(&self.a[..NUM_JOINTS]) {
            *o = match self.output_clamp {
                Some(c) => v.clamp(-c, c) / c,
                None => *v,
            };
        }
    }
}

/// An MLP as a control policy (the real-time path).
#[derive(Debug, Clone)]
pub struct MlpPolicy {
    name: String,
    mlp: Mlp,
}

impl MlpPolicy {
    pub fn new(name: impl Into<String>, mlp: Mlp) -> Self {
        Self {
            name: name.into(),
            mlp,
        }
    }
}

impl Policy for MlpPolicy {
    fn name(&self) -> &str {
        &self.name
    }

    fn act(&mut self, observation: &[f32; OBS_DIM], action: &mut [f32; NUM_JOINTS]) {
        self.mlp.forward(observation, action);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> Mlp {
        let l1 = Dense {
            inputs: OBS_DIM,
            outputs: 4,
            weight: (0..OBS_DIM * 4).map(|i| (i as f32 * 0.01).sin()).collect(),
            bias: vec![0.1; 4],
        };
        let l2 = Dense {
            inputs: 4,
            outputs: NUM_JOINTS,
            weight: (0..4 * NUM_JOINTS)
                .map(|i| (i as f32 * 0.1).cos())
                .collect(),
            bias: vec![0.0; NUM_JOINTS],
        };
        Mlp::new(
            vec![l1, l2],
            Activation::Tanh,
            vec![0.0; OBS_DIM],
            vec![1.0; OBS_DIM],
            5.0,
            None,
        )
        .unwrap()
    }

    #[test]
    fn forward_matches_a_hand_computation() {
        let mut m = tiny();
        let obs = [0.5f32; OBS_DIM];
        let mut out = [0.0; NUM_JOINTS];
        m.forward(&obs, &mut out);
        let l = m.layers().to_vec();
        let h: Vec<f32> = (0..4)
            .map(|o| {
                (l[0].bias[o]
                    + (0..OBS_DIM)
                        .map(|i| l[0].weight[o * OBS_DIM + i] * 0.5)
                        .sum::<f32>())
                .tanh()
            })
            .collect();
        for o in 0..NUM_JOINTS {
            let y = l[1].bias[o] + (0..4).map(|i| l[1].weight[o * 4 + i] * h[i]).sum::<f32>();
            assert!((y - out[o]).abs() < 1e-5);
        }
    }

    #[test]
    fn wrong_shape_names_the_expected_one() {
        let l = Dense {
            inputs: 34,
            outputs: NUM_JOINTS,
            weight: vec![0.0; 340],
            bias: vec![0.0; NUM_JOINTS],
        };
        let err = Mlp::new(
            vec![l],
            Activation::Tanh,
            vec![0.0; OBS_DIM],
            vec![1.0; OBS_DIM],
            5.0,
            None,
        )
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "the network maps [1, 34] to [1, 10]; a policy must map [1, 58] to [1, 10]"
        );
    }
}
