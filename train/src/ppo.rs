//! PPO over the vectorised environment: rollouts across the cores (one scoped thread per chunk
//! of environments, the actor frozen for the rollout), GAE, clipped surrogate, value loss,
//! advantage normalisation, minibatches, grad-norm clipping, separate Adam optimisers for actor
//! and critic, a linear learning-rate schedule, and the observation normaliser.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use candle_core::{Device, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use tinker_controller::observation::OBS_DIM;
use tinker_shared::NUM_JOINTS;

use crate::env::{Env, Sampler, Task, Transition};
use crate::net::{ActorCritic, RunningNorm};
use crate::profile::{self, Phase, PhaseTimes};

/// PPO hyper-parameters (STACK.md A8's working set).
#[derive(Debug, Clone)]
pub struct PpoConfig {
    pub envs: usize,
    /// Steps per environment per iteration.
    pub horizon: usize,
    pub epochs: usize,
    pub minibatches: usize,
    pub gamma: f32,
    pub lambda: f32,
    pub clip: f32,
    pub lr: f64,
    /// The critic's rate, when not `lr` (the same decay). Why apart: a fine-tune from a
    /// trained actor wants a small actor rate, while its fresh critic has everything to learn.
    pub critic_lr: Option<f64>,
    pub value_coef: f32,
    pub entropy_coef: f32,
    pub max_grad_norm: f32,
    /// Rewards are scaled by this for the critic and GAE (logged unscaled).
    pub reward_scale: f32,
    pub hidden: usize,
    pub init_log_std: f32,
    /// Ceiling on the policy's std, enforced before every rollout (None: free). For a late
    /// fine-tune with less exploration noise: the runtime acts on the mean, and a policy
    /// trained under large noise is judged on a distribution it never saw.
    pub max_std: Option<f32>,
    pub threads: usize,
    pub seed: u64,
    /// Iterations at the start of a run in which only the critic learns: for a warm start
    /// ([`Trainer::warm_start`]), whose fresh critic would otherwise steer the trained actor
    /// with noise.
    pub critic_warmup: usize,
}

impl PpoConfig {
    /// The critic's rate at iteration 0.
    pub fn critic_lr(&self) -> f64 {
        self.critic_lr.unwrap_or(self.lr)
    }
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            envs: 24,
            horizon: 400,
            epochs: 4,
            minibatches: 3,
            gamma: 0.99,
            lambda: 0.95,
            clip: 0.2,
            lr: 3e-4,
            critic_lr: None,
            value_coef: 0.5,
            entropy_coef: 0.005,
            max_grad_norm: 1.0,
            reward_scale: 0.1,
            hidden: 128,
            init_log_std: 0.0,
            max_std: None,
            threads: std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(2),
            seed: 1,
            critic_warmup: 0,
        }
    }
}

/// One iteration's figures.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct IterationStats {
    pub iteration: usize,
    pub env_steps: u64,
    pub wall_s: f64,
    pub steps_per_s: f64,
    pub mean_reward_per_step: f32,
    pub mean_episode_return: f32,
    pub episodes: usize,
    pub mean_std: f32,
    pub rollout_s: f64,
    pub update_s: f64,
}

pub struct Trainer<T: Task> {
    pub config: PpoConfig,
    pub net: ActorCritic,
    pub norm: RunningNorm,
    pub envs: Vec<Env<T>>,
    actor_opt: AdamW,
    critic_opt: AdamW,
    device: Device,
    rng: ChaCha8Rng,
    pub env_steps: u64,
    pub iteration: usize,
    started: Instant,
    /// Wall time of the runs this one resumes, s.
    pub(crate) wall_offset_s: f64,
    /// Where this process's training time went, summed over thread slots.
    pub profile: PhaseTimes,
}

fn err(e: candle_core::Error) -> String {
    e.to_string()
}

