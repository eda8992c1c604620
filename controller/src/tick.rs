//! The controller tick: one pure step over (state, clock, internal state) → command.
//!
//! Order, as in the paper's method (docs/sources.md §3): check the newest state; posture (debounced); oscillator phase from the
//! tick index; observation; policy (the FRN kept on for a settle after a get-up, both during a
//! switch, blended; the FRN's action held at zero while a get-up is retried, `retry`); low-pass
//! the action;
//! targets θ = d_h·u_f + d_0 + k·u, clamped to the limits and rate-limited; the command.
//! No I/O, no clock reads, no allocation after construction, no panics on any input: the same
//! code runs against the simulator, the real robot and unit tests.

use tinker_shared::messages::{WirePolicy, WirePosture, WireServoMode};
use tinker_shared::{JOINTS, JointCommand, LAYOUT_VERSION, NUM_JOINTS, RobotState};

use crate::observation::{self, OBS_DIM, ObservationLayout};
use crate::oscillator::{self, OscillatorMode};
use crate::plan::{self, PlanConfig};
use crate::policy::Policy;
use crate::posture::{Posture, PostureFsm, RiseRule};
use crate::retry::GetUpRetry;
use crate::safety::{self, Rejection, RejectionCounts};
use crate::walk_command::{CommandLaw, WalkCommand};

/// The settle after a get-up, ticks (0.3 s): what the shipped FRN was trained with; it then
/// hands the walking network a robot held upright, and knock-downs are up to stay ~0.3 s
/// sooner on the mean (docs/experiments.md "A get-up with a stand of its own"). An FRN trained
/// to hand over at once (0, every FRN before 2026-12-22) throws a robot it keeps over again,
/// so the settle and the FRN go together ("The FRN kept on after the rise line").
pub const SETTLE_TICKS: u32 = 30;
/// The longest settle an option takes, ticks (1 s: the hold a get-up is judged by).
pub const MAX_SETTLE_TICKS: u32 = 100;
/// The action low-pass α, u ← α·u + (1 − α)·a: the paper's environment's (docs/sources.md §2),
/// a time constant of ~95 ms at 100 Hz, what the walking network was trained with.
pub const ACTION_FILTER: f64 = 0.9;
/// The low-pass α on the FRN's ticks: what the shipped FRN was trained with (a ~45 ms time
/// constant; docs/experiments.md "The get-up's own action filter"). The FRNs before it,
/// `assets/policies/previous/`, were trained with [`ACTION_FILTER`].
pub const GETUP_ACTION_FILTER: f64 = 0.8;

/// The damping on the FRN's ticks, every joint, N·m·s/rad: what the shipped FRN was trained
/// with (the walk's).
pub const GETUP_KD: f64 = 3.0;
/// The largest get-up damping an option takes, N·m·s/rad.
pub const MAX_GETUP_KD: f64 = 10.0;

/// The get-up's damping of a recording made before [`TickConfig::getup_kd`] existed: the
/// walk's on every joint.
fn legacy_getup_kd() -> [f64; 5] {
    [GETUP_KD; 5]
}

/// The get-up's filter of a recording made before [`TickConfig::getup_action_filter`] existed:
/// one α for both policies, the paper's.
fn legacy_getup_action_filter() -> f64 {
    ACTION_FILTER
}

/// Whether α is a low-pass the tick can run: finite, in [0, 1) (1 would hold u forever).
pub fn valid_action_filter(alpha: f64) -> bool {
    (0.0..1.0).contains(&alpha)
}

