//! PPO over the vectorised environment: rollouts across the cores (threads pull pieces of the
//! environments' horizons until all have run it, the actor frozen for the rollout, each
//! valuing what it stepped), GAE, advantage normalisation, minibatches, the actor's and the
//! critic's steps side by side (`update.rs`), a linear learning-rate schedule, and the
//! observation normaliser.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use tinker_controller::mirror;
use tinker_controller::observation::{OBS_DIM, ObservationLayout};

use crate::dense::Work;
use crate::env::{Env, Sampler, Task, Transition};
use crate::net::{ActorCritic, RunningNorm};
use crate::profile::{self, Phase, PhaseTimes};
use crate::symmetry;
use crate::update::{ActorLearner, ActorSettings, Batch, CriticLearner};

/// PPO hyper-parameters (docs/sources.md §9's working set).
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
    /// The observation the networks read (their input width).
    pub observation: ObservationLayout,
    /// Learn from each transition's left–right mirror image too (`symmetry.rs`): twice the
    /// rows in every update, the same env steps.
    pub mirror: bool,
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
            observation: ObservationLayout::Base,
            mirror: false,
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
    /// Worlds the environments have given up and built afresh so far (`Env::rebuilt_worlds`).
    pub rebuilt_worlds: u64,
}

pub struct Trainer<T: Task> {
    pub config: PpoConfig,
    pub net: ActorCritic,
    pub norm: RunningNorm,
    pub envs: Vec<Env<T>>,
    actor_learner: ActorLearner,
    critic_learner: CriticLearner,
    rng: ChaCha8Rng,
    pub env_steps: u64,
    pub iteration: usize,
    started: Instant,
    /// Wall time of the runs this one resumes, s.
    pub(crate) wall_offset_s: f64,
    /// Where this process's training time went, summed over thread slots.
    pub profile: PhaseTimes,
    /// Buffers kept from one iteration to the next (a rollout is ~5 MB: allocated afresh each
    /// time, its pages were faulted in and unmapped every iteration).
    buffers: Buffers,
}

/// One environment, and where a rollout thread puts its steps and their values.
struct EnvSlot<'a, T: Task> {
    env: &'a mut Env<T>,
    steps: &'a mut Vec<Transition>,
    values: &'a mut Vec<f32>,
    /// Pieces of this rollout's horizon stepped so far ([`ROLLOUT_PIECES`]).
    pieces_done: usize,
}

/// Pieces each environment's horizon is stepped in. The threads pull (environment, piece) in
/// piece-major order, so at the rollout's end one waits for the other about half a piece,
/// not half an environment's horizon; an environment's pieces run in order under its lock,
/// on whichever thread, so its steps are those of one horizon at once.
pub const ROLLOUT_PIECES: usize = 4;

/// The rollout and update buffers, reused.
#[derive(Default)]
struct Buffers {
    rollouts: Vec<Vec<Transition>>,
    /// The critic's value of every observation of `rollouts`, per environment.
    env_values: Vec<Vec<f32>>,
    columns: Batch,
    values: Vec<f32>,
    raw: Vec<[f32; OBS_DIM]>,
    /// The actor's minibatch and the critic's, each gathered on its network's thread.
    minibatch: Batch,
    critic_minibatch: Batch,
    ids: Vec<u32>,
    /// The rows of each epoch in its shuffled order.
    epoch_ids: Vec<Vec<u32>>,
    /// The rollout policy's forward pass over the images (with `mirror`).
    work: Work,
}

