//! `tinker falls FILE.tlog`: every fall in a recording, and what was around the robot in the
//! second before it — how long it had been up since its last get-up, and how near the opponent,
//! a wall and the ball came. A recording holds only what the controller saw, so the place on the
//! field comes from the robot's own view of the two goals ([`pose_from_goals`]).
//!
//! The match's counts say how often the robots fall, this says why; each fall also carries the
//! torso's state at the hand-over before it (tilt, spin, rise speed) and what the legs did in the
//! half second before ([`Legs`]). What it found:
//! docs/experiments.md "Where a get-up fails".
//!
//! `--poses FILE` also writes the robot's pose through every long spell down — the starts
//! `frn_check --recorded` puts the FRN back in, to ask whether the pose is what held it down.

use std::collections::VecDeque;
use std::path::PathBuf;

use anyhow::Context;
use serde::Serialize;
use tinker_controller::oscillator;
use tinker_controller::plan::{Phase, PlanConfig, Scene, plan};
use tinker_controller::posture::tilt_deg;
use tinker_controller::tlog::{KIND_TICK, TlogReader};
use tinker_shared::messages::{WirePosture, state_flags};
use tinker_sim::soccer::falls::RECOVERY_LIMIT_S;
use tinker_sim::soccer::field::ground_distance;
use tinker_sim::soccer::perception::{from_heading_frame, pose_from_goals};
use tinker_sim::{FieldSpec, GoalSide};
use tinker_train::recorded::RecordedStart;

mod legs;
mod spell;
pub use legs::Legs;
use legs::{LEGS_WINDOW_TICKS, LegSample};
pub use spell::Spell;

/// What to analyse.
#[derive(Debug, Clone, PartialEq)]
pub struct FallsOptions {
    /// The recording (`--record` of match, run, faults, eval, controller).
    pub file: PathBuf,
    /// A fall this soon after the robot was last handed back up counts as a get-up that did
    /// not hold, s.
    pub after_getup_s: f64,
    /// Write the robot's pose through every spell down longer than `poses_after_s` into this
    /// JSON file, every `poses_every_s` from then to the hand-over.
    pub poses: Option<PathBuf>,
    pub poses_after_s: f64,
    pub poses_every_s: f64,
}

/// When a spell's poses are taken (`--poses`).
#[derive(Debug, Clone, Copy)]
pub struct PoseTimes {
    pub after_s: f64,
    pub every_s: f64,
}

/// How near counts as "near" in the second before a fall, m.
const NEAR_OPPONENT_M: f64 = 0.5;
const NEAR_WALL_M: f64 = 0.3;
/// A ball this near a wall cannot roll away from a robot walking into it, m.
const BALL_AT_WALL_M: f64 = 0.2;
const NEAR_BALL_M: f64 = 0.3;
/// The look-back window, ticks at 100 Hz.
const WINDOW_TICKS: usize = 100;

/// One fall: the tick the controller's posture turned fallen.
#[derive(Debug, Clone, Serialize)]
pub struct Fall {
    pub robot: String,
    /// Robot time, s.
    pub t: f64,
    /// Time up since the last hand-over from fallen (or since the recording began), s.
    pub standing_s: f64,
    /// Time down, to the hand-over after it, s (`None`: still down where the recording ends).
    /// What the match's unrecovered count is made of: one long spell, or a chain of short ones.
    pub down_s: Option<f64>,
    /// Least distances over the second before, m (`None`: not on the wire). The wall's is
    /// negative inside a goal.
    pub opponent_m: Option<f64>,
    pub wall_m: Option<f64>,
    pub ball_m: Option<f64>,
    /// The ball's least distance to a wall over the second before, m (`None`: not seen): a
    /// ball the robot walks into against a wall cannot roll away.
    pub ball_wall_m: Option<f64>,
    /// What the planner asked of the robot at the onset (`None`: no plan, or no ball seen),
    /// recomputed from the recorded state with the stream's own plan settings.
    pub plan_phase: Option<Phase>,
    /// The torso at the last hand-over from fallen (`None`: up since the recording began).
    pub handed_over: Option<HandOver>,
    /// The legs over the half second before (`None`: the recording began less than that
    /// before).
    pub legs: Option<Legs>,
    /// What was around through the spell down itself.
    pub spell: Spell,
}

