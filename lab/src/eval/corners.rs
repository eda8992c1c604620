//! `tinker eval corners`: the paper's corner scenario, counted. Per trial the ball lies within
//! 0.3 m of one corner and the robot stands at a random pose at least 1.5 m from it; the full
//! runtime stack plays (walk oscillator, posture FSM, BSKN ↔ FRN with the blend, the shipped
//! ONNX files through the controller's own loader). A **shot** is the ball brought ≥ 1 m closer
//! to the target goal's centre within 30 s; a **goal** is a score within 60 s.
//!
//! The trials run the controller's tick in process against the simulator, in lockstep — the
//! code `tinker controller --lockstep` runs, without the iceoryx2 hop, which in lockstep changes
//! nothing the tick sees (`tinker match --lockstep` plays the same stack across processes).

use std::fmt;
use std::path::PathBuf;

use anyhow::{Context, ensure};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use tinker_controller::app::{DEFAULT_BSKN, DEFAULT_FRN};
use tinker_controller::getup::GetUp;
use tinker_controller::onnx::{load_policy_bytes, read_policy_file};
use tinker_controller::plan::Phase;
use tinker_controller::recorder::Recorder;
use tinker_controller::tlog::{PolicySource, StreamHeader, TickRecord};
use tinker_controller::{Controller, TickConfig};
use tinker_sim::soccer::falls::FallTracker;
use tinker_sim::soccer::field::{CORNERS, ground_distance};
use tinker_sim::soccer::perception::{from_heading_frame, heading};
use tinker_sim::{FieldSpec, GoalSide, Scene, SimWorld};
use tinker_train::bskn::SHOT_GAIN_M;
use tinker_train::env::control_traced;
use tinker_train::starts::{corner_ball, random_robot};

use crate::SimFiles;
use crate::options::{getup_retry, required_policy, rise_rule};
use crate::plot::{TrialEnd, TrialPaths};
use crate::record::Recording;

/// What to play.
#[derive(Debug, Clone, PartialEq)]
pub struct CornersOptions {
    pub sim: SimFiles,
    /// The controller's rise rule tilt, degrees, and get-up retry, s.
    pub rise_tilt_deg: f64,
    pub getup_retry_s: f64,
    /// How the controller runs the FRN: what it was trained with.
    pub get_up: GetUp,
    /// Show the BSKN the real ball, not the planned approach.
    pub no_plan: bool,
    pub trials_per_corner: u32,
    /// Seed of the ball and robot placements.
    pub seed: u64,
    /// Policies (None: the shipped ones).
    pub bskn: Option<PathBuf>,
    pub frn: Option<PathBuf>,
    /// Record every trial's tick into this `.tlog`, a stream per trial.
    pub record: Option<PathBuf>,
    /// Draw every trial's ball and robot paths, a panel per corner, into this PNG.
    pub plot: Option<PathBuf>,
}

/// Path samples for `--plot`, this far apart, s.
const PLOT_EVERY_S: f64 = 0.1;

const SHOT_LIMIT_S: f64 = 30.0;
const GOAL_LIMIT_S: f64 = 60.0;

#[derive(Debug, Clone, Serialize)]
pub struct Trial {
    ball: [f64; 2],
    robot: [f64; 3],
    shot_s: Option<f64>,
    goal_s: Option<f64>,
    own_goal: bool,
    /// Falls during the trial, counted as the match counts them (`falls::FallTracker`: a
    /// fall, then back up within 10 s and held 1 s; chattering at the threshold is one fall).
    falls: u64,
    /// Of those, not recovered within 10 s.
    unrecovered_falls: u64,
    /// Ground paths for `--plot` (empty without it).
    #[serde(skip)]
    paths: TrialPaths,
}

impl Trial {
    fn end(&self) -> TrialEnd {
        match (self.goal_s, self.shot_s, self.own_goal) {
            (Some(_), _, _) => TrialEnd::Goal,
            (None, _, true) => TrialEnd::OwnGoal,
            (None, Some(_), false) => TrialEnd::Shot,
            (None, None, false) => TrialEnd::Miss,
        }
    }
}

#[derive(Debug, Serialize)]
pub struct CornerSummary {
    corner: &'static str,
    trials: usize,
    shots: usize,
    goals: usize,
    mean_shot_time_s: Option<f64>,
    own_goals: usize,
    falls: u64,
    unrecovered_falls: u64,
    /// The trials without a shot, by how they ended.
    misses: Misses,
    details: Vec<Trial>,
}

/// Where the trials without a shot went: what to work on to raise the shot rate.
#[derive(Debug, Default, PartialEq, Serialize)]
pub struct Misses {
    /// The ball went into the robot's own goal first (a trial ends there).
    own_goal: usize,
    /// A goal, but later than the shot limit (30 s) and without a shot before it.
    late_goal: usize,
    /// Neither: the ball never came 1 m closer to the goal within 30 s.
    no_shot: usize,
}