/// Tunable figures of the tick (serialisable: a recording's header carries them, so a replay
/// rebuilds the very tick that ran).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TickConfig {
    /// Control period, ns (10 ms = 100 Hz).
    pub period_ns: u64,
    /// Oscillator half-cycle T1, ticks.
    pub t1: u32,
    /// Oscillator mode while standing (`oscillator::STAND` or `oscillator::WALK`).
    pub standing_mode: OscillatorMode,
    /// Oscillator mode while fallen.
    pub fallen_mode: OscillatorMode,
    /// Policy switch interpolation window, ticks.
    pub blend_ticks: u32,
    /// After a get-up (the rise rule met), the FRN keeps the robot this many ticks before the
    /// switch to the BSKN, the posture already standing: the get-up's own last stage
    /// ([`SETTLE_TICKS`]; 0: the switch at once, what every recording made before this field
    /// existed ran with).
    #[serde(default)]
    pub settle_ticks: u32,
    /// Stiffness per joint kind, N·m/rad.
    pub kp: [f64; 5],
    /// Damping per joint kind, N·m·s/rad.
    pub kd: [f64; 5],
    /// The damping per joint kind on the FRN's ticks (the posture fallen, or the settle after
    /// a get-up), N·m·s/rad: the get-up's own, which the FRN is trained with ([`GETUP_KD`]).
    #[serde(default = "legacy_getup_kd")]
    pub getup_kd: [f64; 5],
    /// Largest target change per tick, as a speed, rad/s.
    pub max_target_rate: f64,
    /// States older than this are stale, ns (2 periods).
    pub max_state_age_ns: u64,
    /// Consecutive bad ticks before commanding `Damping`.
    pub bad_ticks_to_damping: u32,
    /// Action low-pass on the walking network's ticks: u ← α·u + (1 − α)·a.
    pub action_filter: f64,
    /// The same on the FRN's ticks (the posture fallen, or the settle after a get-up): a
    /// get-up's own, which the FRN is trained with ([`GETUP_ACTION_FILTER`]).
    #[serde(default = "legacy_getup_action_filter")]
    pub getup_action_filter: f64,
    /// When fallen counts as up again (`posture::RISE_TILT_DEG`; a recording made before this
    /// field existed ran with the paper's rule alone).
    #[serde(default = "RiseRule::paper")]
    pub rise: RiseRule,
    /// When a get-up that has not come is retried (`retry`; `None`: the paper's FRN alone,
    /// what training and every recording made before this field existed ran with).
    #[serde(default)]
    pub getup_retry: Option<GetUpRetry>,
    /// The planned approach shown to the BSKN in place of the ball (`plan`; `None`: the BSKN
    /// sees the ball itself, what every recording made before this field existed ran with).
    #[serde(default)]
    pub plan: Option<PlanConfig>,
    /// How a commanded walking network's command is made of the plan (`walk_command`; what
    /// every recording made before this field existed had no use for).
    #[serde(default)]
    pub walk: CommandLaw,
}

impl Default for TickConfig {
    fn default() -> Self {
        Self {
            period_ns: 10_000_000,
            t1: 30,
            standing_mode: oscillator::STAND,
            fallen_mode: oscillator::RECOVERY,
            blend_ticks: 20,
            settle_ticks: SETTLE_TICKS,
            kp: [100.0; 5],
            kd: [3.0; 5],
            getup_kd: [GETUP_KD; 5],
            max_target_rate: 20.0,
            max_state_age_ns: 20_000_000,
            bad_ticks_to_damping: 3,
            action_filter: ACTION_FILTER,
            getup_action_filter: GETUP_ACTION_FILTER,
            rise: RiseRule::default(),
            getup_retry: Some(GetUpRetry::default()),
            plan: Some(PlanConfig::default()),
            walk: CommandLaw::default(),
        }
    }
}

impl TickConfig {
    /// The control period, s.
    pub fn period_s(&self) -> f64 {
        self.period_ns as f64 * 1e-9
    }

    /// The tick with a BSKN in the standing slot: the walk oscillator (d_h = 40°) while
    /// standing, recovery while fallen. Without a BSKN the default stands still instead (the
    /// walk oscillator alone falls within a second).
    pub fn walking() -> Self {
        Self {
            standing_mode: oscillator::WALK,
            ..Self::default()
        }
    }
}

/// What the tick sees of the outside world.
#[derive(Debug, Clone, Copy)]
pub struct TickInput<'a> {
    /// The newest state available, if any (may be the same sample as last tick).
    pub state: Option<&'a RobotState>,
    /// CLOCK_MONOTONIC now, ns (injected: the real clock, or a lockstep clock).
    pub now_ns: u64,
    /// Tick index k (deadline t0 + k·period); the gait phase comes from it.
    pub tick: u64,
    /// Ticks skipped so far by the clock (for telemetry).
    pub missed_ticks: u64,
}

/// Counters the tick keeps; nothing is dropped silently.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TickStats {
    pub ticks: u64,
    pub rejected: RejectionCounts,
    /// Ticks that reused the previous (still fresh) sample because no new one had arrived.
    pub reused_states: u64,
    /// Ticks that commanded `Damping` because of bad input.
    pub damping_ticks: u64,
    pub posture_switches: u64,
    /// Non-finite policy outputs replaced by 0.
    pub nonfinite_actions: u64,
    /// Targets the rate limiter had to slow.
    pub rate_limited: u64,
    /// Get-ups retried (`TickConfig::getup_retry`).
    pub getup_retries: u64,
}