/// The torso when the posture turned standing again: what the walking network was given.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct HandOver {
    pub t: f64,
    pub base_height_m: f64,
    pub tilt_deg: f64,
    /// |gyro|, rad/s: still turning, or settled.
    pub gyro_rad_s: f64,
    /// Vertical speed of the torso, m/s: still rising, or settled.
    pub rise_m_s: f64,
}

/// The falls sorted by what was around: a get-up that did not hold first, then each near thing
/// (a fall can be near several), then none.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Summary {
    pub falls: usize,
    pub after_getup: usize,
    pub near_opponent: usize,
    pub near_wall: usize,
    pub near_ball: usize,
    /// Not after a get-up and nothing near.
    pub in_the_open: usize,
    /// Not after a get-up, the ball at a wall (< [`BALL_AT_WALL_M`] from it).
    pub ball_at_wall: usize,
    /// The time up in which those falls happened, the same things near (at each tick, not
    /// least over a second): what makes a count near a thing a rate.
    pub time_up: TimeUp,
    /// Spells down longer than the match's recovery limit (to the hand-over, or to the end of
    /// the recording) — the unrecovered falls' spells — and of those, the ones the opponent
    /// spent most of (over half the ticks) standing near, or lying near.
    pub long_spells: usize,
    pub long_opponent_standing_near: usize,
    pub long_opponent_down_near: usize,
}

/// Seconds up (the posture not fallen), and of them near each thing.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct TimeUp {
    pub total_s: f64,
    pub near_opponent_s: f64,
    pub near_wall_s: f64,
    pub near_ball_s: f64,
    pub ball_at_wall_s: f64,
}

impl TimeUp {
    fn add(&mut self, seen: &Seen, dt: f64) {
        let near = |d: Option<f64>, m: f64| if d.is_some_and(|d| d < m) { dt } else { 0.0 };
        self.total_s += dt;
        self.near_opponent_s += near(seen.opponent_m, NEAR_OPPONENT_M);
        self.near_wall_s += near(seen.wall_m, NEAR_WALL_M);
        self.near_ball_s += near(seen.ball_m, NEAR_BALL_M);
        self.ball_at_wall_s += near(seen.ball_wall_m, BALL_AT_WALL_M);
    }

    fn merge(&mut self, other: &TimeUp) {
        self.total_s += other.total_s;
        self.near_opponent_s += other.near_opponent_s;
        self.near_wall_s += other.near_wall_s;
        self.near_ball_s += other.near_ball_s;
        self.ball_at_wall_s += other.ball_at_wall_s;
    }
}

#[derive(Debug, Serialize)]
pub struct FallsReport {
    pub file: String,
    pub after_getup_s: f64,
    pub near_m: NearM,
    pub summary: Summary,
    pub robots: Vec<(String, Summary)>,
    pub list: Vec<Fall>,
}

#[derive(Debug, Serialize)]
pub struct NearM {
    pub opponent: f64,
    pub wall: f64,
    pub ball: f64,
}

/// What one tick contributes to the look-back window.
#[derive(Debug, Clone, Copy)]
struct Seen {
    opponent_m: Option<f64>,
    wall_m: Option<f64>,
    ball_m: Option<f64>,
    ball_wall_m: Option<f64>,
    legs: LegSample,
}

