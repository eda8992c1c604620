//! The actor-critic on candle, its observation normaliser, and the copy into the runtime MLP.

use candle_core::{DType, Device, Module, Result, Tensor, Var};
use candle_nn::{Linear, VarBuilder, VarMap, linear};
use tinker_controller::mlp::{Activation, Dense, Mlp};
use tinker_controller::observation::OBS_DIM;
use tinker_shared::NUM_JOINTS;

/// Observations are normalised and clipped to this many standard deviations.
pub const OBS_CLIP: f32 = 5.0;

/// Running mean and variance of the observations (parallel Welford over batches).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RunningNorm {
    pub mean: Vec<f64>,
    pub var: Vec<f64>,
    pub count: f64,
}

impl Default for RunningNorm {
    fn default() -> Self {
        Self {
            mean: vec![0.0; OBS_DIM],
            var: vec![1.0; OBS_DIM],
            count: 1e-4,
        }
    }
}

impl RunningNorm {
    pub fn update(&mut self, batch: &[[f32; OBS_DIM]]) {
        if batch.is_empty() {
            return;
        }
        let n = batch.len() as f64;
        for i in 0..OBS_DIM {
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

    pub fn normalise(&self, x: &[f32; OBS_DIM]) -> [f32; OBS_DIM] {
        let mut out = [0.0; OBS_DIM];
        for i in 0..OBS_DIM {
            let s = (self.var[i].max(1e-8)).sqrt() as f32;
            out[i] = ((x[i] - self.mean[i] as f32) / s.max(1e-6)).clamp(-OBS_CLIP, OBS_CLIP);
        }
        out
    }
}

/// Actor (mean action) and critic (value), tanh MLPs, plus a state-independent log-std.
pub struct ActorCritic {
    pub varmap: VarMap,
    actor: Vec<Linear>,
    critic: Vec<Linear>,
    pub log_std: Var,
    pub hidden: usize,
}

impl ActorCritic {
    /// A fresh network whose initial weights are a function of `seed` alone.
    pub fn new(hidden: usize, init_log_std: f32, seed: u64, device: &Device) -> Result<Self> {
        let varmap = VarMap::new();
        let vb = VarBuilder::from_varmap(&varmap, DType::F32, device);
        let actor = vec![
            linear(OBS_DIM, hidden, vb.pp("actor.l0"))?,
            linear(hidden, hidden, vb.pp("actor.l1"))?,
            linear(hidden, NUM_JOINTS, vb.pp("actor.l2"))?,
        ];
        let critic = vec![
            linear(OBS_DIM, hidden, vb.pp("critic.l0"))?,
            linear(hidden, hidden, vb.pp("critic.l1"))?,
            linear(hidden, 1, vb.pp("critic.l2"))?,
        ];
        let log_std = Var::from_tensor(&Tensor::full(init_log_std, NUM_JOINTS, device)?)?;
        seeded_init(&varmap, seed, device)?;
        // Small initial actions: the oscillator prior leads at first.
        {
            let data = varmap.data().lock().expect("varmap lock");
            if let Some(w) = data.get("actor.l2.weight") {
                w.set(&(w.as_tensor() * 0.01)?)?;
            }
        }
        Ok(Self {
            varmap,
            actor,
            critic,
            log_std,
            hidden,
        })
    }

    fn run(layers: &[Linear], x: &Tensor) -> Result<Tensor> {
        let mut h = x.clone();
        for (i, l) in layers.iter().enumerate() {
            h = l.forward(&h)?;
            if i + 1 < layers.len() {
                h = h.tanh()?;
            }
        }
        Ok(h)
    }

    pub fn mean(&self, x: &Tensor) -> Result<Tensor> {
        Self::run(&self.actor, x)
    }

    pub fn value(&self, x: &Tensor) -> Result<Tensor> {
        Self::run(&self.critic, x)?.squeeze(1)
    }

    /// The actor's variables and the log-std, in a fixed order.
    pub fn actor_vars(&self) -> Vec<Var> {
        let mut v = self.vars_named("actor.");
        v.push(self.log_std.clone());
        v
    }

    /// The critic's variables, in a fixed order.
    pub fn critic_vars(&self) -> Vec<Var> {
        self.vars_named("critic.")
    }

    /// The variables under `prefix`, sorted by name: the VarMap is a HashMap, whose order
    /// changes from process to process, and the gradient-norm clip sums over this list — in
    /// hash order two runs of one seed rounded differently and parted after the first update.
    fn vars_named(&self, prefix: &str) -> Vec<Var> {
        let data = self.varmap.data().lock().expect("varmap lock");
        let mut named: Vec<(&String, &Var)> =
            data.iter().filter(|(k, _)| k.starts_with(prefix)).collect();
        named.sort_by(|a, b| a.0.cmp(b.0));
        named.into_iter().map(|(_, v)| v.clone()).collect()
    }

    /// The actor's layers as row-major f32 (candle's `Linear` stores `[out, in]`, as the
    /// runtime does).
    pub fn actor_dense(&self) -> Result<Vec<Dense>> {
        let data = self.varmap.data().lock().expect("varmap lock");
        let mut out = Vec::new();
        for i in 0..LAYERS {
            let (w, b) = layer(&data, "actor", i)?;
            let (outputs, inputs) = w.dims2()?;
            out.push(Dense {
                inputs,
                outputs,
                weight: w.flatten_all()?.to_vec1::<f32>()?,
                bias: b.to_vec1::<f32>()?,
            });
        }
        Ok(out)
    }

    /// Sets the actor's layers from row-major f32 (the inverse of `actor_dense`; a layer of
    /// another shape is an error).
    pub fn set_actor_dense(&self, layers: &[Dense]) -> Result<()> {
        if layers.len() != LAYERS {
            candle_core::bail!("{} layers, the actor has {LAYERS}", layers.len());
        }
        let data = self.varmap.data().lock().expect("varmap lock");
        for (i, l) in layers.iter().enumerate() {
            let (w, b) = layer(&data, "actor", i)?;
            let device = w.device();
            w.set(&Tensor::from_slice(
                &l.weight,
                (l.outputs, l.inputs),
                device,
            )?)?;
            b.set(&Tensor::from_slice(&l.bias, l.outputs, device)?)?;
        }
        Ok(())
    }

    /// The runtime network: this actor with `norm` baked in.
    pub fn runtime_mlp(&self, norm: &RunningNorm) -> Result<Mlp> {
        Mlp::new(
            self.actor_dense()?,
            Activation::Tanh,
            norm.mean_f32(),
            norm.std(),
            OBS_CLIP,
            None,
        )
        .map_err(|e| candle_core::Error::Msg(e.to_string()))
    }

    pub fn log_std_values(&self) -> Result<Vec<f32>> {
        self.log_std.as_tensor().to_vec1::<f32>()
    }
}

/// Redraws every layer's initial weights from `seed`: candle draws them from an unseeded
/// generator (the CPU device cannot be seeded), so two runs of one `--seed` started apart.
/// The distributions are candle's own for `linear` (Kaiming-normal weights for ReLU gain,
/// biases uniform in ±1/√fan_in), so training behaves as before, only reproducibly.
fn seeded_init(varmap: &VarMap, seed: u64, device: &Device) -> Result<()> {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal, Uniform};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    // Its own stream of the seed: the trainer's minibatch shuffle draws from stream 0.
    rng.set_stream(1);
    let data = varmap.data().lock().expect("varmap lock");
    for net in ["actor", "critic"] {
        for i in 0..LAYERS {
            let (w, b) = layer(&data, net, i)?;
            let (outputs, inputs) = w.dims2()?;
            let fan_in = inputs as f32;
            let normal = Normal::new(0.0f32, (2.0 / fan_in).sqrt())
                .map_err(|e| candle_core::Error::Msg(e.to_string()))?;
            let bound = 1.0 / fan_in.sqrt();
            let uniform =
                Uniform::new(-bound, bound).map_err(|e| candle_core::Error::Msg(e.to_string()))?;
            let weights: Vec<f32> = (0..outputs * inputs)
                .map(|_| normal.sample(&mut rng))
                .collect();
            let biases: Vec<f32> = (0..outputs).map(|_| uniform.sample(&mut rng)).collect();
            w.set(&Tensor::from_vec(weights, (outputs, inputs), device)?)?;
            b.set(&Tensor::from_vec(biases, outputs, device)?)?;
        }
    }
    Ok(())
}

/// Dense layers in the actor and in the critic.
const LAYERS: usize = 3;

/// Layer `i`'s weight and bias of `net` ("actor" or "critic").
fn layer<'a>(
    data: &'a std::collections::HashMap<String, Var>,
    net: &str,
    i: usize,
) -> Result<(&'a Var, &'a Var)> {
    match (
        data.get(&format!("{net}.l{i}.weight")),
        data.get(&format!("{net}.l{i}.bias")),
    ) {
        (Some(w), Some(b)) => Ok((w, b)),
        _ => candle_core::bail!("no layer {net}.l{i}"),
    }
}
