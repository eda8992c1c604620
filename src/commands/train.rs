//! `tinker train frn|bskn`: PPO for the fall-recovery network (with the assist-force
//! curriculum) and the ball-seeking-and-kicking network; one loop writes the ONNX policy, the
//! reward curve (CSV + PNG) and resumable checkpoints for both.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, ensure};
use tinker_controller::TickConfig;
use tinker_controller::app::{DEFAULT_BSKN, DEFAULT_FRN};
use tinker_controller::mlp::MlpPolicy;
use tinker_controller::onnx::load_mlp;
use tinker_sim::{FieldSpec, Placement, Scene, SimWorld};
use tinker_train::bskn::{BsknTask, BsknWeights};
use tinker_train::curriculum::{Assist, AssistCurriculum};
use tinker_train::env::{Env, Task};
use tinker_train::export::mlp_to_onnx;
use tinker_train::frn::{FrnTask, Start};
use tinker_train::opponent::Opponent;
use tinker_train::ppo::{IterationStats, PpoConfig, Trainer};

use super::{RiseArgs, SimOptions, default_asset};

#[derive(clap::Subcommand, Debug)]
pub enum Train {
    /// The fall-recovery network (FRN).
    Frn(FrnArgs),
    /// The ball-seeking-and-kicking network (BSKN).
    Bskn(BsknArgs),
    /// Redraw a training curve PNG from its CSV (FRN or BSKN; e.g. after trimming or merging runs).
    Curve {
        /// The curve CSV `tinker train frn` wrote.
        csv: PathBuf,
        /// The PNG to write (default: the CSV's path with .png).
        png: Option<PathBuf>,
    },
}

/// What every training run takes.
#[derive(clap::Args, Debug)]
pub struct CommonArgs {
    #[command(flatten)]
    sim: SimOptions,
    #[command(flatten)]
    rise: RiseArgs,
    /// Environment steps to train for (in total, counting a resumed run's steps).
    #[arg(long)]
    steps: Option<u64>,
    /// Parallel environments.
    #[arg(long, default_value_t = 24)]
    envs: usize,
    /// Where to write the policy (default: assets/policies/<network>.onnx).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Reward curve CSV (default: next to --out, `<name>_curve.csv`; the PNG beside it).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Checkpoint directory (default: next to --out, `<name>_ckpt/`).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Resume from the checkpoint directory, appending to the curve.
    #[arg(long)]
    resume: bool,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Entropy bonus coefficient (on Σ log-std). 0: FRN run 1 with 0.005 saw the std grow from
    /// 1.0 to 1.12 over 12 M steps, noise too large to balance with.
    #[arg(long, default_value_t = 0.0)]
    entropy: f32,
    /// Initial log-std of the Gaussian policy (0 = std 1.0, as the reference setup).
    #[arg(long, allow_hyphen_values = true)]
    init_log_std: Option<f32>,
    /// Ceiling on the policy's std, applied before every rollout (also to a resumed run's):
    /// a late fine-tune with less exploration noise, closer to the mean the runtime acts on.
    #[arg(long)]
    max_std: Option<f32>,
    /// Write the ONNX, the curve and the checkpoint every this many iterations.
    #[arg(long, default_value_t = 10)]
    save_every: usize,
}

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
}

#[derive(clap::Args, Debug)]
pub struct BsknArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// Share of episodes with the ball within 0.3 m of a corner.
    #[arg(long, default_value_t = 1.0 / 3.0)]
    corner_share: f64,
    /// Share of the environments with an opponent robot on the field (the frozen runtime stack
    /// of --opponent-bskn and --opponent-frn, attacking the other goal).
    #[arg(long, default_value_t = 1.0 / 3.0)]
    opponent_share: f64,
    /// The opponent's ball-seeking policy (default: the shipped BSKN; a plain-MLP ONNX).
    #[arg(long)]
    opponent_bskn: Option<PathBuf>,
    /// The opponent's fall-recovery policy (default: the shipped FRN; a plain-MLP ONNX).
    #[arg(long)]
    opponent_frn: Option<PathBuf>,
    /// Share of episodes that start lying: the frozen --frn gets the robot up and hands it over
    /// as the runtime does, and the episode begins there (see train/src/bskn.rs).
    #[arg(long, default_value_t = 0.25)]
    getup_share: f64,
    /// The fall-recovery policy of the get-up starts (default: the shipped FRN; a plain-MLP
    /// ONNX).
    #[arg(long)]
    frn: Option<PathBuf>,
    /// Price of a fall, paid on the step that ends the episode (default: BsknWeights'; see
    /// train/src/bskn.rs).
    #[arg(long)]
    fall_penalty: Option<f64>,
    /// Keep the seek term's point (0.25 m behind the ball) this far inside the walls, m
    /// (default: unclamped, as the shipped run's stages before its last; see train/src/bskn.rs).
    #[arg(long)]
    seek_clearance: Option<f64>,
}