/// A policy switch in progress (the outgoing policy is the one not in charge).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Switch {
    elapsed: u32,
}

/// The controller's internal state.
pub struct Controller {
    config: TickConfig,
    bskn: Box<dyn Policy>,
    /// What the BSKN reads (fixed for a policy: asked once, not every tick).
    bskn_layout: ObservationLayout,
    frn: Box<dyn Policy>,
    nominal: [f64; NUM_JOINTS],
    kp: [f64; NUM_JOINTS],
    kd: [f64; NUM_JOINTS],
    getup_kd: [f64; NUM_JOINTS],
    fsm: PostureFsm,
    switch: Option<Switch>,
    u: [f64; NUM_JOINTS],
    last_targets: Option<[f64; NUM_JOINTS]>,
    last_state: Option<RobotState>,
    last_plan: Option<plan::Plan>,
    /// The walk command of the last tick a commanded network read one.
    last_command: Option<WalkCommand>,
    /// A command given from outside in place of the law's (a trainer's; `None` in the runtime).
    command_override: Option<WalkCommand>,
    last_seq: u64,
    last_session: Option<u32>,
    bad_streak: u32,
    degraded: bool,
    command_seq: u64,
    session: u32,
    stats: TickStats,
    obs_full: [f32; OBS_DIM],
    obs_proprio: [f32; OBS_DIM],
    act_a: [f32; NUM_JOINTS],
    act_b: [f32; NUM_JOINTS],
    /// Ticks since the posture turned fallen (0 while standing).
    fallen_ticks: u32,
    /// Ticks of the settle left (`TickConfig::settle_ticks`; 0: none under way).
    settle_left: u32,
}

impl Controller {
    /// A controller with the two policy slots filled. Starts degraded (no data yet): it commands
    /// `Damping` until the first good state.
    pub fn new(config: TickConfig, bskn: Box<dyn Policy>, frn: Box<dyn Policy>) -> Self {
        let kp = tinker_shared::joints::per_joint(config.kp);
        let kd = tinker_shared::joints::per_joint(config.kd);
        let getup_kd = tinker_shared::joints::per_joint(config.getup_kd);
        Self {
            config,
            bskn_layout: bskn.layout(),
            bskn,
            frn,
            nominal: tinker_shared::joints::nominal_pose(),
            kp,
            kd,
            getup_kd,
            fsm: PostureFsm::new(Posture::Standing),
            switch: None,
            u: [0.0; NUM_JOINTS],
            last_targets: None,
            last_state: None,
            last_plan: None,
            last_command: None,
            command_override: None,
            last_seq: 0,
            last_session: None,
            bad_streak: 0,
            degraded: true,
            command_seq: 0,
            session: 0,
            stats: TickStats::default(),
            obs_full: [0.0; OBS_DIM],
            obs_proprio: [0.0; OBS_DIM],
            act_a: [0.0; NUM_JOINTS],
            act_b: [0.0; NUM_JOINTS],
            fallen_ticks: 0,
            settle_left: 0,
        }
    }

    /// Sets the session id every command carries (random per process start, so the robot
    /// accepts a restarted controller's seq starting again at 1).
    pub fn set_session(&mut self, session: u32) {
        self.session = session;
    }

    /// The low-passed action u the targets are built from (what R_act penalises in training).
    pub fn filtered_action(&self) -> &[f64; NUM_JOINTS] {
        &self.u
    }

    pub fn stats(&self) -> &TickStats {
        &self.stats
    }

    pub fn posture(&self) -> Posture {
        self.fsm.state()
    }

    pub fn config(&self) -> &TickConfig {
        &self.config
    }

    /// The observation the BSKN slot reads.
    pub fn observation_layout(&self) -> ObservationLayout {
        self.bskn_layout
    }

    fn policy_for(posture: Posture) -> WirePolicy {
        match posture {
            Posture::Standing => WirePolicy::Bskn,
            Posture::Fallen => WirePolicy::Frn,
        }
    }

    /// The policy in charge: the posture's, or the FRN during a settle.
    fn acting(&self) -> WirePolicy {
        if self.settle_left > 0 {
            WirePolicy::Frn
        } else {
            Self::policy_for(self.fsm.state())
        }
    }

