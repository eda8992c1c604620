//! The vectorised training environment: N simulated Tinkers, each driven by the controller's
//! own tick (oscillator, observation, posture FSM, filter, targets, limits — the runtime code),
//! with the policy slot filled by a sampler that draws Gaussian actions around the current
//! actor and records what the PPO update needs.

use std::sync::{Arc, Mutex};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use tinker_controller::mlp::Mlp;
use tinker_controller::observation::{OBS_DIM, ObservationLayout};
use tinker_controller::oscillator;
use tinker_controller::plan::PlanConfig;
use tinker_controller::posture::is_fallen_raw;
use tinker_controller::walk_command::WalkCommand;
use tinker_controller::{Controller, Policy, TickConfig, TickInput, ZeroPolicy};
use tinker_shared::NUM_JOINTS;
use tinker_shared::messages::{JointCommand, WirePosture};
use tinker_sim::process::bridge;
use tinker_sim::{RobotModel, Scene, SimConfig, SimWorld};

use crate::net::RunningNorm;
use crate::profile::{self, Timed};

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
    /// Actions drawn so far: tells the environment on which ticks the policy acted.
    pub calls: u64,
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
            calls: 0,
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
        profile::timed(Timed::ActionSampling, || self.draw(observation, action));
    }

    fn layout(&self) -> ObservationLayout {
        self.0.lock().expect("sampler lock").mlp.layout()
    }
}

impl SamplingPolicy {
    fn draw(&mut self, observation: &[f32; OBS_DIM], action: &mut [f32; NUM_JOINTS]) {
        let mut s = self.0.lock().expect("sampler lock");
        let mut mean = [0.0f32; NUM_JOINTS];
        // The update's tanh, so the log-probabilities it recomputes are of the same means.
        s.mlp
            .forward_with(observation, &mut mean, crate::dense::fast_tanh);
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
        s.calls += 1;
    }
}

/// What happens before the policy under training is in charge, as the runtime would have it:
/// the robot stands on the zero-residual stand (the runtime's standing policy without BSKN), is
/// pushed, and the episode begins on the tick the posture FSM declares the fall — so the policy
/// learns to recover from the falls it will be handed, not to resist pushes it will never see.
#[derive(Debug, Clone, Copy)]
pub struct Prelude {
    /// Steps of standing before the push.
    pub push_step: u32,
    /// The push, N·s, world frame.
    pub impulse: [f64; 3],
    /// Give up waiting for the fall after this many steps (the episode then starts standing).
    pub max_steps: u32,
}

/// How a step left the episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Continue,
    /// Ended by failure (a fall, an own goal): terminal, value 0 after it.
    Failure,
    /// Ended by success (a goal): terminal.
    Success,
}

/// A task: how episodes start, what is rewarded, when they end.
pub trait Task: Send {
    /// Puts the robot in its start state for a new episode.
    fn reset(&mut self, world: &mut SimWorld, rng: &mut ChaCha8Rng);
    /// A prelude to play after `reset` (none by default).
    fn prelude(&self) -> Option<Prelude> {
        None
    }
    /// Called before each physics step (e.g. assist forces, scheduled pushes).
    fn before_step(&mut self, world: &mut SimWorld, step: u32);
    /// Reward for the world after a step (robot 0 learns), given the filtered action; and
    /// whether the step ended the episode.
    fn reward(&mut self, world: &SimWorld, u: &[f64; NUM_JOINTS]) -> (f32, Outcome);
    /// The tick configuration (oscillator modes) this task trains under.
    fn tick_config(&self) -> TickConfig;
    /// The planned approach the tick shows the policy (none by default: see [`as_trained`]).
    fn plan(&self) -> Option<PlanConfig> {
        None
    }
    /// The runtime's hand-over: the policy under training fills the fallen slot only; the
    /// standing slot is the zero-residual stand, with the runtime's blend. Otherwise the policy
    /// fills both slots and the blend is one tick.
    fn fallen_slot_only(&self) -> bool {
        false
    }
    /// With [`Task::fallen_slot_only`]: a frozen policy for the standing slot instead of the
    /// zero-residual stand (the BSKN the matches hand the robot to). None: the zero stand.
    fn frozen_standing_policy(&self) -> Option<Box<dyn Policy>> {
        None
    }
    /// The runtime's hand-over the other way: a frozen policy in the fallen slot (the FRN), the
    /// policy under training in the standing slot, with the runtime's blend — so the policy is
    /// handed the robot the FRN got up, as in a match. None: the policy fills both slots.
    fn frozen_fallen_policy(&self) -> Option<Box<dyn Policy>> {
        None
    }
    /// Success: the episode ends (terminal) once the posture FSM has said standing this many
    /// ticks in a row.
    fn success_hold_ticks(&self) -> Option<u32> {
        None
    }
    /// The walk command a commanded network is given this tick, in place of the law's
    /// (`tinker_controller::walk_command`; none by default: the tick's own, of its plan).
    fn walk_command(&mut self, _world: &SimWorld) -> Option<WalkCommand> {
        None
    }
    /// Called when an episode ends, before the next reset.
    fn episode_end(&mut self, _success: bool) {}
}

