//! The fall-recovery task (FRN): 10 s episodes that start lying (on the back, front or a side,
//! joints jittered) or mid-fall (the zero stand knocked down by [`knock_down_impulse`], handed
//! over on the tick the posture FSM declares the fall), on open ground, against a wall or from
//! a pose recorded in a match ([`Site`]). The oscillator runs in recovery mode (d_h = 0,
//! k ×1.25) while fallen.
//!
//! The hand-over is the runtime's (`runtime_handover`, env.rs): the policy fills the FRN slot
//! only; once the FSM says standing, the zero stand (or `handover_bskn`) takes over with the
//! 20-tick blend, and the episode succeeds when the FSM has said standing for 1 s — so the FRN
//! learns to hand over robots that stay up. The reward of the ticks the stand holds the robot
//! goes to the policy's last action. Reward per step: the paper's R_up and R_act, plus
//! R_height, R_stand and R_fallen (the fields below); why each: docs/training.md "The FRN".
//!
//! Assist: an upward force on the torso while the robot is down, from 90 N (docs/sources.md §6:
//! 85–90 N lifts the robot from every side with the crouch held; above the 96.9 N weight it
//! floats), moved per start by the success-driven curriculum in `curriculum.rs`.

use std::sync::Arc;

use crate::frozen::FrozenPolicy;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use tinker_controller::TickConfig;
use tinker_controller::getup::GetUp;
use tinker_controller::observation::gravity_in_body;
use tinker_controller::policy::Policy;
use tinker_controller::posture::RiseRule;
use tinker_shared::NUM_JOINTS;
use tinker_sim::robot::lying::Lying;
use tinker_sim::soccer::field::ground_distance;
use tinker_sim::{FieldSpec, Placement, SensorReadings, SimWorld};

use crate::curriculum::Assist;
use crate::env::{Outcome, Prelude, Task, recovery_config};
use crate::recorded::{self, RecordedStart, clear_of_the_walls};
use crate::recovery_start::Start;
use crate::starts::{against_a_wall, random_ball};

pub struct FrnTask {
    pub assist: Assist,
    /// The knock-down push of this episode, if it starts standing.
    pub knock_down: Option<[f64; 3]>,
    /// The start of this episode, for evaluation logs.
    pub start: Start,
    /// Steps the posture test called standing, since last reset by the curriculum.
    pub standing_steps: u64,
    pub steps: u64,
    /// Share of episodes that start standing and get knocked down.
    pub knock_down_share: f64,
    /// Weight of R_height = clamp((z − 0.15) / 0.16, 0, 1), the torso-origin height from lying
    /// (0.15 m) to standing (0.31 m).
    pub height_weight: f32,
    /// R_stand, paid every step the rise rule's line for "up again" is met.
    pub standing_weight: f32,
    /// R_fallen = −fallen_cost, every step the posture test says fallen (`--fallen-cost`).
    pub fallen_cost: f32,
    /// Weight of the paper's R_act once nearly up (u·v ≥ 0.7): −w·Σ|u_i| (`--action-weight`,
    /// the paper's 0.3 by default).
    pub action_weight: f64,
    /// Train with the runtime's hand-over (see the module doc); false: the policy in both slots.
    pub runtime_handover: bool,
    /// Share of episodes played on weakened motors, effort uniform in [0.5, 1) of rated (the
    /// fault suite's weak-motors scenario runs at 0.5; the predecessor FRN, trained at full
    /// effort only, got up from 9 of 48 training starts at 0.5: BENCHMARKS.md "Fall recovery").
    pub weak_share: f64,
    /// Sole–ground friction drawn per episode, uniform in [lo, hi] (`None`: the world's own).
    /// The FRN trained on the nominal floor alone slipped on a floor of half the grip: 57 of
    /// 60 knock-downs up at friction 0.5, p90 6.4 s (docs/experiments.md "The get-up on a
    /// slippery floor").
    pub friction: Option<(f64, f64)>,
    /// The controller's rise rule: the line R_stand and the assist's release follow, and the
    /// tick's own (the predecessor FRN was trained under `RiseRule::PAPER`).
    pub rise: RiseRule,
    /// How the tick runs the policy (`tinker_controller::getup`): its settle once the rise
    /// line is met, its action filter, reach and damping; it plays as trained only under the
    /// same.
    pub get_up: GetUp,
    /// Where the episodes start (the world must be built with the site's field).
    pub site: Site,
    /// Episodes from a recorded start left where it lay that reached past a wall line (dropped
    /// onto it).
    pub starts_on_a_wall: u64,
    /// The standing slot after the get-up: this frozen BSKN on the walk oscillator, as in a
    /// match, instead of the zero stand (the world must hold the soccer field: the BSKN sees the
    /// ball and the goals). Why: an FRN fine-tuned against the zero stand got up from far more
    /// starts in this environment and lost more falls in matches — it handed the BSKN robots
    /// still flying up (torso 0.37–0.41 m, up to 10–12 rad/s), which the zero stand holds and
    /// the walking network does not (docs/experiments.md "Where it lay").
    pub handover_bskn: Option<FrozenPolicy>,
    /// Ticks the standing slot must hold the robot for the episode to succeed (with the
    /// runtime's hand-over; [`SUCCESS_HOLD_TICKS`] by default). Fewer asks only for the line:
    /// HumanUP's first stage, a get-up found with few limits, to refine with the hold after.
    pub success_hold_ticks: u32,
    /// Whether the last state passed the posture test (the assist is off while it does).
    standing_now: bool,
    /// Episodes ended since the curriculum last read them: start and success.
    pub ended: Vec<(Start, bool)>,
}