/// One stream's running state.
#[derive(Default)]
struct Stream {
    window: VecDeque<Seen>,
    fallen: Option<bool>,
    up_since: f64,
    handed_over: Option<HandOver>,
    /// The fall going on, an index into the list.
    down: Option<usize>,
    /// When the fall going on has its next pose taken (`--poses`).
    next_pose_t: f64,
    /// Whether the stream has seen the ball yet: a stream that never does (the recovery
    /// evaluation's open ground) has its poses put at the field's centre.
    seen_ball_ever: bool,
    /// The robot time of the stream's last tick, s.
    last_t: Option<f64>,
    time_up: TimeUp,
}

/// The legs over the window's last [`LEGS_WINDOW_TICKS`].
fn legs_before(window: &VecDeque<Seen>) -> Option<Legs> {
    let skip = window.len().saturating_sub(LEGS_WINDOW_TICKS);
    Legs::over(window.iter().skip(skip).map(|s| s.legs))
}

fn least(window: &VecDeque<Seen>, pick: impl Fn(&Seen) -> Option<f64>) -> Option<f64> {
    window.iter().filter_map(pick).reduce(f64::min)
}

impl Summary {
    fn add(&mut self, f: &Fall, after_getup_s: f64) {
        self.falls += 1;
        if f.down_s.unwrap_or(f.spell.until_t - f.t) > RECOVERY_LIMIT_S {
            let most = |ticks: u64| f.spell.share(ticks) > 0.5;
            self.long_spells += 1;
            self.long_opponent_standing_near += most(f.spell.opponent_near_standing) as usize;
            self.long_opponent_down_near += most(f.spell.opponent_near_down) as usize;
        }
        if f.standing_s < after_getup_s {
            self.after_getup += 1;
            return;
        }
        let near = |d: Option<f64>, m: f64| d.is_some_and(|d| d < m);
        let (o, w, b) = (
            near(f.opponent_m, NEAR_OPPONENT_M),
            near(f.wall_m, NEAR_WALL_M),
            near(f.ball_m, NEAR_BALL_M),
        );
        self.near_opponent += o as usize;
        self.near_wall += w as usize;
        self.near_ball += b as usize;
        self.in_the_open += !(o || w || b) as usize;
        self.ball_at_wall += near(f.ball_wall_m, BALL_AT_WALL_M) as usize;
    }
}

/// What a recording holds: every fall in file order, the poses asked for, and each stream's
/// time up (robot name and [`TimeUp`]).
pub struct Scanned {
    pub falls: Vec<Fall>,
    pub poses: Vec<RecordedStart>,
    pub time_up: Vec<(String, TimeUp)>,
}

