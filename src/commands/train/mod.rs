//! `tinker train frn|bskn|walk|curve`: the options every run takes, turned into the trainer's
//! [`RunOptions`], and the progress bar and curve pictures of a run. The loop itself is
//! `tinker_train::run`'s; each network's own options in `frn.rs`, `bskn.rs` and `walk.rs`.

mod bskn;
mod curve;
mod frn;
mod walk;

use std::path::PathBuf;

use tinker_train::ppo::IterationStats;
use tinker_train::run::curve::CurveKind;
use tinker_train::run::{Progress, RunFiles, RunOptions, RunSummary, TrainError};

use super::{RiseArgs, SimOptions};
use curve::plot_curve;

#[derive(clap::Subcommand, Debug)]
pub enum Train {
    /// The fall-recovery network (FRN).
    Frn(frn::FrnArgs),
    /// The ball-seeking-and-kicking network (BSKN).
    Bskn(bskn::BsknArgs),
    /// A walking network that follows walk commands (forward, sideways, turn), which the
    /// tick makes of the plan: it plays in the BSKN's slot.
    Walk(walk::WalkArgs),
    /// Redraw a training curve PNG from its CSV (FRN or BSKN; e.g. after trimming or merging
    /// runs), or with --with draw several runs' rewards on one figure.
    Curve {
        /// The curve CSV `tinker train frn|bskn` wrote.
        csv: PathBuf,
        /// The PNG to write (default: the CSV's path with .png).
        png: Option<PathBuf>,
        /// More runs' curve CSVs (of the same network) to draw beside the first, each
        /// labelled by its file name.
        #[arg(long = "with")]
        with: Vec<PathBuf>,
    },
}

/// The second robot of a walking network's training field, and the get-up starts: what the
/// BSKN's and the walk's runs both take.
#[derive(clap::Args, Debug)]
pub struct FieldArgs {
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
    /// as the runtime does, and the episode begins there (train/src/handover.rs).
    #[arg(long, default_value_t = 0.25)]
    getup_share: f64,
    /// The fall-recovery policy of the get-up starts (default: the shipped FRN; a plain-MLP
    /// ONNX).
    #[arg(long)]
    frn: Option<PathBuf>,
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
    /// Start from this trained policy (a plain-MLP ONNX, e.g. the shipped one) instead of fresh
    /// weights: its actor and observation normaliser, a fresh critic, the log-std of
    /// --init-log-std. The curve and the step count start at 0. Not with --resume.
    #[arg(long)]
    init_policy: Option<PathBuf>,
    /// Iterations at the start of the run in which only the critic learns (default: 200 with
    /// --init-policy, whose fresh critic's first advantages are noise; else 0; a resumed run:
    /// the checkpoint's). Counted from the run's first iteration, a resumed run's too.
    #[arg(long)]
    critic_warmup: Option<usize>,
    /// Adam's learning rate at iteration 0, decaying linearly to 30 % of it over 800
    /// iterations, then held (default 3e-4; a resumed run: the checkpoint's). A fine-tune from
    /// --init-policy wants the rate the run it continues ended at (9e-5 for the default).
    #[arg(long)]
    lr: Option<f64>,
    /// The critic's learning rate, on the same decay (default: --lr's; a resumed run: the
    /// checkpoint's). For a fine-tune from --init-policy: a small actor rate with a fresh
    /// critic at a fresh run's rate (docs/experiments.md "A torso-height term").
    #[arg(long)]
    critic_lr: Option<f64>,
    /// Passes over each rollout in the PPO update (default 4; a resumed run: the checkpoint's).
    /// The update's cost per env step is proportional to it.
    #[arg(long)]
    epochs: Option<usize>,
    /// Learn from each transition's left–right mirror image too: twice the rows in every
    /// update (its cost doubles), the same env steps; the FRN's curriculum then pairs the two
    /// sides. Give it again to a resumed run (docs/training.md "Symmetry").
    #[arg(long)]
    mirror: bool,
    /// Write the ONNX, the curve and the checkpoint every this many iterations.
    #[arg(long, default_value_t = 10)]
    save_every: usize,
}