    /// Runs one tick.
    pub fn tick(&mut self, input: &TickInput) -> JointCommand {
        self.stats.ticks += 1;
        let state = match self.accept(input) {
            Ok(s) => s,
            Err(r) => {
                self.stats.rejected.count(r);
                self.bad_streak = self.bad_streak.saturating_add(1);
                if self.bad_streak >= self.config.bad_ticks_to_damping {
                    self.degraded = true;
                }
                return self.fallback_command(input);
            }
        };
        self.bad_streak = 0;
        if self.degraded {
            self.resume_from(&state);
        }

        // Posture.
        let raw_fallen = self.raw_fallen(&state);
        let before = self.acting();
        if self.fsm.update(raw_fallen) {
            self.stats.posture_switches += 1;
            self.settle_left = match self.fsm.state() {
                Posture::Standing => self.config.settle_ticks,
                Posture::Fallen => 0,
            };
        } else {
            self.settle_left = self.settle_left.saturating_sub(1);
        }
        // A switch whenever the policy in charge changes: at a posture switch, or when a settle
        // ends (a re-fall during one finds the FRN in charge already).
        let active = self.acting();
        if active != before {
            self.switch = Some(Switch { elapsed: 0 });
            match active {
                WirePolicy::Bskn => self.bskn.reset(),
                WirePolicy::Frn => self.frn.reset(),
            }
        }
        self.fallen_ticks = match self.fsm.state() {
            Posture::Fallen => self.fallen_ticks.saturating_add(1),
            Posture::Standing => 0,
        };

        // Phase, observation, policies.
        let phase = oscillator::phase(input.tick, self.config.t1);
        let beta = match &mut self.switch {
            Some(sw) => {
                sw.elapsed += 1;
                let w = self.config.blend_ticks.max(1);
                let b = (sw.elapsed as f64 / w as f64).min(1.0);
                if sw.elapsed >= w {
                    self.switch = None;
                }
                b
            }
            None => 1.0,
        };
        let blending = beta < 1.0;
        let need_bskn = active == WirePolicy::Bskn || blending;
        let need_frn = active == WirePolicy::Frn || blending;
        self.last_plan = None;
        self.last_command = None;
        if need_bskn {
            self.last_plan = self.plan_of(&state);
            let (shown, block) = match self.bskn_layout {
                ObservationLayout::Base => (planned_view(&state, self.last_plan.as_ref()), None),
                ObservationLayout::Planned => (state, self.last_plan.as_ref()),
                // The command takes the place of everything outside the robot.
                ObservationLayout::Commanded => (state, None),
            };
            let commanded = self.bskn_layout == ObservationLayout::Commanded;
            observation::build(
                &shown,
                &self.nominal,
                &self.u,
                phase.encoding,
                block,
                commanded,
                &mut self.obs_full,
            );
            if commanded {
                let command = self.walk_command(&state);
                observation::put_command(&command, &mut self.obs_full);
                self.last_command = Some(command);
            }
        }
        if need_frn {
            observation::build(
                &state,
                &self.nominal,
                &self.u,
                phase.encoding,
                None,
                true,
                &mut self.obs_proprio,
            );
        }
        // act_a = incoming (active) policy, act_b = outgoing while blending.
        let (incoming, outgoing) = match active {
            WirePolicy::Bskn => (&mut self.bskn, &mut self.frn),
            WirePolicy::Frn => (&mut self.frn, &mut self.bskn),
        };
        let (obs_in, obs_out) = match active {
            WirePolicy::Bskn => (&self.obs_full, &self.obs_proprio),
            WirePolicy::Frn => (&self.obs_proprio, &self.obs_full),
        };
        incoming.act(obs_in, &mut self.act_a);
        if active == WirePolicy::Frn
            && let Some(retry) = &self.config.getup_retry
            && retry.relaxing(self.fallen_ticks)
        {
            self.stats.getup_retries += retry.starts(self.fallen_ticks) as u64;
            self.act_a = [0.0; NUM_JOINTS];
        }
        if blending {
            outgoing.act(obs_out, &mut self.act_b);
        }
        let alpha = match active {
            WirePolicy::Bskn => self.config.action_filter,
            WirePolicy::Frn => self.config.getup_action_filter,
        };
        for i in 0..NUM_JOINTS {
            let mut a = sanitize(self.act_a[i], &mut self.stats.nonfinite_actions);
            if blending {
                let b = sanitize(self.act_b[i], &mut self.stats.nonfinite_actions);
                a = (1.0 - beta) * b + beta * a;
            }
            self.u[i] = alpha * self.u[i] + (1.0 - alpha) * a;
        }

        // Targets.
        let (mode_in, mode_out) = match active {
            WirePolicy::Bskn => (self.config.standing_mode, self.config.fallen_mode),
            WirePolicy::Frn => (self.config.fallen_mode, self.config.standing_mode),
        };
        let mode = if blending {
            oscillator::blend_modes(&mode_out, &mode_in, beta)
        } else {
            mode_in
        };
        let raw = oscillator::targets(&mode, &phase, &self.u);
        let targets = self.limit_targets(&raw, &state.joint_q);

        // Damping: the active policy's, blended as the modes are.
        let (kd_in, kd_out) = match active {
            WirePolicy::Bskn => (&self.kd, &self.getup_kd),
            WirePolicy::Frn => (&self.getup_kd, &self.kd),
        };
        let mut kd = [0.0; NUM_JOINTS];
        for (k, (i, o)) in kd.iter_mut().zip(kd_in.iter().zip(kd_out)) {
            *k = if blending { o + (i - o) * beta } else { *i };
        }

        let mut cmd = self.base_command(input, &state, WireServoMode::Active);
        cmd.q_target = targets;
        cmd.kp = self.kp;
        cmd.kd = kd;
        cmd.posture = match self.fsm.state() {
            Posture::Standing => WirePosture::Standing as u32,
            Posture::Fallen => WirePosture::Fallen as u32,
        };
        cmd.active_policy = active as u32;
        cmd.blend = beta;
        cmd
    }

