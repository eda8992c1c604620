//! `tinker train frn`: the fall-recovery network with the assist-force curriculum.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::ensure;
use tinker_controller::app::DEFAULT_FRN;
use tinker_sim::{FieldSpec, Scene, SimWorld};
use tinker_train::curriculum::{Assist, AssistCurriculum};
use tinker_train::env::Env;
use tinker_train::frn::{FrnTask, Site, Start};
use tinker_train::ppo::{IterationStats, Trainer};
use tinker_train::recorded::{RecordedStart, load_recorded_starts};

use super::{CommonArgs, Run, RunFiles, load_frozen, plot_csv, train_loop, trainer};

#[derive(clap::Args, Debug)]
pub struct FrnArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// Initial assist force, N.
    #[arg(long, default_value_t = 90.0)]
    assist: f32,
    /// Assist step, N: down when a start's success rate over its last 20 episodes exceeds
    /// --promote-at, up (to --assist at most) when it is below 0.2.
    #[arg(long, default_value_t = 10.0)]
    assist_step: f32,
    /// Success rate (up, and held 1 s by the stand) over a start's last 20 episodes that
    /// lowers its assist.
    #[arg(long, default_value_t = 0.8)]
    promote_at: f64,
    /// Cost per step while the posture test says fallen (0 keeps the paper's reward plus the
    /// height and standing terms; see train/src/frn.rs).
    #[arg(long, default_value_t = 0.0)]
    fallen_cost: f32,
    /// Share of episodes on weakened motors (effort uniform in [0.5, 1) of rated).
    #[arg(long, default_value_t = 0.0)]
    weak_share: f64,
    /// Poses from matches' spells down (`tinker falls --poses`) for --recorded-envs of the
    /// environments to start every episode from, on the soccer field, where they lay: a pose
    /// reaching past a wall line is dropped onto the wall (`recorded::where_it_lay`; the
    /// shipped FRN got up from 51 of 95 long-spell poses so, from 71 moved clear).
    #[arg(long)]
    recorded_starts: Option<PathBuf>,
    /// How many of the environments start from --recorded-starts (the others from the open
    /// ground's starts).
    #[arg(long, default_value_t = 8)]
    recorded_envs: usize,
    /// Hand the robot, once up, to this frozen BSKN on the walk oscillator (as a match does)
    /// instead of the zero stand, every environment on the soccer field; success is then the
    /// walking network holding it 1 s. E.g. the shipped `assets/policies/bskn.onnx`.
    #[arg(long)]
    handover_bskn: Option<PathBuf>,
}

pub(super) const FRN_HEADER: &str = "iteration,env_steps,wall_s,steps_per_s,mean_reward_per_action,mean_episode_return,episodes,standing_share,assist_n,mean_std,success_rate,assist_knock_down,assist_roll_pos,assist_roll_neg,assist_pitch_pos,assist_pitch_neg";

/// The FRN run's own part: the assist curriculum and its figures.
struct FrnRun {
    assist: Assist,
    curriculum: AssistCurriculum,
}

impl Run<FrnTask> for FrnRun {
    const HEADER: &'static str = FRN_HEADER;
    const NAME: &'static str = "FRN";

    fn iteration(
        &mut self,
        trainer: &mut Trainer<FrnTask>,
        stats: &IterationStats,
    ) -> (String, String) {
        let current = self.assist.mean();
        let (mut standing, mut total) = (0u64, 0u64);
        let (mut ended, mut succeeded) = (0usize, 0usize);
        for e in &mut trainer.envs {
            standing += std::mem::take(&mut e.task.standing_steps);
            total += std::mem::take(&mut e.task.steps);
            e.outcomes.clear();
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
            format!("standing {share:.2}, success {success:.2} ({ended}), assist {per:?} N"),
        )
    }

    fn checkpoint_state(&self) -> serde_json::Value {
        serde_json::json!({ "assist_n": self.assist.mean(), "assist_per_start": self.assist.all() })
    }

    fn resume(&mut self, state: &serde_json::Value) {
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
        eprintln!("assist {:?} N", self.assist.all());
    }

    fn plot(csv: &Path, png: &Path) -> anyhow::Result<()> {
        plot_curve(csv, png)
    }
}

pub(super) fn run(args: FrnArgs) -> anyhow::Result<()> {
    ensure!(
        args.assist.is_finite() && (0.0..96.0).contains(&args.assist),
        "--assist must be in [0, 96) N (the robot weighs 96.9 N)"
    );
    ensure!(
        args.fallen_cost.is_finite() && (0.0..=10.0).contains(&args.fallen_cost),
        "--fallen-cost must be in [0, 10]"
    );
    ensure!(
        (0.0..=1.0).contains(&args.weak_share),
        "--weak-share must be in [0, 1]"
    );
    let common = &args.common;
    let files = RunFiles::new(common, DEFAULT_FRN)?;
    let model = common.sim.load_model()?;
    let config = common.sim.load_config()?;
    let assist = Assist::new(args.assist);
    let rise = common.rise.rule()?;
    let field = FieldSpec::default();
    let recorded: Option<Arc<[RecordedStart]>> = match &args.recorded_starts {
        Some(path) => {
            ensure!(
                (1..=common.envs).contains(&args.recorded_envs),
                "--recorded-envs must be in 1..={} (--envs)",
                common.envs
            );
            Some(load_recorded_starts(path, &field)?.into())
        }
        None => None,
    };
    let handover_bskn = args.handover_bskn.as_deref().map(load_frozen).transpose()?;
    let (trainer, steps) = trainer(common, 8_000_000, 0.0, |i, sampler| {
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
        let world =
            SimWorld::build(&model, &config, &scene).expect("world builds from a validated model");
        let mut task = FrnTask::new(assist.clone());
        task.site = site;
        task.handover_bskn = handover_bskn.clone();
        task.fallen_cost = args.fallen_cost;
        task.weak_share = args.weak_share;
        task.rise = rise;
        Env::new(
            world,
            task,
            sampler,
            1000,
            common.seed.wrapping_mul(7919).wrapping_add(i as u64),
        )
    })?;
    let run = FrnRun {
        curriculum: AssistCurriculum::new(
            assist.clone(),
            args.promote_at,
            args.assist_step,
            args.assist,
        ),
        assist,
    };
    train_loop(trainer, run, common, steps, files)
}

/// The paper's Fig. 5 from the curve CSV: reward per step and the assist force over env steps.
pub fn plot_curve(csv: &Path, png: &Path) -> anyhow::Result<()> {
    plot_csv(
        csv,
        png,
        "FRN training: mean reward per policy action and assist force",
        "mean reward per action",
        (8, "assist force (N)"),
    )
}
