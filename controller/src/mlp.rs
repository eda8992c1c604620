//! The real-time policy network: a plain MLP evaluated with preallocated buffers, no allocation.
//!
//! Observation normalisation (x − mean) / std, clipped to ±clip, then dense layers with one
//! hidden activation, the last layer linear. Weights are row-major `[out][in]`. 58 → 128 → 128
//! → 10 costs a few µs, inside the 10 ms tick.
//!
//! The forward pass runs [`LANES`] output rows at once from a copy of the weights laid out
//! lane by lane (`Lanes`): each lane still adds its products in input order, one rounding per
//! multiply and per add, exactly as the plain row-by-row loop — the same bits — but the lanes'
//! sums are independent, so the compiler vectorises them (with AVX2 where the CPU has it,
//! [`crate::wide`]) and they no longer wait on one another's latency.

use crate::observation::{BASE_OBS_DIM, COMMANDED_DIM, OBS_DIM, ObservationLayout};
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
        "the network maps [1, {inputs}] to [1, {outputs}]; a policy must map [1, {BASE_OBS_DIM}], [1, {OBS_DIM}] or [1, {COMMANDED_DIM}] to [1, {NUM_JOINTS}]"
    )]
    Shape { inputs: usize, outputs: usize },
    #[error("normalisation has {found} values, expected {expected} (the network's inputs)")]
    Normalisation { found: usize, expected: usize },
    #[error("the network has a non-finite parameter")]
    NonFinite,
}

/// Output rows the forward pass computes together: four 256-bit sums (eight 128-bit), enough
/// independent additions in flight to cover an addition's latency.
pub const LANES: usize = 32;

/// One layer's weights lane by lane: for each block of [`LANES`] output rows, for each input,
/// the rows' weights side by side (rows past the layer's outputs are zero), then the block's
/// biases.
#[derive(Debug, Clone)]
struct Lanes {
    inputs: usize,
    outputs: usize,
    weight: Vec<[f32; LANES]>,
    bias: Vec<[f32; LANES]>,
}

impl Lanes {
    fn new(d: &Dense) -> Self {
        let blocks = d.outputs.div_ceil(LANES);
        let mut weight = vec![[0.0; LANES]; blocks * d.inputs];
        let mut bias = vec![[0.0; LANES]; blocks];
        for o in 0..d.outputs {
            let (block, lane) = (o / LANES, o % LANES);
            for i in 0..d.inputs {
                weight[block * d.inputs + i][lane] = d.weight[o * d.inputs + i];
            }
            bias[block][lane] = d.bias[o];
        }
        Self {
            inputs: d.inputs,
            outputs: d.outputs,
            weight,
            bias,
        }
    }

    /// `dst[o] = bias[o] + Σ_i w[o][i] · src[i]`, the sum in input order.
    #[inline(always)]
    fn apply(&self, src: &[f32], dst: &mut [f32]) {
        let src = &src[..self.inputs];
        for (block, bias) in self.bias.iter().enumerate() {
            let mut acc = *bias;
            let rows = &self.weight[block * self.inputs..(block + 1) * self.inputs];
            for (w, &x) in rows.iter().zip(src) {
                for l in 0..LANES {
                    acc[l] += w[l] * x;
                }
            }
            let first = block * LANES;
            let n = LANES.min(self.outputs - first);
            dst[first..first + n].copy_from_slice(&acc[..n]);
        }
    }
}