/// How an environment builds its world: once at the start, again if it ever stalls.
pub type WorldBuilder = Box<dyn FnMut() -> SimWorld + Send>;

/// Whole episodes in a row without one action of the policy after which the environment
/// gives its world up and builds a fresh one (see [`Env::rebuilt_worlds`]). Far above what the
/// tasks do: a get-up start the frozen FRN never finishes is one such episode.
pub const STALL_EPISODES: u32 = 4;

/// A [`WorldBuilder`] for `scene` (the model and configuration copied in). The model was
/// validated when it was loaded and the scene is the trainer's own, so a failure here is a
/// broken invariant, not bad input.
pub fn scene_builder(
    model: &RobotModel,
    config: &SimConfig,
    scene: Scene,
) -> impl FnMut() -> SimWorld + Send + use<> {
    let (model, config) = (model.clone(), config.clone());
    move || SimWorld::build(&model, &config, &scene).expect("world builds from a validated model")
}

/// One environment.
pub struct Env<T: Task> {
    pub world: SimWorld,
    build_world: WorldBuilder,
    /// Ticks in a row without an action of the policy.
    idle_ticks: u32,
    /// Episodes ended in those ticks.
    idle_episodes: u32,
    /// Worlds given up because `STALL_EPISODES` episodes passed without an action: a world
    /// the physics or the tick can no longer run (each is also reported on stderr).
    pub rebuilt_worlds: u64,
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
    /// Length (ticks) and success of the episodes finished, in order (evaluation reads it).
    pub outcomes: Vec<(u32, bool)>,
    /// The transition of the policy's last action, collecting reward until its next one.
    pending: Option<Transition>,
    /// Finished transitions not yet handed out.
    ready: std::collections::VecDeque<Transition>,
    /// Consecutive ticks the FSM has said standing.
    standing_streak: u32,
}

fn controller_for<T: Task>(task: &T, sampler: &Arc<Mutex<Sampler>>) -> Controller {
    let policy = || Box::new(SamplingPolicy(Arc::clone(sampler)));
    let config = TickConfig {
        plan: task.plan(),
        ..as_trained(task.tick_config())
    };
    if task.fallen_slot_only() {
        let standing = task
            .frozen_standing_policy()
            .unwrap_or_else(|| Box::new(ZeroPolicy));
        return Controller::new(config, standing, policy());
    }
    if let Some(frn) = task.frozen_fallen_policy() {
        return Controller::new(config, policy(), frn);
    }
    // Both slots hold the sampler and the blend window is 1 tick, so exactly one action is drawn
    // per tick whatever the posture does: the action recorded is the action applied.
    let config = TickConfig {
        blend_ticks: 1,
        ..config
    };
    Controller::new(config, policy(), policy())
}