impl<T: Task> Trainer<T> {
    /// `make_env(i, sampler)` builds environment i around its sampler.
    pub fn new(
        config: PpoConfig,
        mut make_env: impl FnMut(usize, Arc<Mutex<Sampler>>) -> Env<T>,
    ) -> Result<Self, String> {
        let inputs = config.observation.dim();
        let net = ActorCritic::new(inputs, config.hidden, config.init_log_std, config.seed);
        let norm = RunningNorm::new(inputs);
        let mlp = net.runtime_mlp(&norm).map_err(|e| e.to_string())?;
        let envs = (0..config.envs)
            .map(|i| {
                let sampler = Arc::new(Mutex::new(Sampler::new(
                    mlp.clone(),
                    norm.clone(),
                    net.log_std,
                    config.seed.wrapping_mul(1000).wrapping_add(i as u64),
                )));
                make_env(i, sampler)
            })
            .collect();
        Ok(Self {
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            actor_learner: ActorLearner::new(&net.actor, config.lr),
            critic_learner: CriticLearner::new(&net.critic, config.critic_lr()),
            config,
            net,
            norm,
            envs,
            env_steps: 0,
            iteration: 0,
            started: Instant::now(),
            wall_offset_s: 0.0,
            profile: PhaseTimes::default(),
            buffers: Buffers::default(),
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
            let cap = max_std.ln();
            for l in &mut self.net.log_std {
                *l = l.min(cap);
            }
        }
        let mlp = self
            .net
            .runtime_mlp(&self.norm)
            .map_err(|e| e.to_string())?;
        for e in &self.envs {
            let mut s = e.sampler.lock().expect("sampler lock");
            s.mlp = mlp.clone();
            s.norm = self.norm.clone();
            s.log_std = self.net.log_std;
        }
        Ok(())
    }

    /// Collects `horizon` steps from every environment into `self.buffers.rollouts`, and the
    /// critic's values of their observations into `self.buffers.env_values`: the threads pull
    /// pieces of the environments' horizons in order ([`ROLLOUT_PIECES`]; the costly
    /// environments, with an opponent, first in each round) so none waits long for the last,
    /// and the thread that steps an environment's last piece values its horizon (the critic
    /// is frozen until the update), so that pass runs on every thread instead of one; charges
    /// the threads' time to the profile.
    fn rollout(&mut self) {
        let horizon = self.config.horizon;
        let threads = self.config.threads.max(1);
        let n_envs = self.envs.len();
        let mut rollouts = std::mem::take(&mut self.buffers.rollouts);
        rollouts.resize_with(n_envs, Vec::new);
        let mut env_values = std::mem::take(&mut self.buffers.env_values);
        env_values.resize_with(n_envs, Vec::new);
        let critic = &self.net.critic;
        let inputs = self.net.inputs();
        let slots: Vec<Mutex<EnvSlot<'_, T>>> = self
            .envs
            .iter_mut()
            .zip(rollouts.iter_mut().zip(env_values.iter_mut()))
            .map(|(env, (steps, values))| {
                Mutex::new(EnvSlot {
                    env,
                    steps,
                    values,
                    pieces_done: 0,
                })
            })
            .collect();
        let pieces = ROLLOUT_PIECES.clamp(1, horizon.max(1));
        let next = AtomicUsize::new(0);
        let start = Instant::now();
        let busy: Vec<PhaseTimes> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..threads.min(n_envs))
                .map(|_| {
                    scope.spawn(|| {
                        let t = Instant::now();
                        let (mut work, mut obs, mut values_s) = (Work::default(), Vec::new(), 0.0);
                        loop {
                            let j = next.fetch_add(1, Ordering::Relaxed);
                            if j >= n_envs * pieces {
                                break;
                            }
                            let mut slot = slots[j % n_envs].lock().expect("rollout slot");
                            let EnvSlot {
                                env,
                                steps,
                                values,
                                pieces_done,
                            } = &mut *slot;
                            if *pieces_done == 0 {
                                steps.clear();
                            }
                            let from = horizon * *pieces_done / pieces;
                            let to = horizon * (*pieces_done + 1) / pieces;
                            *pieces_done += 1;
                            steps.extend((from..to).map(|_| env.step()));
                            if *pieces_done < pieces {
                                continue;
                            }
                            // The whole horizon valued in one pass, as one environment at a
                            // time did (the products' rounding depends on the rows per pass).
                            let tv = Instant::now();
                            obs.clear();
                            obs.extend(steps.iter().flat_map(|t| &t.obs[..inputs]));
                            values.clear();
                            values.extend_from_slice(critic.forward(&obs, steps.len(), &mut work));
                            values_s += tv.elapsed().as_secs_f64();
                        }
                        let mut times = profile::take_rollout(t.elapsed().as_secs_f64() - values_s);
                        times.add(Phase::Gae, values_s);
                        times
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("rollout thread"))
                .collect()
        });
        drop(slots);
        self.buffers.rollouts = rollouts;
        self.buffers.env_values = env_values;
        let wall = start.elapsed().as_secs_f64();
        // Every slot is there for the whole rollout: the part it did not work it waited.
        for slot in 0..threads {
            let times = busy.get(slot).copied().unwrap_or_default();
            self.profile.merge(&times);
            self.profile
                .add(Phase::BarrierWait, (wall - times.total()).max(0.0));
        }
    }

    /// Charges `seconds` of a one-thread phase on the main thread: the other slots idle.
    pub fn charge(&mut self, phase: Phase, seconds: f64) {
        self.profile.add(phase, seconds);
        let others = self.config.threads.max(1) - 1;
        self.profile.add(Phase::Idle, seconds * others as f64);
    }

    /// One PPO iteration.
    pub fn iterate(&mut self) -> Result<IterationStats, String> {
        let t0 = Instant::now();
        self.sync_samplers()?;
        self.charge(Phase::Other, t0.elapsed().as_secs_f64());
        self.rollout();
        let rollout_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let cfg = self.config.clone();
        let mut b = std::mem::take(&mut self.buffers);

        // The rollout as columns, the values (the rollout threads') beside them.
        let n: usize = b.rollouts.iter().map(Vec::len).sum();
        let inputs = self.net.inputs();
        let c = &mut b.columns;
        c.inputs = inputs;
        c.obs.clear();
        c.actions.clear();
        c.old_logp.clear();
        for t in b.rollouts.iter().flatten() {
            c.obs.extend_from_slice(&t.obs[..inputs]);
            c.actions.extend_from_slice(&t.action);
            c.old_logp.push(t.logp);
        }
        b.values.clear();
        b.values.extend(b.env_values.iter().flatten());
        let values = &b.values;

        // GAE per environment. Truncations and the rollout's end bootstrap with the value of
        // the last observation seen (an approximation of V(s_T)).
        c.advantages.clear();
        c.advantages.resize(n, 0.0);
        c.returns.clear();
        c.returns.resize(n, 0.0);
        let (adv, ret) = (&mut c.advantages, &mut c.returns);
        let mut offset = 0;
        for traj in &b.rollouts {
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
        for a in adv.iter_mut() {
            *a = (*a - mean) / std;
        }
        // The rows' raw observations, in the columns' order, then with `mirror` their images'
        // (which become rows too): the normaliser's statistics.
        b.raw.clear();
        b.raw.extend(b.rollouts.iter().flatten().map(|t| t.raw_obs));
        if cfg.mirror {
            b.raw.extend_from_within(..);
            for r in &mut b.raw[n..] {
                *r = mirror::observation(r);
            }
            symmetry::append_images(
                &mut b.columns,
                &b.raw[n..],
                &self.norm,
                &self.net.actor,
                &self.net.log_std,
                &mut b.work,
            );
        }
        let rows = b.columns.len();

        // Learning rate: linear decay to 30 % over 800 iterations, then held.
        let frac = 1.0 - (self.iteration as f64 / 800.0).min(1.0) * 0.7;
        self.actor_learner.opt.lr = cfg.lr * frac;
        self.critic_learner.opt.lr = cfg.critic_lr() * frac;

        // Every epoch's minibatch order, drawn up front (each epoch shuffles the last one's),
        // so the two networks can walk them apart.
        b.ids.clear();
        b.ids.extend(0..rows as u32);
        b.epoch_ids.resize_with(cfg.epochs, Vec::new);
        for ids in &mut b.epoch_ids[..cfg.epochs] {
            b.ids.shuffle(&mut self.rng);
            ids.clone_from(&b.ids);
        }
        let mb = rows / cfg.minibatches.max(1);
        self.charge(Phase::Gae, t1.elapsed().as_secs_f64());
        let settings = ActorSettings {
            clip: cfg.clip,
            entropy_coef: cfg.entropy_coef,
            max_grad_norm: cfg.max_grad_norm,
        };
        let train_actor = self.iteration >= cfg.critic_warmup;
        let side_by_side = cfg.threads >= 2 && train_actor;
        // The minibatches in order: each network's steps gather their own rows.
        let order = &b.epoch_ids[..cfg.epochs];
        let minibatches = move || {
            order
                .iter()
                .flat_map(move |ids| (0..cfg.minibatches).map(move |m| &ids[m * mb..(m + 1) * mb]))
        };
        let columns = &b.columns;
        let (actor, log_std, critic) = (
            &mut self.net.actor,
            &mut self.net.log_std,
            &mut self.net.critic,
        );
        let (actor_learner, critic_learner) = (&mut self.actor_learner, &mut self.critic_learner);
        let (actor_batch, critic_batch) = (&mut b.minibatch, &mut b.critic_minibatch);
        let mut actor_steps = move || {
            let t = Instant::now();
            for rows in minibatches() {
                actor_batch.gather(rows, columns);
                actor_learner.step(actor, log_std, actor_batch, settings);
            }
            t.elapsed().as_secs_f64()
        };
        let mut critic_steps = move || {
            let t = Instant::now();
            for rows in minibatches() {
                critic_batch.gather(rows, columns);
                critic_learner.step(critic, critic_batch, cfg.value_coef, cfg.max_grad_norm);
            }
            t.elapsed().as_secs_f64()
        };
        if side_by_side {
            // The two networks share nothing: each runs all its steps on its own thread.
            let t = Instant::now();
            let (actor_s, critic_s) = std::thread::scope(|scope| {
                let critic = scope.spawn(critic_steps);
                let a = actor_steps();
                (a, critic.join().expect("critic steps"))
            });
            let wall = t.elapsed().as_secs_f64();
            self.profile.add(Phase::ActorUpdate, actor_s);
            self.profile.add(Phase::CriticUpdate, critic_s);
            // The faster of the two waits for the slower; further slots wait throughout.
            let others = cfg.threads.max(2) - 2;
            self.profile.add(
                Phase::Idle,
                2.0 * wall - actor_s - critic_s + wall * others as f64,
            );
        } else {
            let actor_s = if train_actor { actor_steps() } else { 0.0 };
            let critic_s = critic_steps();
            self.charge(Phase::ActorUpdate, actor_s);
            self.charge(Phase::CriticUpdate, critic_s);
        }
        let t2 = Instant::now();
        // Normaliser statistics from this rollout, and its images with `mirror` (used from the
        // next rollout on).
        self.norm.update(&b.raw);

        self.env_steps += n as u64;
        self.iteration += 1;
        let mut episodes = Vec::new();
        for e in &mut self.envs {
            episodes.append(&mut e.finished);
        }
        let mean_reward = b.rollouts.iter().flatten().map(|t| t.reward).sum::<f32>() / n as f32;
        self.buffers = b;
        let ls = self.net.log_std;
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
            rebuilt_worlds: self.envs.iter().map(|e| e.rebuilt_worlds).sum(),
        })
    }
}
