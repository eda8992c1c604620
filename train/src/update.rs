//! One PPO gradient step of each network on a minibatch: the actor (and its log-std) on the
//! clipped surrogate with the entropy bonus, the critic on the squared value error; each
//! gradient clipped to a global norm, then an Adam step. The two are independent — separate
//! parameters, separate optimisers — so the trainer runs them side by side on two threads.

use tinker_shared::NUM_JOINTS;

use crate::adam::{Adam, clip_grad_norm};
use crate::dense::{Grads, Net, Work};

/// Transitions as columns, row-major: the whole rollout, or a minibatch gathered from it.
#[derive(Debug, Default)]
pub struct Batch {
    /// Observation values per row (the networks' inputs).
    pub inputs: usize,
    /// Normalised observations, `[len][inputs]`.
    pub obs: Vec<f32>,
    /// Actions drawn, `[len][NUM_JOINTS]`.
    pub actions: Vec<f32>,
    /// Their log-probability under the rollout's policy.
    pub old_logp: Vec<f32>,
    /// Normalised advantages.
    pub advantages: Vec<f32>,
    /// Value targets.
    pub returns: Vec<f32>,
}

impl Batch {
    /// Transitions held.
    pub fn len(&self) -> usize {
        self.old_logp.len()
    }

    pub fn is_empty(&self) -> bool {
        self.old_logp.is_empty()
    }

    /// Fills this batch with rows `ids` of `from`.
    pub fn gather(&mut self, ids: &[u32], from: &Batch) {
        self.obs.clear();
        self.actions.clear();
        self.old_logp.clear();
        self.advantages.clear();
        self.returns.clear();
        let w = from.inputs;
        self.inputs = w;
        for &i in ids {
            let i = i as usize;
            self.obs.extend_from_slice(&from.obs[i * w..(i + 1) * w]);
            self.actions
                .extend_from_slice(&from.actions[i * NUM_JOINTS..(i + 1) * NUM_JOINTS]);
            self.old_logp.push(from.old_logp[i]);
            self.advantages.push(from.advantages[i]);
            self.returns.push(from.returns[i]);
        }
    }
}

/// The standardised errors of `action` under the Gaussian policy of `mean` and `std` (the
/// exponential of `log_std`), and the action's log-probability. One computation for the
/// update's ratio and the mirror images' old log-probability (`symmetry.rs`), so that an
/// image's ratio starts at exactly 1 as a row's does.
pub fn gaussian_log_prob(
    action: &[f32],
    mean: &[f32],
    std: &[f32; NUM_JOINTS],
    log_std: &[f32; NUM_JOINTS],
) -> ([f32; NUM_JOINTS], f32) {
    let ln_2pi = (2.0 * std::f32::consts::PI).ln();
    let mut z = [0.0f32; NUM_JOINTS];
    let mut logp = 0.0f32;
    for j in 0..NUM_JOINTS {
        z[j] = (action[j] - mean[j]) / std[j];
        logp += z[j] * z[j] * -0.5 - log_std[j] - 0.5 * ln_2pi;
    }
    (z, logp)
}

/// What an actor step needs besides the minibatch.
#[derive(Debug, Clone, Copy)]
pub struct ActorSettings {
    pub clip: f32,
    pub entropy_coef: f32,
    pub max_grad_norm: f32,
}

/// The actor's optimiser and scratch space (the network and log-std are the caller's).
#[derive(Debug)]
pub struct ActorLearner {
    pub opt: Adam,
    work: Work,
    grads: Grads,
    d_log_std: [f32; NUM_JOINTS],
    d_mean: Vec<f32>,
}

impl ActorLearner {
    /// For an actor shaped like `net`.
    pub fn new(net: &Net, lr: f64) -> Self {
        let len = net.params().count() + NUM_JOINTS;
        Self {
            grads: net.clone(),
            opt: Adam::new(len, lr),
            work: Work::default(),
            d_log_std: [0.0; NUM_JOINTS],
            d_mean: Vec::new(),
        }
    }

    /// One clipped-surrogate step of `net` and `log_std` on `mb`.
    pub fn step(
        &mut self,
        net: &mut Net,
        log_std: &mut [f32; NUM_JOINTS],
        mb: &Batch,
        s: ActorSettings,
    ) {
        self.gradients(net, log_std, mb, s);
        let params = net.params_mut().chain(log_std.iter_mut());
        let grads = self.grads.params().chain(self.d_log_std.iter());
        self.opt.step(params, grads);
    }

