//! The trainer's hand-written PPO update against the first trainer's, which ran on candle: the
//! same weights and minibatch give the same forward outputs, the same norm-clipped gradients of
//! the actor's clipped surrogate (with the entropy bonus) and of the critic's value loss, and
//! the same parameters after an Adam step — each within 1e-5. The candle code below is the old
//! `ppo.rs`'s `actor_step` and critic step, kept as the oracle.

use candle_core::backprop::GradStore;
use candle_core::{DType, Device, Module, Tensor, Var};
use candle_nn::{AdamW, Linear, Optimizer, ParamsAdamW, VarBuilder, VarMap, linear};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tinker_controller::observation::BASE_OBS_DIM;
use tinker_shared::NUM_JOINTS;
use tinker_train::dense::Net;
use tinker_train::net::{ActorCritic, LAYERS};
use tinker_train::update::{ActorLearner, ActorSettings, Batch, CriticLearner};

const TOLERANCE: f32 = 1e-5;
const HIDDEN: usize = 128;
const BATCH: usize = 512;
const SETTINGS: ActorSettings = ActorSettings {
    clip: 0.2,
    entropy_coef: 0.005,
    max_grad_norm: 1.0,
};
const VALUE_COEF: f32 = 0.5;
const LR: f64 = 3e-4;

/// One network in candle: its layers and variables (sorted by name, as the old trainer).
struct CandleNet {
    varmap: VarMap,
    layers: Vec<Linear>,
    prefix: &'static str,
}

impl CandleNet {
    fn from(net: &Net, prefix: &'static str) -> Self {
        let varmap = VarMap::new();
        let vb = VarBuilder::from_varmap(&varmap, DType::F32, &Device::Cpu);
        let layers: Vec<Linear> = net
            .layers
            .iter()
            .enumerate()
            .map(|(i, l)| linear(l.inputs, l.outputs, vb.pp(format!("{prefix}.l{i}"))).unwrap())
            .collect();
        {
            let data = varmap.data().lock().unwrap();
            for (i, l) in net.layers.iter().enumerate() {
                let w = &data[&format!("{prefix}.l{i}.weight")];
                w.set(&Tensor::from_slice(&l.weight, (l.outputs, l.inputs), &Device::Cpu).unwrap())
                    .unwrap();
                let b = &data[&format!("{prefix}.l{i}.bias")];
                b.set(&Tensor::from_slice(&l.bias, l.outputs, &Device::Cpu).unwrap())
                    .unwrap();
            }
        }
        Self {
            varmap,
            layers,
            prefix,
        }
    }

    fn forward(&self, x: &Tensor) -> Tensor {
        let mut h = x.clone();
        for (i, l) in self.layers.iter().enumerate() {
            h = l.forward(&h).unwrap();
            if i + 1 < self.layers.len() {
                h = h.tanh().unwrap();
            }
        }
        h
    }

    fn vars(&self) -> Vec<Var> {
        let data = self.varmap.data().lock().unwrap();
        let mut named: Vec<(&String, &Var)> = data.iter().collect();
        named.sort_by(|a, b| a.0.cmp(b.0));
        named.into_iter().map(|(_, v)| v.clone()).collect()
    }

    /// The layer `i`'s (weight, bias) of the variables or of `grads`.
    fn layer(&self, i: usize, grads: Option<&GradStore>) -> (Vec<f32>, Vec<f32>) {
        let data = self.varmap.data().lock().unwrap();
        let get = |part: &str| {
            let v = &data[&format!("{}.l{i}.{part}", self.prefix)];
            let t = match grads {
                Some(g) => g.get(v.as_tensor()).unwrap().clone(),
                None => v.as_tensor().clone(),
            };
            t.flatten_all().unwrap().to_vec1::<f32>().unwrap()
        };
        (get("weight"), get("bias"))
    }
}

fn clip_grads(grads: &mut GradStore, vars: &[Var], max_norm: f32) {
    let mut sq = 0.0f32;
    for v in vars {
        if let Some(g) = grads.get(v.as_tensor()) {
            sq += g
                .sqr()
                .unwrap()
                .sum_all()
                .unwrap()
                .to_scalar::<f32>()
                .unwrap();
        }
    }
    let norm = sq.sqrt();
    if norm > max_norm && norm.is_finite() {
        let scale = (max_norm / norm) as f64;
        for v in vars {
            if let Some(g) = grads.get(v.as_tensor()) {
                let scaled = (g * scale).unwrap();
                grads.insert(v.as_tensor(), scaled);
            }
        }
    }
}