impl CommonArgs {
    /// The trainer's options: the robot and simulator loaded, the rise rule checked.
    fn options(&self) -> anyhow::Result<RunOptions> {
        Ok(RunOptions {
            rise: self.rise.rule()?,
            get_up: self.rise.get_up.get_up(),
            steps: self.steps,
            envs: self.envs,
            out: self.out.clone(),
            csv: self.csv.clone(),
            checkpoint: self.checkpoint.clone(),
            resume: self.resume,
            seed: self.seed,
            entropy: self.entropy,
            init_log_std: self.init_log_std,
            max_std: self.max_std,
            init_policy: self.init_policy.clone(),
            critic_warmup: self.critic_warmup,
            lr: self.lr,
            critic_lr: self.critic_lr,
            epochs: self.epochs,
            mirror: self.mirror,
            save_every: self.save_every,
            ..RunOptions::new(self.sim.load_model()?, self.sim.load_config()?)
        })
    }
}

pub fn run(cmd: Train) -> anyhow::Result<()> {
    match cmd {
        Train::Frn(args) => frn::run(args),
        Train::Bskn(args) => bskn::run(args),
        Train::Walk(args) => walk::run(args),
        Train::Curve { csv, png, with } => {
            let png = png.unwrap_or_else(|| csv.with_extension("png"));
            let text = std::fs::read_to_string(&csv)
                .map_err(|e| anyhow::anyhow!("reading {}: {e}", csv.display()))?;
            let kind = CurveKind::of(&text);
            if with.is_empty() {
                plot_curve(kind, &csv, &png)?;
            } else {
                let runs: Vec<PathBuf> = std::iter::once(csv).chain(with).collect();
                curve::plot_runs(kind, &runs, &png)?;
            }
            eprintln!("wrote {}", png.display());
            Ok(())
        }
    }
}

/// A run's progress on the terminal: a bar (or, without a terminal, a line per iteration),
/// and the curve's PNG redrawn at every save.
pub(crate) struct Terminal {
    bar: Option<indicatif::ProgressBar>,
    /// Draw the curve, print nothing (the bench's runs).
    quiet: bool,
}

impl Terminal {
    pub(crate) fn new() -> Self {
        Self {
            bar: None,
            quiet: false,
        }
    }

    /// A run that prints nothing but still draws its curve.
    pub(crate) fn quiet() -> Self {
        Self {
            bar: None,
            quiet: true,
        }
    }

    /// The run's last words: the files it wrote.
    fn finish(self, files: &RunFiles) {
        if let Some(bar) = self.bar {
            bar.finish();
        }
        eprintln!(
            "wrote {}, {}, {} and {}",
            files.out.display(),
            files.csv.display(),
            files.png.display(),
            files.ckpt.display()
        );
    }
}

impl Progress for Terminal {
    fn note(&mut self, message: &str) {
        if !self.quiet {
            eprintln!("{message}");
        }
    }

    fn iteration(&mut self, stats: &IterationStats, message: &str, steps: u64) {
        if self.quiet {
            return;
        }
        let bar = self.bar.get_or_insert_with(|| {
            let bar = indicatif::ProgressBar::new(steps);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} steps {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar
        });
        bar.set_position(stats.env_steps.min(steps));
        if bar.is_hidden() {
            eprintln!(
                "iter {} steps {} {message}",
                stats.iteration, stats.env_steps
            );
        } else {
            bar.set_message(message.to_string());
        }
    }

    fn saved(&mut self, files: &RunFiles, curve: CurveKind) -> Result<(), String> {
        plot_curve(curve, &files.csv, &files.png).map_err(|e| format!("{e:#}"))
    }
}

/// Runs a training run on the terminal and says what it wrote.
fn on_terminal(
    train: impl FnOnce(&mut Terminal) -> Result<RunSummary, TrainError>,
) -> anyhow::Result<()> {
    let mut terminal = Terminal::new();
    let summary = train(&mut terminal)?;
    terminal.finish(&summary.files);
    Ok(())
}