pub fn run(cmd: Train) -> anyhow::Result<()> {
    match cmd {
        Train::Frn(args) => frn(args),
        Train::Bskn(args) => bskn(args),
        Train::Curve { csv, png } => {
            let png = png.unwrap_or_else(|| csv.with_extension("png"));
            let header = std::fs::read_to_string(&csv)
                .with_context(|| format!("reading {}", csv.display()))?;
            if header.starts_with(BSKN_HEADER) {
                plot_bskn_curve(&csv, &png)?;
            } else {
                plot_curve(&csv, &png)?;
            }
            eprintln!("wrote {}", png.display());
            Ok(())
        }
    }
}

const FRN_HEADER: &str = "iteration,env_steps,wall_s,steps_per_s,mean_reward_per_action,mean_episode_return,episodes,standing_share,assist_n,mean_std,success_rate,assist_knock_down,assist_roll_pos,assist_roll_neg,assist_pitch_pos,assist_pitch_neg";

const BSKN_HEADER: &str = "iteration,env_steps,wall_s,steps_per_s,mean_reward_per_step,mean_episode_return,episodes,goal_rate,shot_rate,fall_rate,own_goal_rate,corner_goal_rate,mean_closest_ball_m,mean_std,opponent_fall_rate";

/// `dir/<stem of out><suffix>`.
fn beside(out: &Path, suffix: &str) -> PathBuf {
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("policy");
    out.with_file_name(format!("{stem}{suffix}"))
}

/// One network's training run, as the shared loop sees it.
trait Run<T: Task> {
    /// The curve CSV's header.
    const HEADER: &'static str;
    /// The network's name in the ONNX doc string and the messages.
    const NAME: &'static str;
    /// Called once per iteration: reads (and resets) the environments' episode records,
    /// returns the CSV fields after the common ones and a progress message.
    fn iteration(&mut self, trainer: &mut Trainer<T>, stats: &IterationStats) -> (String, String);
    /// The run's own state for the checkpoint.
    fn checkpoint_state(&self) -> serde_json::Value;
    /// Restores what `checkpoint_state` saved.
    fn resume(&mut self, state: &serde_json::Value);
    /// Redraws the curve PNG from the CSV.
    fn plot(csv: &Path, png: &Path) -> anyhow::Result<()>;
}

/// Validated common settings and the trainer built from them.
fn trainer<T: Task>(
    common: &CommonArgs,
    default_steps: u64,
    init_log_std: f32,
    make_env: impl FnMut(usize, std::sync::Arc<std::sync::Mutex<tinker_train::env::Sampler>>) -> Env<T>,
) -> anyhow::Result<(Trainer<T>, u64)> {
    ensure!(
        common.envs >= 1 && common.envs <= 256,
        "--envs must be in 1..=256"
    );
    let steps = common.steps.unwrap_or(default_steps);
    ensure!(steps >= 1, "--steps must be positive");
    ensure!(
        common.entropy.is_finite() && common.entropy >= 0.0,
        "--entropy must be finite and ≥ 0"
    );
    let init_log_std = common.init_log_std.unwrap_or(init_log_std);
    ensure!(
        init_log_std.is_finite() && (-5.0..=2.0).contains(&init_log_std),
        "--init-log-std must be in [-5, 2]"
    );
    if let Some(max_std) = common.max_std {
        ensure!(
            max_std.is_finite() && (0.01..=5.0).contains(&max_std),
            "--max-std must be in [0.01, 5], got {max_std}"
        );
    }
    let mut ppo = PpoConfig {
        envs: common.envs,
        seed: common.seed,
        entropy_coef: common.entropy,
        init_log_std,
        max_std: common.max_std,
        ..PpoConfig::default()
    };
    if steps < (ppo.envs * ppo.horizon) as u64 {
        // Smoke runs: one short iteration.
        ppo.horizon = (steps as usize / ppo.envs).max(8);
    }
    let trainer = Trainer::new(ppo, make_env).map_err(anyhow::Error::msg)?;
    Ok((trainer, steps))
}

