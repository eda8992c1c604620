//! The vectorised training environment: N simulated Tinkers, each driven by the controller's
//! own tick (oscillator, observation, posture FSM, filter, targets, limits — the runtime code),
//! with the policy slot filled by a sampler that draws Gaussian actions around the current
//! actor and records what the PPO update needs.

use std::sync::{Arc, Mutex};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use tinker_controller::mlp::Mlp;
use tinker_controller::observation::OBS_DIM;
use tinker_controller::oscillator;
use tinker_controller::{Controller, Policy, TickConfig, TickInput};
use tinker_shared::NUM_JOINTS;
use tinker_sim::{SensorReadings, SimWorld, bridge};

use crate::net::RunningNorm;

/// What one step of one environment produced.
#[derive(Debug, Clone, Copy)]
pub struct Transition {
    /// Normalised observation the action was drawn for.
    pub obs: [f32; OBS_DIM],
    /// Raw (unnormalised) observation, for the normaliser's statistics.
    pub raw_obs: [f32; OBS_DIM],
    pub action: [f32; NUM_JOINTS],
    pub logp: f32,
    pub reward: f32,
    /// Episode ended by failure (value 0 after it).
    pub terminal: bool,
    /// Episode ended by its time limit (bootstrapped).
    pub truncated: bool,
}

/// The sampler behind the policy slot.
pub struct Sampler {
    pub mlp: Mlp,
    pub norm: RunningNorm,
    pub log_std: [f32; NUM_JOINTS],
    pub deterministic: bool,
    rng: ChaCha8Rng,
    pub last_obs: [f32; OBS_DIM],
    pub last_raw: [f32; OBS_DIM],
    pub last_action: [f32; NUM_JOINTS],
    pub last_logp: f32,
}

impl Sampler {
    pub fn new(mlp: Mlp, norm: RunningNorm, log_std: [f32; NUM_JOINTS], seed: u64) -> Self {
        Self {
            mlp,
            norm,
            log_std,
            deterministic: false,
            rng: ChaCha8Rng::seed_from_u64(seed),
            last_obs: [0.0; OBS_DIM],
            last_raw: [0.0; OBS_DIM],
            last_action: [0.0; NUM_JOINTS],
            last_logp: 0.0,
        }
    }
}

/// The policy the controller calls: draws from the sampler (a lock per tick: training only).
#[derive(Clone)]
pub struct SamplingPolicy(pub Arc<Mutex<Sampler>>);

impl Policy for SamplingPolicy {
    fn name(&self) -> &str {
        "ppo-sampler"
    }

    fn act(&mut self, observation: &[f32; OBS_DIM], action: &mut [f32; NUM_JOINTS]) {
        let mut s = self.0.lock().expect("sampler lock");
        let mut mean = [0.0f32; NUM_JOINTS];
        s.mlp.forward(observation, &mut mean);
        let mut logp = 0.0f32;
        let ln_2pi = (2.0 * std::f32::consts::PI).ln();
        for i in 0..NUM_JOINTS {
            let std = s.log_std[i].exp();
            let eps: f32 = if s.deterministic {
                0.0
            } else {
                StandardNormal.sample(&mut s.rng)
            };
            action[i] = mean[i] + std * eps;
            logp += -0.5 * eps * eps - s.log_std[i] - 0.5 * ln_2pi;
        }
        s.last_obs = s.norm.normalise(observation);
        s.last_raw = *observation;
        s.last_action = *action;
        s.last_logp = logp;
    }
}

/// A task: how episodes start, what is rewarded, when they end.
pub trait Task: Send {
    /// Puts the robot in its start state for a new episode.
    fn reset(&mut self, world: &mut SimWorld, rng: &mut ChaCha8Rng);
    /// Called before each physics step (e.g. assist forces, scheduled pushes).
    fn before_step(&mut self, world: &mut SimWorld, step: u32);
    /// Reward for the state after a step, given the filtered action; and whether it failed.
    fn reward(&mut self, r: &SensorReadings, u: &[f64; NUM_JOINTS]) -> (f32, bool);
    /// The tick configuration (oscillator modes) this task trains under.
    fn tick_config(&self) -> TickConfig;
}

/// One environment.
pub struct Env<T: Task> {
    pub world: SimWorld,
    pub task: T,
    controller: Controller,
    pub sampler: Arc<Mutex<Sampler>>,
    rng: ChaCha8Rng,
    pub step: u32,
    pub episode_len: u32,
    tick: u64,
    pub episode_return: f32,
    /// Returns of episodes finished since last asked.
    pub finished: Vec<f32>,
}

fn controller_for(config: TickConfig, sampler: &Arc<Mutex<Sampler>>) -> Controller {
    // Both slots hold the sampler and the blend window is 1 tick, so exactly one action is drawn
    // per tick whatever the posture does: the action recorded is the action applied.
    let config = TickConfig {
        blend_ticks: 1,
        ..config
    };
    Controller::new(
        config,
        Box::new(SamplingPolicy(Arc::clone(sampler))),
        Box::new(SamplingPolicy(Arc::clone(sampler))),
    )
}

impl<T: Task> Env<T> {
    pub fn new(
        mut world: SimWorld,
        mut task: T,
        sampler: Arc<Mutex<Sampler>>,
        episode_len: u32,
        seed: u64,
    ) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        task.reset(&mut world, &mut rng);
        let controller = controller_for(task.tick_config(), &sampler);
        Self {
            world,
            task,
            controller,
            sampler,
            rng,
            step: 0,
            episode_len,
            tick: 0,
            episode_return: 0.0,
            finished: Vec::new(),
        }
    }

    fn reset(&mut self) {
        self.task.reset(&mut self.world, &mut self.rng);
        self.controller = controller_for(self.task.tick_config(), &self.sampler);
        self.step = 0;
        self.tick = 0;
        self.episode_return = 0.0;
    }

    /// One control period: tick (the sampler draws the action), apply, physics, reward.
    pub fn step(&mut self) -> Transition {
        self.tick += 1;
        let now = self.tick * 10_000_000;
        let mut state = bridge::state_from_readings(self.world.readings(), self.tick, now);
        state.publish_time_ns = now;
        let cmd = self.controller.tick(&TickInput {
            state: Some(&state),
            now_ns: now,
            tick: self.tick,
            missed_ticks: 0,
        });
        if let Ok((mode, servo)) = bridge::servo_commands(&cmd) {
            let _ = self.world.set_commands(mode, &servo);
        }
        self.task.before_step(&mut self.world, self.step);
        self.world.step();
        self.step += 1;
        let (reward, failed) = self
            .task
            .reward(self.world.readings(), self.controller.filtered_action());
        let s = self.sampler.lock().expect("sampler lock");
        let t = Transition {
            obs: s.last_obs,
            raw_obs: s.last_raw,
            action: s.last_action,
            logp: s.last_logp,
            reward,
            terminal: failed,
            truncated: !failed && self.step >= self.episode_len,
        };
        drop(s);
        self.episode_return += reward;
        if t.terminal || t.truncated {
            self.finished.push(self.episode_return);
            self.reset();
        }
        t
    }

    /// The normalised observation the next step's action will be drawn for (for bootstrap
    /// values), computed without advancing anything.
    pub fn peek_obs(&self) -> [f32; OBS_DIM] {
        let s = self.sampler.lock().expect("sampler lock");
        s.last_obs
    }
}

/// The recovery oscillator mode, exposed for tasks.
pub fn recovery_config() -> TickConfig {
    TickConfig {
        standing_mode: oscillator::RECOVERY,
        fallen_mode: oscillator::RECOVERY,
        ..TickConfig::default()
    }
}