    /// The newest usable state, or why there is none.
    fn accept(&mut self, input: &TickInput) -> Result<RobotState, Rejection> {
        let max_age = self.config.max_state_age_ns;
        match input.state {
            Some(s) if s.seq != self.last_seq || self.last_state.is_none() => {
                if self.last_session == Some(s.session) && s.seq < self.last_seq {
                    return Err(Rejection::SeqRewind);
                }
                safety::check_state(s, input.now_ns, max_age)?;
                self.last_seq = s.seq;
                self.last_session = Some(s.session);
                self.last_state = Some(*s);
                Ok(*s)
            }
            _ => match &self.last_state {
                // No new sample: the previous one is fine while it is fresh.
                Some(prev) => {
                    safety::check_state(prev, input.now_ns, max_age)?;
                    self.stats.reused_states += 1;
                    Ok(*prev)
                }
                None => Err(Rejection::Missing),
            },
        }
    }

    /// This tick's plan: with the plan on and the ball seen.
    fn plan_of(&self, state: &RobotState) -> Option<plan::Plan> {
        let cfg = self.config.plan.as_ref()?;
        plan::Scene::of_state(state).map(|scene| plan::plan(&scene, cfg))
    }

    /// This tick's walk command for a commanded network: the trainer's if it gave one, else the
    /// law's of this tick's plan (standing still without one: the ball not seen, the plan off).
    fn walk_command(&self, state: &RobotState) -> WalkCommand {
        let law = &self.config.walk;
        match (self.command_override, &self.last_plan) {
            (Some(c), _) => law.range.clamp(c),
            (None, Some(p)) => law.command(p, state.ball_position),
            (None, None) => WalkCommand::default(),
        }
    }

    /// Gives the walk command a commanded network reads from the next tick on, in place of the
    /// law's (`None`: the law's again). For a trainer, which draws commands to learn to follow;
    /// the command is clamped into the law's range.
    pub fn set_walk_command(&mut self, command: Option<WalkCommand>) {
        self.command_override = command;
    }

    /// The walk command of the last tick, if a commanded network read one.
    pub fn last_walk_command(&self) -> Option<WalkCommand> {
        self.last_command
    }

    /// The plan of the last tick, if that tick built the BSKN's observation with one (the plan
    /// on, the ball seen).
    pub fn last_plan(&self) -> Option<plan::Plan> {
        self.last_plan
    }

    /// The raw posture test for `state` from the posture held now: the fall rule while
    /// standing, the rise rule while fallen.
    fn raw_fallen(&self, state: &RobotState) -> bool {
        self.config
            .rise
            .raw_fallen(self.fsm.state(), state.imu_orientation, state.base_height)
    }

