//! A match as the simulator process plays it: the referee after every step, the kick-off
//! teleport, and each robot's falls and recoveries, judged from its controller's posture.
//!
//! The kick-off waits until no robot is down (up to [`falls::RECOVERY_LIMIT_S`]): a fallen
//! robot must get up by itself — the FRN's job — not be stood up by the reset. A robot standing
//! off the field is put back inside (`referee::is_off_field`), and counted.

use std::time::{Duration, Instant};

use serde::Serialize;
use tinker_shared::messages::{WirePolicy, WirePosture};

use crate::process::SceneHook;
use crate::soccer::falls::{self, FallTracker};
use crate::soccer::field::FieldSpec;
use crate::soccer::perception::heading;
use crate::soccer::referee::{
    Call, Goal, MatchRules, Referee, Touch, is_off_field, kickoff_placement, put_back_placement,
};
use crate::world::SimWorld;

/// How often a postponed kick-off is looked at again, s.
const KICKOFF_RETRY_S: f64 = 0.1;

/// The referee and the fall counts of a match in progress.
pub struct MatchHook {
    field: FieldSpec,
    pub referee: Referee,
    pub falls: Vec<FallTracker>,
    /// When the kick-off due now was first called (it may wait for fallen robots).
    kickoff_called: Option<f64>,
    pub kickoffs: u32,
    /// Per robot: times it was put back on the field.
    pub put_back: Vec<u32>,
    /// The newest posture and policy codes each controller sent.
    said: Vec<(u32, u32)>,
    /// The ball's ground velocity after the step before this one (what a touch met).
    ball_velocity_before: [f64; 2],
    /// Print a status line on stderr this often (wall clock), if set.
    pub status_every: Option<Duration>,
    last_status: Instant,
    /// Print a [`ViewSnapshot`] line (`view {json}`) on stderr this often, if set: what a
    /// live view (`tinker match` in a terminal) draws.
    pub view_every: Option<Duration>,
    last_view: Instant,
}

/// Prefix of a view line on stderr.
pub const VIEW_PREFIX: &str = "view ";

/// One robot as a top-down view shows it.
#[derive(Debug, Clone, Copy, Serialize, serde::Deserialize, PartialEq)]
pub struct RobotView {
    /// Torso position on the field, m (x toward the goal robot 0 attacks).
    pub xy: [f64; 2],
    /// Heading, rad.
    pub yaw: f64,
    /// The posture and policy codes its controller last sent.
    pub posture: u32,
    pub policy: u32,
    pub falls: u32,
}

/// What the match looks like now: for a live view.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct ViewSnapshot {
    pub t: f64,
    pub score: [u32; 2],
    pub ball: [f64; 2],
    pub robots: Vec<RobotView>,
    pub field: [f64; 2],
}

/// The match's result, as the simulator reports it.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct MatchResult {
    pub sim_seconds: f64,
    pub score: [u32; 2],
    pub goals: Vec<Goal>,
    pub kickoffs: u32,
    /// Per robot: times it was put back after leaving the field.
    pub put_back: Vec<u32>,
    /// Per robot.
    pub falls: Vec<FallTracker>,
    /// Falls still going on at the end, younger than the recovery limit (not judged).
    pub falls_pending: u32,
}

/// What the simulator process reports after a match: the match and each robot's link.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct SoccerReport {
    #[serde(rename = "match")]
    pub result: MatchResult,
    pub robots: Vec<crate::process::SimReport>,
}

impl MatchHook {
    pub fn new(field: FieldSpec, rules: MatchRules, robots: usize) -> Self {
        Self {
            field,
            referee: Referee::new(rules),
            falls: vec![FallTracker::default(); robots],
            kickoff_called: None,
            kickoffs: 0,
            put_back: vec![0; robots],
            said: vec![(WirePosture::Standing as u32, WirePolicy::Bskn as u32); robots],
            ball_velocity_before: [0.0; 2],
            status_every: None,
            last_status: Instant::now(),
            view_every: None,
            last_view: Instant::now(),
        }
    }

    /// The match as a top-down view would draw it.
    pub fn snapshot(&self, world: &SimWorld) -> ViewSnapshot {
        let ball = world
            .ball()
            .map_or([0.0; 2], |b| [b.position[0], b.position[1]]);
        let robots = (0..world.robot_count())
            .map(|i| {
                let truth = &world.robot(i).readings().truth;
                let (posture, policy) = self.said.get(i).copied().unwrap_or_default();
                RobotView {
                    xy: [truth.base_position[0], truth.base_position[1]],
                    yaw: heading(world.robot(i).readings().imu.orientation),
                    posture,
                    policy,
                    falls: self.falls.get(i).map_or(0, |f| f.falls),
                }
            })
            .collect();
        ViewSnapshot {
            t: world.time(),
            score: self.referee.score(),
            ball,
            robots,
            field: [self.field.length, self.field.width],
        }
    }