impl<T: Task> Trainer<T> {
    /// `make_env(i, sampler)` builds environment i around its sampler.
    pub fn new(
        config: PpoConfig,
        mut make_env: impl FnMut(usize, Arc<Mutex<Sampler>>) -> Env<T>,
    ) -> Result<Self, String> {
        let device = Device::Cpu;
        let net = ActorCritic::new(config.hidden, config.init_log_std, config.seed, &device)
            .map_err(err)?;
        let norm = RunningNorm::default();
        let mlp = net.runtime_mlp(&norm).map_err(err)?;
        let log_std = [config.init_log_std; NUM_JOINTS];
        let envs = (0..config.envs)
            .map(|i| {
                let sampler = Arc::new(Mutex::new(Sampler::new(
                    mlp.clone(),
                    norm.clone(),
                    log_std,
                    config.seed.wrapping_mul(1000).wrapping_add(i as u64),
                )));
                make_env(i, sampler)
            })
            .collect();
        let params = |lr| ParamsAdamW {
            lr,
            weight_decay: 0.0,
            ..ParamsAdamW::default()
        };
        let actor_opt = AdamW::new(net.actor_vars(), params(config.lr)).map_err(err)?;
        let critic_opt = AdamW::new(net.critic_vars(), params(config.critic_lr())).map_err(err)?;
        Ok(Self {
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            config,
            net,
            norm,
            envs,
            actor_opt,
            critic_opt,
            device,
            env_steps: 0,
            iteration: 0,
            started: Instant::now(),
            wall_offset_s: 0.0,
            profile: PhaseTimes::default(),
        })
    }

    /// Training wall time, s, including the runs this one resumed.
    pub fn wall_s(&self) -> f64 {
        self.wall_offset_s + self.started.elapsed().as_secs_f64()
    }

    /// Makes every sampler act with the mean action (evaluation) or sample again (training),
    /// with the current actor pushed into it.
    pub fn set_deterministic(&mut self, on: bool) -> Result<(), String> {
        self.sync_samplers()?;
        for e in &self.envs {
            e.sampler.lock().expect("sampler lock").deterministic = on;
        }
        Ok(())
    }

    /// Pushes the current actor, log-std and normaliser into every environment's sampler.
    fn sync_samplers(&mut self) -> Result<(), String> {
        if let Some(max_std) = self.config.max_std {
            let capped = self
                .net
                .log_std
                .as_tensor()
                .clamp(f32::MIN, max_std.ln())
                .map_err(err)?;
            self.net.log_std.set(&capped).map_err(err)?;
        }
        let mlp = self.net.runtime_mlp(&self.norm).map_err(err)?;
        let ls = self.net.log_std_values().map_err(err)?;
        let mut log_std = [0.0f32; NUM_JOINTS];
        log_std.copy_from_slice(&ls);
        for e in &self.envs {
            let mut s = e.sampler.lock().expect("sampler lock");
            s.mlp = mlp.clone();
            s.norm = self.norm.clone();
            s.log_std = log_std;
        }
        Ok(())
    }

    /// Collects `horizon` steps from every environment, in parallel chunks; charges the
    /// threads' time to the profile.
    fn rollout(&mut self) -> Vec<Vec<Transition>> {
        let horizon = self.config.horizon;
        let threads = self.config.threads.max(1);
        let chunk = self.envs.len().div_ceil(threads);
        let mut out: Vec<Vec<Transition>> = Vec::new();
        let start = Instant::now();
        let mut busy = Vec::new();
        std::thread::scope(|scope| {
            let handles: Vec<_> = self
                .envs
                .chunks_mut(chunk)
                .map(|envs| {
                    scope.spawn(move || {
                        let t = Instant::now();
                        let steps = envs
                            .iter_mut()
                            .map(|e| (0..horizon).map(|_| e.step()).collect::<Vec<_>>())
                            .collect::<Vec<_>>();
                        (steps, profile::take_rollout(t.elapsed().as_secs_f64()))
                    })
                })
                .collect();
            for h in handles {
                let (steps, times) = h.join().expect("rollout thread");
                out.extend(steps);
                busy.push(times);
            }
        });
        let wall = start.elapsed().as_secs_f64();
        // Every slot is there for the whole rollout: the part it did not work it waited.
        for slot in 0..threads {
            let times = busy.get(slot).copied().unwrap_or_default();
            self.profile.merge(&times);
            self.profile
                .add(Phase::BarrierWait, (wall - times.total()).max(0.0));
        }
        out
    }

    /// Charges `seconds` of a one-thread phase on the main thread: the other slots idle.
    pub fn charge(&mut self, phase: Phase, seconds: f64) {
        self.profile.add(phase, seconds);
        let others = self.config.threads.max(1) - 1;
        self.profile.add(Phase::Idle, seconds * others as f64);
    }