fn adam(vars: Vec<Var>) -> AdamW {
    AdamW::new(
        vars,
        ParamsAdamW {
            lr: LR,
            weight_decay: 0.0,
            ..ParamsAdamW::default()
        },
    )
    .unwrap()
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

/// A minibatch as a rollout makes one: observations around the normaliser's range, actions
/// near the actor's mean, old log-probabilities near the current ones (ratios around 1, some
/// outside the clip range), advantages normalised.
fn minibatch(net: &ActorCritic, seed: u64) -> Batch {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let obs: Vec<f32> = (0..BATCH * BASE_OBS_DIM)
        .map(|_| rng.random_range(-2.0..2.0))
        .collect();
    let mut work = tinker_train::dense::Work::default();
    let mean = net.actor.forward(&obs, BATCH, &mut work).to_vec();
    let mut actions = Vec::with_capacity(BATCH * NUM_JOINTS);
    let mut old_logp = Vec::with_capacity(BATCH);
    let ln_2pi = (2.0 * std::f32::consts::PI).ln();
    for i in 0..BATCH {
        let mut logp = 0.0;
        for j in 0..NUM_JOINTS {
            let std = net.log_std[j].exp();
            let eps: f32 = rng.random_range(-2.0..2.0);
            actions.push(mean[i * NUM_JOINTS + j] + std * eps);
            logp += -0.5 * eps * eps - net.log_std[j] - 0.5 * ln_2pi;
        }
        old_logp.push(logp + rng.random_range(-0.4..0.4));
    }
    let columns = Batch {
        inputs: BASE_OBS_DIM,
        obs,
        actions,
        old_logp,
        advantages: (0..BATCH).map(|_| rng.random_range(-2.0..2.0)).collect(),
        returns: (0..BATCH).map(|_| rng.random_range(-1.0..3.0)).collect(),
    };
    let ids: Vec<u32> = (0..BATCH as u32).collect();
    let mut mb = Batch::default();
    mb.gather(&ids, &columns);
    mb
}

#[test]
fn actor_and_critic_steps_match_the_candle_update() {
    let mut net = ActorCritic::new(BASE_OBS_DIM, HIDDEN, -0.5, 3);
    // Larger last-layer weights than a fresh actor's, so the surrogate is not flat.
    for w in &mut net.actor.layers[LAYERS - 1].weight {
        *w *= 30.0;
    }
    let mb = minibatch(&net, 4);
    let dev = Device::Cpu;
    let o = Tensor::from_slice(&mb.obs, (BATCH, BASE_OBS_DIM), &dev).unwrap();
    let a = Tensor::from_slice(&mb.actions, (BATCH, NUM_JOINTS), &dev).unwrap();
    let olp = Tensor::from_slice(&mb.old_logp, BATCH, &dev).unwrap();
    let ad = Tensor::from_slice(&mb.advantages, BATCH, &dev).unwrap();
    let rt = Tensor::from_slice(&mb.returns, BATCH, &dev).unwrap();

    // --- candle: the old actor step.
    let actor_c = CandleNet::from(&net.actor, "actor");
    let log_std_c =
        Var::from_tensor(&Tensor::from_slice(&net.log_std, NUM_JOINTS, &dev).unwrap()).unwrap();
    let mu = actor_c.forward(&o);
    let mut ours_work = tinker_train::dense::Work::default();
    let ours_mu = net.actor.forward(&mb.obs, BATCH, &mut ours_work).to_vec();
    let candle_mu = mu.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    assert!(
        max_diff(&ours_mu, &candle_mu) < TOLERANCE,
        "actor forward: {}",
        max_diff(&ours_mu, &candle_mu)
    );
    let ln_2pi = (2.0 * std::f32::consts::PI).ln();
    let ls = log_std_c.as_tensor();
    let z = a
        .sub(&mu)
        .unwrap()
        .broadcast_div(&ls.exp().unwrap())
        .unwrap();
    let logp = ((z.sqr().unwrap() * -0.5)
        .unwrap()
        .broadcast_sub(ls)
        .unwrap()
        - 0.5 * ln_2pi as f64)
        .unwrap()
        .sum(1)
        .unwrap();
    let ratio = logp.sub(&olp).unwrap().exp().unwrap();
    let ratios = ratio.to_vec1::<f32>().unwrap();
    let clipped = ratios.iter().filter(|r| (**r - 1.0).abs() > 0.2).count();
    assert!(
        clipped > BATCH / 20 && clipped < BATCH / 2,
        "{clipped} of {BATCH} ratios outside the clip range: the test should see both branches"
    );
    let s1 = ratio.mul(&ad).unwrap();
    let s2 = ratio.clamp(0.8f32, 1.2f32).unwrap().mul(&ad).unwrap();
    let surrogate = s1.minimum(&s2).unwrap().mean_all().unwrap();
    let entropy = ls.sum_all().unwrap();
    let loss =
        (surrogate.neg().unwrap() - (entropy * SETTINGS.entropy_coef as f64).unwrap()).unwrap();
    let mut grads = loss.backward().unwrap();
    let mut actor_vars = actor_c.vars();
    actor_vars.push(log_std_c.clone());
    clip_grads(&mut grads, &actor_vars, SETTINGS.max_grad_norm);

    // --- ours.
    let mut learner = ActorLearner::new(&net.actor, LR);
    learner.gradients(&net.actor, &net.log_std, &mb, SETTINGS);
    let (ours, ours_ls) = learner.last_gradients();
    for i in 0..LAYERS {
        let (w, b) = actor_c.layer(i, Some(&grads));
        let l = &ours.layers[i];
        assert!(
            max_diff(&l.weight, &w) < TOLERANCE,
            "actor layer {i} weight gradient: {}",
            max_diff(&l.weight, &w)
        );
        assert!(
            max_diff(&l.bias, &b) < TOLERANCE,
            "actor layer {i} bias gradient"
        );
    }
    let candle_ls = grads
        .get(log_std_c.as_tensor())
        .unwrap()
        .to_vec1::<f32>()
        .unwrap();
    assert!(
        max_diff(ours_ls, &candle_ls) < TOLERANCE,
        "log-std gradient: {ours_ls:?} vs {candle_ls:?}"
    );
    // The gradient is not trivially small: the comparison means something.
    let norm: f32 = ours.params().map(|g| g * g).sum::<f32>().sqrt();
    assert!(norm > 0.1, "actor gradient norm {norm}");

    // One Adam step each: the same parameters after it.
    let mut opt = adam(actor_vars);
    opt.step(&grads).unwrap();
    let mut stepped = net.clone();
    learner.step(&mut stepped.actor, &mut stepped.log_std, &mb, SETTINGS);
    for i in 0..LAYERS {
        let (w, b) = actor_c.layer(i, None);
        let l = &stepped.actor.layers[i];
        assert!(
            max_diff(&l.weight, &w) < TOLERANCE,
            "actor layer {i} after the step: {}",
            max_diff(&l.weight, &w)
        );
        assert!(max_diff(&l.bias, &b) < TOLERANCE);
    }
    let ls_after = log_std_c.as_tensor().to_vec1::<f32>().unwrap();
    assert!(max_diff(&stepped.log_std, &ls_after) < TOLERANCE);

    // --- the critic.
    let critic_c = CandleNet::from(&net.critic, "critic");
    let v = critic_c.forward(&o).squeeze(1).unwrap();
    let candle_v = v.to_vec1::<f32>().unwrap();
    let mut values_work = tinker_train::dense::Work::default();
    let values = net.critic.forward(&mb.obs, BATCH, &mut values_work);
    assert!(max_diff(values, &candle_v) < TOLERANCE, "critic forward");
    let mut critic = CriticLearner::new(&net.critic, LR);
    let value_loss =
        (v.sub(&rt).unwrap().sqr().unwrap().mean_all().unwrap() * VALUE_COEF as f64).unwrap();
    let mut grads = value_loss.backward().unwrap();
    let critic_vars = critic_c.vars();
    clip_grads(&mut grads, &critic_vars, SETTINGS.max_grad_norm);
    critic.gradients(&net.critic, &mb, VALUE_COEF, SETTINGS.max_grad_norm);
    for i in 0..LAYERS {
        let (w, b) = critic_c.layer(i, Some(&grads));
        let l = &critic.last_gradients().layers[i];
        assert!(
            max_diff(&l.weight, &w) < TOLERANCE,
            "critic layer {i} weight gradient: {}",
            max_diff(&l.weight, &w)
        );
        assert!(
            max_diff(&l.bias, &b) < TOLERANCE,
            "critic layer {i} bias gradient"
        );
    }
    let mut opt = adam(critic_vars);
    opt.step(&grads).unwrap();
    let mut stepped = net.clone();
    critic.step(&mut stepped.critic, &mb, VALUE_COEF, SETTINGS.max_grad_norm);
    for i in 0..LAYERS {
        let (w, b) = critic_c.layer(i, None);
        let l = &stepped.critic.layers[i];
        assert!(
            max_diff(&l.weight, &w) < TOLERANCE,
            "critic layer {i} after the step: {}",
            max_diff(&l.weight, &w)
        );
        assert!(max_diff(&l.bias, &b) < TOLERANCE);
    }
}