/// The training loop every network shares: iterate, log the curve, save the ONNX, the curve
/// PNG and the checkpoint every `save_every` iterations and at the end.
fn train_loop<T: Task, R: Run<T>>(
    mut trainer: Trainer<T>,
    mut run: R,
    common: &CommonArgs,
    steps: u64,
    out: &Path,
) -> anyhow::Result<()> {
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let csv_path = common
        .csv
        .clone()
        .unwrap_or_else(|| beside(out, "_curve.csv"));
    let png_path = csv_path.with_extension("png");
    let ckpt_dir = common
        .checkpoint
        .clone()
        .unwrap_or_else(|| beside(out, "_ckpt"));
    let mut csv = if common.resume {
        let state = trainer
            .load_checkpoint(&ckpt_dir)
            .with_context(|| format!("resuming from {}", ckpt_dir.display()))?;
        run.resume(&state);
        eprintln!(
            "resumed {} at {} env steps, iteration {}",
            ckpt_dir.display(),
            trainer.env_steps,
            trainer.iteration,
        );
        // A curve from an older build keeps its rows under today's header (new columns last).
        let text = std::fs::read_to_string(&csv_path)
            .with_context(|| format!("reading {}", csv_path.display()))?;
        if text.lines().next() != Some(R::HEADER) {
            let rows: Vec<&str> = text.lines().skip(1).collect();
            std::fs::write(&csv_path, format!("{}\n{}\n", R::HEADER, rows.join("\n")))
                .with_context(|| format!("rewriting {}", csv_path.display()))?;
        }
        std::fs::OpenOptions::new()
            .append(true)
            .open(&csv_path)
            .with_context(|| format!("appending to {}", csv_path.display()))?
    } else {
        let mut f = std::fs::File::create(&csv_path)
            .with_context(|| format!("creating {}", csv_path.display()))?;
        writeln!(f, "{}", R::HEADER)?;
        f
    };

    let bar = indicatif::ProgressBar::new(steps);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} steps {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_position(trainer.env_steps.min(steps));
    let save = |trainer: &Trainer<T>, run: &R| -> anyhow::Result<()> {
        let layers = trainer
            .net
            .actor_dense()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let state = run.checkpoint_state();
        let doc = format!(
            "Tinker {}, PPO, {} env steps, {state}",
            R::NAME,
            trainer.env_steps
        );
        let bytes = mlp_to_onnx(&layers, &trainer.norm.mean_f32(), &trainer.norm.std(), &doc);
        std::fs::write(out, bytes).with_context(|| format!("writing {}", out.display()))?;
        trainer
            .save_checkpoint(&ckpt_dir, state)
            .with_context(|| format!("writing the checkpoint {}", ckpt_dir.display()))?;
        R::plot(&csv_path, &png_path)
    };
    while trainer.env_steps < steps {
        let stats = trainer.iterate().map_err(anyhow::Error::msg)?;
        let (fields, message) = run.iteration(&mut trainer, &stats);
        writeln!(
            csv,
            "{},{},{:.1},{:.0},{:.4},{:.2},{},{fields}",
            stats.iteration,
            stats.env_steps,
            stats.wall_s,
            stats.steps_per_s,
            stats.mean_reward_per_step,
            stats.mean_episode_return,
            stats.episodes,
        )?;
        csv.flush()?;
        bar.set_position(stats.env_steps.min(steps));
        let message = format!(
            "{:.0} steps/s, reward/step {:.3}, {message}, std {:.2}",
            stats.steps_per_s, stats.mean_reward_per_step, stats.mean_std
        );
        if bar.is_hidden() {
            eprintln!(
                "iter {} steps {} {message}",
                stats.iteration, stats.env_steps
            );
        } else {
            bar.set_message(message);
        }
        if stats.iteration % common.save_every.max(1) == 0 {
            save(&trainer, &run)?;
        }
    }
    save(&trainer, &run)?;
    bar.finish();
    eprintln!(
        "wrote {}, {}, {} and {}",
        out.display(),
        csv_path.display(),
        png_path.display(),
        ckpt_dir.display()
    );
    Ok(())
}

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