/// Every fall in the recording at `path`, in file order, and with `poses` the robot's pose
/// through each spell down at those times (each with its spell's time down).
pub fn falls_in(path: &std::path::Path, poses: Option<PoseTimes>) -> anyhow::Result<Scanned> {
    let mut reader =
        TlogReader::open(path).with_context(|| format!("opening {}", path.display()))?;
    let names: Vec<String> = reader
        .header
        .streams
        .iter()
        .map(|s| s.robot.clone())
        .collect();
    let sides: Vec<GoalSide> = names
        .iter()
        .map(|id| GoalSide::attacked_by(tinker_shared::services::match_robot_index(id)))
        .collect();
    let mut streams: Vec<Stream> = names.iter().map(|_| Stream::default()).collect();
    // Each stream's gait half-cycle, for the phase of its ticks.
    let t1s: Vec<u32> = reader
        .header
        .streams
        .iter()
        .map(|s| s.tick_config.t1)
        .collect();
    let plans: Vec<Option<PlanConfig>> = reader
        .header
        .streams
        .iter()
        .map(|s| s.tick_config.plan)
        .collect();
    let spec = FieldSpec::default();
    let mut falls = Vec::new();
    // Each pose with the index of its fall, to give it the spell's time down at the end.
    let mut taken: Vec<(usize, RecordedStart)> = Vec::new();
    while let Some(frame) = reader
        .next_frame()
        .with_context(|| format!("reading {}", path.display()))?
    {
        if frame.kind != KIND_TICK {
            continue; // an end or event frame
        }
        let record = frame
            .tick()
            .with_context(|| format!("reading {}", path.display()))?;
        let Some(state) = record.state() else {
            continue; // a tick with no state yet
        };
        // With two streams (a match), the other one is the opponent: its posture as last seen.
        let opponent_fallen = match streams.len() {
            2 => streams[1 - frame.stream as usize].fallen,
            _ => None,
        };
        let s = &mut streams[frame.stream as usize];
        let t = state.robot_time_ns as f64 * 1e-9;
        let seen_ball = state.flags & state_flags::BALL_VALID != 0;
        s.seen_ball_ever |= seen_ball;
        let seen_opponent = state.flags & state_flags::OPPONENT_VALID != 0;
        let norm = |v: [f64; 2]| ground_distance(v, [0.0, 0.0]);
        let pose = seen_ball.then(|| {
            let side = sides[frame.stream as usize];
            pose_from_goals(&spec, side, state.target_goal, state.own_goal)
        });
        let on_field = pose.map(|(xy, _)| xy);
        let ball_on_field = pose.map(|(xy, yaw)| {
            let b = from_heading_frame(yaw, state.ball_position);
            [xy[0] + b[0], xy[1] + b[1]]
        });
        let seen = Seen {
            opponent_m: seen_opponent.then(|| norm(state.opponent_position)),
            ball_m: seen_ball.then(|| norm(state.ball_position)),
            wall_m: on_field.map(|xy| spec.distance_to_walls(xy)),
            ball_wall_m: ball_on_field.map(|xy| spec.distance_to_walls(xy)),
            legs: LegSample::new(
                &state.joint_q,
                &record.command.q_target,
                &state.joint_tau,
                &oscillator::phase(record.tick, t1s[frame.stream as usize]),
            ),
        };
        s.window.push_back(seen);
        if s.window.len() > WINDOW_TICKS {
            s.window.pop_front();
        }
        let fallen = record.command.posture == WirePosture::Fallen as u32;
        if let Some(last) = s.last_t
            && !fallen
        {
            s.time_up.add(&seen, t - last);
        }
        s.last_t = Some(t);
        match s.fallen {
            None => s.up_since = t,
            Some(true) if !fallen => {
                s.up_since = t;
                if let Some(i) = s.down.take() {
                    let fall: &mut Fall = &mut falls[i];
                    fall.down_s = Some(t - fall.t);
                }
                s.handed_over = Some(HandOver {
                    t,
                    base_height_m: state.base_height,
                    tilt_deg: tilt_deg(state.imu_orientation),
                    gyro_rad_s: state.imu_gyro.iter().map(|g| g * g).sum::<f64>().sqrt(),
                    rise_m_s: state.base_linear_velocity[2],
                });
            }
            Some(false) if fallen => {
                s.down = Some(falls.len());
                s.next_pose_t = t + poses.map_or(0.0, |p| p.after_s);
                falls.push(Fall {
                    robot: names[frame.stream as usize].clone(),
                    t,
                    standing_s: t - s.up_since,
                    down_s: None,
                    opponent_m: least(&s.window, |x| x.opponent_m),
                    wall_m: least(&s.window, |x| x.wall_m),
                    ball_m: least(&s.window, |x| x.ball_m),
                    ball_wall_m: least(&s.window, |x| x.ball_wall_m),
                    plan_phase: plans[frame.stream as usize]
                        .zip(Scene::of_state(state))
                        .map(|(cfg, scene)| plan(&scene, &cfg).phase),
                    handed_over: s.handed_over,
                    legs: legs_before(&s.window),
                    spell: Spell::default(),
                });
            }
            _ => {}
        }
        if let (Some(i), true) = (s.down, fallen) {
            falls[i].spell.add(
                t,
                seen,
                opponent_fallen,
                (state.base_height, tilt_deg(state.imu_orientation)),
            );
        }
        let pose_xy = on_field.or((!s.seen_ball_ever).then_some([0.0, 0.0]));
        if let (Some(times), Some(i), Some(xy), true) = (poses, s.down, pose_xy, fallen)
            && t >= s.next_pose_t
        {
            s.next_pose_t += times.every_s;
            taken.push((
                i,
                RecordedStart {
                    robot: names[frame.stream as usize].clone(),
                    fall_t: falls[i].t,
                    t,
                    down_s: None,
                    joints: state.joint_q,
                    orientation: state.imu_orientation,
                    xy,
                },
            ));
        }
        s.fallen = Some(fallen);
    }
    let poses = taken
        .into_iter()
        .map(|(i, pose)| RecordedStart {
            down_s: falls[i].down_s,
            ..pose
        })
        .collect();
    let time_up = names
        .into_iter()
        .zip(streams.iter().map(|s| s.time_up))
        .collect();
    Ok(Scanned {
        falls,
        poses,
        time_up,
    })
}

