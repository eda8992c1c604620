//! The actor-critic (two tanh MLPs and a state-independent log-std), its observation
//! normaliser, its seeded initial weights, and the copy into the runtime MLP.

use tinker_controller::mlp::{Activation, Dense, Mlp, MlpError};
use tinker_controller::observation::OBS_DIM;
use tinker_shared::NUM_JOINTS;

use crate::dense::{Layer, Net};

/// Observations are normalised and clipped to this many standard deviations.
pub const OBS_CLIP: f32 = 5.0;

/// Running mean and variance of the observations (parallel Welford over batches).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RunningNorm {
    pub mean: Vec<f64>,
    pub var: Vec<f64>,
    pub count: f64,
}

impl RunningNorm {
    /// Nothing seen yet, for the first `inputs` values of the observation.
    pub fn new(inputs: usize) -> Self {
        Self {
            mean: vec![0.0; inputs],
            var: vec![1.0; inputs],
            count: 1e-4,
        }
    }

    /// Values normalised (the network's inputs).
    pub fn inputs(&self) -> usize {
        self.mean.len()
    }

    pub fn update(&mut self, batch: &[[f32; OBS_DIM]]) {
        if batch.is_empty() {
            return;
        }
        let n = batch.len() as f64;
        for i in 0..self.inputs() {
            let m = batch.iter().map(|x| x[i] as f64).sum::<f64>() / n;
            let v = batch.iter().map(|x| (x[i] as f64 - m).powi(2)).sum::<f64>() / n;
            let delta = m - self.mean[i];
            let total = self.count + n;
            self.mean[i] += delta * n / total;
            let m2 = self.var[i] * self.count + v * n + delta * delta * self.count * n / total;
            self.var[i] = m2 / total;
        }
        self.count += n;
    }

    pub fn std(&self) -> Vec<f32> {
        self.var
            .iter()
            .map(|v| (v.max(1e-8)).sqrt() as f32)
            .collect()
    }

    /// A normaliser with these statistics, counted as `count` samples seen.
    pub fn from_mean_std(mean: &[f32], std: &[f32], count: f64) -> Self {
        Self {
            mean: mean.iter().map(|m| *m as f64).collect(),
            var: std.iter().map(|s| (*s as f64).powi(2)).collect(),
            count,
        }
    }

    pub fn mean_f32(&self) -> Vec<f32> {
        self.mean.iter().map(|m| *m as f32).collect()
    }

    /// The first [`Self::inputs`] values normalised, the rest zero.
    pub fn normalise(&self, x: &[f32; OBS_DIM]) -> [f32; OBS_DIM] {
        let mut out = [0.0; OBS_DIM];
        for i in 0..self.inputs() {
            let s = (self.var[i].max(1e-8)).sqrt() as f32;
            out[i] = ((x[i] - self.mean[i] as f32) / s.max(1e-6)).clamp(-OBS_CLIP, OBS_CLIP);
        }
        out
    }
}

/// Actor (mean action) and critic (value), tanh MLPs, plus a state-independent log-std.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorCritic {
    pub actor: Net,
    pub critic: Net,
    pub log_std: [f32; NUM_JOINTS],
    pub hidden: usize,
}

/// Dense layers in the actor and in the critic.
pub const LAYERS: usize = 3;