fn frn(args: FrnArgs) -> anyhow::Result<()> {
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
    let model = common.sim.load_model()?;
    let config = common.sim.load_config()?;
    let assist = Assist::new(args.assist);
    let rise = common.rise.rule()?;
    let (trainer, steps) = trainer(common, 8_000_000, 0.0, |i, sampler| {
        let world = SimWorld::new(&model, &config).expect("world builds from a validated model");
        let mut task = FrnTask::new(assist.clone());
        task.fallen_cost = args.fallen_cost;
        task.weak_share = args.weak_share;
        task.rise = rise;
        Env::new(world, task, sampler, 1000, common.seed * 7919 + i as u64)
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
    let out = common
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_FRN));
    train_loop(trainer, run, common, steps, &out)
}

/// The BSKN run's own part: the episode figures.
struct BsknRun;

impl Run<BsknTask> for BsknRun {
    const HEADER: &'static str = BSKN_HEADER;
    const NAME: &'static str = "BSKN";

    fn iteration(
        &mut self,
        trainer: &mut Trainer<BsknTask>,
        stats: &IterationStats,
    ) -> (String, String) {
        let episodes: Vec<_> = trainer
            .envs
            .iter_mut()
            .flat_map(|e| {
                e.outcomes.clear();
                std::mem::take(&mut e.task.ended)
            })
            .collect();
        let n = episodes.len().max(1) as f64;
        let rate = |f: &dyn Fn(&tinker_train::bskn::BsknEpisode) -> bool| {
            episodes.iter().filter(|e| f(e)).count() as f64 / n
        };
        let (goal, shot, fell, own) = (
            rate(&|e| e.goal),
            rate(&|e| e.shot),
            rate(&|e| e.fell),
            rate(&|e| e.own_goal),
        );
        let corners = episodes.iter().filter(|e| e.corner).count();
        let corner_goal =
            episodes.iter().filter(|e| e.corner && e.goal).count() as f64 / corners.max(1) as f64;
        let closest = episodes.iter().map(|e| e.closest_ball).sum::<f64>() / n;
        let contested = episodes.iter().filter(|e| e.opponent).count();
        let contested_fell = episodes.iter().filter(|e| e.opponent && e.fell).count() as f64
            / contested.max(1) as f64;
        (
            format!(
                "{goal:.3},{shot:.3},{fell:.3},{own:.3},{corner_goal:.3},{closest:.3},{:.3},{contested_fell:.3}",
                stats.mean_std
            ),
            format!(
                "goals {goal:.2}, shots {shot:.2}, falls {fell:.2} ({} episodes)",
                episodes.len()
            ),
        )
    }

    fn checkpoint_state(&self) -> serde_json::Value {
        serde_json::json!({})
    }

    fn resume(&mut self, _state: &serde_json::Value) {}

    fn plot(csv: &Path, png: &Path) -> anyhow::Result<()> {
        plot_bskn_curve(csv, png)
    }
}