    /// The loss's gradients of the last [`ActorLearner::gradients`], norm-clipped: the
    /// network's and the log-std's.
    pub fn last_gradients(&self) -> (&Grads, &[f32; NUM_JOINTS]) {
        (&self.grads, &self.d_log_std)
    }

    /// The clipped-surrogate loss's gradients at `net` and `log_std` on `mb`, norm-clipped
    /// (kept for the step, and for [`ActorLearner::last_gradients`]).
    pub fn gradients(
        &mut self,
        net: &Net,
        log_std: &[f32; NUM_JOINTS],
        mb: &Batch,
        s: ActorSettings,
    ) {
        let n = mb.len();
        let mean = net.forward(&mb.obs, n, &mut self.work);
        let std: [f32; NUM_JOINTS] = log_std.map(f32::exp);
        self.d_mean.clear();
        self.d_mean.resize(n * NUM_JOINTS, 0.0);
        let mut d_log_std = [0.0f32; NUM_JOINTS];
        for i in 0..n {
            let row = i * NUM_JOINTS..(i + 1) * NUM_JOINTS;
            let (mu, a) = (&mean[row.clone()], &mb.actions[row.clone()]);
            let (z, logp) = gaussian_log_prob(a, mu, &std, log_std);
            let ratio = (logp - mb.old_logp[i]).exp();
            let ad = mb.advantages[i];
            let unclipped = ratio * ad;
            let clipped = ratio.clamp(1.0 - s.clip, 1.0 + s.clip) * ad;
            // d min(unclipped, clipped) / d ratio; a tie splits between the two branches.
            let inside = if ratio > 1.0 - s.clip && ratio < 1.0 + s.clip {
                ad
            } else {
                0.0
            };
            let d_ratio = if unclipped < clipped {
                ad
            } else if clipped < unclipped {
                inside
            } else {
                0.5 * (ad + inside)
            };
            // loss = −mean(min(…)) − c · Σ log-std
            let d_logp = -d_ratio * ratio / n as f32;
            for j in 0..NUM_JOINTS {
                self.d_mean[i * NUM_JOINTS + j] = d_logp * z[j] / std[j];
                d_log_std[j] += d_logp * (z[j] * z[j] - 1.0);
            }
        }
        for d in &mut d_log_std {
            *d -= s.entropy_coef;
        }
        net.backward(&mb.obs, n, &self.d_mean, &mut self.work, &mut self.grads);
        let mut parts = self.grads.slices_mut();
        parts.push(&mut d_log_std);
        clip_grad_norm(&mut parts, s.max_grad_norm);
        self.d_log_std = d_log_std;
    }
}

/// The critic's optimiser and scratch space (the network is the caller's).
#[derive(Debug)]
pub struct CriticLearner {
    pub opt: Adam,
    work: Work,
    grads: Grads,
    d_value: Vec<f32>,
}

impl CriticLearner {
    /// For a critic shaped like `net`.
    pub fn new(net: &Net, lr: f64) -> Self {
        let len = net.params().count();
        Self {
            grads: net.clone(),
            opt: Adam::new(len, lr),
            work: Work::default(),
            d_value: Vec::new(),
        }
    }

    /// One step of `net` on `value_coef` · mean((V − return)²).
    pub fn step(&mut self, net: &mut Net, mb: &Batch, value_coef: f32, max_grad_norm: f32) {
        self.gradients(net, mb, value_coef, max_grad_norm);
        self.opt.step(net.params_mut(), self.grads.params());
    }

    /// The loss's gradients of the last [`CriticLearner::gradients`], norm-clipped.
    pub fn last_gradients(&self) -> &Grads {
        &self.grads
    }

    /// The value loss's gradients at `net` on `mb`, norm-clipped.
    pub fn gradients(&mut self, net: &Net, mb: &Batch, value_coef: f32, max_grad_norm: f32) {
        let n = mb.len();
        let v = net.forward(&mb.obs, n, &mut self.work);
        self.d_value.clear();
        self.d_value.extend(
            v.iter()
                .zip(&mb.returns)
                .map(|(v, r)| 2.0 * value_coef * (v - r) / n as f32),
        );
        net.backward(&mb.obs, n, &self.d_value, &mut self.work, &mut self.grads);
        clip_grad_norm(&mut self.grads.slices_mut(), max_grad_norm);
    }
}