    /// After an outage: filters and the posture restart from the measured state (judged from
    /// the posture held before it, so a robot fallen before stays fallen until it meets the
    /// rise rule).
    fn resume_from(&mut self, state: &RobotState) {
        let raw = self.raw_fallen(state);
        self.fsm.reset(if raw {
            Posture::Fallen
        } else {
            Posture::Standing
        });
        self.switch = None;
        self.settle_left = 0;
        self.u = [0.0; NUM_JOINTS];
        let mut q = state.joint_q;
        for (qi, j) in q.iter_mut().zip(JOINTS.iter()) {
            *qi = j.clamp(*qi);
        }
        self.last_targets = Some(q);
        self.degraded = false;
    }

    /// Clamp to the limits, then to the per-tick rate limit from the previous targets.
    fn limit_targets(
        &mut self,
        raw: &[f64; NUM_JOINTS],
        measured: &[f64; NUM_JOINTS],
    ) -> [f64; NUM_JOINTS] {
        let step = self.config.max_target_rate * self.config.period_s();
        let previous = self.last_targets.unwrap_or(*measured);
        let mut out = [0.0; NUM_JOINTS];
        for (i, j) in JOINTS.iter().enumerate() {
            let t = j.clamp(raw[i]);
            let p = j.clamp(previous[i]);
            let limited = t.clamp(p - step, p + step);
            if limited != t {
                self.stats.rate_limited += 1;
            }
            out[i] = j.clamp(limited);
        }
        self.last_targets = Some(out);
        out
    }

    /// Bad input: hold the last targets for a few ticks, then `Damping`.
    fn fallback_command(&mut self, input: &TickInput) -> JointCommand {
        let damping = self.degraded;
        let mode = if damping {
            self.stats.damping_ticks += 1;
            WireServoMode::Damping
        } else {
            WireServoMode::Active
        };
        let last = self.last_state;
        let mut cmd = match &last {
            Some(s) => self.base_command(input, s, mode),
            None => self.base_command(input, &RobotState::zeroed(), mode),
        };
        // This command answers the sample that was just rejected, if there was one.
        match input.state {
            Some(s) => {
                cmd.state_seq = s.seq;
                cmd.state_publish_time_ns = s.publish_time_ns;
            }
            None if last.is_none() => {
                cmd.state_seq = 0;
                cmd.state_publish_time_ns = 0;
            }
            None => {}
        }
        cmd.q_target = self.last_targets.unwrap_or(self.nominal);
        cmd.kp = if damping { [0.0; NUM_JOINTS] } else { self.kp };
        cmd.kd = self.kd;
        cmd.posture = match self.fsm.state() {
            Posture::Standing => WirePosture::Standing as u32,
            Posture::Fallen => WirePosture::Fallen as u32,
        };
        cmd.active_policy = self.acting() as u32;
        cmd.blend = 1.0;
        cmd
    }

    fn base_command(
        &mut self,
        input: &TickInput,
        state: &RobotState,
        mode: WireServoMode,
    ) -> JointCommand {
        self.command_seq += 1;
        let mut cmd = JointCommand::zeroed();
        cmd.layout_version = LAYOUT_VERSION;
        cmd.mode = mode as u32;
        cmd.seq = self.command_seq;
        cmd.session = self.session;
        cmd.state_seq = state.seq;
        cmd.state_publish_time_ns = state.publish_time_ns;
        cmd.state_read_time_ns = input.now_ns;
        cmd.tick = input.tick;
        cmd.missed_ticks = input.missed_ticks;
        cmd.rejected_states = self.stats.rejected.total();
        cmd
    }
}

/// Clips an action to [−1, 1]; a non-finite one becomes 0 and is counted.
fn sanitize(a: f32, nonfinite: &mut u64) -> f64 {
    if a.is_finite() {
        (a as f64).clamp(-1.0, 1.0)
    } else {
        *nonfinite += 1;
        0.0
    }
}

/// The state as a [`ObservationLayout::Base`] BSKN is shown the plan: the ball replaced by the
/// plan's target (at rest) until the robot is lined up behind it.
fn planned_view(state: &RobotState, plan: Option<&plan::Plan>) -> RobotState {
    let mut shown = *state;
    if let Some(p) = plan
        && p.phase != plan::Phase::Kick
    {
        shown.ball_position = p.target;
        shown.ball_velocity = [0.0, 0.0];
    }
    shown
}