/// Every fall in the recording, summarised (and the poses written, if asked).
pub fn run(args: FallsOptions) -> anyhow::Result<FallsReport> {
    anyhow::ensure!(
        args.after_getup_s.is_finite() && args.after_getup_s >= 0.0,
        "--after-getup-s must be finite and ≥ 0, got {}",
        args.after_getup_s
    );
    let times = PoseTimes {
        after_s: args.poses_after_s,
        every_s: args.poses_every_s,
    };
    anyhow::ensure!(
        times.after_s.is_finite() && times.after_s >= 0.0,
        "--poses-after-s must be finite and ≥ 0, got {}",
        times.after_s
    );
    anyhow::ensure!(
        times.every_s.is_finite() && times.every_s > 0.0,
        "--poses-every-s must be finite and > 0, got {}",
        times.every_s
    );
    let Scanned {
        falls: list,
        poses,
        time_up,
    } = falls_in(&args.file, args.poses.is_some().then_some(times))?;
    if let Some(out) = &args.poses {
        let text = serde_json::to_string_pretty(&poses).context("encoding the poses")?;
        std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
        eprintln!(
            "{} poses from {} spells down longer than {} s written to {}",
            poses.len(),
            poses
                .iter()
                .map(|p| (p.robot.as_str(), p.fall_t.to_bits()))
                .collect::<std::collections::BTreeSet<_>>()
                .len(),
            times.after_s,
            out.display()
        );
    }
    let mut summary = Summary::default();
    let mut robots: Vec<(String, Summary)> = Vec::new();
    for f in &list {
        summary.add(f, args.after_getup_s);
        let i = match robots.iter().position(|(r, _)| *r == f.robot) {
            Some(i) => i,
            None => {
                robots.push((f.robot.clone(), Summary::default()));
                robots.len() - 1
            }
        };
        robots[i].1.add(f, args.after_getup_s);
    }
    for (robot, up) in &time_up {
        summary.time_up.merge(up);
        match robots.iter_mut().find(|(r, _)| r == robot) {
            Some((_, s)) => s.time_up = *up,
            None => robots.push((
                robot.clone(),
                Summary {
                    time_up: *up,
                    ..Summary::default()
                },
            )),
        }
    }
    Ok(FallsReport {
        file: args.file.display().to_string(),
        after_getup_s: args.after_getup_s,
        near_m: NearM {
            opponent: NEAR_OPPONENT_M,
            wall: NEAR_WALL_M,
            ball: NEAR_BALL_M,
        },
        summary,
        robots,
        list,
    })
}