    /// One clipped-surrogate step of the actor (and log-std) on a minibatch.
    fn actor_step(
        &mut self,
        o: &Tensor,
        a: &Tensor,
        olp: &Tensor,
        ad: &Tensor,
    ) -> Result<(), String> {
        let cfg = &self.config;
        let ln_2pi = (2.0 * std::f32::consts::PI).ln();
        let mu = self.net.mean(o).map_err(err)?;
        let log_std = self.net.log_std.as_tensor();
        let z = a
            .sub(&mu)
            .map_err(err)?
            .broadcast_div(&log_std.exp().map_err(err)?)
            .map_err(err)?;
        let logp = ((z.sqr().map_err(err)? * -0.5)
            .map_err(err)?
            .broadcast_sub(log_std)
            .map_err(err)?
            - 0.5 * ln_2pi as f64)
            .map_err(err)?
            .sum(1)
            .map_err(err)?;
        let ratio = logp.sub(olp).map_err(err)?.exp().map_err(err)?;
        let s1 = ratio.mul(ad).map_err(err)?;
        let s2 = ratio
            .clamp(1.0 - cfg.clip, 1.0 + cfg.clip)
            .map_err(err)?
            .mul(ad)
            .map_err(err)?;
        let surrogate = s1.minimum(&s2).map_err(err)?.mean_all().map_err(err)?;
        let entropy = log_std.sum_all().map_err(err)?;
        let actor_loss = ((surrogate.neg().map_err(err)?
            - (entropy * cfg.entropy_coef as f64).map_err(err)?)
        .map_err(err))?;
        let mut grads = actor_loss.backward().map_err(err)?;
        clip_grads(&mut grads, &self.net.actor_vars(), cfg.max_grad_norm)?;
        self.actor_opt.step(&grads).map_err(err)?;
        Ok(())
    }

