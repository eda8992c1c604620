//! The fall-recovery network's run: its options, the environments (open ground, or recorded
//! poses where they lay), the assist curriculum between iterations, and its curve's columns.

use std::path::PathBuf;
use std::sync::Arc;

use tinker_controller::app::DEFAULT_FRN;
use tinker_sim::{FieldSpec, Scene};

use super::curve::CurveKind;
use super::{
    Progress, Run, RunFiles, RunOptions, RunSummary, TrainError, ensure, load_frozen, resuming,
    train_loop, trainer,
};
use crate::curriculum::{Assist, AssistCurriculum};
use crate::env::{Env, scene_builder};
use crate::frn::{FrnTask, SUCCESS_HOLD_TICKS, Site};
use crate::ppo::{IterationStats, Trainer};
use crate::recorded::load_recorded_starts;
use crate::recovery_start::Start;

/// The FRN run's options (`tinker train frn`).
#[derive(Debug, Clone)]
pub struct FrnOptions {
    pub common: RunOptions,
    /// Initial assist force, N.
    pub assist: f32,
    /// Assist step, N.
    pub assist_step: f32,
    /// Success rate over a start's last 20 episodes that lowers its assist.
    pub promote_at: f64,
    /// Cost per step while the posture test says fallen.
    pub fallen_cost: f32,
    pub action_weight: f64,
    /// Share of episodes on weakened motors.
    pub weak_share: f64,
    /// Sole–ground friction per episode, uniform in [lo, hi] (`None`: the config's).
    pub friction: Option<(f64, f64)>,
    /// Poses from matches' spells down for `recorded_envs` of the environments.
    pub recorded_starts: Option<PathBuf>,
    pub recorded_envs: usize,
    /// Hand the robot, once up, to this frozen BSKN on the walk oscillator.
    pub handover_bskn: Option<PathBuf>,
    /// Ticks the standing slot must hold the robot for an episode to succeed.
    pub success_hold_ticks: u32,
}

impl FrnOptions {
    /// `tinker train frn`'s defaults.
    pub fn new(common: RunOptions) -> Self {
        Self {
            common,
            assist: 90.0,
            assist_step: 10.0,
            promote_at: 0.8,
            fallen_cost: 0.0,
            action_weight: 0.3,
            weak_share: 0.0,
            friction: None,
            recorded_starts: None,
            recorded_envs: 8,
            handover_bskn: None,
            success_hold_ticks: SUCCESS_HOLD_TICKS,
        }
    }
}

pub const FRN_HEADER: &str = "iteration,env_steps,wall_s,steps_per_s,mean_reward_per_action,mean_episode_return,episodes,standing_share,assist_n,mean_std,success_rate,assist_knock_down,assist_roll_pos,assist_roll_neg,assist_pitch_pos,assist_pitch_neg,rollout_s,update_s";

/// The FRN run's own part: the assist curriculum and its figures.
struct FrnRun {
    assist: Assist,
    curriculum: AssistCurriculum,
}

impl Run<FrnTask> for FrnRun {
    const HEADER: &'static str = FRN_HEADER;
    const NAME: &'static str = "FRN";
    const CURVE: CurveKind = CurveKind::Frn;

    fn iteration(
        &mut self,
        trainer: &mut Trainer<FrnTask>,
        stats: &IterationStats,
    ) -> (String, String) {
        let current = self.assist.mean();
        let (mut standing, mut total) = (0u64, 0u64);
        let (mut ended, mut succeeded) = (0usize, 0usize);
        // Ticks from the episode's start (the fall declared) to the standing the stand then
        // held to the end: the time a recovery evaluation measures.
        let (mut getup_s, mut getups) = (0.0f64, 0u64);
        for e in &mut trainer.envs {
            standing += std::mem::take(&mut e.task.standing_steps);
            total += std::mem::take(&mut e.task.steps);
            let dt = e.world.config().physics.dt;
            for (ticks, ok) in e.outcomes.drain(..) {
                if ok {
                    getup_s += f64::from(ticks.saturating_sub(e.task.success_hold_ticks)) * dt;
                    getups += 1;
                }
            }
            for (start, ok) in e.task.ended.drain(..) {
                ended += 1;
                succeeded += ok as usize;
                self.curriculum.record(start, ok);
            }
        }
        let share = standing as f64 / total.max(1) as f64;
        let success = succeeded as f64 / ended.max(1) as f64;
        let per = self.assist.all();
        (
            format!(
                "{share:.3},{current:.1},{:.3},{success:.3},{},{},{},{},{}",
                stats.mean_std, per[0], per[1], per[2], per[3], per[4]
            ),
            format!(
                "standing {share:.2}, success {success:.2} ({ended}), get-up {:.2} s, assist \
                 {per:?} N",
                getup_s / getups.max(1) as f64
            ),
        )
    }