impl ActorCritic {
    /// A fresh network whose initial weights are a function of `seed` alone: Kaiming-normal
    /// weights (ReLU gain) and biases uniform in ±1/√fan_in — the first trainer's (candle's)
    /// defaults for a linear layer, drawn from `seed` — and the actor's last layer scaled by
    /// 0.01, so the first actions are small and the oscillator prior leads.
    pub fn new(inputs: usize, hidden: usize, init_log_std: f32, seed: u64) -> Self {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal, Uniform};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        // Its own stream of the seed: the trainer's minibatch shuffle draws from stream 0.
        rng.set_stream(1);
        let mut draw = |outputs: usize| -> Net {
            let mut net = Net::zeros(&[inputs, hidden, hidden, outputs]);
            for l in &mut net.layers {
                let fan_in = l.inputs as f32;
                let normal = Normal::new(0.0f32, (2.0 / fan_in).sqrt()).expect("a finite std");
                let bound = 1.0 / fan_in.sqrt();
                let uniform = Uniform::new(-bound, bound).expect("a non-empty range");
                l.weight
                    .iter_mut()
                    .for_each(|w| *w = normal.sample(&mut rng));
                l.bias
                    .iter_mut()
                    .for_each(|b| *b = uniform.sample(&mut rng));
            }
            net
        };
        let mut actor = draw(NUM_JOINTS);
        let critic = draw(1);
        for w in &mut actor.layers[LAYERS - 1].weight {
            *w *= 0.01;
        }
        Self {
            actor,
            critic,
            log_std: [init_log_std; NUM_JOINTS],
            hidden,
        }
    }

    /// The actor's layers as the runtime holds them.
    /// Observation values the two networks read.
    pub fn inputs(&self) -> usize {
        self.actor.layers[0].inputs
    }

    pub fn actor_dense(&self) -> Vec<Dense> {
        self.actor
            .layers
            .iter()
            .map(|l| Dense {
                inputs: l.inputs,
                outputs: l.outputs,
                weight: l.weight.clone(),
                bias: l.bias.clone(),
            })
            .collect()
    }

    /// Sets the actor's layers (the inverse of `actor_dense`); a layer of another shape is
    /// refused and nothing changes.
    pub fn set_actor_dense(&mut self, layers: &[Dense]) -> Result<(), String> {
        if layers.len() != LAYERS {
            return Err(format!("{} layers, the actor has {LAYERS}", layers.len()));
        }
        for (i, (theirs, ours)) in layers.iter().zip(&self.actor.layers).enumerate() {
            if (theirs.outputs, theirs.inputs) != (ours.outputs, ours.inputs)
                || theirs.weight.len() != ours.weight.len()
                || theirs.bias.len() != ours.bias.len()
            {
                return Err(format!(
                    "layer {i} is {}×{}, the actor's {}×{}",
                    theirs.outputs, theirs.inputs, ours.outputs, ours.inputs
                ));
            }
        }
        for (theirs, ours) in layers.iter().zip(&mut self.actor.layers) {
            *ours = Layer {
                inputs: theirs.inputs,
                outputs: theirs.outputs,
                weight: theirs.weight.clone(),
                bias: theirs.bias.clone(),
            };
        }
        Ok(())
    }

    /// The runtime network: this actor with `norm` baked in.
    pub fn runtime_mlp(&self, norm: &RunningNorm) -> Result<Mlp, MlpError> {
        Mlp::new(
            self.actor_dense(),
            Activation::Tanh,
            norm.mean_f32(),
            norm.std(),
            OBS_CLIP,
            None,
        )
    }

    /// Every parameter under its checkpoint name (`actor.l0.weight`, … `critic.l2.bias`), with
    /// its shape — the names and `[out, in]` shapes the first trainer's checkpoints used.
    pub fn named(&self) -> Vec<(String, Vec<usize>, &[f32])> {
        let mut out = Vec::new();
        for (prefix, net) in [("actor", &self.actor), ("critic", &self.critic)] {
            for (i, l) in net.layers.iter().enumerate() {
                let [w, b] = layer_names(prefix, i, l);
                out.push((w.0, w.1, l.weight.as_slice()));
                out.push((b.0, b.1, l.bias.as_slice()));
            }
        }
        out
    }

    /// [`ActorCritic::named`], to overwrite.
    pub fn named_mut(&mut self) -> Vec<(String, Vec<usize>, &mut [f32])> {
        let mut out = Vec::new();
        for (prefix, net) in [("actor", &mut self.actor), ("critic", &mut self.critic)] {
            for (i, l) in net.layers.iter_mut().enumerate() {
                let [w, b] = layer_names(prefix, i, l);
                out.push((w.0, w.1, l.weight.as_mut_slice()));
                out.push((b.0, b.1, l.bias.as_mut_slice()));
            }
        }
        out
    }
}

/// Layer `i` of network `prefix`: its weight's and bias's checkpoint names and shapes.
fn layer_names(prefix: &str, i: usize, l: &Layer) -> [(String, Vec<usize>); 2] {
    [
        (format!("{prefix}.l{i}.weight"), vec![l.outputs, l.inputs]),
        (format!("{prefix}.l{i}.bias"), vec![l.outputs]),
    ]
}