/// A tick as training runs it: without the get-up retry (`tinker_controller::retry`), which
/// overrides the FRN's action — PPO must record the action applied, and the shipped policies,
/// frozen ones included, were trained without it — and without the planned approach
/// (`tinker_controller::plan`): the BSKN's reward pays for reaching the real ball, so it is
/// trained seeing the real ball, as the shipped one was.
pub fn as_trained(config: TickConfig) -> TickConfig {
    TickConfig {
        getup_retry: None,
        plan: None,
        ..config
    }
}

impl<T: Task> Env<T> {
    /// An environment on the world `build_world` makes (called again for a fresh world if
    /// the environment stalls).
    pub fn new(
        mut build_world: impl FnMut() -> SimWorld + Send + 'static,
        mut task: T,
        sampler: Arc<Mutex<Sampler>>,
        episode_len: u32,
        seed: u64,
    ) -> Self {
        let mut world = build_world();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        task.reset(&mut world, &mut rng);
        if let Some(p) = task.prelude() {
            play_prelude(&mut world, p);
        }
        let controller = controller_for(&task, &sampler);
        Self {
            world,
            build_world: Box::new(build_world),
            idle_ticks: 0,
            idle_episodes: 0,
            rebuilt_worlds: 0,
            task,
            controller,
            sampler,
            rng,
            step: 0,
            episode_len,
            tick: 0,
            episode_return: 0.0,
            finished: Vec::new(),
            outcomes: Vec::new(),
            pending: None,
            ready: std::collections::VecDeque::new(),
            standing_streak: 0,
        }
    }

    fn reset(&mut self) {
        self.task.reset(&mut self.world, &mut self.rng);
        if let Some(p) = self.task.prelude() {
            play_prelude(&mut self.world, p);
        }
        self.controller = controller_for(&self.task, &self.sampler);
        self.step = 0;
        self.tick = 0;
        self.episode_return = 0.0;
        self.pending = None;
        self.standing_streak = 0;
    }

    /// The next transition: one action of the policy and the reward until its next action.
    /// When the policy fills both slots that is one control period; with the runtime's
    /// hand-over, the ticks the zero stand holds the robot add their reward to the policy's last
    /// action (it handed over the state they start from).
    ///
    /// Episodes that end before the policy acts hand out nothing; if `STALL_EPISODES` of them
    /// pass in a row, the world is built afresh (counted in `rebuilt_worlds`), so one broken
    /// world cannot hold its rollout thread for ever.
    pub fn step(&mut self) -> Transition {
        loop {
            if let Some(t) = self.ready.pop_front() {
                return t;
            }
            if self.idle_ticks >= STALL_EPISODES.saturating_mul(self.episode_len) {
                self.rebuild_world();
            }
            self.advance();
        }
    }

    /// Replaces a stalled world with a fresh one and starts a new episode on it. Nothing is
    /// pending: every episode of the stall ended, and each hands its last transition out.
    fn rebuild_world(&mut self) {
        let r = self.world.readings();
        let finite = bridge::state_from_readings(r, 0, 0)
            .floats()
            .all(f64::is_finite);
        let stats = self.controller.stats();
        eprintln!(
            "environment stalled: {} ticks without an action, {} episodes ended in them; \
             world {}, base height {:.3} m; this episode's tick {}, posture {:?}, rejected \
             states {:?}; building the world afresh",
            self.idle_ticks,
            self.idle_episodes,
            if finite { "finite" } else { "not finite" },
            r.truth.base_position[2],
            stats.ticks,
            self.controller.posture(),
            stats.rejected,
        );
        self.world = (self.build_world)();
        self.rebuilt_worlds += 1;
        self.idle_ticks = 0;
        self.idle_episodes = 0;
        self.reset();
    }