/// The network plus its scratch buffers.
#[derive(Debug, Clone)]
pub struct Mlp {
    layers: Vec<Dense>,
    lanes: Vec<Lanes>,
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
    /// Checks shapes (must be [1, 58], [1, 68] or [1, 44] → [1, 10]) and finiteness.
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
        if ObservationLayout::of_inputs(first_inputs).is_none() || width != NUM_JOINTS {
            return Err(MlpError::Shape {
                inputs: first_inputs,
                outputs: width,
            });
        }
        for v in [&mean, &std] {
            if v.len() != first_inputs {
                return Err(MlpError::Normalisation {
                    found: v.len(),
                    expected: first_inputs,
                });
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
            lanes: layers.iter().map(Lanes::new).collect(),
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

    /// Inputs read: 58 or 68.
    pub fn inputs(&self) -> usize {
        self.mean.len()
    }

    /// The observation it reads.
    pub fn layout(&self) -> ObservationLayout {
        ObservationLayout::of_inputs(self.inputs()).expect("checked at construction")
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
        let activation = self.activation;
        self.forward_with(obs, out, |x| activation.apply(x));
    }

    /// [`Mlp::forward`] with `hidden` as the hidden layers' activation in place of the
    /// network's own: for a trainer whose update evaluates its activation another way (a
    /// vectorised tanh) and wants its rollout to act on the same numbers. The runtime uses
    /// [`Mlp::forward`].
    pub fn forward_with(
        &mut self,
        obs: &[f32; OBS_DIM],
        out: &mut [f32; NUM_JOINTS],
        hidden: impl Fn(f32) -> f32,
    ) {
        crate::wide::wide(|| self.forward_inline(obs, out, hidden));
    }

    #[inline(always)]
    fn forward_inline(
        &mut self,
        obs: &[f32; OBS_DIM],
        out: &mut [f32; NUM_JOINTS],
        hidden: impl Fn(f32) -> f32,
    ) {
        for (i, (m, s)) in self.mean.iter().zip(&self.inv_std).enumerate() {
            self.a[i] = ((obs[i] - m) * s).clamp(-self.clip, self.clip);
        }
        let n = self.lanes.len();
        for (k, layer) in self.lanes.iter().enumerate() {
            layer.apply(&self.a, &mut self.b);
            if k + 1 < n {
                for v in &mut self.b[..layer.outputs] {
                    *v = hidden(*v);
                }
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

    fn layout(&self) -> ObservationLayout {
        self.mlp.layout()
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

    /// The plain row-by-row forward pass the lane layout must reproduce bit for bit.
    fn plain_forward(m: &Mlp, obs: &[f32; OBS_DIM]) -> Vec<f32> {
        let mut x: Vec<f32> = (0..m.inputs())
            .map(|i| ((obs[i] - m.mean[i]) * m.inv_std[i]).clamp(-m.clip, m.clip))
            .collect();
        for (k, l) in m.layers.iter().enumerate() {
            let mut y = vec![0.0f32; l.outputs];
            for o in 0..l.outputs {
                let mut acc = l.bias[o];
                for i in 0..l.inputs {
                    acc += l.weight[o * l.inputs + i] * x[i];
                }
                y[o] = if k + 1 < m.layers.len() {
                    m.activation.apply(acc)
                } else {
                    acc
                };
            }
            x = y;
        }
        x
    }

    #[test]
    fn the_lane_layout_gives_the_plain_loops_bits() {
        // Widths that fill no block exactly, and the shipped 128-wide shape; both inputs.
        for (hidden, inputs) in [7usize, 33, 128]
            .into_iter()
            .flat_map(|h| [(h, BASE_OBS_DIM), (h, OBS_DIM)])
        {
            let mut seed = (hidden * inputs) as u32;
            let mut next = move || {
                seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5
            };
            let dense = |inputs: usize, outputs: usize, next: &mut dyn FnMut() -> f32| Dense {
                inputs,
                outputs,
                weight: (0..inputs * outputs).map(|_| next()).collect(),
                bias: (0..outputs).map(|_| next()).collect(),
            };
            let layers = vec![
                dense(inputs, hidden, &mut next),
                dense(hidden, hidden, &mut next),
                dense(hidden, NUM_JOINTS, &mut next),
            ];
            let mean: Vec<f32> = (0..inputs).map(|_| next()).collect();
            let std: Vec<f32> = (0..inputs).map(|_| next().abs() + 0.1).collect();
            let mut m = Mlp::new(layers, Activation::Tanh, mean, std, 5.0, None).unwrap();
            for _ in 0..20 {
                let obs: [f32; OBS_DIM] = std::array::from_fn(|_| next() * 6.0);
                let mut out = [0.0; NUM_JOINTS];
                m.forward(&obs, &mut out);
                let plain = plain_forward(&m, &obs);
                for (a, b) in out.iter().zip(&plain) {
                    assert_eq!(a.to_bits(), b.to_bits(), "hidden {hidden}: {a} vs {b}");
                }
            }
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
            "the network maps [1, 34] to [1, 10]; a policy must map [1, 58], [1, 68] or [1, 44] to [1, 10]"
        );
    }
}