    /// `t=  12.00 s  score 1:0  robot 0 standing BSKN  robot 1 fallen FRN`.
    pub fn status_line(&self, t: f64) -> String {
        let [a, b] = self.referee.score();
        let mut line = format!("t={t:7.2} s  score {a}:{b}");
        for (i, &(posture, policy)) in self.said.iter().enumerate() {
            let (posture, policy) = (WirePosture::name_of(posture), WirePolicy::name_of(policy));
            line.push_str(&format!("  robot {i} {posture:<8} {policy:<4}"));
        }
        line
    }

    /// Puts the ball at the centre and every robot in its kick-off pose.
    pub fn kick_off(world: &mut SimWorld) {
        for i in 0..world.robot_count() {
            world.place_robot(i, &kickoff_placement(i));
        }
        world.place_ball([0.0, 0.0], [0.0, 0.0]);
    }

    /// Puts every robot standing off the field back inside it.
    fn put_back_off_field(&mut self, world: &mut SimWorld) {
        for i in 0..world.robot_count() {
            let p = world.robot(i).readings().truth.base_position;
            let down = self.falls.get(i).is_some_and(FallTracker::is_down);
            if !down && is_off_field(&self.field, [p[0], p[1]]) {
                world.place_robot(i, &put_back_placement(&self.field, i, [p[0], p[1]]));
                if let Some(n) = self.put_back.get_mut(i) {
                    *n += 1;
                }
            }
        }
    }

    pub fn result(&self, world: &SimWorld) -> MatchResult {
        MatchResult {
            sim_seconds: world.time(),
            score: self.referee.score(),
            goals: self.referee.goals().to_vec(),
            kickoffs: self.kickoffs,
            put_back: self.put_back.clone(),
            falls: self.falls.clone(),
            falls_pending: self.falls.iter().filter(|f| f.pending()).count() as u32,
        }
    }
}

impl SceneHook for MatchHook {
    fn controller_said(&mut self, robot: usize, posture: u32, policy: u32, time: f64) {
        if let Some(f) = self.falls.get_mut(robot) {
            f.update(posture == WirePosture::Fallen as u32, time);
        }
        if let Some(s) = self.said.get_mut(robot) {
            *s = (posture, policy);
        }
    }

    fn after_step(&mut self, world: &mut SimWorld) -> bool {
        let Some(ball) = world.ball() else {
            return false;
        };
        let t = world.time();
        if let Some(every) = self.status_every
            && self.last_status.elapsed() >= every
        {
            self.last_status = Instant::now();
            eprintln!("{}", self.status_line(t));
        }
        if let Some(every) = self.view_every
            && self.last_view.elapsed() >= every
        {
            self.last_view = Instant::now();
            if let Ok(json) = serde_json::to_string(&self.snapshot(world)) {
                eprintln!("{VIEW_PREFIX}{json}");
            }
        }
        self.put_back_off_field(world);
        let ball_xy = [ball.position[0], ball.position[1]];
        for (robot, touching) in world.ball_touched_by().into_iter().enumerate() {
            if touching {
                let at = |i: usize| {
                    let p = world.robot(i).readings().truth.base_position;
                    [p[0], p[1]]
                };
                self.referee.touched(Touch {
                    robot,
                    t,
                    ball_xy,
                    ball_velocity: self.ball_velocity_before,
                    toucher_xy: at(robot),
                    toucher_down: self.falls.get(robot).is_some_and(FallTracker::is_down),
                    other_xy: (0..world.robot_count()).find(|&i| i != robot).map(at),
                });
            }
        }
        self.ball_velocity_before = [ball.velocity[0], ball.velocity[1]];
        match self.referee.observe(&self.field, t, ball.position) {
            Call::Play | Call::Goal(_) => {}
            Call::KickOff => {
                let called = *self.kickoff_called.get_or_insert(t);
                let someone_down = self.falls.iter().any(FallTracker::is_down);
                if someone_down && t - called < falls::RECOVERY_LIMIT_S {
                    self.referee.postpone_kickoff(t + KICKOFF_RETRY_S);
                } else {
                    self.kickoff_called = None;
                    self.kickoffs += 1;
                    Self::kick_off(world);
                }
            }
            Call::FullTime => return true,
        }
        self.referee.is_over()
    }
}