/// The episode succeeds once the zero stand has held the robot this long (the recovery
/// evaluation's 1 s).
pub const SUCCESS_HOLD_TICKS: u32 = 100;

impl FrnTask {
    /// This episode's floor, when [`FrnTask::friction`] asks for one: drawn last, so that
    /// runs without it draw as before.
    fn draw_friction(&self, world: &mut SimWorld, rng: &mut ChaCha8Rng) {
        if let Some(range) = self.friction {
            world.set_friction(crate::randomize::uniform(rng, range));
        }
    }

    pub fn new(assist: Assist) -> Self {
        Self {
            assist,
            knock_down: None,
            start: Start::KnockDown,
            standing_steps: 0,
            steps: 0,
            knock_down_share: 0.5,
            height_weight: 1.0,
            standing_weight: 1.0,
            fallen_cost: 0.0,
            action_weight: 0.3,
            runtime_handover: true,
            weak_share: 0.0,
            friction: None,
            rise: RiseRule::default(),
            get_up: GetUp::SHIPPED,
            site: Site::Open,
            starts_on_a_wall: 0,
            handover_bskn: None,
            success_hold_ticks: SUCCESS_HOLD_TICKS,
            standing_now: false,
            ended: Vec::new(),
        }
    }
}

/// A push that knocks a standing Tinker down: a direction uniform around the robot, a magnitude
/// 1.0–1.4× the measured threshold in that direction (docs/sources.md §6: ~4 N·s forward/backward,
/// ~8 N·s sideways; the ellipse 5 / 10 N·s is 1.25× those), in the world frame of a robot facing
/// `yaw`. The recovery evaluation draws its pushes from here too.
pub fn knock_down_impulse(rng: &mut impl Rng, yaw: f64) -> [f64; 3] {
    let angle = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
    let scale = rng.random_range(1.0..1.4);
    let (bx, by) = (5.0 * scale * angle.cos(), 10.0 * scale * angle.sin());
    let (s, c) = yaw.sin_cos();
    [c * bx - s * by, s * bx + c * by, 0.0]
}

/// Lying at `xy` facing `yaw`: on a side (rotated about body x) or on the front or back (about
/// y) by 90° ± 14°, joints ±0.3 rad around the crouch (`tinker_sim::robot::lying`, the
/// simulator's `--lying` spawn too). Also the BSKN's get-up starts.
pub fn lying(rng: &mut impl Rng, xy: [f64; 2], yaw: f64) -> (Placement, Start) {
    let (joints, tilt) = tinker_sim::robot::lying::jitter(rng);
    let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let about_x = rng.random_bool(0.5);
    let way = Lying::from_axis(about_x, side);
    let start = if about_x {
        Start::LyingRoll(side as i8)
    } else {
        Start::LyingPitch(side as i8)
    };
    (
        tinker_sim::robot::lying::placement(way, joints, tilt, xy, yaw),
        start,
    )
}