impl Misses {
    fn of(trials: &[Trial]) -> Self {
        let mut misses = Self::default();
        for t in trials.iter().filter(|t| t.shot_s.is_none()) {
            match (t.own_goal, t.goal_s) {
                (true, _) => misses.own_goal += 1,
                (false, Some(_)) => misses.late_goal += 1,
                (false, None) => misses.no_shot += 1,
            }
        }
        misses
    }
}

#[derive(Debug, Serialize)]
pub struct CornersReport {
    pub corners: Vec<CornerSummary>,
    pub shot_rate: f64,
    pub goal_rate: f64,
    /// Trials in which the ball went into the robot's own goal.
    pub own_goal_rate: f64,
    pub trials: usize,
    pub seed: u64,
    pub policies: Vec<String>,
}

impl fmt::Display for CornersReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in &self.corners {
            writeln!(
                f,
                "{:<10} {} trials: {} shots, {} goals, mean shot time {}, {} own goals, {} falls ({} unrecovered); no shot: {} own goal first, {} goal after 30 s, {} neither",
                c.corner,
                c.trials,
                c.shots,
                c.goals,
                c.mean_shot_time_s
                    .map_or("-".into(), |t| format!("{t:.1} s")),
                c.own_goals,
                c.falls,
                c.unrecovered_falls,
                c.misses.own_goal,
                c.misses.late_goal,
                c.misses.no_shot
            )?;
        }
        write!(
            f,
            "shot rate {:.2} (target 0.80), goal rate {:.2}, own-goal rate {:.2} (target 0.05)",
            self.shot_rate, self.goal_rate, self.own_goal_rate
        )
    }
}