    /// One control period: tick, apply, physics, reward; transitions into `ready`.
    fn advance(&mut self) {
        let calls = self.sampler.lock().expect("sampler lock").calls;
        self.tick += 1;
        if let Some(command) = self.task.walk_command(&self.world) {
            self.controller.set_walk_command(Some(command));
        }
        let cmd = control(&mut self.controller, &mut self.world, self.tick);
        self.task.before_step(&mut self.world, self.step);
        step_world(&mut self.world);
        self.step += 1;
        let (reward, outcome) = self
            .task
            .reward(&self.world, self.controller.filtered_action());
        self.episode_return += reward;
        let s = self.sampler.lock().expect("sampler lock");
        if s.calls > calls {
            self.idle_ticks = 0;
            self.idle_episodes = 0;
            if let Some(done) = self.pending.take() {
                self.ready.push_back(done);
            }
            self.pending = Some(Transition {
                obs: s.last_obs,
                raw_obs: s.last_raw,
                action: s.last_action,
                logp: s.last_logp,
                reward,
                terminal: false,
                truncated: false,
            });
        } else {
            self.idle_ticks += 1;
            if let Some(p) = self.pending.as_mut() {
                p.reward += reward;
            }
        }
        drop(s);
        self.standing_streak = if cmd.posture == WirePosture::Standing as u32 {
            self.standing_streak + 1
        } else {
            0
        };
        let failed = outcome == Outcome::Failure;
        let success = outcome == Outcome::Success
            || self
                .task
                .success_hold_ticks()
                .is_some_and(|n| self.standing_streak >= n);
        if failed || success || self.step >= self.episode_len {
            if let Some(mut last) = self.pending.take() {
                last.terminal = failed || success;
                last.truncated = !last.terminal;
                self.ready.push_back(last);
            }
            self.finished.push(self.episode_return);
            self.outcomes.push((self.step, success));
            self.task.episode_end(success);
            self.idle_episodes += 1;
            self.reset();
        }
    }
}

/// One control period as the runtime runs it: the state (stamped `tick` periods in, fresh), the
/// controller's tick, the commands applied to the servos. The physics step is the caller's.
pub fn control(controller: &mut Controller, world: &mut SimWorld, tick: u64) -> JointCommand {
    control_robot(controller, world, 0, tick)
}

/// [`control`] for robot `index` of the scene (an opponent's controller, say).
pub fn control_robot(
    controller: &mut Controller,
    world: &mut SimWorld,
    index: usize,
    tick: u64,
) -> JointCommand {
    control_traced(controller, world, index, tick, |_, _| {})
}

/// [`control_robot`], showing `trace` the tick's input and command (a recorder, say).
pub fn control_traced(
    controller: &mut Controller,
    world: &mut SimWorld,
    index: usize,
    tick: u64,
    mut trace: impl FnMut(&TickInput<'_>, &JointCommand),
) -> JointCommand {
    profile::timed(Timed::Tick, || {
        let now = tick * 10_000_000;
        let mut state = bridge::state_from_readings(world.robot(index).readings(), tick, now);
        state.publish_time_ns = now;
        let input = TickInput {
            state: Some(&state),
            now_ns: now,
            tick,
            missed_ticks: 0,
        };
        let cmd = controller.tick(&input);
        trace(&input, &cmd);
        if let Ok((mode, servo)) = bridge::servo_commands(&cmd) {
            let _ = world.robot_mut(index).set_commands(mode, &servo);
        }
        cmd
    })
}

/// One physics step of `world`, timed and counted for the trainer's profile (every robot).
pub fn step_world(world: &mut SimWorld) {
    profile::timed(Timed::Physics, || world.step());
    profile::count_robot_steps(world.robot_count());
}

/// Plays a prelude on the runtime's default tick (zero-residual stand, FSM, limits) until the
/// robot has fallen past the posture test. Nothing of it is recorded: it is the world the episode starts from.
pub fn play_prelude(world: &mut SimWorld, p: Prelude) {
    let mut controller = Controller::new(
        TickConfig::default(),
        Box::new(ZeroPolicy),
        Box::new(ZeroPolicy),
    );
    world.set_sustained_force([0.0; 3]);
    for step in 0..p.max_steps {
        // Stop on the first raw-fallen state: the episode's fresh controller then debounces
        // the same three ticks the runtime's would.
        let r = world.readings();
        if step > p.push_step && is_fallen_raw(r.imu.orientation, r.truth.base_position[2]) {
            return;
        }
        control(&mut controller, world, step as u64 + 1);
        if step == p.push_step {
            world.push(p.impulse);
        }
        step_world(world);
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