/// R_up = torso up axis · world up (1 upright, 0 on a side). With it R_act = −2 below 0.7,
/// else −0.3·Σ|u_i| (the paper's two terms).
pub fn uprightness(r: &SensorReadings) -> f64 {
    -gravity_in_body(r.imu.orientation)[2]
}

/// Where an FRN episode starts.
#[derive(Debug, Clone, Default)]
pub enum Site {
    /// Flat open ground, where the FRN is trained from scratch.
    #[default]
    Open,
    /// The training starts moved against a wall of this field (`starts::against_a_wall`).
    AgainstAWall(FieldSpec),
    /// A pose of a recorded spell down (`recorded.rs`), drawn uniformly, on this field, moved
    /// clear of any wall it reached into.
    Recorded(FieldSpec, Arc<[RecordedStart]>),
    /// The same, but left where it lay: a pose reaching past a wall line dropped onto the wall
    /// (`recorded::where_it_lay`).
    RecordedWhereItLay(FieldSpec, Arc<[RecordedStart]>),
}

impl Site {
    /// The field the world must hold, if any.
    pub fn field(&self) -> Option<FieldSpec> {
        match self {
            Site::Open => None,
            Site::AgainstAWall(f) | Site::Recorded(f, _) | Site::RecordedWhereItLay(f, _) => {
                Some(*f)
            }
        }
    }
}

impl FrnTask {
    /// Places the robot: as drawn on open ground, or against a wall, with the ball at least
    /// [`BALL_CLEAR_M`] away (its draws only then, so open-ground runs draw as before).
    fn place(&self, world: &mut SimWorld, rng: &mut ChaCha8Rng, placement: &Placement) {
        let Site::AgainstAWall(field) = &self.site else {
            world.place(placement);
            // On the open ground of a field (the BSKN hand-over), the ball out of reach too.
            if let Some(field) = world.field().copied() {
                place_ball_away(world, &field, rng, placement.xy);
            }
            return;
        };
        let placed = against_a_wall(world, field, rng, placement);
        place_ball_away(world, field, rng, placed.xy);
    }

    /// A recorded start: the pose put down clear of the walls (or, `where_it_lay`, on the wall
    /// it reached past), the ball away.
    fn place_recorded(
        &mut self,
        world: &mut SimWorld,
        rng: &mut ChaCha8Rng,
        field: &FieldSpec,
        starts: &[RecordedStart],
        where_it_lay: bool,
    ) {
        // A pose that, put down, does not lie fallen (propped up by the wall it leaned on) is
        // no get-up for the FRN: drawn again, a few times. (The walking network would hold such
        // a robot and the FRN never act.)
        let (mut xy, mut on_a_wall) = ([0.0; 2], false);
        for _ in 0..RECORDED_DRAWS {
            let start = &starts[rng.random_range(0..starts.len())];
            let placement = start.placement();
            (xy, on_a_wall) = if where_it_lay {
                let reached = recorded::where_it_lay(world, field, &placement);
                (placement.xy, reached)
            } else {
                (clear_of_the_walls(world, field, &placement).xy, false)
            };
            self.start = start.class();
            if recorded::lies_fallen(world) {
                break;
            }
        }
        self.starts_on_a_wall += on_a_wall as u64;
        place_ball_away(world, field, rng, xy);
        self.knock_down = None;
    }
}

/// The ball at a random point of `field` at least [`BALL_CLEAR_M`] from `xy`.
fn place_ball_away(world: &mut SimWorld, field: &FieldSpec, rng: &mut ChaCha8Rng, xy: [f64; 2]) {
    let mut ball = random_ball(field, rng, false);
    for _ in 0..100 {
        if ground_distance(ball, xy) >= BALL_CLEAR_M {
            break;
        }
        ball = random_ball(field, rng, false);
    }
    world.place_ball(ball, [0.0, 0.0]);
}

/// Draws of a recorded start until one lies fallen once put down.
pub const RECORDED_DRAWS: usize = 20;

/// How far from a wall start's torso the ball is put, m: out of the limbs' reach (0.5 m).
pub const BALL_CLEAR_M: f64 = 1.0;