fn bskn(args: BsknArgs) -> anyhow::Result<()> {
    ensure!(
        (0.0..=1.0).contains(&args.corner_share),
        "--corner-share must be in [0, 1]"
    );
    let common = &args.common;
    let model = common.sim.load_model()?;
    let config = common.sim.load_config()?;
    ensure!(
        (0.0..=1.0).contains(&args.opponent_share),
        "--opponent-share must be in [0, 1]"
    );
    ensure!(
        (0.0..=1.0).contains(&args.getup_share),
        "--getup-share must be in [0, 1]"
    );
    let mut weights = BsknWeights::default();
    if let Some(fall) = args.fall_penalty {
        ensure!(
            fall.is_finite() && (0.0..=200.0).contains(&fall),
            "--fall-penalty must be in [0, 200], got {fall}"
        );
        weights.fall = fall;
    }
    if let Some(c) = args.seek_clearance {
        ensure!(
            c.is_finite() && (0.0..=0.5).contains(&c),
            "--seek-clearance must be in [0, 0.5] m, got {c}"
        );
    }
    let rise = common.rise.rule()?;
    let field = FieldSpec::default();
    let load = |given: &Option<PathBuf>, default: &str| -> anyhow::Result<MlpPolicy> {
        let path = given.clone().unwrap_or_else(|| default_asset(default));
        let mlp = load_mlp(&path)
            .with_context(|| format!("loading {}", path.display()))?
            .with_context(|| {
                format!(
                    "{}: a frozen policy must be a plain-MLP ONNX",
                    path.display()
                )
            })?;
        Ok(MlpPolicy::new(path.display().to_string(), mlp))
    };
    let with_opponent = (common.envs as f64 * args.opponent_share).round() as usize;
    let opponent = if with_opponent > 0 {
        Some((
            load(&args.opponent_bskn, DEFAULT_BSKN)?,
            load(&args.opponent_frn, DEFAULT_FRN)?,
        ))
    } else {
        None
    };
    let getup_frn = if args.getup_share > 0.0 {
        Some(load(&args.frn, DEFAULT_FRN)?)
    } else {
        None
    };
    // std 0.61 as the reference walk and ball probes (STACK.md A9, A10).
    let (trainer, steps) = trainer(common, 30_000_000, -0.5, |i, sampler| {
        // The first environments have the opponent: robot 1 of a two-robot scene.
        let opponent = opponent
            .as_ref()
            .filter(|_| i < with_opponent)
            .map(|(bskn, frn)| {
                let config = TickConfig {
                    rise,
                    ..TickConfig::walking()
                };
                Opponent::new(bskn.clone(), frn.clone(), config)
            });
        let robots = if opponent.is_some() { 2 } else { 1 };
        let scene = Scene {
            robots: vec![Placement::default(); robots],
            field: Some(field),
        };
        let world =
            SimWorld::build(&model, &config, &scene).expect("world builds from a validated model");
        let mut task = BsknTask::new(field);
        task.corner_share = args.corner_share;
        task.seek_clearance = args.seek_clearance;
        task.rise = rise;
        task.weights = weights;
        task.opponent = opponent;
        task.getup = getup_frn.clone().map(|frn| (frn, args.getup_share));
        Env::new(world, task, sampler, 2000, common.seed * 7919 + i as u64)
    })?;
    let out = common
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_BSKN));
    train_loop(trainer, BsknRun, common, steps, &out)
}

/// The paper's Fig. 6 from the BSKN curve CSV: reward per step and the goal rate.
pub fn plot_bskn_curve(csv: &Path, png: &Path) -> anyhow::Result<()> {
    plot_csv(
        csv,
        png,
        "BSKN training: mean reward per step and goal rate",
        "mean reward per step",
        (7, "share of episodes scoring"),
    )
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

/// A training curve PNG from its CSV: the reward (column 4) and one secondary column (index,
/// label) over env steps (column 1).
fn plot_csv(
    csv: &Path,
    png: &Path,
    title: &str,
    y_desc: &str,
    (column, label): (usize, &str),
) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(csv).with_context(|| format!("reading {}", csv.display()))?;
    let mut reward = Vec::new();
    let mut secondary = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok());
        if let (Some(steps), Some(r), Some(y)) = (num(1), num(4), num(column)) {
            reward.push((steps, r));
            secondary.push((steps, y));
        }
    }
    crate::plot::training_curve(png, title, y_desc, &reward, Some((label, &secondary)))
        .with_context(|| format!("writing {}", png.display()))
}