impl std::fmt::Display for FallsReport {
    fn fmt(&self, out: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let list = &self.list;
        let after_getup_s = self.after_getup_s;
        let fmt = |d: Option<f64>| d.map_or("-".to_string(), |d| format!("{d:.2}"));
        writeln!(
            out,
            "robot          t (s)  up (s) down (s)  opponent  wall  ball (m, least in the second \
             before)  handed over at (tilt °, |gyro| rad/s)  down: opponent near standing / near \
             down (% of the spell)"
        )?;
        for f in list {
            let handed = f.handed_over.map_or("-".to_string(), |h| {
                format!("{:5.1} {:5.1}", h.tilt_deg, h.gyro_rad_s)
            });
            let pct = |ticks: u64| 100.0 * f.spell.share(ticks);
            writeln!(
                out,
                "{:<12} {:7.2} {:7.2} {:>8} {:>9} {:>5} {:>5}  {handed:>11}  {:3.0} / {:3.0}",
                f.robot,
                f.t,
                f.standing_s,
                fmt(f.down_s),
                fmt(f.opponent_m),
                fmt(f.wall_m),
                fmt(f.ball_m),
                pct(f.spell.opponent_near_standing),
                pct(f.spell.opponent_near_down),
            )?;
        }
        let s = &self.summary;
        writeln!(
            out,
            "{} falls: {} within {} s of a get-up; of the rest {} near the opponent (< {NEAR_OPPONENT_M} m), \
             {} near a wall (< {NEAR_WALL_M} m), {} near the ball (< {NEAR_BALL_M} m), {} in the open",
            s.falls,
            s.after_getup,
            after_getup_s,
            s.near_opponent,
            s.near_wall,
            s.near_ball,
            s.in_the_open
        )?;
        let up = &s.time_up;
        let rate = |n: usize, secs: f64| {
            if secs > 0.0 {
                format!("{:.2}", n as f64 * 60.0 / secs)
            } else {
                "-".to_string()
            }
        };
        let rest = s.falls - s.after_getup;
        let mut line = format!(
            "{:.1} min up; falls per minute (not after a get-up) near / not near:",
            up.total_s / 60.0
        );
        for (what, n, secs) in [
            ("the opponent", s.near_opponent, up.near_opponent_s),
            ("a wall", s.near_wall, up.near_wall_s),
            ("the ball", s.near_ball, up.near_ball_s),
            ("the ball at a wall", s.ball_at_wall, up.ball_at_wall_s),
        ] {
            line += &format!(
                " {what} {} / {} ({:.0} % of the time),",
                rate(n, secs),
                rate(rest - n, up.total_s - secs),
                100.0 * secs / up.total_s.max(1e-9)
            );
        }
        writeln!(out, "{}", line.trim_end_matches(','))?;
        write!(
            out,
            "{} spells down longer than {RECOVERY_LIMIT_S} s: the opponent stood within \
             {NEAR_OPPONENT_M} m through most of {}, lay there through most of {}",
            s.long_spells, s.long_opponent_standing_near, s.long_opponent_down_near
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seen(wall_m: f64, ball_wall_m: Option<f64>) -> Seen {
        Seen {
            opponent_m: None,
            wall_m: Some(wall_m),
            ball_m: Some(1.0),
            ball_wall_m,
            legs: LegSample::new(
                &[0.0; 10],
                &[0.0; 10],
                &[0.0; 10],
                &oscillator::phase(0, 30),
            ),
        }
    }

    #[test]
    fn time_up_counts_each_tick_near_what_it_was_near() {
        let mut up = TimeUp::default();
        up.add(&seen(0.1, Some(0.05)), 0.01);
        up.add(&seen(0.1, None), 0.01);
        up.add(&seen(1.0, Some(0.5)), 0.02);
        assert!((up.total_s - 0.04).abs() < 1e-12);
        assert!((up.near_wall_s - 0.02).abs() < 1e-12);
        assert!((up.ball_at_wall_s - 0.01).abs() < 1e-12);
        assert_eq!(up.near_opponent_s, 0.0);
        assert_eq!(up.near_ball_s, 0.0);
        let mut both = up;
        both.merge(&up);
        assert!((both.total_s - 0.08).abs() < 1e-12);
    }
}