impl Task for FrnTask {
    fn reset(&mut self, world: &mut SimWorld, rng: &mut ChaCha8Rng) {
        self.standing_now = false;
        if let Site::Recorded(field, starts) | Site::RecordedWhereItLay(field, starts) = &self.site
        {
            let lay = matches!(self.site, Site::RecordedWhereItLay(..));
            let (field, starts) = (*field, starts.clone());
            self.place_recorded(world, rng, &field, &starts, lay);
            world.set_effort_scale(1.0);
            self.draw_friction(world, rng);
            return;
        }
        let mut joints = tinker_shared::joints::nominal_pose();
        let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        if rng.random_bool(self.knock_down_share) {
            // Standing, then a knock-down push (docs/sources.md §6: ~1.25x the measured thresholds).
            for (q, j) in joints.iter_mut().zip(tinker_shared::JOINTS.iter()) {
                *q = j.clamp(*q + rng.random_range(-0.05..0.05));
            }
            self.place(
                world,
                rng,
                &Placement {
                    joints,
                    yaw,
                    ..Placement::default()
                },
            );
            self.knock_down = Some(knock_down_impulse(rng, yaw));
            self.start = Start::KnockDown;
        } else {
            let (placement, start) = lying(rng, [0.0; 2], yaw);
            self.place(world, rng, &placement);
            self.start = start;
            self.knock_down = None;
        }
        // Drawn last and only when asked for, so that runs without it draw as before.
        let weak = self.weak_share > 0.0 && rng.random_bool(self.weak_share);
        world.set_effort_scale(if weak {
            rng.random_range(0.5..1.0)
        } else {
            1.0
        });
        self.draw_friction(world, rng);
    }

    fn prelude(&self) -> Option<Prelude> {
        self.knock_down.map(|impulse| Prelude {
            push_step: 20,
            impulse,
            max_steps: 200,
        })
    }

    fn before_step(&mut self, world: &mut SimWorld, _step: u32) {
        // Only while down: the assist helps up, the stand must then hold the robot by itself
        // (at 90 N of its 96.9 N weight on the torso the feet barely grip).
        let force = if self.standing_now {
            0.0
        } else {
            self.assist.get(self.start) as f64
        };
        world.set_sustained_force([0.0, 0.0, force]);
    }

    fn reward(&mut self, world: &SimWorld, u: &[f64; NUM_JOINTS]) -> (f32, Outcome) {
        let r = world.readings();
        let up = uprightness(r);
        let act = if up < 0.7 {
            -2.0
        } else {
            -self.action_weight * u.iter().map(|v| v.abs()).sum::<f64>()
        };
        let z = r.truth.base_position[2];
        let height = ((z - 0.15) / 0.16).clamp(0.0, 1.0);
        let standing = self.rise.is_up(r.imu.orientation, z);
        // Handed to the walking network, the filtered action is its walk, not the FRN's effort.
        let act = if standing && self.handover_bskn.is_some() {
            0.0
        } else {
            act
        };
        self.standing_now = standing;
        self.steps += 1;
        if standing {
            self.standing_steps += 1;
        }
        let bonus = if standing {
            self.standing_weight
        } else {
            -self.fallen_cost
        };
        (
            (up + act) as f32 + self.height_weight * height as f32 + bonus,
            Outcome::Continue,
        )
    }

    fn tick_config(&self) -> TickConfig {
        let base = match (self.runtime_handover, &self.handover_bskn) {
            (true, Some(_)) => TickConfig::walking(),
            (true, None) => TickConfig::default(),
            (false, _) => recovery_config(),
        };
        self.get_up.onto(TickConfig {
            rise: self.rise,
            ..base
        })
    }

    fn fallen_slot_only(&self) -> bool {
        self.runtime_handover
    }

    fn frozen_standing_policy(&self) -> Option<Box<dyn Policy>> {
        self.handover_bskn
            .as_ref()
            .map(|bskn| Box::new(bskn.clone()) as Box<dyn Policy>)
    }

    fn episode_end(&mut self, success: bool) {
        self.ended.push((self.start, success));
    }

    fn success_hold_ticks(&self) -> Option<u32> {
        self.runtime_handover.then_some(self.success_hold_ticks)
    }
}