    /// One PPO iteration.
    pub fn iterate(&mut self) -> Result<IterationStats, String> {
        let t0 = Instant::now();
        self.sync_samplers()?;
        self.charge(Phase::Other, t0.elapsed().as_secs_f64());
        let rollouts = self.rollout();
        let rollout_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let cfg = self.config.clone();

        // Values of every observation (and bootstrap for the last) in one batched pass.
        let all: Vec<&Transition> = rollouts.iter().flatten().collect();
        let n = all.len();
        let obs: Vec<f32> = all.iter().flat_map(|t| t.obs).collect();
        let obs_t = Tensor::from_vec(obs, (n, OBS_DIM), &self.device).map_err(err)?;
        let values = self
            .net
            .value(&obs_t)
            .map_err(err)?
            .to_vec1::<f32>()
            .map_err(err)?;

        // GAE per environment. Truncations and the rollout's end bootstrap with the value of
        // the last observation seen (an approximation of V(s_T)).
        let mut adv = vec![0.0f32; n];
        let mut ret = vec![0.0f32; n];
        let mut offset = 0;
        for traj in &rollouts {
            let len = traj.len();
            let mut gae = 0.0f32;
            for t in (0..len).rev() {
                let i = offset + t;
                let r = traj[t].reward * cfg.reward_scale;
                let v = values[i];
                let (next_v, cont) = if traj[t].terminal {
                    (0.0, 0.0)
                } else if traj[t].truncated || t + 1 == len {
                    (v, 0.0)
                } else {
                    (values[i + 1], 1.0)
                };
                let delta = r + cfg.gamma * next_v - v;
                gae = delta + cfg.gamma * cfg.lambda * cont * gae;
                if traj[t].truncated || traj[t].terminal {
                    gae = delta;
                }
                adv[i] = gae;
                ret[i] = gae + v;
            }
            offset += len;
        }
        let mean = adv.iter().sum::<f32>() / n as f32;
        let std = (adv.iter().map(|a| (a - mean).powi(2)).sum::<f32>() / n as f32)
            .sqrt()
            .max(1e-6);
        for a in &mut adv {
            *a = (*a - mean) / std;
        }

        let actions: Vec<f32> = all.iter().flat_map(|t| t.action).collect();
        let old_logp: Vec<f32> = all.iter().map(|t| t.logp).collect();
        let actions_t = Tensor::from_vec(actions, (n, NUM_JOINTS), &self.device).map_err(err)?;
        let old_logp_t = Tensor::from_vec(old_logp, n, &self.device).map_err(err)?;
        let adv_t = Tensor::from_vec(adv, n, &self.device).map_err(err)?;
        let ret_t = Tensor::from_vec(ret, n, &self.device).map_err(err)?;

        // Learning rate: linear decay to 30 % over 800 iterations, then held.
        let frac = 1.0 - (self.iteration as f64 / 800.0).min(1.0) * 0.7;
        self.actor_opt.set_learning_rate(cfg.lr * frac);
        self.critic_opt.set_learning_rate(cfg.critic_lr() * frac);

        let mut idx: Vec<u32> = (0..n as u32).collect();
        let mb = n / cfg.minibatches.max(1);
        self.charge(Phase::Gae, t1.elapsed().as_secs_f64());
        // The minibatches' time is the critic's but for the actor steps in it.
        let mut actor_s = 0.0;
        let minibatches = Instant::now();
        for _ in 0..cfg.epochs {
            idx.shuffle(&mut self.rng);
            for m in 0..cfg.minibatches {
                let ids = Tensor::from_slice(&idx[m * mb..(m + 1) * mb], mb, &self.device)
                    .map_err(err)?;
                let o = obs_t.index_select(&ids, 0).map_err(err)?;
                let a = actions_t.index_select(&ids, 0).map_err(err)?;
                let olp = old_logp_t.index_select(&ids, 0).map_err(err)?;
                let ad = adv_t.index_select(&ids, 0).map_err(err)?;
                let rt = ret_t.index_select(&ids, 0).map_err(err)?;
                // Actor (after the critic's warm-up).
                if self.iteration >= cfg.critic_warmup {
                    let t = Instant::now();
                    self.actor_step(&o, &a, &olp, &ad)?;
                    actor_s += t.elapsed().as_secs_f64();
                }
                // Critic.
                let v = self.net.value(&o).map_err(err)?;
                let value_loss = (v
                    .sub(&rt)
                    .map_err(err)?
                    .sqr()
                    .map_err(err)?
                    .mean_all()
                    .map_err(err)?
                    * cfg.value_coef as f64)
                    .map_err(err)?;
                let mut grads = value_loss.backward().map_err(err)?;
                clip_grads(&mut grads, &self.net.critic_vars(), cfg.max_grad_norm)?;
                self.critic_opt.step(&grads).map_err(err)?;
            }
        }
        self.charge(Phase::ActorUpdate, actor_s);
        self.charge(
            Phase::CriticUpdate,
            minibatches.elapsed().as_secs_f64() - actor_s,
        );
        let t2 = Instant::now();
        // Normaliser statistics from this rollout (used from the next rollout on).
        let raw: Vec<[f32; OBS_DIM]> = all.iter().map(|t| t.raw_obs).collect();
        self.norm.update(&raw);

        self.env_steps += n as u64;
        self.iteration += 1;
        let mut episodes = Vec::new();
        for e in &mut self.envs {
            episodes.append(&mut e.finished);
        }
        let mean_reward = all.iter().map(|t| t.reward).sum::<f32>() / n as f32;
        let ls = self.net.log_std_values().map_err(err)?;
        let wall = self.wall_s();
        self.charge(Phase::Other, t2.elapsed().as_secs_f64());
        Ok(IterationStats {
            iteration: self.iteration,
            env_steps: self.env_steps,
            wall_s: wall,
            steps_per_s: n as f64 / t0.elapsed().as_secs_f64(),
            mean_reward_per_step: mean_reward,
            mean_episode_return: if episodes.is_empty() {
                f32::NAN
            } else {
                episodes.iter().sum::<f32>() / episodes.len() as f32
            },
            episodes: episodes.len(),
            mean_std: ls.iter().map(|l| l.exp()).sum::<f32>() / ls.len() as f32,
            rollout_s,
            update_s: t1.elapsed().as_secs_f64(),
        })
    }
}

/// Scales the gradients of `vars` so their global norm is at most `max_norm`.
fn clip_grads(
    grads: &mut candle_core::backprop::GradStore,
    vars: &[candle_core::Var],
    max_norm: f32,
) -> Result<(), String> {
    let mut sq = 0.0f32;
    for v in vars {
        if let Some(g) = grads.get(v.as_tensor()) {
            sq += g
                .sqr()
                .map_err(err)?
                .sum_all()
                .map_err(err)?
                .to_scalar::<f32>()
                .map_err(err)?;
        }
    }
    let norm = sq.sqrt();
    if norm > max_norm && norm.is_finite() {
        let scale = (max_norm / norm) as f64;
        for v in vars {
            if let Some(g) = grads.get(v.as_tensor()) {
                let scaled = (g * scale).map_err(err)?;
                grads.insert(v.as_tensor(), scaled);
            }
        }
    }
    Ok(())
}