    fn checkpoint_state(&self) -> serde_json::Value {
        serde_json::json!({ "assist_n": self.assist.mean(), "assist_per_start": self.assist.all() })
    }

    fn resume(&mut self, state: &serde_json::Value) -> Option<String> {
        match state["assist_per_start"].as_array() {
            Some(per) if per.len() == Start::ALL.len() => {
                for (start, v) in Start::ALL.iter().zip(per) {
                    self.assist.set(*start, v.as_f64().unwrap_or(0.0) as f32);
                }
            }
            _ => {
                let n = state["assist_n"].as_f64().unwrap_or(0.0) as f32;
                Start::ALL.iter().for_each(|s| self.assist.set(*s, n));
            }
        }
        Some(format!("assist {:?} N", self.assist.all()))
    }
}

/// Trains the FRN as `options` say; returns what the run did.
pub fn train_frn(
    options: &FrnOptions,
    progress: &mut dyn Progress,
) -> Result<RunSummary, TrainError> {
    let args = options;
    ensure(
        args.assist.is_finite() && (0.0..96.0).contains(&args.assist),
        || "--assist must be in [0, 96) N (the robot weighs 96.9 N)".into(),
    )?;
    ensure(
        args.fallen_cost.is_finite() && (0.0..=10.0).contains(&args.fallen_cost),
        || "--fallen-cost must be in [0, 10]".into(),
    )?;
    ensure(
        args.action_weight.is_finite() && (0.0..=1.0).contains(&args.action_weight),
        || "--action-weight must be in [0, 1]".into(),
    )?;
    ensure((0.0..=1.0).contains(&args.weak_share), || {
        "--weak-share must be in [0, 1]".into()
    })?;
    if let Some((lo, hi)) = args.friction {
        ensure(
            lo.is_finite() && hi.is_finite() && 0.0 < lo && lo <= hi && hi <= 5.0,
            || format!("--friction-range must be LO,HI with 0 < LO <= HI <= 5, got {lo},{hi}"),
        )?;
    }
    ensure((1..=1000).contains(&args.success_hold_ticks), || {
        format!(
            "--success-hold-ticks must be in 1..=1000 (the episode's ticks), got {}",
            args.success_hold_ticks
        )
    })?;
    let common = &args.common;
    let files = RunFiles::new(common, DEFAULT_FRN)?;
    let assist = Assist::new(args.assist);
    let field = FieldSpec::default();
    let recorded = match &args.recorded_starts {
        Some(path) => {
            ensure((1..=common.envs).contains(&args.recorded_envs), || {
                format!("--recorded-envs must be in 1..={} (--envs)", common.envs)
            })?;
            Some(Arc::<[_]>::from(load_recorded_starts(path, &field)?))
        }
        None => None,
    };
    let handover_bskn = args.handover_bskn.as_deref().map(load_frozen).transpose()?;
    let base = tinker_controller::observation::ObservationLayout::Base;
    let (trainer, steps) = trainer(
        common,
        resuming(common, &files),
        8_000_000,
        0.0,
        base,
        progress,
        |i, sampler| {
            let site = match &recorded {
                Some(starts) if i < args.recorded_envs => {
                    Site::RecordedWhereItLay(field, starts.clone())
                }
                _ => Site::Open,
            };
            let scene = Scene {
                field: site.field().or(handover_bskn.is_some().then_some(field)),
                ..Scene::default()
            };
            let world = scene_builder(&common.model, &common.config, scene);
            let mut task = FrnTask::new(assist.clone());
            task.site = site;
            task.handover_bskn = handover_bskn.clone();
            task.fallen_cost = args.fallen_cost;
            task.action_weight = args.action_weight;
            task.weak_share = args.weak_share;
            task.friction = args.friction;
            task.success_hold_ticks = args.success_hold_ticks;
            task.rise = common.rise;
            task.get_up = common.get_up;
            Env::new(
                world,
                task,
                sampler,
                1000,
                common.seed.wrapping_mul(7919).wrapping_add(i as u64),
            )
        },
    )?;
    let mut curriculum = AssistCurriculum::new(
        assist.clone(),
        args.promote_at,
        args.assist_step,
        args.assist,
    );
    curriculum.pair_images = common.mirror;
    let run = FrnRun { curriculum, assist };
    train_loop(trainer, run, common, steps, files, progress)
}