/// Plays the trials, corner by corner.
pub fn run(args: CornersOptions) -> anyhow::Result<CornersReport> {
    ensure!(
        (1..=1000).contains(&args.trials_per_corner),
        "--trials-per-corner must be in 1..=1000"
    );
    let model = args.sim.load_model()?;
    let config = args.sim.load_config()?;
    let bskn_path = required_policy(&args.bskn, DEFAULT_BSKN, "bskn")?;
    let frn_path = required_policy(&args.frn, DEFAULT_FRN, "frn")?;
    // Read and load once to fail early with the loader's message; each trial loads its own
    // copy from these bytes (a fresh policy per trial), and a recording embeds them.
    let read = |p: &PathBuf| -> anyhow::Result<Vec<u8>> {
        let bytes = read_policy_file(p)?;
        load_policy_bytes(p, &bytes).with_context(|| format!("loading {}", p.display()))?;
        Ok(bytes)
    };
    let (bskn_bytes, frn_bytes) = (read(&bskn_path)?, read(&frn_path)?);
    let (bskn_name, frn_name) = (
        bskn_path.display().to_string(),
        frn_path.display().to_string(),
    );
    let tick_config = args.get_up.onto(TickConfig {
        rise: rise_rule(
            args.rise_tilt_deg,
            tinker_controller::posture::FALL_HEIGHT_M,
        )?,
        getup_retry: getup_retry(args.getup_retry_s)?,
        ..TickConfig::walking()
    });
    let tick_config = TickConfig {
        plan: if args.no_plan { None } else { tick_config.plan },
        ..tick_config
    };
    let field = FieldSpec::default();
    let goal = field.goal_centre(GoalSide::attacked_by(0));
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let recording = args.record.as_deref().map(Recording::new).transpose()?;
    let mut corners = Vec::new();
    for (name, sign) in CORNERS {
        let mut details = Vec::new();
        for _ in 0..args.trials_per_corner {
            let ball = corner_ball(&field, &mut rng, sign);
            let robot = random_robot(&field, &mut rng, ball, 1.5);
            let mut world = SimWorld::build(
                &model,
                &config,
                &Scene {
                    robots: vec![robot],
                    field: Some(field),
                },
            )?;
            world.place_ball(ball, [0.0, 0.0]);
            let (bskn, _) = load_policy_bytes(&bskn_path, &bskn_bytes)?;
            let (frn, _) = load_policy_bytes(&frn_path, &frn_bytes)?;
            let mut controller = Controller::new(tick_config.clone(), bskn, frn);
            controller.set_session(1);
            let mut recorder = match &recording {
                Some(r) => {
                    let (header, blobs) = StreamHeader::new(
                        &format!("corners-{name}"),
                        1,
                        true,
                        controller.config(),
                        &[
                            PolicySource {
                                slot: "bskn",
                                name: &bskn_name,
                                file: Some((&bskn_path, &bskn_bytes)),
                            },
                            PolicySource {
                                slot: "frn",
                                name: &frn_name,
                                file: Some((&frn_path, &frn_bytes)),
                            },
                        ],
                        controller.observation_layout(),
                    );
                    Some(Recorder::create(&r.part(), header, blobs)?)
                }
                None => None,
            };
            let start = ground_distance(ball, goal);
            let mut trial = Trial {
                ball,
                robot: [robot.xy[0], robot.xy[1], robot.yaw],
                shot_s: None,
                goal_s: None,
                own_goal: false,
                falls: 0,
                unrecovered_falls: 0,
                paths: TrialPaths::default(),
            };
            let ticks = (GOAL_LIMIT_S / config.physics.dt).round() as u64;
            let plot_every = ((PLOT_EVERY_S / config.physics.dt).round() as u64).max(1);
            let mut falls = FallTracker::default();
            for tick in 1..=ticks {
                let cmd = control_traced(&mut controller, &mut world, 0, tick, |input, cmd| {
                    if let Some(r) = recorder.as_mut() {
                        r.push(TickRecord::new(input, cmd, cmd));
                    }
                });
                let fallen = cmd.posture == tinker_shared::messages::WirePosture::Fallen as u32;
                falls.update(fallen, world.time());
                world.step();
                let t = world.time();
                let b = world.ball().expect("the scene has a ball").position;
                let scored = field.goal_containing(b);
                // Every `plot_every` ticks, and the last (the ball in a goal).
                if args.plot.is_some() && ((tick - 1) % plot_every == 0 || scored.is_some()) {
                    let truth = &world.robot(0).readings().truth;
                    let r = truth.base_position;
                    trial.paths.robot.push((r[0], r[1]));
                    trial.paths.ball.push((b[0], b[1]));
                    if let Some(p) = controller.last_plan()
                        && p.phase != Phase::Kick
                    {
                        // The plan is in the heading frame the robot's state was given in.
                        let t = from_heading_frame(heading(truth.base_orientation), p.target);
                        trial.paths.targets.push((r[0] + t[0], r[1] + t[1]));
                    }
                }
                if trial.shot_s.is_none()
                    && t <= SHOT_LIMIT_S
                    && start - ground_distance([b[0], b[1]], goal) >= SHOT_GAIN_M
                {
                    trial.shot_s = Some(t);
                }
                match scored {
                    Some(side) if side == GoalSide::attacked_by(0) => {
                        trial.goal_s = Some(t);
                        break;
                    }
                    Some(_) => {
                        trial.own_goal = true;
                        break;
                    }
                    None => {}
                }
            }
            if let Some(r) = recorder {
                r.finish()?;
            }
            trial.falls = falls.falls as u64;
            trial.unrecovered_falls = falls.unrecovered as u64;
            details.push(trial);
        }
        let shot_times: Vec<f64> = details.iter().filter_map(|t| t.shot_s).collect();
        corners.push(CornerSummary {
            corner: name,
            trials: details.len(),
            shots: shot_times.len(),
            goals: details.iter().filter(|t| t.goal_s.is_some()).count(),
            mean_shot_time_s: (!shot_times.is_empty())
                .then(|| shot_times.iter().sum::<f64>() / shot_times.len() as f64),
            own_goals: details.iter().filter(|t| t.own_goal).count(),
            falls: details.iter().map(|t| t.falls).sum(),
            unrecovered_falls: details.iter().map(|t| t.unrecovered_falls).sum(),
            misses: Misses::of(&details),
            details,
        });
    }
    if let Some(r) = recording {
        r.finish()?;
    }
    let trials: usize = corners.iter().map(|c| c.trials).sum();
    if let Some(png) = &args.plot {
        let panels: Vec<(&str, Vec<(TrialEnd, TrialPaths)>)> = corners
            .iter()
            .map(|c| {
                let trials = c.details.iter().map(|t| (t.end(), t.paths.clone()));
                (c.corner, trials.collect())
            })
            .collect();
        let title = format!(
            "Corner scenario, {trials} trials (seed {}): ball and robot paths, attacking east",
            args.seed
        );
        crate::plot::corner_paths(png, &field, &title, &panels)
            .with_context(|| format!("drawing {}", png.display()))?;
    }
    Ok(CornersReport {
        shot_rate: corners.iter().map(|c| c.shots).sum::<usize>() as f64 / trials as f64,
        goal_rate: corners.iter().map(|c| c.goals).sum::<usize>() as f64 / trials as f64,
        own_goal_rate: corners.iter().map(|c| c.own_goals).sum::<usize>() as f64 / trials as f64,
        trials,
        seed: args.seed,
        policies: vec![
            format!("bskn: {}", bskn_path.display()),
            format!("frn: {}", frn_path.display()),
        ],
        corners,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(shot_s: Option<f64>, goal_s: Option<f64>, own_goal: bool) -> Trial {
        Trial {
            ball: [2.8, 1.8],
            robot: [0.0, 0.0, 0.0],
            shot_s,
            goal_s,
            own_goal,
            falls: 0,
            unrecovered_falls: 0,
            paths: TrialPaths::default(),
        }
    }

    #[test]
    fn a_trial_without_a_shot_is_counted_by_how_it_ended() {
        let trials = [
            trial(Some(12.0), Some(20.0), false), // a shot: not a miss
            trial(Some(12.0), None, true),        // a shot, then an own goal: not a miss
            trial(None, None, true),
            trial(None, Some(44.0), false),
            trial(None, None, false),
            trial(None, None, false),
        ];
        let expected = Misses {
            own_goal: 1,
            late_goal: 1,
            no_shot: 2,
        };
        assert_eq!(Misses::of(&trials), expected);
    }
}
